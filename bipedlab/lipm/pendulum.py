"""The 3D linear inverted pendulum (3D-LIPM) in closed form (paper 002, eqs. 9-15).

The CoM of mass m moves at a constant height z_c above the ground with zero ankle torque, so each
horizontal axis obeys (eq. 10)

    x'' = (g / z_c) (x - p),

where p is the ZMP (the support ankle in single support: the paper puts the origin there, p = 0). With
T_c = sqrt(z_c / g) the solution over a phase is eqs. 11-12. This module generalises them slightly: the
ZMP may move *linearly* in time during a phase, p(t) = p0 + r t (double support), and then
e = x - p still obeys e'' = e / T_c^2 because p'' = 0, so the same cosh/sinh solution applies to e.

Frames. bipedlab uses x forward, y left, z up (ROS/MuJoCo); the paper uses x lateral, y forward.
Every function here works per horizontal axis (arrays broadcast), so the mapping only matters where a
formula names an axis: :func:`walking_primitive` takes the paper's half step length ``y`` and half step
width ``x`` and returns bipedlab-frame vectors ``(forward, left)``. The paper's lateral axis points to
the robot's right, so paper ``(x, y)`` = bipedlab ``(-y, x)``.

Boundedness. A chain of phases is planned with the divergent component of motion (DCM, the
instantaneous capture point) xi = x + T_c x', which obeys xi' = (xi - p) / T_c: it is integrated
*backward* from where the walk must end at rest (stable that way) while the CoM is integrated *forward*
(x' = (xi - x) / T_c is stable that way), so long walks carry no round-off growth.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from bipedlab.errors import check_range

GRAVITY = 9.81
"""Gravitational acceleration g, m/s^2."""


def time_constant(com_height: float, gravity: float = GRAVITY) -> float:
    """The pendulum time constant T_c = sqrt(z_c / g), s.

    Parameters
    ----------
    com_height : float
        CoM height z_c above the ground (the support ankle plane), m; > 0.
    gravity : float
        g, m/s^2; > 0.

    Returns
    -------
    float
        T_c, s.

    Raises
    ------
    ParameterError
        If ``com_height`` or ``gravity`` is not a positive finite number.
    """
    z = check_range("com_height", com_height, 0.0, None, low_open=True, unit="m")
    g = check_range("gravity", gravity, 0.0, None, low_open=True, unit="m/s^2")
    return float(np.sqrt(z / g))


def lipm_state(t, x0, v0, tc: float, zmp=0.0, zmp_rate=0.0) -> tuple[np.ndarray, np.ndarray]:
    """CoM position and velocity after ``t`` seconds of one support phase (eqs. 11-12).

    With the ZMP at the origin (``zmp = zmp_rate = 0``) this is exactly the paper's

        x(t)  = x(0) cosh(t/T_c) + T_c x'(0) sinh(t/T_c)
        x'(t) = x(0)/T_c sinh(t/T_c) + x'(0) cosh(t/T_c);

    for a ZMP moving as p(t) = zmp + zmp_rate t it is applied to e = x - p (e'' = e / T_c^2).

    Parameters
    ----------
    t : array_like
        Time since the start of the phase, s.
    x0, v0 : array_like
        CoM position (m) and velocity (m/s) at t = 0, per horizontal axis (broadcast with ``t``).
    tc : float
        T_c, s.
    zmp, zmp_rate : array_like
        ZMP at t = 0 (m) and its rate (m/s).

    Returns
    -------
    x, v : numpy.ndarray
        Position (m) and velocity (m/s) at ``t``.
    """
    t = np.asarray(t, dtype=float)
    p0 = np.asarray(zmp, dtype=float)
    r = np.asarray(zmp_rate, dtype=float)
    e0 = np.asarray(x0, dtype=float) - p0
    de0 = np.asarray(v0, dtype=float) - r
    ch, sh = np.cosh(t / tc), np.sinh(t / tc)
    x = p0 + r * t + e0 * ch + tc * de0 * sh
    v = r + e0 * sh / tc + de0 * ch
    return x, v


def transition_matrix(duration: float, tc: float) -> np.ndarray:
    """The 2x2 map of ``(x, x')`` over a phase with the ZMP at the origin (eqs. 11-12).

    Parameters
    ----------
    duration : float
        Phase duration T, s.
    tc : float
        T_c, s.

    Returns
    -------
    numpy.ndarray
        ``[[C, T_c S], [S / T_c, C]]`` with C = cosh(T/T_c), S = sinh(T/T_c): ``(x, x')`` at the end
        is this matrix times ``(x, x')`` at the start (m, m/s).
    """
    c, s = np.cosh(duration / tc), np.sinh(duration / tc)
    return np.array([[c, tc * s], [s / tc, c]])


def orbital_energy(x, v, tc: float) -> np.ndarray:
    """The LIPM's conserved orbital energy per unit mass, E = x'^2 / 2 - g / (2 z_c) x^2.

    E > 0: the CoM passes over the ankle; E < 0: it falls back; E = 0: it comes to rest exactly
    above it.

    Parameters
    ----------
    x : array_like
        CoM position measured from the ZMP, m.
    v : array_like
        CoM velocity, m/s.
    tc : float
        T_c, s (g / z_c = 1 / T_c^2).

    Returns
    -------
    numpy.ndarray
        E, J/kg (m^2/s^2), shape of ``x`` and ``v`` broadcast.
    """
    x = np.asarray(x, dtype=float)
    v = np.asarray(v, dtype=float)
    return 0.5 * v * v - 0.5 * x * x / (tc * tc)


@dataclass(frozen=True)
class Primitive:
    """One walking primitive (paper section 3.2) relative to its support ankle, bipedlab frame.

    Attributes
    ----------
    start_position, end_position : numpy.ndarray
        CoM ``(forward, left)`` at the start and end of single support, relative to the ankle, m.
    start_velocity, end_velocity : numpy.ndarray
        CoM velocity ``(forward, left)`` at the start and end, m/s.
    """

    start_position: np.ndarray
    start_velocity: np.ndarray
    end_position: np.ndarray
    end_velocity: np.ndarray


def _rotation(theta: float) -> np.ndarray:
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[c, -s], [s, c]])


def walking_primitive(
    n: int,
    half_length: float,
    half_width: float,
    single_support: float,
    tc: float,
    heading: float = 0.0,
) -> Primitive:
    """The paper's symmetric walking primitive of step ``n`` (eqs. 13-15).

    Step n runs from ((-1)^(n+1) x, -y) to ((-1)^(n+1) x, y) relative to the support ankle (paper
    frame) and ends with (eq. 13)

        v_x = (-1)^(n+1) x (C - 1) / (T_c S),   v_y = y (C + 1) / (T_c S),
        C = cosh(T_s / T_c),  S = sinh(T_s / T_c).

    By symmetry it starts with the lateral velocity reversed and the same forward velocity. Turning by
    ``heading`` rotates the end position and velocity (eqs. 14-15). The paper prints the rotation as
    [[cos, sin], [-sin, cos]] in its (x lateral, y forward) frame; in bipedlab's (forward, left) frame
    with yaw positive to the left it is the ordinary counter-clockwise rotation.

    Parameters
    ----------
    n : int
        Step number (1-based); odd n puts the CoM on the paper's +x side of the ankle (its right,
        bipedlab's -y), i.e. the support foot is the left one.
    half_length : float
        y: half the step length, m.
    half_width : float
        x: half the step width, m.
    single_support : float
        T_s, s.
    tc : float
        T_c, s.
    heading : float
        Turn angle theta of this step, rad (eqs. 14-15).

    Returns
    -------
    Primitive
        CoM positions (m) and velocities (m/s) at the start and end of the single support, relative
        to the support ankle, bipedlab frame ``(forward, left)``.
    """
    c, s = np.cosh(single_support / tc), np.sinh(single_support / tc)
    sign = (-1.0) ** (n + 1)
    vx = sign * half_width * (c - 1.0) / (tc * s)  # eq. 13, paper lateral
    vy = half_length * (c + 1.0) / (tc * s)  # eq. 13, paper forward
    rot = _rotation(heading)  # eqs. 14-15

    def to_ours(lateral: float, forward: float) -> np.ndarray:
        return rot @ np.array([forward, -lateral])

    return Primitive(
        start_position=to_ours(sign * half_width, -half_length),
        start_velocity=to_ours(-vx, vy),
        end_position=to_ours(sign * half_width, half_length),
        end_velocity=to_ours(vx, vy),
    )


# ---------------------------------------------------------------------------------------------------
# Chains of phases with a piecewise-linear ZMP (the pattern generator's CoM)
# ---------------------------------------------------------------------------------------------------


def dcm_backward(
    durations: np.ndarray,
    zmp_start: np.ndarray,
    zmp_end: np.ndarray,
    dcm_end: np.ndarray,
    tc: float,
) -> np.ndarray:
    """The DCM at every phase boundary, integrated backward from its final value.

    Over a phase of duration T with the ZMP moving linearly from p0 to p1 (rate r = (p1 - p0) / T),
    xi' = (xi - p) / T_c gives xi(0) = p0 + T_c r + (xi(T) - p1 - T_c r) exp(-T / T_c).

    Parameters
    ----------
    durations : numpy.ndarray
        (m,) phase durations, s (> 0).
    zmp_start, zmp_end : numpy.ndarray
        (m, k) ZMP at the start and end of each phase, m.
    dcm_end : numpy.ndarray
        (k,) DCM at the end of the last phase, m (the final ZMP for a walk that ends at rest).
    tc : float
        T_c, s.

    Returns
    -------
    numpy.ndarray
        (m + 1, k) DCM at the start of each phase and at the end, m.
    """
    m = len(durations)
    decay = np.exp(-np.asarray(durations, dtype=float) / tc)
    rate_term = tc * (zmp_end - zmp_start) / np.asarray(durations, dtype=float)[:, None]
    a = (zmp_start + rate_term - (zmp_end + rate_term) * decay[:, None]).tolist()
    b = decay.tolist()
    xi = [list(np.broadcast_to(np.asarray(dcm_end, dtype=float), np.shape(zmp_end[0])))]
    for k in range(m - 1, -1, -1):  # xi[k] = a[k] + b[k] xi[k+1]: plain floats, ~1 us a phase
        nxt = xi[-1]
        xi.append([ak + b[k] * xk for ak, xk in zip(a[k], nxt)])
    xi = np.array(xi[::-1])
    return xi


def start_zmp_from_rest(
    duration: float, zmp_end: np.ndarray, dcm_end: np.ndarray, com0: np.ndarray, tc: float
) -> np.ndarray:
    """The ZMP at the start of a first phase that leaves the CoM at rest at ``com0``.

    At rest the DCM equals the CoM, so the first phase's DCM must start at ``com0``: with the ZMP
    ramping from the unknown p0 to ``zmp_end`` over ``duration`` this is linear in p0 (see
    :func:`dcm_backward`): p0 (1 - k) + p1 k + (xi(T) - p1) exp(-T/T_c) = x0,
    k = T_c (1 - exp(-T/T_c)) / T.

    Parameters
    ----------
    duration : float
        T, the first phase's duration, s (> 0).
    zmp_end : numpy.ndarray
        (k,) ZMP p1 at the end of the first phase, m.
    dcm_end : numpy.ndarray
        (k,) DCM xi(T) at the end of the first phase, m.
    com0 : numpy.ndarray
        (k,) CoM at rest at the start, m.
    tc : float
        T_c, s.

    Returns
    -------
    numpy.ndarray
        (k,) the starting ZMP p0, m.
    """
    decay = np.exp(-duration / tc)
    k = tc * (1.0 - decay) / duration  # < 1 for every duration > 0
    return (com0 - zmp_end * k - (dcm_end - zmp_end) * decay) / (1.0 - k)


def com_forward(
    durations: np.ndarray,
    zmp_start: np.ndarray,
    zmp_end: np.ndarray,
    dcm: np.ndarray,
    com0: np.ndarray,
    tc: float,
) -> tuple[np.ndarray, np.ndarray]:
    """CoM position and velocity at every phase boundary, given the DCM there.

    The position is propagated forward with the closed form (stable that way); the velocity at each
    boundary comes from the DCM, x' = (xi - x) / T_c, so the divergent part never accumulates error.

    Parameters
    ----------
    durations : numpy.ndarray
        (m,) phase durations, s (> 0).
    zmp_start, zmp_end : numpy.ndarray
        (m, k) ZMP at the start and end of each phase (linear in between), m.
    dcm : numpy.ndarray
        (m + 1, k) DCM at the phase boundaries (from :func:`dcm_backward`), m.
    com0 : numpy.ndarray
        (k,) CoM at the start, m.
    tc : float
        T_c, s.

    Returns
    -------
    x, v : numpy.ndarray
        (m + 1, k) position (m) and velocity (m/s) at the phase boundaries.
    """
    m = len(durations)
    durations = np.asarray(durations, dtype=float)
    ch = np.cosh(durations / tc)[:, None]
    sh = np.sinh(durations / tc)[:, None]
    rate = (zmp_end - zmp_start) / durations[:, None]
    # lipm_state, inlined and rearranged as x[k+1] = alpha[k] + ch[k] x[k] + beta[k] (xi[k] - x[k]):
    alpha = (zmp_end - zmp_start * ch - tc * rate * sh).tolist()
    chl, shl, xil = ch[:, 0].tolist(), sh[:, 0].tolist(), np.asarray(dcm, dtype=float).tolist()
    rows = [list(np.asarray(com0, dtype=float))]
    for k in range(m):  # a recursion over phases: plain floats
        rows.append(
            [
                al + chl[k] * xk + shl[k] * (xik - xk)
                for al, xk, xik in zip(alpha[k], rows[-1], xil[k])
            ]
        )
    x = np.array(rows)
    return x, (dcm - x) / tc


def periodic_state(
    advance: np.ndarray, mirror: np.ndarray, single_support: float, double_support: float, tc: float
) -> tuple[np.ndarray, np.ndarray]:
    """The periodic (steady walking) CoM state at the start of single support, per axis.

    One period: single support with the ZMP at the support ankle (the origin) for T_s, then double
    support with the ZMP moving linearly to the next ankle at ``advance`` for T_d; the next period is
    expressed relative to the next ankle and multiplied by ``mirror`` (+1 forward, -1 lateral, whose
    sign alternates from foot to foot). With T_d = 0 this is the paper's primitive: position
    (-y, x) and velocity of eq. 13 (see :func:`walking_primitive`).

    Parameters
    ----------
    advance : numpy.ndarray
        (k,) position of the next ankle relative to the support ankle, m (step length, step width).
    mirror : numpy.ndarray
        (k,) +1 or -1 per axis.
    single_support, double_support : float
        T_s > 0 and T_d >= 0, s.
    tc : float
        T_c, s.

    Returns
    -------
    x, v : numpy.ndarray
        (k,) position relative to the support ankle (m) and velocity (m/s).
    """
    advance = np.asarray(advance, dtype=float)
    mirror = np.asarray(mirror, dtype=float)
    step_map = transition_matrix(double_support, tc) @ transition_matrix(single_support, tc)
    x = np.empty_like(advance)
    v = np.empty_like(advance)
    for axis in range(advance.size):  # each axis: a 2x2 affine fixed point z = mirror (M z + c)
        offset = np.array([-advance[axis], 0.0])
        if double_support > 0.0:  # the double-support ZMP ramp's response from rest at the ankle
            rate = advance[axis] / double_support
            offset += np.array(lipm_state(double_support, 0.0, 0.0, tc, 0.0, rate))
        z = np.linalg.solve(np.eye(2) - mirror[axis] * step_map, mirror[axis] * offset)
        x[axis], v[axis] = z
    return x, v


def sample_phases(
    t: np.ndarray,
    phase_start: np.ndarray,
    durations: np.ndarray,
    zmp_start: np.ndarray,
    zmp_end: np.ndarray,
    x: np.ndarray,
    v: np.ndarray,
    tc: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Sample a chain of phases at times ``t`` in closed form, all samples at once.

    Parameters
    ----------
    t : numpy.ndarray
        (n,) sample times, s, within [phase_start[0], phase_start[-1] + durations[-1]].
    phase_start : numpy.ndarray
        (m,) start time of each phase, s.
    durations, zmp_start, zmp_end : numpy.ndarray
        As in :func:`dcm_backward`.
    x, v : numpy.ndarray
        (m + 1, k) CoM state at the phase boundaries (from :func:`com_forward`).
    tc : float
        T_c, s.

    Returns
    -------
    com, com_velocity, com_acceleration, zmp : numpy.ndarray
        (n, k) each: m, m/s, m/s^2, m.
    phase : numpy.ndarray
        (n,) index of the phase each sample falls in.
    """
    phase = np.clip(np.searchsorted(phase_start, t, side="right") - 1, 0, len(durations) - 1)
    tau = t - phase_start[phase]
    rate = (zmp_end - zmp_start) / durations[:, None]
    p0, r = zmp_start[phase], rate[phase]
    tau_col = tau[:, None]
    com, vel = lipm_state(tau_col, x[phase], v[phase], tc, p0, r)
    zmp = p0 + r * tau_col
    acc = (com - zmp) / (tc * tc)  # eq. 10
    return com, vel, acc, zmp, phase


@dataclass(frozen=True)
class ChainSolution:
    """CoM and DCM at the boundaries of a chain of phases that starts and ends at rest.

    Attributes
    ----------
    zmp_start, zmp_end : numpy.ndarray
        (m, k) ZMP at the start and end of each phase, m (``zmp_start[0]`` solved).
    dcm, com, com_velocity : numpy.ndarray
        (m + 1, k) DCM (m), CoM position (m) and velocity (m/s) at the phase boundaries.
    """

    zmp_start: np.ndarray
    zmp_end: np.ndarray
    dcm: np.ndarray
    com: np.ndarray
    com_velocity: np.ndarray


def solve_chain(
    durations: np.ndarray, zmp_start: np.ndarray, zmp_end: np.ndarray, com0: np.ndarray, tc: float
) -> ChainSolution:
    """Plan the CoM over phases with given ZMPs, from rest at ``com0`` to rest at the last ZMP.

    The DCM is integrated backward from ``zmp_end[-1]`` (:func:`dcm_backward`); the first phase's
    starting ZMP (``zmp_start[0]`` is ignored) is then solved so that the walk starts at rest
    (:func:`start_zmp_from_rest`), and the CoM is integrated forward (:func:`com_forward`). Position
    and velocity are continuous at every boundary by construction.

    Parameters
    ----------
    durations : numpy.ndarray
        (m,) phase durations, s; the first phase must be a double support (its ZMP is free).
    zmp_start, zmp_end : numpy.ndarray
        (m, k) ZMP at the start and end of each phase, m.
    com0 : numpy.ndarray
        (k,) initial CoM, at rest, m.
    tc : float
        T_c, s.

    Returns
    -------
    ChainSolution
        The ZMPs (with the solved start), and the DCM, CoM position and velocity at the (m + 1)
        phase boundaries, m and m/s.
    """
    durations = np.asarray(durations, dtype=float)
    zmp_end = np.asarray(zmp_end, dtype=float)
    zs = np.array(zmp_start, dtype=float)
    com0 = np.asarray(com0, dtype=float)
    tail = dcm_backward(durations[1:], zs[1:], zmp_end[1:], zmp_end[-1], tc)
    zs[0] = start_zmp_from_rest(durations[0], zmp_end[0], tail[0], com0, tc)
    dcm = np.vstack([com0[None], tail])
    com, vel = com_forward(durations, zs, zmp_end, dcm, com0, tc)
    return ChainSolution(zs, zmp_end, dcm, com, vel)
