"""The speed studies (bipedlab.sim.study): one resumable runner, planned and commanded trials, what
limits a walk, the figures."""

import json
import math

import numpy as np
import pytest
from PIL import Image

import bipedlab.sim.study as st
from bipedlab.errors import ParameterError
from bipedlab.lipm.profile import derive_profile
from bipedlab.lipm.robots import get_robot
from bipedlab.sim.metrics import limit_shares

# ---------------------------------------------------------------------------------------------
# The runner


def test_the_runner_resumes_its_own_file_and_refuses_any_other(tmp_path):
    path = tmp_path / "s.json"
    key = lambda r: r["k"]  # noqa: E731
    store = st.StudyFile(path, "fmt v1", {"a": 1}, key)
    store.record({"k": 1, "v": 2.0})
    again = st.StudyFile(path, "fmt v1", {"a": 1}, key)
    assert again.get(1) == {"k": 1, "v": 2.0} and again.get(2) is None
    before = path.read_text()
    with pytest.raises(ParameterError, match="same settings"):
        st.StudyFile(path, "fmt v1", {"a": 2}, key)
    with pytest.raises(ParameterError, match="not overwritten"):
        st.StudyFile(path, "another format", {"a": 1}, key)
    assert path.read_text() == before  # refused, never replaced
    foreign = tmp_path / "f.json"
    foreign.write_text("not json at all")
    with pytest.raises(ParameterError, match="did not write"):
        st.StudyFile(foreign, "fmt v1", {"a": 1}, key)
    assert foreign.read_text() == "not json at all"
    assert not list(tmp_path.glob(".*tmp*"))  # written atomically: no temporary left


def test_the_limit_is_the_largest_share_and_leg_length_wins():
    assert st.limit_of({"servo speed": 0.1, "servo torque": 0.5, "ZMP margin": 0.2}) == (
        "servo torque"
    )
    assert st.limit_of({"servo speed": 0.0, "servo torque": 0.0, "ZMP margin": 0.0}) == "ZMP margin"
    assert st.limit_of({"servo speed": 0.9, "servo torque": 0.0, "ZMP margin": 0.0}, True) == (
        "leg length"
    )


def test_limit_shares_count_ticks_by_hand():
    n = 8

    class Trace:
        rate_limited = np.array([1, 0, 0, 0, 1, 0, 0, 0], bool)
        saturated = np.array([1, 1, 1, 0, 0, 0, 0, 0], bool)

    margin = np.array([np.nan, 0.001, 0.02, np.nan, 0.0, 0.01, np.nan, 0.004])
    shares = limit_shares(Trace, np.arange(n), margin)
    assert shares == {"servo speed": 0.25, "servo torque": 3 / 8, "ZMP margin": 3 / 5}


# ---------------------------------------------------------------------------------------------
# Planned trials


def test_tiny_planned_study_writes_results_and_a_figure_and_resumes(
    af10_sim, tmp_path, monkeypatch
):
    calls = []
    real = st.run_planned_trial

    def counted(*args, **kwargs):
        calls.append(args[2:5])
        return real(*args, **kwargs)

    monkeypatch.setattr(st, "run_planned_trial", counted)
    progress = []
    kw = dict(
        generators=("lipm",),
        model=af10_sim,
        step_lengths=[0.1, 0.5],
        single_supports=[0.34],
        distance=0.5,
    )
    study = st.speed_limits(
        "af10", tmp_path, progress=lambda done, total, label: progress.append((done, total)), **kw
    )
    assert len(calls) == 2 and progress[-1] == (2, 2)
    walked, impossible = study.trials
    assert walked.outcome == "walked" and walked.limit == "" and walked.speed > 0
    assert 0 < walked.leg_extension < 1 and walked.cop_margin > 0
    assert impossible.outcome == "unplannable" and impossible.limit == "leg length"
    assert impossible.note
    assert study.fastest("lipm") == walked
    assert study.limit_counts("lipm") == "leg length 1"
    data = json.loads(study.results_path.read_text())
    assert data["settings"]["robot"] == "af10" and len(data["trials"]) == 2
    with Image.open(study.figure_path) as im:
        assert im.size[0] > 400
    again = st.speed_limits("af10", tmp_path, **kw)  # every trial is in the file
    assert len(calls) == 2 and [t.key for t in again.trials] == [t.key for t in study.trials]
    assert again.trials[0] == walked and again.trials[1].note == impossible.note
    assert again.summary()["fastest"]["lipm"]["step_length"] == 0.1


def test_an_interrupted_study_keeps_finished_trials(af10_sim, tmp_path, monkeypatch):
    real = st.run_planned_trial
    done = []

    def interrupt_second(*args, **kwargs):
        if done:
            raise KeyboardInterrupt
        done.append(1)
        return real(*args, **kwargs)

    monkeypatch.setattr(st, "run_planned_trial", interrupt_second)
    with pytest.raises(KeyboardInterrupt):
        st.speed_limits(
            "af10",
            tmp_path,
            generators=("lipm",),
            model=af10_sim,
            step_lengths=[0.1, 0.12],
            single_supports=[0.34],
            distance=0.5,
        )
    saved = json.loads((tmp_path / "speed_study_af10.json").read_text())
    assert len(saved["trials"]) == 1


