"""ZMP preview control (Kajita et al. 2003): the second walking-pattern generator.

The CoM moves like a cart on a massless table of height ``z_c`` (the *cart-table model*): the ZMP is
``p = x - z_c / g * x''``. With the CoM jerk ``u`` as input and the state ``(x, x', x'')`` sampled every
``dt``, the model is linear and discrete,

    x[k+1] = A x[k] + B u[k],    p[k] = C x[k].

The controller is Katayama's *preview servo*: an LQ optimal tracker of the ZMP reference for the system
augmented with the integral of the ZMP error (the integral action removes steady errors), whose optimal
input has three parts,

    u[k] = -G_i sum_{i<=k} (p[i] - p_ref[i]) - G_x x[k] - sum_{j=1}^{N} G_d[j] p_ref[k+j],

the last one being the *preview*: it reacts to the ZMP reference up to ``N dt`` ahead, so the CoM starts
moving before the ZMP does. The gains come from the discrete algebraic Riccati equation of the augmented
system (solved with :func:`scipy.linalg.solve_discrete_are`).

:func:`plan_walk_preview` turns this into a full pattern generator with the same keyword interface as
:func:`bipedlab.lipm.pattern.plan_walk`: it reuses the LIPM footstep plan, swing-foot trajectory and
leg IK, and replaces only the CoM: a ZMP reference that stays at the middle of the feet while standing,
moves linearly from ankle to ankle during each double support, rests on the support ankle during
single support, and returns to the middle of the feet at the end; the preview servo then gives the CoM.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from bipedlab.errors import ParameterError, check_range
from bipedlab.lipm.footsteps import SupportPhases, arc_plan, goal_plan, support_phases
from bipedlab.lipm.pattern import (
    DEFAULT_DISTANCE,
    WalkPattern,
    assemble_pattern,
    plan_walk,
)
from bipedlab.lipm.pendulum import GRAVITY, time_constant
from bipedlab.lipm.robots import Robot, get_robot

DEFAULT_HORIZON = 1.6
"""Preview horizon, s: Kajita et al. use 1.6 s; the gains have decayed to ~1e-4 of G_d[1] by then."""

DEFAULT_ERROR_WEIGHT = 1.0
"""Weight Q_e of the squared ZMP error in the LQ cost (Kajita et al. 2003), 1/m^2."""

DEFAULT_INPUT_WEIGHT = 1e-7
"""Weight R of the squared jerk increment in the LQ cost, s^6/m^2. Kajita et al. (2003) use 1e-6 for
a CoM 0.814 m high; our robots' CoM is about 3x lower and their double supports short (the OP3's ZMP
crosses 0.1 m in 0.05 s), and 1e-7 halves the tracking error (RMS ~2 mm for the OP3's default gait,
~1 mm with 0.1 s double supports)."""

START_LEAD = 2.0
"""Standing time before the start shift, in units of T_c = sqrt(z_c / g). To leave rest toward the
first stance foot the CoM must first be pushed the other way (the pendulum is non-minimum-phase), and
the preview servo does that ahead of the reference; without a lead it has no time to, and the ZMP
misses the start of the reference by several centimetres (~8 cm for the OP3), with it by < 2 cm."""


@dataclass(frozen=True, eq=False)
class CartTable:
    """The discrete cart-table model of the CoM along one horizontal axis.

    Parameters
    ----------
    com_height : float
        Height z_c of the CoM above the ground, m.
    dt : float
        Sample time, s.
    gravity : float
        Gravitational acceleration, m/s^2.
    """

    com_height: float
    dt: float
    gravity: float = GRAVITY

    @property
    def A(self) -> np.ndarray:
        """State matrix (3, 3) of ``(x, x', x'')`` under constant jerk."""
        dt = self.dt
        return np.array([[1.0, dt, dt * dt / 2], [0.0, 1.0, dt], [0.0, 0.0, 1.0]])

    @property
    def B(self) -> np.ndarray:
        """Input matrix (3, 1): the effect of one sample of jerk, m/s^3."""
        dt = self.dt
        return np.array([[dt**3 / 6], [dt * dt / 2], [dt]])

    @property
    def C(self) -> np.ndarray:
        """Output matrix (1, 3): the ZMP ``p = x - z_c/g x''``."""
        return np.array([[1.0, 0.0, -self.com_height / self.gravity]])

    def zmp(self, state: np.ndarray) -> np.ndarray:
        """ZMP of cart-table states, ``p = x - z_c / g x''`` per axis.

        Parameters
        ----------
        state : numpy.ndarray
            (..., 3, n_axes) CoM position (m), velocity (m/s) and acceleration (m/s^2).

        Returns
        -------
        numpy.ndarray
            (..., n_axes) ZMP, m.
        """
        return state[..., 0, :] - self.com_height / self.gravity * state[..., 2, :]


@dataclass(frozen=True, eq=False)
class PreviewController:
    """Gains of the ZMP preview servo for one cart-table model.

    Attributes
    ----------
    cart : CartTable
        The plant.
    error_weight, input_weight : float
        The LQ weights Q_e and R.
    riccati : numpy.ndarray
        The solution P (4, 4) of the DARE of the augmented system ``(e, x)``.
    integral_gain : float
        G_i, gain on the summed ZMP error, m/s^3 per m.
    state_gain : numpy.ndarray
        G_x (3,), gain on ``(x, x', x'')``.
    preview_gains : numpy.ndarray
        G_d (N,), gains on ``p_ref[k+1] ... p_ref[k+N]``.
    """

    cart: CartTable
    error_weight: float
    input_weight: float
    riccati: np.ndarray
    integral_gain: float
    state_gain: np.ndarray
    preview_gains: np.ndarray

    @property
    def horizon(self) -> float:
        """Preview horizon, s."""
        return len(self.preview_gains) * self.cart.dt

    def augmented_system(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The system augmented with the summed ZMP error (Katayama's servo form).

        The state is ``(e, dx)``: e the ZMP error and dx the increment of ``(x, x', x'')``; the input the
        increment of jerk. The DARE of ``(A~, B~, Q~, R)`` gives :attr:`riccati`.

        Returns
        -------
        A : numpy.ndarray
            (4, 4) ``[[1, C A], [0, A]]``.
        B : numpy.ndarray
            (4, 1) ``[C B; B]``.
        Q : numpy.ndarray
            (4, 4) weight ``Q_e`` on the error alone.
        """
        return _augmented(self.cart, self.error_weight)

    def track(self, zmp_reference: np.ndarray, initial_com: np.ndarray | None = None) -> np.ndarray:
        """Run the servo along a ZMP reference.

        Parameters
        ----------
        zmp_reference : numpy.ndarray
            Reference ZMP (n, n_axes) or (n,), m, sampled every ``cart.dt``. Beyond its end the reference is
            held at its last value (the previewed future of a walk that ends standing).
        initial_com : numpy.ndarray, optional
            Initial CoM position (n_axes,), m, at rest; default the first reference sample.

        Returns
        -------
        numpy.ndarray
            CoM states (n, 3, n_axes): position (m), velocity (m/s) and acceleration (m/s^2) at each
            sample.
        """
        ref = np.asarray(zmp_reference, dtype=float)
        if ref.ndim == 1:
            ref = ref[:, None]
        n, n_axes = ref.shape
        gd = self.preview_gains
        horizon = len(gd)
        future = np.concatenate([ref, np.repeat(ref[-1:], horizon, axis=0)])
        # Every preview term at once: previewed[k] = sum_j G_d[j] p_ref[k + 1 + j].
        windows = np.lib.stride_tricks.sliding_window_view(future[1:], horizon, axis=0)[:n]
        previewed = windows @ gd
        A, B = self.cart.A, self.cart.B[:, 0]
        c_row = self.cart.C[0]
        x = np.zeros((3, n_axes))
        x[0] = ref[0] if initial_com is None else np.asarray(initial_com, dtype=float)
        error_sum = np.zeros(n_axes)
        out = np.empty((n, 3, n_axes))
        for k in range(n):  # a recursion: each input depends on the state it produced
            out[k] = x
            error_sum += c_row @ x - ref[k]
            u = -self.integral_gain * error_sum - self.state_gain @ x - previewed[k]
            x = A @ x + np.outer(B, u)
        return out


def _augmented(cart: CartTable, error_weight: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    A, B, C = cart.A, cart.B, cart.C
    a_aug = np.block([[np.eye(1), C @ A], [np.zeros((3, 1)), A]])
    b_aug = np.vstack([C @ B, B])
    q_aug = np.zeros((4, 4))
    q_aug[0, 0] = error_weight
    return a_aug, b_aug, q_aug


def design_preview_controller(
    com_height: float,
    dt: float,
    *,
    horizon: float = DEFAULT_HORIZON,
    error_weight: float = DEFAULT_ERROR_WEIGHT,
    input_weight: float = DEFAULT_INPUT_WEIGHT,
    gravity: float = GRAVITY,
) -> PreviewController:
    """Gains of the ZMP preview servo (Katayama et al. 1985, Kajita et al. 2003).

    Parameters
    ----------
    com_height : float
        CoM height z_c, m.
    dt : float
        Sample time, s.
    horizon : float
        Preview horizon, s.
    error_weight, input_weight : float
        LQ weights Q_e (on the ZMP error) and R (on the jerk increment).
    gravity : float
        m/s^2.

    Returns
    -------
    PreviewController
    """
    com_height = check_range("com_height", com_height, 0.0, None, low_open=True, unit="m")
    dt = check_range("dt", dt, 0.0, 0.1, low_open=True, unit="s")
    horizon = check_range("horizon", horizon, dt, 10.0, unit="s")
    error_weight = check_range("error_weight", error_weight, 0.0, None, low_open=True)
    input_weight = check_range("input_weight", input_weight, 0.0, None, low_open=True)
    cart = CartTable(com_height, dt, gravity)
    a_aug, b_aug, q_aug = _augmented(cart, error_weight)
    riccati = scipy.linalg.solve_discrete_are(a_aug, b_aug, q_aug, np.array([[input_weight]]))
    scale = input_weight + (b_aug.T @ riccati @ b_aug).item()
    gain = (b_aug.T @ riccati @ a_aug)[0] / scale  # (G_i, G_x), since A~ = [I~ F~]
    closed_loop = a_aug - np.outer(b_aug[:, 0], gain)
    n = max(1, int(round(horizon / dt)))
    preview = np.empty(n)
    preview[0] = -gain[0]
    x_col = -closed_loop.T @ riccati[:, 0]  # X_1 = -A_c^T P I~
    for j in range(1, n):
        preview[j] = (b_aug[:, 0] @ x_col) / scale
        x_col = closed_loop.T @ x_col
    return PreviewController(
        cart, error_weight, input_weight, riccati, float(gain[0]), gain[1:].copy(), preview
    )


# ---------------------------------------------------------------------------------------------------
# The pattern generator
# ---------------------------------------------------------------------------------------------------


def zmp_reference(phases: SupportPhases, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The ZMP reference of a walk's support phases at times ``t``, and each sample's phase.

    Linear in every phase from its start to its end ZMP: at rest on the support ankle in single
    support, a ramp from ankle to ankle in double support. The first phase (the start shift) ramps
    from the CoM's rest point between the feet, since the preview servo does not need the LIPM
    generator's solved start ZMP.

    Parameters
    ----------
    phases : SupportPhases
        The walk's phases (times in s, ZMPs in m, world frame).
    t : numpy.ndarray
        (n,) sample times, s; times beyond the walk hold the last value.

    Returns
    -------
    zmp : numpy.ndarray
        (n, 2) reference ZMP, world frame, m.
    phase : numpy.ndarray
        (n,) phase index of each sample.
    """
    start = np.array(phases.zmp_start, dtype=float)
    start[0] = phases.com_start
    phase = np.clip(np.searchsorted(phases.start, t, side="right") - 1, 0, len(phases.start) - 1)
    frac = np.clip((t - phases.start[phase]) / phases.duration[phase], 0.0, 1.0)[:, None]
    return start[phase] + (phases.zmp_end[phase] - start[phase]) * frac, phase


def plan_walk_preview(
    robot: Robot | str,
    *,
    step_length: float | None = None,
    step_width: float | None = None,
    single_support: float | None = None,
    com_height: float | None = None,
    distance: float | None = None,
    turn: float = 0.0,
    rate: float | None = None,
    goal=None,
    double_support: float | None = None,
    step_height: float | None = None,
    horizon: float = DEFAULT_HORIZON,
) -> WalkPattern:
    """Plan a walk from standing to standing with the ZMP preview servo as the CoM generator.

    The keyword interface and the result are those of :func:`bipedlab.lipm.pattern.plan_walk`, from
    which the footstep plan, the support phases, the swing-foot trajectory and the leg IK are reused;
    only the CoM differs: it is the preview servo's response (:class:`PreviewController`) to the
    piecewise-linear ZMP reference of :func:`zmp_reference`, starting at rest between the feet.
    The pattern's ``zmp`` is the cart-table ZMP of that CoM: it follows the reference within ~1 mm
    RMS (a few mm at the corners of fast double-support ramps, up to ~2 cm while leaving rest). The
    pattern starts with :data:`START_LEAD` x T_c of standing (see there); with the robot's default
    ``double_support = 0`` (the AF10's paper gait) the reference jumps from ankle to ankle.

    Parameters
    ----------
    robot, step_length, step_width, single_support, com_height, distance, turn, rate, goal, \
double_support, step_height
        As for :func:`bipedlab.lipm.pattern.plan_walk`.
    horizon : float
        Preview horizon, s.

    Returns
    -------
    WalkPattern

    Raises
    ------
    ParameterError, PlanError, UnreachableError
        As :func:`bipedlab.lipm.pattern.plan_walk`.
    """
    robot = get_robot(robot)
    gait = robot.check_gait(
        robot.gait.with_(
            step_length=step_length,
            step_width=step_width,
            single_support=single_support,
            com_height=com_height,
            rate=rate,
            double_support=double_support,
            step_height=step_height,
        )
    )
    turn = check_range("turn", turn, -4 * math.pi, 4 * math.pi, unit="rad")
    if goal is not None:
        plan = goal_plan(robot, gait, goal)
    else:
        distance = DEFAULT_DISTANCE if distance is None else distance
        if distance == 0.0 and turn == 0.0:
            raise ParameterError("distance", distance, "distance > 0 m, or a non-zero turn")
        plan = arc_plan(robot, gait, distance, turn)
    phases = support_phases(plan, gait)
    dt = 1.0 / gait.rate
    lead = START_LEAD * time_constant(gait.com_height)
    t = np.arange(int(math.floor((lead + phases.end_time) * gait.rate + 1e-9)) + 1) * dt
    walk_t = np.maximum(t - lead, 0.0)  # the phases' clock: standing at its t = 0 during the lead
    reference, phase = zmp_reference(phases, walk_t)
    controller = design_preview_controller(gait.com_height, dt, horizon=horizon)
    state = controller.track(reference, initial_com=phases.com_start)
    return assemble_pattern(
        robot,
        gait,
        plan,
        phases,
        phase,
        t,
        walk_t - phases.start[phase],
        state[:, 0],
        state[:, 1],
        controller.cart.zmp(state),
    )


GENERATORS = {"lipm": plan_walk, "preview": plan_walk_preview}
"""The pattern generators by name: the paper's closed-form LIPM, and ZMP preview control."""


def plan_with(generator: str, robot: Robot | str, **params) -> WalkPattern:
    """Plan a walk with the generator named ``generator``.

    Parameters
    ----------
    generator : str
        ``"lipm"`` (the paper's closed form, :func:`bipedlab.lipm.pattern.plan_walk`) or
        ``"preview"`` (ZMP preview control, :func:`plan_walk_preview`); case-insensitive.
    robot : Robot or str
        The robot, or a built-in robot's name.
    **params
        The keyword arguments of :func:`bipedlab.lipm.pattern.plan_walk` (step length in m, timing in
        s, ...).

    Returns
    -------
    WalkPattern

    Raises
    ------
    ParameterError
        For an unknown generator or a parameter out of range.
    """
    try:
        plan = GENERATORS[str(generator).strip().lower()]
    except KeyError:
        raise ParameterError("generator", generator, " or ".join(GENERATORS)) from None
    return plan(robot, **params)
