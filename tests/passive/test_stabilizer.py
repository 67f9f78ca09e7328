"""The step-to-step stabilizer against section 4 of paper 000 (printed B, L, closed-loop poles)."""

import json
from pathlib import Path

import control
import numpy as np
import pytest

from bipedlab.errors import ParameterError
from bipedlab.passive import paper000
from bipedlab.passive.control import (
    Stabilizer,
    closed_loop_eigenvalues,
    design_deadbeat,
    design_lqr,
    design_pole_placement,
    nonlinear_closed_loop_eigenvalues,
    stabilize,
)

REFERENCE_FILE = Path(__file__).resolve().parents[3] / "shared" / "reference" / "torso_paper.json"
PAPER_B, PAPER_GAIN, PAPER_POLES = paper000.B, paper000.GAIN, paper000.DESIRED_POLES
PRINTED_CLOSED_LOOP = paper000.CLOSED_LOOP_POLES


def real_sorted(e):
    e = np.asarray(e)
    assert np.max(np.abs(e.imag)) < 1e-9
    return np.sort(e.real)


def test_reference_file_prints_what_paper000_holds():
    if not REFERENCE_FILE.exists():
        pytest.skip(f"{REFERENCE_FILE} not present")
    s = json.loads(REFERENCE_FILE.read_text())["stabilizer"]
    assert s["B"] == list(PAPER_B) and s["L"] == list(PAPER_GAIN)
    assert s["closed_loop_poles_of_the_nonlinear_map"] == list(PRINTED_CLOSED_LOOP)
    assert tuple(s["desired_poles"]) == PAPER_POLES


def test_our_gain_matches_the_printed_one_on_the_controllable_part(pole):
    """L is unique only up to its component along the section normal c = (1, 1, 0, ...): the printed
    and our pole placement agree on L1 - L2 and L3..L6."""
    ours, paper = pole.L.ravel(), PAPER_GAIN
    assert ours[0] - ours[1] == pytest.approx(
        paper[0] - paper[1], abs=1e-4
    )  # printed to 5 decimals
    np.testing.assert_allclose(ours[2:], paper[2:], rtol=0, atol=1e-4)
    assert abs(ours[0] - paper[0]) > 0.1  # and L1 alone is not determined: ours differs


def test_B_matches_the_printed_B(pole):
    assert pole.B.shape == (6, 1)
    assert np.max(np.abs(pole.B.ravel() - PAPER_B)) < 2e-5


def test_the_paper_gain_gives_the_printed_closed_loop_poles(model, pole):
    L = np.atleast_2d(PAPER_GAIN)
    linear = real_sorted(closed_loop_eigenvalues(pole.A, pole.B, L))
    assert np.max(np.abs(linear - PRINTED_CLOSED_LOOP)) < 3e-3
    paper = Stabilizer(
        pole.x_star,
        pole.u_star,
        pole.A,
        pole.B,
        L,
        "gain",
        closed_loop_eigenvalues(pole.A, pole.B, L),
        0.05,
    )
    nonlinear = real_sorted(nonlinear_closed_loop_eigenvalues(model, paper))
    assert np.max(np.abs(nonlinear - PRINTED_CLOSED_LOOP)) < 3e-3


def test_own_pole_placement_puts_the_poles_where_asked(model, pole):
    assert pole.method == "pole_placement"
    assert np.max(np.abs(real_sorted(pole.closed_loop_eigenvalues) - PAPER_POLES)) < 1e-6
    # the nonlinear closed-loop map agrees up to finite-difference error
    nonlinear = real_sorted(nonlinear_closed_loop_eigenvalues(model, pole))
    assert np.max(np.abs(nonlinear - PAPER_POLES)) < 2e-4


def test_pole_placement_with_five_poles_and_complex_pairs(pole, model):
    V = model.section_basis()
    wanted = np.array([0.3 + 0.2j, 0.3 - 0.2j, -0.4, 0.1, 0.6])
    L = design_pole_placement(pole.A, pole.B, wanted, basis=V)
    got = closed_loop_eigenvalues(pole.A, pole.B, L)
    for w in list(wanted) + [0.0]:
        assert np.min(np.abs(got - w)) < 1e-6


