"""The walking-on-command study (bipedlab.sim.command_study): classification, resume, refusal."""

import json
import math

import numpy as np
import pytest

from bipedlab.errors import ParameterError
from bipedlab.sim import command_study as cs


class _Report:
    """The parts of a CommandWalkReport that classify reads."""

    def __init__(self, fell, standing, saturated, rate, margin, ik=0):
        n = 200
        t = np.arange(n) * 0.004
        self.trace = {
            "time": t,
            "saturated": np.asarray(saturated, dtype=bool),
            "rate_limited": np.asarray(rate, dtype=bool),
            "margin": np.asarray(margin, dtype=float),
        }
        self.fell, self.standing_at_end, self.ik_failures = fell, standing, ik
        self.fall_time = float(t[-1]) if fell else None

        class _Seg:
            end = float(t[-1])

        self.segments = (_Seg(),)


def test_a_fall_is_given_the_limit_hit_most_often_before_it():
    n = 200
    margin = np.full(n, np.nan)
    margin[::2] = 0.001  # half of the ticks in single support at the edge: share 1 of those
    r = _Report(True, False, np.arange(n) % 4 == 0, np.zeros(n), margin)
    limit, rate, sat, edge = cs.classify(r)
    assert (
        limit == "ZMP margin"
        and edge == pytest.approx(1.0)
        and sat == pytest.approx(0.25, abs=0.01)
    )
    r = _Report(True, False, np.ones(n), np.zeros(n), np.full(n, 0.02))
    assert cs.classify(r)[0] == "servo torque"
    r = _Report(True, False, np.zeros(n), np.ones(n), np.full(n, 0.02))
    assert cs.classify(r)[0] == "servo speed"
    r = _Report(True, False, np.ones(n), np.ones(n), np.full(n, 0.0), ik=3)
    assert cs.classify(r)[0] == "leg length"
    r = _Report(False, True, np.ones(n), np.zeros(n), np.full(n, 0.02))
    assert cs.classify(r)[0] == ""  # sustained: no limit, its shares kept


def _fake_trial(robot, axis, command, duration, model=None):
    ok = command < 0.35
    return cs.CommandTrial(
        axis,
        command,
        ok,
        0.9 * command,
        0.1,
        None if ok else 2.0,
        "" if ok else "ZMP margin",
        0.0,
        0.1,
        0.2,
        0,
        10,
        3,
    )


def test_study_resumes_stops_a_failing_ladder_and_refuses_other_settings(tmp_path, monkeypatch):
    calls = []

    def trial(*a, **k):
        calls.append(a[2])
        return _fake_trial(*a, **k)

    monkeypatch.setattr(cs, "run_trial", trial)
    ladder = {"forward": (0.1, 0.3, 0.4, 0.5, 0.6)}
    study = cs.command_limits("op3", tmp_path, axes=("forward",), ladders=ladder, duration=5.0)
    assert calls == [0.1, 0.3, 0.4, 0.5]  # two failures in a row end the ladder
    assert study.fastest("forward").command == 0.3
    s = study.summary()["axes"]["forward"]
    assert s["fastest_sustained"] == pytest.approx(0.27) and s["limit"] == "ZMP margin"
    assert s["first_failure_command"] == 0.4
    assert (tmp_path / "command_study_op3.png").stat().st_size > 10_000
    calls.clear()
    again = cs.command_limits("op3", tmp_path, axes=("forward",), ladders=ladder, duration=5.0)
    assert calls == [] and len(again.trials) == 4
    with pytest.raises(ParameterError, match="same settings"):
        cs.command_limits("op3", tmp_path, axes=("forward",), ladders=ladder, duration=6.0)
    other = tmp_path / "x"
    other.mkdir()
    (other / "command_study_op3.json").write_text(json.dumps({"a": 1}))
    with pytest.raises(ParameterError, match="another program"):
        cs.command_limits("op3", other, axes=("forward",), ladders=ladder, duration=5.0)
    rec = json.loads((tmp_path / "command_study_op3.json").read_text())
    assert all(math.isfinite(t["achieved"]) for t in rec["trials"])


def test_an_axis_that_falls_short_of_its_command_levels_off_by_its_largest_share(tmp_path):
    def trial(command, achieved, shares, sustained=True):
        return cs.CommandTrial(
            "forward",
            command,
            sustained,
            achieved,
            abs(achieved - command) / command,
            None,
            "",
            *shares,
            0,
            30,
            20,
        )

    paths = (tmp_path / "a.json", tmp_path / "a.png")
    tracked = cs.CommandStudy("op3", 10.0, (trial(0.2, 0.19, (0.3, 0.2, 0.1)),), *paths)
    assert tracked.levels_off("forward") is None  # 95 % of the command: it tracks
    short = cs.CommandStudy(
        "op3",
        10.0,
        (trial(0.2, 0.19, (0.3, 0.2, 0.1)), trial(0.3, 0.24, (0.58, 0.58, 0.63))),
        *paths,
    )
    assert short.levels_off("forward") == ("ZMP margin", 0.63)  # 80 %: short, the edge most
    assert short.summary()["axes"]["forward"]["levels_off"] == ["ZMP margin", 0.63]
    assert short.levels_off("turning") is None  # no trial
