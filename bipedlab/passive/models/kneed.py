"""The kneed passive walker (McGeer 1990, "Passive walking with knees"; Hsu Chen 2007).

A planar biped of two legs, each a thigh and a shank, joined at a frictionless hip that carries a
point mass ``m_h``. The stance leg is straight (its knee held locked); the swing leg's knee is free
after heel strike until the shank reaches the thigh's line (full extension), where it locks with a
plastic **knee strike**; the swing leg then swings straight until **heel strike**, after which the
legs swap roles and the new swing leg starts with its knee unlocked.

**Parameters.** The parameter set of Hsu Chen's point-foot kneed walker (V. F. Hsu Chen,
"Passive dynamic walking with knees: a point foot model", MIT M.Eng. thesis, 2007): thigh and shank
each of length 0.5 m (``l_t = a2 + b2``, ``l_s = a1 + b1``, leg length ``L = l_s + l_t = 1 m``),
masses ``m_h = 0.5``, ``m_t = 0.5``, ``m_s = 0.05`` kg, the shank's centre of mass ``a1 = 0.375 m``
above the foot (``b1 = 0.125 m`` below the knee), the thigh's ``a2 = 0.175 m`` above the knee
(``b2 = 0.325 m`` below the hip), on slopes around 0.0504 rad. Her links are point masses; here
thigh and shank are rigid bodies (:class:`~bipedlab.passive.models.bodies.RigidBody`) with moments
of inertia ``I_t``, ``I_s`` about their centres of mass (McGeer's kneed walker has such links), 0
by default so that the default model is hers.

**Coordinates.** Angles from the vertical of the horizontal ground, clockwise positive, each
giving a link's foot-to-hip direction, walking toward +x down a slope ``gamma`` (as the compass
gait): ``th1`` the stance leg, ``th2`` the swing thigh, ``th3`` the swing shank. With the stance
foot at the origin: hip ``= L (sin th1, cos th1)``, swing knee ``= hip - l_t (sin th2, cos th2)``,
swing foot ``= knee - l_s (sin th3, cos th3)``. The knee angle is ``th3 - th2`` (> 0: flexed, the
foot behind the knee line; 0: fully extended). State ``(th1, th2, th3, dth1, dth2, dth3)``.

**The step.**

1. **Knee free** (3 degrees of freedom), from heel strike to ``th3 - th2`` crossing 0 downward. The
   swing foot touching the slope first is the fall ``heel_strike_before_knee_strike``.
2. **Knee strike**: plastic, stance foot pinned, ``M (q'+ - q'-) = J^T Lambda``, ``J q'+ = 0`` with
   ``J = (0, 1, -1)`` (:meth:`~bipedlab.passive.models.base.WalkerModel.lock_impact`). It conserves
   the angular momentum of the whole walker about the stance foot and of the swing leg about the hip.
3. **Knee locked**: the constrained Lagrangian with ``J q' = 0`` in the same coordinates
   (``th3 = th2`` stays), to heel strike ``th1 + th2 = 2 gamma`` (increasing). A straight swing leg
   that still has to pass the stance leg would drive its foot through the slope: the fall
   ``scuff_locked_knee``.
4. **Heel strike** with the knee locked: the floating-base plastic impact with the swing-foot rows
   and the lock row (the new stance knee stays locked); it conserves the angular momentum of the
   whole walker about the new contact point and of the old stance leg about the hip. Then the
   relabelling ``(th1, th2, th3) <- (th2, th1, th1)``: the new swing leg starts straight, knee free.

A step that starts with the knee at full extension and its free dynamics driving it further (the
knee would never unlock) is the outcome ``knee_hyperextension``; one whose swing foot moves into the
slope at once is ``swing_foot_into_ground``. The Poincare section is the state after heel strike,
``th1 + th2 = 2 gamma``, where also ``th3 = th2`` and ``dth3 = dth2``: three of the step map's
eigenvalues are exactly 0.

Integration: the phases have their own vector fields, so the kneed walker runs on the scipy
backend (:func:`~bipedlab.passive.dynamics.get_backend`), its step Jacobian by central differences.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import sympy as sp

from bipedlab.params import param, validate
from bipedlab.passive.models.base import (
    Guard,
    WalkerModel,
    cos,
    feet_on_slope,
    hip_above_slope,
    legs_crossing,
)
from bipedlab.passive.models.bodies import RigidBody
from bipedlab.passive.models.derivation import Definition, PointMass

#: the knee lock ``th2' - th3' = 0`` (one row on ``(th1, th2, th3)``)
KNEE_LOCK = ((0.0, 1.0, -1.0),)
#: |knee angle| (rad) and |knee rate| (rad/s) below which a step starts at full extension
EXTENDED_TOL = 1e-9


@dataclass(frozen=True)
class KneedWalkerParams:
    """Parameters of the kneed walker (Hsu Chen 2007's values; inertias 0 as her point masses).

    Attributes
    ----------
    m_h, m_t, m_s : float
        Hip point mass, and the mass of each thigh and each shank, kg.
    a1, b1 : float
        Foot to shank centre of mass, and shank centre of mass to knee, m.
    a2, b2 : float
        Knee to thigh centre of mass, and thigh centre of mass to hip, m.
    I_t, I_s : float
        Thigh and shank moments of inertia about their centres of mass, kg m^2.
    g : float
        Gravitational acceleration, m/s^2.

    Raises
    ------
    ParameterError
        If a value is out of range, or the shank or thigh length is not positive.
    """

    m_h: float = param(0.5, "kg", "hip point mass", low=0.0, high=1e4)
    m_t: float = param(0.5, "kg", "mass of each thigh", low=0.0, high=1e4, low_open=True)
    m_s: float = param(0.05, "kg", "mass of each shank", low=0.0, high=1e4, low_open=True)
    a1: float = param(0.375, "m", "foot to shank centre of mass", low=0.0, high=10.0)
    b1: float = param(0.125, "m", "shank centre of mass to knee", low=0.0, high=10.0)
    a2: float = param(0.175, "m", "knee to thigh centre of mass", low=0.0, high=10.0)
    b2: float = param(0.325, "m", "thigh centre of mass to hip", low=0.0, high=10.0)
    I_t: float = param(0.0, "kg m^2", "thigh moment of inertia about its centre", low=0.0, high=1e3)
    I_s: float = param(0.0, "kg m^2", "shank moment of inertia about its centre", low=0.0, high=1e3)
    g: float = param(
        9.81, "m/s^2", "gravitational acceleration", low=0.0, high=100.0, low_open=True
    )

    def __post_init__(self) -> None:
        validate(self)
        from bipedlab.errors import ParameterError

        if not self.a1 + self.b1 > 0:
            raise ParameterError("b1", self.b1, "a shank length a1 + b1 > 0 m")
        if not self.a2 + self.b2 > 0:
            raise ParameterError("b2", self.b2, "a thigh length a2 + b2 > 0 m")

    @property
    def shank_length(self) -> float:
        """``l_s = a1 + b1``, m."""
        return self.a1 + self.b1

    @property
    def thigh_length(self) -> float:
        """``l_t = a2 + b2``, m."""
        return self.a2 + self.b2

    @property
    def leg_length(self) -> float:
        """``L = l_s + l_t``, m."""
        return self.shank_length + self.thigh_length


class KneedWalker(WalkerModel):
    """The kneed passive walker (see the module docstring). State ``(th1, th2, th3, dth1, dth2,
    dth3)``: stance leg, swing thigh, swing shank (rad, rad/s)."""

    name = "kneed"
    Params = KneedWalkerParams
    coordinate_names = ("th1", "th2", "th3")
    input_names = ()
    slope_range = (0.0, 0.3)
    reference_slope = 0.0504  # Hsu Chen's slope
    section_normal = (1.0, 1.0, 0.0, 0.0, 0.0, 0.0)
    start_fall_names = ("knee_hyperextension", "swing_foot_into_ground")

    @classmethod
    def definition(cls) -> Definition:
        """The hip point mass and four rigid links (stance shank and thigh, swing thigh and shank).

        Returns
        -------
        Definition
            Coordinates ``(th1, th2, th3)``, parameters ``(m_h, m_t, m_s, a1, b1, a2, b2, I_t, I_s, g)``.
        """
        th1, th2, th3 = sp.symbols("th1 th2 th3", real=True)
        m_h, m_t, m_s = sp.symbols("m_h m_t m_s", positive=True)
        a1, b1, a2, b2 = sp.symbols("a1 b1 a2 b2", nonnegative=True)
        I_t, I_s = sp.symbols("I_t I_s", nonnegative=True)  # noqa: N806 - the papers' names
        g = sp.symbols("g", positive=True)
        ls, lt = a1 + b1, a2 + b2
        L = ls + lt

        def along(angle, r):
            return (r * sp.sin(angle), r * sp.cos(angle))

        hip = along(th1, L)
        knee = (hip[0] - lt * sp.sin(th2), hip[1] - lt * sp.cos(th2))
        bodies = (
            RigidBody("stance_shank", m_s, along(th1, a1), th1, I_s),
            RigidBody("stance_thigh", m_t, along(th1, ls + a2), th1, I_t),
            RigidBody(
                "swing_thigh", m_t, (hip[0] - b2 * sp.sin(th2), hip[1] - b2 * sp.cos(th2)), th2, I_t
            ),
            RigidBody(
                "swing_shank",
                m_s,
                (knee[0] - b1 * sp.sin(th3), knee[1] - b1 * sp.cos(th3)),
                th3,
                I_s,
            ),
        )
        return Definition(
            name=cls.name,
            q=(th1, th2, th3),
            params=(m_h, m_t, m_s, a1, b1, a2, b2, I_t, I_s, g),
            gravity=g,
            masses=(PointMass("hip", m_h, hip),),
            bodies=bodies,
            swing_foot=(knee[0] - ls * sp.sin(th3), knee[1] - ls * sp.cos(th3)),
            draw_points=(
                ("stance_foot", (sp.Integer(0), sp.Integer(0))),
                ("stance_knee", along(th1, ls)),
                ("knee", knee),
            )
            + tuple((b.name, b.com) for b in bodies),
        )

    # -- the hybrid structure ----------------------------------------------------------------
    def swing_foot_height(self, x, slope):
        """Height of the swing foot above the slope through the stance foot, for any knee angle.

        Parameters
        ----------
        x : array_like
            State (only the angles are used), rad; numbers or sympy symbols.
        slope : float
            Slope angle ``gamma``, rad.

        Returns
        -------
        float or sympy.Expr
            The height, m (negative: below the slope).
        """
        p = self.params
        return (
            p.leg_length * cos(x[0] - slope)
            - p.thigh_length * cos(x[1] - slope)
            - p.shank_length * cos(x[2] - slope)
        )

    def knee_strike(self, x: np.ndarray) -> np.ndarray:
        """The plastic knee strike (stance foot pinned, lock ``th2' = th3'``).

        Parameters
        ----------
        x : numpy.ndarray
            State just before knee strike, rad and rad/s.

        Returns
        -------
        numpy.ndarray
            The state just after it (angles unchanged).
        """
        return self.lock_impact(x, np.array(KNEE_LOCK))

    def phase_guards(self) -> tuple[Guard, ...]:
        """Knee strike (knee angle decreasing through 0, with its jump), then heel strike with the knee
        locked.

        Knee free, the swing foot reaching the slope first is the fall
        ``heel_strike_before_knee_strike``; knee locked, the straight leg crossing the stance leg or its
        foot meeting the slope behind it is ``scuff_locked_knee``.

        Returns
        -------
        tuple of Guard
            ``(knee_strike, heel_strike)``.
        """
        return (
            Guard(
                "knee_strike",
                knee_angle,
                -1,
                jump=self.knee_strike,
                falls=(Guard("heel_strike_before_knee_strike", self.swing_foot_height, -1),),
            ),
            Guard(
                "heel_strike",
                feet_on_slope,
                +1,
                constraint=KNEE_LOCK,
                # the straight leg passing the stance leg, or its foot meeting the slope behind it
                falls=(
                    Guard("scuff_locked_knee", legs_crossing, +1),
                    Guard("scuff_locked_knee", feet_on_slope, -1),
                ),
            ),
        )

    def fall_guards(self) -> tuple[Guard, ...]:
        """The hip reaching the slope.

        Returns
        -------
        tuple of Guard
            ``(hip_on_ground,)``.
        """
        return (Guard("hip_on_ground", hip_above_slope, -1),)

    def start_fall(self, x: np.ndarray, slope: float) -> str | None:
        """Falls decided at the start of a step, before integrating.

        Parameters
        ----------
        x : numpy.ndarray
            State at the start of the step, rad and rad/s.
        slope : float
            Slope angle ``gamma``, rad.

        Returns
        -------
        str or None
            ``"knee_hyperextension"`` when the knee starts at rest at full extension and its free
            dynamics push it further; ``"swing_foot_into_ground"`` when the swing foot starts on the slope
            moving into it; None otherwise.
        """
        n = self.n_q
        k, dk = x[2] - x[1], x[n + 2] - x[n + 1]
        if abs(k) <= EXTENDED_TOL and abs(dk) <= EXTENDED_TOL:
            a = self.acceleration(x[:n], x[n:])
            if a[2] - a[1] < 0.0:
                return "knee_hyperextension"
        if abs(self.swing_foot_height(x, slope)) <= EXTENDED_TOL:
            eps = 1e-7  # s: the foot height's rate by a central difference along the velocity
            hp = self.swing_foot_height(x + eps * np.concatenate([x[n:], np.zeros(n)]), slope)
            hm = self.swing_foot_height(x - eps * np.concatenate([x[n:], np.zeros(n)]), slope)
            if (hp - hm) / (2 * eps) < -EXTENDED_TOL:
                return "swing_foot_into_ground"
        return None

    def relabel(self, x: np.ndarray) -> np.ndarray:
        """The old stance leg (straight) becomes the swing leg, thigh and shank along it:
        ``(th1, th2, th3) <- (th2, th1, th1)``, rates alike.

        Parameters
        ----------
        x : numpy.ndarray
            Post-impact state in the old labels, rad and rad/s.

        Returns
        -------
        numpy.ndarray
            The state in the new labels.
        """
        # the old stance leg (straight) becomes the swing leg: thigh and shank along it
        return x[[1, 0, 0, 4, 3, 3]]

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

    def seed_box(self, slope: float) -> tuple[np.ndarray, np.ndarray]:
        """Seeds: stance leg behind the vertical, rolling forward (:meth:`gait_seeds` straightens the knee).

        Parameters
        ----------
        slope : float
            Slope angle, rad (the box does not depend on it).

        Returns
        -------
        tuple of numpy.ndarray
            ``(low, high)``, rad and rad/s.
        """
        lo = np.array([-0.30, 0.0, 0.0, 0.6, -0.6, 0.0])
        hi = np.array([-0.10, 0.0, 0.0, 1.6, 0.4, 0.0])
        return lo, hi

    def gait_seeds(self, slope: float, n: int = 64) -> np.ndarray:
        """Seeds on the section with the swing knee straight (``th3 = th2``, ``dth3 = dth2``), as every
        state after heel strike.

        Parameters
        ----------
        slope : float
            Slope angle ``gamma``, rad.
        n : int
            Number of seeds.

        Returns
        -------
        numpy.ndarray
            ``(n, 6)`` states, rad and rad/s.
        """
        seeds = super().gait_seeds(slope, n)
        seeds[:, 2] = seeds[:, 1]
        seeds[:, 5] = seeds[:, 4]
        return seeds

    def is_upright(self, x: np.ndarray) -> bool:
        """A forward walking gait: the new stance leg behind the vertical, rolling forward.

        Parameters
        ----------
        x : numpy.ndarray
            State on the section, rad and rad/s.

        Returns
        -------
        bool
            ``th1 < 0`` and ``dth1 > 0``.
        """
        return bool(x[0] < 0.0 and x[3] > 0.0)

    def total_mass(self) -> float:
        """``m_h + 2 (m_t + m_s)``, kg.

        Returns
        -------
        float
            Total mass, kg.
        """
        p = self.params
        return p.m_h + 2.0 * (p.m_t + p.m_s)

    def gravity(self) -> float:
        """The parameter ``g``.

        Returns
        -------
        float
            g, m/s^2.
        """
        return self.params.g


def knee_angle(x, slope):
    """``th3 - th2``: the swing knee's flexion (0 at full extension, > 0 flexed).

    Parameters
    ----------
    x : array_like
        State, rad.
    slope : float
        Slope angle, rad (unused).

    Returns
    -------
    float or sympy.Expr
        The knee angle, rad.
    """
    return x[2] - x[1]


__all__ = ["KneedWalker", "KneedWalkerParams", "KNEE_LOCK", "knee_angle"]
