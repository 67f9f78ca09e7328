"""Robot profiles: the rules by hand, a file's round trip, its errors, shipped and named profiles."""

import math
from dataclasses import replace

import numpy as np
import pytest

from bipedlab.errors import ParameterError
from bipedlab.lipm.balance import REFERENCE_LEG
from bipedlab.lipm.profile import (
    PROFILES_DIR,
    REFERENCE_SPEEDS,
    derive_profile,
    feasible_gait,
    load_profile,
    named_profiles,
    plans,
    robot_profile,
    servo_lag,
)
from bipedlab.lipm.robots import get_robot


def test_the_rules_by_hand():
    robot = get_robot("af10")
    p = derive_profile(robot)
    g, w = p.gait, p.walking
    assert p.source == "derived" and p.robot == "af10"
    assert g == feasible_gait(robot, robot.gait) and plans(robot, g)
    assert w.step_time == pytest.approx(g.single_support + g.double_support)
    assert w.double_support == pytest.approx(g.double_support / w.step_time, abs=1e-6)
    scale = robot.leg_length / REFERENCE_LEG
    assert w.max_speed[:3] == pytest.approx([round(v * scale, 3) for v in REFERENCE_SPEEDS[:3]])
    (back, _), (front, _) = w.step_box
    assert front == pytest.approx(min(robot.limits.max_length, robot.gait.step_length))
    assert back == pytest.approx(-min(robot.limits.max_backward, 0.5 * robot.gait.step_length))


def test_servo_lag_is_the_median_first_order_lag():
    robot = get_robot("t1")
    lags = [(s.kv + s.damping) / s.kp for s in robot.servos]
    assert servo_lag(robot) == pytest.approx(float(np.median(lags)))
    assert derive_profile(robot).walking.servo_lag == pytest.approx(servo_lag(robot), abs=1e-6)


def test_a_written_profile_reads_back_the_same(tmp_path):
    for name in ("af10", "op3", "t1"):
        profile = robot_profile(name)
        path = tmp_path / f"{name}.toml"
        profile.to_toml(path)
        back = load_profile(path, name, derive_profile(name))
        assert replace(back, source=profile.source) == profile
        # a bipedlab profile is rewritten in place; a file it did not write is not
        profile.to_toml(path)
    foreign = tmp_path / "notes.toml"
    foreign.write_text("my notes\n")
    with pytest.raises(ParameterError, match="profile|path|bipedlab"):
        robot_profile("af10").to_toml(foreign)
    assert foreign.read_text() == "my notes\n"


@pytest.mark.parametrize(
    ("text", "needle"),
    [
        ("[feedback]\ncom_dcm = 0.1\n", r"\[feedback\].*tables"),
        ("[walking]\nstep_tme = 0.4\n", "walking.step_tme"),
        ("[walking]\nstep_time = 'fast'\n", "walking.step_time"),
        ("[servos]\nspeed_share = 2.0\n", "servos.speed_share"),
        ("[walking.balance]\nhip_tilt = -1.0\n", "hip_tilt"),
        ("[walking]\nstep_time = 0.4\n[gait]\nstep_length = 9.0\n", r"\[gait\]"),
        ('robot = "t1"\n[walking]\nstep_time = 0.4\n', "a profile of 'af10'"),
        ("[walking\n", "TOML"),
    ],
)
def test_a_bad_profile_is_one_error_naming_the_file_and_key(tmp_path, text, needle):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(ParameterError, match=needle) as err:
        robot_profile("af10", path)
    assert err.value.name == "profile" and "\n" not in str(err.value)


def test_the_shipped_and_the_named_profiles():
    # the OP3's own file is read over the rules; a named one over that
    op3 = robot_profile("op3")
    assert op3.source.endswith("op3.toml") and op3.walking.step_width == 0.08
    assert {"op3-forward", "op3-turn", "op3-side"} <= set(named_profiles())
    fast = robot_profile("op3", "op3-forward")
    assert fast.source.endswith("op3.toml;op3-forward")
    assert fast.walking.step_time == pytest.approx(0.384) and fast.walking.step_width == 0.0836
    assert (PROFILES_DIR / "op3-forward.toml").is_file()
    with pytest.raises(ParameterError, match="op3-forward") as err:
        robot_profile("op3", "op3-fastest")
    assert "op3-turn" in str(err.value)
    # a named profile is a robot's: another robot refuses it
    with pytest.raises(ParameterError, match="a profile of 't1'"):
        robot_profile("t1", "op3-forward")
    assert math.isfinite(fast.walking.dcm_anchor)
