"""The period-doubling route to chaos (bipedlab.passive.analysis.bifurcation).

The flip slopes asserted are our computation (see tests/passive/test_simplest.py and test_compass.py
for what the papers print); the checks here are of the machinery: flips located to 1e-7, period-2 and
period-4 gaits that are fixed points of S^2, S^4 and not of S, the Feigenbaum-like shrinking of the
intervals, the attractor of long walks, the checkpoint and the figure.
"""

import numpy as np
import pytest

from bipedlab.errors import GaitNotFoundError, ParameterError
from bipedlab.passive.analysis import (
    attractor_diagram,
    bifurcation_diagram,
    cascade_slopes,
    continue_family,
    find_gait,
    period_doubled_orbit,
    period_doubling_cascade,
    periodic_orbit,
)
from bipedlab.passive.dynamics import step_map
from bipedlab.passive.models import CompassGait, SimplestWalker, TorsoWalker
from bipedlab.viz.passive_analysis import plot_bifurcation

# ours: period 1 -> 2, 2 -> 4, 4 -> 8 (rad)
SIMPLEST_FLIPS = (0.01508844, 0.01766938, 0.01816012)
COMPASS_FLIPS = (0.07663563, 0.08576647, 0.08748354)


@pytest.fixture(scope="module")
def simplest():
    return SimplestWalker()


@pytest.fixture(scope="module")
def cascade(simplest):
    return period_doubling_cascade(simplest, np.arange(0.0145, 0.01851, 0.0005), max_period=4)


def test_cascade_locates_three_flips_to_1e_7(cascade):
    assert [f.k for f in cascade.flips] == [1, 2, 4]
    for f, ref in zip(cascade.flips, SIMPLEST_FLIPS):
        assert f.located and f.bracket[1] - f.bracket[0] <= 1e-7
        assert f.slope == pytest.approx(ref, abs=1e-6)
        assert f.critical.real == pytest.approx(-1.0, abs=1e-3)
    s = [f.slope for f in cascade.flips]
    ratio = (s[1] - s[0]) / (s[2] - s[1])
    assert 4.0 < ratio < 6.5  # on the way to Feigenbaum's 4.669


