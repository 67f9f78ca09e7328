"""Walking on command: a DCM walking controller that replans every tick from the measured state.

``WalkingController(robot, dt, params, servo).command(vx, vy, wz)`` sets a velocity command (m/s
forward and to the left in the robot's heading frame, rad/s counter-clockwise), or ``follow(steps)``
a footstep plan; every control tick ``step(measured_state)`` returns the 12 leg joint targets (the
robot's convention). Like the DCM
walkers it follows (Englsberger et al. 2015; Caron's lipm_walking_controller; IHMC's ICP control)
it starts, walks, turns and stops on its own:

1. **Command and footsteps.** The command moves toward the requested one at the acceleration
   limits (:attr:`WalkingParams.max_accel`). A step is a single support (the swing) followed by a
   double support of :attr:`WalkingParams.double_support` of the step time. The next footsteps
   follow the command over a step time T: forward ``vx T``; sideways the leading foot opens the
   width by ``2 |vy| T`` and the trailing one closes it; turning likewise, the leading foot turns by
   ``2 |wz| T`` (a two-step cycle averaging the command, the soles never crossing); each step's
   middle is pulled toward the goal pose (the command integrated), so biases do not add up. A
   plan's footsteps replace the command's. Every landing keeps its sole
   :data:`SOLE_CLEARANCE` clear of the stance sole (a turning step's heel swings over the other
   foot), moved sideways if need be.
2. **The reference DCM** ``xi_ref`` of the ZMP plan over the next steps: the ZMP ``r`` on the stance
   sole in single support and moving linearly to the next sole in double support. For a ZMP moving
   linearly at rate ``rho`` over a segment, ``xi = r + rho / omega + (xi(T) - r(T) - rho / omega)
   e^{-omega (T - t)}``: the DCM is computed backward in closed form from the periodic gait's offset
   at the end of the preview (:data:`PREVIEW_STEPS` steps; the preview's tail weighs
   ``e^{-omega T PREVIEW_STEPS}``).
3. **DCM feedback with the CoP kept in the sole.** The measured DCM, predicted ahead by the servos'
   lag (:attr:`WalkingParams.servo_lag`, the first-order lag ``(k_v + b) / k_p`` of a position
   servo: ``xi(t + tau) = p + (xi - p) e^{omega tau}`` with the measured CoP p, low-passed over
   :data:`COP_FILTER`), gives the desired
   ZMP ``p_d = r + (1 + k / omega) (xi_pred - xi_ref)`` (:attr:`WalkingParams.dcm_gain`, low), kept
   in the support: the stance sole in single support, both soles in double support, less
   :attr:`WalkingParams.zmp_margin`, and within the ankle servos' reach (their torque limit over the
   robot's weight: the Booster T1's 15 N m ankle roll under 31.6 kg moves the CoP about 5 cm).
4. **Step placement takes what the CoP cannot.** The part of the DCM error the support cannot
   absorb (the desired ZMP beyond the support) is carried to the end of the swing,
   ``e_end = e e^{omega t_rem}``, and the landing point moves by it (per axis within the step box
   :attr:`WalkingParams.step_box`; frozen after :attr:`WalkingParams.freeze` of the swing, when the
   swing foot could not follow): laterally this is where a weak ankle roll balances.
5. **Commanded CoM.** The commanded DCM is driven by the desired ZMP and pulled toward the measured
   one, ``xi_d' = omega (xi_d - p_d) + K_a (xi_pred - xi_d)`` (:attr:`WalkingParams.dcm_anchor`;
   with K_a > omega it is stable, and a perfectly tracking robot's ZMP is then
   ``p_d - (K_a / omega) (xi - xi_d)``, the desired one), and the commanded CoM follows it,
   ``c' = omega (xi_d - c)``, within :attr:`WalkingParams.max_lead` of the measured CoM so that a
   robot that cannot follow is not pulled over; the pelvis is placed over it
   (:attr:`WalkingParams.torso_lean` pitches it forward).
6. **Touchdown from contact.** The swing ends when the swing foot is measured on the ground near
   its landing point (after :data:`EARLIEST_TOUCHDOWN` of the swing, within
   :data:`TOUCHDOWN_REACH` foot lengths: a toe that scuffs on the way is not a landing), or, if it
   is not down by the end of the swing, the foot keeps descending for up to
   :data:`LATEST_TOUCHDOWN` more of it; the next swing waits until the landed foot is measured
   down (as long again at most), its target still descending.
7. **Swing foot.** A quintic from the swing reference's position, velocity and acceleration to the
   (moving) landing point over the remaining swing, replanned every tick, and a lift
   ``h phi^a (1 - phi)^b / max`` peaking at :attr:`WalkingParams.swing_apex` of the swing. A learnt
   landing bias (:attr:`WalkingParams.landing_learning`) aims against a soft robot's systematic miss.
8. **Joint targets.** The leg IK for the pelvis and the soles, with the ankle and hip strategies
   (the gains of :class:`bipedlab.lipm.balance.BalanceGains`) and the CoP feedback (each stance
   ankle integrates ``theta' = K (p_d - p_measured) - theta / T``: :attr:`WalkingParams.cop_gain`,
   Kajita's damping control) as tilts of the commanded pelvis and soles, so that any joint layout
   gets them through its IK; rate-limited to the servos' speed (:class:`ServoLimits`).

The tick uses Python floats for 2-vectors on purpose: it runs every few milliseconds, and a numpy
call on a 2-vector costs more than its arithmetic. Frames as in :mod:`bipedlab.lipm`: world x
forward, y left, z up; yaw counter-clockwise; SI units.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from bipedlab.errors import ParameterError, UnreachableError, check_range
from bipedlab.lipm.balance import BalanceGains, clamp
from bipedlab.lipm.dcm import natural_frequency
from bipedlab.lipm.kinematics import LEFT, RIGHT, solve_leg_ik
from bipedlab.lipm.leg_ik import ChainSolver
from bipedlab.lipm.robots import Robot, get_robot
from bipedlab.params import param, validate
from bipedlab.spatial import mean_yaw, rectangles_apart, wrap

STANDING, STARTING, WALKING = "standing", "starting", "walking"
"""Controller modes."""

PREVIEW_STEPS = 3
"""Footsteps of the ZMP plan beyond the current one from which the reference DCM is computed."""

EARLIEST_TOUCHDOWN = 0.6
"""Share of the swing after which a measured contact of the swing foot ends it."""

TOUCHDOWN_REACH = 0.25
"""A swing foot's contact ends the swing only within this many foot lengths of its landing point."""

TOUCHDOWN_TURN = 0.3
"""... and within this of its landing heading, rad."""

LATEST_TOUCHDOWN = 0.3
"""Share of the swing the foot may keep descending after the swing's end when it has not touched."""

DESCENT = 0.2
"""How far below the floor the late swing foot's target descends, as a share of the lift."""

SWING_PEAK = 1.875
"""Peak over mean speed of the swing's quintic (rest to rest): how much faster than its mean a joint
must turn to swing the foot."""

IK_TOLERANCE = 1e-6
"""Sole pose error at which the leg IK of a tick stops, m or rad."""

IK_STEP = 0.1
"""Largest change of a joint in one IK iteration of a tick, rad (a servo moves far less in a tick: a
larger jump is a target out of reach)."""

IK_REACH = 0.005
"""A sole this far (m or rad) from its target after the IK counts as an IK failure (out of reach)."""

COP_FILTER = 0.02
"""Time constant of the low-pass on the measured CoP that the DCM prediction starts from, s."""

SOLE_CLEARANCE = 0.15
"""Least gap between the landing sole and the stance sole, in foot widths."""

STRAIGHT_STEP = 0.15
"""Largest yaw between the swing foot's target and the stance foot for which the landing bias is
learnt and applied, rad (a turning step misses in other ways)."""

