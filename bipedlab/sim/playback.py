"""Play a planned walk on a MuJoCo robot and measure what happens: :func:`simulate_walk`.

The robot starts in the pattern's first pose with its soles on the floor, settles for
:data:`SETTLE_TIME` holding that pose, then its leg servos follow the pattern's joint angles (plus the
servo feedforward, and the stabilizer's corrections with ``feedback``); the other joints (arms, head,
waist) hold the standing pose (keyframe ``home``, else zero).
After the pattern ends it holds the last pose for :data:`HOLD_TIME` to show it stopped standing.

The loop is a plain ``mj_step`` loop at the model's own time step, with the servo targets updated every
:data:`CONTROL_PERIOD` (zero-order hold, like a servo bus) from arrays precomputed by
:mod:`bipedlab.sim.track`, actuator and joint indices resolved once, and no rendering unless a video
is asked for.
"""

from __future__ import annotations

import math
import os
import time as wallclock
from collections.abc import Callable

import numpy as np

from bipedlab.errors import ParameterError
from bipedlab.lipm.pattern import WalkPattern
from bipedlab.lipm.robot_model import require_mujoco
from bipedlab.lipm.robots import Robot, get_robot
from bipedlab.sim.feedback import (
    DEFAULT_GAINS,
    BalanceFeedback,
    BodyState,
    FeedbackGains,
    robot_gains,
)
from bipedlab.sim.feedforward import planned_qpos
from bipedlab.sim.metrics import WalkReport, WalkTrace, midpoint_path_length, wrap
from bipedlab.sim.models import SimModel, load_sim_model
from bipedlab.sim.push import TorsoPush
from bipedlab.sim.track import ControlTrack, build_track

SETTLE_TIME = 1.0
"""Standing time before the walk starts, s."""

HOLD_TIME = 1.0
"""Standing time after the pattern ends, s."""

CONTROL_PERIOD = 0.004
"""Servo-target update period, s (250 Hz)."""

CONTACT_PERIOD = 0.01
"""Period of the contact measurements (centre of pressure, foot loads, foreign contacts), s."""

FALL_TILT = math.radians(60.0)
"""Torso tilt beyond which the robot has fallen, rad."""

FALL_HEIGHT_RATIO = 0.5
"""The robot has fallen when its CoM is below this share of the planned CoM height."""

AT_REST_SPEED = 0.05
"""CoM speed below which the robot stands still at the end, m/s."""

SATURATED = 0.999
"""Torque ratio from which a servo counts as saturated."""


class _Contacts:
    """Sole contact forces of one MjData, vectorized over the contacts."""

    def __init__(self, sim: SimModel):
        mujoco = require_mujoco()
        model = sim.model
        self.floor = sim.floor_geom
        # Lookup tables over geom ids: which foot a geom belongs to, and which may touch the floor.
        self.foot_of = np.full(model.ngeom, -1)
        for side, geoms in enumerate(sim.foot_geoms):
            self.foot_of[list(geoms)] = side
        allowed = set(sim.foot_bodies) | {int(model.body_parentid[b]) for b in sim.foot_bodies}
        self.allowed = np.isin(model.geom_bodyid, list(allowed))
        self.pyramidal = model.opt.cone == mujoco.mjtCone.mjCONE_PYRAMIDAL

    def measure(self, data) -> tuple[np.ndarray, float, np.ndarray, bool]:
        """CoP (2,) (NaN if no load), total normal force (N), per-foot normal force (2,), and whether
        the floor touches something other than the feet and ankles."""
        no_load = np.full(2, np.nan), 0.0, np.zeros(2)
        if data.ncon == 0:
            return *no_load, False
        con = data.contact
        geom = con.geom
        first_is_floor = geom[:, 0] == self.floor
        on_floor = first_is_floor | (geom[:, 1] == self.floor)
        other = np.where(first_is_floor, geom[:, 1], geom[:, 0])
        foreign = bool(np.any(on_floor & ~self.allowed[other]))
        foot = np.where(on_floor, self.foot_of[other], -1)
        sole = foot >= 0
        if not sole.any():
            return *no_load, foreign
        adr = con.efc_address[sole]
        if self.pyramidal:  # the normal force is the sum of the pyramid's edge forces
            rows = np.maximum(2 * (con.dim[sole] - 1), 1)
            starts = np.cumsum(rows) - rows
            idx = np.repeat(adr - starts, rows) + np.arange(rows.sum())
            normal = np.add.reduceat(data.efc_force[idx], starts)
        else:
            normal = data.efc_force[adr]
        total = float(normal.sum())
        on = foot[sole]
        per_foot = np.array([normal[on == 0].sum(), normal[on == 1].sum()])
        if total <= 1e-9:
            return np.full(2, np.nan), 0.0, per_foot, foreign
        cop = normal @ con.pos[sole, :2] / total
        return cop, total, per_foot, foreign


