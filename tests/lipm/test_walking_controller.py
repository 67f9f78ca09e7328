"""DCM math, step adjustment and the velocity-commanded walking controller (no physics)."""

import math

import numpy as np
import pytest
from scipy.optimize import minimize

from bipedlab.errors import ParameterError
from bipedlab.lipm.dcm import (
    AdjustmentWeights,
    adjust_step,
    dcm,
    dcm_after,
    natural_frequency,
    nominal_offset,
)
from bipedlab.lipm.pendulum import lipm_state
from bipedlab.lipm.robots import get_robot
from bipedlab.lipm.walking_controller import MeasuredState, WalkingController, WalkingParams

OMEGA = natural_frequency(0.235)


def test_dcm_obeys_its_first_order_dynamics_by_finite_differences():
    p = np.array([0.01, -0.02])
    c0, v0 = np.array([0.03, 0.01]), np.array([0.1, -0.05])
    t = np.linspace(0.0, 0.3, 301)
    c, v = lipm_state(t[:, None], c0, v0, 1 / OMEGA, zmp=p)
    xi = dcm(c, v, OMEGA)
    h = t[1] - t[0]
    rate = (xi[2:] - xi[:-2]) / (2 * h)
    np.testing.assert_allclose(rate, OMEGA * (xi[1:-1] - p), rtol=2e-4, atol=1e-7)
    # and eq. (1) in closed form
    np.testing.assert_allclose(dcm_after(t, xi[0], p, OMEGA), xi, atol=1e-12)
    # the CoM follows the DCM: c' = omega (xi - c)
    np.testing.assert_allclose(v, OMEGA * (xi - c), atol=1e-12)


def test_nominal_offset_is_the_periodic_gait():
    T, d, w = 0.32, np.array([0.07, 0.0]), 0.08
    u, side = np.zeros(2), -1  # stance left, the right foot swings
    b_prev = nominal_offset(d, np.array([0.0, -side * w]), T, OMEGA)
    xi = u + b_prev
    for _ in range(6):  # the closed form walked step by step stays on the 2-cycle
        u_next = u + d + np.array([0.0, side * w])
        b = nominal_offset(d, np.array([0.0, side * w]), T, OMEGA)
        xi_end = dcm_after(T, xi, u, OMEGA)
        np.testing.assert_allclose(xi_end - u_next, b, atol=1e-12)
        u, xi, side = u_next, xi_end, -side


def _nominal_case():
    T = 0.32
    p = np.array([0.0, 0.04])
    u_nom = p + np.array([0.07, -0.08])
    b_nom = nominal_offset(np.array([0.07, 0.0]), np.array([0.0, -0.08]), T, OMEGA)
    # the DCM where the nominal gait has it at t = 0.1 s
    xi = dcm_after(0.1 - T, u_nom + b_nom, p, OMEGA)
    return T, p, u_nom, b_nom, xi


def test_on_its_path_the_step_is_not_adjusted():
    T, p, u_nom, b_nom, xi = _nominal_case()
    res = adjust_step(xi, p, 0.1, OMEGA, u_nom, T, b_nom, duration_bounds=(0.25, 0.4))
    np.testing.assert_allclose(res.position, u_nom, atol=1e-9)
    assert res.duration == pytest.approx(T, abs=1e-9)
    assert res.cost == pytest.approx(0.0, abs=1e-12)


def test_step_adjustment_brings_a_pushed_dcm_back_to_its_path():
    T, p, u_nom, b_nom, xi = _nominal_case()
    pushed = xi + np.array([0.015, -0.01])
    res = adjust_step(
        pushed,
        p,
        0.1,
        OMEGA,
        u_nom,
        T,
        b_nom,
        duration_bounds=(0.25, 0.4),
        weights=AdjustmentWeights(step=1.0, timing=2e-3, offset=1e4),
    )
    # Closed-form check: roll the LIPM from the pushed state to the chosen T with the ZMP on p.
    c0 = p + 0.02 * np.array([1.0, -1.0])
    v0 = OMEGA * (pushed - c0)
    c, v = lipm_state(res.duration - 0.1, c0, v0, 1 / OMEGA, zmp=p)
    np.testing.assert_allclose(dcm(c, v, OMEGA) - res.position, res.offset, atol=1e-12)
    np.testing.assert_allclose(res.offset, b_nom, atol=2e-4)  # back on the nominal path
    unadjusted = dcm(c, v, OMEGA) - u_nom
    assert np.linalg.norm(unadjusted - b_nom) > 0.05
    assert res.position[0] > u_nom[0] and res.position[1] < u_nom[1]  # it steps with the push


