"""Walking on command in MuJoCo: :func:`simulate_command_walk` drives a
:class:`~bipedlab.lipm.walking_controller.WalkingController` from the measured state.

Every control tick (:data:`CONTROL_PERIOD`) the loop measures what a robot's IMU, encoders and
foot sensors give (the whole-body CoM and its velocity, the torso attitude and rates, the ankles'
poses, the leg joint angles), hands it to the controller, and sends the joint targets to the
position servos plus a servo feedforward (the inverse dynamics of the commanded pose moving with
the reference CoM's LIPM velocity and acceleration, :func:`bipedlab.sim.feedforward.servo_feedforward`,
less the ground's wrench: its centre of pressure is then on the reference ZMP, not under the CoM as
a pose held at rest would put it),
clipped so that no servo is asked for more than its torque limit around its measured angle
(:func:`~bipedlab.lipm.walking_controller.torque_limited`). The servos' speed limit given to the
controller is what the model's joint damping leaves of the torque limit at full torque,
``forcerange / damping`` (the OP3: 5 N m / 1.084 N m s/rad = 4.6 rad/s).

A walk is a table of commands (``t, vx, vy, wz`` rows: from time t the command is (vx, vy, wz),
until the next row; the last row lasts :data:`LAST_ROW_TIME` unless it is a stop), preceded by
:data:`SETTLE_TIME` of standing and followed by standing until the robot has stopped.

Metrics (:class:`CommandWalkReport`) are measured, never planned: the robot's pose, the CoM's
velocity over windows of two steps (the sway cancels over a left-right cycle) in the torso's heading
frame, the centre of pressure's margin inside the loaded sole in single support,
the servo saturation.
"""

from __future__ import annotations

import csv
import math
import os
import time as wallclock
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from bipedlab.errors import ParameterError, check_range
from bipedlab.lipm.balance import scale_to_robot
from bipedlab.lipm.dcm import AdjustmentWeights
from bipedlab.lipm.kinematics import pelvis_position
from bipedlab.lipm.robot_model import require_mujoco
from bipedlab.lipm.robots import Robot, get_robot
from bipedlab.lipm.walking_controller import (
    MeasuredState,
    ServoLimits,
    WalkingController,
    WalkingParams,
    torque_limited,
)
from bipedlab.sim.feedforward import foot_weights, planned_qpos, servo_feedforward
from bipedlab.sim.models import SimModel, load_sim_model

SETTLE_TIME = 1.0
"""Standing time before the first command, s."""

CONTROL_PERIOD = 0.004
"""Controller period, s (250 Hz)."""

LAST_ROW_TIME = 2.0
"""How long the last command row lasts when it is not a stop, s (then the robot is stopped)."""

STOP_TIME = 3.0
"""Standing time allowed after the last command to come to rest, s."""

FALL_TILT = math.radians(60.0)
"""Torso tilt beyond which the robot has fallen, rad."""

FALL_HEIGHT_RATIO = 0.5
"""Fallen when the CoM is below this share of z_c."""

AT_REST_SPEED = 0.05
"""CoM speed below which the robot stands still, m/s."""

SATURATED = 0.999
"""Torque ratio from which a servo counts as saturated."""

SINGLE_SUPPORT_SHARE = 0.95
"""A foot carrying at least this share of the load is the single support (for the CoP margin)."""

COMMAND_PARAMS: dict[str, WalkingParams] = {
    # The OP3's 0.07 m description width leaves 1 cm for inward step adjustment above its 0.06 m
    # soles-touching limit; 0.08 m leaves 2 cm. Step time 0.32 s: the feedback gait of sim.tuning.
    # The OP3's soft servos (kp 21.1 N m/rad, damping 1.084 N m s/rad: a 51 ms lag) land its swing
    # foot 1-2 cm wider than aimed and put its CoP 1-3 cm off the reference ZMP: hence the
    # landing bias, the CoP feedback and a lateral step weight that keeps the width while the DCM
    # is caught forward; a goal lead of 3 cm corrects drift without catching up (tuned on the
    # issue-14 scenarios: turn, sidestep, backward, the command sequence, pushes at 40 phases).
    "op3": WalkingParams(
        step_time=0.32,
        step_width=0.08,
        step_height=0.025,
        step_box=((-0.06, 0.06), (0.14, 0.16)),
        max_turn=1.0,
        weights=AdjustmentWeights(step_lateral=10.0),
        goal_lead=(0.03, 0.3),
        landing_learning=0.3,
        max_landing_bias=0.015,
        cop_gain=10.0,
        cop_leak=0.3,
        max_cop_correction=0.03,
    ),
    # The T1's 0.6 s step of its planned gait (0.46 s single + 0.14 s double support) is all single
    # support here, and its DCM grows 12-fold over it: with 0.45 s and the landing point frozen at
    # half the step it stays up longest (a 0.3 m/s command: 6 s and more instead of 2.2 s).
    "t1": WalkingParams(step_time=0.45, freeze=0.5),
}
"""Controller parameters per robot, tuned in MuJoCo; absent: :class:`WalkingParams` defaults."""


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


