"""Walking on command in MuJoCo: the :class:`CommandedWalk` controller and
:func:`simulate_command_walk`.

Every control tick the :class:`~bipedlab.lipm.walking_controller.WalkingController` gets what a
robot's IMU, encoders and foot sensors give (the whole-body CoM and its velocity, the torso attitude
and rates, the ankles' poses, the measured centre of pressure) and returns the 12 leg joint targets;
the servos get them plus a servo feedforward (the inverse dynamics of the commanded pose moving with
the reference CoM's LIPM velocity and acceleration, :func:`bipedlab.sim.feedforward.servo_feedforward`,
less the ground's wrench: its centre of pressure is then on the reference ZMP, not under the CoM as
a pose held at rest would put it), clipped so that no servo is asked for more than its torque limit
around its measured angle (:func:`bipedlab.sim.engine.servo_targets`). The servos' speed limit
given to the controller is what the model's joint damping leaves of the torque limit at full
torque, ``forcerange / damping`` (the OP3: 5 N m / 1.084 N m s/rad = 4.6 rad/s), times the
profile's ``servos.speed_share``.

A walk is a table of commands (``t, vx, vy, wz`` rows: from time t the command is (vx, vy, wz),
until the next row; the last row lasts :data:`LAST_ROW_TIME` unless it is a stop), preceded by
:data:`SETTLE_TIME` of standing and followed by standing until the robot has stopped (at most
:data:`STOP_TIME`). The metrics are :mod:`bipedlab.sim.metrics`'.
"""

from __future__ import annotations

import csv
import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from bipedlab.errors import ParameterError, check_range
from bipedlab.lipm.kinematics import pelvis_position
from bipedlab.lipm.profile import RobotProfile, robot_profile
from bipedlab.lipm.robots import Robot, get_robot
from bipedlab.lipm.walking_controller import MeasuredState, ServoLimits, WalkingController
from bipedlab.sim.controller import Reference, StartPose, Targets
from bipedlab.sim.engine import run
from bipedlab.sim.feedforward import InverseDynamics, left_share
from bipedlab.sim.metrics import CommandWalkReport, command_walk_report
from bipedlab.sim.models import SimModel, load_sim_model
from bipedlab.sim.sensing import Measurement
from bipedlab.spatial import mean_yaw

SETTLE_TIME = 1.0
"""Standing time before the first command, s."""

LAST_ROW_TIME = 2.0
"""How long the last command row lasts when it is not a stop, s (then the robot is stopped)."""

STOP_TIME = 3.0
"""Standing time allowed after the last command to come to rest, s."""

REST_TIME = 0.5
"""How long the robot must stand at rest after the stop for the walk to be over, s."""

COMMAND_SEQUENCE = (
    (0.0, 0.2, 0.0, 0.0),
    (4.0, 0.15, 0.0, 0.3),
    (8.0, 0.0, 0.05, 0.0),
    (12.0, 0.0, 0.0, 0.5),
    (16.0, -0.1, 0.0, 0.0),
    (20.0, 0.0, 0.0, 0.0),
)
"""A command table (rows ``t, vx, vy, wz``: s, m/s, m/s, rad/s) that exercises every kind of
command: forward 0.2 m/s, a curve, a sidestep, a turn in place, backward, stop (the tests' and the
report's)."""


@dataclass(frozen=True)
class CommandRow:
    """One row of a command table: from ``time`` on, walk at this velocity.

    Attributes
    ----------
    time : float
        Start of the row, s from the walk's start.
    vx, vy : float
        Forward and leftward speed in the robot's heading frame, m/s.
    wz : float
        Turn rate, rad/s (positive: to the left).
    """

    time: float
    vx: float
    vy: float
    wz: float

    @property
    def is_stop(self) -> bool:
        """Whether the row commands standing still (all three zero)."""
        return self.vx == 0.0 and self.vy == 0.0 and self.wz == 0.0


