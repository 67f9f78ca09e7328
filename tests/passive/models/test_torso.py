"""Torso walker model: parameters, energy along the swing phase, the impact's conservation laws."""

import numpy as np
import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from bipedlab.errors import ParameterError
from bipedlab.passive import paper000
from bipedlab.passive.dynamics import step_map
from bipedlab.passive.models import TorsoWalker
from bipedlab.passive.models.derivation import derive

PAPER_STATE = paper000.STATE


def test_defaults_are_table_1():
    p = TorsoWalker().params
    assert p.as_dict() == {k: paper000.value(v) for k, v in paper000.PARAMETERS_TEXT.items()}
    assert (p.m_u, p.m_h, p.m_l, p.l_u, p.l_a, p.l_b, p.g) == (10, 10, 5, 0.5, 0.5, 0.5, 9.81)
    assert TorsoWalker().total_mass() == 30.0 and TorsoWalker().gravity() == 9.81


@pytest.mark.parametrize(
    "field,value", [("m_u", 0.0), ("l_a", -1.0), ("g", float("nan")), ("m_l", "x")]
)
def test_invalid_parameters_name_the_field(field, value):
    with pytest.raises(ParameterError, match=field):
        TorsoWalker(**{field: value})


def test_energy_is_conserved_along_the_swing_phase():
    model = TorsoWalker()
    r = step_map(model, PAPER_STATE, 0.05, dense=True, backend="scipy")
    e = np.array([sum(model.energy(x)) for x in r.trajectory.x])
    assert np.max(np.abs(e - e[0])) / abs(e[0]) < 1e-9


# --- an independent kinematic model, written from the README's positions, for the impact checks ---
_q = sp.symbols("a b c", real=True)


def _positions_and_jacobians():
    th1, th2, th3 = _q
    m_u, m_h, m_l, l_u, l_a, l_b = 10.0, 10.0, 5.0, 0.5, 0.5, 0.5
    l = l_a + l_b
    hip = sp.Matrix([l * sp.sin(th1), l * sp.cos(th1)])
    pts = {
        "stance_leg": (m_l, sp.Matrix([l_a * sp.sin(th1), l_a * sp.cos(th1)])),
        "hip": (m_h, hip),
        "swing_leg": (m_l, hip - l_b * sp.Matrix([sp.sin(th2), sp.cos(th2)])),
        "torso": (m_u, hip + l_u * sp.Matrix([sp.sin(th3), sp.cos(th3)])),
        "swing_foot": (0.0, hip - l * sp.Matrix([sp.sin(th2), sp.cos(th2)])),
    }
    return {
        k: (m, sp.lambdify([_q], p), sp.lambdify([_q], p.jacobian(sp.Matrix(_q))))
        for k, (m, p) in pts.items()
    }


KIN = _positions_and_jacobians()


def _point(name, x):
    m, pos, jac = KIN[name]
    return m, np.ravel(pos(x[:3])), np.asarray(jac(x[:3]), dtype=float) @ x[3:]


def _cross(r, v):
    return r[0] * v[1] - r[1] * v[0]


def angular_momenta_before(x):
    """(a) whole robot about the swing foot, (b) stance leg about the hip, (c) torso about the hip."""
    _, foot, _ = _point("swing_foot", x)
    _, hip, _ = _point("hip", x)
    total = sum(
        m * _cross(p - foot, v)
        for m, p, v in (_point(n, x) for n in ("stance_leg", "hip", "swing_leg", "torso"))
    )
    m, p, v = _point("stance_leg", x)
    leg = m * _cross(p - hip, v)
    m, p, v = _point("torso", x)
    torso = m * _cross(p - hip, v)
    return np.array([total, leg, torso])


def angular_momenta_after(x):
    """The same three quantities after relabelling: new stance foot at the origin; the new swing leg
    is the old stance leg."""
    _, hip, _ = _point("hip", x)
    total = sum(
        m * _cross(p, v)
        for m, p, v in (_point(n, x) for n in ("stance_leg", "hip", "swing_leg", "torso"))
    )
    m, p, v = _point("swing_leg", x)
    leg = m * _cross(p - hip, v)
    m, p, v = _point("torso", x)
    torso = m * _cross(p - hip, v)
    return np.array([total, leg, torso])


def _heel_strike_state(rng):
    a = rng.uniform(0.05, 0.5)  # half inter-leg angle
    gamma = rng.uniform(0.0, 0.2)
    q = np.array([gamma + a, gamma - a, rng.uniform(-0.8, 0.8)])
    return np.concatenate([q, rng.uniform(-3, 3, 3)])


def test_three_angular_momenta_are_conserved_through_the_impact():
    model = TorsoWalker()
    rng = np.random.default_rng(1)
    for _ in range(50):
        x = _heel_strike_state(rng)
        before = angular_momenta_before(x)
        after = angular_momenta_after(model.impact(x))
        np.testing.assert_allclose(after, before, rtol=0, atol=1e-12 * (1 + np.abs(before).max()))


