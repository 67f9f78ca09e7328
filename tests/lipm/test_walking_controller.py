"""DCM math, step adjustment and the velocity-commanded walking controller (no physics)."""

import math

import numpy as np
import pytest

from bipedlab.errors import ParameterError
from bipedlab.lipm.dcm import dcm, dcm_after, natural_frequency, nominal_offset
from bipedlab.lipm.pendulum import lipm_state
from bipedlab.lipm.robots import get_robot
from bipedlab.lipm.walking_controller import (
    SOLE_CLEARANCE,
    MeasuredState,
    ServoLimits,
    WalkingController,
    WalkingParams,
)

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
    feet0 = np.array(ctrl.feet)[:, 2].mean()
    _walk(ctrl, 1000)
    rate = (np.array(ctrl.feet)[:, 2].mean() - feet0) / 4.0
    assert rate == pytest.approx(0.6, rel=0.15)
    mid = np.array(ctrl.feet)[:, :2].mean(axis=0)
    assert np.linalg.norm(mid) < 0.08  # in place (the feet sway about the middle)


def _sole_outline(robot, pose, side, n=60):
    """Points on a sole's boundary seen from above (ankle pose (x, y, yaw), the sole's centre
    offset and size from the robot)."""
    x, y, yaw = pose
    cx, cy = robot.sole_center
    hl, hw = robot.foot_length / 2, robot.foot_width / 2
    t = np.linspace(-1.0, 1.0, n)
    local = np.concatenate(
        [
            np.c_[hl * t, np.full(n, hw)],
            np.c_[hl * t, np.full(n, -hw)],
            np.c_[np.full(n, hl), hw * t],
            np.c_[np.full(n, -hl), hw * t],
        ]
    ) + [cx, side * cy]
    c, s = math.cos(yaw), math.sin(yaw)
    return local @ np.array([[c, s], [-s, c]]) + [x, y]


def test_a_fast_turn_never_lands_a_sole_on_the_other():
    ctrl = _controller(max_turn=1.2)
    _walk(ctrl, 1000, (0.0, 0.0, 1.5))
    robot = ctrl.robot
    steps = ctrl.footsteps
    assert len(steps) >= 8
    turned = 0
    for before, after in zip(steps[:-1], steps[1:]):
        stance = _sole_outline(robot, before.pose, before.side)
        landing = _sole_outline(robot, after.pose, after.side)
        gap = np.sqrt(((stance[:, None] - landing[None]) ** 2).sum(-1)).min()
        # the soles do not overlap (no point of one inside the other) and keep their clearance
        inside = np.abs(
            (landing - before.pose[:2])
            @ np.array(
                [
                    [math.cos(before.pose[2]), -math.sin(before.pose[2])],
                    [math.sin(before.pose[2]), math.cos(before.pose[2])],
                ]
            )
            - [robot.sole_center[0], before.side * robot.sole_center[1]]
        )
        assert not np.any(
            (inside[:, 0] < robot.foot_length / 2) & (inside[:, 1] < robot.foot_width / 2)
        )
        assert gap >= 0.9 * SOLE_CLEARANCE * robot.foot_width
        turned += abs(after.pose[2] - before.pose[2]) > 0.3
    assert turned >= 3  # the steps did turn


def test_the_command_respects_the_acceleration_limits():
    ctrl = _controller(max_accel=(0.5, 0.2, 2.0))
    ctrl.command(0.3, -0.1, 1.0)
    history = []
    for _ in range(400):
        ctrl.step(ctrl.reference_state())
        history.append(list(ctrl.cmd))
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
        single = ctrl.mode == "walking" and ctrl.phase == "single"
        if single and ctrl.t + ctrl.dt >= ctrl.T - 1e-9:
            i = 0 if ctrl.swing_side > 0 else 1  # the foot about to land: out by `miss`
            state.feet[i, 1] += ctrl.swing_side * miss
            landed.append((ctrl.swing_side, list(ctrl.u), state.feet[i, :2].copy()))
        ctrl.step(state)
    for side in (1, -1):
        np.testing.assert_allclose(ctrl.landing_bias[side], [0.0, side * miss], atol=1.5e-3)
    side, planned, where = landed[-1]
    assert abs(where[1] - planned[1]) < 2e-3  # the aim moved in: it lands as planned


