"""The simplest walking model of Garcia, Chatterjee, Ruina & Coleman (J. Biomech. Eng. 120:281, 1998).

Two rigid massless legs of length ``l`` hinged at a point-mass hip ``M`` with infinitesimal point
masses ``m`` at the feet (``m / M -> 0``), in the paper's scaled form ``M = l = g = 1`` (time in units
of ``sqrt(l / g)``): its one parameter is the slope ``gamma``.

State ``(th, phi, dth, dphi)``:

* ``th`` is the stance-leg angle **from the vertical** (counter-clockwise positive, so ``th > 0`` with
  the hip behind the stance foot; walking toward +x, down the slope). The paper measures its ``theta``
  from the slope normal: ``theta = th + gamma`` (:meth:`SimplestWalker.to_paper` converts). The
  vertical reference keeps the slope out of the equations, as for every model here: it enters only
  through the heel-strike guard and the section, as the interface expects.
* ``phi`` is the paper's inter-leg angle (stance minus swing leg): the swing leg is at ``th - phi``
  from the vertical.

With the stance foot at the origin the hip is at ``(-sin th, cos th)`` and the swing foot at
``hip + (sin(th - phi), -cos(th - phi))``. The equations are derived like any other model's, from
those point masses with the foot masses ``beta M`` (``beta`` the :attr:`Definition.limit` symbol),
and taken to ``beta -> 0`` exactly (:func:`bipedlab.passive.models.derivation.derive`):

    th'' = sin th,         phi'' = th'' + th'^2 sin phi - cos th sin phi

which are the paper's eqs. (3)-(4) with ``theta - gamma = th``. Heel strike is ``phi - 2 theta = 0``,
i.e. ``phi - 2 th = 2 gamma``, crossed after mid-stance (the crossing near ``phi = 0`` while the legs
pass each other is foot scuffing and is ignored, as in the paper). The jump is the ``beta -> 0``
limit of the plastic impact, which on the guard is the paper's eq. (5):
``theta+ = -theta-``, ``phi+ = -2 theta-``, ``theta'+ = cos(2 theta-) theta'-``,
``phi'+ = cos(2 theta-) (1 - cos(2 theta-)) theta'-``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import sympy as sp

from bipedlab.params import validate
from bipedlab.passive.models.base import Guard, WalkerModel, cos
from bipedlab.passive.models.derivation import Definition, PointMass


@dataclass(frozen=True)
class SimplestWalkerParams:
    """The simplest walker has no parameters but the slope (scaled: hip mass, leg length, g = 1).

    The dataclass is empty; the slope is passed to each step.
    """

    def __post_init__(self) -> None:
        validate(self)


def _legs_parallel(x, slope):
    # phi decreasing through 0: the legs pass each other (mid-stance); arms the heel-strike guard
    return x[1]


def _heel_strike(x, slope):
    # phi - 2 theta with theta = th + gamma (the paper's collision condition)
    return x[1] - 2.0 * x[0] - 2.0 * slope


def _hip_height(x, slope):
    # hip height above the slope line over l: cos(theta)
    return cos(x[0] + slope)


class SimplestWalker(WalkerModel):
    """Garcia et al.'s simplest walker (m/M -> 0, scaled). State ``(th, phi, dth, dphi)``.

    ``th`` = stance angle from the vertical (the paper's ``theta - gamma``), ``phi`` = inter-leg
    angle; rates in units of ``sqrt(g / l)``. Period and times in units of ``sqrt(l / g)``, lengths in
    ``l``, energies in ``M g l``.
    """

    name = "simplest"
    Params = SimplestWalkerParams
    coordinate_names = ("th", "phi")
    input_names = ()
    slope_range = (0.0, 0.1)
    reference_slope = 0.009
    length_unit = "l"
    time_unit = "sqrt(l/g)"
    time_limit = 20.0  # steps take ~4 time units
    section_normal = (-2.0, 1.0, 0.0, 0.0)

    @classmethod
    def definition(cls) -> Definition:
        """Hip mass 1 and two foot masses ``beta`` taken to 0 (``Definition.limit``), scaled units.

        Returns
        -------
        Definition
            Coordinates ``(th, phi)``, no parameters, ``g = 1``, limit symbol ``beta``.
        """
        th, phi = sp.symbols("th phi", real=True)
        beta = sp.Symbol("beta", positive=True)  # foot mass / hip mass, taken to 0
        hip = (-sp.sin(th), sp.cos(th))
        foot = (hip[0] + sp.sin(th - phi), hip[1] - sp.cos(th - phi))
        origin = (sp.Integer(0), sp.Integer(0))
        return Definition(
            name=cls.name,
            q=(th, phi),
            params=(),
            gravity=sp.Integer(1),
            masses=(
                PointMass("stance_foot", beta, origin),
                PointMass("hip", sp.Integer(1), hip),
                PointMass("swing_foot", beta, foot),
            ),
            swing_foot=foot,
            draw_points=(),
            limit=beta,
        )

    def impact_velocity(self, x: np.ndarray) -> np.ndarray:
        """Rates just after heel strike, before relabelling.

        The ``beta -> 0`` limit of the plastic impact (the floating-base KKT system is singular at
        ``beta = 0``), generated in closed form.

        Parameters
        ----------
        x : numpy.ndarray
            Pre-impact state ``(th, phi, dth, dphi)``, rad and ``sqrt(g/l)``.

        Returns
        -------
        numpy.ndarray
            ``(dth+, dphi+)`` in the pre-impact labels, units of ``sqrt(g/l)``.
        """
        out = np.empty(2)
        self.compiled.impact_velocity(x[:2], x[2:], self.p, out)
        return out

    def phase_guards(self) -> tuple[Guard, ...]:
        """Mid-stance (``phi`` decreasing through 0), then heel strike ``phi - 2 th = 2 gamma`` (increasing).

        Returns
        -------
        tuple of Guard
            ``(mid_stance, heel_strike)``.
        """
        return (Guard("mid_stance", _legs_parallel, -1), Guard("heel_strike", _heel_strike, +1))

    def fall_guards(self) -> tuple[Guard, ...]:
        """The hip reaching the slope (``cos(th + gamma)`` through 0).

        Returns
        -------
        tuple of Guard
            ``(hip_on_ground,)``.
        """
        return (Guard("hip_on_ground", _hip_height, -1),)

    def relabel(self, x: np.ndarray) -> np.ndarray:
        """The old swing leg becomes the stance leg: ``(th, phi) -> (th - phi, -phi)``, rates alike.

        Parameters
        ----------
        x : numpy.ndarray
            Post-impact state in the old labels.

        Returns
        -------
        numpy.ndarray
            The state in the new labels.
        """
        # the old swing leg (at th - phi) becomes the stance leg; the inter-leg angle changes sign
        th, phi, dth, dphi = x
        return np.array([th - phi, -phi, dth - dphi, -dphi])

    def section_offset(self, slope: float) -> float:
        """``d = 2 gamma`` (section ``phi - 2 th = 2 gamma``).

        Parameters
        ----------
        slope : float
            Slope angle ``gamma``, rad.

        Returns
        -------
        float
            ``2 gamma``, rad.
        """
        return 2.0 * slope

    def seed_box(self, slope: float) -> tuple[np.ndarray, np.ndarray]:
        """Seeds around the paper's scaling ``theta+ ~ gamma^(1/3)``, ``theta'+ ~ -theta+``.

        Parameters
        ----------
        slope : float
            Slope angle ``gamma``, rad.

        Returns
        -------
        tuple of numpy.ndarray
            ``(low, high)``, rad and ``sqrt(g/l)``.
        """
        # theta+ ~ gamma^(1/3) (the paper's scaling), theta'+ ~ -theta+, phi+ = 2 theta+ (on the
        # section already), phi'+ = (1 - cos 2 theta+) theta'+ (small)
        s = slope ** (1.0 / 3.0)
        lo = np.array([0.8 * s - slope, 1.6 * s, -1.2 * s, -0.1 * s])
        hi = np.array([1.1 * s - slope, 2.2 * s, -0.8 * s, 0.0])
        return lo, hi

    def is_upright(self, x: np.ndarray) -> bool:
        """A walking gait: hip behind the new stance foot, rolling forward.

        Parameters
        ----------
        x : numpy.ndarray
            State on the section.

        Returns
        -------
        bool
            ``phi > 0`` and ``dth < 0``.
        """
        return bool(x[1] > 0.0 and x[2] < 0.0)

    def total_mass(self) -> float:
        """The hip mass, 1 (scaled).

        Returns
        -------
        float
            1.0, in units of ``M``.
        """
        return 1.0

    def gravity(self) -> float:
        """g in scaled units.

        Returns
        -------
        float
            1.0.
        """
        return 1.0

    # -- the paper's coordinates -----------------------------------------------------------------
    @staticmethod
    def to_paper(x: np.ndarray, slope: float) -> np.ndarray:
        """The paper's ``(theta, phi, theta', phi')`` (theta from the slope normal) from a state.

        Parameters
        ----------
        x : numpy.ndarray
            State ``(th, phi, dth, dphi)``, th from the vertical, counter-clockwise positive, rad.
        slope : float
            Slope angle ``gamma``, rad.

        Returns
        -------
        numpy.ndarray
            ``(th + gamma, phi, dth, dphi)``.
        """
        x = np.asarray(x, dtype=float)
        return np.array([x[0] + slope, x[1], x[2], x[3]])

    @staticmethod
    def from_paper(y: np.ndarray, slope: float) -> np.ndarray:
        """The state ``(th, phi, dth, dphi)`` from the paper's ``(theta, phi, theta', phi')``.

        Parameters
        ----------
        y : numpy.ndarray
            The paper's state (theta from the slope normal, rad).
        slope : float
            Slope angle ``gamma``, rad.

        Returns
        -------
        numpy.ndarray
            ``(theta - gamma, phi, theta', phi')``.
        """
        y = np.asarray(y, dtype=float)
        return np.array([y[0] - slope, y[1], y[2], y[3]])

    def swing_leg_angle(self, x: np.ndarray) -> float:
        """The swing leg's angle from the vertical in the torso walker's convention: ``phi - th``.

        Clockwise positive, decreasing as the leg swings forward.

        Parameters
        ----------
        x : numpy.ndarray
            State ``(th, phi, dth, dphi)``.

        Returns
        -------
        float
            The angle, rad.
        """
        return float(x[1] - x[0])

    def swing_leg_rate(self, x: np.ndarray) -> float:
        """The rate of :meth:`swing_leg_angle`: ``dphi - dth``.

        Parameters
        ----------
        x : numpy.ndarray
            State ``(th, phi, dth, dphi)``.

        Returns
        -------
        float
            The rate, units of ``sqrt(g/l)`` (rad per scaled time).
        """
        return float(x[3] - x[2])