__all__ = [
    "EARLIEST_TOUCHDOWN",
    "Footstep",
    "LATEST_TOUCHDOWN",
    "MeasuredState",
    "PREVIEW_STEPS",
    "STANDING",
    "STARTING",
    "COP_FILTER",
    "SOLE_CLEARANCE",
    "STRAIGHT_STEP",
    "SWING_PEAK",
    "TOUCHDOWN_REACH",
    "TOUCHDOWN_TURN",
    "ServoLimits",
    "WALKING",
    "WalkingController",
    "WalkingParams",
]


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
    """Parameters of :class:`WalkingController` (SI units); ``None`` takes the robot's gait.

    The declared ones (unit, range: :func:`bipedlab.params.describe`) are what a search may tune.

    Attributes
    ----------
    step_time : float
        Nominal step duration T: single support plus double support, s.
    double_support : float
        Share of the step in double support.
    step_width : float
        Nominal lateral distance between the ankles, m.
    com_height : float
        z_c, m.
    step_height : float
        Swing-foot lift, m.
    swing_apex : float
        Share of the swing at which the foot is highest.
    torso_lean : float
        Forward pitch of the pelvis while walking (scaled by the forward command over the largest
        one), rad.
    dcm_gain : float
        k of the DCM feedback, 1/s.
    zmp_margin : float
        The desired ZMP stays this far inside the support's edges, m.
    servo_lag : float
        tau of the measured DCM's prediction, s; ``None``: from the servos (the profile's rule).
    dcm_anchor : float
        K_a: the commanded DCM obeys ``xi_d' = omega (xi_d - p_d) + K_a (xi_pred - xi_d)``, s^-1.
    max_lead : float
        Largest distance of the commanded CoM from the measured one, m.
    cop_gain : float
        K of the CoP feedback, rad/s per m of CoP error (0: off).
    cop_leak : float
        Its time constant T, s.
    max_cop_correction : float
        Largest CoP-feedback ankle correction, rad.
    step_gain : float
        Share of the uncorrectable DCM error at the end of the swing the landing point takes.
    swing_reach : float
        Share of what the servos can swing in one swing (module docstring, step 1) that a step may
        plan: above 1 the swing leans on the servos' lag and the late touchdown.
    max_speed : tuple[float, float, float, float]
        Largest forward, backward, sideways speed (m/s) and turn rate (rad/s) of a command.
    max_accel : tuple[float, float, float]
        Acceleration limits of the command: forward, sideways (m/s^2), turning (rad/s^2).
    step_box : tuple[tuple[float, float], tuple[float, float]] | None
        ((back, inner), (front, outer)) limits of the next ankle relative to the stance ankle in the
        stance foot's frame, lateral measured toward the swing side, m; ``None``: from the robot's
        :class:`~bipedlab.lipm.robots.StepLimits`.
    freeze : float
        Share of the swing after which the landing point is no longer changed.
    start_time : float
        Double support at the start, in which the ZMP moves onto the first stance foot, s.
    stand_gain : float
        k of the DCM feedback while standing, 1/s.
    max_turn : float | None
        Largest yaw between the feet, rad; ``None``: the robot's limit.
    pose_gain : float
        Share of the gap between the goal pose and the feet's middle after the next step that the
        nominal step takes up.
    pose_reach : float
        Largest such correction of a nominal step, m (and pose_reach / (width / 2) rad of yaw).
    goal_lead : tuple[float, float]
        How far the goal pose may run ahead of the feet's middle, m and rad.
    landing_learning : float
        lambda of the landing-bias estimate ``beta <- beta + lambda (miss - beta)`` (0: off).
    max_landing_bias : float
        Largest landing bias per axis, m.
    balance : BalanceGains
        The ankle and hip strategies against the torso's tilt.
    """

    step_time: float | None = None
    double_support: float | None = None
    step_width: float | None = None
    com_height: float | None = None
    step_height: float | None = None
    swing_apex: float = param(0.5, "", "share of the swing at its highest", low=0.2, high=0.8)
    torso_lean: float = param(0.0, "rad", "forward pelvis pitch at full speed", low=-0.2, high=0.3)
    dcm_gain: float = param(2.0, "1/s", "DCM feedback gain", low=0.0, high=30.0)
    zmp_margin: float = param(0.01, "m", "ZMP margin inside the support", low=0.0, high=0.05)
    servo_lag: float | None = None
    dcm_anchor: float = param(
        10.0, "1/s", "pull of the commanded DCM toward the measured", low=0.0, high=200.0
    )
    max_lead: float = param(0.05, "m", "commanded CoM lead over the measured", low=0.0, high=0.5)
    cop_gain: float = param(0.0, "rad/(m s)", "CoP feedback gain", low=0.0, high=100.0)
    cop_leak: float = param(0.3, "s", "CoP feedback time constant", low=0.01)
    max_cop_correction: float = param(0.05, "rad", "largest CoP correction", low=0.0, high=0.3)
    step_gain: float = param(
        1.0, "", "share of the DCM excess taken by the step", low=0.0, high=2.0
    )
    swing_reach: float = param(
        1.0, "", "share of the servos' swing reach a step may plan", low=0.2, high=3.0
    )
    max_speed: tuple[float, float, float, float] = (0.5, 0.25, 0.15, 1.5)
    max_accel: tuple[float, float, float] = (0.5, 0.5, 3.0)
    step_box: tuple[tuple[float, float], tuple[float, float]] | None = None
    freeze: float = param(
        0.7, "", "share of the swing after which it lands where aimed", low=0.0, high=1.0
    )
    start_time: float = param(0.4, "s", "weight shift before the first step", low=0.05, high=3.0)
    stand_gain: float = param(4.0, "1/s", "DCM feedback gain while standing", low=0.0, high=30.0)
    max_turn: float | None = None
    pose_gain: float = param(0.5, "", "share of the goal-pose gap a step takes", low=0.0, high=1.0)
    pose_reach: float = param(
        0.02, "m", "largest goal-pose correction of a step", low=0.0, high=0.2
    )
    goal_lead: tuple[float, float] = (0.05, 0.3)
    landing_learning: float = param(0.0, "", "landing-bias learning rate", low=0.0, high=1.0)
    max_landing_bias: float = param(0.02, "m", "largest landing bias", low=0.0, high=0.1)
    balance: BalanceGains = field(default_factory=BalanceGains)

    def __post_init__(self):
        validate(self)
        for name, low, high in (("step_time", 0.1, 2.0), ("double_support", 0.0, 0.6)):
            value = getattr(self, name)
            if value is not None:
                check_range(name, value, low, high)


@dataclass
class MeasuredState:
    """What the controller reads at a tick (a real robot: IMU, encoders, foot sensors or FK).

    Attributes
    ----------
    com, com_velocity : numpy.ndarray
        (2,) or (3,) measured CoM position (m) and velocity (m/s), world frame; x, y are used.
    feet : numpy.ndarray
        (2, 3) left and right ankle centres' ground projections (x, y used), m.
    feet_yaw : numpy.ndarray
        (2,) left and right foot headings, rad.
    roll, pitch, roll_rate, pitch_rate : float
        Torso attitude (rad) and rates (rad/s); zero when unknown.
    cop : numpy.ndarray | None
        (2,) measured centre of pressure (foot force sensors), world frame, m; ``None`` (or NaN)
        when unknown or airborne.
    contact : tuple[bool, bool] | None
        Whether the left and right foot are on the ground; ``None`` when unknown (then a swing
        ends by the clock).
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
    contact: tuple[bool, bool] | None = None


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
    landed : tuple[float, float, float]
        Where it landed (x, y, yaw) as measured, m and rad.
    duration : float
        Time since the previous landing (the first step: since it lifted off), s.
    adjusted : bool
        Whether the DCM moved the landing point by more than 5 mm.
    """

    side: int
    pose: tuple[float, float, float]
    nominal: tuple[float, float]
    landed: tuple[float, float, float]
    duration: float
    adjusted: bool


