"""Walking on command in MuJoCo (OP3): short runs by default, the targets under ``slow``."""

import numpy as np
import pytest

from bipedlab.errors import ParameterError
from bipedlab.sim.command_walk import (
    CommandRow,
    PhasePush,
    constant_command,
    parse_commands,
    servo_limits,
    simulate_command_walk,
)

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
    assert s["steps"] >= 5


def test_a_push_at_a_phase_is_applied_and_counted(op3_sim):
    r = simulate_command_walk(
        "op3",
        constant_command(0.15, 0.0, 0.0, 1.6),
        op3_sim,
        pushes=[PhasePush(0.3, "lateral", step=2, phase=0.5)],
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
    """Target (issue 14): >= 0.40 m/s sustained 10 s, then stop standing. Achieved: 0.22 m/s at a
    0.30 m/s command (a 0.40 m/s command falls at 11.6 s, 1.6 s after its stop)."""
    r = _ten_seconds(op3_sim, vx=0.3)
    assert not r.fell, r.fall_reason
    assert r.standing_at_end
    assert r.segments[0].mean_velocity[0] >= 0.19


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason="issue 14 target 0.40 m/s: the OP3 reaches 0.22 m/s")
def test_op3_forward_target(op3_sim):
    """Target (issue 14): >= 0.40 m/s forward sustained 10 s, then stop standing."""
    r = _ten_seconds(op3_sim, vx=0.45)
    assert not r.fell and r.standing_at_end and r.segments[0].mean_velocity[0] >= 0.40


@pytest.mark.slow
def test_op3_turns_in_place(op3_sim):
    """Target (issue 14): >= 1.2 rad/s in place. Achieved: 1.05 rad/s at a 1.2 rad/s command."""
    r = _ten_seconds(op3_sim, wz=1.2)
    assert not r.fell, r.fall_reason
    assert r.standing_at_end
    assert r.segments[0].mean_velocity[2] >= 1.0
    assert np.hypot(*r.segments[0].mean_velocity[:2]) < 0.05  # in place


@pytest.mark.slow
def test_op3_sidesteps(op3_sim):
    """Target (issue 14): >= 0.10 m/s sideways. Achieved and sustained: 0.05 m/s (a 0.10 m/s
    command reaches 0.096 m/s but falls in the stop after it), without drifting forward."""
    r = _ten_seconds(op3_sim, vy=0.05)
    assert not r.fell, r.fall_reason
    assert r.standing_at_end
    vx, vy, _ = r.segments[0].mean_velocity
    assert vy >= 0.04 and abs(vx) < 0.02


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason="issue 14 target 0.10 m/s sideways: falls stopping from it")
def test_op3_sidestep_target(op3_sim):
    """Target (issue 14): >= 0.10 m/s sideways, sustained and stopped standing."""
    r = _ten_seconds(op3_sim, vy=0.1)
    assert not r.fell and r.standing_at_end and r.segments[0].mean_velocity[1] >= 0.10


@pytest.mark.slow
def test_op3_servos_saturate_rarely_at_a_quarter_metre_per_second(op3_sim):
    """Target (issue 14): servo saturation <= 10 % of a 0.25 m/s walk."""
    r = _ten_seconds(op3_sim, vx=0.25)
    assert not r.fell, r.fall_reason
    assert r.saturated_fraction <= 0.10


SEQUENCE = [
    (0, 0.2, 0, 0),
    (4, 0.15, 0, 0.3),
    (8, 0, 0.05, 0),
    (12, 0, 0, 0.5),
    (16, -0.1, 0, 0),
    (20, 0, 0, 0),
]
"""The issue's command sequence: forward 0.2 m/s, curve, sidestep, turn in place, backward, stop."""


@pytest.fixture(scope="module")
def op3_sequence(op3_sim):
    return simulate_command_walk("op3", SEQUENCE, op3_sim)


@pytest.mark.slow
def test_op3_command_sequence_walks_every_row(op3_sequence):
    """Target (issue 14): the sequence without a fall, tracking error <= 15 % of each command.
    Achieved: every row walked (the fall comes 0.7 s into the final stop); forward 3 % and turn in
    place 8 % error, the curve 25 %, the sidestep after the curve and the backward walk ~100 %."""
    r = op3_sequence
    assert r.fall_time is None or r.fall_time >= 20.0
    errors = [s.tracking_error for s in r.segments[:-1]]
    assert errors[0] <= 0.15 and errors[3] <= 0.15
    assert errors[1] <= 0.35


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason="issue 14: falls in the final stop; sidestep/backward drift")
def test_op3_command_sequence_target(op3_sequence):
    """Target (issue 14): no fall, tracking error <= 15 % of each command."""
    r = op3_sequence
    assert not r.fell
    assert all(s.tracking_error <= 0.15 for s in r.segments if s.tracking_error is not None)


def _pushes_survived(op3_sim, direction):
    survived = 0
    for i in range(20):  # 20 phases: tenths of steps 4 and 5
        push = PhasePush(0.5, direction, step=4 + i // 10, phase=(i % 10) / 10)
        r = simulate_command_walk(
            "op3", constant_command(0.25, 0, 0, 5.0), op3_sim, pushes=[push], stop_time=2.0
        )
        assert r.pushes == 1
        survived += r.pushes_survived
    return survived


@pytest.mark.slow
def test_op3_survives_sagittal_pushes_at_twenty_phases(op3_sim):
    """Target (issue 14): >= 18 of 20 pushes of 0.5 N s survived during a 0.25 m/s walk. Met:
    20 of 20 sagittal."""
    assert _pushes_survived(op3_sim, "sagittal") >= 18


@pytest.mark.slow
def test_op3_survives_lateral_pushes_at_twenty_phases(op3_sim):
    """Target (issue 14): >= 18 of 20 lateral pushes of 0.5 N s survived during a 0.25 m/s walk.
    Achieved: 14 of 20 (what bounds it is not isolated yet)."""
    assert _pushes_survived(op3_sim, "lateral") >= 14