class _SlipMeter:
    """Largest slide of a loaded stance foot from where it was first loaded, m."""

    def __init__(self, load_threshold: float):
        self.threshold = load_threshold
        self.anchors: list[np.ndarray | None] = [None, None]
        self.worst = 0.0

    def update(self, planned_support: int, per_foot: np.ndarray, feet_xy: np.ndarray) -> None:
        for side, code in ((0, 1), (1, -1)):
            stance = planned_support in (0, code)
            if stance and per_foot[side] > self.threshold:
                if self.anchors[side] is None:
                    self.anchors[side] = feet_xy[side].copy()
                self.worst = max(
                    self.worst, float(np.linalg.norm(feet_xy[side] - self.anchors[side]))
                )
            else:
                self.anchors[side] = None


def _rpy(xmat: np.ndarray) -> tuple[float, float, float]:
    """Intrinsic z-y-x angles (roll, pitch, yaw) of a row-major rotation matrix (9,), rad."""
    return (
        math.atan2(xmat[7], xmat[8]),
        math.asin(max(-1.0, min(1.0, -xmat[6]))),
        math.atan2(xmat[3], xmat[0]),
    )


def _as_sim_model(robot: Robot, model) -> SimModel:
    if isinstance(model, SimModel):
        if model.name != robot.name:
            raise ParameterError("model", model.name, f"a model of {robot.name}")
        return model
    return load_sim_model(robot, model)


def _gains(feedback) -> FeedbackGains | None:
    if isinstance(feedback, FeedbackGains):
        return feedback
    return DEFAULT_GAINS if feedback else None


def support_phase(support: np.ndarray) -> np.ndarray:
    """How far each tick is into its support phase (a run of equal ``support`` codes).

    Parameters
    ----------
    support : numpy.ndarray
        (n,) support code per tick (+1 left, -1 right, 0 double).

    Returns
    -------
    numpy.ndarray
        (n,) 0 at a phase's first tick, rising by 1 / (its length in ticks) per tick, so that it
        would reach 1 at the tick after its last.
    """
    support = np.asarray(support)
    n = len(support)
    starts = np.flatnonzero(np.concatenate([[True], support[1:] != support[:-1]]))
    ends = np.append(starts[1:], n)
    lengths = np.repeat(ends - starts, ends - starts)
    return (np.arange(n) - np.repeat(starts, ends - starts)) / lengths


def _start_state(sim: SimModel, track: ControlTrack, data) -> None:
    """The pattern's first pose, lowered or raised so the lowest sole point touches the floor."""
    mujoco = require_mujoco()
    data.qpos[:] = planned_qpos(
        sim, track.pelvis[:1], track.pelvis_yaw[:1], track.joint_angles[:1]
    )[0]
    data.qvel[:] = 0.0
    mujoco.mj_kinematics(sim.model, data)
    lowest = sim.ankle_positions(data)[:, 2].min() - sim.sole_depth
    data.qpos[2] -= lowest
    data.ctrl[:] = 0.0
    data.ctrl[sim.held_actuators] = sim.held_targets
    data.ctrl[sim.leg_actuators] = track.settle_targets
    mujoco.mj_forward(sim.model, data)


