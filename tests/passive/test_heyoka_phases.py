"""A walker whose phases have their own vector fields on heyoka: the kneed walker of the shipped
spec (``specs/kneed.toml``: knee free, knee strike, knee locked, heel strike with the lock row)
against the scipy reference, its exact Jacobian (variational equations, saltation at knee strike
and heel strike) against central differences of the scipy map, its falls and start falls, its
batches; and other parameter values.
"""

import os

import numpy as np
import pytest

from bipedlab.passive.analysis.orbits import newton_fixed_point
from bipedlab.passive.dynamics import fall_reasons, step_jacobian, step_map, walk_batch
from bipedlab.passive.models import load_model

SLOPE = 0.0504
GUESS = np.array([-0.188, 0.289, 0.289, 1.11, 0.057, 0.057])

pytestmark = pytest.mark.skipif(
    os.environ.get("BIPEDLAB_BACKEND") == "scipy",
    reason="BIPEDLAB_BACKEND=scipy switches heyoka off",
)


@pytest.fixture(scope="module")
def model():
    return load_model("kneed")


@pytest.fixture(scope="module")
def x_star(model):
    return newton_fixed_point(model, GUESS, SLOPE, backend="heyoka")


def near_gait(model, x_star, n, scale, seed=23):
    """States near the gait with the knee straight after heel strike (``th3 = th2``,
    ``dth3 = dth2``), on the section: as every post-impact state of the kneed walker."""
    rng = np.random.default_rng(seed)
    X = np.tile(x_star, (n, 1))
    X[:, [0, 3, 4]] += rng.normal(scale=scale, size=(n, 3))
    X[:, 1] = 2 * SLOPE - X[:, 0]
    X[:, 2], X[:, 5] = X[:, 1], X[:, 4]
    return X


def test_steps_near_the_gait_agree_with_scipy(model, x_star):
    """heyoka at 1e-10 vs scipy at 1e-12: state, time and each impact's loss to 1e-9."""
    worst = 0.0
    for x in near_gait(model, x_star, 12, 5e-3):
        got = step_map(model, x, SLOPE, backend="heyoka")
        ref = step_map(model, x, SLOPE, rtol=1e-12, atol=1e-12, backend="scipy")
        assert got.fell == ref.fell
        if got.fell:
            assert got.reason == ref.reason
            continue
        assert [n for n, _ in got.impact_losses] == ["knee_strike", "heel_strike"]
        losses = [a - b for (_, a), (_, b) in zip(got.impact_losses, ref.impact_losses)]
        worst = max(
            worst,
            float(np.max(np.abs(got.x - ref.x))),
            abs(got.time - ref.time),
            max(abs(v) for v in losses),
            abs(got.step_length - ref.step_length),
        )
    assert worst <= 1e-9
    # the gait is a fixed point of the heyoka map; its dense samples have the reference's layout
    r = step_map(model, x_star, SLOPE, dense=True)
    assert np.max(np.abs(r.x - x_star)) < 1e-9
    ref = step_map(model, x_star, SLOPE, dense=True, backend="scipy")
    assert [n for n, _ in r.trajectory.events] == ["knee_strike", "heel_strike"]
    assert r.trajectory.x.shape == ref.trajectory.x.shape
    np.testing.assert_allclose(r.trajectory.x, ref.trajectory.x, rtol=0, atol=1e-8)


@pytest.mark.parametrize("dk", [-1e-6, 1e-6])
def test_a_step_that_starts_on_the_knee_guard_does_not_strike_at_once(model, x_star, dk):
    """Off the knee's tie by a difference step (the knee moving into or out of hyperextension at
    heel strike): the knee strike is the crossing later in the step, as the reference has it, so the
    step map is smooth across the tie (what Newton's difference Jacobian needs)."""
    x = x_star.copy()
    x[2] += 1e-15  # flexed by a rounding error: a root of the knee guard right after the start
    x[5] += dk
    got = step_map(model, x, SLOPE, dense=True)
    ref = step_map(model, x, SLOPE, dense=True, backend="scipy")
    assert got.trajectory.events[0][0] == "knee_strike" and got.trajectory.events[0][1] > 0.3
    np.testing.assert_allclose(got.x, ref.x, rtol=0, atol=1e-9)
    w = walk_batch(model, x[None, :], SLOPE, 1)
    np.testing.assert_allclose(w.x[0], got.x, rtol=0, atol=1e-9)


