"""Gait families by pseudo-arclength continuation: points, bifurcations, period-2 gaits, claims."""

import dataclasses
import math
import os

import numpy as np
import pytest

from bipedlab.errors import GaitNotFoundError, ParameterError
from bipedlab.passive.analysis import (
    BifurcationKind,
    EndReason,
    Family,
    analyze_orbit,
    continue_family,
    flipped_seeds,
    follow,
    model_families,
    newton_fixed_point,
    periodic_orbit,
    scan_gaits,
    summarize_families,
)
from bipedlab.passive.analysis.continuation import CurvePoint, ZeroCurve, trace_curve
from bipedlab.passive.models import TorsoWalker, load_model

FULL = os.environ.get("BIPEDLAB_FULL") == "1"
slow = [pytest.mark.slow, pytest.mark.skipif(not FULL, reason="slow: runs with BIPEDLAB_FULL=1")]

# fixed points at 0.05 rad (the paper's typical gait and the short-period one)
LONG = np.array(
    [
        -0.19696976467079452,
        0.29696976467079456,
        -0.037919878171581024,
        1.0619490384040735,
        0.35413485318004817,
        -0.6045017488998072,
    ]
)
SHORT = np.array(
    [
        -0.1917635360331305,
        0.29176353603313054,
        -0.018297120491577716,
        1.182005965673976,
        0.614762668847947,
        -0.5947726235381827,
    ]
)
# the long family at 0.0785 rad, just below its flip (from a continuation from 0.05)
LONG_0785 = np.array(
    [
        -0.20993380116846805,
        0.3668665884362566,
        -0.05455528939013425,
        1.1228533778861238,
        0.0911563062033507,
        -0.5500207579509347,
    ]
)


@pytest.fixture(scope="module")
def model():
    return TorsoWalker()


@pytest.fixture(scope="module")
def short_form(model):
    """Both families over 0.045..0.06 rad (a few points each)."""
    return {
        "long": continue_family(model, LONG, (0.045, 0.06), slope=0.05, name="long"),
        "short": continue_family(model, SHORT, (0.045, 0.06), slope=0.05, name="short"),
    }


def test_family_covers_the_range_with_labelled_ends(short_form):
    for f in short_form.values():
        assert isinstance(f, Family) and f.kind == "upright"
        assert f.slope[0] == pytest.approx(0.045, abs=1e-12) and f.slope[-1] == pytest.approx(
            0.06, abs=1e-12
        )
        assert [e.reason for e in f.ends] == ["slope_range", "slope_range"]
        assert list(f.labels).count("start") == 1 and f.labels[0] == "end" and f.labels[-1] == "end"
        assert np.all(np.diff(f.arclength) > 0) and np.all(np.diff(f.slope) > 0)
        assert np.all(f.residual < 1e-9) and np.all(f.upright)
        assert f.state.shape == (len(f), 6) and f.eigenvalues.shape == (len(f), 6)
        assert f.bifurcations == ()


def test_pseudo_arclength_and_natural_parameter_trace_the_same_curve(model, short_form):
    """Two correctors (the hyperplane along the tangent vs. the slope held fixed) on a stretch without
    folds: every point of one lies on the other, to the interpolation error of the other's points."""
    arc = short_form["long"]
    nat = continue_family(model, LONG, (0.045, 0.06), slope=0.05, name="long", method="natural")
    assert [e.reason for e in nat.ends] == [EndReason.SLOPE_RANGE, EndReason.SLOPE_RANGE]
    assert not np.array_equal(nat.slope, arc.slope)  # different points...
    for f, g in ((arc, nat), (nat, arc)):
        for s, x in zip(f.slope[1:-1], f.state[1:-1]):
            assert np.max(np.abs(g.state_at(s) - x)) < 1e-6  # ...of one curve
    # and stopping on a target, both land on the same fixed point
    a = follow(model, LONG, 0.05, 0.0585)
    b = follow(model, LONG, 0.05, 0.0585, method="natural")
    assert np.max(np.abs(a.state - b.state)) < 1e-9


def test_a_point_resolved_from_scratch_by_newton_agrees_to_1e_8(model, short_form):
    f = short_form["long"]
    i = len(f) // 2 + 1
    assert f.labels[i] == ""
    guess = f.state[i] + np.array([2e-3, -2e-3, 1e-3, -3e-3, 2e-3, 1e-3])  # on the section still
    x = newton_fixed_point(model, guess, float(f.slope[i]))
    assert np.max(np.abs(x - f.state[i])) < 1e-8