def _quintic_step(x0, v0, a0, x1, remaining: float, dt: float):
    """Position, velocity, acceleration ``dt`` later on the quintic from (x0, v0, a0) to (x1, 0, 0)
    over ``remaining`` seconds (floats)."""
    if remaining <= dt:
        return x1, 0.0, 0.0
    r = remaining
    d = x1 - x0
    c3 = (20 * d - 12 * v0 * r - 3 * a0 * r * r) / (2 * r**3)
    c4 = (-30 * d + 16 * v0 * r + 3 * a0 * r * r) / (2 * r**4)
    c5 = (12 * d - 6 * v0 * r - a0 * r * r) / (2 * r**5)
    t = dt
    x = x0 + v0 * t + 0.5 * a0 * t * t + c3 * t**3 + c4 * t**4 + c5 * t**5
    v = v0 + a0 * t + 3 * c3 * t * t + 4 * c4 * t**3 + 5 * c5 * t**4
    a = a0 + 6 * c3 * t + 12 * c4 * t * t + 20 * c5 * t**3
    return x, v, a


def _rpy_matrix(yaw: float, pitch: float, roll: float):
    """``Rz(yaw) Ry(pitch) Rx(roll)`` as three rows of three floats."""
    cy, sy = math.cos(yaw), math.sin(yaw)
    cp, sp = math.cos(pitch), math.sin(pitch)
    cr, sr = math.cos(roll), math.sin(roll)
    return (
        (cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr),
        (sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr),
        (-sp, cp * sr, cp * cr),
    )


def _rotate(x: float, y: float, yaw: float) -> tuple[float, float]:
    c, s = math.cos(yaw), math.sin(yaw)
    return c * x - s * y, s * x + c * y


def _segment_start(xi_end, r0, r1, duration: float, omega: float):
    """DCM at the start of a segment whose ZMP moves linearly from r0 to r1 over ``duration``, given
    the DCM at its end (the closed form of the module docstring, 2-vectors as tuples)."""
    if duration <= 0:
        return xi_end
    decay = math.exp(-omega * duration)
    out = []
    for e, a, b in zip(xi_end, r0, r1):
        lead = (b - a) / (duration * omega)
        out.append(a + lead + (e - b - lead) * decay)
    return out[0], out[1]


