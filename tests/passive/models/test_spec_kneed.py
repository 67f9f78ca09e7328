"""The shipped ``specs/kneed.toml`` against the Python :class:`KneedWalker`: the same equations
(sympy), the same hybrid structure (guards, lock impact, phase constraint, per-phase falls, start
falls, seeds), the same gait to 1e-10 with the same eigenvalues and impact losses, and the same
outcomes on the states that trigger each fall; plus the new spec keys' errors, which name the line
and the key."""

import numpy as np
import pytest
import sympy as sp

from bipedlab.passive.analysis.gaits import find_gait
from bipedlab.passive.dynamics import fall_reasons, step_map, walk_batch
from bipedlab.passive.models import KneedWalker, SpecError, parse_spec
from bipedlab.passive.models.derivation import derive
from bipedlab.passive.models.spec import load_spec, shipped_spec

SLOPE = 0.0504
GUESS = np.array([-0.188, 0.289, 0.289, 1.11, 0.057, 0.057])
KNEED = shipped_spec("kneed").read_text()
#: rigid links with inertia (the rotational terms in the equations and the impacts)
HEAVY = {"I_t": 0.01, "I_s": 0.002}


@pytest.fixture(scope="module")
def spec_cls():
    return load_spec(shipped_spec("kneed"))


def test_same_equations(spec_cls):
    a, b = derive(KneedWalker.definition()), derive(spec_cls.definition())

    def plain(
        d,
    ):  # assumption-free symbols (the class declares a1.. nonnegative, the spec positive)
        syms = set().union(*[getattr(d, k).free_symbols for k in ("M", "N", "G", "De", "E")])
        return {s: sp.Symbol(s.name) for s in syms}

    ra, rb = plain(a), plain(b)
    for k in ("M", "N", "G", "B", "De", "E"):
        A, Bm = getattr(a, k).xreplace(ra), getattr(b, k).xreplace(rb)
        assert A.shape == Bm.shape, k
        # expanded into products of sines and cosines of the coordinates; simplify what remains
        diff = (A - Bm).applyfunc(lambda e: sp.expand(sp.expand_trig(e)))
        diff = diff.applyfunc(lambda e: sp.simplify(e) if e != 0 else e)
        assert diff == sp.zeros(*A.shape), k