def test_start_point_matches_analyze_gait(model, short_form):
    f = short_form["long"]
    i = list(f.labels).index("start")
    g = analyze_orbit(model, f.state[i], 0.05)
    assert f.period[i] == pytest.approx(g.period, abs=1e-9)
    assert f.step_length[i] == pytest.approx(g.step_length, abs=1e-9)
    assert f.cost_of_transport[i] == pytest.approx(g.cost_of_transport, abs=1e-9)
    assert np.allclose(f.eigenvalues[i], g.eigenvalues, rtol=1e-5, atol=1e-6)
    assert f.retraction[i] == g.retraction.present and f.retraction_angle[i] == pytest.approx(
        g.retraction.angle
    )
    assert f.max_abs_eigenvalue[i] == pytest.approx(68.89246, abs=5e-5)  # the paper's 68.89246


def test_paper_trends_short_form(short_form):
    L, S = short_form["long"], short_form["short"]
    assert np.all(np.diff(L.period) > 0) and np.all(np.diff(S.period) < 0)
    assert np.all(np.diff(L.step_length) > 0) and np.all(np.diff(S.step_length) > 0)
    grid = np.linspace(0.045, 0.06, 7)
    ll, ls = np.interp(grid, L.slope, L.step_length), np.interp(grid, S.slope, S.step_length)
    assert np.all(ll > ls) and np.all((ll - ls) / ls < 0.10)
    assert not L.stable.any() and not S.stable.any()
    assert L.retraction.all() and not S.retraction.any()


def test_family_is_immutable(short_form):
    f = short_form["short"]
    with pytest.raises(ValueError):
        f.period[0] = 1.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        f.name = "x"
    d = f.to_dict()
    assert d["n_points"] == len(f) and len(d["points"]) == len(f)


def test_state_at_interpolates_the_main_branch(model, short_form):
    f = short_form["long"]
    assert f.exists_at(0.052) and not f.exists_at(0.07)
    x = newton_fixed_point(model, f.state_at(0.052), 0.052)
    assert np.max(np.abs(f.state_at(0.052) - x)) < 1e-4
    with pytest.raises(ParameterError):
        f.state_at(0.07)


def test_flip_located_with_its_period2_gait(model):
    f = continue_family(model, LONG_0785, (0.0785, 0.0805), slope=0.0785, name="long")
    flips = [b for b in f.bifurcations if b.kind == "flip"]
    assert len(flips) == 1
    b = flips[0]
    assert (
        b.kind == BifurcationKind.FLIP
        and b.located
        and b.slope == pytest.approx(0.079484, abs=2e-5)
    )
    assert abs(b.critical - (-1.0)) < 1e-4
    assert f.labels[b.index] == "flip" and f.slope[b.index] == b.slope
    # a period-2 gait branches off: a fixed point of S o S that is not one of S, unstable
    assert len(b.doubled) == 1
    p2 = b.doubled[0]
    assert p2.k == 2 and abs(p2.slope - b.slope) < 1e-3 and p2.residual < 1e-8
    assert np.linalg.norm(p2.states[0] - p2.states[1]) > 1e-4
    assert not p2.stable and p2.times[0] != pytest.approx(p2.times[1], abs=1e-6)
    # and the period-k solver finds it again from a perturbed state (near the flip the orbit's critical
    # multiplier is ~0.97, so S o S - I is nearly singular and Newton's basin is ~1e-6 wide)
    again = periodic_orbit(model, p2.states[0] + 1e-6, p2.slope, 2, tol=1e-8)
    assert np.max(np.abs(again.states[0] - p2.states[0])) < 1e-8
    s = summarize_families([f])
    assert s.claims["no_multi_period_gait"]["holds"] is False


def test_hanging_torso_fixed_points_are_labelled_and_kept_apart(model, short_form):
    guess = np.array([-0.18, 0.28, math.pi + 0.03, 1.2, 0.62, 0.84])
    x = newton_fixed_point(model, guess, 0.05)
    assert not model.is_upright(x) and abs(x[2] - math.pi) < 0.1
    h = continue_family(model, x, (0.0495, 0.0505), slope=0.05, name="hanging", doubling=False)
    assert h.kind == "hanging" and not h.upright.any()
    s = summarize_families([short_form["long"], short_form["short"], h], trend_range=(0.046, 0.059))
    assert s.claims["two_unstable_families"]["holds"] is True
    assert "hanging" in s.text
    assert s.claims["no_stable_gait"]["holds"] is True and s.claims["trends"]["holds"] is True


