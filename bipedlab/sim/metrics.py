"""What a simulated walk measured, defined once: the per-tick :class:`WalkTrace` and every metric.

Every walk, planned or on command, is a trace of the same columns (:func:`bipedlab.sim.engine.run`
records them). The metrics are functions of a trace:

* **velocity in the heading frame** (:func:`heading_velocity`): the CoM's displacement over a
  centred sliding window (two steps: the sway cancels over a left-right cycle), rotated into the
  torso's heading at the window's middle; a segment's mean velocity (:func:`mean_velocity`) is the
  mean of that series over the segment, the mean speed the mean of its norm;
* **CoP margin** (:func:`cop_margin`): in single support as measured (one foot on the ground,
  :data:`bipedlab.sim.sensing.CONTACT_LOAD`), the distance of that foot's centre of pressure inside
  its sole's rectangle, m (NaN otherwise);
* **saturation**: the share of ticks with a leg servo at its torque limit or a target the torque
  clip cut (:data:`bipedlab.sim.engine.SATURATED`);
* **foot slip** (:func:`foot_slip`): the largest slide of a foot from where it was first loaded
  while it stays on the ground;
* **distance** of a planned walk (:func:`midpoint_path_length`): the path of the midpoint between
  the feet, sampled in double support and at support exchanges.

The two reports, :class:`WalkReport` (a planned walk) and :class:`CommandWalkReport` (walking on
command), are built from a trace by :func:`planned_walk_report` and :func:`command_walk_report`.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import numpy as np

from bipedlab.spatial import tilt, wrap

EDGE = 0.005
"""Distance from the sole's edge within which the CoP counts as at the edge, m."""

AT_REST_SPEED = 0.05
"""CoM speed below which the robot stands still, m/s."""

__all__ = [
    "AT_REST_SPEED",
    "EDGE",
    "PUSH_RECOVERY",
    "CommandWalkReport",
    "Segment",
    "WalkReport",
    "WalkTrace",
    "command_walk_report",
    "cop_margin",
    "foot_slip",
    "heading_velocity",
    "limit_shares",
    "mean_velocity",
    "midpoint_path_length",
    "planned_walk_report",
]


@dataclass(frozen=True, eq=False)
class WalkTrace:
    """Measurements and the controller's reference at every control tick from t = 0 (n rows).

    Attributes
    ----------
    time : numpy.ndarray
        (n,) walk time, s.
    com, com_velocity : numpy.ndarray
        (n, 3) measured CoM, m, and its velocity, m/s.
    torso_rpy : numpy.ndarray
        (n, 3) torso roll, pitch, yaw (intrinsic z-y-x), rad.
    feet : numpy.ndarray
        (n, 2, 3) measured left and right ankle centres, m.
    feet_yaw : numpy.ndarray
        (n, 2) measured foot headings, rad.
    foot_force : numpy.ndarray
        (n, 2) normal force on the left and right sole, N.
    cop : numpy.ndarray
        (n, 2) centre of pressure of both soles, m (NaN without load).
    foot_cop : numpy.ndarray
        (n, 2, 2) each sole's own centre of pressure, m (NaN without load).
    support_measured : numpy.ndarray
        (n,) measured support (:func:`bipedlab.sim.sensing.support_code`).
    zmp_reference : numpy.ndarray
        (n, 2) the controller's ZMP, m.
    com_reference : numpy.ndarray
        (n, 3) the controller's CoM, m.
    support : numpy.ndarray
        (n,) the controller's planned support (+1 left, -1 right, 0 double).
    command : numpy.ndarray
        (n, 3) the velocity command in effect (vx, vy m/s, wz rad/s; zeros for a planned walk).
    torque_ratio : numpy.ndarray
        (n,) largest ``|torque| / limit`` over the leg servos.
    saturated, clipped, rate_limited : numpy.ndarray
        (n,) bool: a servo saturated or clipped; the clip cut a target; the controller slowed its
        targets to the servos' speed.
    joint_angles, joint_velocities, joint_reference, joint_torque : numpy.ndarray
        (n, 12) measured leg joint angles (rad), speeds (rad/s), the controller's targets (rad), the
        servo torques (N m), all in the pattern's joint order and convention.
    torque_limit : numpy.ndarray
        (12,) the leg servos' torque limits, N m.
    """

    time: np.ndarray
    com: np.ndarray
    com_velocity: np.ndarray
    torso_rpy: np.ndarray
    feet: np.ndarray
    feet_yaw: np.ndarray
    foot_force: np.ndarray
    cop: np.ndarray
    foot_cop: np.ndarray
    support_measured: np.ndarray
    zmp_reference: np.ndarray
    com_reference: np.ndarray
    support: np.ndarray
    command: np.ndarray
    torque_ratio: np.ndarray
    saturated: np.ndarray
    clipped: np.ndarray
    rate_limited: np.ndarray
    joint_angles: np.ndarray
    joint_velocities: np.ndarray
    joint_reference: np.ndarray
    joint_torque: np.ndarray
    torque_limit: np.ndarray

    @property
    def normal_force(self) -> np.ndarray:
        """(n,) total normal force of the sole contacts, N."""
        return self.foot_force.sum(axis=1)

    @property
    def tilt(self) -> np.ndarray:
        """(n,) angle between the torso's z axis and the vertical, rad."""
        return tilt(self.torso_rpy[:, 0], self.torso_rpy[:, 1])

    def window(self, t0: float, t1: float) -> np.ndarray:
        """Indices of the ticks with ``t0 <= time <= t1``."""
        return np.flatnonzero((self.time >= t0 - 1e-9) & (self.time <= t1 + 1e-9))