@dataclass(frozen=True)
class PhasePush:
    """A horizontal push on the torso at a phase of a step.

    Attributes
    ----------
    impulse : float
        N s (positive: forward / to the left of the torso's heading).
    direction : str
        ``"lateral"`` or ``"sagittal"``.
    step : int
        Index of the controller's step (footsteps landed so far) during which it starts.
    phase : float
        Share of that step elapsed when it starts, in [0, 1).
    duration : float
        s.
    """

    impulse: float
    direction: str
    step: int
    phase: float
    duration: float = 0.1

    def __post_init__(self):
        if self.direction not in ("lateral", "sagittal"):
            raise ParameterError("push direction", self.direction, "'lateral' or 'sagittal'")
        check_range("push phase", self.phase, 0.0, 1.0, high_open=True)
        check_range("push duration", self.duration, 0.0, 5.0, low_open=True, unit="s")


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
        Achieved mean (vx, vy, wz) in the torso heading frame, m/s and rad/s.
    mean_speed, peak_speed : float
        Mean and peak horizontal CoM speed over two-step windows, m/s.
    tracking_error : float | None
        Largest of |achieved - commanded| / |commanded| over the linear velocity (as a vector) and
        the turn rate, among those commanded; ``None`` for a stop.
    measured_from : float
        Start of the steady part (after the acceleration limits and two steps), s.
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
    """Outcome of :func:`simulate_command_walk` (SI units; ``final_pose`` yaw in degrees).

    ``summary()`` holds the keys scripts rely on: ``final_pose`` [x m, y m, yaw deg] (the measured
    midpoint of the ankles and torso heading), ``mean_speed`` (m/s, commanded part), ``turn_rate``
    (rad/s, commanded part), ``segments``, ``steps_adjusted``, ``min_cop_margin`` (m),
    ``saturated_fraction``, ``pushes_survived``.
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
    pushes: int
    pushes_survived: int
    ik_failures: int
    sim_time: float
    wall_time: float
    trace: dict = field(repr=False)

    def summary(self) -> dict:
        """JSON-ready scalars and segments (NaN as None), without the trace.

        Returns
        -------
        dict
            The report's fields (units as in :class:`CommandWalkReport`), ``segments`` a list of
            dicts of :class:`Segment`'s fields.
        """

        def clean(v):
            if isinstance(v, float) and not math.isfinite(v):
                return None
            if isinstance(v, (tuple, list)):
                return [clean(x) for x in v]
            return v

        out = {
            k: getattr(self, k)
            for k in (
                "robot",
                "model_source",
                "fell",
                "fall_time",
                "fall_reason",
                "standing_at_end",
                "final_pose",
                "mean_speed",
                "turn_rate",
                "steps",
                "step_time",
                "steps_adjusted",
                "min_cop_margin",
                "saturated_fraction",
                "torque_clipped_fraction",
                "pushes",
                "pushes_survived",
                "ik_failures",
                "sim_time",
                "wall_time",
            )
        }
        out["segments"] = [
            {k: clean(getattr(s, k)) for k in Segment.__dataclass_fields__} for s in self.segments
        ]
        return {k: clean(v) for k, v in out.items()}


def servo_limits(sim: SimModel) -> ServoLimits:
    """The leg servos' limits read from the model (robot convention).

    Parameters
    ----------
    sim : SimModel

    Returns
    -------
    ServoLimits
        Speed ``forcerange / damping`` (rad/s), torque limit (N m), position gain (N m/rad).
    """
    m = sim.model
    torque = np.abs(sim.torque_limits()).max(axis=1)
    damping = np.maximum(m.dof_damping[sim.leg_dofs], 1e-6)
    return ServoLimits(speed=torque / damping, torque=torque, kp=sim.leg_kp)


def _rpy(xmat) -> tuple[float, float, float]:
    return (
        math.atan2(xmat[7], xmat[8]),
        math.asin(max(-1.0, min(1.0, -xmat[6]))),
        math.atan2(xmat[3], xmat[0]),
    )


def _contacts(sim: SimModel, data, mujoco) -> tuple[np.ndarray, np.ndarray, bool]:
    """Sole CoP (2,) (NaN without load), per-foot normal force (2,), whether the floor touches
    anything but the feet and shanks' ankle bodies."""
    model = sim.model
    force6 = np.zeros(6)
    per_foot = np.zeros(2)
    moment = np.zeros(2)
    foreign = False
    allowed = set(sim.foot_bodies) | {int(model.body_parentid[b]) for b in sim.foot_bodies}
    for i in range(data.ncon):
        con = data.contact[i]
        g1, g2 = int(con.geom1), int(con.geom2)
        if sim.floor_geom not in (g1, g2):
            continue
        other = g2 if g1 == sim.floor_geom else g1
        body = int(model.geom_bodyid[other])
        if body not in allowed:
            foreign = True
            continue
        side = 0 if other in sim.foot_geoms[0] else 1 if other in sim.foot_geoms[1] else -1
        if side < 0:
            continue
        mujoco.mj_contactForce(model, data, i, force6)
        fn = float(force6[0])
        per_foot[side] += fn
        moment += fn * con.pos[:2]
    total = per_foot.sum()
    cop = moment / total if total > 1e-9 else np.full(2, np.nan)
    return cop, per_foot, foreign