@pytest.mark.parametrize("params", [{}, HEAVY], ids=["point_masses", "inertia"])
def test_same_hybrid_structure(spec_cls, params):
    ref, spec = KneedWalker(**params), spec_cls(**params)
    assert spec.state_names == ref.state_names and spec.input_names == ref.input_names
    assert spec.section_normal == ref.section_normal
    assert spec.section_offset(SLOPE) == ref.section_offset(SLOPE)
    assert spec.slope_range == ref.slope_range and spec.reference_slope == ref.reference_slope
    assert spec.total_mass() == pytest.approx(ref.total_mass(), rel=1e-15)
    assert spec.start_fall_names == ref.start_fall_names
    assert fall_reasons(spec) == fall_reasons(ref)
    for a, b in zip(spec.seed_box(SLOPE), ref.seed_box(SLOPE)):
        np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(spec.gait_seeds(SLOPE), ref.gait_seeds(SLOPE))
    pa, pb = ref.phase_guards(), spec.phase_guards()
    assert [(g.name, g.direction, g.constraint) for g in pb] == [
        (g.name, g.direction, g.constraint) for g in pa
    ]
    assert [g.jump is None for g in pb] == [g.jump is None for g in pa]
    for ga, gb in zip(pa, pb):
        assert [(f.name, f.direction) for f in gb.falls] == [
            (f.name, f.direction) for f in ga.falls
        ]
    assert [(g.name, g.direction) for g in spec.fall_guards()] == [
        (g.name, g.direction) for g in ref.fall_guards()
    ]
    rng = np.random.default_rng(11)
    for _ in range(4):
        x = GUESS + 0.05 * rng.standard_normal(6)
        for ga, gb in zip(pa + ref.fall_guards(), pb + spec.fall_guards()):
            assert gb.fun(x, SLOPE) == pytest.approx(ga.fun(x, SLOPE), abs=1e-14)
            for fa, fb in zip(ga.falls, gb.falls):
                assert fb.fun(x, SLOPE) == pytest.approx(fa.fun(x, SLOPE), abs=1e-14)
        # the knee strike (the lock impact), the heel strike with the lock row, the relabelling
        np.testing.assert_allclose(pb[0].jump(x), pa[0].jump(x), rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(spec.impact(x), ref.impact(x), rtol=1e-12, atol=1e-12)
        np.testing.assert_array_equal(spec.relabel(x), ref.relabel(x))
        n = 3
        np.testing.assert_allclose(
            spec.acceleration(x[:n], x[n:]), ref.acceleration(x[:n], x[n:]), rtol=1e-11
        )


@pytest.mark.parametrize(
    "params", [{}, {"I_t": 0.005, "I_s": 0.001}], ids=["point_masses", "inertia"]
)
def test_same_gait_eigenvalues_and_impact_losses(spec_cls, params):
    ref, spec = KneedWalker(**params), spec_cls(**params)
    ga = find_gait(ref, SLOPE, guess=GUESS)
    gb = find_gait(spec, SLOPE, guess=GUESS)
    assert ga.residual < 1e-10
    np.testing.assert_allclose(gb.state, ga.state, rtol=0, atol=1e-10)
    assert gb.period == pytest.approx(ga.period, abs=1e-10)
    np.testing.assert_allclose(
        np.sort_complex(gb.eigenvalues), np.sort_complex(ga.eigenvalues), atol=1e-7
    )
    assert abs(gb.eigenvalues[0]) < 1.0 and gb.upright == ga.upright
    assert gb.cost_of_transport == pytest.approx(ga.cost_of_transport, abs=1e-12)
    ra, rb = step_map(ref, ga.state, SLOPE), step_map(spec, ga.state, SLOPE)
    assert [k for k, _ in rb.impact_losses] == ["knee_strike", "heel_strike"]
    for (ka, va), (kb, vb) in zip(ra.impact_losses, rb.impact_losses):
        assert ka == kb and vb == pytest.approx(va, rel=1e-9) and vb > 0


def test_same_outcomes_on_the_triggering_states(spec_cls):
    ref, spec = KneedWalker(), spec_cls()
    gait = find_gait(ref, SLOPE, guess=GUESS).state
    fast = gait.copy()
    fast[3] = 4.0  # the straight swing knee driven into hyperextension
    thrown = np.array([-0.221, 0.322, 0.322, 2.861, -2.847, -2.847])
    th1 = -0.241  # on the section, the swing foot moving into the slope
    into = np.array([th1, 2 * SLOPE - th1, 2 * SLOPE - th1, 0.575, -0.775, -0.775])
    expected = {
        "knee_hyperextension": fast,
        "heel_strike_before_knee_strike": thrown,
        "swing_foot_into_ground": into,
    }
    for reason, x in expected.items():
        assert spec.start_fall(x, SLOPE) == ref.start_fall(x, SLOPE)
        ra, rb = step_map(ref, x, SLOPE), step_map(spec, x, SLOPE)
        assert ra.fell and ra.reason == reason
        assert rb.fell and rb.reason == reason and rb.time == pytest.approx(ra.time, abs=1e-10)
    # a locked swing leg that scuffs, and perturbations of the gait: the same outcome and state
    rng = np.random.default_rng(2)
    for _ in range(6):
        x = gait + 0.2 * rng.standard_normal(6) * np.array([0.2, 0.2, 0.2, 1, 1, 1])
        ra, rb = step_map(ref, x, SLOPE), step_map(spec, x, SLOPE)
        assert ra.fell == rb.fell and getattr(ra, "reason", None) == getattr(rb, "reason", None)
        np.testing.assert_allclose(rb.x, ra.x, atol=1e-9)
    wa = walk_batch(ref, np.vstack([gait, into, fast]), SLOPE, 2)
    wb = walk_batch(spec, np.vstack([gait, into, fast]), SLOPE, 2)
    assert wb.steps.tolist() == wa.steps.tolist() == [2, 0, 0]
    assert [wb.reasons[c] for c in wb.codes] == [wa.reasons[c] for c in wa.codes]


def _line(text, needle):
    return next(k + 1 for k, line in enumerate(text.splitlines()) if needle in line)


@pytest.mark.parametrize(
    "old,new,key,needle",
    [
        # a lock angle that is not linear in the coordinates
        ('angle = "th3 - th2"', 'angle = "sin(th3 - th2)"', "locks[0].angle", "sin(th3"),
        # an impact naming no declared lock
        (
            'impact = { lock = "knee" }',
            'impact = { lock = "ankle" }',
            "phases[0].impact.lock",
            "ankle",
        ),
        # a lock impact on heel strike (the last phase)
        (
            'impact = "plastic"',
            'impact = { lock = "knee" }',
            "phases[1].impact",
            'direction = "+"\nimpact',
        ),
        # a lock no phase engages
        ('impact = { lock = "knee" }\n', "", "locks[0].name", 'name = "knee"'),
        # start_fall on a phase the step never starts in
        (
            'impact = "plastic"',
            'impact = "plastic"\nstart_fall = "late"',
            "phases[1].start_fall",
            'start_fall = "late"',
        ),
        # the second fall of the second phase: its own line
        (
            'guard = "th1 + th2 - 2*slope", direction = "-"',
            'guard = "th1 + th2 - 2*slope", direction = "down-ish"',
            "phases[1].falls[1].direction",
            '"down-ish"',
        ),
        # an unknown key in a phase's fall
        (
            '{ name = "scuff_locked_knee", guard = "th1 - th2", direction = "+" }',
            '{ name = "scuff_locked_knee", guard = "th1 - th2", direction = "+", colour = 1 }',
            "phases[1].falls[0].colour",
            "colour = 1",
        ),
        # a tied seed in the section equation
        ("th1 = [-0.30, -0.10]", 'th1 = "th3"', "gaits.seeds.th1", 'th1 = "th3"'),
    ],
)
def test_new_keys_errors_name_the_line_and_the_key(old, new, key, needle):
    assert old in KNEED
    text = KNEED.replace(old, new, 1)
    with pytest.raises(SpecError) as info:
        parse_spec(text, "kneed.toml")
    err = info.value
    assert err.key == key, str(err)
    if "\n" in needle:  # the line of needle's last part, after its first
        first, last = needle.split("\n")
        lines = text.splitlines()
        k = next(i for i in range(len(lines) - 1) if first in lines[i] and last in lines[i + 1])
        assert err.line == k + 2, str(err)
    else:
        assert err.line == _line(text, needle), str(err)