# ---------------------------------------------------------------------------------------------
# Metrics


def heading_velocity(time, com, yaw, window: float) -> tuple[np.ndarray, np.ndarray]:
    """Heading-frame velocity over a centred sliding window.

    Parameters
    ----------
    time : array_like
        (n,) s, increasing.
    com : array_like
        (n, >= 2) CoM position, world frame, m.
    yaw : array_like
        (n,) torso heading, rad (unwrapped here).
    window : float
        Window length, s; at least the data's span: the whole span as one window.

    Returns
    -------
    tuple[numpy.ndarray, numpy.ndarray]
        The times (m,) of the windows' centres that fit in the data, s, and their (m, 3) velocities:
        forward and leftward in the heading at the window's middle (m/s), and the turn rate (rad/s).
    """
    t = np.asarray(time, dtype=float)
    if len(t) < 2:
        return np.zeros(0), np.zeros((0, 3))
    c = np.asarray(com, dtype=float)[:, :2]
    h = np.unwrap(np.asarray(yaw, dtype=float))
    if window >= t[-1] - t[0] - 1e-9:
        # the whole span as one window (a window of the span's length centred on a sample would
        # fit only if a sample lay exactly in its middle)
        a, b, centres = np.array([0]), np.array([len(t) - 1]), np.array([0.5 * (t[0] + t[-1])])
    else:
        half = window / 2
        lo = np.searchsorted(t, t - half - 1e-9)
        hi = np.minimum(np.searchsorted(t, t + half + 1e-9, side="right") - 1, len(t) - 1)
        ok = (t - half >= t[0] - 1e-9) & (t + half <= t[-1] + 1e-9) & (hi > lo)
        a, b, centres = lo[ok], hi[ok], t[ok]
    span = t[b] - t[a]
    d = (c[b] - c[a]) / span[:, None]
    mid = 0.5 * (h[a] + h[b])
    cos, sin = np.cos(mid), np.sin(mid)
    v = np.column_stack([cos * d[:, 0] + sin * d[:, 1], -sin * d[:, 0] + cos * d[:, 1]])
    return centres, np.column_stack([v, (h[b] - h[a]) / span])


