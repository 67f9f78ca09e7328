"""Period-1 gaits of the torso walker against paper 000 (section 2.1 and 3)."""

import json
from pathlib import Path

import numpy as np
import pytest

from bipedlab.errors import GaitNotFoundError, ParameterError
from bipedlab.passive.analysis.gaits import find_gait, jacobian, newton_fixed_point
from bipedlab.passive.models.torso import TorsoWalker

REF = Path(__file__).resolve().parents[3] / "shared" / "reference" / "torso_paper.json"
PAPER = {
    "state": [-0.19697, 0.29697, -0.03792, 1.06195, 0.35413, -0.60450],
    "period_s": 0.718,
    "step_length_m": 0.489,
    "eigenvalues": [[68.89246, 0.0], [-0.05672, 0.64713], [-0.05672, -0.64713], [0.14375, 0.0],
                    [0.00898, 0.0], [0.0, 0.0]],
}


@pytest.fixture(scope="module")
def model():
    return TorsoWalker()


@pytest.fixture(scope="module")
def long_gait(model):
    return find_gait(model, 0.05, gait="long")


@pytest.fixture(scope="module")
def short_gait(model):
    return find_gait(model, 0.05, gait="short")


def test_paper_values_in_the_shared_reference_agree_with_this_file():
    if not REF.exists():
        pytest.skip(f"{REF} not present")
    ref = json.loads(REF.read_text())["typical_gait"]
    assert ref["state_after_impact"] == PAPER["state"]
    assert ref["eigenvalues"] == PAPER["eigenvalues"]


def test_long_gait_matches_the_printed_state_period_and_step_length(long_gait):
    np.testing.assert_allclose(long_gait.state, PAPER["state"], atol=2e-5)
    assert round(long_gait.period, 3) == PAPER["period_s"]
    assert round(long_gait.step_length, 3) == PAPER["step_length_m"]
    assert long_gait.residual < 1e-10


def test_long_gait_eigenvalues_match_the_paper(long_gait):
    ours = long_gait.eigenvalues
    paper = np.array([complex(*e) for e in PAPER["eigenvalues"]])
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


def test_jacobian_by_central_differences_at_two_step_sizes_agrees(model, long_gait):
    a1, b1 = jacobian(model, long_gait.state, 0.05, h=1e-6)
    a2, b2 = jacobian(model, long_gait.state, 0.05, h=1e-5)
    scale = np.max(np.abs(a1))
    assert np.max(np.abs(a1 - a2)) / scale < 1e-6
    assert np.max(np.abs(b1 - b2)) / np.max(np.abs(b1)) < 1e-6


def test_non_convergence_raises_a_typed_error_with_its_residual_history(model):
    with pytest.raises(GaitNotFoundError) as err:
        newton_fixed_point(model, [-0.3, 0.4, 0.5, 0.2, 2.0, 2.0], 0.05, max_iter=3)
    assert isinstance(err.value.residuals, list)


def test_bad_family_name(model):
    with pytest.raises(ParameterError, match="gait"):
        find_gait(model, 0.05, gait="medium")