def test_one_mode_is_uncontrollable_and_stays_at_zero(pole):
    """The columns of A and B lie on the section th1 + th2 = const: eigenvalue 0 for any gain."""
    c = np.array([1.0, 1.0, 0, 0, 0, 0])
    assert np.max(np.abs(c @ pole.A)) < 1e-12 and np.max(np.abs(c @ pole.B)) < 1e-12
    rng = np.random.default_rng(3)
    for _ in range(3):
        L = rng.normal(size=(1, 6))
        assert np.min(np.abs(np.linalg.eigvals(pole.A - pole.B @ L))) < 1e-9
    # the gain's component along the normal moves no eigenvalue
    shifted = pole.L + 7.0 * c / np.sqrt(2)
    assert np.allclose(
        np.sort_complex(closed_loop_eigenvalues(pole.A, pole.B, shifted)),
        np.sort_complex(pole.closed_loop_eigenvalues),
        atol=1e-6,
    )


def test_lqr_on_the_section_equals_the_full_state_riccati_solution(model, pole):
    L = design_lqr(pole.A, pole.B, np.eye(6), 1.0, basis=model.section_basis())
    K, _, E = control.dlqr(pole.A, pole.B, np.eye(6), np.eye(1))
    assert np.allclose(L, K, rtol=1e-6, atol=1e-6)
    assert np.max(np.abs(closed_loop_eigenvalues(pole.A, pole.B, L))) < 0.7


def test_stabilize_lqr_is_stable_and_records_its_method(model, gait):
    s = stabilize(model, 0.05, "lqr", gait=gait, Q=np.diag([1, 1, 1, 0.1, 0.1, 0.1]), R=0.1)
    assert s.method == "lqr" and s.spectral_radius < 1.0
    assert s.L.shape == (1, 6)
    json.dumps(s.to_dict())


def test_deadbeat_is_nilpotent(pole, model):
    L = design_deadbeat(pole.A, pole.B, basis=model.section_basis())
    M = pole.A - pole.B @ L
    assert np.linalg.norm(np.linalg.matrix_power(M, 6)) < 1e-4 * np.linalg.norm(M) ** 6
    assert (
        np.max(np.abs(np.linalg.eigvals(M))) < 0.1
    )  # a nilpotent matrix's eigenvalues are fragile


def test_u_follows_the_python_control_sign_convention(pole):
    dx = np.array([0, 0, 1e-3, 0, 0, 0])
    assert np.allclose(pole.u(pole.x_star + dx), -pole.L @ dx)
    assert np.allclose(pole.u(pole.x_star), 0.0)


@pytest.mark.parametrize(
    "poles,fragment",
    [
        ((0, 0.1, 0.2, 0.3, 0.4, 1.5), "unit circle"),
        ((0, 0.1, 0.2, 0.3, -1.0, 0.5), "unit circle"),
        ((0.1, 0.2, 0.3), "5 poles"),
        ((0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6), "5 poles"),
        ((0.6, 0.1, 0.2, 0.3, 0.4, 0.5), "fixed mode"),
        ((0, 0.1, 0.1, 0.3, 0.4, 0.5), "distinct"),
        ((0, 0.1 + 0.1j, 0.2, 0.3, 0.4, 0.5), "conjugate"),
    ],
)
def test_bad_poles_are_parameter_errors(pole, model, poles, fragment):
    with pytest.raises(ParameterError) as exc:
        design_pole_placement(pole.A, pole.B, poles, basis=model.section_basis())
    assert exc.value.name == "poles" and fragment in str(exc.value)


def test_bad_designs_fail_before_the_gait_search(model):
    # each of these would need seconds if the gait were searched first
    with pytest.raises(ParameterError, match="controller"):
        stabilize(model, 0.05, "pid")
    with pytest.raises(ParameterError, match="gain"):
        stabilize(model, 0.05, "pole", gain=[1, 2, 3])
    with pytest.raises(ParameterError, match="gain"):
        stabilize(model, 0.05, "none", gain=[0] * 6)
    with pytest.raises(ParameterError, match="poles"):
        stabilize(model, 0.05, "pole", poles=[0, 0.1, 0.2, 0.3, 0.4, 2.0])
    with pytest.raises(ParameterError, match="R"):
        stabilize(model, 0.05, "lqr", R=0.0)
    with pytest.raises(ParameterError, match="Q"):
        stabilize(model, 0.05, "lqr", Q=-np.eye(6))
    with pytest.raises(ParameterError, match="slope"):
        stabilize(model, 0.7, "pole")
