"""Divergent component of motion (DCM) of the LIPM, and step location + timing adjustment.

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

Step adjustment (Khadiv 2016, Griffin 2017). During single support on ``p``, at elapsed time ``t``,
with the measured DCM ``xi``, the next footstep ``u``, the step duration through
``tau = e^{omega T}`` and the end offset ``b`` satisfy, by (1),

    u + b = p + (xi - p) e^{-omega t} tau                                      (3)

linear in (u, tau, b). Minimizing::

    a_u e_x^2 + a_v e_y^2 + a_t (tau - tau_nom)^2 + a_b |b - b_nom|^2

(``e = u - u_nom`` in the stance foot's frame: the forward and sideways step errors may weigh
differently) under (3), a box on u in the stance foot's frame (the step limits) and bounds on T
is a 3-variable box-constrained convex QP once b is eliminated: :func:`adjust_step` solves it
exactly by enumerating its 27 active sets (lower / upper / free per variable; the first that
meets the KKT conditions), which is cheaper at this size than calling a QP library every control
tick and needs no tolerance. ``a_b`` large keeps the DCM on its nominal path (the step takes the
error); ``a_u`` large keeps the footstep (the timing and the offset take it); ``a_v > a_u`` keeps
the width while the forward step still catches the DCM.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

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


@dataclass(frozen=True)
class StepAdjustment:
    """The result of :func:`adjust_step`.

    Attributes
    ----------
    position : numpy.ndarray
        (2,) next footstep u (ZMP of the next step), world frame, m.
    duration : float
        Step duration T from the start of the step, s.
    offset : numpy.ndarray
        (2,) DCM offset b = xi(T) - u at the end of the step, m.
    cost : float
        Value of the QP's objective.
    clipped : bool
        Whether a bound is active (the step or the timing is at a limit).
    """

    position: np.ndarray
    duration: float
    offset: np.ndarray
    cost: float
    clipped: bool


@dataclass(frozen=True)
class AdjustmentWeights:
    """Weights of the step-adjustment QP (see the module docstring).

    Attributes
    ----------
    step : float
        a_u, on the step's forward error (u - u_nom)_x^2 in the stance frame (1/m^2).
    step_lateral : float | None
        On the sideways error (u - u_nom)_y^2 (1/m^2); ``None``: ``step``.
    timing : float
        a_t, on (tau - tau_nom)^2 (tau = e^{omega T}, dimensionless).
    offset : float
        a_b, on |b - b_nom|^2 (1/m^2).
    """

    step: float = 1.0
    timing: float = 2e-3
    offset: float = 20.0
    step_lateral: float | None = None


_ACTIVE_SETS = sorted(
    (np.array(s) for s in itertools.product((0, -1, 1), repeat=3)),
    key=lambda s: int(np.count_nonzero(s)),
)
"""The 27 active sets (-1 lower bound, 0 free, +1 upper bound) of (u_x, u_y, tau), fewest first."""


def adjust_step(
    xi,
    zmp,
    elapsed: float,
    omega: float,
    nominal_position,
    nominal_duration: float,
    nominal_offset_,
    *,
    heading: float = 0.0,
    step_box=None,
    duration_bounds: tuple[float, float] | None = None,
    weights: AdjustmentWeights = AdjustmentWeights(),
) -> StepAdjustment:
    """Next footstep and step duration from the measured DCM (the QP of the module docstring).

    Parameters
    ----------
    xi : array_like
        (2,) measured DCM, m.
    zmp : array_like
        (2,) the stance foot's ZMP p, m.
    elapsed : float
        Time since the step began, s.
    omega : float
        1/s.
    nominal_position : array_like
        (2,) u_nom, m.
    nominal_duration : float
        T_nom, s.
    nominal_offset_ : array_like
        (2,) b_nom, m.
    heading : float
        Yaw of the stance foot's frame in which ``step_box`` is given, rad.
    step_box : array_like, optional
        ((x_lo, y_lo), (x_hi, y_hi)): u - p in the stance frame must lie in it, m. Default: free.
    duration_bounds : (float, float), optional
        (T_lo, T_hi), s; default: T fixed at ``nominal_duration``.
    weights : AdjustmentWeights

    Returns
    -------
    StepAdjustment
    """
    p = np.asarray(zmp, dtype=float)
    c, s = math.cos(heading), math.sin(heading)
    rot = np.array([[c, -s], [s, c]])
    # Everything in the stance frame, origin at p.
    q = rot.T @ (np.asarray(xi, dtype=float) - p) * math.exp(-omega * elapsed)
    un = rot.T @ (np.asarray(nominal_position, dtype=float) - p)
    bn = rot.T @ np.asarray(nominal_offset_, dtype=float)
    tau_n = math.exp(omega * nominal_duration)
    if duration_bounds is None:
        t_lo = t_hi = tau_n
    else:
        t_lo, t_hi = (math.exp(omega * d) for d in duration_bounds)
    big = 1e9
    lo = np.array([-big, -big, t_lo])
    hi = np.array([big, big, t_hi])
    if step_box is not None:
        box = np.asarray(step_box, dtype=float)
        lo[:2], hi[:2] = box[0], box[1]
    # Residuals A z - r with z = (u_x, u_y, tau): sqrt(a_u)(u - un), sqrt(a_t)(tau - tau_n),
    # sqrt(a_b)(q tau - u - bn) (= b - bn by eq. 3).
    lateral = weights.step if weights.step_lateral is None else weights.step_lateral
    wu, wv, wt, wb = (math.sqrt(w) for w in (weights.step, lateral, weights.timing, weights.offset))
    a = np.array([[wu, 0, 0], [0, wv, 0], [0, 0, wt], [-wb, 0, wb * q[0]], [0, -wb, wb * q[1]]])
    r = np.array([wu * un[0], wv * un[1], wt * tau_n, wb * bn[0], wb * bn[1]])
    h = a.T @ a
    g = a.T @ r
    best = None
    # Active sets with the fewest active bounds first; the first point that is feasible and meets
    # the KKT sign conditions is the optimum (the problem is strictly convex).
    for active in _ACTIVE_SETS:
        free = active == 0
        z = np.where(active < 0, lo, np.where(active > 0, hi, 0.0))
        if np.any(np.abs(z[~free]) >= big):
            continue
        if free.any():
            fixed = ~free
            rhs = g[free] - h[free][:, fixed] @ z[fixed]
            z[free] = np.linalg.solve(h[free][:, free], rhs)
        if np.any(z < lo - 1e-12) or np.any(z > hi + 1e-12):
            continue
        grad = h @ z - g
        if np.all(grad[active < 0] >= -1e-9) and np.all(grad[active > 0] <= 1e-9):
            best = z
            break
    res = a @ best - r
    best_cost = float(res @ res)
    u_local, tau = best[:2], float(best[2])
    offset_local = q * tau - u_local
    clipped = bool(
        np.any(np.isclose(best[:2], lo[:2], atol=1e-12) | np.isclose(best[:2], hi[:2], atol=1e-12))
        or (
            duration_bounds is not None
            and t_hi > t_lo
            and (math.isclose(tau, t_lo) or math.isclose(tau, t_hi))
        )
    )
    return StepAdjustment(
        p + rot @ u_local, math.log(tau) / omega, rot @ offset_local, best_cost, clipped
    )


__all__ = [
    "AdjustmentWeights",
    "StepAdjustment",
    "adjust_step",
    "dcm",
    "dcm_after",
    "natural_frequency",
    "nominal_offset",
]
