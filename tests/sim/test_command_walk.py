"""Walking on command in MuJoCo (OP3): short runs by default, the targets under ``slow``."""

from dataclasses import replace

import numpy as np
import pytest

from bipedlab.errors import ParameterError
from bipedlab.lipm.profile import robot_profile
from bipedlab.lipm.robots import get_robot
from bipedlab.sim.command_walk import (
    COMMAND_SEQUENCE,
    CommandedWalk,
    CommandRow,
    check_commands,
    constant_command,
    parse_commands,
    servo_limits,
    simulate_command_walk,
)
from bipedlab.sim.push import TorsoPush

KEYS = (
    "final_pose",
    "mean_speed",
    "turn_rate",
    "segments",
    "steps_adjusted",
    "min_cop_margin",
    "saturated_fraction",
    "pushes_survived",
)


def test_command_files_are_checked(tmp_path):
    good = tmp_path / "c.csv"
    good.write_text("t,vx,vy,wz\n0,0.2,0,0\n# a comment\n2.5,0,0,0.5\n")
    assert parse_commands(good) == [CommandRow(0, 0.2, 0, 0), CommandRow(2.5, 0, 0, 0.5)]
    bad = tmp_path / "b.csv"
    bad.write_text("0,0.2,0,0\n1,0.1,0\n")
    with pytest.raises(ParameterError, match="commands"):
        parse_commands(bad)
    bad.write_text("1,0.2,0,0\n0.5,0.1,0,0\n")
    with pytest.raises(ParameterError, match="increasing"):
        parse_commands(bad)
    with pytest.raises(ParameterError, match="duration"):
        constant_command(0.1, 0, 0, -1)


def test_servo_limits_come_from_the_model(op3_sim):
    lim = servo_limits(op3_sim)
    np.testing.assert_allclose(lim.torque, 5.0)
    np.testing.assert_allclose(lim.speed, 5.0 / 1.084)  # forcerange / joint damping
    np.testing.assert_allclose(lim.kp, 21.1)


@pytest.fixture(scope="module")
def op3_forward(op3_sim):
    return simulate_command_walk(
        "op3", constant_command(0.2, 0.0, 0.0, 2.0), op3_sim, stop_time=1.5
    )


def test_op3_walks_forward_on_command_and_reports_the_metrics(op3_forward):
    r = op3_forward
    assert not r.fell, r.fall_reason
    s = r.summary()
    for key in KEYS:
        assert key in s
    x, y, yaw = s["final_pose"]
    assert x > 0.15 and abs(y) < 0.1 and abs(yaw) < 15
    assert 0.02 < s["mean_speed"] < 0.3  # over the commanded 2 s, the start included
    seg = s["segments"][0]
    assert seg["command"] == [0.2, 0.0, 0.0]
    assert seg["mean_velocity"][0] > 0.05
    assert r.ik_failures == 0
    assert 0.0 <= s["saturated_fraction"] <= 1.0
    # a tick whose target the torque clip cut counts as saturated
    assert s["saturated_fraction"] >= s["torque_clipped_fraction"]
    assert s["steps"] >= 5


def test_a_push_at_a_phase_is_applied_and_counted(op3_sim):
    r = simulate_command_walk(
        "op3",
        constant_command(0.15, 0.0, 0.0, 1.6),
        op3_sim,
        pushes=[TorsoPush.at_phase(0.3, step=2, phase=0.5)],
        stop_time=1.0,
    )
    assert r.pushes == 1
    assert r.pushes_survived == (0 if r.fell else 1)


# The issue-14 targets under ``slow``: each test asserts what the controller achieves now (a real
# bound that a regression fails) and names the target in its docstring; a target it misses outright
# is a strict xfail (it fails as soon as the target is met, so that the bound gets raised).


def _ten_seconds(op3_sim, vx=0.0, vy=0.0, wz=0.0):
    return simulate_command_walk("op3", constant_command(vx, vy, wz, 10.0), op3_sim)