def _cop_margin(robot: Robot, cop, per_foot, feet, feet_yaw) -> float:
    """Distance of the CoP inside the single-support sole's rectangle, m (NaN in double support)."""
    total = per_foot.sum()
    if total <= 0 or not np.isfinite(cop[0]):
        return math.nan
    side = int(np.argmax(per_foot))
    if per_foot[side] < SINGLE_SUPPORT_SHARE * total:
        return math.nan
    code = 1 if side == 0 else -1
    c, s = math.cos(feet_yaw[side]), math.sin(feet_yaw[side])
    d = cop - feet[side, :2]
    lx = c * d[0] + s * d[1] - robot.sole_center[0]
    ly = -s * d[0] + c * d[1] - code * robot.sole_center[1]
    return min(robot.foot_length / 2 - abs(lx), robot.foot_width / 2 - abs(ly))


def _command_at(rows: list[CommandRow], t: float) -> CommandRow:
    current = rows[0]
    for r in rows:
        if r.time <= t + 1e-12:
            current = r
    return current


def simulate_command_walk(
    robot: Robot | str,
    commands,
    model=None,
    params: WalkingParams | None = None,
    pushes=(),
    *,
    settle_time: float = SETTLE_TIME,
    stop_time: float = STOP_TIME,
    control_period: float = CONTROL_PERIOD,
    servo_feedforward_on: bool = True,
    torque_clip: bool = True,
    scale_balance: bool = True,
    speed_share: float = 1.0,
) -> CommandWalkReport:
    """Walk the command table on the MuJoCo model of ``robot`` and measure it.

    Parameters
    ----------
    robot : Robot or str
    commands : sequence of CommandRow or (t, vx, vy, wz)
        From t (s, since the first command) on, the velocity command (m/s, m/s, rad/s).
    model : SimModel or path-like, optional
        Default :func:`bipedlab.sim.models.load_sim_model`.
    params : WalkingParams, optional
        Default :data:`COMMAND_PARAMS` of the robot.
    pushes : sequence of PhasePush
    settle_time, stop_time : float
        Standing before the first command, and the most standing after the last one, s.
    control_period : float
        s (rounded to a multiple of the physics step).
    servo_feedforward_on : bool
        Add the quasi-static servo feedforward.
    torque_clip : bool
        Clip the servo targets to the torque limits around the measured angles.
    scale_balance : bool
        Scale the controller's balance gains to the robot's mass and servo stiffness
        (:func:`bipedlab.lipm.balance.scale_to_robot`, the rule of ``sim walk --feedback``; a no-op
        on the OP3, 6.6-fold on the Booster T1).
    speed_share : float
        The controller moves the joint targets at most at this share of the servos' speed
        ``forcerange / damping`` (in (0, 1]): below 1 the damping leaves torque to hold and
        accelerate the legs (on the OP3, 0.6 keeps the servos off their limits but caps the walk
        near 0.2 m/s).

    Returns
    -------
    CommandWalkReport
    """
    mujoco = require_mujoco()
    robot = get_robot(robot)
    rows = check_commands(commands)
    if rows[-1].is_stop:
        end = rows[-1].time
    else:
        end = rows[-1].time + LAST_ROW_TIME
        rows = rows + [CommandRow(end, 0.0, 0.0, 0.0)]
    sim = model if isinstance(model, SimModel) else load_sim_model(robot, model)
    m = sim.model
    substeps = max(1, int(round(control_period / m.opt.timestep)))
    dt = substeps * m.opt.timestep
    limits = servo_limits(sim)
    check_range("speed_share", speed_share, 0.0, 1.0, low_open=True)
    planned = replace(limits, speed=speed_share * limits.speed)
    params = params or COMMAND_PARAMS.get(robot.name, WalkingParams())
    if scale_balance:
        com_height = params.com_height if params.com_height is not None else robot.gait.com_height
        balance = scale_to_robot(
            params.balance,
            mass=sim.mass,
            com_height=com_height,
            servo_kp=float(sim.leg_kp[robot.role_index("ankle_pitch")]),
            leg_length=robot.leg_length,
        )
        params = replace(params, balance=balance)
    ctrl = WalkingController(robot, dt, params, servo=planned)
    signs = sim.leg_signs
    actuators = sim.leg_actuators

    # Start: standing on the nominal stance, soles on the floor.
    w = ctrl.width
    state0 = MeasuredState(
        np.zeros(2), np.zeros(2), np.array([[0, w / 2, 0], [0, -w / 2, 0]]), np.zeros(2)
    )
    q0 = ctrl.step(state0)
    data = mujoco.MjData(m)
    pelvis0 = pelvis_position(robot, np.array([[*ctrl.com, ctrl.com_height]]), np.zeros(1))
    data.qpos[:] = planned_qpos(sim, pelvis0, np.zeros(1), q0[None])[0]
    mujoco.mj_kinematics(m, data)
    data.qpos[2] -= sim.ankle_positions(data)[:, 2].min() - sim.sole_depth
    data.ctrl[:] = 0.0
    data.ctrl[actuators] = q0 * signs
    mujoco.mj_forward(m, data)

    torso = sim.torso_body
    angular = slice(int(m.body_dofadr[torso]) + 3, int(m.body_dofadr[torso]) + 6)
    torque_lim = limits.torque
    n_settle = int(round(settle_time / dt))
    n_total = n_settle + int(round((end + stop_time) / dt))
    keys = (
        "time",
        "com",
        "com_velocity",
        "rpy",
        "feet",
        "feet_yaw",
        "command",
        "support",
        "saturated",
        "clipped",
        "margin",
        "zmp_ref",
        "com_ref",
        "cop",
        "rate_limited",
    )
    tr = {k: [] for k in keys}
    fell, fall_time, fall_reason = False, None, ""
    min_height = FALL_HEIGHT_RATIO * ctrl.com_height
    push_list = list(pushes)
    push_start: list[float | None] = [None] * len(push_list)
    rest_ticks = 0
    wall0 = wallclock.perf_counter()
    cop, per_foot = np.full(2, np.nan), np.zeros(2)
    t = -settle_time
    for k in range(n_total):
        t = (k - n_settle) * dt
        mujoco.mj_subtreeVel(m, data)
        xmat = data.xmat[torso]
        roll, pitch, yaw = _rpy(xmat)
        com = data.subtree_com[torso].copy()
        vel = data.subtree_linvel[torso].copy()
        feet = sim.ankle_positions(data)
        feet_yaw = np.array([math.atan2(data.xmat[b][3], data.xmat[b][0]) for b in sim.foot_bodies])
        ang = data.qvel[angular]
        cop, per_foot, foreign = _contacts(sim, data, mujoco)
        if math.cos(roll) * math.cos(pitch) < math.cos(FALL_TILT) or com[2] < min_height or foreign:
            fell, fall_time = True, t
            fall_reason = (
                "a link other than the feet touched the floor"
                if foreign
                else "the CoM dropped"
                if com[2] < min_height
                else "the torso tipped over"
            )
            break
        row = _command_at(rows, t) if t >= 0 else CommandRow(0.0, 0.0, 0.0, 0.0)
        ctrl.command(row.vx, row.vy, row.wz)
        state = MeasuredState(
            com[:2], vel[:2], feet, feet_yaw, roll, pitch, float(ang[0]), float(ang[1]), cop
        )
        q = ctrl.step(state)
        target = q * signs
        if servo_feedforward_on:
            left, right = ctrl.foot_references()
            pel_yaw = left[3] + 0.5 * math.remainder(right[3] - left[3], 2 * math.pi)
            pel = pelvis_position(
                robot, np.array([[*ctrl.com, ctrl.com_height]]), np.array([pel_yaw])
            )
            # The commanded pose moving with the reference CoM's LIPM velocity and acceleration
            # (finite differences of a trajectory replanned every tick would turn its small jumps
            # into large accelerations): the ground wrench then has its CoP on the reference ZMP.
            acc = ctrl.omega**2 * (ctrl.com - ctrl.zmp)
            window = []
            for sgn in (-1.0, 0.0, 1.0):
                shift = sgn * ctrl.vel * dt + 0.5 * sgn * sgn * acc * dt * dt
                pw = pel.copy()
                pw[0, :2] += shift
                window.append(planned_qpos(sim, pw, np.array([pel_yaw]), q[None])[0])
            share = foot_weights(ctrl.zmp[None], left[None], right[None], np.array([ctrl.support]))
            torque = servo_feedforward(
                sim,
                np.array(window),
                dt,
                np.repeat(share, len(window)),
                np.tile(left[:3], (len(window), 1)),
                np.tile(right[:3], (len(window), 1)),
            )[1]
            target = target + torque / sim.leg_kp
        measured_q = data.qpos[sim.leg_qpos]
        if torque_clip:
            target, clipped = torque_limited(target, measured_q, limits)
        else:
            clipped = np.zeros(len(target), dtype=bool)
        data.ctrl[actuators] = target
        # Pushes: start at their step and phase, last their duration.
        data.xfrc_applied[torso, :3] = 0.0
        for i, push in enumerate(push_list):
            if (
                push_start[i] is None
                and ctrl.mode == "walking"
                and len(ctrl.footsteps) == push.step
                and ctrl.t >= push.phase * ctrl.T
            ):
                push_start[i] = t
            if push_start[i] is not None and push_start[i] <= t < push_start[i] + push.duration:
                heading = yaw + (math.pi / 2 if push.direction == "lateral" else 0.0)
                data.xfrc_applied[torso, :2] += (push.impulse / push.duration) * np.array(
                    [math.cos(heading), math.sin(heading)]
                )
        if t >= 0:
            tr["time"].append(t)
            tr["com"].append(com)
            tr["com_velocity"].append(vel[:2])
            tr["rpy"].append((roll, pitch, yaw))
            tr["feet"].append(feet)
            tr["feet_yaw"].append(feet_yaw)
            tr["command"].append((row.vx, row.vy, row.wz))
            tr["support"].append(ctrl.support)
            # Saturated: a servo at its torque limit, or asked for more than the clip let through
            # (the clip keeps the output just under the limit; the joint lags its target all the
            # same).
            tr["saturated"].append(
                bool(
                    clipped.any()
                    or np.any(np.abs(data.actuator_force[actuators]) >= SATURATED * torque_lim)
                )
            )
            tr["clipped"].append(bool(clipped.any()))
            tr["margin"].append(_cop_margin(robot, cop, per_foot, feet, feet_yaw))
            tr["zmp_ref"].append(ctrl.zmp.copy())
            tr["com_ref"].append(ctrl.com.copy())
            tr["cop"].append(cop.copy())
            tr["rate_limited"].append(ctrl.rate_limited)
            if t > end:
                rest_ticks = (
                    rest_ticks + 1
                    if (ctrl.mode == "standing" and np.linalg.norm(vel[:2]) < AT_REST_SPEED)
                    else 0
                )
                if rest_ticks * dt >= 0.5:
                    break
        mujoco.mj_step(m, data, substeps)
    wall = wallclock.perf_counter() - wall0
    trace = {k: np.array(v) for k, v in tr.items()}
    return _summarize(
        robot,
        sim,
        ctrl,
        rows,
        end,
        trace,
        fell,
        fall_time,
        fall_reason,
        rest_ticks * dt >= 0.5,
        push_start,
        wall,
    )