def mean_velocity(
    trace: WalkTrace, t0: float, t1: float, window: float
) -> tuple[tuple[float, float, float], np.ndarray]:
    """Mean heading-frame velocity over [t0, t1] and the speeds it is made of.

    The :func:`heading_velocity` series whose windows lie inside [t0, t1] (the whole span as one
    window when it is shorter than ``window``).

    Returns
    -------
    tuple
        (vx, vy, wz) in m/s, m/s, rad/s (NaN without data), and the (m,) horizontal speeds, m/s.
    """
    sel = trace.window(t0, t1)
    if len(sel) < 2:
        return (math.nan, math.nan, math.nan), np.zeros(0)
    _, v = heading_velocity(trace.time[sel], trace.com[sel], trace.torso_rpy[sel, 2], window)
    if not len(v):
        return (math.nan, math.nan, math.nan), np.zeros(0)
    mean = v.mean(axis=0)
    return (float(mean[0]), float(mean[1]), float(mean[2])), np.hypot(v[:, 0], v[:, 1])


def cop_margin(trace: WalkTrace, foot_length: float, foot_width: float, sole_center) -> np.ndarray:
    """Distance of the loaded foot's CoP inside its sole in measured single support, per tick, m.

    Positive inside, negative outside; NaN when not in single support (see the module docstring).

    Parameters
    ----------
    trace : WalkTrace
    foot_length, foot_width : float
        The sole rectangle, m.
    sole_center : (float, float)
        The left sole's centre relative to the ankle in the foot frame, m (mirrored for the right).

    Returns
    -------
    numpy.ndarray
        (n,) m.
    """
    out = np.full(len(trace.time), np.nan)
    for side, index in ((1, 0), (-1, 1)):
        rows = np.flatnonzero(trace.support_measured == side)
        if not len(rows):
            continue
        cop = trace.foot_cop[rows, index]
        yaw = trace.feet_yaw[rows, index]
        d = cop - trace.feet[rows, index, :2]
        c, s = np.cos(yaw), np.sin(yaw)
        lx = c * d[:, 0] + s * d[:, 1] - sole_center[0]
        ly = -s * d[:, 0] + c * d[:, 1] - side * sole_center[1]
        out[rows] = np.minimum(foot_length / 2 - np.abs(lx), foot_width / 2 - np.abs(ly))
    return out


def foot_slip(trace: WalkTrace) -> float:
    """Largest horizontal slide of a foot from where it was first loaded, while it stays on the
    ground (measured support), m."""
    worst = 0.0
    for side, index in ((1, 0), (-1, 1)):
        on = (trace.support_measured == side) | (trace.support_measured == 0)
        if not on.any():
            continue
        starts = np.flatnonzero(on & ~np.concatenate([[False], on[:-1]]))
        ends = np.flatnonzero(on & ~np.concatenate([on[1:], [False]]))
        for a, b in zip(starts, ends):
            d = trace.feet[a : b + 1, index, :2] - trace.feet[a, index, :2]
            worst = max(worst, float(np.max(np.hypot(d[:, 0], d[:, 1]))))
    return worst


def limit_shares(trace: WalkTrace, rows: np.ndarray, margin: np.ndarray) -> dict[str, float]:
    """Shares of the ticks ``rows`` that hit each limit.

    Returns
    -------
    dict
        ``servo speed`` (targets slowed to the servos' speed), ``servo torque`` (saturated), ``ZMP
        margin`` (of the single-support ticks, the CoP within :data:`EDGE` of the sole's edge); NaN
        without ticks.
    """
    if not len(rows):
        return {"servo speed": math.nan, "servo torque": math.nan, "ZMP margin": math.nan}
    m = margin[rows]
    single = np.isfinite(m)
    return {
        "servo speed": float(np.mean(trace.rate_limited[rows])),
        "servo torque": float(np.mean(trace.saturated[rows])),
        "ZMP margin": float(np.mean(m[single] < EDGE)) if single.any() else 0.0,
    }


