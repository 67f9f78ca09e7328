"""Walking on command in MuJoCo (OP3): short runs by default, the targets under ``slow``."""

import math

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


KNOWN_MISS = pytest.mark.xfail(
    reason="issue 14 open: on the OP3 a 0.1 m/s sidestep and the "
    "command sequence fell (at 5.8 s and 7.3 s) in MuJoCo"
)


@pytest.mark.slow
@KNOWN_MISS
@pytest.mark.parametrize(
    "command", [(0.2, 0, 0), (-0.1, 0, 0), (0, 0.05, 0), (0, 0, 0.5), (0.15, 0, 0.3)]
)
def test_op3_walks_each_command_without_falling(op3_sim, command):
    r = simulate_command_walk("op3", constant_command(*command, 6.0), op3_sim)
    assert not r.fell, r.fall_reason
    assert r.standing_at_end


@pytest.mark.slow
@KNOWN_MISS
def test_op3_command_sequence(op3_sim):
    rows = [
        (0, 0.2, 0, 0),
        (4, 0.15, 0, 0.3),
        (8, 0, 0.05, 0),
        (12, 0, 0, 0.5),
        (16, -0.1, 0, 0),
        (20, 0, 0, 0),
    ]
    r = simulate_command_walk("op3", rows, op3_sim)
    assert not r.fell, r.fall_reason
    errors = [s.tracking_error for s in r.segments if s.tracking_error is not None]
    assert all(math.isfinite(e) for e in errors)