@pytest.mark.parametrize("weights", [AdjustmentWeights(), AdjustmentWeights(step_lateral=5.0)])
def test_step_adjustment_matches_a_general_qp_solver_with_bounds_active(weights):
    T, p, u_nom, b_nom, xi = _nominal_case()
    pushed = xi + np.array([0.03, -0.02])
    box = ((-0.04, -0.16), (0.10, -0.06))  # the right foot: lateral bounds negative
    bounds = (0.25, 0.40)
    lateral = weights.step if weights.step_lateral is None else weights.step_lateral
    res = adjust_step(
        pushed,
        p,
        0.1,
        OMEGA,
        u_nom,
        T,
        b_nom,
        step_box=box,
        duration_bounds=bounds,
        weights=weights,
    )
    q = (pushed - p) * math.exp(-OMEGA * 0.1)

    def cost(z):
        u, tau = z[:2], z[2]
        b = q * tau - u  # relative to p
        e = u - (u_nom - p)
        return (
            weights.step * e[0] ** 2
            + lateral * e[1] ** 2
            + weights.timing * (tau - math.exp(OMEGA * T)) ** 2
            + weights.offset * np.sum((b - b_nom) ** 2)
        )

    ref = minimize(
        cost,
        x0=np.array([0.05, -0.08, math.exp(OMEGA * T)]),
        method="L-BFGS-B",
        bounds=[
            (box[0][0], box[1][0]),
            (box[0][1], box[1][1]),
            tuple(math.exp(OMEGA * d) for d in bounds),
        ],
        options=dict(ftol=1e-15, gtol=1e-12, maxiter=10000),
    )
    assert res.cost == pytest.approx(ref.fun, rel=1e-5, abs=1e-10)
    np.testing.assert_allclose(res.position - p, ref.x[:2], atol=1e-5)
    assert res.clipped


def _walk(ctrl, ticks, command=None):
    if command is not None:
        ctrl.command(*command)
    for _ in range(ticks):
        ctrl.step(ctrl.reference_state())


def _controller(**kw):
    robot = get_robot("op3")
    ctrl = WalkingController(robot, 0.004, WalkingParams(step_width=0.08, **kw))
    w = 0.08
    ctrl.step(
        MeasuredState(
            np.zeros(2), np.zeros(2), np.array([[0, w / 2, 0], [0, -w / 2, 0]]), np.zeros(2)
        )
    )
    return ctrl


def test_a_constant_command_gives_the_steady_step_spacing():
    ctrl = _controller()
    _walk(ctrl, 2500, (0.2, 0.0, 0.0))
    steps = ctrl.footsteps[-8:]
    x = np.array([f.pose[0] for f in steps])
    T = np.array([f.duration for f in steps])
    spacing = np.diff(x) / T[1:]  # per step: the distance over its duration is the speed
    np.testing.assert_allclose(spacing.mean(), 0.2, rtol=0.03)
    widths = np.abs(np.diff([f.pose[1] for f in steps]))
    np.testing.assert_allclose(widths, 0.08, atol=0.01)
    assert ctrl.ik_failures == 0


def test_turning_in_place_turns_at_the_commanded_rate():
    ctrl = _controller()
    _walk(ctrl, 1000, (0.0, 0.0, 0.6))
    feet0 = ctrl.feet[:, 2].mean()
    _walk(ctrl, 1000)
    rate = (ctrl.feet[:, 2].mean() - feet0) / 4.0
    assert rate == pytest.approx(0.6, rel=0.15)
    mid = ctrl.feet[:, :2].mean(axis=0)
    assert np.linalg.norm(mid) < 0.08  # in place (the feet sway about the middle)


