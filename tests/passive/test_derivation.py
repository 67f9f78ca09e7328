"""The derived torso-walker equations against the appendix of paper 000 (with the README errata)."""

import sympy as sp

from bipedlab.passive.models.derivation import derive
from bipedlab.passive.models.torso import TorsoWalker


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
    d = derive(TorsoWalker.definition())
    M, N, G = appendix_matrices()
    for i in range(3):
        assert sp.simplify(sp.expand_trig(d.G[i] - G[i])) == 0, f"G{i + 1}"
        assert sp.simplify(sp.expand_trig(d.N[i] - N[i])) == 0, f"N{i + 1}"
        for j in range(3):
            assert sp.simplify(sp.expand_trig(d.M[i, j] - M[i, j])) == 0, f"M{i + 1}{j + 1}"


def test_printed_torso_term_of_n1_is_an_erratum():
    """The printed sin(th1 - th2) in the torso term of N1 is not what Lagrange gives."""
    d = derive(TorsoWalker.definition())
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
    import numpy as np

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