class WalkingController:
    """Velocity-commanded DCM walking (see the module docstring).

    Parameters
    ----------
    robot : Robot or str
    dt : float
        Control period, s.
    params : WalkingParams, optional
    servo : ServoLimits, optional
        Rate-limits the joint targets to the servos' speed, and bounds the CoP the ankles can move;
        ``None``: no limit.

    Attributes
    ----------
    footsteps : list[Footstep]
        Steps landed so far.
    mode : str
        ``"standing"``, ``"starting"`` or ``"walking"``.
    rate_limited : bool
        Whether the last targets were slowed to the servos' speed.
    ik_failures : int
        Ticks on which the leg IK could not reach (the last targets were kept).
    """

    def __init__(
        self,
        robot: Robot | str,
        dt: float,
        params: WalkingParams | None = None,
        servo: ServoLimits | None = None,
    ):
        self.robot = r = get_robot(robot)
        self.dt = check_range("dt", dt, 0.0, 0.1, low_open=True, unit="s")
        p = params or WalkingParams()
        g, lim = r.gait, r.limits
        step = p.step_time if p.step_time is not None else g.single_support + g.double_support
        share = p.double_support if p.double_support is not None else g.double_support / step
        self.step_time = check_range("step_time", step, 0.1, 2.0, unit="s")
        self.T_ds = dt * round(share * step / dt)
        self.T_ss = max(dt * round(step / dt) - self.T_ds, 3 * dt)
        self.width = p.step_width if p.step_width is not None else g.step_width
        self.com_height = p.com_height if p.com_height is not None else g.com_height
        self.step_height = p.step_height if p.step_height is not None else g.step_height
        check_range("step_width", self.width, lim.min_width, lim.max_width, unit="m")
        box = p.step_box or ((-lim.max_backward, lim.min_width), (lim.max_length, lim.max_width))
        self.box = tuple(tuple(map(float, b)) for b in box)
        self.max_turn = p.max_turn if p.max_turn is not None else lim.max_turn
        self.params = p
        self.servo = servo
        self.omega = natural_frequency(self.com_height)
        self.lag = float(p.servo_lag) if p.servo_lag is not None else 0.0
        apex = p.swing_apex
        self._lift = (6.0 * apex, 6.0 * (1.0 - apex))
        self._lift_peak = apex ** self._lift[0] * (1 - apex) ** self._lift[1]
        # The CoP the ankles can move from the ankle: the sole, and the ankle servos' torque over
        # the robot's weight (pitch moves it along the foot, roll across).
        half_x = r.foot_length / 2 - p.zmp_margin
        half_y = r.foot_width / 2 - p.zmp_margin
        if servo is not None and r.mass > 0:
            weight = r.mass * 9.81
            tp = float(
                np.min(servo.torque[[r.role_index("ankle_pitch"), 6 + r.role_index("ankle_pitch")]])
            )
            tr = float(
                np.min(servo.torque[[r.role_index("ankle_roll"), 6 + r.role_index("ankle_roll")]])
            )
            half_x = min(half_x, tp / weight if math.isfinite(tp) else half_x)
            half_y = min(half_y, tr / weight if math.isfinite(tr) else half_y)
        self._reach = (max(half_x, 0.002), max(half_y, 0.002))
        # What the servos can swing in one swing (step 1): the hip pitch turns the leg forward by
        # at most speed T_ss / SWING_PEAK, so a step (the swing foot moves twice its length
        # relative to the pelvis) is at most leg sin(that / 2); the hip roll opens the width
        # likewise; the hip yaw turns the foot by twice its own swing (the pelvis, heading along
        # the feet's mean yaw, turns half the foot's turn with it).
        self._swing_reach = (math.inf, math.inf, math.inf)
        if servo is not None:
            swing = [
                float(np.min(servo.speed[[r.role_index(j), 6 + r.role_index(j)]]))
                * self.T_ss
                / SWING_PEAK
                * p.swing_reach
                for j in ("hip_pitch", "hip_roll", "hip_yaw")
            ]
            leg = r.leg_length
            self._swing_reach = (
                leg * math.sin(min(swing[0], math.pi) / 2) if math.isfinite(swing[0]) else math.inf,
                leg * swing[1],
                2.0 * swing[2],
            )
        self._roles = r.roles
        self.target = (0.0, 0.0, 0.0)
        self.cmd = [0.0, 0.0, 0.0]
        self.mode = STANDING
        self.footsteps: list[Footstep] = []
        self.ik_failures = 0
        self.last_ik_error = ""
        self.rate_limited = False
        self.landing_bias = {LEFT: [0.0, 0.0], RIGHT: [0.0, 0.0]}
        self.cop_correction = [[0.0, 0.0], [0.0, 0.0]]  # per leg: ankle pitch, roll (canonical)
        self._cop_filtered, self._have_cop = None, False
        self._initialized = False
        self._last_q: np.ndarray | None = None
        self._solvers: list[ChainSolver] | None = None
        self._index = 0  # the plan's step the current swing takes
        self._plan_start = None
        self.plan: list[tuple[int, float, float, float]] | None = None
        self._planned = 0  # the plan's step the next swing takes

    # ------------------------------------------------------------------ command

    def command(self, vx: float, vy: float = 0.0, wz: float = 0.0) -> None:
        """Request a velocity in the robot's heading frame (clipped to
        :attr:`WalkingParams.max_speed`; the command moves toward it at the acceleration limits).
        All zero: stop (the robot closes its feet and stands).

        Parameters
        ----------
        vx, vy : float
            Forward and leftward speed, m/s.
        wz : float
            Turn rate, rad/s, counter-clockwise.

        Raises
        ------
        ParameterError
            For a value that is not finite.
        """
        fwd, back, side, turn = self.params.max_speed
        for name, v in (("vx", vx), ("vy", vy), ("wz", wz)):
            if not math.isfinite(v):
                raise ParameterError(name, v, "a finite number")
        self.target = (
            min(max(vx, -back), fwd),
            min(max(vy, -side), side),
            min(max(wz, -turn), turn),
        )

    def follow(self, steps) -> None:
        """Walk these footsteps instead of a command: each ``(side, x, y, yaw)`` (+1 left, -1
        right; the ankle's landing in the world frame, m and rad) in order, the sides alternating,
        the last bringing the feet together; then stand. Each landing may still move by what the
        DCM feedback cannot absorb (step 4), as on command.

        Parameters
        ----------
        steps : sequence of (int, float, float, float)

        Raises
        ------
        ParameterError
            For no steps, a side other than +1/-1, sides that do not alternate, or a value that is
            not finite.
        """
        steps = [(int(s), float(x), float(y), float(yaw)) for s, x, y, yaw in steps]
        if not steps:
            raise ParameterError("steps", "[]", "at least one footstep")
        for k, (side, *pose) in enumerate(steps):
            if side not in (LEFT, RIGHT) or (k and side == steps[k - 1][0]):
                raise ParameterError(
                    f"steps[{k}].side", side, "+1 (left) or -1 (right), alternating"
                )
            if not all(math.isfinite(v) for v in pose):
                raise ParameterError(f"steps[{k}]", pose, "finite x, y, yaw")
        self.plan, self._planned, self._plan_start = steps, 0, None
        self.target = (0.0, 0.0, 0.0)

    @property
    def steps_adjusted(self) -> int:
        """Footsteps the DCM moved by more than 5 mm so far."""
        return sum(f.adjusted for f in self.footsteps)

    @property
    def support(self) -> int:
        """The planned support: +1 left stance, -1 right stance, 0 both feet (double support,
        standing, starting)."""
        return -self.swing_side if (self.mode == WALKING and self.phase == "single") else 0

    @property
    def servo_reach(self) -> tuple[float, float, float]:
        """The longest step forward (m), the widest beyond the nominal width (m) and the largest
        turn (rad) the leg servos' speed swings in one single support (``inf`` without servo
        data)."""
        return self._swing_reach

    @property
    def T(self) -> float:
        """The current swing's duration, s."""
        return self.T_ss

    # ------------------------------------------------------------------ planning

    def _update_command(self) -> None:
        accel = self.params.max_accel
        for i in range(3):
            a = accel[i] * self.dt
            self.cmd[i] += max(-a, min(a, self.target[i] - self.cmd[i]))

    def _stopping(self) -> bool:
        """Whether the next step is a closing one: the command is zero, or it is the plan's last."""
        if self.plan is not None:
            return self._planned >= len(self.plan) - 1
        return not any(self.target) and max(abs(c) for c in self.cmd) < 1e-9

    def _goal_after(self, horizon: float):
        vx, vy, wz = self.cmd
        yaw = self.goal[2] + 0.5 * wz * horizon
        dx, dy = _rotate(vx * horizon, vy * horizon, yaw)
        return self.goal[0] + dx, self.goal[1] + dy, self.goal[2] + wz * horizon

    def _update_goal(self, feet, feet_yaw) -> None:
        """Integrate the command into the goal pose, kept near the measured middle of the feet."""
        vx, vy, wz = self.cmd
        g = self.goal
        if self.mode == WALKING:
            dx, dy = _rotate(vx * self.dt, vy * self.dt, g[2])
            g[0] += dx
            g[1] += dy
            g[2] += wz * self.dt
        mx = 0.5 * (feet[0][0] + feet[1][0])
        my = 0.5 * (feet[0][1] + feet[1][1])
        myaw = mean_yaw(feet_yaw[0], feet_yaw[1])
        lead_p, lead_y = self.params.goal_lead
        g[0] = mx + clamp(g[0] - mx, lead_p)
        g[1] = my + clamp(g[1] - my, lead_p)
        g[2] = myaw + clamp(wrap(g[2] - myaw), lead_y)

    def _nominal(self, stance, side_st: int, horizon: float, stop: bool, index: int = 0):
        """Nominal next ankle (x, y, yaw) from ``stance`` (x, y, yaw) at the command, world frame;
        with a plan, its step ``index`` (past its end: a closing step)."""
        plan = self.plan
        if plan is not None and index < len(plan):
            return self._clear_of(stance, side_st, *self._planned_step(stance, side_st, index))
        if plan is not None:
            stop = True
        T = self.step_time
        vx, vy, wz = self.cmd
        s_sw = -side_st
        reach_x, reach_y, reach_yaw = self._swing_reach
        if stop:
            dyaw = 0.0
            width = self.width
            vx = 0.0
        else:
            turn = min(self.max_turn, reach_yaw)
            dyaw = clamp(2.0 * wz * T, turn) if wz * s_sw > 0 else 0.0
            width = self.width + (min(2.0 * abs(vy) * T, reach_y) if vy * s_sw > 0 else 0.0)
            vx = clamp(vx * T, reach_x) / T
        (lo_x, lo_y), (hi_x, hi_y) = self.box
        width = min(max(width, lo_y), hi_y)
        yaw = stance[2]
        # the step's middle: forward by vx T turned half the step's yaw; the feet width apart
        cx, cy = _rotate(vx * T, 0.0, 0.5 * dyaw)
        ox, oy = _rotate(0.0, s_sw * width / 2, dyaw)
        lx, ly = cx + ox, cy + oy + s_sw * width / 2
        ux, uy = _rotate(lx, ly, yaw)
        ux += stance[0]
        uy += stance[1]
        if not stop and plan is None:
            gx, gy, gyaw = self._goal_after(horizon)
            gain, reach = self.params.pose_gain, self.params.pose_reach
            mx, my = 0.5 * (stance[0] + ux), 0.5 * (stance[1] + uy)
            ux += clamp(gain * (gx - mx), reach)
            uy += clamp(gain * (gy - my), reach)
            dyaw += clamp(gain * wrap(gyaw - (yaw + 0.5 * dyaw)), 2 * reach / self.width)
        # the step box along the stance heading (lateral toward the swing side), within what the
        # servos can swing
        ax, ay = _rotate(ux - stance[0], uy - stance[1], -yaw)
        ax = min(max(ax, max(lo_x, -reach_x)), min(hi_x, reach_x))
        lat = min(max(s_sw * ay, lo_y), min(hi_y, self.width + reach_y))
        dyaw = clamp(dyaw, min(self.max_turn, reach_yaw))
        ux, uy = _rotate(ax, s_sw * lat, yaw)
        return self._clear_of(stance, side_st, stance[0] + ux, stance[1] + uy, wrap(yaw + dyaw))

    def _planned_step(self, stance, side_st: int, index: int):
        """The plan's step ``index`` (x, y, yaw): where the plan puts it, its heading turned from
        the stance foot's as the plan turns it from its own stance footprint, then toward the
        plan's heading by :attr:`WalkingParams.pose_gain` of the gap (at most
        :attr:`WalkingParams.pose_reach` over half the width): a foot that lands short of its turn
        (a slow hip yaw) is not chased by ever larger turns, and the plan's heading is regained
        over the next steps."""
        if self._plan_start is None:  # the plan's first stance: the feet where the walk begins
            self._plan_start = {LEFT: tuple(self.feet[0]), RIGHT: tuple(self.feet[1])}
        _, x, y, yaw = self.plan[index]
        pyaw = self.plan[index - 1][3] if index > 0 else self._plan_start[side_st][2]
        uyaw = stance[2] + wrap(yaw - pyaw)
        gain, reach = self.params.pose_gain, self.params.pose_reach
        uyaw += clamp(gain * wrap(yaw - uyaw), 2 * reach / self.width)
        return x, y, wrap(uyaw)

    def _clear_of(self, stance, side_st: int, x: float, y: float, yaw: float):
        """The landing (x, y, yaw), moved sideways (along the stance foot's lateral axis, away from
        it) until its sole is :data:`SOLE_CLEARANCE` foot widths clear of the stance sole: a turning
        step's heel swings over the other foot, and a foot landing on the other stands on nothing."""
        r = self.robot
        hl, hw = 0.5 * r.foot_length, 0.5 * r.foot_width
        cx, cy = r.sole_center

        def sole(px, py, pyaw, side):
            dx, dy = _rotate(cx, side * cy, pyaw)
            return (px + dx, py + dy, pyaw, hl, hw)

        s_sw = -side_st
        away = stance[2] + s_sw * 0.5 * math.pi
        d = rectangles_apart(
            sole(stance[0], stance[1], stance[2], side_st),
            sole(x, y, yaw, s_sw),
            away,
            SOLE_CLEARANCE * r.foot_width,
        )
        if 0.0 < d < math.inf:
            x += d * math.cos(away)
            y += d * math.sin(away)
        return x, y, yaw

    def _zmp_point(self, foot, side: int):
        """Where the plan puts the ZMP on a foot: its sole's centre."""
        cx, cy = self.robot.sole_center
        dx, dy = _rotate(cx, side * cy, foot[2])
        return foot[0] + dx, foot[1] + dy

    def _preview(self):
        """The ZMP plan from now: [(r_start, r_end, duration), ...] and the DCM at its end."""
        om = self.omega
        segments = []
        if self.mode == STANDING:
            return [(self.stand_target, self.stand_target, 0.0)], self.stand_target
        if self.mode == STARTING:
            stance_side = -self.first_swing
            stance = self.feet[0 if stance_side == LEFT else 1]
            r_st = self._zmp_point(stance, stance_side)
            segments.append((self.zmp_from, r_st, max(self.start_time_left, 0.0)))
            swing_side, t_ss = self.first_swing, self.T_ss
            u = None
            index = self._planned
        else:
            index = self._planned
            swing_side = self.swing_side
            stance_side = -swing_side
            stance = self.feet[0 if stance_side == LEFT else 1]
            r_st = self._zmp_point(stance, stance_side)
            if self.phase == "single":
                # the nominal landing: the step adjustment's share is the step's, not the plan's
                t_ss = max(self.T_ss - self.t, 0.0)
                u = self.u_nominal
            else:  # double support: the ZMP moves to the foot that landed (a stop: between them)
                landed = self.feet[0 if swing_side == LEFT else 1]
                r_new = self._zmp_point(landed, swing_side)
                stop_now = self.is_stop and self._stopping()
                if stop_now:
                    r_new = (0.5 * (r_st[0] + r_new[0]), 0.5 * (r_st[1] + r_new[1]))
                left = max(self.T_ds - self.t_ds, 0.0)
                frac = left / self.T_ds if self.T_ds > 0 else 0.0
                r_now = (
                    r_new[0] + (r_st[0] - r_new[0]) * frac,
                    r_new[1] + (r_st[1] - r_new[1]) * frac,
                )
                segments.append((r_now, r_new, left))
                if stop_now:
                    return segments, r_new
                stance, stance_side, r_st = landed, swing_side, r_new
                swing_side = -swing_side
                t_ss, u = self.T_ss, None
        stop = self.is_stop if self.mode == WALKING and self.phase == "single" else self._stopping()
        horizon = 0.0
        for k in range(PREVIEW_STEPS):
            segments.append((r_st, r_st, t_ss))
            horizon += t_ss
            if u is None:
                u = self._nominal(stance, stance_side, horizon + self.T_ds, stop, index)
                index += 1
            r_u = self._zmp_point(u, swing_side)
            if stop:
                mid = (0.5 * (r_st[0] + r_u[0]), 0.5 * (r_st[1] + r_u[1]))
                segments.append((r_st, mid, self.T_ds))
                return segments, mid
            segments.append((r_st, r_u, self.T_ds))
            horizon += self.T_ds
            stance, stance_side, r_st, swing_side = u, swing_side, r_u, stance_side
            u, t_ss = None, self.T_ss
            stop = stop or (
                index >= len(self.plan) - 1 if self.plan is not None else self._stopping()
            )
        # The periodic gait's offset past the preview: the next step's displacement split into
        # its mean and alternating parts (Khadiv 2016, eq. 2 of bipedlab.lipm.dcm).
        nxt = self._nominal(stance, stance_side, horizon, stop, index)
        r_n = self._zmp_point(nxt, swing_side)
        sigma = math.exp(om * self.step_time)
        dx, dy = r_n[0] - r_st[0], r_n[1] - r_st[1]
        ax_, ay_ = _rotate(0.0, swing_side * self.width, stance[2])
        bx = (dx - ax_) / (sigma - 1.0) - ax_ / (sigma + 1.0)
        by = (dy - ay_) / (sigma - 1.0) - ay_ / (sigma + 1.0)
        return segments, (r_st[0] + bx, r_st[1] + by)

    def _reference_dcm(self):
        """The reference DCM now and the reference ZMP now, from the plan (module docstring)."""
        segments, xi = self._preview()
        for r0, r1, duration in reversed(segments):
            xi = _segment_start(xi, r0, r1, duration, self.omega)
        return xi, segments[0][0]

    # ------------------------------------------------------------------ tick

    def _init(self, state: MeasuredState) -> None:
        feet = np.asarray(state.feet, dtype=float)
        yaws = np.asarray(state.feet_yaw, dtype=float)
        self.feet = [[float(feet[i, 0]), float(feet[i, 1]), float(yaws[i])] for i in (0, 1)]
        com = np.asarray(state.com, dtype=float)
        self.com = [float(com[0]), float(com[1])]
        self.vel = [0.0, 0.0]
        self.xi_d = [float(com[0]), float(com[1])]
        self.zmp = (self.com[0], self.com[1])
        self.stand_target = self._mid_zmp()
        self.goal = [
            0.5 * (self.feet[0][0] + self.feet[1][0]),
            0.5 * (self.feet[0][1] + self.feet[1][1]),
            mean_yaw(self.feet[0][2], self.feet[1][2]),
        ]
        self.swing_side = 0
        self.phase = "double"
        self.t = 0.0
        self.t_ds = 0.0
        self.lean = 0.0
        self.clock = 0.0
        self.last_landing = 0.0
        self.landing_z, self._landed = 0.0, 0
        self._initialized = True

    def _mid_zmp(self):
        a = self._zmp_point(self.feet[0], LEFT)
        b = self._zmp_point(self.feet[1], RIGHT)
        return 0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1])

    def _begin_swing(self, swing_side: int) -> None:
        i = 0 if swing_side == LEFT else 1
        self.mode = WALKING
        self.phase = "single"
        self.swing_side = swing_side
        self.t = 0.0
        self.is_stop = self._stopping()
        stance = self.feet[1 - i]
        self._index = self._planned
        self._planned += 1
        self.u_nominal = self._nominal(
            stance, -swing_side, self.T_ss + self.T_ds, self.is_stop, self._index
        )
        self.u = list(self.u_nominal)
        self.swing = list(self.feet[i])
        self.swing_v = [0.0, 0.0, 0.0]
        self.swing_a = [0.0, 0.0, 0.0]
        self.swing_z = 0.0
        if not self.footsteps:
            self.last_landing = self.clock

    def _land(self, state: MeasuredState) -> None:
        i = 0 if self.swing_side == LEFT else 1
        feet = np.asarray(state.feet, dtype=float)
        measured = [float(feet[i, 0]), float(feet[i, 1]), float(np.asarray(state.feet_yaw)[i])]
        moved = math.hypot(self.u[0] - self.u_nominal[0], self.u[1] - self.u_nominal[1])
        self.footsteps.append(
            Footstep(
                self.swing_side,
                (self.u[0], self.u[1], self.u[2]),
                (self.u_nominal[0], self.u_nominal[1]),
                (measured[0], measured[1], measured[2]),
                self.clock - self.last_landing,
                moved > 0.005,
            )
        )
        self.last_landing = self.clock
        lam = self.params.landing_learning
        if lam > 0 and self._straight_step():
            yaw = self.feet[1 - i][2]
            bias = self.landing_bias[self.swing_side]
            ax, ay = _rotate(bias[0], bias[1], yaw)
            mx, my = _rotate(measured[0] - (self.u[0] - ax), measured[1] - (self.u[1] - ay), -yaw)
            lim = self.params.max_landing_bias
            bias[0] = clamp(bias[0] + lam * (mx - bias[0]), lim)
            bias[1] = clamp(bias[1] + lam * (my - bias[1]), lim)
        self.feet[i] = measured
        self.landing_z, self._landed = min(self.swing_z, 0.0), i
        self.phase = "double"
        self.t_ds = 0.0

    def _settle_landing(self, state: MeasuredState) -> None:
        """A foot landed by the clock above the floor keeps descending (as in the late swing) until
        it is measured down; then its target rises back to the floor at the same speed."""
        if not self.landing_z and not (self.phase == "double" and self.swing_side):
            return
        rate = DESCENT * self.step_height * self.dt / (LATEST_TOUCHDOWN * self.T_ss)
        contact = state.contact
        if self.phase == "double" and contact is not None and not contact[self._landed]:
            self.landing_z = max(self.landing_z - rate, -DESCENT * self.step_height)
        else:
            self.landing_z = min(self.landing_z + rate, 0.0)

    def _landed_foot_down(self, state: MeasuredState) -> bool:
        """Whether the foot that landed last is measured on the ground (always, without contact
        sensing), or has been given :data:`LATEST_TOUCHDOWN` of a swing more to get there: the other
        foot must not lift while this one carries nothing."""
        if state.contact is None or not self.swing_side:
            return True
        i = 0 if self.swing_side == LEFT else 1
        return bool(state.contact[i]) or self.t_ds >= self.T_ds + LATEST_TOUCHDOWN * self.T_ss

    def _end_double_support(self) -> None:
        """The double support after a landing is over: swing the other foot, or stand."""
        if self.is_stop and self._stopping():
            self.mode = STANDING
            self.phase = "double"
            self.swing_side = 0
            self.stand_target = self._mid_zmp()
        else:
            self._begin_swing(-self.swing_side)

    def _touchdown(self, state: MeasuredState) -> None:
        """End the swing at a contact near the landing point, or by the clock (step 6)."""
        i = 0 if self.swing_side == LEFT else 1
        contact = state.contact
        if contact is None:
            if self.t >= self.T_ss - 1e-9:
                self._land(state)
            return
        touched = bool(contact[i]) and self.t >= EARLIEST_TOUCHDOWN * self.T_ss
        if (touched and self._near_target(state, i)) or self.t >= self.T_ss * (
            1.0 + LATEST_TOUCHDOWN
        ) - 1e-9:
            self._land(state)

    def _near_target(self, state: MeasuredState, i: int) -> bool:
        """Whether the swing foot is within :data:`TOUCHDOWN_REACH` foot lengths of its landing
        point and :data:`TOUCHDOWN_TURN` of its heading (a contact farther away is a scuff, not the
        landing)."""
        foot = np.asarray(state.feet, dtype=float)[i]
        yaw = float(np.asarray(state.feet_yaw, dtype=float)[i])
        near = math.hypot(foot[0] - self.u[0], foot[1] - self.u[1]) < TOUCHDOWN_REACH * max(
            self.robot.foot_length, 1e-3
        )
        return near and abs(wrap(yaw - self.u[2])) < TOUCHDOWN_TURN

    def _straight_step(self) -> bool:
        stance_yaw = self.feet[0 if self.swing_side == RIGHT else 1][2]
        return abs(wrap(self.u[2] - stance_yaw)) < STRAIGHT_STEP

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
        p, dt, om = self.params, self.dt, self.omega
        feet_m = np.asarray(state.feet, dtype=float)
        yaw_m = np.asarray(state.feet_yaw, dtype=float)
        self._update_command()
        self._update_goal(feet_m, yaw_m)
        com = np.asarray(state.com, dtype=float)
        vel = np.asarray(state.com_velocity, dtype=float)
        cx, cy = float(com[0]), float(com[1])
        xi_m = (cx + float(vel[0]) / om, cy + float(vel[1]) / om)
        cop = state.cop
        have_cop = cop is not None and math.isfinite(cop[0]) and math.isfinite(cop[1])
        self._have_cop = have_cop
        # The measured DCM predicted ahead by the servos' lag, diverging from the CoP (low-passed:
        # a sole's load jumps between its contact points from one tick to the next).
        if have_cop:
            f = self._cop_filtered
            if f is None:
                f = self._cop_filtered = [float(cop[0]), float(cop[1])]
            a = dt / (COP_FILTER + dt)
            f[0] += a * (float(cop[0]) - f[0])
            f[1] += a * (float(cop[1]) - f[1])
            base = (f[0], f[1])
        else:
            base = self.zmp
        grow = math.exp(om * self.lag)
        xi_p = (base[0] + (xi_m[0] - base[0]) * grow, base[1] + (xi_m[1] - base[1]) * grow)

        # Mode changes.
        plan = self.plan
        if self.mode == STANDING and (
            any(self.target) or (plan is not None and self._planned < len(plan))
        ):
            vy, wz = self.target[1], self.target[2]
            if plan is not None:
                self.first_swing = plan[self._planned][0]
            else:
                self.first_swing = (
                    (LEFT if vy > 0 else RIGHT)
                    if vy
                    else ((LEFT if wz > 0 else RIGHT) if wz else RIGHT)
                )
            self.mode = STARTING
            self.zmp_from = self.zmp
            self.start_time_left = p.start_time
        if self.mode == STARTING:
            self.start_time_left -= dt
            if self.start_time_left <= 0:
                self._begin_swing(self.first_swing)
        if (
            self.mode == WALKING
            and self.phase == "double"
            and self.t_ds >= self.T_ds - 1e-9
            and self._landed_foot_down(state)
        ):
            self._end_double_support()
        # The reference DCM and ZMP, and the desired ZMP kept in the support.
        xi_r, r_now = self._reference_dcm()
        k = p.stand_gain if self.mode == STANDING else p.dcm_gain
        gain = 1.0 + k / om
        ex, ey = xi_p[0] - xi_r[0], xi_p[1] - xi_r[1]
        want = (r_now[0] + gain * ex, r_now[1] + gain * ey)
        zmp = self._support_clip(want)
        if self.mode == WALKING and self.phase == "single":
            self._place_step(want, zmp, ex, ey, gain)
            self._advance_swing()
            self.t += dt
            self._touchdown(state)
        elif self.mode == WALKING:
            self.t_ds += dt
        self._settle_landing(state)
        self.clock += dt
        self.zmp = zmp

        # The commanded DCM drifts as the desired ZMP drives it and is pulled toward the (predicted)
        # measured one; the commanded CoM follows it (step 5).
        ka = p.dcm_anchor
        for a in (0, 1):
            xd = self.xi_d[a]
            xd += dt * (om * (xd - zmp[a]) + ka * (xi_p[a] - xd))
            self.xi_d[a] = xd
            self.vel[a] = om * (xd - self.com[a])
            self.com[a] += dt * self.vel[a]
        lead = p.max_lead
        dx, dy = self.com[0] - cx, self.com[1] - cy
        dist = math.hypot(dx, dy)
        if dist > lead:
            self.com[0], self.com[1] = cx + dx * lead / dist, cy + dy * lead / dist
        fwd = self.params.max_speed[0]
        self.lean = p.torso_lean * (max(self.cmd[0], 0.0) / fwd if fwd > 0 else 0.0)
        return self._joint_targets(state, (ex, ey))

    def _support_clip(self, want):
        """``want`` kept in the support now (module docstring, step 3)."""
        hx, hy = self._reach
        if self.mode == WALKING and self.phase == "single":
            side = -self.swing_side
            foot = self.feet[0 if side == LEFT else 1]
            zx, zy = self._zmp_point(foot, side)
            lx, ly = _rotate(want[0] - zx, want[1] - zy, -foot[2])
            lx, ly = clamp(lx, hx), clamp(ly, hy)
            dx, dy = _rotate(lx, ly, foot[2])
            return zx + dx, zy + dy
        # both feet: the box around both soles' reachable regions, in the feet's mean heading
        a = self._zmp_point(self.feet[0], LEFT)
        b = self._zmp_point(self.feet[1], RIGHT)
        yaw = mean_yaw(self.feet[0][2], self.feet[1][2])
        mx, my = 0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1])
        ax, ay = _rotate(a[0] - mx, a[1] - my, -yaw)
        bx, by = -ax, -ay
        lx, ly = _rotate(want[0] - mx, want[1] - my, -yaw)
        lx = min(max(lx, min(ax, bx) - hx), max(ax, bx) + hx)
        ly = min(max(ly, min(ay, by) - hy), max(ay, by) + hy)
        dx, dy = _rotate(lx, ly, yaw)
        return mx + dx, my + dy

    def _place_step(self, want, zmp, ex: float, ey: float, gain: float) -> None:
        """Move the landing point by the DCM error the support cannot absorb (step 4)."""
        if self.t >= self.params.freeze * self.T_ss:
            return
        # the error the clipped ZMP leaves, carried to the end of the swing
        rem = max(self.T_ss - self.t, 0.0) + 0.5 * self.T_ds
        grow = math.exp(self.omega * rem) * self.params.step_gain / gain
        excess_x, excess_y = (want[0] - zmp[0]) * grow, (want[1] - zmp[1]) * grow
        stance_side = -self.swing_side
        stance = self.feet[0 if stance_side == LEFT else 1]
        self.u_nominal = self._nominal(stance, stance_side, rem, self.is_stop, self._index)
        ux, uy = self.u_nominal[0] + excess_x, self.u_nominal[1] + excess_y
        (lo_x, lo_y), (hi_x, hi_y) = self.box
        ax, ay = _rotate(ux - stance[0], uy - stance[1], -stance[2])
        s_sw = self.swing_side
        if self.plan is not None:  # the box holds the plan's own step too
            nx, ny = _rotate(
                self.u_nominal[0] - stance[0], self.u_nominal[1] - stance[1], -stance[2]
            )
            lo_x, hi_x = min(lo_x, nx), max(hi_x, nx)
            lo_y, hi_y = min(lo_y, s_sw * ny), max(hi_y, s_sw * ny)
        ax = min(max(ax, lo_x), hi_x)
        lat = min(max(s_sw * ay, lo_y), hi_y)
        dx, dy = _rotate(ax, s_sw * lat, stance[2])
        self.u = list(
            self._clear_of(
                stance, stance_side, stance[0] + dx, stance[1] + dy, self.u_nominal[2]
            )
        )

    def _advance_swing(self) -> None:
        aim = [self.u[0], self.u[1]]
        if self._straight_step():
            bias = self.landing_bias[self.swing_side]
            yaw = self.feet[0 if self.swing_side == RIGHT else 1][2]
            bx, by = _rotate(bias[0], bias[1], yaw)
            aim[0] -= bx
            aim[1] -= by
        target = (aim[0], aim[1], self.swing[2] + wrap(self.u[2] - self.swing[2]))
        remaining = max(self.T_ss - self.t, 0.0)
        for j in range(3):
            self.swing[j], self.swing_v[j], self.swing_a[j] = _quintic_step(
                self.swing[j], self.swing_v[j], self.swing_a[j], target[j], remaining, self.dt
            )
        phi = (self.t + self.dt) / self.T_ss
        h = self.step_height
        if phi < 1.0:
            a, b = self._lift
            self.swing_z = h * phi**a * (1.0 - phi) ** b / self._lift_peak
        else:  # late: keep descending toward the floor
            over = min((phi - 1.0) / LATEST_TOUCHDOWN, 1.0)
            self.swing_z = -DESCENT * h * over

    # ------------------------------------------------------------------ joints

    def foot_references(self) -> tuple[np.ndarray, np.ndarray]:
        """Where the controller wants the soles now: left and right (4,) (x, y, z, yaw), world
        frame, m and rad; the swing foot's along its trajectory."""
        feet = [np.array([f[0], f[1], 0.0, f[2]]) for f in self.feet]
        if self.landing_z:
            feet[self._landed][2] = self.landing_z
        if self.mode == WALKING and self.phase == "single":
            i = 0 if self.swing_side == LEFT else 1
            feet[i] = np.array([self.swing[0], self.swing[1], self.swing_z, self.swing[2]])
        return feet[0], feet[1]

    def foot_motion(self) -> tuple[tuple[float, ...], tuple[float, ...]] | None:
        """The swing sole's planned velocity and acceleration now, world frame: ``(vx, vy, vz,
        yaw rate)`` (m/s, rad/s) and its derivative (m/s^2, rad/s^2); None while no foot swings
        (the stance sole does not move)."""
        if not (self.mode == WALKING and self.phase == "single"):
            return None
        T, h = self.T_ss, self.step_height
        phi = self.t / T
        if phi < 1.0:
            a, b = self._lift
            k = h / self._lift_peak
            # z = k phi^a (1 - phi)^b, differentiated in phi, then over the swing's duration
            p0, p1 = max(phi, 1e-9), max(1.0 - phi, 1e-9)
            z = k * p0**a * p1**b
            dz = z * (a / p0 - b / p1)
            ddz = z * ((a / p0 - b / p1) ** 2 - a / p0**2 - b / p1**2)
            vz, az = dz / T, ddz / T**2
        else:  # the late descent: constant speed to its floor
            late = (phi - 1.0) / LATEST_TOUCHDOWN
            vz = -DESCENT * h / (LATEST_TOUCHDOWN * T) if late < 1.0 else 0.0
            az = 0.0
        v, acc = self.swing_v, self.swing_a
        return (v[0], v[1], vz, v[2]), (acc[0], acc[1], az, acc[2])

    def _joint_targets(self, state: MeasuredState, error) -> np.ndarray:
        left, right = self.foot_references()
        yaw = mean_yaw(float(left[3]), float(right[3]))
        r = self.robot
        ox, oy = _rotate(r.com_offset[0], r.com_offset[1], yaw)
        pelvis = (self.com[0] - ox, self.com[1] - oy, self.com_height - r.com_offset[2])
        tilt, soles = self._balance(state, error, yaw)
        q = self._leg_ik(pelvis, yaw, tilt, (left, right), soles, state)
        self.rate_limited = False
        if self.servo is not None and self._last_q is not None:
            step = self.servo.speed * self.dt
            limited = np.minimum(np.maximum(q, self._last_q - step), self._last_q + step)
            self.rate_limited = bool(np.any(limited != q))
            q = limited
        self._last_q = q
        return q

    def _balance(self, state: MeasuredState, error, heading: float):
        """The balance strategies as orientations (step 8): the commanded pelvis tilt (pitch, roll)
        and each sole's (pitch, roll), rad.

        In task space, so that every joint layout (tilted hip axes included) gets them through its
        IK: the hip strategy tilts the commanded pelvis against the torso's tilt
        (``-k_h (pitch, roll)``, the stance hips turning it back toward level); the ankle strategy and
        the CoP feedback tilt each stance sole (``k_t tilt + k_r rate + k_x e / z_c`` about the
        sole's axes: its leading edge presses and the CoP moves toward the fall).
        """
        p = self.params
        g = p.balance
        c, s = math.cos(heading), math.sin(heading)
        ex = c * error[0] + s * error[1]
        ey = -s * error[0] + c * error[1]
        pitch = state.pitch - self.lean
        ankle_pitch = clamp(
            g.ankle_tilt * pitch
            + g.ankle_rate * state.pitch_rate
            + g.ankle_dcm * ex / self.com_height,
            g.max_ankle,
        )
        ankle_roll = clamp(
            g.ankle_tilt * state.roll
            + g.ankle_rate * state.roll_rate
            - g.ankle_dcm * ey / self.com_height,
            g.max_ankle,
        )
        tilt = (
            self.lean - clamp(g.hip_tilt * pitch, g.max_hip),
            -clamp(g.hip_tilt * state.roll, g.max_hip),
        )
        cop = self._cop_filtered
        sensed = p.cop_gain > 0 and cop is not None and self._have_cop
        support = self.support
        lim = p.max_cop_correction
        soles = []
        for leg, on in ((0, support >= 0), (1, support <= 0)):
            corr = self.cop_correction[leg]
            if not on:  # a swing sole lets its correction go and stays level
                corr[0] -= self.dt / p.cop_leak * corr[0]
                corr[1] -= self.dt / p.cop_leak * corr[1]
                soles.append((0.0, 0.0))
                continue
            if sensed:
                # the error in this sole's frame: pitched toes down, the CoP moves forward; rolled
                # to the right (negative), it moves to the left
                yaw = self.feet[leg][2]
                dx, dy = _rotate(self.zmp[0] - float(cop[0]), self.zmp[1] - float(cop[1]), -yaw)
                corr[0] = clamp(corr[0] + self.dt * (p.cop_gain * dx - corr[0] / p.cop_leak), lim)
                corr[1] = clamp(corr[1] + self.dt * (-p.cop_gain * dy - corr[1] / p.cop_leak), lim)
            soles.append((ankle_pitch + corr[0], ankle_roll + corr[1]))
        return tilt, soles

    def _leg_ik(self, pelvis, yaw: float, tilt, feet, soles, state: MeasuredState) -> np.ndarray:
        """Both legs' angles for the pelvis at ``pelvis`` (x, y, z) turned by ``yaw`` and tilted by
        ``tilt`` (pitch, roll), and the soles at ``feet`` (x, y, z, yaw) tilted by ``soles``
        (pitch, roll each).

        The swing leg is solved for the pelvis as measured (its tilt by the torso's, times the
        swing-leg levelling gain): its foot then keeps its course in the world however the torso
        tilts. Warm-started Newton from the last tick's angles
        (:class:`bipedlab.lipm.leg_ik.ChainSolver`), seeded on the first tick by the leg IK of a
        plan; a pose out of reach is reached as closely as the leg and its limits allow and counted
        in :attr:`ik_failures`.
        """
        if self._solvers is None:
            self._solvers = self._seed_solvers(pelvis, yaw, feet[0], feet[1])
        level = self.params.balance.swing_tilt
        out = np.empty(12)
        failed = ""
        support = self.support
        for k, foot in enumerate(feet):
            swing = (k == 0 and support < 0) or (k == 1 and support > 0)
            if swing:
                pitch = tilt[0] + level * (state.pitch - tilt[0])
                roll = tilt[1] + level * (state.roll - tilt[1])
            else:
                pitch, roll = tilt
            (a0, a1, a2), (b0, b1, b2), (c0, c1, c2) = _rpy_matrix(yaw, pitch, roll)
            dx, dy, dz = foot[0] - pelvis[0], foot[1] - pelvis[1], foot[2] - pelvis[2]
            # the sole's position and rotation in the pelvis frame: R_p^T d, R_p^T R_f
            local = (
                a0 * dx + b0 * dy + c0 * dz,
                a1 * dx + b1 * dy + c1 * dz,
                a2 * dx + b2 * dy + c2 * dz,
            )
            f0, f1, f2 = _rpy_matrix(foot[3], soles[k][0], soles[k][1])
            rel = tuple(
                (
                    a * f0[0] + b * f1[0] + c * f2[0],
                    a * f0[1] + b * f1[1] + c * f2[1],
                    a * f0[2] + b * f1[2] + c * f2[2],
                )
                for a, b, c in ((a0, b0, c0), (a1, b1, c1), (a2, b2, c2))
            )
            solver = self._solvers[k]
            out[6 * k : 6 * k + 6] = solver.solve(
                local, rel, tol=IK_TOLERANCE, iterations=4, max_step=IK_STEP
            )
            if solver.residual > IK_REACH:
                failed = (
                    f"{'left' if k == 0 else 'right'} foot {solver.residual:.3f} from its target"
                )
        if failed:
            self.ik_failures += 1
            self.last_ik_error = failed
        return out

    def _seed_solvers(self, pelvis, yaw: float, left, right):
        """The two legs' warm-started solvers, seeded by the plan's leg IK at the first pose (or the
        robot's standing angles when that pose is out of reach)."""
        r = self.robot
        seeds = []
        for side, foot, k in ((LEFT, left, 0), (RIGHT, right, 1)):
            d = (foot[0] - pelvis[0], foot[1] - pelvis[1], foot[2] - pelvis[2])
            local = (*_rotate(d[0], d[1], -yaw), d[2])
            try:
                seeds.append(solve_leg_ik(r, side, local, foot_yaw=np.array([foot[3] - yaw])))
            except UnreachableError:
                standing = r.standing_joints or (0.0,) * 12
                seeds.append(np.asarray(standing[6 * k : 6 * k + 6], dtype=float))
        return [
            ChainSolver(
                chain, r.joint_lower[6 * k : 6 * k + 6], r.joint_upper[6 * k : 6 * k + 6], q
            )
            for k, (chain, q) in enumerate(zip(r.chains, seeds))
        ]

    # ------------------------------------------------------------------ introspection

    def gait_phase(self) -> tuple[int, float]:
        """(steps landed so far, share of the current step elapsed: the swing, then the double
        support); (-1, 0) while not walking."""
        if self.mode != WALKING:
            return -1, 0.0
        elapsed = self.t if self.phase == "single" else self.T_ss + self.t_ds
        return len(self.footsteps), min(elapsed / (self.T_ss + self.T_ds), 0.999999)

    def reference_state(self) -> MeasuredState:
        """The controller's own commanded state as a :class:`MeasuredState` (perfect tracking):
        commanded CoM (m) and velocity (m/s), sole references (m) and yaws (rad)."""
        left, right = self.foot_references()
        return MeasuredState(
            np.array(self.com),
            np.array(self.vel),
            np.array([left[:3], right[:3]]),
            np.array([left[3], right[3]]),
        )