def test_the_cop_correction_moves_the_ankles_toward_the_reference_zmp():
    """A measured CoP behind and to the right of the reference ZMP: the stance ankles pitch toes
    down (moves the CoP forward) and roll to move it left, growing at cop_gain per metre."""
    ctrl = _controller(cop_gain=10.0, cop_leak=1e9)
    state = ctrl.reference_state()
    state.cop = np.array(ctrl.zmp) + np.array([-0.02, -0.01])
    for _ in range(25):
        ctrl.step(state)
        state = ctrl.reference_state()
        state.cop = np.array(ctrl.zmp) + np.array([-0.02, -0.01])
    assert ctrl.mode == "standing"  # both ankles stance, both feet heading 0
    # (the measured CoP trails the reference by a tick: the reference ZMP moves a little)
    np.testing.assert_allclose(ctrl.cop_correction, [[0.2 * 0.1, -0.1 * 0.1]] * 2, rtol=1e-3)
    state.cop = None  # no sensor: the correction holds
    before = [list(c) for c in ctrl.cop_correction]
    ctrl.step(state)
    np.testing.assert_allclose(ctrl.cop_correction, before)


def test_bad_commands_are_refused():
    ctrl = _controller()
    with pytest.raises(ParameterError, match="vx"):
        ctrl.command(float("nan"))
    ctrl.command(5.0, 0.0, -9.0)  # clipped to the limits
    assert ctrl.target[0] == pytest.approx(0.5) and ctrl.target[2] == pytest.approx(-1.5)


def test_the_reference_dcm_obeys_its_dynamics_along_the_plan():
    """The DCM planned backward over the ZMP plan satisfies xi' = omega (xi - r) on every tick
    (finite differences), r being the planned ZMP, through single and double supports."""
    ctrl = _controller()
    ctrl.command(0.15, 0.0, 0.2)
    xi, r, phase = [], [], []
    for _ in range(600):
        ctrl.step(ctrl.reference_state())
        x, z = ctrl._reference_dcm()
        xi.append(x)
        r.append(z)
        phase.append((ctrl.mode, getattr(ctrl, "phase", ""), len(ctrl.footsteps)))
    xi, r = np.array(xi), np.array(r)
    dt, om = ctrl.dt, ctrl.omega
    checked = 0
    for k in range(300, 598):  # walking; skip ticks where the plan changes (a landing, a phase)
        if phase[k - 1] != phase[k] or phase[k] != phase[k + 1]:
            continue
        rate = (xi[k + 1] - xi[k - 1]) / (2 * dt)
        np.testing.assert_allclose(rate, om * (xi[k] - r[k]), atol=0.01)
        checked += 1
    assert checked > 200


def test_the_desired_zmp_stays_in_the_support_when_pushed():
    """A DCM error far beyond what the sole can absorb: the desired ZMP is clipped into the stance
    sole (less the margin) and the landing point moves with the error instead."""
    ctrl = _controller()
    _walk(ctrl, 200, (0.1, 0.0, 0.0))
    while not (ctrl.mode == "walking" and ctrl.phase == "single" and ctrl.t > 0.05):
        ctrl.step(ctrl.reference_state())
    side = -ctrl.swing_side
    nominal_y = ctrl.u_nominal[1]
    state = ctrl.reference_state()
    state.com_velocity = np.array(state.com_velocity) + np.array([0.0, side * 0.3])  # a push
    ctrl.step(state)
    foot = ctrl.feet[0 if side > 0 else 1]
    zx, zy = ctrl._zmp_point(foot, side)
    hx, hy = ctrl._reach
    assert abs(ctrl.zmp[0] - zx) <= hx + 1e-9 and abs(ctrl.zmp[1] - zy) <= hy + 1e-9
    assert abs(ctrl.zmp[1] - zy) == pytest.approx(hy, abs=1e-9)  # at the edge, toward the push
    moved = ctrl.u[1] - nominal_y
    assert moved * side > 0.005  # the step moves toward the push


def test_a_contact_near_the_landing_point_ends_the_swing_and_a_scuff_does_not():
    ctrl = _controller()
    ctrl.command(0.1, 0.0, 0.0)
    while not (ctrl.mode == "walking" and ctrl.phase == "single"):
        ctrl.step(ctrl.reference_state())
    i = 0 if ctrl.swing_side > 0 else 1
    steps = len(ctrl.footsteps)
    while ctrl.t < 0.75 * ctrl.T:  # past the earliest touchdown, the foot near its target
        state = ctrl.reference_state()
        state.contact = (False, False)
        ctrl.step(state)
    state = ctrl.reference_state()
    far = state.feet.copy()
    far[i, 0] -= 0.1  # the toe scuffs 10 cm short of the landing point: not a landing
    ctrl.step(
        MeasuredState(state.com, state.com_velocity, far, state.feet_yaw, contact=(True, True))
    )
    assert len(ctrl.footsteps) == steps
    state = ctrl.reference_state()
    state.feet[i, :2] = ctrl.u[:2]
    state.contact = (True, True)
    ctrl.step(state)
    assert len(ctrl.footsteps) == steps + 1 and ctrl.phase == "double"
    assert ctrl.footsteps[-1].landed[:2] == pytest.approx(tuple(ctrl.u[:2]), abs=1e-9)


