"""The shipped specs of the built-in walkers (``specs/torso.toml``, ``compass.toml``,
``simplest.toml``) against the Python classes: the same equations (sympy: the differences of M, N,
G, B, the impact matrices and, for the simplest walker, the limit impact simplify to 0) and the same
gait (to 1e-10; in practice bit for bit)."""

import numpy as np
import pytest
import sympy as sp

from bipedlab.passive.analysis.gaits import find_gait
from bipedlab.passive.dynamics.hybrid import step_map
from bipedlab.passive.models import CompassGait, SimplestWalker, TorsoWalker
from bipedlab.passive.models.derivation import derive
from bipedlab.passive.models.spec import load_spec, shipped_spec

CASES = {
    "compass": (CompassGait, 0.0523599, [-0.2186688, 0.3233886, 1.0923836, 0.3773739], None),
    "torso": (
        TorsoWalker,
        0.05,
        [-0.19697, 0.29697, -0.03792, 1.06195, 0.35413, -0.60450],
        "scipy",
    ),
    "simplest": (SimplestWalker, 0.009, [0.19131, 0.40062, -0.19983, -0.01582], "scipy"),
}


def _plain(d):
    """Rename every symbol to an assumption-free one of the same name (the classes declare their
    parameters positive, the spec only those with a lower bound >= 0)."""
    syms = set().union(*[getattr(d, k).free_symbols for k in ("M", "N", "G", "De", "E")])
    return {s: sp.Symbol(s.name) for s in syms}


@pytest.mark.parametrize("name", list(CASES))
def test_same_equations(name):
    cls = CASES[name][0]
    a, b = derive(cls.definition()), derive(load_spec(shipped_spec(name)).definition())
    ra, rb = _plain(a), _plain(b)
    keys = ["M", "N", "G", "B", "De", "E"] + (["impact"] if a.impact is not None else [])
    for k in keys:
        A, Bm = getattr(a, k).xreplace(ra), getattr(b, k).xreplace(rb)
        assert A.shape == Bm.shape, k
        diff = (A - Bm).applyfunc(lambda e: sp.simplify(sp.expand_trig(e)))
        assert diff == sp.zeros(*A.shape), k


@pytest.mark.parametrize("name", list(CASES))
def test_same_gait_and_hybrid_structure(name):
    cls, slope, guess, backend = CASES[name]
    ref, spec = cls(), load_spec(shipped_spec(name))()
    assert spec.state_names == ref.state_names and spec.input_names == ref.input_names
    assert spec.section_normal == ref.section_normal
    assert spec.section_offset(slope) == ref.section_offset(slope)
    assert spec.slope_range == ref.slope_range and spec.reference_slope == ref.reference_slope
    assert spec.total_mass() == ref.total_mass() and spec.gravity() == ref.gravity()
    np.testing.assert_array_equal(spec.seed_box(slope)[0], ref.seed_box(slope)[0])
    np.testing.assert_array_equal(spec.seed_box(slope)[1], ref.seed_box(slope)[1])
    ga = find_gait(ref, slope, guess=np.array(guess), backend=backend)
    gb = find_gait(spec, slope, guess=np.array(guess), backend=backend)
    np.testing.assert_allclose(gb.state, ga.state, rtol=0, atol=1e-10)
    assert gb.period == pytest.approx(ga.period, abs=1e-10)
    np.testing.assert_allclose(
        np.sort_complex(gb.eigenvalues), np.sort_complex(ga.eigenvalues), atol=1e-7
    )
    assert spec.is_upright(gb.state) == ref.is_upright(ga.state)
    rng = np.random.default_rng(3)
    for _ in range(3):  # the relabelling, guards' effect and impact away from the gait too
        x = ga.state + 0.01 * rng.standard_normal(ref.n_x)
        np.testing.assert_allclose(spec.relabel(x), ref.relabel(x), atol=1e-15)
        np.testing.assert_allclose(spec.impact(x), ref.impact(x), rtol=1e-12, atol=1e-12)
        ra, rb = step_map(ref, x, slope, backend="scipy"), step_map(spec, x, slope, backend="scipy")
        assert ra.fell == rb.fell
        if not ra.fell:
            np.testing.assert_allclose(rb.x, ra.x, atol=1e-10)