def parse_commands(path: str | os.PathLike) -> list[CommandRow]:
    """Command rows from a CSV file of ``t, vx, vy, wz`` (a header row is skipped; ``#`` comments).

    Parameters
    ----------
    path : str or os.PathLike
        The CSV file: t in s, vx and vy in m/s, wz in rad/s.

    Returns
    -------
    list[CommandRow]
        Checked by :func:`check_commands`.

    Raises
    ------
    ParameterError
        For a missing file, a malformed row, or times not increasing from >= 0.
    """
    p = Path(path)
    if not p.is_file():
        raise ParameterError("commands", str(path), "a CSV file of rows t, vx, vy, wz")
    rows = []
    with p.open(newline="") as fh:
        for n, rec in enumerate(csv.reader(fh), start=1):
            cells = [c.strip() for c in rec]
            if not cells or not cells[0] or cells[0].startswith("#"):
                continue
            try:
                values = [float(c) for c in cells]
            except ValueError:
                if not rows and n == 1:  # a header
                    continue
                raise ParameterError(
                    "commands", f"{p.name} line {n}: {','.join(cells)}", "numbers t, vx, vy, wz"
                ) from None
            if len(values) != 4 or not all(math.isfinite(v) for v in values):
                raise ParameterError(
                    "commands",
                    f"{p.name} line {n}: {','.join(cells)}",
                    "four finite numbers t, vx, vy, wz",
                )
            rows.append(CommandRow(*values))
    return check_commands(rows)


#: the largest command accepted on each axis (m/s, m/s, rad/s): beyond any biped's reach here
MAX_COMMAND = {"vx": 1.0, "vy": 0.5, "wz": 3.0}


def check_commands(rows) -> list[CommandRow]:
    """``rows`` as :class:`CommandRow` s, checked: non-empty, times >= 0 and increasing.

    Parameters
    ----------
    rows : sequence of CommandRow or (t, vx, vy, wz)
        s, m/s, m/s, rad/s.

    Returns
    -------
    list[CommandRow]

    Raises
    ------
    ParameterError
        For no rows, times that are negative or not strictly increasing, or a command beyond
        :data:`MAX_COMMAND`.
    """
    rows = [r if isinstance(r, CommandRow) else CommandRow(*map(float, r)) for r in rows]
    if not rows:
        raise ParameterError("commands", "no rows", "at least one row t, vx, vy, wz")
    times = [r.time for r in rows]
    if times[0] < 0 or any(b <= a for a, b in zip(times, times[1:])):
        raise ParameterError("commands", times, "times >= 0, strictly increasing")
    for r in rows:
        for axis, unit in (("vx", "m/s"), ("vy", "m/s"), ("wz", "rad/s")):
            value, limit = getattr(r, axis), MAX_COMMAND[axis]
            if not abs(value) <= limit:
                raise ParameterError(
                    "commands",
                    f"t = {r.time:g} s: {axis} = {value:g}",
                    f"|{axis}| <= {limit:g} {unit}",
                )
    return rows


def constant_command(vx: float, vy: float, wz: float, duration: float) -> list[CommandRow]:
    """One command for ``duration`` seconds, then a stop.

    Parameters
    ----------
    vx, vy : float
        Forward and leftward speed, m/s.
    wz : float
        Turn rate, rad/s.
    duration : float
        s, in (0, 600].

    Returns
    -------
    list[CommandRow]
        The command at t = 0 and the stop at t = ``duration``.
    """
    check_range("duration", duration, 0.0, 600.0, low_open=True, unit="s")
    check_range("vx", vx, -MAX_COMMAND["vx"], MAX_COMMAND["vx"], unit="m/s")
    check_range("vy", vy, -MAX_COMMAND["vy"], MAX_COMMAND["vy"], unit="m/s")
    check_range("wz", wz, -MAX_COMMAND["wz"], MAX_COMMAND["wz"], unit="rad/s")
    return [CommandRow(0.0, vx, vy, wz), CommandRow(duration, 0.0, 0.0, 0.0)]


def servo_limits(sim: SimModel, speed_share: float = 1.0) -> ServoLimits:
    """The leg servos' limits read from the model (pattern order).

    Parameters
    ----------
    sim : SimModel
    speed_share : float
        Share of the servos' speed the controller may use, in (0, 1].

    Returns
    -------
    ServoLimits
        Speed ``speed_share * torque limit / b`` (rad/s: where the joint's own damping b, which the
        actuator must overcome, eats its whole torque; infinite without joint damping), torque limit
        (N m), position gain (N m/rad).
    """
    m = sim.model
    damping = np.maximum(m.dof_damping[sim.leg_dofs], 1e-9)
    return ServoLimits(
        speed=speed_share * sim.torque_limit / damping, torque=sim.torque_limit, kp=sim.leg_kp
    )


