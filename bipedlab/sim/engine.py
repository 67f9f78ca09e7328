"""The MuJoCo loop: one controller, one clock, one way of sensing, actuating and judging a fall.

:func:`run` plays any :class:`~bipedlab.sim.controller.Controller` on a
:class:`~bipedlab.sim.models.SimModel`:

1. the controller's start pose is lowered onto the floor (its lowest sole point touching it), the
   other joints (arms, head, waist) in the model's standing pose;
2. every control tick (the controller's ``dt``, a whole number of physics steps) the sensors are read
   (:class:`~bipedlab.sim.sensing.Sensors`), the fall checks run (the torso tilted past
   :data:`FALL_TILT`, the CoM below :data:`FALL_HEIGHT_RATIO` of its start height, or the floor
   touching anything but the feet), the controller's targets go to the servos
   (:func:`servo_targets`: plus its feedforward torque through the position gain, clipped to the
   torque limit around the measured angle when ``torque_clip``), pushes act, and the physics steps
   to the next tick (zero-order hold, like a servo bus);
3. from t = 0 on (before it, the robot settles) each tick's measurement and the controller's
   reference are recorded into a :class:`~bipedlab.sim.metrics.WalkTrace`; the loop ends when the
   controller says the walk is over, at ``max_time``, or at a fall.

What the trace means is computed in :mod:`bipedlab.sim.metrics`, once for every kind of walk.
"""

from __future__ import annotations

import math
import os
import time as wallclock
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from bipedlab.lipm.robot_model import require_mujoco
from bipedlab.sim.controller import Controller, Targets
from bipedlab.sim.feedforward import planned_qpos
from bipedlab.sim.metrics import WalkTrace
from bipedlab.sim.models import SimModel
from bipedlab.sim.push import TorsoPush
from bipedlab.sim.sensing import Measurement, Sensors

FALL_TILT = math.radians(60.0)
"""Torso tilt beyond which the robot has fallen, rad."""

FALL_HEIGHT_RATIO = 0.5
"""Fallen when the CoM is below this share of its height at the start."""

SATURATED = 0.999
"""Torque ratio from which a servo counts as saturated."""

CLIP_MARGIN = 0.95
"""Share of the torque limit a clipped target may ask of a servo."""

__all__ = [
    "CLIP_MARGIN",
    "FALL_HEIGHT_RATIO",
    "FALL_TILT",
    "SATURATED",
    "Run",
    "fall_reason",
    "place_on_floor",
    "run",
    "servo_targets",
]


@dataclass(frozen=True, eq=False)
class Run:
    """What :func:`run` measured.

    Attributes
    ----------
    trace : WalkTrace
        Every tick from t = 0.
    fell : bool
    fall_time : float or None
        s.
    fall_reason : str
    push_starts : tuple[float or None, ...]
        When each push started, s (``None``: it never did).
    sim_time : float
        Simulated time, settling included, s.
    wall_time : float
        Wall-clock time of the loop, s.
    controller_time : float
        The part of it spent in the controller's :meth:`~Controller.step`, s.
    ticks : int
        Controller ticks run (settling included).
    video : str
        The video written, ``"skipped: <why>"``, or ``""`` when none was asked for.
    """

    trace: WalkTrace
    fell: bool
    fall_time: float | None
    fall_reason: str
    push_starts: tuple
    sim_time: float
    wall_time: float
    controller_time: float = 0.0
    ticks: int = 0
    video: str = ""

    @property
    def real_time_factor(self) -> float:
        """Simulated over wall-clock time."""
        return self.sim_time / self.wall_time if self.wall_time > 0 else math.inf


def fall_reason(sensed: Measurement, min_height: float) -> str:
    """Why the robot has fallen, or ``""`` when it has not (see the module docstring)."""
    if sensed.foreign_contact:
        return "a link other than the feet touched the floor"
    if sensed.com[2] < min_height:
        return "the CoM dropped"
    if math.cos(sensed.roll) * math.cos(sensed.pitch) < math.cos(FALL_TILT):
        return "the torso tipped over"
    return ""


def place_on_floor(sim: SimModel, data, pose) -> None:
    """Put ``data`` in ``pose`` (a :class:`~bipedlab.sim.controller.StartPose`), at rest, its lowest
    sole point on the floor (z = 0), and compute its kinematics."""
    mujoco = require_mujoco()
    data.qpos[:] = planned_qpos(
        sim,
        np.asarray(pose.pelvis)[None],
        np.array([pose.yaw]),
        np.asarray(pose.joint_angles)[None],
    )[0]
    data.qvel[:] = 0.0
    mujoco.mj_kinematics(sim.model, data)
    lowest = float(np.min(sim.ankle_positions(data)[:, 2])) - sim.sole_depth
    base = sim.model.jnt_qposadr[sim.model.body_jntadr[sim.torso_body]]
    data.qpos[base + 2] -= lowest
    mujoco.mj_forward(sim.model, data)


