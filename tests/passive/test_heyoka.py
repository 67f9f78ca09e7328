"""The heyoka backend against the scipy reference (solve_ivp DOP853 at rtol = atol = 1e-12)."""

import os
import subprocess
import sys

import numpy as np
import pytest

from bipedlab.errors import ParameterError
from bipedlab.passive.analysis.gaits import newton_fixed_point
from bipedlab.passive.dynamics import (
    Fall,
    StepResult,
    fall_reasons,
    get_backend,
    simulate,
    step_jacobian,
    step_map,
    walk_batch,
)
from bipedlab.passive.models import TorsoWalker, WalkerModel, load_model

PAPER_STATE = np.array([-0.19697, 0.29697, -0.03792, 1.06195, 0.35413, -0.60450])
PAPER_GAIN = np.array([-45.03174, 5.17955, 35.86010, -6.32360, 0.67410, 6.00108])
GAIT_GUESS = {
    "torso": (PAPER_STATE, 0.05),
    "compass": (np.array([-0.2187, 0.3234, 1.0940, 0.3786]), 0.0523599),
    "simplest": (np.array([0.19, 0.38, -0.19, -0.01]), 0.009),
}

pytestmark = pytest.mark.skipif(
    os.environ.get("BIPEDLAB_BACKEND") == "scipy",
    reason="BIPEDLAB_BACKEND=scipy switches heyoka off",
)


@pytest.fixture(scope="module")
def model():
    return TorsoWalker()


def test_heyoka_is_the_default_backend():
    assert get_backend(None).name == "heyoka"
    assert get_backend("scipy").name == "scipy"
    with pytest.raises(ParameterError, match="backend"):
        get_backend("euler")


def _gait(name):
    m = load_model(name)
    if name == "compass":
        from bipedlab.passive.analysis.gaits import scan_gaits

        x, slope = scan_gaits(m, GAIT_GUESS[name][1])[0].state, GAIT_GUESS[name][1]
    elif name == "simplest":
        from bipedlab.passive.analysis.gaits import find_gait

        slope = GAIT_GUESS[name][1]
        x = find_gait(m, slope).state
    else:
        x, slope = newton_fixed_point(m, PAPER_STATE, 0.05), 0.05
    return m, x, slope


@pytest.mark.parametrize("name", ["torso", "compass", "simplest"])
def test_one_step_from_100_states_near_each_gait_agrees_with_scipy(name):
    """heyoka at 1e-10 vs scipy at 1e-12: <= 1e-9 after one step (post-impact state and time)."""
    m, x_star, slope = _gait(name)
    V = m.section_basis()
    rng = np.random.default_rng(17)
    X = np.array([x_star + V @ rng.normal(scale=1e-3, size=m.n_x - 1) for _ in range(100)])
    worst = 0.0
    for x in X:
        got = step_map(m, x, slope, rtol=1e-10, atol=1e-10, backend="heyoka")
        ref = step_map(m, x, slope, rtol=1e-12, atol=1e-12, backend="scipy")
        assert got.fell == ref.fell
        if got.fell:
            assert got.reason == ref.reason
            continue
        worst = max(
            worst,
            float(np.max(np.abs(got.x - ref.x))),
            abs(got.time - ref.time),
            abs(got.energy_loss - ref.energy_loss) / max(1.0, m.total_mass()),
            abs(got.step_length - ref.step_length),
        )
    assert worst <= 1e-9
    # the batch gives the same steps as the scalar integrator, to integration accuracy
    w = walk_batch(m, X, slope, 1)
    for i in range(0, 100, 9):
        r = step_map(m, X[i], slope)
        if not r.fell:
            np.testing.assert_allclose(w.x[i], r.x, rtol=0, atol=1e-9)


def test_heel_strike_lands_on_the_guard_and_the_jump_is_the_models(model):
    got = step_map(model, PAPER_STATE, 0.05)
    assert isinstance(got, StepResult)
    assert abs(got.x_minus[0] + got.x_minus[1] - 0.1) < 1e-13
    np.testing.assert_allclose(got.x, model.impact(got.x_minus), rtol=0, atol=1e-12)
    loss = model.energy(got.x_minus)[0] - model.energy(got.x)[0]
    assert got.energy_loss == pytest.approx(loss, abs=1e-11)
    assert got.step_length == pytest.approx(model.step_length(got.x_minus), abs=1e-13)


def test_dense_trajectory_has_the_scipy_layout_and_values(model):
    ref = step_map(model, PAPER_STATE, 0.05, dense=True, backend="scipy").trajectory
    got = step_map(model, PAPER_STATE, 0.05, dense=True).trajectory
    assert got.t.shape == ref.t.shape and got.x.shape == ref.x.shape
    np.testing.assert_allclose(got.t, ref.t, rtol=0, atol=1e-10)
    np.testing.assert_allclose(got.x, ref.x, rtol=0, atol=1e-8)
    assert [n for n, _ in got.events] == ["mid_stance", "heel_strike"]
    i = int(np.searchsorted(got.t, got.events[0][1]))
    assert got.t[i] == got.events[0][1] and abs(got.x[i, 0] - got.x[i, 1]) < 1e-12


