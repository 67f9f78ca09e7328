"""Gait families by pseudo-arclength continuation: points, bifurcations, period-2 gaits, claims."""

import dataclasses
import math
import os

import numpy as np
import pytest

from bipedlab.errors import GaitNotFoundError, ParameterError
from bipedlab.passive.analysis.continuation import (Family, continue_family, find_period2, fixed_points, flipped_seeds,
                                           follow, model_families, summarize_families)
from bipedlab.passive.analysis.gaits import analyze_gait, newton_fixed_point
from bipedlab.passive.models.torso import TorsoWalker

FULL = os.environ.get("BIPEDLAB_FULL") == "1"
slow = [pytest.mark.slow, pytest.mark.skipif(not FULL, reason="slow: runs with BIPEDLAB_FULL=1")]

# fixed points at 0.05 rad (the paper's typical gait and the short-period one)
LONG = np.array([-0.19696976467079452, 0.29696976467079456, -0.037919878171581024, 1.0619490384040735,
                 0.35413485318004817, -0.6045017488998072])
SHORT = np.array([-0.1917635360331305, 0.29176353603313054, -0.018297120491577716, 1.182005965673976,
                  0.614762668847947, -0.5947726235381827])
# the long family at 0.0785 rad, just below its flip (from a continuation from 0.05)
LONG_0785 = np.array([-0.20993380116846805, 0.3668665884362566, -0.05455528939013425, 1.1228533778861238,
                      0.0911563062033507, -0.5500207579509347])


@pytest.fixture(scope="module")
def model():
    return TorsoWalker()


@pytest.fixture(scope="module")
def short_form(model):
    """Both families over 0.045..0.06 rad (a few points each)."""
    return {"long": continue_family(model, LONG, (0.045, 0.06), slope=0.05, name="long"),
            "short": continue_family(model, SHORT, (0.045, 0.06), slope=0.05, name="short")}


def test_family_covers_the_range_with_labelled_ends(short_form):
    for f in short_form.values():
        assert isinstance(f, Family) and f.kind == "upright"
        assert f.slope[0] == pytest.approx(0.045, abs=1e-12) and f.slope[-1] == pytest.approx(0.06, abs=1e-12)
        assert [e.reason for e in f.ends] == ["slope_range", "slope_range"]
        assert list(f.labels).count("start") == 1 and f.labels[0] == "end" and f.labels[-1] == "end"
        assert np.all(np.diff(f.arclength) > 0) and np.all(np.diff(f.slope) > 0)
        assert np.all(f.residual < 1e-9) and np.all(f.upright)
        assert f.state.shape == (len(f), 6) and f.eigenvalues.shape == (len(f), 6)
        assert f.bifurcations == ()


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
    g = analyze_gait(model, f.state[i], 0.05)
    assert f.period[i] == pytest.approx(g.period, abs=1e-9)
    assert f.step_length[i] == pytest.approx(g.step_length, abs=1e-9)
    assert f.cost_of_transport[i] == pytest.approx(g.cost_of_transport, abs=1e-9)
    assert np.allclose(f.eigenvalues[i], g.eigenvalues, rtol=1e-5, atol=1e-6)
    assert f.retraction[i] == g.retraction.present and f.retraction_angle[i] == pytest.approx(g.retraction.angle)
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
    assert b.located and b.slope == pytest.approx(0.079484, abs=2e-5)
    assert abs(b.critical - (-1.0)) < 1e-4
    assert f.labels[b.index] == "flip" and f.slope[b.index] == b.slope
    # a period-2 gait branches off: a fixed point of S o S that is not one of S, unstable
    assert len(b.period2) == 1
    p2 = b.period2[0]
    assert abs(p2.slope - b.slope) < 1e-3 and p2.residual < 1e-8
    assert np.linalg.norm(p2.states[0] - p2.states[1]) > 1e-4
    assert not p2.stable and p2.periods[0] != pytest.approx(p2.periods[1], abs=1e-6)
    # and the standalone search finds it again from its own state
    again = find_period2(model, p2.states[0] + 1e-5, p2.slope)
    # near the flip S o S - I is nearly singular (eigenvalue ~ -0.02): states agree to ~1e-6
    assert np.max(np.abs(again.states[0] - p2.states[0])) < 1e-5
    s = summarize_families([f])
    assert s.claims["no_multi_period_gait"]["holds"] is False


def test_hanging_torso_fixed_points_are_labelled_and_kept_apart(model, short_form):
    guess = np.array([-0.18, 0.28, math.pi + 0.03, 1.2, 0.62, 0.84])
    x = newton_fixed_point(model, guess, 0.05)
    assert not model.is_upright(x) and abs(x[2] - math.pi) < 0.1
    h = continue_family(model, x, (0.0495, 0.0505), slope=0.05, name="hanging", period2=False)
    assert h.kind == "hanging" and not h.upright.any()
    s = summarize_families([short_form["long"], short_form["short"], h], trend_range=(0.046, 0.059))
    assert s.claims["two_unstable_families"]["holds"] is True
    assert "hanging" in s.text
    assert s.claims["no_stable_gait"]["holds"] is True and s.claims["trends"]["holds"] is True


