"""The compass-gait biped of Goswami, Thuilot & Espiau (Int. J. Robot. Res. 17(12):1282, 1998).

Two kneeless legs of length ``l = a + b``, each a point mass ``m`` at ``a`` from its foot (``b`` from
the hip), and a hip point mass ``m_h``; nominal values of the paper: ``m = 5 kg``, ``m_h = 10 kg``,
``a = b = 0.5 m`` (``beta = m_h / m = 2``, ``mu = b / a = 1``), ``g = 9.81 m/s^2``.

Coordinates as for the torso walker's legs (from the vertical of the horizontal ground, clockwise
positive, walking toward +x down a slope ``gamma``): ``th1`` stance leg, ``th2`` swing leg. With the
stance foot at the origin: hip ``= l (sin th1, cos th1)``, swing foot ``= hip - l (sin th2, cos th2)``.
State ``(th1, th2, dth1, dth2)``. (The paper writes the state as (``theta_ns``, ``theta_s``, rates):
the same angles with its own sign convention; compare magnitudes.)

Heel strike is ``th1 + th2 = 2 gamma`` after mid-stance (the crossing while the legs pass each other is
scuffing, ignored); the jump is the plastic impact derived from the point masses, then the legs swap.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import sympy as sp

from bipedlab.params import param, validate
from bipedlab.passive.models.base import Guard, WalkerModel, hip_above_slope, standard_phase_guards
from bipedlab.passive.models.derivation import Definition, PointMass


@dataclass(frozen=True)
class CompassGaitParams:
    """Parameters of the compass gait (Goswami, Thuilot & Espiau 1998, nominal values).

    Attributes
    ----------
    m : float
        Point mass of each leg, kg.
    m_h : float
        Hip point mass, kg.
    a, b : float
        Foot to leg mass and leg mass to hip, m (leg length ``a + b``).
    g : float
        Gravitational acceleration, m/s^2.
    """

    m: float = param(5.0, "kg", "point mass of each leg", low=0.0, high=1e4, low_open=True)
    m_h: float = param(10.0, "kg", "hip point mass", low=0.0, high=1e4)
    a: float = param(0.5, "m", "foot to leg mass", low=0.0, high=10.0, low_open=True)
    b: float = param(0.5, "m", "leg mass to hip", low=0.0, high=10.0, low_open=True)
    g: float = param(
        9.81, "m/s^2", "gravitational acceleration", low=0.0, high=100.0, low_open=True
    )

    def __post_init__(self) -> None:
        validate(self)

    @property
    def leg_length(self) -> float:
        """``l = a + b``, m."""
        return self.a + self.b


class CompassGait(WalkerModel):
    """Goswami et al.'s passive compass gait. State ``(th1, th2, dth1, dth2)`` (rad, rad/s).

    ``th1`` stance leg, ``th2`` swing leg, both from the vertical of the horizontal ground,
    clockwise positive; walking toward +x down the slope. Section: ``th1 + th2 = 2 gamma``.

    Parameters
    ----------
    params : CompassGaitParams, optional
        Default: the paper's nominal values.
    **overrides : float
        Parameter values by field name.
    """

    name = "compass"
    Params = CompassGaitParams
    coordinate_names = ("th1", "th2")
    input_names = ()
    slope_range = (0.0, 0.3)
    reference_slope = 0.0523599  # 3 degrees
    section_normal = (1.0, 1.0, 0.0, 0.0)

    @classmethod
    def definition(cls) -> Definition:
        """Three point masses (stance leg, hip, swing leg) over the stance foot at the origin.

        Returns
        -------
        Definition
            Coordinates ``(th1, th2)``, parameters ``(m, m_h, a, b, g)``.
        """
        th1, th2 = sp.symbols("th1 th2", real=True)
        m, m_h, a, b, g = sp.symbols("m m_h a b g", positive=True)
        l = a + b
        hip = (l * sp.sin(th1), l * sp.cos(th1))
        return Definition(
            name=cls.name,
            q=(th1, th2),
            params=(m, m_h, a, b, g),
            gravity=g,
            masses=(
                PointMass("stance_leg", m, (a * sp.sin(th1), a * sp.cos(th1))),
                PointMass("hip", m_h, hip),
                PointMass("swing_leg", m, (hip[0] - b * sp.sin(th2), hip[1] - b * sp.cos(th2))),
            ),
            swing_foot=(hip[0] - l * sp.sin(th2), hip[1] - l * sp.cos(th2)),
            draw_points=(("stance_foot", (sp.Integer(0), sp.Integer(0))),),
        )

    def phase_guards(self) -> tuple[Guard, ...]:
        """Mid-stance, then heel strike ``th1 + th2 = 2 gamma`` (:func:`standard_phase_guards`).

        Returns
        -------
        tuple of Guard
            ``(mid_stance, heel_strike)``.
        """
        # Mid-stance first: th1 + th2 = 2 gamma also holds when the legs cross (scuffing, ignored).
        return standard_phase_guards()

    def fall_guards(self) -> tuple[Guard, ...]:
        """The hip reaching the slope.

        Returns
        -------
        tuple of Guard
            ``(hip_on_ground,)``.
        """
        return (Guard("hip_on_ground", hip_above_slope, -1),)

    def relabel(self, x: np.ndarray) -> np.ndarray:
        """Swap the legs: ``(th1, th2, dth1, dth2) -> (th2, th1, dth2, dth1)``.

        Parameters
        ----------
        x : numpy.ndarray
            Post-impact state in the old labels, rad and rad/s.

        Returns
        -------
        numpy.ndarray
            The state in the new labels.
        """
        return x[[1, 0, 3, 2]]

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
        """Seeds: the new stance leg behind the vertical, rolling forward; the swing leg moving either way.

        Parameters
        ----------
        slope : float
            Slope angle, rad (the box does not depend on it).

        Returns
        -------
        tuple of numpy.ndarray
            ``(low, high)``, rad and rad/s.
        """
        # the new stance leg behind the vertical, rolling forward; the swing leg moving back or forward
        lo = np.array([-0.45, 0.0, 0.3, -3.0])
        hi = np.array([-0.05, 0.0, 2.5, 1.0])
        return lo, hi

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
        return bool(x[0] < 0.0 and x[2] > 0.0)

    def total_mass(self) -> float:
        """``m_h + 2 m``, kg.

        Returns
        -------
        float
            Total mass, kg.
        """
        p = self.params
        return p.m_h + 2.0 * p.m

    def gravity(self) -> float:
        """The parameter ``g``.

        Returns
        -------
        float
            g, m/s^2.
        """
        return self.params.g