class CommandedWalk:
    """Walking on a command table: a :class:`~bipedlab.sim.controller.Controller`.

    Parameters
    ----------
    sim : SimModel
    robot : Robot
    rows : list[CommandRow]
        Checked, ending with a stop (:func:`simulate_command_walk` appends one).
    profile : RobotProfile
    """

    def __init__(self, sim: SimModel, robot: Robot, rows, profile: RobotProfile):
        self.sim = sim
        self.robot = robot
        self.rows = rows
        self.end = rows[-1].time
        substeps = max(1, int(round(profile.servos.control_period / sim.timestep)))
        self.dt = substeps * sim.timestep
        self.feedforward = profile.servos.feedforward
        self.ctrl = WalkingController(
            robot, self.dt, profile.walking, servo=servo_limits(sim, profile.servos.speed_share)
        )
        self._row = 0
        self._rest = 0
        self._command = (0.0, 0.0, 0.0)
        self.inverse = InverseDynamics(sim)
        share = profile.servos.motion_share
        self._motion_cap = share * sim.torque_limit if share > 0 else None
        self._com_offset = tuple(map(float, robot.com_offset))
        self._start_feet = None  # standing at the origin, heading +x

    def start_pose(self) -> StartPose:
        ctrl = self.ctrl
        w = ctrl.width
        feet = self._start_feet
        if feet is None:
            feet = np.array([[0.0, w / 2, 0.0], [0.0, -w / 2, 0.0]])
        yaw = mean_yaw(float(feet[0][2]), float(feet[1][2]))
        mid = 0.5 * (feet[0][:2] + feet[1][:2])
        q0 = ctrl.step(
            MeasuredState(
                mid, np.zeros(2), np.c_[feet[:, :2], np.zeros(2)], np.asarray(feet[:, 2])
            )
        )
        pelvis = pelvis_position(
            self.robot, np.array([[*ctrl.com, ctrl.com_height]]), np.array([yaw])
        )
        return StartPose(pelvis[0], yaw, q0)

    def _command_at(self, t: float):
        if t < 0:
            return 0.0, 0.0, 0.0
        rows = self.rows
        while self._row + 1 < len(rows) and rows[self._row + 1].time <= t + 1e-12:
            self._row += 1
        r = rows[self._row]
        return r.vx, r.vy, r.wz

    def step(self, sensed: Measurement) -> Targets:
        ctrl = self.ctrl
        self._command = self._command_at(sensed.time)
        ctrl.command(*self._command)
        state = MeasuredState(
            sensed.com[:2],
            sensed.com_velocity[:2],
            sensed.feet,
            sensed.feet_yaw,
            sensed.roll,
            sensed.pitch,
            float(sensed.base_rate[0]),
            float(sensed.base_rate[1]),
            sensed.cop,
            sensed.on_ground,
        )
        q = ctrl.step(state)
        if sensed.time > self.end:
            speed = math.hypot(sensed.com_velocity[0], sensed.com_velocity[1])
            at_rest = ctrl.mode == "standing" and speed < 0.05
            self._rest = self._rest + 1 if at_rest else 0
        return Targets(q, self._feedforward(q) if self.feedforward else None)

    def _feedforward(self, q: np.ndarray) -> np.ndarray:
        """The inverse dynamics of the commanded pose moving with the reference CoM's LIPM velocity
        and acceleration, and of the swing sole's planned motion within the profile's
        ``servos.motion_share`` of each torque limit (the controller's own velocity and
        acceleration of the swing, not differences of its replanned targets), pattern convention,
        N m."""
        ctrl = self.ctrl
        left, right = ctrl.foot_references()
        yaw = mean_yaw(left[3], right[3])
        # pelvis_position for one pose, in floats
        c, s = math.cos(yaw), math.sin(yaw)
        ox, oy, oz = self._com_offset
        com = ctrl.com
        pelvis = (com[0] - (c * ox - s * oy), com[1] - (s * ox + c * oy), ctrl.com_height - oz)
        om2 = ctrl.omega**2
        accel = (om2 * (com[0] - ctrl.zmp[0]), om2 * (com[1] - ctrl.zmp[1]))
        share = left_share(ctrl.zmp, left, right, ctrl.support)
        torque = self.inverse.pose_torques(
            pelvis, yaw, q, ctrl.vel, accel, share, left[:3], right[:3]
        )
        motion = ctrl.foot_motion() if self._motion_cap is not None else None
        if motion is not None:
            moving = self.inverse.motion_torques(ctrl.swing_side, motion[0], motion[1])
            cap = self._motion_cap
            torque = torque + np.minimum(np.maximum(moving - torque, -cap), cap)
        return torque * self.sim.leg_signs

    def reference(self) -> Reference:
        ctrl = self.ctrl
        return Reference(
            np.array([ctrl.com[0], ctrl.com[1], ctrl.com_height]),
            np.array(ctrl.zmp),
            ctrl.support,
            self._command,
            ctrl.rate_limited,
        )

    def finished(self, sensed: Measurement) -> bool:
        return self._rest * self.dt >= REST_TIME

    def gait_phase(self) -> tuple[int, float]:
        return self.ctrl.gait_phase()