def test_fixed_point_search_labels_the_hanging_ones(model):
    found = fixed_points(model, 0.05, flipped_seeds(model, 0.05, "th3", 24))
    hanging = [f for f in found if not f.upright]
    assert hanging and all(abs(math.remainder(f.state[2], 2 * math.pi)) > math.pi / 2 for f in hanging)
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
    assert L.bifurcations[0].slope == pytest.approx(0.079484, abs=2e-5) and L.bifurcations[0].period2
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
    models = pytest.importorskip("bipedlab.passive.models.registry")
    m = models.get_model(name)
    s0 = m.reference_slope
    fams = model_families(m, (s0 - 0.002, s0 + 0.002), period2=False)
    assert set(fams) == {"long", "short"}
    for f in fams.values():
        assert f.kind == "upright" and f.upright.all() and len(f) >= 3
        assert f.state.shape[1] == m.n_x and [e.reason for e in f.ends] == ["slope_range", "slope_range"]
    assert summarize_families(fams).text


def test_simplest_walker_period_doubling_at_the_known_slope():
    """Garcia et al. (1998): the simplest walker's long-period gait period-doubles at gamma ~ 0.0151,
    to a stable period-2 gait; an independent check of the flip location and branch switching."""
    models = pytest.importorskip("bipedlab.passive.models.registry")
    m = models.get_model("simplest")
    fams = model_families(m, (0.009, 0.0165), gaits=("long",))
    (b,) = [b for b in fams["long"].bifurcations if b.kind == "flip"]
    assert b.slope == pytest.approx(0.0151, abs=2e-4) and abs(b.critical + 1) < 1e-4
    assert b.period2 and b.period2[0].stable and b.period2[0].slope > b.slope
    assert fams["long"].stable[fams["long"].slope < b.slope - 1e-4].all()


class _ToyTracer:
    """The continuation numerics on an analytic ``G(z, slope)``: checks detection and location of
    folds, flips and Neimark-Sacker points where the answer is known exactly."""

    def __new__(cls, G):
        from bipedlab.passive.analysis import continuation as C

        class Toy(C._Tracer):
            def __init__(self):
                self.model, self.tol, self.backend, self.h = None, 1e-12, None, 1e-6
                self.n = 2
                self.P = np.eye(2)

            def G(self, y):
                return G(y)

            def properties(self, pt):
                pt.props = pt.props or {"upright": True, "slope": float(pt.y[-1])}
                return pt.props

        return Toy()


def _toy_trace(G, y0, lo, hi):
    from bipedlab.passive.analysis import continuation as C

    tr = _ToyTracer(G)
    p0 = tr.point(np.asarray(y0, dtype=float), 0.0, None, +1.0)
    pts, end = C._trace(tr, p0, lo, hi, "upright", 0.005, 0.05, 0.01, 1e-7, 2000, True, None, "up",
                        p0.y)
    return pts, end


def test_fold_is_passed_detected_and_located():
    # z0^2 + slope = 0.1: a fold at slope 0.1 (the eigenvalue 1 + 2 z0 of I + dG/dz passes +1)
    pts, end = _toy_trace(lambda y: np.array([y[0] ** 2 + y[2] - 0.1, y[1] - 0.5 * y[0]]),
                          [math.sqrt(0.05), 0.5 * math.sqrt(0.05), 0.05], 0.01, 0.2)
    folds = [p for p in pts if p.label == "fold"]
    assert len(folds) == 1 and folds[0].y[2] == pytest.approx(0.1, abs=1e-9)
    assert end.reason == "slope_range" and end.folds == 1 and end.slope == pytest.approx(0.01)
    assert pts[-1].y[0] < 0  # followed round the turning point onto the other branch


def test_flip_and_neimark_sacker_are_located():
    # trivial branch z = 0; multiplier a(s) = -1 - 10 (s - 0.1): through -1 at s = 0.1
    pts, _ = _toy_trace(lambda y: np.array([(-2.0 - 10 * (y[2] - 0.1)) * y[0], -0.5 * y[1]]),
                        [0.0, 0.0, 0.05], 0.01, 0.2)
    (flip,) = [p for p in pts if p.label == "flip"]
    assert flip.y[2] == pytest.approx(0.1, abs=1e-8)

    # a rotation by 1 rad scaled by r(s) = 0.5 + 5 s: a complex pair through the unit circle at s = 0.1
    def G(y):
        r, c, s = 0.5 + 5 * y[2], math.cos(1.0), math.sin(1.0)
        A = r * np.array([[c, -s], [s, c]])
        return (A - np.eye(2)) @ y[:2]

    pts, _ = _toy_trace(G, [0.0, 0.0, 0.05], 0.01, 0.2)
    (ns,) = [p for p in pts if p.label == "neimark_sacker"]
    assert ns.y[2] == pytest.approx(0.1, abs=1e-8)