def _windowed_velocity(trace: dict, t0: float, t1: float, window: float):
    """Mean heading-frame velocity (vx, vy, wz) over [t0, t1] and the speeds (m/s) of consecutive
    ``window``-long pieces."""
    t = trace["time"]
    sel = np.flatnonzero((t >= t0 - 1e-9) & (t <= t1 + 1e-9))
    if len(sel) < 2:
        return (math.nan, math.nan, math.nan), np.array([])
    yaw = np.unwrap(trace["rpy"][:, 2])
    com = trace["com"][:, :2]
    edges = np.arange(t[sel[0]], t[sel[-1]] + 1e-9, window)
    if len(edges) < 2:
        edges = np.array([t[sel[0]], t[sel[-1]]])
    idx = np.searchsorted(t, edges - 1e-9)
    idx = np.minimum(idx, len(t) - 1)
    speeds, local = [], []
    for a, b in zip(idx[:-1], idx[1:]):
        d = com[b] - com[a]
        h = 0.5 * (yaw[a] + yaw[b])
        c, s = math.cos(h), math.sin(h)
        span = t[b] - t[a]
        local.append((c * d[0] + s * d[1], -s * d[0] + c * d[1]))
        speeds.append(float(np.hypot(*d)) / span)
    span = t[idx[-1]] - t[idx[0]]
    mean_local = np.sum(local, axis=0) / span
    wz = (yaw[idx[-1]] - yaw[idx[0]]) / span
    return (float(mean_local[0]), float(mean_local[1]), float(wz)), np.array(speeds)


