"""What the start-up shortcuts must not change: the cheaper trigonometric simplification, the keys
read back by code hash, and the quasi-Newton phase of the gait solver."""

import json

import numpy as np
import sympy as sp

from bipedlab.passive.analysis.orbits import GAIT_TOL, newton_fixed_point
from bipedlab.passive.dynamics import _heyoka as heyoka_backend
from bipedlab.passive.dynamics import step_jacobian, step_map
from bipedlab.passive.dynamics._heyoka import model_key
from bipedlab.passive.models import CompassGait, TorsoWalker, load_model
from bipedlab.passive.models.derivation import _derive, _trig_collect, code_key, keyed_by_code

PAPER_STATE = np.array([-0.19697, 0.29697, -0.03792, 1.06195, 0.35413, -0.60450])


def test_trig_collect_gives_the_equations_trigsimp_gives():
    defn = CompassGait().definition()
    d = _derive(defn)  # M, N, G simplified by _trig_collect
    rng = np.random.default_rng(0)
    syms = sorted(set().union(*[e.free_symbols for e in (d.M, d.N, d.G, d.De)]), key=str)
    for expr in (d.M, d.N, d.G, d.De):
        ref = expr.applyfunc(lambda e: sp.trigsimp(sp.expand(e)))
        for _ in range(5):
            vals = {s: rng.uniform(0.2, 2.0) for s in syms}
            a = np.array(expr.xreplace(vals).evalf(), dtype=float)
            b = np.array(ref.xreplace(vals).evalf(), dtype=float)
            assert np.allclose(a, b, rtol=1e-13, atol=1e-13)
    # sin^2 + cos^2 = 1 and the angle-difference identities are applied: no product of trig terms
    assert d.M[0, 1].count(sp.cos) == 1
    assert _trig_collect(sp.sin(sp.Symbol("a")) ** 2 + sp.cos(sp.Symbol("a")) ** 2) == 1


def test_keys_read_back_by_code_hash_equal_the_computed_ones():
    m = TorsoWalker()
    assert code_key(m) == code_key(TorsoWalker()) != code_key(CompassGait())
    # parameters the equations take at run time share the code; those a guard holds do not
    assert code_key(m.with_params(m_h=12.0)) == code_key(m)
    wheel = load_model("rimless")
    assert code_key(wheel.with_params(spokes=6)) != code_key(wheel)
    assert code_key(wheel.with_params(leg_length=0.8)) == code_key(wheel)
    direct = json.loads(json.dumps(model_key(m)))  # as a JSON round trip gives it back
    extra = heyoka_backend.KEY_SOURCES  # as the backend asks for it
    assert json.loads(json.dumps(keyed_by_code(m, "heyoka", lambda: model_key(m), extra)))
    assert keyed_by_code(m, "heyoka", lambda: 1 / 0, extra) == direct  # read from disk


def test_quasi_newton_reaches_the_gait_and_the_exact_jacobian_there():
    m = TorsoWalker()
    x, A = newton_fixed_point(m, PAPER_STATE, 0.05, return_jacobian=True)
    assert np.linalg.norm(step_map(m, x, 0.05).x - x) < GAIT_TOL
    assert np.array_equal(A, step_jacobian(m, x, 0.05).A)  # the exact one, at the solution
    x_plain = newton_fixed_point(m, PAPER_STATE, 0.05)  # no variational step at all
    assert np.linalg.norm(x_plain - x) < 1e-9
