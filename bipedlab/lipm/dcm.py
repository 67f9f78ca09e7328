"""Divergent component of motion (DCM) of the LIPM: its dynamics and the periodic gait's offsets.

DCM (Englsberger et al. 2015; the instantaneous capture point of Pratt et al. 2006). For the LIPM
``c'' = omega^2 (c - p)`` with ``omega = sqrt(g / z_c)`` and ZMP ``p``, the DCM

    xi = c + c' / omega

obeys the first-order, unstable ``xi' = omega (xi - p)``, while the CoM follows it stably,
``c' = omega (xi - c)``. With the ZMP held at ``p`` for a step (single support on an ankle) the DCM
moves on the ray from ``p``:

    xi(t) = p + (xi(0) - p) e^{omega t}                                        (1)

Nominal offsets (Khadiv et al. 2016, "Step timing adjustment: a step toward generating robust
gaits"). In a periodic gait of step duration T and sigma = e^{omega T}, let step n move the ZMP
from the stance foot u_n to u_{n+1} = u_n + d_n and let b_n = xi(T) - u_{n+1} be the DCM offset at
the end of step n. (1) gives b_n + d_n = sigma b_{n-1}. Splitting the steps into a constant part
d_m (the walking displacement) and a part d_a that alternates in sign (the step width), the
2-periodic solution is

    b = d_m / (sigma - 1) - d_a / (sigma + 1)                                  (2)

The walking controller (:mod:`bipedlab.lipm.walking_controller`) plans its reference DCM with (1)
over segments of a ZMP plan and its periodic tail with (2).
"""

from __future__ import annotations

import math

import numpy as np

from bipedlab.errors import check_range
from bipedlab.lipm.pendulum import GRAVITY


def natural_frequency(com_height: float, gravity: float = GRAVITY) -> float:
    """omega = sqrt(g / z_c), 1/s.

    Parameters
    ----------
    com_height : float
        z_c, m (> 0).
    gravity : float
        g, m/s^2.

    Returns
    -------
    float
        omega, 1/s.
    """
    z = check_range("com_height", com_height, 0.0, None, low_open=True, unit="m")
    return math.sqrt(gravity / z)


def dcm(com, com_velocity, omega: float) -> np.ndarray:
    """xi = c + c' / omega, m (arrays broadcast per horizontal axis).

    Parameters
    ----------
    com : array_like
        CoM position, m.
    com_velocity : array_like
        CoM velocity, m/s.
    omega : float
        1/s.

    Returns
    -------
    numpy.ndarray
        xi, m, of the broadcast shape of ``com`` and ``com_velocity``.
    """
    return np.asarray(com, dtype=float) + np.asarray(com_velocity, dtype=float) / omega


def dcm_after(t, xi0, zmp, omega: float) -> np.ndarray:
    """The DCM ``t`` seconds later with the ZMP held at ``zmp``: eq. (1), m.

    Parameters
    ----------
    t : array_like
        s (may be negative: backward in time).
    xi0 : array_like
        (..., 2) DCM now, m.
    zmp : array_like
        (..., 2) ZMP, m.
    omega : float
        1/s.

    Returns
    -------
    numpy.ndarray
        (..., 2) ``zmp + (xi0 - zmp) e^{omega t}``, m.
    """
    p = np.asarray(zmp, dtype=float)
    growth = np.exp(omega * np.asarray(t, dtype=float))
    return p + (np.asarray(xi0, dtype=float) - p) * np.asarray(growth)[..., None]


def nominal_offset(mean_step, alternating_step, duration: float, omega: float) -> np.ndarray:
    """End-of-step DCM offset b of the periodic gait, eq. (2), m.

    Parameters
    ----------
    mean_step : array_like
        (2,) the constant part of each step's displacement (walking speed x step time), m.
    alternating_step : array_like
        (2,) the part that changes sign every step (the width), for *this* step, m.
    duration : float
        Step duration T, s.
    omega : float
        1/s.

    Returns
    -------
    numpy.ndarray
        (2,) b = xi(T) - u_next, m. For the mean part alone (``sigma - 1`` -> 0 as T -> 0) a zero
        mean step gives zero.
    """
    sigma = math.exp(omega * duration)
    return np.asarray(mean_step, dtype=float) / (sigma - 1.0) - np.asarray(
        alternating_step, dtype=float
    ) / (sigma + 1.0)


__all__ = [
    "dcm",
    "dcm_after",
    "natural_frequency",
    "nominal_offset",
]