@pytest.mark.parametrize(
    "x", [np.array([-0.2, 0.3, 0.0, 0.2, 0.0, 0.0]), np.array([-0.2, 0.3, 0.3, 1.0, 0.0, 3.0])]
)
def test_falls_agree_with_scipy(model, x):
    ref = step_map(model, x, 0.05, backend="scipy")
    got = step_map(model, x, 0.05, dense=True)
    assert isinstance(ref, Fall) and isinstance(got, Fall)
    assert got.reason == ref.reason
    assert got.time == pytest.approx(ref.time, abs=1e-8)
    np.testing.assert_allclose(got.x, ref.x, rtol=0, atol=1e-7)
    assert got.trajectory.t[-1] == got.time


def test_no_heel_strike_within_t_max_is_a_fall(model):
    got = step_map(model, PAPER_STATE, 0.05, t_max=0.5)
    ref = step_map(model, PAPER_STATE, 0.05, t_max=0.5, backend="scipy")
    assert got.fell and got.reason == ref.reason == "no_heel_strike"
    assert got.time == 0.5
    np.testing.assert_allclose(got.x, ref.x, rtol=0, atol=1e-9)


def test_walk_batch_is_bit_identical_for_any_thread_count(model):
    rng = np.random.default_rng(3)
    X = PAPER_STATE + rng.normal(scale=2e-3, size=(37, 6)) * [0, 0, 1, 1, 1, 1]
    X = np.vstack([X, [-0.2, 0.3, 0.3, 1.0, 0.0, 3.0]])
    a = walk_batch(model, X, 0.05, 4, gain=PAPER_GAIN, x_ref=PAPER_STATE, threads=1)
    b = walk_batch(model, X, 0.05, 4, gain=PAPER_GAIN, x_ref=PAPER_STATE, threads=2)
    c = walk_batch(model, X, 0.05, 4, gain=PAPER_GAIN, x_ref=PAPER_STATE, threads=3)
    for w in (b, c):
        assert np.array_equal(w.x, a.x) and np.array_equal(w.time, a.time)
        assert np.array_equal(w.steps, a.steps) and np.array_equal(w.codes, a.codes)
    assert a.reasons == fall_reasons(model)
    assert a.codes[-1] != 0 and a.steps[-1] == 0  # the thrown-forward torso falls in the first step


def test_a_row_walks_the_same_alone_as_among_rows_that_fall_and_refill_its_lane(model):
    # 150 rows: more than one chunk of lanes, so lanes freed by early falls take later rows
    rng = np.random.default_rng(5)
    X = PAPER_STATE + rng.normal(scale=3e-2, size=(150, 6)) * [0, 0, 1, 1, 1, 1]
    w = walk_batch(model, X, 0.05, 6, gain=PAPER_GAIN, x_ref=PAPER_STATE, threads=1)
    assert 0 < np.count_nonzero(w.codes) < len(X)  # some fall, some walk all six steps
    for i in [0, 1, 77, 149] + list(np.flatnonzero(w.codes)[:2]):
        one = walk_batch(model, X[i : i + 1], 0.05, 6, gain=PAPER_GAIN, x_ref=PAPER_STATE)
        assert one.steps[0] == w.steps[i] and one.codes[0] == w.codes[i]
        assert np.array_equal(one.x[0], w.x[i]) and one.time[0] == w.time[i]


def test_walk_batch_with_feedback_matches_simulate_on_scipy(model):
    x_ref = PAPER_STATE

    def controller(k, x):
        return float(-PAPER_GAIN @ (x - x_ref))

    X0 = np.vstack([PAPER_STATE + [0, 0, 1e-3, 0, 0, 0], PAPER_STATE + [0, 0, 0, 0, 0, 2e-3]])
    w = walk_batch(model, X0, 0.05, 3, gain=PAPER_GAIN, x_ref=x_ref)
    for i in range(2):
        ref = simulate(model, X0[i], 0.05, 3, controller=controller, backend="scipy")
        assert w.steps[i] == ref.steps_walked == 3 and w.codes[i] == 0
        np.testing.assert_allclose(w.x[i], ref.states[-1], rtol=0, atol=1e-7)
        assert w.time[i] == pytest.approx(sum(s.time for s in ref.steps), abs=1e-9)


def test_walk_batch_counts_steps_until_the_fall(model):
    x = PAPER_STATE + np.array([0, 0, 0, 1e-3, 0, 0])
    ref = simulate(model, x, 0.05, 40, backend="scipy")
    w = walk_batch(model, x[None, :], 0.05, 40)
    assert ref.fell and w.steps[0] == ref.steps_walked
    assert w.reasons[w.codes[0]] == ref.fall.reason