@pytest.mark.slow
def test_op3_forward_sustained_ten_seconds_then_stops_standing(op3_sim):
    """Target (issue 14): >= 0.40 m/s sustained 10 s, then stop standing. Achieved: 0.21 m/s at a
    0.30 m/s command, 94 % of the fastest its servos swing a leg: the controller plans no step
    longer than the hip servo's speed (torque limit over joint damping, 4.6 rad/s) swings it in a
    quintic's single support (``leg sin(v T_ss / 3.75)``, 7.9 cm in 0.30 s: 0.226 m/s at its
    0.35 s step); the controller before it walked 0.24 m/s by asking more, its servos saturated
    58 % of the time (see the strict xfail below)."""
    r = _ten_seconds(op3_sim, vx=0.3)
    assert not r.fell, r.fall_reason
    assert r.standing_at_end
    ctrl = CommandedWalk(
        op3_sim, get_robot("op3"), check_commands(constant_command(0.3, 0, 0, 1.0)),
        robot_profile("op3"),
    ).ctrl  # fmt: skip
    fastest = ctrl.servo_reach[0] / ctrl.step_time
    assert r.segments[0].mean_velocity[0] >= 0.9 * fastest


@pytest.mark.slow
@pytest.mark.xfail(
    strict=True, reason="issues 14, 22 target 0.40 m/s: the OP3 levels off at its servos' 0.21 m/s"
)
def test_op3_forward_target(op3_sim):
    """Target (issue 14): >= 0.40 m/s forward sustained 10 s, then stop standing."""
    r = _ten_seconds(op3_sim, vx=0.45)
    assert not r.fell and r.standing_at_end and r.segments[0].mean_velocity[0] >= 0.40


@pytest.mark.slow
def test_op3_turns_in_place(op3_sim):
    """Target (issue 14): >= 1.2 rad/s in place. Met: 1.27 rad/s at a 1.5 rad/s command."""
    r = _ten_seconds(op3_sim, wz=1.5)
    assert not r.fell, r.fall_reason
    assert r.standing_at_end
    assert r.segments[0].mean_velocity[2] >= 1.2
    assert np.hypot(*r.segments[0].mean_velocity[:2]) < 0.05  # in place


@pytest.mark.slow
def test_op3_sidesteps(op3_sim):
    """Target (issue 14): >= 0.10 m/s sideways. Met: 0.106 m/s at a 0.11 m/s command, sustained
    10 s and stopped standing, without drifting forward."""
    r = _ten_seconds(op3_sim, vy=0.11)
    assert not r.fell, r.fall_reason
    assert r.standing_at_end
    vx, vy, _ = r.segments[0].mean_velocity
    assert vy >= 0.10 and abs(vx) < 0.02


@pytest.mark.slow
def test_op3_turn_profile_turns_in_place_at_two_radians_a_second(op3_sim):
    """Target (issue 22): >= 2.0 rad/s in place. Met with the shipped searched profile
    (``--profile op3-turn``, its limit raised to 2.6 rad/s): 2.02 rad/s at a 2.6 command,
    saturated 21 % of the time, stopped standing; op3.toml turns 1.27 rad/s."""
    r = simulate_command_walk(
        "op3", constant_command(0, 0, 2.6, 10.0), op3_sim, robot_profile("op3", "op3-turn")
    )
    assert not r.fell and r.standing_at_end, r.fall_reason
    assert r.segments[0].mean_velocity[2] >= 2.0
    assert np.hypot(*r.segments[0].mean_velocity[:2]) < 0.05  # in place