def test_a_foreign_results_file_is_refused_not_overwritten(af10_sim, tmp_path):
    path = tmp_path / "speed_study_af10.json"
    path.write_text('{"mine": true}')
    with pytest.raises(ParameterError, match="not overwritten"):
        st.speed_limits("af10", tmp_path, generators=("lipm",), model=af10_sim)
    assert path.read_text() == '{"mine": true}'


def test_bad_generator_is_refused(tmp_path):
    with pytest.raises(ParameterError, match="generator"):
        st.speed_limits("af10", tmp_path, generators=("spline",))


def test_the_default_grid_brackets_the_gait():
    gait = derive_profile("af10").gait
    lengths, supports = st.default_grid(gait)
    assert lengths[0] == pytest.approx(0.5 * gait.step_length, abs=0.003)
    assert lengths[-1] == pytest.approx(1.5 * gait.step_length, abs=0.003)
    assert supports[0] < gait.single_support < supports[-1] and len(supports) == 6


def test_trial_key_rounds_floats():
    t = st.SpeedTrial("lipm", 0.1 + 1e-12, 0.3, 0.0, "walked", "", 1, 1, 1, None, 1, 0, 0.01, 0.9)
    assert t.key == ("lipm", 0.1, 0.3)


def test_leg_extension_of_the_demo_is_below_one():
    from bipedlab.lipm.pattern import plan_walk

    assert 0.5 < st.leg_extension(plan_walk("af10", distance=0.6), get_robot("af10")) < 1.0


# ---------------------------------------------------------------------------------------------
# Commanded trials


def _fake_trial(robot, axis, command, duration, model=None, profile=None):
    ok = command < 0.35
    return st.CommandTrial(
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


def test_commanded_study_resumes_stops_a_failing_ladder_and_refuses_other_settings(
    af10_sim, tmp_path, monkeypatch
):
    calls = []

    def trial(*a, **k):
        calls.append(a[2])
        return _fake_trial(*a, **k)

    monkeypatch.setattr(st, "run_commanded_trial", trial)
    ladder = {"forward": (0.1, 0.3, 0.4, 0.5, 0.6)}
    kw = dict(axes=("forward",), ladders=ladder, model=af10_sim)
    study = st.command_limits("af10", tmp_path, duration=5.0, **kw)
    assert calls == [0.1, 0.3, 0.4, 0.5]  # two failures in a row end the ladder
    assert study.fastest("forward").command == 0.3
    s = study.summary()["axes"]["forward"]
    assert s["fastest_sustained"] == pytest.approx(0.27) and s["limit"] == "ZMP margin"
    assert s["first_failure_command"] == 0.4
    assert (tmp_path / "command_study_af10.png").stat().st_size > 10_000
    calls.clear()
    again = st.command_limits("af10", tmp_path, duration=5.0, **kw)
    assert calls == [] and len(again.trials) == 4
    with pytest.raises(ParameterError, match="same settings"):
        st.command_limits("af10", tmp_path, duration=6.0, **kw)
    rec = json.loads((tmp_path / "command_study_af10.json").read_text())
    assert all(math.isfinite(t["achieved"]) for t in rec["trials"])


def test_default_ladders_climb_to_the_profile_command_limits():
    profile = derive_profile("af10")
    ladders = st.default_ladders(profile)
    fwd, _, side, turn = profile.walking.max_speed
    assert ladders["forward"][-1] == pytest.approx(fwd, abs=1e-3)
    assert ladders["sideways"][-1] == pytest.approx(side, abs=1e-3)
    assert ladders["turning"][-1] == pytest.approx(turn, abs=1e-3)
    assert all(np.all(np.diff(v) > 0) for v in ladders.values())


def test_an_axis_that_falls_short_of_its_command_levels_off_by_its_largest_share(tmp_path):
    def trial(command, achieved, shares, sustained=True):
        return st.CommandTrial(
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
    tracked = st.CommandStudy("op3", 10.0, (trial(0.2, 0.19, (0.3, 0.2, 0.1)),), *paths)
    assert tracked.levels_off("forward") is None  # 95 % of the command: it tracks
    short = st.CommandStudy(
        "op3",
        10.0,
        (trial(0.2, 0.19, (0.3, 0.2, 0.1)), trial(0.3, 0.24, (0.58, 0.58, 0.63))),
        *paths,
    )
    assert short.levels_off("forward") == ("ZMP margin", 0.63)  # 80 %: short, the edge most
    assert short.summary()["axes"]["forward"]["levels_off"] == ["ZMP margin", 0.63]
    assert short.levels_off("turning") is None  # no trial