def midpoint_path_length(feet: np.ndarray, support: np.ndarray) -> float:
    """Path length of the midpoint between the feet, sampled in double support and at every support
    exchange (so the swing foot's travel does not count), m.

    Parameters
    ----------
    feet : numpy.ndarray
        (n, 2, >= 2) left and right foot positions per tick, world frame, m.
    support : numpy.ndarray
        (n,) support code per tick (+1 left, -1 right, 0 double).
    """
    exchange = np.concatenate([[False], support[1:] != support[:-1]])
    mids = 0.5 * (feet[:, 0, :2] + feet[:, 1, :2])[(support == 0) | exchange]
    return float(np.sum(np.linalg.norm(np.diff(mids, axis=0), axis=1))) if len(mids) > 1 else 0.0


def _at_rest(trace: WalkTrace, span: float) -> bool:
    """Whether the CoM moved less than :data:`AT_REST_SPEED` on average over the last ``span`` s."""
    if len(trace.time) < 2:
        return False
    k = int(np.searchsorted(trace.time, trace.time[-1] - span))
    k = min(k, len(trace.time) - 2)
    dt = trace.time[-1] - trace.time[k]
    d = trace.com[-1, :2] - trace.com[k, :2]
    return bool(dt > 0 and math.hypot(d[0], d[1]) / dt < AT_REST_SPEED)


def _clean(v):
    if isinstance(v, float) and not math.isfinite(v):
        return None
    if isinstance(v, (tuple, list)):
        return [_clean(x) for x in v]
    return v


# ---------------------------------------------------------------------------------------------
# A planned walk


@dataclass(frozen=True, eq=False)
class WalkReport:
    """The outcome of :func:`bipedlab.sim.simulate_walk` (SI units; angles in degrees where named so).

    Attributes
    ----------
    robot : str
    model_source : str
        Where the MuJoCo model came from.
    feedback : bool
        Whether the stabilizer ran.
    push : str
        The push applied ("" for none).
    fell : bool
    fall_time : float | None
        Walk time of the fall, s.
    fall_reason : str
    standing_at_end : bool
        Not fallen and the CoM at rest (< :data:`AT_REST_SPEED`) over the last 0.1 s.
    distance : float
        Path length of the measured midpoint between the feet (:func:`midpoint_path_length` over the
        planned supports), m (the plan's is :attr:`bipedlab.lipm.pattern.WalkPattern.distance`).
    planned_distance : float
        m.
    duration : float
        Planned walking time, from standing to the ZMP at rest between the final feet, s.
    speed : float
        distance / duration, m/s.
    lateral_drift, forward_error : float
        Final position error of the midpoint between the feet, across (positive to the left) and
        along the planned final heading, m.
    heading_error_deg : float
        Final torso yaw minus planned final pelvis yaw, degrees.
    max_tilt_deg : float
        Largest torso tilt from vertical, degrees.
    max_foot_slip : float
        :func:`foot_slip`, m.
    cop_tracking_rms, cop_tracking_max : float
        RMS and largest distance between the measured CoP and the planned ZMP while walking and
        loaded (at least half the weight on the soles), each relative to its support point (the
        measured ankles / the planned footprints, weighted by the planned load share), m.
    min_cop_margin : float
        Smallest :func:`cop_margin` while walking, m.
    max_torque_ratio : float
        Largest ``|servo torque| / torque limit`` while walking (1: saturated).
    saturated_fraction : float
        Share of walking ticks with a leg servo saturated.
    sim_time, wall_time, real_time_factor : float
        Simulated time (settling and hold included), wall-clock time of the loop (s), their ratio.
    video : str
        The video written, ``"skipped: <why>"``, or ``""``.
    trace : WalkTrace
    """

    robot: str
    model_source: str
    feedback: bool
    push: str
    fell: bool
    fall_time: float | None
    fall_reason: str
    standing_at_end: bool
    distance: float
    planned_distance: float
    duration: float
    speed: float
    lateral_drift: float
    forward_error: float
    heading_error_deg: float
    max_tilt_deg: float
    max_foot_slip: float
    cop_tracking_rms: float
    cop_tracking_max: float
    min_cop_margin: float
    max_torque_ratio: float
    saturated_fraction: float
    sim_time: float
    wall_time: float
    real_time_factor: float
    video: str
    trace: WalkTrace = field(repr=False)

    def summary(self) -> dict:
        """The scalar fields as a JSON-ready dict (no trace; NaN becomes None)."""
        return {k: _clean(v) for k, v in asdict(self).items() if k != "trace"}


