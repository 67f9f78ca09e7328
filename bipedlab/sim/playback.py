"""A planned walk in MuJoCo: :class:`PlannedWalk` (a controller) and :func:`simulate_walk`.

Open loop (:class:`PlannedWalk`), the robot starts in the pattern's first pose with its soles on the
floor, settles for :data:`SETTLE_TIME` holding that pose, then its leg servos follow the pattern's
joint angles (plus the servo feedforward of :mod:`bipedlab.sim.feedforward`, precomputed along the
plan by :mod:`bipedlab.sim.track`); the other joints hold the standing pose. After the pattern ends
it holds the last pose for :data:`HOLD_TIME` to show it stopped standing.

With ``feedback`` the walking controller walks the pattern's footsteps
(:class:`bipedlab.sim.command_walk.FootstepWalk`: its DCM feedback, the CoP kept in the sole, each
landing moved by what the ankles cannot absorb, touchdown from contact) at the profile's walking
timing, and stands. The loop, the sensors and the metrics are the engine's
(:func:`bipedlab.sim.engine.run`, :mod:`bipedlab.sim.metrics`).
"""

from __future__ import annotations

import os
from collections.abc import Callable

import numpy as np

from bipedlab.errors import ParameterError
from bipedlab.lipm.pattern import WalkPattern
from bipedlab.lipm.robots import Robot, get_robot
from bipedlab.lipm.walking_controller import LATEST_TOUCHDOWN
from bipedlab.sim.controller import Reference, StartPose, Targets
from bipedlab.sim.engine import run
from bipedlab.sim.metrics import WalkReport, planned_walk_report
from bipedlab.sim.models import SimModel, load_sim_model
from bipedlab.sim.push import TorsoPush
from bipedlab.sim.sensing import Measurement
from bipedlab.sim.track import ControlTrack, build_track

SETTLE_TIME = 1.0
"""Standing time before the walk starts, s."""

HOLD_TIME = 1.0
"""Standing time after the pattern ends, s."""

CONTROL_PERIOD = 0.004
"""Servo-target update period, s (250 Hz)."""

__all__ = [
    "CONTROL_PERIOD",
    "HOLD_TIME",
    "SETTLE_TIME",
    "PlannedWalk",
    "simulate_walk",
    "support_phase",
]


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