def servo_targets(
    sim: SimModel,
    targets: Targets,
    measured: np.ndarray,
    torque_clip: bool,
    measured_velocity: np.ndarray | None = None,
) -> tuple[np.ndarray, bool]:
    """Actuator targets (model convention) for the leg servos, and whether the clip cut any.

    A position servo of gains k_p, k_v exerts ``k_p (target - q) - k_v q'``: the feedforward torque
    ``tau`` is sent as ``tau / k_p`` added to the target. With ``torque_clip`` the target is kept
    where the servo's force stays within
    ``CLIP_MARGIN`` of its limit at the measured angle and speed (within ``CLIP_MARGIN limit / k_p``
    of ``q + k_v q' / k_p``), so no servo is asked for more than it has.

    Parameters
    ----------
    sim : SimModel
    targets : Targets
        Pattern convention.
    measured : numpy.ndarray
        (12,) measured joint angles, pattern convention, rad.
    torque_clip : bool
    measured_velocity : numpy.ndarray, optional
        (12,) measured joint velocities, pattern convention, rad/s (the clip's centre; zero if
        left out).

    Returns
    -------
    tuple[numpy.ndarray, bool]
        (12,) targets in the model's convention, and whether any was clipped.
    """
    q = targets.joint_angles
    kp = sim.leg_kp
    if targets.torque is not None:
        q = q + targets.torque / kp
    clipped = False
    if torque_clip:
        reach = CLIP_MARGIN * sim.torque_limit / kp
        centre = (
            measured
            if measured_velocity is None
            else measured + measured_velocity * (sim.leg_kv / kp)
        )
        limited = np.minimum(np.maximum(q, centre - reach), centre + reach)
        clipped = bool(np.any(np.abs(limited - q) > 1e-12))
        q = limited
    return q * sim.leg_signs, clipped


class _Recorder:
    """Preallocated trace columns, grown by doubling."""

    _SHAPES = {
        "time": (),
        "com": (3,),
        "com_velocity": (3,),
        "torso_rpy": (3,),
        "feet": (2, 3),
        "feet_yaw": (2,),
        "foot_force": (2,),
        "cop": (2,),
        "foot_cop": (2, 2),
        "support_measured": (),
        "zmp_reference": (2,),
        "com_reference": (3,),
        "support": (),
        "command": (3,),
        "torque_ratio": (),
        "saturated": (),
        "clipped": (),
        "rate_limited": (),
        "joint_angles": (12,),
        "joint_velocities": (12,),
        "joint_reference": (12,),
        "joint_torque": (12,),
    }

    def __init__(self, capacity: int):
        self.n = 0
        self.cols = {k: np.empty((max(capacity, 16), *s)) for k, s in self._SHAPES.items()}

    def add(self, **row) -> None:
        if self.n == len(self.cols["time"]):
            self.cols = {k: np.concatenate([v, np.empty_like(v)]) for k, v in self.cols.items()}
        n = self.n
        for k, v in row.items():
            self.cols[k][n] = v
        self.n = n + 1

    def trace(self, torque_limit: np.ndarray) -> WalkTrace:
        c = {k: v[: self.n].copy() for k, v in self.cols.items()}
        for k in ("support", "support_measured"):
            c[k] = c[k].astype(int)
        for k in ("saturated", "clipped", "rate_limited"):
            c[k] = c[k].astype(bool)
        return WalkTrace(**c, torque_limit=torque_limit)


