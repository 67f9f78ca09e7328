"""The planar biped with a torso of paper 000 (Table 1 parameters).

Coordinates (all from the vertical of the horizontal ground, clockwise positive, walking toward +x
down a slope ``gamma``): ``th1`` stance leg, ``th2`` swing leg, ``th3`` torso. With the stance foot at
the origin: hip ``= l (sin th1, cos th1)``; swing foot ``= hip - l (sin th2, cos th2)`` (both leg
angles give the foot-to-hip direction); torso mass ``= hip + l_u (sin th3, cos th3)``; each leg's mass
sits ``l_a`` from its foot (``l_b`` from the hip).

The input is a torque ``u`` between torso and stance leg (the stabilizer of section 4), generalized
force ``(-u, 0, +u)`` on ``(th1, th2, th3)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import sympy as sp

from bipedlab.params import param, validate
from bipedlab.passive.models.base import (
    Guard,
    WalkerModel,
    cos_guard,
    hip_above_slope,
    standard_phase_guards,
)
from bipedlab.passive.models.derivation import Definition, PointMass


@dataclass(frozen=True)
class TorsoWalkerParams:
    """Parameters of the torso walker (paper 000, Table 1).

    Attributes
    ----------
    m_u, m_h, m_l : float
        Torso, hip and (each) leg point masses, kg.
    l_u : float
        Hip to torso mass, m.
    l_a, l_b : float
        Foot to leg mass and leg mass to hip, m (leg length ``l_a + l_b``).
    g : float
        Gravitational acceleration, m/s^2.
    """

    m_u: float = param(10.0, "kg", "torso point mass", low=0.0, high=1e4, low_open=True)
    m_h: float = param(10.0, "kg", "hip point mass", low=0.0, high=1e4)
    m_l: float = param(5.0, "kg", "point mass of each leg", low=0.0, high=1e4, low_open=True)
    l_u: float = param(0.5, "m", "hip to torso mass", low=0.0, high=10.0, low_open=True)
    l_a: float = param(0.5, "m", "foot to leg mass", low=0.0, high=10.0, low_open=True)
    l_b: float = param(0.5, "m", "leg mass to hip", low=0.0, high=10.0, low_open=True)
    g: float = param(
        9.81, "m/s^2", "gravitational acceleration", low=0.0, high=100.0, low_open=True
    )

    def __post_init__(self) -> None:
        validate(self)

    @property
    def leg_length(self) -> float:
        """``l = l_a + l_b``, m."""
        return self.l_a + self.l_b


class TorsoWalker(WalkerModel):
    """Passive biped with a torso (paper 000). State ``(th1, th2, th3, dth1, dth2, dth3)``.

    ``th1`` stance leg, ``th2`` swing leg, ``th3`` torso: angles from the vertical of the
    horizontal ground, clockwise positive (rad; rates rad/s); walking toward +x down the slope. The
    one input ``u`` (N m) is a hip torque between torso and stance leg (generalized force
    ``(-u, 0, u)``). Section: ``th1 + th2 = 2 gamma``.

    Parameters
    ----------
    params : TorsoWalkerParams, optional
        Default: the paper's Table 1.
    **overrides : float
        Parameter values by field name.
    """

    name = "torso"
    Params = TorsoWalkerParams
    coordinate_names = ("th1", "th2", "th3")
    input_names = ("u",)
    section_normal = (1.0, 1.0, 0.0, 0.0, 0.0, 0.0)

    @classmethod
    def definition(cls) -> Definition:
        """Four point masses (stance leg, hip, swing leg, torso) over the stance foot at the origin.

        Returns
        -------
        Definition
            Coordinates ``(th1, th2, th3)``, parameters ``(m_u, m_h, m_l, l_u, l_a, l_b, g)``, one input.
        """
        th1, th2, th3 = sp.symbols("th1 th2 th3", real=True)
        m_u, m_h, m_l, l_u, l_a, l_b, g = sp.symbols("m_u m_h m_l l_u l_a l_b g", positive=True)
        l = l_a + l_b
        hip = (l * sp.sin(th1), l * sp.cos(th1))
        return Definition(
            name=cls.name,
            q=(th1, th2, th3),
            params=(m_u, m_h, m_l, l_u, l_a, l_b, g),
            gravity=g,
            masses=(
                PointMass("stance_leg", m_l, (l_a * sp.sin(th1), l_a * sp.cos(th1))),
                PointMass("hip", m_h, hip),
                PointMass(
                    "swing_leg", m_l, (hip[0] - l_b * sp.sin(th2), hip[1] - l_b * sp.cos(th2))
                ),
                PointMass("torso", m_u, (hip[0] + l_u * sp.sin(th3), hip[1] + l_u * sp.cos(th3))),
            ),
            swing_foot=(hip[0] - l * sp.sin(th2), hip[1] - l * sp.cos(th2)),
            inputs=((-1, 0, 1),),
            draw_points=(("stance_foot", (sp.Integer(0), sp.Integer(0))),),
        )

    def phase_guards(self) -> tuple[Guard, ...]:
        """Mid-stance, then heel strike ``th1 + th2 = 2 gamma`` (:func:`standard_phase_guards`).

        Returns
        -------
        tuple of Guard
            ``(mid_stance, heel_strike)``.
        """
        return standard_phase_guards()

    def fall_guards(self) -> tuple[Guard, ...]:
        """The hip reaching the slope, or the torso passing horizontal.

        Returns
        -------
        tuple of Guard
            ``(hip_on_ground, torso_past_horizontal)``.
        """
        return (
            Guard("hip_on_ground", hip_above_slope, -1),
            Guard("torso_past_horizontal", cos_guard(2), -1),
        )

    def relabel(self, x: np.ndarray) -> np.ndarray:
        """Swap the legs, keep the torso: ``th1+ = th2-``, ``th2+ = th1-``, ``th3+ = th3-`` (rates alike).

        Parameters
        ----------
        x : numpy.ndarray
            Post-impact state in the old labels, rad and rad/s.

        Returns
        -------
        numpy.ndarray
            The state in the new labels.
        """
        # th1+ = th2-, th2+ = th1-, th3+ = th3- (the paper prints "th2+ = th2-" for the last: a typo)
        return x[[1, 0, 2, 4, 3, 5]]

    def seed_box(self, slope: float) -> tuple[np.ndarray, np.ndarray]:
        """Seeds: stance leg behind the foot, torso near upright, stance leg rolling forward.

        Parameters
        ----------
        slope : float
            Slope angle, rad (the box does not depend on it).

        Returns
        -------
        tuple of numpy.ndarray
            ``(low, high)``, rad and rad/s.
        """
        # stance angle behind the foot, torso near upright, forward-rolling stance leg
        lo = np.array([-0.45, 0.0, -0.3, 0.3, -2.0, -2.0])
        hi = np.array([-0.02, 0.0, 0.3, 2.0, 2.0, 2.0])
        return lo, hi

    def is_upright(self, x: np.ndarray) -> bool:
        """Torso above the hip (fixed points with a hanging torso exist too; they are not walking).

        Parameters
        ----------
        x : numpy.ndarray
            State on the section, rad and rad/s.

        Returns
        -------
        bool
            ``|th3| < pi/2`` (modulo ``2 pi``).
        """
        return bool(abs(math.remainder(x[2], 2 * math.pi)) < math.pi / 2)

    def section_offset(self, slope: float) -> float:
        """``d = 2 gamma`` (section ``th1 + th2 = 2 gamma``).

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

    def total_mass(self) -> float:
        """``m_u + m_h + 2 m_l``, kg.

        Returns
        -------
        float
            Total mass, kg.
        """
        p = self.params
        return p.m_u + p.m_h + 2.0 * p.m_l

    def gravity(self) -> float:
        """The parameter ``g``.

        Returns
        -------
        float
            g, m/s^2.
        """
        return self.params.g
