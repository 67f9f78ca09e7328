"""Basins of attraction: grid states, agreement with scipy walks, resume after an interrupt, files."""

import numpy as np
import pytest

import bipedlab.passive.analysis.basins as B
from bipedlab.errors import ParameterError
from bipedlab.passive import paper000
from bipedlab.passive.analysis import newton_fixed_point
from bipedlab.passive.dynamics import simulate
from bipedlab.passive.models import TorsoWalker


@pytest.fixture(scope="module")
def model():
    return TorsoWalker()


@pytest.fixture(scope="module")
def x_star(model):
    return newton_fixed_point(model, paper000.STATE, 0.05, tol=1e-12)


def test_grid_states_perturb_the_plane_and_stay_on_the_section(model, x_star):
    spec = B.make_spec(model, 0.05, x_star, plane="th1,dth3", span="0.01,0.1", grid="3x5", steps=2)
    X = B.initial_states(model, spec, 0, spec.n_points)
    va, vb = spec.offsets()
    assert X.shape == (15, 6)
    np.testing.assert_allclose(X[:, 0] - x_star[0], np.repeat(va, 5), atol=1e-15)
    np.testing.assert_allclose(X[:, 5] - x_star[5], np.tile(vb, 3), atol=1e-15)
    np.testing.assert_allclose(X[:, 0] + X[:, 1], 0.1, atol=1e-15)  # th2 absorbed th1
    np.testing.assert_array_equal(X[:, [2, 3, 4]], np.tile(x_star[[2, 3, 4]], (15, 1)))
    # a tile's states are the same rows of the full grid
    np.testing.assert_array_equal(B.initial_states(model, spec, 4, 9), X[4:9])


def _robust_scipy_steps(model, x0, n, controller):
    """Steps walked by the scipy reference, or None when a 1e-9 nudge of the start changes it."""
    counts = set()
    for d in (0.0, 1e-9, -1e-9):
        w = simulate(
            model,
            x0 + np.array([0, 0, d, 0, 0, d]),
            0.05,
            n,
            controller=controller,
            backend="scipy",
            rtol=1e-9,
            atol=1e-9,
        )
        counts.add(w.steps_walked)
    return counts.pop() if len(counts) == 1 else None


def test_steps_survived_match_scipy_walks(model, x_star):
    res = B.basin(model, 0.05, x_star, plane="th3,dth3", span=(0.004, 0.04), grid=(3, 3), steps=6)
    X = B.initial_states(model, res.spec, 0, 9)
    checked = 0
    for k in range(9):
        ref = _robust_scipy_steps(model, X[k], 6, None)
        if ref is not None:
            assert res.steps.ravel()[k] == ref
            checked += 1
    assert checked >= 5
    assert not res.converged.any()  # the passive gait is unstable (|lambda| = 68.9)
    # off the centre (the centre is x* itself: how long it stays is the integrator's error times
    # 68.9 per step, ~6 steps at DOP853 1e-9, more on heyoka's Taylor method)
    assert np.delete(res.steps.ravel(), 4).max() < 6


def test_stabilized_points_converge_like_the_scipy_closed_loop(model, x_star):
    res = B.basin(
        model,
        0.05,
        x_star,
        plane="th3,dth3",
        span=(0.0005, 0.005),
        grid=(3, 2),
        steps=30,
        gain=paper000.GAIN,
        conv_tol=1e-6,
    )
    assert res.converged.all() and (res.steps == 30).all()
    X = B.initial_states(model, res.spec, 0, 6)

    def controller(k, x):
        return float(-paper000.GAIN @ (x - x_star))

    for k in (0, 5):
        w = simulate(
            model, X[k], 0.05, 30, controller=controller, backend="scipy", rtol=1e-9, atol=1e-9
        )
        assert not w.fell
        d_ref = np.max(np.abs(w.states[-1] - x_star))
        # both sit on their integration-error floor of the closed loop (DOP853 at rtol 1e-9:
        # ~7e-8; heyoka's Taylor method at tol 1e-9 lands closer, ~6e-10)
        assert res.distance.ravel()[k] <= 1.01 * d_ref + 1e-9


def test_interrupted_run_resumes_from_its_tiles_with_identical_results(model, x_star, tmp_path):
    kw = dict(plane="th3,dth3", span=(0.01, 0.1), grid=(6, 5), steps=4, tile_size=7)
    full = B.basin(model, 0.05, x_star, **kw)
    out = tmp_path / "basin.npz"
    seen = []

    def stop_after_two(done, total):
        seen.append(done)
        if done == 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        B.basin(model, 0.05, x_star, out=out, on_tile=stop_after_two, **kw)
    tiles = sorted((tmp_path / "basin.npz.tiles").rglob("tile_*.npz"))
    assert len(tiles) == 2 and not out.exists()
    again = B.basin(model, 0.05, x_star, out=out, **kw)
    assert again.tiles_resumed == 2
    for name in ("steps", "codes", "distance", "converged"):
        assert np.array_equal(getattr(again, name), getattr(full, name)), name
    assert out.exists() and not (tmp_path / "basin.npz.tiles").exists()
    # a run with other settings does not pick up these tiles
    other = B.make_spec(model, 0.05, x_star, **(kw | {"steps": 5}))
    assert other.key() != again.spec.key()


def test_saved_basin_reads_back_to_the_same_values(model, x_star, tmp_path):
    res = B.basin(
        model,
        0.05,
        x_star,
        plane="th1,dth1",
        span="0.001,0.01",
        grid="4x3",
        steps=3,
        out=tmp_path / "b.npz",
    )
    back = B.load_basin(tmp_path / "b.npz")
    assert back.spec == res.spec and back.plane == ("th1", "dth1")
    for name in ("steps", "codes", "distance", "converged", "offsets_a", "offsets_b"):
        assert np.array_equal(getattr(back, name), getattr(res, name)), name
    from bipedlab.viz.passive_analysis import plot_basin

    png = plot_basin(back, tmp_path / "b.png", model)
    assert png.stat().st_size > 10_000
    import matplotlib.image

    assert matplotlib.image.imread(png).shape[2] in (3, 4)


@pytest.mark.parametrize(
    "kw, name",
    [
        ({"plane": "th4,dth3"}, "plane"),
        ({"plane": "th3,th3"}, "plane"),
        (
            {"plane": "th1,th2"},
            "plane",
        ),  # both on the section normal: nothing keeps th1 + th2 = 2 gamma
        ({"plane": "th3"}, "plane"),
        ({"grid": "40"}, "grid"),
        ({"grid": "0x5"}, "grid"),
        ({"grid": "4x5x6"}, "grid"),
        ({"span": "0.1,0.2,0.3"}, "span"),
        ({"span": "0.1,abc"}, "span"),
        ({"span": "-0.1,0.2"}, "span"),
        ({"steps": 0}, "steps"),
        ({"gain": [1.0, 2.0]}, "gain"),
    ],
)
def test_bad_input_is_a_parameter_error(model, x_star, kw, name):
    base = dict(plane="th3,dth3", span="0.01,0.1", grid="3x3", steps=2)
    with pytest.raises(ParameterError) as err:  # the library names its own keyword
        B.make_spec(model, 0.05, x_star, **(base | kw))
    assert err.value.name == name