def simulate_walk(
    pattern: WalkPattern,
    robot: Robot | str | None = None,
    model=None,
    feedback: bool | FeedbackGains = False,
    push: TorsoPush | None = None,
    video: str | os.PathLike | None = None,
    *,
    servo_feedforward: bool = True,
    settle_time: float = SETTLE_TIME,
    hold_time: float = HOLD_TIME,
    control_period: float = CONTROL_PERIOD,
    on_tick: Callable[[object], None] | None = None,
) -> WalkReport:
    """Walk ``pattern`` on the MuJoCo model of ``robot`` and measure it.

    Parameters
    ----------
    pattern : WalkPattern
        From :func:`bipedlab.lipm.pattern.plan_walk` or :func:`bipedlab.lipm.preview.plan_walk_preview`.
    robot : Robot or str, optional
        Default: the pattern's robot.
    model : SimModel or path-like, optional
        The MuJoCo model (default :func:`bipedlab.sim.models.load_sim_model`); a path loads that MJCF.
    feedback : bool or FeedbackGains
        Run the stabilizer (:mod:`bipedlab.sim.feedback`) with its default or the given gains.
    push : TorsoPush, optional
        A push on the torso during the walk.
    video : path-like, optional
        Write an offscreen rendering (``.gif``, or ``.mp4`` when ``ffmpeg`` is installed); see
        :mod:`bipedlab.sim.render`.
    servo_feedforward : bool
        Add the inverse-dynamics feedforward to the servo targets (:mod:`bipedlab.sim.feedforward`).
    settle_time, hold_time : float
        Standing before and after the pattern, s.
    control_period : float
        Servo-target update period, s (rounded to a multiple of the model's time step).
    on_tick : callable, optional
        Called with the ``MjData`` after every control tick (settling, walk and hold), e.g. a live
        viewer (:class:`bipedlab.sim.viewer.LiveViewer`); it must not change the state.

    Returns
    -------
    WalkReport
    """
    mujoco = require_mujoco()
    robot = get_robot(robot or pattern.robot)
    if pattern.robot and pattern.robot != robot.name:
        raise ParameterError("robot", robot.name, f"the pattern's robot, {pattern.robot!r}")
    if push is not None and push.time >= pattern.duration + hold_time:  # it would never act
        raise ParameterError(
            "push time",
            push.time,
            f"a time before the end of the walk, "
            f"0 <= t < {pattern.duration + hold_time:.2f} s (the {pattern.duration:.2f}"
            f" s walk and {hold_time:g} s standing after it)",
        )
    sim = _as_sim_model(robot, model)
    m = sim.model
    substeps = max(1, int(round(control_period / m.opt.timestep)))
    dt = substeps * m.opt.timestep
    track = build_track(pattern, robot, sim, dt, feedforward=servo_feedforward)
    gains = _gains(feedback)
    stabilizer = None
    if gains is not None:
        if feedback is True:  # the defaults, scaled to the robot; explicit gains are used as given
            ankle = robot.role_index("ankle_pitch")
            gains = robot_gains(
                gains,
                mass=sim.mass,
                com_height=pattern.com_height,
                servo_kp=float(sim.leg_kp[ankle]),
                leg_length=robot.leg_length,
            )
        phases = support_phase(track.support)
        stabilizer = BalanceFeedback(
            gains,
            robot.joint_signs,
            pattern.com_height,
            track.pelvis_sensitivity(sim),
            roles=robot.roles,
        )
    recorder = None
    if video is not None:
        from bipedlab.sim.render import VideoRecorder

        recorder = VideoRecorder(m, video, track_body=sim.torso_body)

    data = mujoco.MjData(m)
    _start_state(sim, track, data)
    contacts = _Contacts(sim)
    torso = sim.torso_body
    actuators, signs, dofs = sim.leg_actuators, sim.leg_signs, sim.leg_dofs
    limits = np.abs(sim.torque_limits()).max(axis=1)

    wall_start = wallclock.perf_counter()
    settle_ticks = int(round(settle_time / dt))
    for _ in range(settle_ticks):
        mujoco.mj_step(m, data, substeps)
        if recorder is not None:
            recorder.maybe_capture(data)
        if on_tick is not None:
            on_tick(data)

    n_walk = track.n_ticks
    n = n_walk + int(round(hold_time / dt))
    com = np.full((n, 3), np.nan)
    cop = np.full((n, 2), np.nan)
    force = np.full(n, np.nan)
    foot_force = np.full((n, 2), np.nan)
    rpy = np.full((n, 3), np.nan)
    feet = np.full((n, 2, 3), np.nan)
    feet_yaw = np.full((n, 2), np.nan)
    slip = _SlipMeter(0.1 * sim.mass * 9.81)
    torque_ratio = np.zeros(n)
    joint_q, joint_v, joint_tau = (np.full((n, len(actuators)), np.nan) for _ in range(3))
    leg_qpos, leg_dofs = sim.leg_qpos, sim.leg_dofs
    fell, fall_time, fall_reason = False, None, ""
    min_height = FALL_HEIGHT_RATIO * pattern.com_height
    angular_dofs = slice(int(m.body_dofadr[torso]) + 3, int(m.body_dofadr[torso]) + 6)
    contact_every = max(1, int(round(CONTACT_PERIOD / dt)))
    per_foot, foreign = np.zeros(2), False
    ticks_run = 0
    for k in range(n):
        j = min(k, n_walk - 1)
        t = k * dt
        xmat = data.xmat[torso]
        roll, pitch, yaw = _rpy(xmat)
        rpy[k] = roll, pitch, yaw
        com[k] = data.subtree_com[torso]
        feet[k] = sim.ankle_positions(data)
        for side, body in enumerate(sim.foot_bodies):
            feet_yaw[k, side] = math.atan2(data.xmat[body][3], data.xmat[body][0])
        if k % contact_every == 0:
            cop[k], force[k], per_foot, foreign = contacts.measure(data)
            foot_force[k] = per_foot
        torque_ratio[k] = float(np.max(np.abs(data.qfrc_actuator[dofs]) / limits))  # after clamping
        # In the pattern's convention: model angle = sign * pattern angle, and signs are +/-1.
        joint_q[k] = data.qpos[leg_qpos] * signs
        joint_v[k] = data.qvel[leg_dofs] * signs
        joint_tau[k] = data.qfrc_actuator[dofs] * signs
        # Falls: the torso tipped over, the CoM dropped, or the floor touches more than feet.
        if (
            math.cos(roll) * math.cos(pitch) < math.cos(FALL_TILT)
            or com[k, 2] < min_height
            or foreign
        ):
            fell, fall_time = True, t
            fall_reason = (
                "a link other than the feet touched the floor"
                if foreign
                else "the CoM dropped"
                if com[k, 2] < min_height
                else "the torso tipped over"
            )
            ticks_run = k + 1
            break
        planned = track.support[j]
        slip.update(planned, per_foot, feet[k, :, :2])
        targets = track.targets[j]
        if stabilizer is not None:
            mujoco.mj_subtreeVel(m, data)
            ang = data.qvel[angular_dofs]  # free joint: angular velocity in the torso frame
            share = track.left_share[j]
            state = BodyState(
                roll,
                pitch,
                float(ang[0]),
                float(ang[1]),
                com[k, :2],
                data.subtree_linvel[torso, :2].copy(),
                share * feet[k, 0, :2] + (1.0 - share) * feet[k, 1, :2],
            )
            error = stabilizer.dcm_error(
                state, track.com[j, :2], track.com_velocity[j, :2], track.support_point(j)
            )
            targets = targets + signs * stabilizer.corrections(
                j, state, error, track.pelvis_yaw[j], planned, phase=phases[j]
            )
        data.ctrl[actuators] = targets
        if push is not None:
            data.xfrc_applied[torso, :3] = 0.0
            if push.active(t):  # horizontal, along the torso's heading or across it
                heading = yaw + (math.pi / 2 if push.direction == "lateral" else 0.0)
                data.xfrc_applied[torso, :2] = push.force * np.array(
                    [math.cos(heading), math.sin(heading)]
                )
        mujoco.mj_step(m, data, substeps)
        if recorder is not None:
            recorder.maybe_capture(data)
        if on_tick is not None:
            on_tick(data)
        ticks_run = k + 1
    wall = wallclock.perf_counter() - wall_start
    video_note = ""
    if recorder is not None:
        written = recorder.close()
        video_note = str(written) if written is not None else f"skipped: {recorder.skipped}"

    keep = slice(0, ticks_run)
    times = np.arange(n) * dt
    idx = np.minimum(np.arange(n), n_walk - 1)
    trace = WalkTrace(
        times[keep],
        com[keep],
        cop[keep],
        force[keep],
        foot_force[keep],
        track.zmp[idx][keep],
        track.com[idx][keep],
        rpy[keep],
        feet[keep],
        feet_yaw[keep],
        track.support[idx][keep],
        torque_ratio[keep],
        joint_q[keep],
        joint_v[keep],
        track.joint_angles[idx][keep],
        joint_tau[keep],
        limits,
    )
    return _summarize(
        pattern,
        robot,
        sim,
        track,
        trace,
        slip.worst,
        fell,
        fall_time,
        fall_reason,
        settle_ticks * dt + ticks_run * dt,
        wall,
        gains is not None,
        push,
        video_note,
    )


