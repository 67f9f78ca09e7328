"""ZMP preview control (Kajita et al. 2003): gains, tracking, and the second pattern generator."""

import math

import control
import numpy as np
import pytest

from bipedlab.errors import ParameterError
from bipedlab.lipm.footsteps import arc_plan, support_phases
from bipedlab.lipm.pattern import WalkPattern, plan_walk
from bipedlab.lipm.pendulum import time_constant
from bipedlab.lipm.preview import (
    GENERATORS,
    START_LEAD,
    CartTable,
    design_preview_controller,
    plan_walk_preview,
    plan_with,
    zmp_reference,
)
from bipedlab.lipm.robots import get_robot


@pytest.fixture(scope="module")
def controller():
    return design_preview_controller(0.235, 0.01)


def test_riccati_solution_satisfies_the_dare(controller):
    a, b, q = controller.augmented_system()
    p, r = controller.riccati, controller.input_weight
    gain = np.linalg.solve(r + b.T @ p @ b, b.T @ p @ a)
    residual = a.T @ p @ a - p - a.T @ p @ b @ gain + q
    assert np.max(np.abs(residual)) / np.max(np.abs(p)) < 1e-9
    assert np.all(np.linalg.eigvalsh(0.5 * (p + p.T)) > -1e-12)  # P is positive semi-definite


def test_feedback_gains_match_an_independent_lqr(controller):
    a, b, q = controller.augmented_system()
    k, _, poles = control.dlqr(a, b, q, np.array([[controller.input_weight]]))
    np.testing.assert_allclose(k[0, 0], controller.integral_gain, rtol=1e-6)
    np.testing.assert_allclose(k[0, 1:], controller.state_gain, rtol=1e-6)
    assert np.all(np.abs(poles) < 1.0)  # the servo is stable


def test_preview_gains_match_the_closed_form_series(controller):
    """G_d[j] = (R + B'PB)^-1 B' (A_c')^(j-1) (-A_c' P I): the same series, computed by powers."""
    a, b, _ = controller.augmented_system()
    p, r = controller.riccati, controller.input_weight
    gain = np.concatenate([[controller.integral_gain], controller.state_gain])
    closed = a - b @ gain[None, :]
    scale = r + (b.T @ p @ b).item()
    x = -closed.T @ p[:, [0]]
    for j in (1, 2, 5, 40):
        want = (b.T @ np.linalg.matrix_power(closed.T, j - 1) @ x).item() / scale
        assert controller.preview_gains[j] == pytest.approx(want, rel=1e-9, abs=1e-12)
    assert controller.preview_gains[0] == pytest.approx(-controller.integral_gain)
    assert abs(controller.preview_gains[-1]) < 1e-3 * abs(controller.preview_gains[0])


def test_cart_table_matrices():
    cart = CartTable(0.3, 0.005)
    x = np.array([[0.1], [0.2], [0.5]])
    np.testing.assert_allclose((cart.C @ x).item(), 0.1 - 0.3 / 9.81 * 0.5)
    np.testing.assert_allclose(
        cart.A @ x + cart.B * 2.0,  # constant jerk of 2 m/s^3
        [
            [0.1 + 0.2 * 0.005 + 0.25 * 0.005**2 + 2 * 0.005**3 / 6],
            [0.2 + 0.5 * 0.005 + 0.005**2],
            [0.5 + 0.01],
        ],
    )


def test_com_tracks_a_zmp_staircase_with_integral_action(controller):
    dt = controller.cart.dt
    t = np.arange(0, 6, dt)
    ramp = lambda t0: np.clip((t - t0) / 0.1, 0, 1)  # noqa: E731
    ref = np.column_stack(
        [0.05 * ramp(1.0) + 0.05 * ramp(2.0), 0.04 * ramp(1.0) - 0.04 * ramp(3.0)]
    )
    state = controller.track(ref)
    zmp = controller.cart.zmp(state)
    assert np.max(np.abs(zmp - ref)) < 0.005  # within a few mm, including the ramps' corners
    np.testing.assert_allclose(state[-1, 0], ref[-1], atol=1e-6)  # no steady error
    np.testing.assert_allclose(state[-1, 1:], 0, atol=1e-6)