class PlannedWalk:
    """A walking pattern played through the servos, open loop: a
    :class:`~bipedlab.sim.controller.Controller`.

    Parameters
    ----------
    track : ControlTrack
        The pattern at the control ticks (:func:`bipedlab.sim.track.build_track`).
    sim : SimModel
        The model the track was built for.
    hold_time : float
        Standing after the plan's last tick, s.
    """

    def __init__(
        self,
        track: ControlTrack,
        sim: SimModel,
        hold_time: float = HOLD_TIME,
    ):
        self.track = track
        self.dt = track.dt
        self.hold_time = hold_time
        # The track holds the model's convention; the loop takes the pattern's (signs are +/-1).
        self._torque = track.feedforward * sim.leg_signs
        self._settle = track.settle_targets * sim.leg_signs
        self._phases = support_phase(track.support)
        self._steps = np.cumsum(np.concatenate([[0], np.diff(track.support) != 0]))
        self._k = 0

    def start_pose(self) -> StartPose:
        tr = self.track
        return StartPose(tr.pelvis[0], float(tr.pelvis_yaw[0]), tr.joint_angles[0])

    def finished(self, sensed: Measurement) -> bool:
        return sensed.time > self.track.time[-1] + self.hold_time - 1e-9

    def gait_phase(self) -> tuple[int, float]:
        k = self._k
        return int(self._steps[k] // 2), float(self._phases[k])

    def reference(self) -> Reference:
        k, tr = self._k, self.track
        return Reference(tr.com[k], tr.zmp[k], int(tr.support[k]))

    def step(self, sensed: Measurement) -> Targets:
        tr = self.track
        if sensed.time < 0:  # settling in the first pose
            self._k = 0
            return Targets(self._settle)
        k = min(int(round(sensed.time / self.dt)), tr.n_ticks - 1)
        self._k = k
        q = tr.joint_angles[k]
        return Targets(q, self._torque[k])


def simulate_walk(
    pattern: WalkPattern,
    robot: Robot | str | None = None,
    model=None,
    feedback: bool = False,
    push: TorsoPush | None = None,
    video: str | os.PathLike | None = None,
    *,
    profile=None,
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
    feedback : bool
        Walk the pattern's footsteps with the walking controller's feedback
        (:class:`~bipedlab.sim.command_walk.FootstepWalk`, the profile's walking parameters), not
        its joint angles open loop.
    push : TorsoPush, optional
        A push on the torso during the walk.
    video : path-like, optional
        Write an offscreen rendering (``.gif``, or ``.mp4`` when ``ffmpeg`` is installed).
    profile : RobotProfile, optional
        What the robot walks with (default :func:`bipedlab.lipm.profile.robot_profile`): the
        walking controller's parameters and servo settings with ``feedback=True``.
    servo_feedforward : bool
        Add the inverse-dynamics feedforward to the servo targets (open loop; with ``feedback``
        the profile's ``servos.feedforward``).
    settle_time, hold_time : float
        Standing before and after the pattern, s.
    control_period : float
        Servo-target update period, s (rounded to a multiple of the model's time step).
    on_tick : callable, optional
        Called with the ``MjData`` after every control tick, e.g. a live viewer
        (:class:`bipedlab.sim.viewer.LiveViewer`); it must not change the state.

    Returns
    -------
    WalkReport
    """
    robot = get_robot(robot or pattern.robot)
    if pattern.robot and pattern.robot != robot.name:
        raise ParameterError("robot", robot.name, f"the pattern's robot, {pattern.robot!r}")
    if push is not None and push.time is not None and push.time >= pattern.duration + hold_time:
        raise ParameterError(
            "push time",
            push.time,
            f"a time before the end of the walk, "
            f"0 <= t < {pattern.duration + hold_time:.2f} s (the {pattern.duration:.2f}"
            f" s walk and {hold_time:g} s standing after it)",
        )
    sim = _as_sim_model(robot, model)
    substeps = max(1, int(round(control_period / sim.timestep)))
    track = build_track(pattern, robot, sim, substeps * sim.timestep, feedforward=servo_feedforward)
    if feedback:
        from bipedlab.lipm.profile import robot_profile
        from bipedlab.sim.command_walk import FootstepWalk

        profile = profile or robot_profile(robot)
        start = np.array(
            [
                [pattern.left_foot[0, 0], pattern.left_foot[0, 1], pattern.left_foot[0, 3]],
                [pattern.right_foot[0, 0], pattern.right_foot[0, 1], pattern.right_foot[0, 3]],
            ]
        )
        footsteps = pattern.landings()
        controller = FootstepWalk(sim, robot, footsteps, start, profile)
        steps = len(footsteps)
        result = run(
            sim,
            controller,
            settle_time=settle_time,
            max_time=steps * profile.walking.step_time * (1.0 + LATEST_TOUCHDOWN)
            + profile.walking.start_time
            + hold_time
            + 3.0,
            pushes=() if push is None else (push,),
            torque_clip=profile.servos.torque_clip,
            video=video,
            on_tick=on_tick,
        )
        walk_end = controller.stood_at if controller.stood_at is not None else result.sim_time
    else:
        controller = PlannedWalk(track, sim, hold_time)
        result = run(
            sim,
            controller,
            settle_time=settle_time,
            max_time=track.time[-1] + hold_time + 1.0,
            pushes=() if push is None else (push,),
            torque_clip=False,
            video=video,
            on_tick=on_tick,
        )
        walk_end = None
    return planned_walk_report(
        result,
        robot=robot,
        sim=sim,
        track=track,
        planned_distance=pattern.distance,
        feedback=bool(feedback),
        push=push,
        walk_end=walk_end,
    )


def _as_sim_model(robot: Robot, model) -> SimModel:
    if isinstance(model, SimModel):
        if model.name != robot.name:
            raise ParameterError("model", model.name, f"a model of {robot.name}")
        return model
    return load_sim_model(robot, model)