def test_impact_of_the_paper_gait_reproduces_its_fixed_point():
    model = TorsoWalker()
    r = step_map(model, PAPER_STATE, 0.05, backend="scipy")
    assert not r.fell
    # the printed state is rounded to 5e-6 and the gait's largest eigenvalue is 68.9: one step
    # amplifies the rounding to ~5e-5, so this checks the impact law, not the digits (test_gaits does)
    np.testing.assert_allclose(r.x, PAPER_STATE, atol=1e-4)


@settings(max_examples=200, deadline=None)
@given(
    a=st.floats(0.01, 0.7),
    gamma=st.floats(0.0, 0.3),
    th3=st.floats(-1.5, 1.5),
    v=st.tuples(*[st.floats(-5, 5)] * 3),
)
def test_kinetic_energy_never_increases_at_impact(a, gamma, th3, v):
    model = TorsoWalker()
    x = np.array([gamma + a, gamma - a, th3, *v])
    t_before = model.energy(x)[0]
    t_after = model.energy(model.impact(x))[0]
    assert t_after <= t_before * (1 + 1e-12) + 1e-12


# --- the derived equations against the appendix of paper 000 (with the README errata) ---
def appendix_matrices():
    """M, N, G exactly as printed in the appendix, with the torso terms of N1 and N3 corrected
    to sin(th1 - th3) (the printed sin(th1 - th2) misses the paper's own fixed point)."""
    th1, th2, th3 = sp.symbols("th1 th2 th3", real=True)
    m_u, m_h, m_l, l_u, l_a, l_b, g = sp.symbols("m_u m_h m_l l_u l_a l_b g", positive=True)
    d1, d2, d3 = sp.symbols("qd0:3", real=True)
    l = l_a + l_b
    M = sp.Matrix(
        [
            [
                (m_u + m_h + m_l) * l**2 + m_l * l_a**2,
                -m_l * l * l_b * sp.cos(th1 - th2),
                m_u * l * l_u * sp.cos(th1 - th3),
            ],
            [-m_l * l * l_b * sp.cos(th1 - th2), m_l * l_b**2, 0],
            [m_u * l * l_u * sp.cos(th1 - th3), 0, m_u * l_u**2],
        ]
    )
    N = sp.Matrix(
        [
            -m_l * l * l_b * sp.sin(th1 - th2) * d2**2 + m_u * l * l_u * sp.sin(th1 - th3) * d3**2,
            m_l * l * l_b * sp.sin(th1 - th2) * d1**2,
            -m_u * l * l_u * sp.sin(th1 - th3) * d1**2,
        ]
    )
    G = sp.Matrix(
        [
            -((m_h + m_l + m_u) * l + m_l * l_a) * g * sp.sin(th1),
            m_l * l_b * g * sp.sin(th2),
            -m_u * l_u * g * sp.sin(th3),
        ]
    )
    return M, N, G


def test_mass_coriolis_gravity_match_appendix_term_by_term():
    d = derive(TorsoWalker().definition())
    M, N, G = appendix_matrices()
    for i in range(3):
        assert sp.simplify(sp.expand_trig(d.G[i] - G[i])) == 0, f"G{i + 1}"
        assert sp.simplify(sp.expand_trig(d.N[i] - N[i])) == 0, f"N{i + 1}"
        for j in range(3):
            assert sp.simplify(sp.expand_trig(d.M[i, j] - M[i, j])) == 0, f"M{i + 1}{j + 1}"


def test_printed_torso_term_of_n1_is_an_erratum():
    """The printed sin(th1 - th2) in the torso term of N1 is not what Lagrange gives."""
    d = derive(TorsoWalker().definition())
    th1, th2, th3 = sp.symbols("th1 th2 th3", real=True)
    m_u, l_u, l_a, l_b = sp.symbols("m_u l_u l_a l_b", positive=True)
    d2, d3 = sp.symbols("qd1 qd2", real=True)
    m_l = sp.symbols("m_l", positive=True)
    printed = (
        -m_l * (l_a + l_b) * l_b * sp.sin(th1 - th2) * d2**2
        + m_u * (l_a + l_b) * l_u * sp.sin(th1 - th2) * d3**2
    )
    assert sp.simplify(sp.expand_trig(d.N[0] - printed)) != 0


def test_generated_functions_match_symbolic_numerically():
    model = TorsoWalker()
    M, N, G = appendix_matrices()
    q = np.array([0.1, -0.3, 0.2])
    qd = np.array([0.7, -1.1, 0.4])
    syms = sp.symbols("th1 th2 th3", real=True) + sp.symbols("qd0:3", real=True)
    pars = dict(zip(sp.symbols("m_u m_h m_l l_u l_a l_b g", positive=True), model.p))
    subs = dict(zip(syms, list(q) + list(qd))) | pars
    M_num = np.array(M.subs(subs).evalf(), dtype=float)
    h_num = np.array((N + G).subs(subs).evalf(), dtype=float).ravel()
    np.testing.assert_allclose(model.mass_matrix(q), M_num, rtol=1e-13)
    np.testing.assert_allclose(model.bias(q, qd), h_num, rtol=1e-13)