def test_bad_design_parameters_are_named():
    with pytest.raises(ParameterError, match="com_height"):
        design_preview_controller(0.0, 0.01)
    with pytest.raises(ParameterError, match="dt"):
        design_preview_controller(0.3, -1)


@pytest.fixture(scope="module")
def op3_walk():
    # A gait with 0.1 s double supports: the ZMP ramps are what the servo must follow.
    return plan_walk_preview("op3", double_support=0.1, distance=1.5)


def test_preview_walk_follows_its_zmp_reference_within_millimetres(op3_walk):
    robot = get_robot("op3")
    gait = robot.gait.with_(double_support=0.1)
    phases = support_phases(arc_plan(robot, gait, 1.5, 0.0), gait)
    lead = START_LEAD * time_constant(gait.com_height)
    ref, _ = zmp_reference(phases, np.maximum(op3_walk.time - lead, 0.0))
    err = np.linalg.norm(op3_walk.zmp - ref, axis=1)
    walking = op3_walk.time > lead + gait.start_shift  # after leaving rest
    assert np.sqrt(np.mean(err[walking] ** 2)) < 0.002
    assert np.max(err[walking]) < 0.008
    assert np.max(err) < 0.02  # leaving rest, the pendulum must first be pushed the other way
    # The stored ZMP is the cart-table ZMP of the stored CoM.
    acc = np.gradient(op3_walk.com_velocity[:, :2], op3_walk.time, axis=0)
    cart = op3_walk.com[:, :2] - op3_walk.com_height / 9.81 * acc
    assert np.median(np.linalg.norm(cart - op3_walk.zmp, axis=1)) < 1e-3


def test_preview_walk_is_a_walk_pattern_from_rest_to_rest(op3_walk):
    lipm = plan_walk("op3", double_support=0.1, distance=1.5)
    assert isinstance(op3_walk, WalkPattern)
    assert op3_walk.joint_names == lipm.joint_names and op3_walk.robot == "op3"
    assert op3_walk.distance == pytest.approx(lipm.distance, abs=1e-9)  # the same footsteps
    np.testing.assert_allclose(op3_walk.com_velocity[0], 0, atol=1e-12)
    assert np.linalg.norm(op3_walk.com_velocity[-1]) < 0.01
    mid = 0.5 * (op3_walk.left_foot[-1, :2] + op3_walk.right_foot[-1, :2])
    np.testing.assert_allclose(op3_walk.com[-1, :2], mid, atol=0.003)
    assert set(np.unique(op3_walk.support)) == {-1, 0, 1}
    assert np.all(np.isfinite(op3_walk.joint_angles))


def test_preview_keeps_the_lipm_generators_keywords():
    turn = plan_walk_preview("op3", distance=1.0, turn=math.radians(45), rate=50)
    assert turn.rate == pytest.approx(50)
    assert turn.pelvis_yaw[-1] == pytest.approx(math.radians(45), abs=1e-6)
    goal = plan_walk_preview("af10", goal=(0.5, 0.2, 0.0))
    mid = 0.5 * (goal.left_foot[-1, :2] + goal.right_foot[-1, :2])
    np.testing.assert_allclose(mid, [0.5, 0.2], atol=1e-6)
    with pytest.raises(ParameterError, match="step_width"):
        plan_walk_preview("op3", step_width=0.01)


def test_generators_are_selectable_by_name():
    assert set(GENERATORS) == {"lipm", "preview"}
    a = plan_with("lipm", "af10", distance=0.6)
    b = plan_with("Preview", "af10", distance=0.6)
    assert a.distance == pytest.approx(b.distance)
    with pytest.raises(ParameterError, match="generator"):
        plan_with("spline", "af10")