def test_exact_jacobian_matches_central_differences_of_the_scipy_map(model, x_star):
    ex = step_jacobian(model, x_star, SLOPE, backend="heyoka")
    fd = step_jacobian(model, x_star, SLOPE, backend="scipy")
    assert ex.flow is not None and fd.flow is None  # variational equations vs differences
    scale = np.max(np.abs(fd.A))
    np.testing.assert_allclose(ex.A, fd.A, rtol=0, atol=1e-7 * scale)
    # the step time's derivative, through both impacts, against differences of scipy's step time
    h = 1e-6
    for j in (0, 3, 4):
        e = np.zeros(6)
        e[j] = h
        plus = step_map(model, x_star + e, SLOPE, backend="scipy").time
        minus = step_map(model, x_star - e, SLOPE, backend="scipy").time
        assert ex.dtime_dx[j] == pytest.approx((plus - minus) / (2 * h), abs=1e-6)
    # three eigenvalues are 0 (the knee's tie after heel strike): rows 1, 2 and 4, 5 equal
    np.testing.assert_array_equal(ex.A[1], ex.A[2])
    np.testing.assert_array_equal(ex.A[4], ex.A[5])


def test_falls_and_start_falls_agree_with_scipy(model, x_star):
    fast = x_star.copy()
    fast[3] = 4.0  # a fast stance leg: the straight swing knee is driven into hyperextension
    thrown = np.array([-0.221, 0.322, 0.322, 2.861, -2.847, -2.847])  # swing leg thrown forward
    th1 = -0.241  # on the section: the swing foot on the slope, moving into it
    into = np.array([th1, 2 * SLOPE - th1, 2 * SLOPE - th1, 0.575, -0.775, -0.775])
    expect = ["knee_hyperextension", "heel_strike_before_knee_strike", "swing_foot_into_ground"]
    for x, name in zip((fast, thrown, into), expect):
        got = step_map(model, x, SLOPE, backend="heyoka")
        ref = step_map(model, x, SLOPE, backend="scipy")
        assert got.fell and ref.fell and got.reason == ref.reason == name
        assert model.start_fall(x, SLOPE) == (name if got.time == 0.0 else None)
        assert got.time == pytest.approx(ref.time, abs=1e-8)
        np.testing.assert_allclose(got.x, ref.x, rtol=0, atol=1e-7)
    w = walk_batch(model, np.vstack([x_star, fast, thrown, into]), SLOPE, 2)
    assert w.steps.tolist() == [2, 0, 0, 0]
    assert [w.reasons[c] for c in w.codes] == ["ok"] + expect
    assert w.reasons == fall_reasons(model)


def test_batch_rows_walk_as_the_scalar_step_map(model, x_star):
    X = np.vstack([near_gait(model, x_star, 40, 3e-2, seed=5), [0.0] * 6])
    w = walk_batch(model, X, SLOPE, 3)
    assert 0 < np.count_nonzero(w.codes) < len(X)  # some fall on the way, some walk every step
    for i in [0, 1, 7, 40] + list(np.flatnonzero(w.codes)[:3]):
        x, t, n, reason = X[i], 0.0, 0, "ok"
        for _ in range(3):
            r = step_map(model, x, SLOPE)
            t += r.time
            x = r.x
            if r.fell:
                reason = r.reason
                break
            n += 1
        assert w.steps[i] == n and w.reasons[w.codes[i]] == reason
        np.testing.assert_allclose(w.x[i], x, rtol=0, atol=1e-9)
        assert w.time[i] == pytest.approx(t, abs=1e-9)
        one = walk_batch(model, X[i : i + 1], SLOPE, 3)  # alone: the same bits
        assert np.array_equal(one.x[0], w.x[i]) and one.time[0] == w.time[i]


def test_other_parameters_are_other_walkers(model, x_star):
    """Another thigh (its lengths are in a guard: another compiled integrator) and inertia (a
    run-time value of the same one) walk as the reference has them."""
    from bipedlab.passive.dynamics._heyoka import get_compiled

    other = model.with_params(a2=0.2, b2=0.3, I_t=0.002)
    assert get_compiled(model, 1e-10) is get_compiled(model.with_params(I_t=0.002), 1e-10)
    got = step_map(other, x_star, SLOPE)
    ref = step_map(other, x_star, SLOPE, backend="scipy")
    assert not got.fell and np.max(np.abs(got.x - step_map(model, x_star, SLOPE).x)) > 1e-3
    np.testing.assert_allclose(got.x, ref.x, rtol=0, atol=1e-9)
    fd = step_jacobian(other, x_star, SLOPE, backend="scipy").A
    np.testing.assert_allclose(
        step_jacobian(other, x_star, SLOPE).A, fd, rtol=0, atol=1e-7 * np.max(np.abs(fd))
    )