def test_fixed_point_search_labels_the_hanging_ones(model):
    found = scan_gaits(
        model, 0.05, flipped_seeds(model, 0.05, "th3", 24), upright_only=False, max_gaits=None
    )
    hanging = [f for f in found if not f.upright]
    assert hanging and all(
        abs(math.remainder(f.state[2], 2 * math.pi)) > math.pi / 2 for f in hanging
    )
    with pytest.raises(ParameterError):
        flipped_seeds(model, 0.05, "th9")


def test_follow_is_deterministic_and_stops_on_target(model):
    a = follow(model, LONG, 0.05, 0.053)
    b = follow(model, LONG, 0.05, 0.053)
    assert a.slope == 0.053 and np.array_equal(a.state, b.state) and a.period == b.period
    assert a.residual < 1e-9 and not a.stable


def test_bad_input(model):
    with pytest.raises(ParameterError):
        continue_family(model, LONG, (0.1, 0.05), slope=0.05)
    with pytest.raises(ParameterError):
        continue_family(model, LONG, (0.06, 0.1), slope=0.05)
    with pytest.raises(ParameterError):
        continue_family(model, LONG, (0.04, 0.06))  # a state needs its slope
    with pytest.raises(GaitNotFoundError):
        continue_family(model, np.array([-0.3, 0.4, 0.0, 0.0, 0.0, 0.0]), (0.04, 0.06), slope=0.05)


@pytest.mark.parametrize("dummy", [0], ids=["full-range"])
@pytest.mark.slow
@pytest.mark.skipif(not FULL, reason="slow: runs with BIPEDLAB_FULL=1")
def test_full_families_and_the_papers_claims(model, dummy):
    fams = model_families(model, (0.005, 0.3), starts={"long": LONG, "short": SHORT})
    L, S = fams["long"], fams["short"]
    for f in (L, S):  # both families span the whole range, with no fold
        assert f.slope_extent == pytest.approx((0.005, 0.3), abs=1e-12)
        assert [e.reason for e in f.ends] == ["slope_range", "slope_range"]
        assert not any(b.kind == "fold" for b in f.bifurcations) and not f.stable.any()
    assert [b.kind for b in L.bifurcations] == ["flip"] and S.bifurcations == ()
    assert (
        L.bifurcations[0].slope == pytest.approx(0.079484, abs=2e-5) and L.bifurcations[0].doubled
    )
    s = summarize_families(fams)
    assert s.claims["two_unstable_families"]["holds"] and s.claims["no_stable_gait"]["holds"]
    assert s.claims["trends"]["holds"], s.claims["trends"]
    assert not s.claims["no_multi_period_gait"]["holds"]
    # the paper's trends over 0.01..0.15 rad
    grid = np.linspace(0.01, 0.15, 29)
    pl, ps = np.interp(grid, L.slope, L.period), np.interp(grid, S.slope, S.period)
    ll, ls = np.interp(grid, L.slope, L.step_length), np.interp(grid, S.slope, S.step_length)
    assert np.all(np.diff(pl) > 0) and np.all(np.diff(ps) < 0)
    assert np.all(np.diff(ll) > 0) and np.all(np.diff(ls) > 0)
    assert np.all(ll > ls) and np.all((ll - ls) / ls < 0.10)
    assert np.interp(0.10, L.slope, L.period) == pytest.approx(0.7589, abs=1e-4)
    assert np.interp(0.10, S.slope, S.period) == pytest.approx(0.5367, abs=1e-4)


@pytest.mark.parametrize("name", ["simplest", "compass"])
def test_other_walker_models_work_unchanged(name):
    m = load_model(name)
    s0 = m.reference_slope
    fams = model_families(m, (s0 - 0.002, s0 + 0.002), doubling=False)
    assert set(fams) == {"long", "short"}
    for f in fams.values():
        assert f.kind == "upright" and f.upright.all() and len(f) >= 3
        assert f.state.shape[1] == m.n_x and [e.reason for e in f.ends] == [
            "slope_range",
            "slope_range",
        ]
    assert summarize_families(fams).text


def test_simplest_walker_period_doubling_at_the_known_slope():
    """Garcia et al. (1998): the simplest walker's long-period gait period-doubles at gamma ~ 0.0151,
    to a stable period-2 gait; an independent check of the flip location and branch switching."""
    m = load_model("simplest")
    fams = model_families(m, (0.009, 0.0165), gaits=("long",))
    (b,) = [b for b in fams["long"].bifurcations if b.kind == "flip"]
    assert b.slope == pytest.approx(0.0151, abs=2e-4) and abs(b.critical + 1) < 1e-4
    assert b.doubled and b.doubled[0].stable and b.doubled[0].slope > b.slope
    assert fams["long"].stable[fams["long"].slope < b.slope - 1e-4].all()


