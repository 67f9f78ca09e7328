"""Period-1 gaits of the torso walker against paper 000 (section 2.1 and 3)."""

import json
from pathlib import Path

import numpy as np
import pytest

from bipedlab.errors import GaitNotFoundError, ParameterError
from bipedlab.passive import paper000
from bipedlab.passive.analysis import PeriodicOrbit, find_gait, newton_fixed_point
from bipedlab.passive.dynamics import step_map
from bipedlab.passive.models import TorsoWalker

REF = Path(__file__).resolve().parents[3] / "shared" / "reference" / "torso_paper.json"


@pytest.fixture(scope="module")
def model():
    return TorsoWalker()


@pytest.fixture(scope="module")
def long_gait(model):
    return find_gait(model, 0.05, gait="long")


@pytest.fixture(scope="module")
def short_gait(model):
    return find_gait(model, 0.05, gait="short")


def test_paper000_holds_the_values_of_the_shared_reference():
    if not REF.exists():
        pytest.skip(f"{REF} not present")
    ref = json.loads(REF.read_text())["typical_gait"]
    assert ref["state_after_impact"] == list(paper000.STATE)
    assert [complex(*e) for e in ref["eigenvalues"]] == list(paper000.EIGENVALUES)
    assert ref["period_s"] == paper000.PERIOD and ref["step_length_m"] == paper000.STEP_LENGTH
    assert ref["slope"] == paper000.SLOPE


def test_printed_texts_keep_their_digits():
    assert paper000.EIGENVALUES_TEXT[0][0] == "68.89246" and paper000.decimals("68.89246") == 5
    assert paper000.as_printed(68.8924523, paper000.EIGENVALUES_TEXT[0][0]) == "68.89245"
    assert paper000.decimals(paper000.GAIN_TEXT[2]) == 5 and paper000.GAIN_TEXT[2] == "35.86010"
    assert paper000.EIGENVALUES[1] == complex(-0.05672, 0.64713) and paper000.STATE[5] == -0.6045


def test_long_gait_matches_the_printed_state_period_and_step_length(long_gait):
    assert isinstance(long_gait, PeriodicOrbit) and long_gait.k == 1 and long_gait.family == "long"
    for ours, text in zip(long_gait.state, paper000.STATE_TEXT):  # to every printed digit
        assert paper000.as_printed(ours, text) == text
    assert paper000.as_printed(long_gait.period, paper000.PERIOD_TEXT) == paper000.PERIOD_TEXT
    assert (
        paper000.as_printed(long_gait.step_length, paper000.STEP_LENGTH_TEXT)
        == paper000.STEP_LENGTH_TEXT
    )
    assert long_gait.residual < 1e-10


def test_long_gait_eigenvalues_match_the_paper(long_gait):
    ours = long_gait.eigenvalues
    paper = paper000.EIGENVALUES
    assert abs(ours[0] - paper[0]) / abs(paper[0]) < 1e-4  # the 68.89 one, relative
    for p in paper[1:]:
        assert np.min(np.abs(ours[1:] - p)) < 1e-4
    assert not long_gait.stable


def test_short_gait_is_found_without_a_guess_unstable_and_shorter(long_gait, short_gait):
    assert short_gait.period < long_gait.period - 0.1
    assert not short_gait.stable
    assert short_gait.residual < 1e-10
    assert abs(short_gait.step_length - long_gait.step_length) / long_gait.step_length < 0.1
    assert long_gait.step_length > short_gait.step_length


def test_long_gait_retracts_its_swing_leg_and_the_short_one_barely(long_gait, short_gait):
    assert long_gait.retraction.present and long_gait.retraction.angle > 0.1
    assert not short_gait.retraction.present and short_gait.retraction.angle < 0.02


def test_cost_of_transport_equals_the_energy_balance(long_gait, short_gait):
    """Passive and periodic: the impact loss equals the potential energy released, m g d sin(gamma)."""
    for g in (long_gait, short_gait):
        assert g.cost_of_transport == pytest.approx(np.sin(0.05), rel=1e-8)
        assert g.speed == pytest.approx(g.step_length / g.period)


def test_one_eigenvalue_is_zero_because_the_map_lands_on_the_section(long_gait):
    assert np.min(np.abs(long_gait.eigenvalues)) < 1e-7
    # rows of A satisfy c^T A = 0 for the section normal c = (1, 1, 0, 0, 0, 0)
    assert np.max(np.abs(long_gait.jacobian[0] + long_gait.jacobian[1])) < 1e-7


def test_the_gait_jacobian_agrees_with_central_differences_of_the_step_map(model, long_gait):
    """The exact A = dS/dx (variational equations) against an independent computation."""
    h, x = 1e-6, long_gait.state
    fd = np.array(
        [
            (step_map(model, x + h * e, 0.05).x - step_map(model, x - h * e, 0.05).x) / (2 * h)
            for e in np.eye(6)
        ]
    ).T
    assert np.max(np.abs(fd - long_gait.jacobian)) / np.max(np.abs(fd)) < 1e-6


def test_non_convergence_raises_a_typed_error_with_its_residual_history(model):
    with pytest.raises(GaitNotFoundError) as err:
        newton_fixed_point(model, [-0.3, 0.4, 0.5, 0.2, 2.0, 2.0], 0.05, max_iter=3)
    assert isinstance(err.value.residuals, list)


def test_bad_family_name(model):
    with pytest.raises(ParameterError, match="gait"):
        find_gait(model, 0.05, gait="medium")