def test_parameters_are_runtime_values_of_one_compiled_integrator():
    from bipedlab.passive.dynamics._heyoka import get_compiled

    a, b = TorsoWalker(), TorsoWalker(m_u=8.0)
    assert get_compiled(a, 1e-10) is get_compiled(b, 1e-10)
    ra = step_map(a, PAPER_STATE, 0.05)
    rb = step_map(b, PAPER_STATE, 0.05)
    ref = step_map(b, PAPER_STATE, 0.05, backend="scipy")
    assert np.max(np.abs(ra.x - rb.x)) > 1e-3
    np.testing.assert_allclose(rb.x, ref.x, rtol=0, atol=1e-9)


def test_exact_jacobian_matches_the_scipy_reference(model):
    x = newton_fixed_point(model, PAPER_STATE, 0.05)
    ex = step_jacobian(model, x, 0.05)
    fd = step_jacobian(model, x, 0.05, backend="scipy")
    np.testing.assert_allclose(ex.A, fd.A, rtol=0, atol=2e-6 * np.max(np.abs(fd.A)))
    np.testing.assert_allclose(ex.B, fd.B, rtol=0, atol=1e-7)


def test_a_model_with_its_own_impact_keeps_it(model):
    class OwnImpact(WalkerModel):
        calls = 0

        def impact(self, x_minus):
            OwnImpact.calls += 1
            return super().impact(x_minus)

    m2 = OwnImpact(model.spec)
    r = step_map(m2, PAPER_STATE, 0.05)
    assert OwnImpact.calls == 1
    np.testing.assert_allclose(r.x, step_map(model, PAPER_STATE, 0.05).x, rtol=0, atol=1e-12)
    w = walk_batch(m2, PAPER_STATE[None, :], 0.05, 2)
    assert OwnImpact.calls == 3 and w.steps[0] == 2


def test_bad_batch_input_is_rejected(model):
    with pytest.raises(ParameterError, match="X0"):
        walk_batch(model, np.zeros((3, 5)), 0.05, 1)
    with pytest.raises(ParameterError, match="X0"):
        walk_batch(model, [[np.nan] * 6], 0.05, 1)
    with pytest.raises(ParameterError, match="U"):
        walk_batch(model, np.zeros((3, 6)), 0.05, 1, U=np.zeros((2, 1)))
    with pytest.raises(ParameterError, match="gain"):
        walk_batch(model, np.zeros((1, 6)), 0.05, 2, gain=np.zeros(5), x_ref=PAPER_STATE)
    with pytest.raises(ParameterError, match="x_ref"):
        walk_batch(model, np.zeros((1, 6)), 0.05, 2, gain=np.zeros(6))
    with pytest.raises(ParameterError, match="slope"):
        walk_batch(model, np.zeros((1, 6)), 0.7, 1)
    with pytest.raises(ParameterError, match="threads"):
        walk_batch(model, np.zeros((1, 6)), 0.05, 1, threads=0)


def _run(code: str, **env) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        timeout=300,
        env=os.environ | env,
    )


def test_a_new_process_loads_the_compiled_integrators_from_the_disk_cache(model, tmp_path):
    step_map(model, PAPER_STATE, 0.05)  # make sure the cache holds them
    code = (
        "import time, numpy as np\n"
        "from bipedlab.passive.dynamics import _heyoka as H, step_map\n"
        "from bipedlab.passive.models import TorsoWalker\n"
        "H.build_system = None  # a cache miss would need it\n"
        "t = time.perf_counter()\n"
        "r = step_map(TorsoWalker(), np.array([-0.19697, 0.29697, -0.03792, 1.06195, 0.35413,"
        " -0.6045]), 0.05)\n"
        "print(r.time, time.perf_counter() - t)\n"
    )
    out = _run(code)
    assert out.returncode == 0, out.stderr
    t_step, t_load = (float(v) for v in out.stdout.split())
    assert t_step == pytest.approx(step_map(model, PAPER_STATE, 0.05).time, abs=1e-12)
    assert t_load < 2.0


def test_bipedlab_backend_scipy_falls_back_with_a_one_line_notice():
    code = (
        "import numpy as np\n"
        "from bipedlab.passive.dynamics import get_backend, step_map\n"
        "from bipedlab.passive.models import TorsoWalker\n"
        "r = step_map(TorsoWalker(), np.array([-0.19697, 0.29697, -0.03792, 1.06195, 0.35413,"
        " -0.6045]), 0.05)\n"
        "step_map(TorsoWalker(), r.x, 0.05)\n"
        "print(get_backend().name, round(r.time, 3))\n"
    )
    out = _run(code, BIPEDLAB_BACKEND="scipy")
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["scipy", "0.718"]
    lines = [ln for ln in out.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and "heyoka.py" in lines[0] and "conda-forge" in lines[0]


def test_derivation_is_read_back_from_its_pickle(model, monkeypatch):
    import bipedlab.passive.models.derivation as derivation

    defn = model.definition()
    first = derivation.derive(defn)
    monkeypatch.setattr(derivation, "_DERIVED", {})

    def fail(defn):
        raise AssertionError("derived again although its pickle is on disk")

    monkeypatch.setattr(derivation, "_derive", fail)
    again = derivation.derive(defn)
    assert again.definition is defn and again.M == first.M and again.De == first.De