class _Toy(ZeroCurve):
    """An analytic ``G(z, slope)`` (two unknowns): detection and location of folds, flips and
    Neimark-Sacker points where the answer is known exactly."""

    def __init__(self, G):
        super().__init__(2, tol=1e-12)
        self.G = G


def _toy_trace(G, y0, lo, hi):
    curve = _Toy(G)
    start = curve.point(np.asarray(y0, dtype=float), 0.0, None, +1.0)
    return trace_curve(
        curve,
        start,
        lo,
        hi,
        max_slope_step=0.005,
        max_step=0.05,
        initial_step=0.01,
        min_step=1e-7,
        max_points=2000,
    )


def test_fold_is_passed_detected_and_located():
    # z0^2 + slope = 0.1: a fold at slope 0.1 (the eigenvalue 1 + 2 z0 of I + dG/dz passes +1)
    pts, end = _toy_trace(
        lambda y: np.array([y[0] ** 2 + y[2] - 0.1, y[1] - 0.5 * y[0]]),
        [math.sqrt(0.05), 0.5 * math.sqrt(0.05), 0.05],
        0.01,
        0.2,
    )
    folds = [p for p in pts if p.label == BifurcationKind.FOLD]
    assert len(folds) == 1 and folds[0].located and folds[0].y[2] == pytest.approx(0.1, abs=1e-9)
    assert (
        end.reason == EndReason.SLOPE_RANGE and end.folds == 1 and end.slope == pytest.approx(0.01)
    )
    assert pts[-1].y[0] < 0  # followed round the turning point onto the other branch
    assert all(isinstance(p, CurvePoint) for p in pts) and np.all(np.diff([p.s for p in pts]) > 0)


def test_natural_parameter_stepping_stops_at_the_fold():
    curve = _Toy(lambda y: np.array([y[0] ** 2 + y[2] - 0.1, y[1] - 0.5 * y[0]]))
    start = curve.point(np.array([math.sqrt(0.05), 0.5 * math.sqrt(0.05), 0.05]), 0.0, None, +1.0)
    pts, end = trace_curve(curve, start, 0.01, 0.2, method="natural", min_step=1e-7)
    assert end.reason == EndReason.CORRECTOR_FAILED and end.slope == pytest.approx(0.1, abs=1e-3)
    assert end.folds == 0 and all(p.y[0] > 0 for p in pts)  # never round the turning point


def test_flip_and_neimark_sacker_are_located():
    # trivial branch z = 0; multiplier a(s) = -1 - 10 (s - 0.1): through -1 at s = 0.1
    pts, _ = _toy_trace(
        lambda y: np.array([(-2.0 - 10 * (y[2] - 0.1)) * y[0], -0.5 * y[1]]),
        [0.0, 0.0, 0.05],
        0.01,
        0.2,
    )
    (flip,) = [p for p in pts if p.label == BifurcationKind.FLIP]
    assert flip.y[2] == pytest.approx(0.1, abs=1e-8)
    assert flip.bracket[0] <= 0.1 + 1e-8 and flip.bracket[1] >= 0.1 - 1e-8 and flip.unstable_above

    # a rotation by 1 rad scaled by r(s) = 0.5 + 5 s: a complex pair through the unit circle at s = 0.1
    def G(y):
        r, c, s = 0.5 + 5 * y[2], math.cos(1.0), math.sin(1.0)
        A = r * np.array([[c, -s], [s, c]])
        return (A - np.eye(2)) @ y[:2]

    pts, _ = _toy_trace(G, [0.0, 0.0, 0.05], 0.01, 0.2)
    (ns,) = [p for p in pts if p.label == BifurcationKind.NEIMARK_SACKER]
    assert ns.y[2] == pytest.approx(0.1, abs=1e-8)


def test_default_family_range_is_the_specs_or_the_library_one_fitted_to_the_walker():
    from bipedlab.passive.analysis.continuation import default_slope_range
    from bipedlab.passive.analysis.gaits import family_slope_range
    from bipedlab.passive.models import WalkerModel, parse_spec
    from bipedlab.passive.models.spec import shipped_spec

    assert default_slope_range(TorsoWalker()) == (0.005, 0.3)
    assert default_slope_range(load_model("simplest")) == (0.005, pytest.approx(0.0999))
    text = shipped_spec("compass").read_text()
    text = text.replace("time_limit = 5.0\n", "time_limit = 5.0\nfamily_slopes = [0.03, 0.2]\n")
    assert default_slope_range(WalkerModel(parse_spec(text, "c.toml"))) == (0.03, 0.2)
    with pytest.raises(ParameterError, match="slope_range.*around the reference slope 0.05"):
        family_slope_range(TorsoWalker(), (0.06, 0.1))