def test_cascade_branches_are_genuine_period_2_and_4_gaits(cascade, simplest):
    periods = [b.k for b in cascade.branches]
    assert periods == [1, 2, 4]
    for br in cascade.branches[1:]:
        assert len(br.orbits) >= 2
        o = br.orbits[-1]
        # a fixed point of S^k ...
        x = o.states[0]
        for _ in range(o.k):
            x = step_map(simplest, x, o.slope).x
        assert np.linalg.norm(x - o.states[0]) < 1e-8
        # ... and not of S^(k/2)
        assert np.linalg.norm(o.states[o.k // 2] - o.states[0]) > 1e-3
        # born stable at the flip of the branch before, and the doubled branch starts past it
        assert br.orbits[0].stable
    b1, b2, b4 = cascade.branches
    assert b1.stable[b1.slopes < SIMPLEST_FLIPS[0]].all()
    assert not b1.stable[b1.slopes > SIMPLEST_FLIPS[0]].any()
    assert b2.slopes[0] > SIMPLEST_FLIPS[0] and b4.slopes[0] > SIMPLEST_FLIPS[1]
    assert b2.stable[b2.slopes < SIMPLEST_FLIPS[1]].all()


def test_period_doubled_orbit_from_a_flip(cascade, simplest):
    f = cascade.flips[0]
    o = period_doubled_orbit(simplest, f)
    assert o.k == 2 and o.stable and o.slope > f.slope
    assert o.residual < 1e-9
    with pytest.raises(GaitNotFoundError, match="period-1"):
        periodic_orbit(simplest, f.orbit.states[0], f.slope + 1e-4, 2)  # collapses to period 1


def test_attractor_of_long_walks_shows_the_cascade(simplest, tmp_path):
    slopes = [0.0140, 0.0160, 0.0179, 0.0187, 0.0196]
    d = attractor_diagram(simplest, slopes, n_transient=400, n_keep=32)
    distinct = d.distinct_values("period", decimals=5)
    assert list(distinct[:3]) == [1, 2, 4]
    assert distinct[3] > 8  # chaos
    assert d.fell[-1] and not d.fell[:-1].any()  # the walker falls beyond the chaotic range
    assert np.isnan(d.period[-1]).all()
    out = plot_bifurcation(d, None, tmp_path / "bif.png")
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_attractor_diagram_resumes_from_its_checkpoint(simplest, tmp_path):
    ck = tmp_path / "walks.npz"
    slopes = [0.0140, 0.0150, 0.0160, 0.0170]
    calls = []

    def interrupt(i, n):
        calls.append(i)
        if i == 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        attractor_diagram(
            simplest, slopes, n_transient=50, n_keep=8, checkpoint=ck, progress=interrupt
        )
    assert ck.exists()
    seen = []
    d = attractor_diagram(
        simplest,
        slopes,
        n_transient=50,
        n_keep=8,
        checkpoint=ck,
        progress=lambda i, n: seen.append(i),
    )
    assert seen[0] == 2  # the two finished slopes were not walked again
    fresh = attractor_diagram(simplest, slopes, n_transient=50, n_keep=8)
    np.testing.assert_array_equal(d.period, fresh.period)
    # a different run does not reuse it
    seen.clear()
    attractor_diagram(
        simplest,
        slopes[:2],
        n_transient=50,
        n_keep=8,
        checkpoint=ck,
        progress=lambda i, n: seen.append(i),
    )
    assert seen[0] == 0


def test_compass_cascade_over_a_coarse_grid():
    c = period_doubling_cascade(CompassGait(), np.arange(0.070, 0.0896, 0.0025), max_period=2)
    assert [f.k for f in c.flips] == [1, 2]
    for f, ref in zip(c.flips, COMPASS_FLIPS):
        assert f.slope == pytest.approx(ref, abs=1e-6)
    d = c.to_dict()
    assert d["model"] == "compass" and len(d["branches"]) == 2


@pytest.mark.slow
def test_compass_attractor_falls_after_chaos(tmp_path):
    m = CompassGait()
    c = period_doubling_cascade(m, np.arange(0.06, 0.0951, 0.0025), max_period=8)
    assert [f.k for f in c.flips] == [1, 2, 4, 8]
    np.testing.assert_allclose([f.slope for f in c.flips[:3]], COMPASS_FLIPS, atol=1e-6)
    d = attractor_diagram(m, np.arange(0.06, 0.095, 0.0005), n_transient=300, n_keep=64)
    first_fall = d.slopes[d.fell][0]
    assert 0.0900 < first_fall < 0.0920  # about 5.2 degrees
    assert (d.distinct_values("period")[(d.slopes > 0.0885) & (d.slopes < 0.0900)] > 8).all()
    plot_bifurcation(d, c, tmp_path / "compass.png")


def test_bad_arguments_are_parameter_errors(simplest):
    with pytest.raises(ParameterError, match="period"):
        periodic_orbit(simplest, np.zeros(4), 0.01, 0)
    with pytest.raises(ParameterError, match="keep"):
        attractor_diagram(simplest, [0.01], n_keep=0)
    with pytest.raises(ParameterError, match="slope"):
        attractor_diagram(simplest, [0.2])
    with pytest.raises(ParameterError, match="quantity"):
        plot_bifurcation(None, None, "x.png", quantity="speed")


def test_flips_agree_with_the_pseudo_arclength_continuation(simplest):
    """A whole family continued by pseudo-arclength steps finds the cascade's first flip too (the
    cascade brackets it between grid points of natural steps, the family between arclength steps)."""
    fam = continue_family(simplest, find_gait(simplest, 0.014), (0.013, 0.016), doubling=False)
    flips = [b.slope for b in fam.bifurcations if b.kind == "flip"]
    assert len(flips) == 1 and flips[0] == pytest.approx(SIMPLEST_FLIPS[0], abs=1e-6)


def test_default_grids_come_from_the_specs():
    np.testing.assert_allclose(cascade_slopes(CompassGait())[[0, -1]], [0.06, 0.095])
    assert cascade_slopes(SimplestWalker()).size == 151
    with pytest.raises(ParameterError, match="slopes.*the torso spec gives no cascade_slopes"):
        bifurcation_diagram(TorsoWalker())
    with pytest.raises(ParameterError, match="max_period"):
        bifurcation_diagram(CompassGait(), max_period=3)
    with pytest.raises(ParameterError, match="slope"):  # checked before any work
        bifurcation_diagram(CompassGait(), [0.05, 0.4])
