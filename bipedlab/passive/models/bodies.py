"""Rigid planar bodies for the derivation: a mass with a moment of inertia, not only a point.

A :class:`RigidBody` is a link of mass ``m`` whose centre of mass sits at ``c(q)`` (stance foot at
the origin, y up) and whose orientation is the angle ``phi(q)`` (rad, any fixed reference: only its
rate enters). Its energies are::

    T = 1/2 m |dc/dt|^2 + 1/2 I (dphi/dt)^2,        V = m g c_y,

with ``I`` the moment of inertia about the centre of mass (kg m^2; König's theorem splits the
kinetic energy of a rigid body into the translation of its centre of mass and the rotation about it).
:mod:`bipedlab.passive.models.derivation` adds these terms for every body in ``Definition.bodies``,
both in the swing-phase Lagrangian and in the floating-base impact inertia ``D_e`` (the stance foot
translation ``(x_s, y_s)`` moves the centre of mass and leaves the angle alone). A body with ``I = 0``
is a point mass; :mod:`bipedlab.passive.models.spec` emits those as
:class:`~bipedlab.passive.models.derivation.PointMass` so point-mass walkers keep their definitions.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp


@dataclass(frozen=True)
class RigidBody:
    """A rigid link: ``mass`` (kg) at ``com = (x, y)`` (m), orientation ``angle`` (rad), ``inertia``
    about the centre of mass (kg m^2); all sympy expressions in the coordinates and parameters."""

    name: str
    mass: sp.Expr
    com: tuple[sp.Expr, sp.Expr]
    angle: sp.Expr
    inertia: sp.Expr

    def kinetic_energy(self, coords, rates, offset=(0, 0)) -> sp.Expr:
        """``1/2 m |v_c|^2 + 1/2 I w^2`` with ``v_c = d(com + offset)/dt`` along ``rates``.

        Parameters
        ----------
        coords : sequence of sympy.Symbol
            The coordinates the body's expressions depend on (rad; the floating base adds m).
        rates : sequence of sympy.Symbol
            Their rates, in the same order (rad/s, m/s).
        offset : tuple, optional
            Added to ``com`` before differentiating (the stance foot translation ``(x_s, y_s)``), m.

        Returns
        -------
        sympy.Expr
            The kinetic energy, J.
        """
        pos = (self.com[0] + offset[0], self.com[1] + offset[1])
        v = [sum(sp.diff(c, s) * r for s, r in zip(coords, rates)) for c in pos]
        w = sum(sp.diff(self.angle, s) * r for s, r in zip(coords, rates))
        return sp.Rational(1, 2) * (self.mass * (v[0] ** 2 + v[1] ** 2) + self.inertia * w**2)

    def potential_energy(self, gravity) -> sp.Expr:
        """``m g c_y``, ground horizontal at height 0 through the stance foot.

        Parameters
        ----------
        gravity : sympy.Expr
            g, m/s^2.

        Returns
        -------
        sympy.Expr
            The potential energy, J.
        """
        return self.mass * gravity * self.com[1]

    def key_terms(self) -> tuple:
        """What the derived equations depend on (for :meth:`Definition.key`).

        Returns
        -------
        tuple
            ``(name, mass, com, angle, inertia)``.
        """
        return (self.name, self.mass, self.com, self.angle, self.inertia)


__all__ = ["RigidBody"]