class FootstepWalk(CommandedWalk):
    """A footstep plan walked by the walking controller with its feedback
    (:meth:`~bipedlab.lipm.walking_controller.WalkingController.follow`): a
    :class:`~bipedlab.sim.controller.Controller`. The walk starts at t = 0 from the plan's first
    two footprints and is over once the robot has stood at rest for :data:`REST_TIME` after the
    plan's last step.

    Parameters
    ----------
    sim : SimModel
    robot : Robot
    footsteps : sequence of (int, float, float, float)
        The landings, ``(side, x, y, yaw)`` (:meth:`bipedlab.lipm.pattern.WalkPattern.landings`).
    start_feet : array_like
        (2, 3) the standing feet before the walk, left then right (x, y, yaw), m and rad.
    profile : RobotProfile
    """

    def __init__(self, sim: SimModel, robot: Robot, footsteps, start_feet, profile: RobotProfile):
        super().__init__(sim, robot, [CommandRow(0.0, 0.0, 0.0, 0.0)], profile)
        self._footsteps = list(footsteps)
        self._start_feet = np.asarray(start_feet, dtype=float).reshape(2, 3)
        self._following = False
        self.stood_at: float | None = None
        """When the robot stood after the plan's last step, s (None: not yet)."""

    def step(self, sensed: Measurement) -> Targets:
        ctrl = self.ctrl
        if not self._following and sensed.time >= 0:
            ctrl.follow(self._footsteps)
            self._following = True
        targets = super().step(sensed)
        done = self._following and ctrl.mode == "standing"
        if done and self.stood_at is None:
            self.stood_at = sensed.time
        if not done:
            self._rest = 0
        return targets


def simulate_command_walk(
    robot: Robot | str,
    commands,
    model=None,
    profile: RobotProfile | None = None,
    pushes=(),
    *,
    settle_time: float = SETTLE_TIME,
    stop_time: float = STOP_TIME,
    video: str | os.PathLike | None = None,
    on_tick=None,
) -> CommandWalkReport:
    """Walk the command table on the MuJoCo model of ``robot`` and measure it.

    Parameters
    ----------
    robot : Robot or str
    commands : sequence of CommandRow or (t, vx, vy, wz)
        From t (s, since the first command) on, the velocity command (m/s, m/s, rad/s).
    model : SimModel or path-like, optional
        Default :func:`bipedlab.sim.models.load_sim_model`.
    profile : RobotProfile, optional
        What the robot walks with (default :func:`bipedlab.lipm.profile.robot_profile`): the walking
        controller's parameters and the servo settings.
    pushes : sequence of TorsoPush
        At walk times or gait phases (:meth:`TorsoPush.at_phase`).
    settle_time, stop_time : float
        Standing before the first command, and the most standing after the last one, s.
    video : path-like, optional
        An offscreen rendering.
    on_tick : callable, optional
        Called with the ``MjData`` after every tick (a live viewer).

    Returns
    -------
    CommandWalkReport
    """
    robot = get_robot(robot)
    rows = check_commands(commands)
    if rows[-1].is_stop:
        end = rows[-1].time
    else:
        end = rows[-1].time + LAST_ROW_TIME
        rows = rows + [CommandRow(end, 0.0, 0.0, 0.0)]
    sim = model if isinstance(model, SimModel) else load_sim_model(robot, model)
    profile = profile or robot_profile(robot)
    controller = CommandedWalk(sim, robot, rows, profile)
    result = run(
        sim,
        controller,
        settle_time=settle_time,
        max_time=end + stop_time,
        pushes=tuple(pushes),
        torque_clip=profile.servos.torque_clip,
        video=video,
        on_tick=on_tick,
    )
    ctrl = controller.ctrl
    return command_walk_report(
        result,
        robot=robot,
        sim=sim,
        rows=rows,
        end=end,
        window=2.0 * ctrl.step_time,
        max_accel=ctrl.params.max_accel,
        footsteps=len(ctrl.footsteps),
        steps_adjusted=ctrl.steps_adjusted,
        ik_failures=ctrl.ik_failures,
        step_time=ctrl.step_time,
        rest_time=REST_TIME,
    )


__all__ = [
    "COMMAND_SEQUENCE",
    "LAST_ROW_TIME",
    "SETTLE_TIME",
    "STOP_TIME",
    "CommandRow",
    "CommandedWalk",
    "FootstepWalk",
    "check_commands",
    "constant_command",
    "parse_commands",
    "servo_limits",
    "simulate_command_walk",
]
