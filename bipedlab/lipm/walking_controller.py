"""Walking on command: a velocity-driven walking controller that replans every step from the DCM.

``WalkingController(robot).command(vx, vy, wz)`` sets a velocity command (m/s forward and to the
left in the robot's heading frame, rad/s counter-clockwise); every control tick
``step(measured_state)`` returns the 12 leg joint targets (the robot's convention). Like a robot's
walking module (the OP3's, placo's) it starts, walks, turns and stops on its own:

1. **Command.** The command moves toward the requested one at most at the acceleration limits
   (:attr:`WalkingParams.max_accel`) and is clipped to :attr:`WalkingParams.max_speed`.
2. **Footsteps, replanned every tick from the measured DCM.** The next footstep's nominal pose
   follows the command over one step of duration T: forward ``vx T``; sideways the leading foot
   (the one on the side of the motion) opens the width by ``2 |vy| T`` and the trailing one closes
   it back; turning likewise, the leading foot turns by ``2 |wz| T`` relative to the stance foot and
   the trailing one realigns, so that the soles never cross (a two-step cycle averaging the
   command).
   Its DCM end offset is the periodic one (:func:`bipedlab.lipm.dcm.nominal_offset`), or the middle
   of the feet for the step that stops. From the measured DCM the step location **and** duration are
   then chosen by the step-adjustment QP of :func:`bipedlab.lipm.dcm.adjust_step` within the step
   box (:attr:`WalkingParams.step_box`) and the duration bounds; after :attr:`WalkingParams.freeze`
   of the step the landing point is kept (the swing foot could not follow late changes).
3. **CoM reference.** A LIPM state integrated in closed form; in single support the ZMP is the
   stance ankle moved by the DCM tracking law ``p = ankle + (1 + k / omega) (xi - xi_nom)`` toward
   the step's nominal DCM path (clipped to the sole less a margin): the CoP speeds a DCM that lags
   back up and slows one that leads, the step adjustment takes what the sole cannot;
   while standing and starting, the ZMP is set by the DCM law
   ``p = x + (1 + k / omega) (xi - x)`` that drives the DCM exponentially (rate k) to the target x
   (the middle of the feet, or the first stance foot's start offset). At touchdown the reference's
   DCM is moved toward the measured one (:attr:`WalkingParams.resync`), keeping its CoM position
   so that the pelvis target stays continuous.
4. **Swing foot.** A quintic from the swing foot's current reference position, velocity and
   acceleration to the (moving) target over the remaining step time, replanned every tick, and
   a ``64 h phi^3 (1 - phi)^3`` lift (peak h at mid-swing, zero vertical speed at lift-off and
   landing). **Landing bias**: on a straight step the swing foot aims at the planned landing less
   a bias learnt per foot in the stance foot's frame, ``beta <- beta + lambda (miss - beta)``
   with ``miss`` where it landed relative to where it aimed (:attr:`WalkingParams.landing_learning`):
   a soft robot's swing foot lands 1-2 cm wider than aimed, step after step, and the DCM
   adjustment would take each such miss for a disturbance.
5. **Joint targets.** The leg IK (:func:`bipedlab.lipm.kinematics.walk_ik`) for a level pelvis over
   the CoM reference, plus the ankle and hip strategies of :mod:`bipedlab.lipm.balance` (those of
   ``bipedlab.sim``'s balance feedback), then rate-limited to the
   servos' speed (:class:`ServoLimits`).
6. **Centre-of-pressure feedback** (with a measured CoP, :attr:`MeasuredState.cop`; Kajita's
   damping control). A position-controlled ankle puts the CoP where the servos' errors put it,
   not on the reference ZMP (on the OP3 in MuJoCo 1-3 cm ahead and 1.6 cm inward of it): each
   stance ankle integrates ``theta' = K (p_ref - p_measured) - theta / T`` in its sole's frame
   (pitch from the forward error, roll from the sideways one; :attr:`WalkingParams.cop_gain`,
   :attr:`WalkingParams.cop_leak`).

Frames as in :mod:`bipedlab.lipm`: world x forward, y left, z up; yaw counter-clockwise; SI units.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from bipedlab.errors import ParameterError, UnreachableError, check_range
from bipedlab.lipm.balance import BalanceGains, pelvis_shift, strategy_angles
from bipedlab.lipm.dcm import AdjustmentWeights, adjust_step, dcm, natural_frequency, nominal_offset
from bipedlab.lipm.kinematics import LEFT, RIGHT, pelvis_position, walk_ik
from bipedlab.lipm.pendulum import lipm_state
from bipedlab.lipm.robots import Robot, get_robot
from bipedlab.spatial import mean_yaw, rot2, wrap

STANDING, STARTING, WALKING = "standing", "starting", "walking"
"""Controller modes."""

STRAIGHT_STEP = 0.15
"""Largest yaw between the swing foot's target and the stance foot for which the landing bias is
learnt and applied, rad (a turning step misses in other ways)."""


@dataclass(frozen=True)
class ServoLimits:
    """What the leg servos can do, per joint in :attr:`Robot.joint_names` order.

    Attributes
    ----------
    speed : numpy.ndarray
        (12,) largest joint speed, rad/s.
    torque : numpy.ndarray
        (12,) torque limit, N m.
    kp : numpy.ndarray
        (12,) position gain, N m/rad.
    """

    speed: np.ndarray
    torque: np.ndarray
    kp: np.ndarray


@dataclass(frozen=True)
class WalkingParams:
    """Parameters of :class:`WalkingController`; ``None`` takes the robot's default gait.

    Attributes
    ----------
    step_time : float
        Nominal step duration T (single support; the exchange is instantaneous), s.
    step_width : float
        Nominal lateral distance between the ankles, m.
    com_height : float
        z_c, m.
    step_height : float
        Swing-foot lift, m.
    max_speed : tuple[float, float, float, float]
        Largest forward, backward, sideways speed (m/s) and turn rate (rad/s) of a command.
    max_accel : tuple[float, float, float]
        Acceleration limits of the command: forward, sideways (m/s^2), turning (rad/s^2).
    step_box : tuple[tuple[float, float], tuple[float, float]] | None
        ((back, inner), (front, outer)) limits of the next ankle relative to the stance ankle in the
        stance foot's frame, lateral measured toward the swing side, m; ``None``: from the robot's
        :class:`~bipedlab.lipm.robots.StepLimits`.
    duration_bounds : tuple[float, float] | None
        Step durations the timing adjustment may choose, s; ``None``: (0.8 T, 1.3 T).
    weights : AdjustmentWeights
        Of the step-adjustment QP.
    freeze : float
        Share of the step after which the landing point is no longer changed.
    min_remaining : float
        The timing adjustment leaves at least this much of the step, s.
    start_time : float
        Time to move the DCM onto the first stance foot before the first step, s.
    stand_gain : float
        k of the standing/starting DCM law, 1/s.
    resync : float
        Share of the DCM error (measured - reference) taken into the reference at touchdown.
    max_turn : float | None
        Largest yaw between the feet, rad; ``None``: the robot's limit.
    zmp_gain : float
        k of the single-support DCM tracking law that moves the ZMP within the sole (1/s; 0: the
        ZMP stays on the ankle and only the steps catch the DCM, which cannot speed a lagging walk
        back up).
    zmp_margin : float
        The tracking ZMP stays this far inside the sole's edges, m.
    pose_gain : float
        Share of the gap between the goal pose (the command integrated) and the feet's middle after
        the next step that the nominal step takes up.
    pose_reach : float
        Largest such correction of a nominal step, m (and pose_reach / (width / 2) rad of yaw).
    goal_lead : tuple[float, float]
        How far the goal pose may run ahead of the feet's middle, m and rad.
    bias_time : float
        Time constant of the integral action that, while standing, moves the pelvis along the
        heading until the measured CoM is on the reference (a CoM offset estimate), s; 0: off.
    max_bias : float
        Largest such pelvis shift, m.
    cop_gain : float
        K of the CoP feedback, rad/s per m of CoP error (0: off).
    cop_leak : float
        Its time constant T, s (the correction decays back to zero without an error).
    max_cop_correction : float
        Largest CoP-feedback ankle correction, rad.
    landing_learning : float
        lambda of the landing-bias estimate (0: off).
    max_landing_bias : float
        Largest landing bias per axis, m.
    balance : BalanceGains
    """

    step_time: float | None = None
    step_width: float | None = None
    com_height: float | None = None
    step_height: float | None = None
    max_speed: tuple[float, float, float, float] = (0.5, 0.25, 0.15, 1.5)
    max_accel: tuple[float, float, float] = (0.5, 0.5, 3.0)
    step_box: tuple[tuple[float, float], tuple[float, float]] | None = None
    duration_bounds: tuple[float, float] | None = None
    weights: AdjustmentWeights = field(default_factory=AdjustmentWeights)
    freeze: float = 0.75
    min_remaining: float = 0.06
    start_time: float = 0.4
    stand_gain: float = 8.0
    resync: float = 0.5
    max_turn: float | None = None
    pose_gain: float = 0.5
    pose_reach: float = 0.02
    goal_lead: tuple[float, float] = (0.1, 0.3)
    bias_time: float = 0.3
    zmp_gain: float = 8.0
    zmp_margin: float = 0.02
    max_bias: float = 0.02
    cop_gain: float = 0.0
    cop_leak: float = 1.0
    max_cop_correction: float = 0.1
    landing_learning: float = 0.0
    max_landing_bias: float = 0.04
    balance: BalanceGains = field(default_factory=BalanceGains)


@dataclass
class MeasuredState:
    """What the controller reads at a tick (a real robot: IMU, encoders, foot sensors or FK).

    Attributes
    ----------
    com, com_velocity : numpy.ndarray
        (2,) or (3,) measured CoM position (m) and velocity (m/s), world frame; only x, y are used.
    feet : numpy.ndarray
        (2, 3) left and right ankle centres' ground projections (x, y used), m.
    feet_yaw : numpy.ndarray
        (2,) left and right foot headings, rad.
    roll, pitch, roll_rate, pitch_rate : float
        Torso attitude (rad) and rates (rad/s); zero when unknown.
    cop : numpy.ndarray | None
        (2,) measured centre of pressure of the ground reaction (foot force sensors), world frame,
        m; ``None`` (or NaN) when unknown or airborne.
    """

    com: np.ndarray
    com_velocity: np.ndarray
    feet: np.ndarray
    feet_yaw: np.ndarray
    roll: float = 0.0
    pitch: float = 0.0
    roll_rate: float = 0.0
    pitch_rate: float = 0.0
    cop: np.ndarray | None = None


@dataclass(frozen=True)
class Footstep:
    """A landed step.

    Attributes
    ----------
    side : int
        +1 left, -1 right.
    pose : tuple[float, float, float]
        Planned landing (x, y, yaw), m and rad.
    nominal : tuple[float, float]
        The nominal landing (x, y) of the command alone, m.
    duration : float
        Step duration, s.
    adjusted : bool
        Whether the DCM adjustment moved it (> 5 mm) or retimed it (> 10 ms).
    """

    side: int
    pose: tuple[float, float, float]
    nominal: tuple[float, float]
    duration: float
    adjusted: bool


def _quintic_step(x0, v0, a0, x1, remaining: float, dt: float):
    """Position, velocity, acceleration ``dt`` later on the quintic from (x0, v0, a0) to (x1, 0, 0)
    over ``remaining`` seconds (arrays broadcast)."""
    if remaining <= dt:
        z = np.zeros_like(np.asarray(x0, dtype=float))
        return np.asarray(x1, dtype=float) + z, z, z
    r = remaining
    d = np.asarray(x1, dtype=float) - x0
    c3 = (20 * d - 12 * v0 * r - 3 * a0 * r * r) / (2 * r**3)
    c4 = (-30 * d + 16 * v0 * r + 3 * a0 * r * r) / (2 * r**4)
    c5 = (12 * d - 6 * v0 * r - a0 * r * r) / (2 * r**5)
    t = dt
    x = x0 + v0 * t + 0.5 * a0 * t * t + c3 * t**3 + c4 * t**4 + c5 * t**5
    v = v0 + a0 * t + 3 * c3 * t * t + 4 * c4 * t**3 + 5 * c5 * t**4
    a = a0 + 6 * c3 * t + 12 * c4 * t * t + 20 * c5 * t**3
    return x, v, a


class WalkingController:
    """Velocity-commanded walking with online DCM step adjustment (see the module docstring).

    Parameters
    ----------
    robot : Robot or str
    dt : float
        Control period, s.
    params : WalkingParams, optional
    servo : ServoLimits, optional
        Rate-limits the joint targets to the servos' speed; ``None``: no limit.

    Attributes
    ----------
    footsteps : list[Footstep]
        Steps landed so far.
    mode : str
        ``"standing"``, ``"starting"`` or ``"walking"``.
    rate_limited : bool
        Whether the last targets were slowed to the servos' speed.
    com_bias : float
        The integral action's pelvis shift along the heading, m (:attr:`WalkingParams.bias_time`).
    """

    def __init__(
        self,
        robot: Robot | str,
        dt: float,
        params: WalkingParams | None = None,
        servo: ServoLimits | None = None,
    ):
        self.robot = get_robot(robot)
        self.dt = check_range("dt", dt, 0.0, 0.1, low_open=True, unit="s")
        p = params or WalkingParams()
        g = self.robot.gait
        lim = self.robot.limits
        self.step_time = (
            p.step_time if p.step_time is not None else (g.single_support + g.double_support)
        )
        self.width = p.step_width if p.step_width is not None else g.step_width
        self.com_height = p.com_height if p.com_height is not None else g.com_height
        self.step_height = p.step_height if p.step_height is not None else g.step_height
        check_range("step_time", self.step_time, 0.1, 2.0, unit="s")
        check_range("step_width", self.width, lim.min_width, lim.max_width, unit="m")
        self.box = np.array(
            p.step_box
            if p.step_box is not None
            else ((-lim.max_backward, lim.min_width), (lim.max_length, lim.max_width))
        )
        self.bounds = p.duration_bounds or (0.8 * self.step_time, 1.3 * self.step_time)
        self.max_turn = p.max_turn if p.max_turn is not None else lim.max_turn
        self.params = p
        self.servo = servo
        self.omega = natural_frequency(self.com_height)
        self.target = np.zeros(3)
        self.cmd = np.zeros(3)
        self.mode = STANDING
        self.footsteps: list[Footstep] = []
        self.ik_failures = 0
        self.last_ik_error = ""
        self._initialized = False
        self._last_q: np.ndarray | None = None
        self.com_bias = 0.0
        self.rate_limited = False
        self.landing_bias = {LEFT: np.zeros(2), RIGHT: np.zeros(2)}
        self.cop_correction = np.zeros((2, 2))  # per leg: ankle pitch, roll (canonical), rad

    # ------------------------------------------------------------------ command

    def command(self, vx: float, vy: float = 0.0, wz: float = 0.0) -> None:
        """Request a velocity in the robot's heading frame.

        Values beyond :attr:`WalkingParams.max_speed` are clipped; the command itself moves toward
        the request at the acceleration limits. All zero: stop (the robot closes its feet and
        stands).

        Parameters
        ----------
        vx : float
            Forward speed, m/s.
        vy : float
            Leftward speed, m/s.
        wz : float
            Turn rate, rad/s, counter-clockwise.

        Returns
        -------
        None

        Raises
        ------
        ParameterError
            For a value that is not finite.
        """
        fwd, back, side, turn = self.params.max_speed
        for name, v in (("vx", vx), ("vy", vy), ("wz", wz)):
            if not math.isfinite(v):
                raise ParameterError(name, v, "a finite number")
        self.target = np.array(
            [min(max(vx, -back), fwd), min(max(vy, -side), side), min(max(wz, -turn), turn)]
        )

    @property
    def steps_adjusted(self) -> int:
        """Footsteps the DCM adjustment moved (> 5 mm) or retimed (> 10 ms) so far.

        Returns
        -------
        int
        """
        return sum(f.adjusted for f in self.footsteps)

    # ------------------------------------------------------------------ planning

    def _update_command(self) -> None:
        accel = np.asarray(self.params.max_accel) * self.dt
        self.cmd = self.cmd + np.clip(self.target - self.cmd, -accel, accel)

    def _stopping(self) -> bool:
        return not np.any(self.target) and float(np.max(np.abs(self.cmd))) < 1e-9

    def _nominal(self, stance: np.ndarray, side_st: int, T: float, stop: bool):
        """Nominal next ankle (x, y), yaw and DCM end offset for the command, world frame."""
        vx, vy, wz = self.cmd
        s_sw = -side_st
        lead_turn = wz * s_sw > 0
        dyaw = float(np.clip(2.0 * wz * T, -self.max_turn, self.max_turn)) if lead_turn else 0.0
        lead_side = vy * s_sw > 0
        width = self.width + (2.0 * abs(vy) * T if lead_side else 0.0)
        width = float(np.clip(width, self.box[0, 1], self.box[1, 1]))
        yaw = stance[2]
        centre = np.array([0.0, s_sw * width / 2])
        local = rot2(dyaw / 2) @ np.array([vx * T, 0.0]) + centre + rot2(dyaw) @ centre
        u = stance[:2] + rot2(yaw) @ local
        # Pose tracking: the middle of the feet after this step is pulled toward the goal pose (the
        # command integrated), so that biases do not add up to a drift.
        goal_pos, goal_yaw = self._goal_after(T - (self.t if self.mode == WALKING else 0.0))
        gain, reach = self.params.pose_gain, self.params.pose_reach
        mid = 0.5 * (stance[:2] + u)
        u = u + np.clip(gain * (goal_pos - mid), -reach, reach)
        dyaw += float(
            np.clip(
                gain * wrap(goal_yaw - (yaw + 0.5 * dyaw)),
                -2 * reach / self.width,
                2 * reach / self.width,
            )
        )
        local = rot2(yaw).T @ (u - stance[:2])
        local[0] = float(np.clip(local[0], self.box[0, 0], self.box[1, 0]))
        u = stance[:2] + rot2(yaw) @ local
        if stop:
            b = 0.5 * (stance[:2] - u)
        else:
            # The offset of the periodic gait with this step (pose correction included): the step
            # less its alternating part is the mean displacement.
            alt = rot2(yaw) @ np.array([0.0, s_sw * (self.width + abs(vy) * T)])
            b = nominal_offset(u - stance[:2] - alt, alt, T, self.omega)
        return u, wrap(yaw + dyaw), b

    def _goal_after(self, horizon: float):
        """The goal pose ``horizon`` seconds ahead at the current command: (x, y), yaw."""
        vx, vy, wz = self.cmd
        yaw = self.goal[2] + 0.5 * wz * horizon
        pos = self.goal[:2] + rot2(yaw) @ np.array([vx, vy]) * horizon
        return pos, self.goal[2] + wz * horizon

    def _update_goal(self, state: MeasuredState) -> None:
        """Integrate the command into the goal pose, kept near the measured middle of the feet."""
        vx, vy, wz = self.cmd
        if self.mode == WALKING:  # not while the first step waits: no lead to catch up
            self.goal[:2] += rot2(self.goal[2]) @ np.array([vx, vy]) * self.dt
            self.goal[2] += wz * self.dt
        feet_yaw = np.asarray(state.feet_yaw, dtype=float)
        mid = np.asarray(state.feet, dtype=float)[:, :2].mean(axis=0)
        mid_yaw = mean_yaw(feet_yaw[0], feet_yaw[1])
        lead = self.params.goal_lead
        self.goal[:2] = mid + np.clip(self.goal[:2] - mid, -lead[0], lead[0])
        self.goal[2] = mid_yaw + float(np.clip(wrap(self.goal[2] - mid_yaw), -lead[1], lead[1]))

    def _start_offset(self, stance_side: int, yaw: float) -> np.ndarray:
        """DCM offset from the first stance ankle at the start of the first step: the end offset of
        a step that landed that foot, at the command the acceleration limits allow by then."""
        reach = np.asarray(self.params.max_accel) * self.params.start_time
        vx, vy, _ = np.clip(self.target, -reach, reach)
        T = self.step_time
        alt = rot2(yaw) @ np.array([0.0, stance_side * (self.width + abs(vy) * T)])
        return nominal_offset(rot2(yaw) @ np.array([vx * T, vy * T]), alt, T, self.omega)

    def _support_clip(self, zmp: np.ndarray) -> np.ndarray:
        """``zmp`` clipped to the box around both soles, in the feet's mean heading frame."""
        yaw = mean_yaw(self.feet[0, 2], self.feet[1, 2])
        rot = rot2(yaw)
        local = (self.feet[:, :2] - self.feet[:, :2].mean(axis=0)) @ rot
        half = np.array([self.robot.foot_length, self.robot.foot_width]) / 2
        lo, hi = local.min(axis=0) - half, local.max(axis=0) + half
        centre = self.feet[:, :2].mean(axis=0)
        return centre + rot @ np.clip(rot.T @ (zmp - centre), lo, hi)

    # ------------------------------------------------------------------ tick

    def _init(self, state: MeasuredState) -> None:
        self.feet = np.column_stack(
            [np.asarray(state.feet, dtype=float)[:, :2], np.asarray(state.feet_yaw, dtype=float)]
        )  # (2, 3) x, y, yaw
        self.com = np.asarray(state.com, dtype=float)[:2].copy()
        self.vel = np.zeros(2)
        self.zmp = self.com.copy()
        self.stand_target = self.feet[:, :2].mean(axis=0)
        self.swing_side = 0
        mid_yaw = mean_yaw(self.feet[0, 2], self.feet[1, 2])
        self.goal = np.array([*self.stand_target, mid_yaw])
        self.t = 0.0
        self._initialized = True

    def _begin_step(self, swing_side: int) -> None:
        i = 0 if swing_side == LEFT else 1
        self.swing_side = swing_side
        self.t = 0.0
        self.T_nominal = self.dt * round(self.step_time / self.dt)
        self.T = self.T_nominal
        stance = self.feet[1 - i]
        self.is_stop = self._stopping()
        self.u, self.swing_yaw_target, self.b = self._nominal(
            stance, -swing_side, self.T, self.is_stop
        )
        self.u_nominal, self.b_nominal = self.u.copy(), self.b.copy()
        self.swing = self.feet[i].copy()  # x, y, yaw of the swing reference
        self.swing_v = np.zeros(3)
        self.swing_a = np.zeros(3)
        self.swing_z = 0.0

    def _stance_index(self) -> int:
        return 1 if self.swing_side == LEFT else 0

    def _adjust(self, xi: np.ndarray) -> None:
        p = self.params
        stance = self.feet[self._stance_index()]
        u_nom, yaw_nom, b_nom = self._nominal(
            stance, -self.swing_side, self.T_nominal, self.is_stop
        )
        self.u_nominal, self.b_nominal = u_nom, b_nom
        self.swing_yaw_target = yaw_nom
        lo = max(self.bounds[0], self.t + p.min_remaining)
        hi = max(self.bounds[1], lo)
        box = self.box.copy()
        if self.swing_side == RIGHT:  # lateral measured toward the swing side: mirror
            box[:, 1] = -box[::-1, 1]
        zmp = stance[:2]
        res = adjust_step(
            xi,
            zmp,
            self.t,
            self.omega,
            u_nom,
            self.T_nominal,
            b_nom,
            heading=stance[2],
            step_box=box,
            duration_bounds=(lo, hi) if not self.is_stop else None,
            weights=p.weights,
        )
        if not self.is_stop:
            # The step lasts whole control ticks: re-solve at the duration rounded to the tick grid.
            T = self.dt * round(max(res.duration, self.t + p.min_remaining) / self.dt)
            if abs(T - res.duration) > 1e-9:
                res = adjust_step(
                    xi,
                    zmp,
                    self.t,
                    self.omega,
                    u_nom,
                    self.T_nominal,
                    b_nom,
                    heading=stance[2],
                    step_box=box,
                    duration_bounds=(T, T),
                    weights=p.weights,
                )
            self.T = T
        self.u, self.b = res.position, res.offset

    def _land(self, state: MeasuredState) -> None:
        i = 0 if self.swing_side == LEFT else 1
        measured = np.array([state.feet[i][0], state.feet[i][1], state.feet_yaw[i]])
        adjusted = (
            float(np.linalg.norm(self.u - self.u_nominal)) > 0.005
            or abs(self.T - self.T_nominal) > 0.010
        )
        self.footsteps.append(
            Footstep(
                self.swing_side,
                (float(self.u[0]), float(self.u[1]), float(self.swing_yaw_target)),
                (float(self.u_nominal[0]), float(self.u_nominal[1])),
                float(self.T),
                bool(adjusted),
            )
        )
        # The foot is where it landed: the next steps are planned from there.
        lam = self.params.landing_learning
        if lam > 0 and self._straight_step():
            rot = rot2(self.feet[1 - i][2])
            aim = self.u - rot @ self.landing_bias[self.swing_side]
            miss = rot.T @ (measured[:2] - aim)
            bias = self.landing_bias[self.swing_side]
            self.landing_bias[self.swing_side] = np.clip(
                bias + lam * (miss - bias),
                -self.params.max_landing_bias,
                self.params.max_landing_bias,
            )
        self.feet[i] = measured
        xi_ref = self.com + self.vel / self.omega
        xi_meas = dcm(np.asarray(state.com)[:2], np.asarray(state.com_velocity)[:2], self.omega)
        xi_new = xi_ref + self.params.resync * (xi_meas - xi_ref)
        self.vel = self.omega * (xi_new - self.com)
        was_stop = self.is_stop
        next_swing = -self.swing_side
        self.swing_side = 0
        if was_stop and self._stopping():
            self.mode = STANDING
            self.stand_target = self.feet[:, :2].mean(axis=0)
        else:
            self._begin_step(next_swing)

    def step(self, state: MeasuredState) -> np.ndarray:
        """Advance the controller by one control period from the measured state.

        Parameters
        ----------
        state : MeasuredState
            What the robot measures now (world frame, m, m/s, rad, rad/s).

        Returns
        -------
        numpy.ndarray
            (12,) leg joint targets for the next period, :attr:`Robot.joint_names` order, the
            robot's convention, rad.
        """
        if not self._initialized:
            self._init(state)
        self._update_command()
        self._update_goal(state)
        p = self.params
        dt = self.dt
        xi_meas = dcm(np.asarray(state.com)[:2], np.asarray(state.com_velocity)[:2], self.omega)
        xi_ref = self.com + self.vel / self.omega
        k = 1.0 + p.stand_gain / self.omega
        if self.mode == STANDING:
            if np.any(self.target):
                first = (
                    (LEFT if self.target[1] > 0 else RIGHT)
                    if self.target[1]
                    else ((LEFT if self.target[2] > 0 else RIGHT) if self.target[2] else RIGHT)
                )
                self.mode, self.start_clock, self.first_swing = STARTING, 0.0, first
                stance = self.feet[1 if first == LEFT else 0]
                self.stand_target = stance[:2] + self._start_offset(-first, stance[2])
            self.zmp = self._support_clip(self.stand_target + k * (xi_ref - self.stand_target))
        if self.mode == STARTING:
            self.start_clock += dt
            self.zmp = self._support_clip(self.stand_target + k * (xi_ref - self.stand_target))
            if self.start_clock >= p.start_time:
                self.mode = WALKING
                self._begin_step(self.first_swing)
        if self.mode == WALKING:
            stance = self.feet[self._stance_index()]
            if self.t < p.freeze * self.T:
                self._adjust(xi_meas)
            self.zmp = self._stance_zmp(stance, xi_meas)
            # The reference DCM is on the path that ends at u + b (eq. 1 backward from T, the ZMP on
            # the ankle as the QP plans it): the QP anchors it at the measured DCM; the reference CoM
            # follows it stably, with the LIPM driven by the tracking ZMP.
            growth = math.exp(self.omega * (self.t - self.T))
            xi_d = stance[:2] + (self.u + self.b - stance[:2]) * growth
            self.vel = self.omega * (xi_d - self.com)
            self._advance_swing()
            self.t += dt
            if self.t >= self.T - 1e-9:
                self._land(state)
        # Reference CoM: the LIPM over dt with the ZMP held (closed form).
        c, v = lipm_state(dt, self.com, self.vel, 1.0 / self.omega, zmp=self.zmp)
        self.com, self.vel = np.asarray(c), np.asarray(v)
        return self._joint_targets(state, xi_meas)

    def _stance_zmp(self, stance: np.ndarray, xi: np.ndarray) -> np.ndarray:
        """The ZMP in single support: the stance ankle, moved by the DCM tracking law
        ``p = ankle + (1 + k / omega) (xi - xi_nom)`` toward where it drives the DCM back onto the
        nominal path of this step, ``xi_nom(t) = ankle + (u_nom + b_nom - ankle) e^{omega (t - T)}``
        (Englsberger 2015), within the sole less :attr:`WalkingParams.zmp_margin`."""
        p = self.params
        if p.zmp_gain <= 0:
            return stance[:2].copy()
        end = self.u_nominal + self.b_nominal - stance[:2]
        xi_nom = stance[:2] + end * math.exp(self.omega * (self.t - self.T_nominal))
        offset = (1.0 + p.zmp_gain / self.omega) * (xi - xi_nom)
        rot = rot2(stance[2])
        local = rot.T @ offset
        side = -self.swing_side
        cx, cy = self.robot.sole_center
        hx = max(self.robot.foot_length / 2 - p.zmp_margin, 0.0)
        hy = max(self.robot.foot_width / 2 - p.zmp_margin, 0.0)
        local[0] = float(np.clip(local[0], cx - hx, cx + hx))
        local[1] = float(np.clip(local[1], side * cy - hy, side * cy + hy))
        return stance[:2] + rot @ local

    def _straight_step(self) -> bool:
        """Whether the swing foot keeps the stance foot's heading within :data:`STRAIGHT_STEP`."""
        stance_yaw = self.feet[self._stance_index()][2]
        return abs(wrap(self.swing_yaw_target - stance_yaw)) < STRAIGHT_STEP

    def _advance_swing(self) -> None:
        aim = self.u.copy()
        if self._straight_step():
            aim -= rot2(self.feet[self._stance_index()][2]) @ self.landing_bias[self.swing_side]
        target = np.array([aim[0], aim[1], self.swing_yaw_target])
        target[2] = self.swing[2] + wrap(target[2] - self.swing[2])
        self.swing, self.swing_v, self.swing_a = _quintic_step(
            self.swing, self.swing_v, self.swing_a, target, self.T - self.t, self.dt
        )
        phi = min(1.0, (self.t + self.dt) / self.T)
        self.swing_z = 64.0 * self.step_height * phi**3 * (1.0 - phi) ** 3

    # ------------------------------------------------------------------ joints

    def foot_references(self) -> tuple[np.ndarray, np.ndarray]:
        """Where the controller wants the soles now.

        Returns
        -------
        tuple[numpy.ndarray, numpy.ndarray]
            Left and right sole references (4,) (x, y, z, yaw), world frame, m and rad; the swing
            foot's along its trajectory.
        """
        feet = [np.array([f[0], f[1], 0.0, f[2]]) for f in self.feet]
        if self.mode == WALKING and self.swing_side:
            i = 0 if self.swing_side == LEFT else 1
            feet[i] = np.array([self.swing[0], self.swing[1], self.swing_z, self.swing[2]])
        return feet[0], feet[1]

    @property
    def support(self) -> int:
        """The support the controller plans now.

        Returns
        -------
        int
            +1 left stance, -1 right stance, 0 both feet down (standing, starting).
        """
        return -self.swing_side if self.mode == WALKING else 0

    def _joint_targets(self, state: MeasuredState, xi_meas: np.ndarray) -> np.ndarray:
        bal = self.params.balance
        left, right = self.foot_references()
        yaw = mean_yaw(left[3], right[3])
        error = xi_meas - (self.com + self.vel / self.omega)
        shift = pelvis_shift(bal, error)
        p = self.params
        if p.bias_time > 0 and self.mode == STANDING:
            # Integral action on the sagittal CoM error while standing: the model's CoM offset is
            # off by a few mm (the pose of the arms, the servos' sag), and the LIPM gait's DCM
            # offsets are ~1 cm. Frozen while walking, where the error is mostly the servos' lag
            # behind a moving reference: integrating it would push the robot ever faster forward.
            heading = np.array([math.cos(yaw), math.sin(yaw)])
            along = float(heading @ (np.asarray(state.com, dtype=float)[:2] - self.com))
            self.com_bias = float(
                np.clip(self.com_bias - self.dt / p.bias_time * along, -p.max_bias, p.max_bias)
            )
            shift = shift + self.com_bias * heading
        com = np.array([self.com[0] + shift[0], self.com[1] + shift[1], self.com_height])
        pelvis = pelvis_position(self.robot, com[None], np.array([yaw]))
        try:
            q = walk_ik(self.robot, pelvis, np.array([yaw]), left[None], right[None])[0]
        except UnreachableError as exc:
            self.ik_failures += 1
            self.last_ik_error = str(exc)
            q = self._last_q if self._last_q is not None else np.zeros(12)
            return q
        q = q + self._balance(state, error, yaw)
        self.rate_limited = False
        if self.servo is not None and self._last_q is not None:
            step = self.servo.speed * self.dt
            limited = np.clip(q, self._last_q - step, self._last_q + step)
            self.rate_limited = bool(np.any(limited != q))
            q = limited
        self._last_q = q
        return q

    def _balance(self, state: MeasuredState, error: np.ndarray, heading: float) -> np.ndarray:
        legs = strategy_angles(
            self.params.balance,
            state.roll,
            state.pitch,
            state.roll_rate,
            state.pitch_rate,
            error,
            heading,
            self.com_height,
            self.support,
            self.robot.roles,
        )
        p = self.params
        cop = None if state.cop is None else np.asarray(state.cop, dtype=float)
        sensed = p.cop_gain > 0 and cop is not None and bool(np.all(np.isfinite(cop)))
        roles = self.robot.roles
        a_pitch, a_roll = roles.index("ankle_pitch"), roles.index("ankle_roll")
        for leg, on in ((0, self.support >= 0), (1, self.support <= 0)):
            if not on:  # a swing ankle lets its correction go
                self.cop_correction[leg] -= self.dt / p.cop_leak * self.cop_correction[leg]
                continue
            if sensed:
                # The error in this sole's frame. Ankle pitch +: the toes press, the CoP moves
                # forward; ankle roll -: it moves to the sole's left.
                c, s = math.cos(self.feet[leg, 2]), math.sin(self.feet[leg, 2])
                d = self.zmp - cop
                ex, ey = c * d[0] + s * d[1], -s * d[0] + c * d[1]
                rate = p.cop_gain * np.array([ex, -ey]) - self.cop_correction[leg] / p.cop_leak
                self.cop_correction[leg] = np.clip(
                    self.cop_correction[leg] + self.dt * rate,
                    -p.max_cop_correction,
                    p.max_cop_correction,
                )
            legs[6 * leg + a_pitch] += self.cop_correction[leg, 0]
            legs[6 * leg + a_roll] += self.cop_correction[leg, 1]
        return legs * self.robot.joint_signs

    # ------------------------------------------------------------------ introspection

    def reference_state(self) -> MeasuredState:
        """The controller's own reference as a :class:`MeasuredState` (perfect tracking).

        Returns
        -------
        MeasuredState
            Reference CoM (m) and velocity (m/s), sole references (m) and yaws (rad); attitude
            zero.
        """
        left, right = self.foot_references() if self._initialized else (None, None)
        return MeasuredState(
            self.com.copy(),
            self.vel.copy(),
            np.array([left[:3], right[:3]]),
            np.array([left[3], right[3]]),
        )


__all__ = [
    "Footstep",
    "MeasuredState",
    "STANDING",
    "STARTING",
    "STRAIGHT_STEP",
    "ServoLimits",
    "WALKING",
    "WalkingController",
    "WalkingParams",
]
