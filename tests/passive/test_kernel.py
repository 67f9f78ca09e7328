"""The compiled step-map kernel against the scipy reference (solve_ivp DOP853, rtol = atol = 1e-12)."""

import subprocess
import sys

import numpy as np
import pytest

from bipedlab.errors import ParameterError
from bipedlab.passive.dynamics import kernel as K
from bipedlab.passive.dynamics.hybrid import Fall, StepResult, simulate, step_map
from bipedlab.passive.models.torso import TorsoWalker

PAPER_STATE = np.array([-0.19697, 0.29697, -0.03792, 1.06195, 0.35413, -0.60450])
# post-impact states on the section th1 + th2 = 2 gamma (gamma = 0.05), with an input each
CASES = [
    (PAPER_STATE, 0.0),
    (PAPER_STATE + np.array([0.01, -0.01, 0.02, 0.03, -0.05, 0.1]), 0.0),
    (PAPER_STATE + np.array([-0.02, 0.02, -0.01, 0.02, 0.1, -0.2]), 0.3),
    (PAPER_STATE, -0.5),
]


@pytest.fixture(scope="module")
def model():
    return TorsoWalker()


def test_kernel_is_the_default_backend():
    import bipedlab.passive.dynamics.hybrid as hybrid

    assert hybrid._select_backend(None) is K._kernel_step


@pytest.mark.parametrize("x, u", CASES)
def test_step_agrees_with_solve_ivp_dop853(model, x, u):
    ref = step_map(model, x, 0.05, u, backend="scipy")
    got = step_map(model, x, 0.05, u, backend="kernel")
    assert isinstance(ref, StepResult) and isinstance(got, StepResult)
    np.testing.assert_allclose(got.x, ref.x, rtol=0, atol=1e-9)
    np.testing.assert_allclose(got.x_minus, ref.x_minus, rtol=0, atol=1e-9)
    assert got.time == pytest.approx(ref.time, abs=1e-11)
    assert got.step_length == pytest.approx(ref.step_length, abs=1e-11)
    assert got.energy_loss == pytest.approx(ref.energy_loss, abs=1e-9)
    # the heel strike is located on the guard to round-off, and the state lands on the section
    assert abs(got.x_minus[0] + got.x_minus[1] - 0.1) < 1e-13
    assert got.x[0] + got.x[1] == pytest.approx(0.1, abs=1e-13)


def test_energy_and_jump_match_the_python_model(model):
    got = step_map(model, PAPER_STATE, 0.05)
    np.testing.assert_allclose(got.x, model.impact(got.x_minus), rtol=0, atol=1e-13)
    loss = model.energy(got.x_minus)[0] - model.energy(got.x)[0]
    assert got.energy_loss == pytest.approx(loss, abs=1e-12)
    assert got.step_length == pytest.approx(model.step_length(got.x_minus), abs=1e-14)


def test_dense_trajectory_has_the_scipy_layout_and_values(model):
    ref = step_map(model, PAPER_STATE, 0.05, dense=True, backend="scipy").trajectory
    got = step_map(model, PAPER_STATE, 0.05, dense=True, backend="kernel").trajectory
    assert got.t.shape == ref.t.shape and got.x.shape == ref.x.shape
    np.testing.assert_allclose(got.t, ref.t, rtol=0, atol=1e-11)
    np.testing.assert_allclose(got.x, ref.x, rtol=0, atol=1e-9)
    assert [n for n, _ in got.events] == [n for n, _ in ref.events] == ["mid_stance", "heel_strike"]
    for (_, tg), (_, tr) in zip(got.events, ref.events):
        assert tg == pytest.approx(tr, abs=1e-12)
    # mid-stance located on its guard th1 = th2
    i = int(np.searchsorted(got.t, got.events[0][1]))
    assert got.t[i] == got.events[0][1] and abs(got.x[i, 0] - got.x[i, 1]) < 1e-13


@pytest.mark.parametrize("x, reason", [
    (np.array([-0.2, 0.3, 0.0, 0.2, 0.0, 0.0]), None),
    (np.array([-0.2, 0.3, 0.3, 1.0, 0.0, 3.0]), "torso_past_horizontal"),
])
def test_falls_agree_with_scipy(model, x, reason):
    ref = step_map(model, x, 0.05, backend="scipy")
    got = step_map(model, x, 0.05, backend="kernel", dense=True)
    assert isinstance(ref, Fall) and isinstance(got, Fall)
    assert got.reason == ref.reason and (reason is None or got.reason == reason)
    assert got.time == pytest.approx(ref.time, abs=1e-9)
    np.testing.assert_allclose(got.x, ref.x, rtol=0, atol=1e-8)
    assert got.trajectory.t[-1] == got.time


def test_no_heel_strike_within_t_max_is_a_fall(model):
    got = step_map(model, PAPER_STATE, 0.05, t_max=0.5, backend="kernel")
    ref = step_map(model, PAPER_STATE, 0.05, t_max=0.5, backend="scipy")
    assert got.fell and got.reason == ref.reason == "no_heel_strike"
    assert got.time == 0.5
    np.testing.assert_allclose(got.x, ref.x, rtol=0, atol=1e-10)