@pytest.mark.slow
def test_op3_side_profile_sidesteps_at_fifteen_centimetres_a_second(op3_sim):
    """Target (issue 22): >= 0.15 m/s sideways. Met with the shipped searched profile
    (``--profile op3-side``): 0.150 m/s at a 0.15 command (its limit), 10 % saturated, stopped
    standing; op3.toml sidesteps 0.124 m/s."""
    r = simulate_command_walk(
        "op3", constant_command(0, 0.15, 0, 10.0), op3_sim, robot_profile("op3", "op3-side")
    )
    assert not r.fell and r.standing_at_end, r.fall_reason
    vx, vy, _ = r.segments[0].mean_velocity
    assert vy >= 0.149 and abs(vx) < 0.02
    assert r.saturated_fraction <= 0.15


@pytest.mark.slow
@pytest.mark.xfail(
    strict=True, reason="issue 14 target <= 10 %: the OP3's servos saturate 43 % of a 0.25 walk"
)
def test_op3_servos_saturate_rarely_at_a_quarter_metre_per_second(op3_sim):
    """Target (issue 14): servo saturation <= 10 % of a 0.25 m/s walk (a servo at its torque
    limit, or asked for more than the torque clip lets through)."""
    r = _ten_seconds(op3_sim, vx=0.25)
    assert not r.fell, r.fall_reason
    assert r.saturated_fraction <= 0.10


@pytest.mark.slow
def test_op3_saturation_is_the_price_of_the_servos_speed(op3_sim):
    """What bounds the saturation target: planning the joints at 60 % of the servos' speed keeps
    them off their limits (measured 0 %) but the walk then reaches only 0.13 m/s of a 0.25
    command; at the full speed it reaches 0.21 m/s with the servos saturated 43 % of the time."""
    base = robot_profile("op3")
    share = replace(base, servos=replace(base.servos, speed_share=0.6))
    slow = simulate_command_walk("op3", constant_command(0.25, 0, 0, 10.0), op3_sim, share)
    full = _ten_seconds(op3_sim, vx=0.25)
    assert not slow.fell and not full.fell
    assert slow.saturated_fraction <= 0.10 < 0.3 <= full.saturated_fraction
    assert slow.segments[0].mean_velocity[0] < 0.16 < 0.20 <= full.segments[0].mean_velocity[0]


@pytest.fixture(scope="module")
def op3_sequence(op3_sim):
    return simulate_command_walk("op3", COMMAND_SEQUENCE, op3_sim)


@pytest.mark.slow
def test_op3_command_sequence(op3_sequence):
    """Target (issue 14): the sequence without a fall, tracking error <= 15 % of each command.
    Met: no fall, stops standing; errors 2 / 9 / 11 / 4 / 7 % (forward, curve, sidestep, turn in
    place, backward)."""
    r = op3_sequence
    assert not r.fell, r.fall_reason
    assert r.standing_at_end
    errors = [s.tracking_error for s in r.segments if s.tracking_error is not None]
    assert len(errors) == 5
    assert max(errors) <= 0.15, errors


def _pushes_survived(op3_sim, direction):
    survived = 0
    for i in range(20):  # 20 phases: tenths of steps 4 and 5
        push = TorsoPush.at_phase(0.5, 4 + i // 10, (i % 10) / 10, direction)
        r = simulate_command_walk(
            "op3", constant_command(0.25, 0, 0, 5.0), op3_sim, pushes=[push], stop_time=2.0
        )
        assert r.pushes == 1
        survived += r.pushes_survived
    return survived


@pytest.mark.slow
def test_op3_survives_sagittal_pushes_at_twenty_phases(op3_sim):
    """Target (issue 14): >= 18 of 20 pushes of 0.5 N s survived during a 0.25 m/s walk. Met:
    20 of 20."""
    assert _pushes_survived(op3_sim, "forward") >= 18


@pytest.mark.slow
def test_op3_survives_lateral_pushes_at_twenty_phases(op3_sim):
    """Target (issue 14): >= 18 of 20 lateral pushes of 0.5 N s survived during a 0.25 m/s walk.
    Met: 20 of 20 (14 before the landing bias, the CoP feedback and the lateral step weight)."""
    assert _pushes_survived(op3_sim, "lateral") >= 18