def _summarize(
    pattern,
    robot,
    sim,
    track,
    trace,
    slip,
    fell,
    fall_time,
    fall_reason,
    sim_time,
    wall,
    feedback,
    push,
    video,
) -> WalkReport:
    walking = trace.time <= track.walk_end + 1e-9
    loaded = walking & (trace.normal_force > 0.5 * sim.mass * 9.81) & np.isfinite(trace.cop[:, 0])
    # CoP against ZMP, each relative to its own support point (measured feet / planned footprints):
    # a step that lands a little short moves both, and is counted in forward_error, not here.
    rows = np.flatnonzero(loaded)
    share = track.left_share[rows][:, None]
    measured_support = share * trace.feet[rows, 0, :2] + (1 - share) * trace.feet[rows, 1, :2]
    err = np.linalg.norm(
        (trace.cop[rows] - measured_support)
        - (trace.zmp_reference[rows] - track.support_point(rows)),
        axis=1,
    )
    # Final pose error, in the planned final heading frame.
    end_mid = 0.5 * (trace.feet[-1, 0, :2] + trace.feet[-1, 1, :2])
    plan_mid = 0.5 * (track.left_foot[-1, :2] + track.right_foot[-1, :2])
    heading = track.pelvis_yaw[-1]
    c, s = math.cos(heading), math.sin(heading)
    d = end_mid - plan_mid
    last = max(1, int(round(0.1 / track.dt)))  # CoM speed over the last 0.1 s
    velocity = (trace.com[-1, :2] - trace.com[-1 - min(last, len(trace.com) - 1), :2]) / (
        last * track.dt
    )
    distance = midpoint_path_length(trace.feet, trace.support)
    duration = track.walk_end
    return WalkReport(
        robot=robot.name,
        model_source=sim.source,
        feedback=feedback,
        push="" if push is None else push.describe(),
        fell=fell,
        fall_time=fall_time,
        fall_reason=fall_reason,
        standing_at_end=(not fell) and float(np.linalg.norm(velocity)) < AT_REST_SPEED,
        distance=distance,
        planned_distance=float(pattern.distance),
        duration=duration,
        speed=distance / duration if duration > 0 else 0.0,
        lateral_drift=float(-s * d[0] + c * d[1]),
        forward_error=float(c * d[0] + s * d[1]),
        heading_error_deg=math.degrees(wrap(trace.torso_rpy[-1, 2] - heading)),
        max_tilt_deg=math.degrees(float(np.max(trace.tilt))),
        max_foot_slip=slip,
        cop_tracking_rms=float(np.sqrt(np.mean(err**2))) if len(err) else math.nan,
        cop_tracking_max=float(err.max()) if len(err) else math.nan,
        max_torque_ratio=float(trace.torque_ratio[walking].max(initial=0.0)),
        saturated_fraction=float(np.mean(trace.torque_ratio[walking] > SATURATED))
        if walking.any()
        else 0.0,
        sim_time=sim_time,
        wall_time=wall,
        real_time_factor=sim_time / wall if wall > 0 else math.inf,
        video=video,
        trace=trace,
    )
