"""The hybrid step map: events, scuffing, falls, dense output."""

import numpy as np
import pytest

from bipedlab.errors import ParameterError
from bipedlab.passive.dynamics.hybrid import Fall, StepResult, simulate, step_map
from bipedlab.passive.models import TorsoWalker

PAPER_STATE = np.array([-0.19697, 0.29697, -0.03792, 1.06195, 0.35413, -0.60450])


@pytest.fixture(scope="module")
def model():
    return TorsoWalker()


def test_step_lands_on_the_section_with_the_paper_period_and_length(model):
    r = step_map(model, PAPER_STATE, 0.05, backend="scipy")
    assert isinstance(r, StepResult)
    assert r.x[0] + r.x[1] == pytest.approx(0.1, abs=1e-12)
    assert round(r.time, 3) == 0.718
    assert round(r.step_length, 3) == 0.489
    # step length is the chord between the feet: 2 l sin((th1 - th2) / 2) at heel strike
    assert r.step_length == pytest.approx(2 * np.sin((r.x_minus[0] - r.x_minus[1]) / 2), rel=1e-12)


def test_mid_stance_crossing_is_scuffing_not_heel_strike(model):
    r = step_map(model, PAPER_STATE, 0.05, dense=True, backend="scipy")
    tr = r.trajectory
    h = tr.x[:, 0] + tr.x[:, 1] - 0.1
    names = [n for n, _ in tr.events]
    assert names == ["mid_stance", "heel_strike"]
    t_mid = tr.events[0][1]
    # h crosses zero downward before mid-stance (the scuffing crossing), which must not end the step
    before = tr.t < t_mid
    assert np.any(h[before][1:] < 0)
    assert r.x_minus[0] > r.x_minus[1]


def test_a_walker_far_from_a_gait_falls_and_says_why(model):
    x = np.array([-0.2, 0.3, 0.0, 0.2, 0.0, 0.0])  # too slow to vault over the stance foot
    r = step_map(model, x, 0.05, backend="scipy")
    assert isinstance(r, Fall)
    assert r.reason in ("hip_on_ground", "torso_past_horizontal", "no_heel_strike")
    assert 0 < r.time <= 5.0
    x = np.array([-0.2, 0.3, 0.3, 1.0, 0.0, 3.0])  # torso thrown forward
    r = step_map(model, x, 0.05, backend="scipy")
    assert r.fell and r.reason == "torso_past_horizontal"
    assert abs(np.cos(r.x[2])) < 1e-9


def test_unstable_gait_falls_from_a_small_perturbation(model):
    walk = simulate(model, PAPER_STATE + np.array([0, 0, 0, 1e-3, 0, 0]), 0.05, 40, backend="scipy")
    assert walk.fell
    assert walk.steps_walked < 40
    assert walk.states.shape == (walk.steps_walked + 1, 6)


def test_bad_input_is_rejected_with_the_parameter_named(model):
    with pytest.raises(ParameterError, match="slope"):
        step_map(model, PAPER_STATE, -0.1)
    with pytest.raises(ParameterError, match="state"):
        step_map(model, PAPER_STATE[:5], 0.05)
    with pytest.raises(ParameterError, match="state"):
        step_map(model, [np.nan] * 6, 0.05)
    with pytest.raises(ParameterError, match="backend"):
        step_map(model, PAPER_STATE, 0.05, backend="euler")
    with pytest.raises(ParameterError, match="steps"):
        simulate(model, PAPER_STATE, 0.05, -1)