def planned_walk_report(
    run, *, robot, sim, track, planned_distance, feedback, push, walk_end=None
) -> WalkReport:
    """The :class:`WalkReport` of a planned walk's run.

    Parameters
    ----------
    run : bipedlab.sim.engine.Run
    robot : bipedlab.lipm.robots.Robot
    sim : bipedlab.sim.models.SimModel
    track : bipedlab.sim.track.ControlTrack
        The plan at the control ticks (its support points and final pose).
    planned_distance : float
        m.
    feedback : bool
        Walked by the walking controller (its reference ZMP, on the feet as they landed, is what
        the CoP tracks); open loop, the plan's ZMP relative to its support point is compared with
        the CoP relative to the measured one.
    push : TorsoPush or None
    walk_end : float, optional
        When the walk was over (the walking controller's: when it stood), s; default the plan's.
    """
    trace = run.trace
    duration = track.walk_end if walk_end is None else float(walk_end)
    walking = trace.time <= duration + 1e-9
    loaded = walking & (trace.normal_force > 0.5 * sim.mass * 9.81) & np.isfinite(trace.cop[:, 0])
    rows = np.flatnonzero(loaded)
    if feedback:
        err = np.linalg.norm(trace.cop[rows] - trace.zmp_reference[rows], axis=1)
    else:
        idx = np.minimum(np.arange(len(trace.time)), track.n_ticks - 1)
        share = track.left_share[idx[rows]][:, None]
        measured_support = share * trace.feet[rows, 0, :2] + (1 - share) * trace.feet[rows, 1, :2]
        err = np.linalg.norm(
            (trace.cop[rows] - measured_support)
            - (trace.zmp_reference[rows] - track.support_point(idx[rows])),
            axis=1,
        )
    end_mid = 0.5 * (trace.feet[-1, 0, :2] + trace.feet[-1, 1, :2])
    plan_mid = 0.5 * (track.left_foot[-1, :2] + track.right_foot[-1, :2])
    heading = track.pelvis_yaw[-1]
    c, s = math.cos(heading), math.sin(heading)
    d = end_mid - plan_mid
    distance = midpoint_path_length(trace.feet, trace.support)
    margin = cop_margin(trace, robot.foot_length, robot.foot_width, robot.sole_center)
    walk_margin = margin[walking]
    walk_margin = walk_margin[np.isfinite(walk_margin)]
    return WalkReport(
        robot=robot.name,
        model_source=sim.source,
        feedback=bool(feedback),
        push="" if push is None else push.describe(),
        fell=run.fell,
        fall_time=run.fall_time,
        fall_reason=run.fall_reason,
        standing_at_end=(not run.fell) and _at_rest(trace, 0.1),
        distance=distance,
        planned_distance=float(planned_distance),
        duration=duration,
        speed=distance / duration if duration > 0 else 0.0,
        lateral_drift=float(-s * d[0] + c * d[1]),
        forward_error=float(c * d[0] + s * d[1]),
        heading_error_deg=math.degrees(wrap(float(trace.torso_rpy[-1, 2]) - heading)),
        max_tilt_deg=math.degrees(float(np.max(trace.tilt))),
        max_foot_slip=foot_slip(trace),
        cop_tracking_rms=float(np.sqrt(np.mean(err**2))) if len(err) else math.nan,
        cop_tracking_max=float(err.max()) if len(err) else math.nan,
        min_cop_margin=float(walk_margin.min()) if len(walk_margin) else math.nan,
        max_torque_ratio=float(trace.torque_ratio[walking].max(initial=0.0)),
        saturated_fraction=float(np.mean(trace.saturated[walking])) if walking.any() else 0.0,
        sim_time=run.sim_time,
        wall_time=run.wall_time,
        real_time_factor=run.real_time_factor,
        video=run.video,
        trace=trace,
    )