def _summarize(
    robot, sim, ctrl, rows, end, trace, fell, fall_time, fall_reason, at_rest, push_start, wall
) -> CommandWalkReport:
    t = trace["time"]
    window = 2.0 * ctrl.step_time
    accel = np.asarray(ctrl.params.max_accel)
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
        vel, speeds = _windowed_velocity(trace, start, last, window)
        error = None
        if not r.is_stop:
            errs = []
            lin = np.hypot(r.vx, r.vy)
            if lin > 0:
                errs.append(float(np.hypot(vel[0] - r.vx, vel[1] - r.vy)) / lin)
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
    commanded = (t >= 0) & (t <= end)
    if commanded.sum() > 1:
        vel, speeds = _windowed_velocity(trace, 0.0, min(end, t[-1]), window)
        mean_speed = float(speeds.mean()) if len(speeds) else math.nan
        yaw = np.unwrap(trace["rpy"][:, 2])
        last = int(np.flatnonzero(commanded)[-1])
        turn_rate = float((yaw[last] - yaw[0]) / max(t[last], 1e-9))
        saturated = float(np.mean(trace["saturated"][commanded]))
        clipped = float(np.mean(trace["clipped"][commanded]))
    else:
        mean_speed = turn_rate = saturated = clipped = math.nan
    margins = trace["margin"] if len(t) else np.array([])
    finite = margins[np.isfinite(margins)] if len(margins) else margins
    if len(t):
        mid = trace["feet"][-1, :, :2].mean(axis=0)
        final = (float(mid[0]), float(mid[1]), math.degrees(float(trace["rpy"][-1, 2])))
    else:
        final = (math.nan, math.nan, math.nan)
    pushed = [s for s in push_start if s is not None]
    survived = sum(1 for s in pushed if not fell or (fall_time is not None and fall_time < s))
    return CommandWalkReport(
        robot=robot.name,
        model_source=sim.source,
        fell=fell,
        fall_time=fall_time,
        fall_reason=fall_reason,
        standing_at_end=(not fell) and at_rest,
        final_pose=final,
        mean_speed=mean_speed,
        turn_rate=turn_rate,
        segments=tuple(segments),
        steps=len(ctrl.footsteps),
        step_time=ctrl.step_time,
        steps_adjusted=ctrl.steps_adjusted,
        min_cop_margin=float(finite.min()) if len(finite) else math.nan,
        saturated_fraction=saturated,
        torque_clipped_fraction=clipped,
        pushes=len(pushed),
        pushes_survived=survived,
        ik_failures=ctrl.ik_failures,
        sim_time=float(t[-1]) if len(t) else 0.0,
        wall_time=wall,
        trace=trace,
    )


__all__ = [
    "COMMAND_PARAMS",
    "COMMAND_SEQUENCE",
    "CommandRow",
    "CommandWalkReport",
    "PhasePush",
    "Segment",
    "check_commands",
    "constant_command",
    "parse_commands",
    "servo_limits",
    "simulate_command_walk",
]