def test_steps_stay_within_what_the_servos_can_swing():
    """Slow hip servos: the planned step is at most leg sin(speed T_ss / SWING_PEAK / 2) whatever
    the command, and the walk levels off there."""
    from bipedlab.lipm.walking_controller import SWING_PEAK

    robot = get_robot("op3")
    speed = 2.0  # rad/s
    servo = ServoLimits(np.full(12, speed), np.full(12, 5.0), np.full(12, 21.0))
    ctrl = WalkingController(robot, 0.004, WalkingParams(step_width=0.08), servo)
    ctrl.step(ctrl_state(0.08))
    _walk(ctrl, 1500, (0.5, 0.0, 0.0))
    reach = robot.leg_length * math.sin(speed * ctrl.T_ss / SWING_PEAK / 2)
    x = np.array([f.pose[0] for f in ctrl.footsteps[2:]])
    assert np.all(np.abs(np.diff(x)) <= reach + 1e-9)
    assert np.abs(np.diff(x)).max() == pytest.approx(reach, rel=0.02)


def ctrl_state(w):
    return MeasuredState(
        np.zeros(2), np.zeros(2), np.array([[0, w / 2, 0], [0, -w / 2, 0]]), np.zeros(2)
    )


def test_a_footstep_plan_is_walked_step_by_step_and_ends_standing():
    from bipedlab.lipm.footsteps import arc_plan

    robot = get_robot("op3")
    ctrl = _controller()
    plan = arc_plan(robot, robot.gait.with_(step_width=0.08), 0.5, math.radians(60))
    steps = [
        (int(s), float(p[0]), float(p[1]), float(y))
        for s, p, y in zip(plan.side[2:], plan.position[2:], plan.yaw[2:])
    ]
    ctrl.follow(steps)
    _walk(ctrl, 3000)
    assert ctrl.mode == "standing"
    assert [f.side for f in ctrl.footsteps] == [s for s, *_ in steps]
    # a robot that follows exactly (the reference state fed back) lands where the plan says; each
    # heading is the last landing's turned by the plan's turn (a swing that lands a tick short of
    # its turn carries that on, pulled back toward the plan: micro-radians here)
    landed = np.array([f.pose for f in ctrl.footsteps])
    planned = np.array([p for _, *p in steps])
    np.testing.assert_allclose(landed[:, :2], planned[:, :2], atol=1e-9)
    np.testing.assert_allclose(landed[:, 2], planned[:, 2], atol=2e-5)
    with pytest.raises(ParameterError, match="alternating"):
        ctrl.follow([(1, 0.0, 0.0, 0.0), (1, 0.1, 0.0, 0.0)])
    with pytest.raises(ParameterError, match="steps"):
        ctrl.follow([])


def test_the_swing_soles_motion_is_the_derivative_of_its_path():
    """foot_motion's velocity and acceleration against central differences of the swing sole's
    reference position, through a whole swing (the quintic in x, y, yaw and the lift in z)."""
    ctrl = _controller()
    ctrl.command(0.15, 0.0, 0.3)
    path, motion = [], []
    for _ in range(900):
        ctrl.step(ctrl.reference_state())
        m = ctrl.foot_motion()
        left, right = ctrl.foot_references()
        path.append(left if ctrl.swing_side == 1 else right)
        motion.append((ctrl.swing_side, m))
    dt = 0.004
    checked = 0
    for k in range(2, len(path) - 2):
        sides = {motion[j][0] for j in range(k - 2, k + 3)}
        if (
            motion[k][1] is None
            or len(sides) != 1
            or any(motion[j][1] is None for j in (k - 2, k - 1, k + 1, k + 2))
        ):
            continue
        p = np.array(path[k - 1 : k + 2])[:, [0, 1, 2, 3]]
        v_fd = (p[2] - p[0]) / (2 * dt)
        a_fd = (p[2] - 2 * p[1] + p[0]) / dt**2
        v, a = (np.array(x) for x in motion[k][1])
        np.testing.assert_allclose(v, v_fd, atol=2e-3)  # m/s, rad/s (peaks ~0.5)
        np.testing.assert_allclose(a, a_fd, atol=0.05)  # m/s^2, rad/s^2 (peaks ~5)
        checked += 1
    assert checked > 200