# ---------------------------------------------------------------------------------------------
# A walk on command


PUSH_RECOVERY = 2.0
"""How long after a push's start a fall is the push's, s (a push survived has none in it)."""


@dataclass(frozen=True)
class Segment:
    """What one command row achieved (measured over its steady part).

    Attributes
    ----------
    start, end : float
        Row times, s.
    command : tuple[float, float, float]
        (vx, vy, wz), m/s and rad/s.
    mean_velocity : tuple[float, float, float]
        Achieved mean (vx, vy, wz) in the torso heading frame (:func:`mean_velocity`).
    mean_speed, peak_speed : float
        Mean and peak horizontal CoM speed of the sliding windows, m/s.
    tracking_error : float | None
        Largest of |achieved - commanded| / |commanded| over the linear velocity (as a vector) and
        the turn rate, among those commanded; ``None`` for a stop.
    measured_from : float
        Start of the steady part (after the acceleration limits and a window), s.
    """

    start: float
    end: float
    command: tuple[float, float, float]
    mean_velocity: tuple[float, float, float]
    mean_speed: float
    peak_speed: float
    tracking_error: float | None
    measured_from: float


@dataclass(frozen=True, eq=False)
class CommandWalkReport:
    """Outcome of :func:`bipedlab.sim.simulate_command_walk` (SI units; ``final_pose`` yaw in deg).

    ``summary()`` holds the keys scripts rely on: ``final_pose`` [x m, y m, yaw deg] (the measured
    midpoint of the ankles and torso heading), ``mean_speed`` (m/s, commanded part), ``turn_rate``
    (rad/s, commanded part), ``segments``, ``steps_adjusted``, ``min_cop_margin`` (m),
    ``saturated_fraction``, ``pushes_survived``, and ``limits`` (the shares of :func:`limit_shares`
    over the commanded part, or the last 0.5 s before a fall). ``controller_tick`` is the mean
    wall-clock time of one controller tick (its feedforward included), s.
    """

    robot: str
    model_source: str
    fell: bool
    fall_time: float | None
    fall_reason: str
    standing_at_end: bool
    final_pose: tuple[float, float, float]
    mean_speed: float
    turn_rate: float
    segments: tuple[Segment, ...]
    steps: int
    step_time: float
    steps_adjusted: int
    min_cop_margin: float
    saturated_fraction: float
    torque_clipped_fraction: float
    limits: dict
    pushes: int
    pushes_survived: int
    ik_failures: int
    sim_time: float
    wall_time: float
    real_time_factor: float
    controller_tick: float
    trace: WalkTrace = field(repr=False)

    def summary(self) -> dict:
        """JSON-ready scalars and segments (NaN as None), without the trace."""
        out = {k: getattr(self, k) for k in self.__dataclass_fields__ if k != "trace"}
        out["segments"] = [asdict(s) for s in self.segments]
        out["limits"] = dict(self.limits)
        return _jsonable(out)


def _jsonable(v):
    if isinstance(v, dict):
        return {k: _jsonable(x) for k, x in v.items()}
    if isinstance(v, (tuple, list)):
        return [_jsonable(x) for x in v]
    return _clean(v)


FAIL_WINDOW = 0.5
"""How far before a fall the limits are looked for, s."""


