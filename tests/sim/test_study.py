"""The speed study: outcomes with causes, atomic resumable results, the figure."""

import json

import numpy as np
import pytest
from PIL import Image

import bipedlab.sim.study as study_module
from bipedlab.errors import ParameterError
from bipedlab.lipm.robots import get_robot
from bipedlab.sim.study import SpeedTrial, cop_margin, leg_extension, speed_limits


def test_tiny_study_writes_results_and_a_figure_and_resumes(af10_sim, tmp_path, monkeypatch):
    calls = []
    real = study_module.run_trial

    def counted(*args, **kwargs):
        calls.append(args[2:5])
        return real(*args, **kwargs)

    monkeypatch.setattr(study_module, "run_trial", counted)
    progress = []
    study = speed_limits(
        "af10",
        tmp_path,
        generators=("lipm",),
        model=af10_sim,
        step_lengths=[0.1, 0.5],
        single_supports=[0.34],
        distance=0.5,
        progress=lambda done, total, label: progress.append((done, total)),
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
    assert data["robot"] == "af10" and len(data["trials"]) == 2
    assert not list(tmp_path.glob("*.tmp*"))  # written atomically: no temporary left
    with Image.open(study.figure_path) as im:
        assert im.size[0] > 400
    # A rerun finds every trial in the file and simulates nothing.
    again = speed_limits(
        "af10",
        tmp_path,
        generators=("lipm",),
        model=af10_sim,
        step_lengths=[0.1, 0.5],
        single_supports=[0.34],
        distance=0.5,
    )
    assert len(calls) == 2 and [t.key for t in again.trials] == [t.key for t in study.trials]
    assert again.trials[0] == walked and again.trials[1].note == impossible.note
    summary = again.summary()
    assert summary["fastest"]["lipm"]["step_length"] == 0.1 and len(summary["trials"]) == 2


def test_interrupted_study_keeps_finished_trials(af10_sim, tmp_path, monkeypatch):
    real = study_module.run_trial
    done = []

    def interrupt_second(*args, **kwargs):
        if done:
            raise KeyboardInterrupt
        done.append(1)
        return real(*args, **kwargs)

    monkeypatch.setattr(study_module, "run_trial", interrupt_second)
    with pytest.raises(KeyboardInterrupt):
        speed_limits(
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


def test_bad_generator_is_refused(tmp_path):
    with pytest.raises(ParameterError, match="generator"):
        speed_limits("af10", tmp_path, generators=("spline",))


def test_margins_of_a_trace():
    robot = get_robot("af10")

    class Trace:
        time = np.arange(3.0)
        support = np.array([1, 1, 0])
        foot_force = np.array([[30.0, 0.0], [30.0, 0.1], [15.0, 15.0]])
        cop = np.array([[0.0, 0.025 + 0.01], [0.07 + 0.02, 0.025], [0.0, 0.0]])
        feet = np.array([[[0, 0.025, 0.035], [0, -0.025, 0.035]]] * 3)
        feet_yaw = np.zeros((3, 2))

    m = cop_margin(Trace, robot)
    assert m[0] == pytest.approx(
        min(robot.foot_length / 2, robot.foot_width / 2 - abs(0.01 - robot.sole_center[1]))
    )
    assert m[1] == pytest.approx(robot.foot_length / 2 - 0.09)  # 3 cm beyond the toe: negative
    assert np.isnan(m[2])


def test_trial_key_rounds_floats():
    t = SpeedTrial("lipm", 0.1 + 1e-12, 0.3, 0.0, "walked", "", 1, 1, 1, None, 1, 0, 0.01, 0.9)
    assert t.key == ("lipm", 0.1, 0.3)


def test_leg_extension_of_the_demo_is_below_one():
    from bipedlab.lipm.pattern import plan_walk

    assert 0.5 < leg_extension(plan_walk("af10", distance=0.6), get_robot("af10")) < 1.0