def run(
    sim: SimModel,
    controller: Controller,
    *,
    settle_time: float = 0.0,
    max_time: float = 600.0,
    pushes: Sequence[TorsoPush] = (),
    torque_clip: bool = True,
    video: str | os.PathLike | None = None,
    on_tick: Callable[[object], None] | None = None,
) -> Run:
    """Run ``controller`` on ``sim`` until it is finished, ``max_time`` or a fall.

    Parameters
    ----------
    sim : SimModel
    controller : Controller
    settle_time : float
        Time before t = 0 during which the robot settles (the controller sees negative times), s.
    max_time : float
        Longest walk time, s.
    pushes : sequence of TorsoPush
        At a walk time or a gait phase.
    torque_clip : bool
        Keep each servo's target within its torque limit of the measured angle
        (:func:`servo_targets`).
    video : path-like, optional
        An offscreen rendering (:mod:`bipedlab.sim.render`).
    on_tick : callable, optional
        Called with the ``MjData`` after every tick (a live viewer); it must not change the state.

    Returns
    -------
    Run
    """
    mujoco = require_mujoco()
    m = sim.model
    substeps = max(1, int(round(controller.dt / m.opt.timestep)))
    dt = substeps * m.opt.timestep
    data = mujoco.MjData(m)
    data.ctrl[:] = 0.0
    # the joints the controller does not drive hold the standing pose (with their static torque)
    held = sim.held_actuators
    data.ctrl[held] = sim.held_targets if sim.standing_ctrl is None else sim.standing_ctrl[held]
    place_on_floor(sim, data, controller.start_pose())
    sensors = Sensors(sim)
    recorder = None
    if video is not None:
        from bipedlab.sim.render import VideoRecorder

        recorder = VideoRecorder(m, video, track_body=sim.torso_body)
    torso = sim.torso_body
    limit = sim.torque_limit
    actuators = sim.leg_actuators
    min_height = FALL_HEIGHT_RATIO * float(data.subtree_com[torso][2])
    pushes = list(pushes)
    starts: list[float | None] = [p.time for p in pushes]
    phased = [p.time is None for p in pushes]
    n_settle = int(round(settle_time / dt))
    n_max = n_settle + int(round(max_time / dt))
    rec = _Recorder(min(n_max - n_settle, int(round(60.0 / dt))) + 1)
    fell, fall_time, reason = False, None, ""
    wall0 = wallclock.perf_counter()
    in_controller, ticks = 0.0, 0
    k = 0
    for k in range(n_max + 1):
        t = (k - n_settle) * dt
        sensed = sensors.read(data, t)
        reason = fall_reason(sensed, min_height)
        if reason:
            fell, fall_time = True, t
            break
        if t >= 0 and controller.finished(sensed):
            break
        tick0 = wallclock.perf_counter()
        out = controller.step(sensed)
        in_controller += wallclock.perf_counter() - tick0
        ticks += 1
        ctrl, clipped = servo_targets(
            sim, out, sensed.joint_angles, torque_clip, sensed.joint_velocities
        )
        data.ctrl[actuators] = ctrl
        if pushes:
            data.xfrc_applied[torso, :3] = 0.0
            if any(phased):
                step, phase = controller.gait_phase()
            for i, p in enumerate(pushes):
                if phased[i] and starts[i] is None and t >= 0 and step == p.step:
                    if phase >= p.phase:
                        starts[i] = t
                if starts[i] is not None and starts[i] <= t < starts[i] + p.duration:
                    heading = sensed.yaw + (math.pi / 2 if p.direction == "lateral" else 0.0)
                    data.xfrc_applied[torso, :2] += p.force * np.array(
                        [math.cos(heading), math.sin(heading)]
                    )
        if t >= 0:
            ref = controller.reference()
            torques = sensed.joint_torques
            ratio = float(np.max(np.abs(torques) / limit))
            rec.add(
                time=t,
                com=sensed.com,
                com_velocity=sensed.com_velocity,
                torso_rpy=(sensed.roll, sensed.pitch, sensed.yaw),
                feet=sensed.feet,
                feet_yaw=sensed.feet_yaw,
                foot_force=sensed.foot_force,
                cop=sensed.cop,
                foot_cop=sensed.foot_cop,
                support_measured=sensed.support,
                zmp_reference=ref.zmp,
                com_reference=ref.com,
                support=ref.support,
                command=ref.command,
                torque_ratio=ratio,
                saturated=clipped or ratio >= SATURATED,
                clipped=clipped,
                rate_limited=ref.rate_limited,
                joint_angles=sensed.joint_angles,
                joint_velocities=sensed.joint_velocities,
                joint_reference=out.joint_angles,
                joint_torque=torques,
            )
        mujoco.mj_step(m, data, substeps)
        if recorder is not None:
            recorder.maybe_capture(data)
        if on_tick is not None:
            on_tick(data)
    wall = wallclock.perf_counter() - wall0
    video_note = ""
    if recorder is not None:
        written = recorder.close()
        video_note = str(written) if written is not None else f"skipped: {recorder.skipped}"
    return Run(
        rec.trace(limit),
        fell,
        fall_time,
        reason,
        tuple(starts),
        k * dt,
        wall,
        in_controller,
        ticks,
        video_note,
    )