def command_walk_report(
    run,
    *,
    robot,
    sim,
    rows,
    end,
    window,
    max_accel,
    footsteps,
    steps_adjusted,
    ik_failures,
    step_time,
    rest_time,
) -> CommandWalkReport:
    """The :class:`CommandWalkReport` of a walk on command.

    Parameters
    ----------
    run : bipedlab.sim.engine.Run
    robot : Robot
    sim : SimModel
    rows : list[CommandRow]
        The command table, ending with a stop at ``end``.
    end : float
        When the last command (a stop) begins, s.
    window : float
        The velocity window (two steps), s.
    max_accel : (float, float, float)
        The command's acceleration limits (their ramp is not measured), m/s^2 and rad/s^2.
    footsteps : int
    steps_adjusted, ik_failures : int
    step_time : float
        The nominal step time, s.
    rest_time : float
        How long the CoM must have been at rest at the end to count as standing, s.
    """
    trace = run.trace
    t = trace.time
    accel = np.asarray(max_accel, dtype=float)
    segments = []
    previous = np.zeros(3)
    for r, nxt in zip(rows[:-1], rows[1:]):
        cmd = np.array([r.vx, r.vy, r.wz])
        ramp = float(np.max(np.abs(cmd - previous) / accel))
        previous = cmd
        start = r.time + ramp + window
        if nxt.time - start < window:  # a short row: its second half
            start = 0.5 * (r.time + nxt.time)
        last = min(nxt.time, t[-1]) if len(t) else r.time
        vel, speeds = mean_velocity(trace, start, last, window)
        error = None
        if not r.is_stop:
            errs = []
            lin = math.hypot(r.vx, r.vy)
            if lin > 0:
                errs.append(math.hypot(vel[0] - r.vx, vel[1] - r.vy) / lin)
            if r.wz != 0:
                errs.append(abs(vel[2] - r.wz) / abs(r.wz))
            error = max(errs) if all(math.isfinite(e) for e in errs) else math.nan
        segments.append(
            Segment(
                r.time,
                nxt.time,
                (r.vx, r.vy, r.wz),
                vel,
                float(speeds.mean()) if len(speeds) else math.nan,
                float(speeds.max()) if len(speeds) else math.nan,
                error,
                start,
            )
        )
    commanded = trace.window(0.0, end)
    margin = cop_margin(trace, robot.foot_length, robot.foot_width, robot.sole_center)
    if len(commanded) > 1:
        _, speeds = mean_velocity(trace, 0.0, min(end, t[-1]), window)
        mean_speed = float(speeds.mean()) if len(speeds) else math.nan
        yaw = np.unwrap(trace.torso_rpy[:, 2])
        last = commanded[-1]
        turn_rate = float((yaw[last] - yaw[0]) / max(t[last], 1e-9))
        saturated = float(np.mean(trace.saturated[commanded]))
        clipped = float(np.mean(trace.clipped[commanded]))
    else:
        mean_speed = turn_rate = saturated = clipped = math.nan
    examined = (
        trace.window(run.fall_time - FAIL_WINDOW, run.fall_time)
        if run.fell and run.fall_time is not None
        else commanded
    )
    finite = margin[np.isfinite(margin)]
    if len(t):
        mid = trace.feet[-1, :, :2].mean(axis=0)
        final = (float(mid[0]), float(mid[1]), math.degrees(float(trace.torso_rpy[-1, 2])))
    else:
        final = (math.nan, math.nan, math.nan)
    pushed = [s for s in run.push_starts if s is not None]
    # a push is survived when no fall follows it within PUSH_RECOVERY
    survived = sum(
        1
        for s in pushed
        if not run.fell or (run.fall_time is not None and run.fall_time > s + PUSH_RECOVERY)
    )
    return CommandWalkReport(
        robot=robot.name,
        model_source=sim.source,
        fell=run.fell,
        fall_time=run.fall_time,
        fall_reason=run.fall_reason,
        standing_at_end=(not run.fell)
        and len(t) > 1
        and t[-1] > end
        and _at_rest(trace, rest_time),
        final_pose=final,
        mean_speed=mean_speed,
        turn_rate=turn_rate,
        segments=tuple(segments),
        steps=footsteps,
        step_time=step_time,
        steps_adjusted=steps_adjusted,
        min_cop_margin=float(finite.min()) if len(finite) else math.nan,
        saturated_fraction=saturated,
        torque_clipped_fraction=clipped,
        limits=limit_shares(trace, examined, margin),
        pushes=len(pushed),
        pushes_survived=survived,
        ik_failures=ik_failures,
        sim_time=run.sim_time,
        wall_time=run.wall_time,
        real_time_factor=run.real_time_factor,
        controller_tick=run.controller_time / max(run.ticks, 1),
        trace=trace,
    )
