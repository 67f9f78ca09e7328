"""Exact Jacobians (variational equations + saltation + impact derivative) against finite differences
of the scipy step map and against the paper's printed eigenvalues and B."""

import numpy as np
import pytest

from bipedlab.errors import GaitNotFoundError
from bipedlab.passive.analysis.gaits import newton_fixed_point
from bipedlab.passive.dynamics.hybrid import step_map
from bipedlab.passive.dynamics.variational import floquet_multipliers, step_jacobian
from bipedlab.passive.models import TorsoWalker, WalkerModel

PAPER_STATE = np.array([-0.19697, 0.29697, -0.03792, 1.06195, 0.35413, -0.60450])
PAPER_EIG = [
    68.89246,
    complex(-0.05672, 0.64713),
    complex(-0.05672, -0.64713),
    0.14375,
    0.00898,
    0.0,
]
PAPER_B = [0.01653, -0.01653, 0.82701, -0.83367, -0.96876, 5.66332]


@pytest.fixture(scope="module")
def model():
    return TorsoWalker()


@pytest.fixture(scope="module")
def fixed_point(model):
    return newton_fixed_point(model, PAPER_STATE, 0.05)


@pytest.fixture(scope="module")
def jac(model, fixed_point):
    return step_jacobian(model, fixed_point, 0.05)


def _fd(fun, x, h):
    """5-point central differences, columns over the entries of x."""
    cols = []
    for j in range(len(x)):
        e = np.zeros(len(x))
        e[j] = h
        cols.append((fun(x - 2 * e) - 8 * fun(x - e) + 8 * fun(x + e) - fun(x + 2 * e)) / (12 * h))
    return np.array(cols).T


def test_jacobians_match_finite_differences_of_the_scipy_step_map(model, fixed_point, jac):
    def S(x):
        return step_map(model, x, 0.05, backend="scipy").x

    def Su(u):
        return step_map(model, fixed_point, 0.05, float(u[0]), backend="scipy").x

    h = 5e-5  # truncation ~h^4 |S^(5)| / 30 ~ 1e-7 here, integration noise ~1e-13 / h
    A_fd = _fd(S, fixed_point, h)
    B_fd = _fd(Su, np.zeros(1), h)
    assert np.max(np.abs(jac.A)) > 100  # the unstable direction: a demanding comparison
    np.testing.assert_allclose(jac.A, A_fd, rtol=0, atol=1e-6)
    np.testing.assert_allclose(jac.B, B_fd, rtol=0, atol=1e-8)
    # the step time's derivative too
    T_fd = _fd(lambda x: np.array([step_map(model, x, 0.05, backend="scipy").time]), fixed_point, h)
    np.testing.assert_allclose(jac.dtime_dx, T_fd[0], rtol=0, atol=1e-8)


def test_eigenvalues_and_b_match_the_paper(jac):
    eig = floquet_multipliers(jac.A)
    assert abs(eig[0] - PAPER_EIG[0]) < 1e-4
    for p in PAPER_EIG[1:]:
        assert np.min(np.abs(eig[1:] - p)) < 1e-5
    np.testing.assert_allclose(jac.B[:, 0], PAPER_B, rtol=0, atol=1e-5)


def test_structure_of_the_hybrid_jacobian(model, fixed_point, jac):
    # S lands on the section th1 + th2 = 2 gamma: the rows' sum along the section normal vanishes
    c = np.asarray(model.section_normal)
    assert np.max(np.abs(c @ jac.A)) < 1e-10 and np.max(np.abs(c @ jac.B)) < 1e-12
    # the saltation matrix projects along the flow onto the guard's tangent space
    assert np.max(np.abs(jac.guard_gradient @ jac.saltation)) < 1e-12
    np.testing.assert_allclose(jac.saltation @ model.rhs(jac.x_minus), 0, atol=1e-12)
    # the step itself is the kernel's step
    r = step_map(model, fixed_point, 0.05)
    np.testing.assert_allclose(jac.x_plus, r.x, rtol=0, atol=1e-11)
    assert jac.time == pytest.approx(r.time, abs=1e-12)


def test_a_python_impact_goes_through_the_stencil(model, fixed_point, jac):
    class OwnImpact(WalkerModel):
        def impact(self, x_minus):
            return super().impact(x_minus)

    j2 = step_jacobian(OwnImpact(model.spec), fixed_point, 0.05)
    np.testing.assert_allclose(j2.jump, jac.jump, rtol=0, atol=1e-9)
    np.testing.assert_allclose(j2.A, jac.A, rtol=0, atol=1e-7)


def test_falling_has_no_jacobian(model):
    with pytest.raises(GaitNotFoundError, match="fell"):
        step_jacobian(model, np.array([-0.2, 0.3, 0.3, 1.0, 0.0, 3.0]), 0.05)