def test_the_command_respects_the_acceleration_limits():
    ctrl = _controller(max_accel=(0.5, 0.2, 2.0))
    ctrl.command(0.3, -0.1, 1.0)
    history = []
    for _ in range(400):
        ctrl.step(ctrl.reference_state())
        history.append(ctrl.cmd.copy())
    rates = np.abs(np.diff(np.array(history), axis=0)) / 0.004
    assert np.all(rates <= np.array([0.5, 0.2, 2.0]) + 1e-9)
    np.testing.assert_allclose(history[-1], [0.3, -0.1, 1.0])
    # 0.3 m/s at 0.5 m/s^2 takes 0.6 s = 150 ticks, not fewer
    first = next(i for i, c in enumerate(history) if abs(c[0] - 0.3) < 1e-12)
    assert first == pytest.approx(149, abs=1)


def test_stop_command_stops_standing():
    ctrl = _controller()
    _walk(ctrl, 600, (0.15, 0.0, 0.0))
    _walk(ctrl, 800, (0.0, 0.0, 0.0))
    assert ctrl.mode == "standing"
    left, right = ctrl.feet
    assert abs(left[0] - right[0]) < 0.02  # side by side
    assert np.linalg.norm(ctrl.vel) < 0.02


def test_the_landing_bias_learns_a_constant_miss_and_aims_against_it():
    """A swing foot that always lands 1 cm further out than aimed: the learnt bias converges to
    the miss, and the aim moves in by it, so that the feet land where the steps were planned."""
    miss = 0.01
    ctrl = _controller(landing_learning=0.5, max_landing_bias=0.03)
    ctrl.command(0.1, 0.0, 0.0)
    landed = []
    for _ in range(2000):
        state = ctrl.reference_state()
        if ctrl.mode == "walking" and ctrl.t + ctrl.dt >= ctrl.T - 1e-9:
            i = 0 if ctrl.swing_side > 0 else 1  # the foot about to land: out by `miss`
            state.feet[i, 1] += ctrl.swing_side * miss
            landed.append((ctrl.swing_side, ctrl.u.copy(), state.feet[i, :2].copy()))
        ctrl.step(state)
    for side in (1, -1):
        np.testing.assert_allclose(ctrl.landing_bias[side], [0.0, side * miss], atol=1e-3)
    side, planned, where = landed[-1]
    assert abs(where[1] - planned[1]) < 2e-3  # the aim moved in: it lands as planned


def test_the_cop_correction_moves_the_ankles_toward_the_reference_zmp():
    """A measured CoP behind and to the right of the reference ZMP: the stance ankles pitch toes
    down (moves the CoP forward) and roll to move it left, growing at cop_gain per metre."""
    ctrl = _controller(cop_gain=10.0, cop_leak=1e9)
    state = ctrl.reference_state()
    state.cop = ctrl.zmp + np.array([-0.02, -0.01])
    for _ in range(25):
        ctrl.step(state)
        state = ctrl.reference_state()
        state.cop = ctrl.zmp + np.array([-0.02, -0.01])
    assert ctrl.mode == "standing"  # both ankles stance, both feet heading 0
    np.testing.assert_allclose(ctrl.cop_correction, [[0.2 * 0.1, -0.1 * 0.1]] * 2, rtol=1e-6)
    state.cop = None  # no sensor: the correction holds
    before = ctrl.cop_correction.copy()
    ctrl.step(state)
    np.testing.assert_allclose(ctrl.cop_correction, before)


def test_bad_commands_are_refused():
    ctrl = _controller()
    with pytest.raises(ParameterError, match="vx"):
        ctrl.command(float("nan"))
    ctrl.command(5.0, 0.0, -9.0)  # clipped to the limits
    assert ctrl.target[0] == pytest.approx(0.5) and ctrl.target[2] == pytest.approx(-1.5)