def test_batch_rows_equal_single_steps_bit_for_bit(model):
    X = np.array([x for x, _ in CASES] + [[-0.2, 0.3, 0.3, 1.0, 0.0, 3.0]])
    U = np.array([u for _, u in CASES] + [0.0])
    Xn, times, codes = K.step_map_batch(model, X, 0.05, U)
    reasons = K.fall_reasons(model)
    for i in range(len(X)):
        r = step_map(model, X[i], 0.05, U[i], backend="kernel")
        assert reasons[codes[i]] == ("ok" if not r.fell else r.reason)
        assert np.array_equal(Xn[i], r.x) and times[i] == r.time
    assert codes[-1] == reasons.index("torso_past_horizontal")
    # threads or not, same bits
    Xs, ts, cs = K.step_map_batch(model, X, 0.05, U, parallel=False)
    assert np.array_equal(Xs, Xn) and np.array_equal(ts, times) and np.array_equal(cs, codes)


def test_walk_batch_with_feedback_matches_simulate_on_scipy(model):
    gain = np.array([-45.03174, 5.17955, 35.86010, -6.32360, 0.67410, 6.00108])  # paper's L
    x_ref = PAPER_STATE

    def controller(k, x):
        return float(-gain @ (x - x_ref))

    X0 = np.vstack([PAPER_STATE + [0, 0, 1e-3, 0, 0, 0], PAPER_STATE + [0, 0, 0, 0, 0, 2e-3]])
    w = K.walk_batch(model, X0, 0.05, 3, gain=gain, x_ref=x_ref)
    for i in range(2):
        ref = simulate(model, X0[i], 0.05, 3, controller=controller, backend="scipy")
        assert w.steps[i] == ref.steps_walked == 3 and w.codes[i] == 0
        np.testing.assert_allclose(w.x[i], ref.states[-1], rtol=0, atol=1e-7)
        assert w.time[i] == pytest.approx(sum(s.time for s in ref.steps), abs=1e-9)


def test_walk_batch_counts_steps_until_the_fall(model):
    x = PAPER_STATE + np.array([0, 0, 0, 1e-3, 0, 0])
    ref = simulate(model, x, 0.05, 40, backend="scipy")
    w = K.walk_batch(model, x[None, :], 0.05, 40)
    assert ref.fell and w.steps[0] == ref.steps_walked
    assert w.reasons[w.codes[0]] == ref.fall.reason


def test_a_model_with_its_own_impact_keeps_it(model):
    class OwnImpact(TorsoWalker):
        calls = 0

        def impact(self, x_minus):
            OwnImpact.calls += 1
            return super().impact(x_minus)

    m2 = OwnImpact()
    k2 = K.get_kernel(m2)
    assert not k2.impact_in_kernel and K.get_kernel(model).impact_in_kernel
    assert k2.module is K.get_kernel(model).module  # same guards and dynamics: same compiled code
    r = step_map(m2, PAPER_STATE, 0.05)
    assert OwnImpact.calls == 1
    np.testing.assert_allclose(r.x, step_map(model, PAPER_STATE, 0.05).x, rtol=0, atol=1e-13)
    w = K.walk_batch(m2, PAPER_STATE[None, :], 0.05, 2)
    assert OwnImpact.calls == 3 and w.steps[0] == 2


def test_fingerprint_follows_guard_closures():
    from bipedlab.passive.models.base import cos_guard

    a, b, c = cos_guard(2), cos_guard(2), cos_guard(1)
    assert K._function_fingerprint(a) == K._function_fingerprint(b)
    assert K._function_fingerprint(a) != K._function_fingerprint(c)
    assert " at 0x" not in K._function_fingerprint(lambda x, s: (lambda y: y)(x[0]))


def test_bad_batch_input_is_rejected(model):
    with pytest.raises(ParameterError, match="X0"):
        K.step_map_batch(model, np.zeros((3, 5)), 0.05)
    with pytest.raises(ParameterError, match="X0"):
        K.step_map_batch(model, [[np.nan] * 6], 0.05)
    with pytest.raises(ParameterError, match="U"):
        K.step_map_batch(model, np.zeros((3, 6)), 0.05, U=np.zeros((2, 1)))
    with pytest.raises(ParameterError, match="gain"):
        K.walk_batch(model, np.zeros((1, 6)), 0.05, 2, gain=np.zeros(5), x_ref=PAPER_STATE)
    with pytest.raises(ParameterError, match="x_ref"):
        K.walk_batch(model, np.zeros((1, 6)), 0.05, 2, gain=np.zeros(6))
    with pytest.raises(ParameterError, match="slope"):
        K.step_map_batch(model, np.zeros((1, 6)), 0.7)


def test_a_new_process_loads_the_compiled_kernel_from_the_disk_cache(model):
    step_map(model, PAPER_STATE, 0.05)  # make sure this process compiled (or loaded) it
    code = (
        "import numpy as np\n"
        "from bipedlab.passive.dynamics import kernel as K\n"
        "from bipedlab.passive.models.torso import TorsoWalker\n"
        "m = TorsoWalker()\n"
        "K.step_map_batch(m, np.array([[-0.19697, 0.29697, -0.03792, 1.06195, 0.35413, -0.6045]]),"
        " 0.05)\n"
        "st = K.get_kernel(m).module.walk_serial.stats\n"
        "print(sum(st.cache_hits.values()), sum(st.cache_misses.values()))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    hits, misses = (int(v) for v in out.stdout.split()[-2:])
    assert hits >= 1 and misses == 0
