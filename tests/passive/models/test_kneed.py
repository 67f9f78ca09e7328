"""The kneed walker (its spec ``specs/kneed.toml``): gait, stability, cost of transport, each
against an independent check.

* the spec's guards against the kinematics: the swing foot's height above the slope (the knee
  strike's fall guard) from the drawn swing foot, the knee angle from the drawn knee and foot;

* energy balance: the mechanical cost of transport of a passive gait is ``sin(slope)``, with the
  energy lost at both impacts (knee strike and heel strike) summed, and ``T + V`` is constant within
  each phase;
* angular momentum through each impact, computed here from the bodies' positions and velocities
  (not from the model's impact equations): at knee strike about the stance foot (whole walker) and
  about the hip (swing leg); at heel strike about the new contact point (whole walker) and about
  the hip (the leg leaving the ground);
* the knee strike as the limit of a stiff knee stop: scipy's Radau on the free-knee dynamics with a
  one-sided, critically damped spring at the knee approaches the plastic knee strike (followed by
  the locked phase) like ``1/K``;
* stability: the eigenvalues of the finite-difference step Jacobian predict how a perturbation of
  the gait evolves under the nonlinear step map.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from bipedlab.errors import ParameterError
from bipedlab.passive.analysis import continue_family, find_gait
from bipedlab.passive.dynamics import fall_reasons, step_jacobian, step_map, walk_batch
from bipedlab.passive.models import KneedWalker, load_model

SLOPE = 0.0504  # Hsu Chen's slope, rad
#: near the gait of Hsu Chen's walker at 0.0504 rad (a Newton start)
GUESS = np.array([-0.188, 0.289, 0.289, 1.11, 0.057, 0.057])


@pytest.fixture(scope="module")
def model():
    return KneedWalker()


def knee_strike(model, x):
    """The first phase's jump: the plastic knee strike."""
    return model.phase_guards()[0].jump(x)


def test_the_knee_lock_and_the_guards_against_the_kinematics(model):
    """The lock row is the knee's ``(0, 1, -1)``; the knee strike's fall guard is the swing foot's
    height above the slope (from the drawn foot, rotated into the slope frame) and its guard the knee
    angle (the shank's direction from the drawn knee and foot against the thigh's)."""
    assert model.spec.locks[0].row == (0.0, 1.0, -1.0)
    knee, heel = model.phase_guards()
    assert (knee.name, knee.direction, knee.constraint) == ("knee_strike", -1, None)
    assert heel.constraint == ((0.0, 1.0, -1.0),)
    rng = np.random.default_rng(4)
    for _ in range(5):
        x = GUESS + 0.2 * rng.standard_normal(6)
        foot, pts = model.swing_foot(x), model.points(x)
        height = np.sin(SLOPE) * foot[0] + np.cos(SLOPE) * foot[1]  # along the slope's normal
        assert knee.falls[0].fun(x, SLOPE) == pytest.approx(height, abs=1e-14)
        shank = pts["knee"] - foot
        angle = np.arctan2(shank[0], shank[1])  # the shank's foot-to-knee direction, clockwise
        assert angle == pytest.approx(x[2], abs=1e-12)
        assert knee.fun(x, SLOPE) == pytest.approx(x[2] - x[1], abs=1e-15)


def test_cross_parameter_checks_name_the_parameter():
    with pytest.raises(ParameterError, match=r"invalid b1 = 0.0: expected a shank length a1 \+ b1"):
        KneedWalker(a1=0.0, b1=0.0)
    with pytest.raises(ParameterError, match="b2.*a thigh length"):
        KneedWalker().with_params(a2=0.0, b2=0.0)
    assert KneedWalker(a1=0.0, b1=0.5).params.a1 == 0.0  # a shank with its mass at the foot


@pytest.fixture(scope="module")
def gait(model):
    return find_gait(model, SLOPE, guess=GUESS)


# -- angular momentum, from the bodies ------------------------------------------------------------
BODY_ANGLE = {"stance_shank": 0, "stance_thigh": 0, "swing_thigh": 1, "swing_shank": 2}


def _momentum(model, x, about, names=None):
    """Angular momentum (kg m^2/s, counter-clockwise positive) about the point ``about`` (stance
    foot frame) of the named bodies (default: all, and the hip mass), velocities by central
    differences of the drawn centres of mass along ``q'``."""
    n = model.n_q
    q, qd = x[:n], x[n:]
    p = model.params
    eps = 1e-6
    plus = model.points(np.concatenate([q + eps * qd, qd]))
    minus = model.points(np.concatenate([q - eps * qd, qd]))
    here = model.points(x)
    mass = {"hip": p.m_h, "stance_shank": p.m_s, "swing_shank": p.m_s}
    mass |= {"stance_thigh": p.m_t, "swing_thigh": p.m_t}
    inertia = {"stance_shank": p.I_s, "swing_shank": p.I_s, "stance_thigh": p.I_t}
    inertia |= {"swing_thigh": p.I_t}
    total = 0.0
    for name in names or list(mass):
        r = here[name] - about
        v = (plus[name] - minus[name]) / (2 * eps)
        total += mass[name] * (r[0] * v[1] - r[1] * v[0])
        if name in BODY_ANGLE:  # the angles are clockwise positive
            total -= inertia[name] * qd[BODY_ANGLE[name]]
    return total


@pytest.fixture(scope="module")
def heavy():
    """Rigid links with inertia (the impact checks must see the rotational terms)."""
    return KneedWalker(I_t=0.01, I_s=0.002)


def test_knee_strike_conserves_angular_momentum(heavy):
    x = np.array([0.05, -0.26, -0.26, 0.76, -0.74, -8.5])  # knee straight, shank overtaking
    y = knee_strike(heavy, x)
    assert np.allclose(y[:3], x[:3]) and y[4] == pytest.approx(y[5], abs=1e-12)
    swing = ["swing_thigh", "swing_shank"]
    hip = heavy.points(x)["hip"]
    # the whole walker about the pinned stance foot, the swing leg about the hip
    assert _momentum(heavy, y, np.zeros(2)) == pytest.approx(
        _momentum(heavy, x, np.zeros(2)), rel=1e-8
    )
    assert _momentum(heavy, y, hip, swing) == pytest.approx(
        _momentum(heavy, x, hip, swing), rel=1e-8
    )
    # not vacuous: the shank alone about the knee takes the knee stop's impulse
    knee = heavy.points(x)["knee"]
    before, after = (
        _momentum(heavy, x, knee, ["swing_shank"]),
        _momentum(heavy, y, knee, ["swing_shank"]),
    )
    assert abs(after - before) > 0.1 * abs(before)
    loss = heavy.energy(x)[0] - heavy.energy(y)[0]
    assert loss > 0


def test_heel_strike_conserves_angular_momentum(heavy):
    slope = 0.05
    x = np.array([0.15, -0.05, -0.05, 1.2, 0.3, 0.3])  # feet on the slope, knee locked
    y = heavy.impact(x)
    assert y[1] == y[2] and y[4] == y[5]  # the new swing leg starts straight
    assert y[0] + y[1] == pytest.approx(2 * slope, abs=1e-12)
    contact = heavy.swing_foot(x)
    # after impact the new stance foot is the origin of the relabelled state's frame
    assert _momentum(heavy, y, np.zeros(2)) == pytest.approx(_momentum(heavy, x, contact), rel=1e-8)
    hip_before, hip_after = heavy.points(x)["hip"], heavy.points(y)["hip"]
    leaving = ["stance_shank", "stance_thigh"]  # before impact; the swing leg after it
    assert _momentum(heavy, y, hip_after, ["swing_thigh", "swing_shank"]) == pytest.approx(
        _momentum(heavy, x, hip_before, leaving), rel=1e-8
    )
    # the landing leg stays locked through the impact: its rates are one rate
    qd = heavy.impact_velocity(x)
    assert qd[1] == pytest.approx(qd[2], abs=1e-12)


def test_gait_cost_of_transport_and_energy_balance(model, gait):
    x = gait.state
    assert gait.residual < 1e-10
    assert x[0] + x[1] == pytest.approx(2 * SLOPE, abs=1e-12)
    assert x[2] == pytest.approx(x[1], abs=1e-12) and x[5] == pytest.approx(x[4], abs=1e-10)
    assert gait.upright and 0.3 < gait.step_length < 0.7 and 0.3 < gait.period < 1.0
    r = step_map(model, x, SLOPE, dense=True)
    names = [k for k, _ in r.impact_losses]
    assert names == ["knee_strike", "heel_strike"]
    losses = dict(r.impact_losses)
    assert all(v > 0 for v in losses.values())
    assert r.energy_loss == pytest.approx(sum(losses.values()), rel=1e-14)
    # mechanical cost of transport = sin(slope), both impacts counted
    assert gait.cost_of_transport == pytest.approx(np.sin(SLOPE), abs=1e-9)
    weight = model.total_mass() * model.gravity()
    heel_only = losses["heel_strike"] / (weight * r.step_length)
    assert abs(heel_only - np.sin(SLOPE)) > 0.02 * np.sin(SLOPE)  # the knee strike: ~4 %
    # T + V constant within each phase; its drop at the knee strike is the reported loss
    tr = r.trajectory
    t_ks = dict(tr.events)["knee_strike"]
    E = np.array([sum(model.energy(s)) for s in tr.x])
    i = np.flatnonzero(tr.t == t_ks)[0]
    assert np.ptp(E[: i + 1]) < 1e-9 and np.ptp(E[i + 1 :]) < 1e-9
    assert E[i] - E[i + 1] == pytest.approx(losses["knee_strike"], rel=1e-9)
    # the lock holds during the locked phase
    assert np.max(np.abs(tr.x[i + 1 :, 2] - tr.x[i + 1 :, 1])) < 1e-9


def test_gait_stability_eigenvalues_predict_perturbations(model, gait):
    eig = gait.eigenvalues
    assert np.sum(np.abs(eig) < 1e-6) == 3  # section, th3 = th2, dth3 = dth2
    assert 0.3 < abs(eig[0]) < 1.0  # Hsu Chen's walker is stable here
    A = gait.jacobian
    # the nonlinear map against its linearization, 6 steps from a small perturbation
    rng = np.random.default_rng(5)
    d = rng.normal(size=6) * 1e-5
    d[2], d[5] = d[1], d[4]
    d[:2] -= (d[0] + d[1]) / 2  # stay on the section
    d[2] = d[1]
    x, lin = gait.state + d, d.copy()
    for _ in range(6):
        x = step_map(model, x, SLOPE).x
        lin = A @ lin
    assert np.linalg.norm(x - gait.state - lin) < 1e-3 * np.linalg.norm(d)
    assert np.linalg.norm(x - gait.state) < np.linalg.norm(d)
    # the same eigenvalues from a coarser two-point difference (the step's noise is not in them)
    J = step_jacobian(model, gait.state, SLOPE).A
    assert np.allclose(np.sort(np.abs(np.linalg.eigvals(J))), np.sort(np.abs(eig)), atol=1e-6)


def test_knee_strike_is_the_limit_of_a_stiff_knee_stop(model, gait):
    r = step_map(model, gait.state, SLOPE, dense=True)
    tr = r.trajectory
    t_ks = dict(tr.events)["knee_strike"]
    ia = int(np.searchsorted(tr.t, t_ks - 0.05))
    ta, xa = tr.t[ia], tr.x[ia]
    n, J = 3, np.array(model.spec.locks[0].row)[None, :]
    tau = 0.03  # s after the knee strike

    # plastic: free to the lock, the knee strike, then the locked dynamics
    def free(t, x):
        return np.concatenate([x[n:], model.acceleration(x[:n], x[n:])])

    def locked(t, x):
        return np.concatenate([x[n:], model.constrained_acceleration(x[:n], x[n:], J)])

    def lock(t, x):
        return x[2] - x[1]

    lock.terminal, lock.direction = True, -1
    s1 = solve_ivp(free, (ta, ta + 1), xa, method="DOP853", rtol=1e-12, atol=1e-12, events=lock)
    te, xe = s1.t_events[0][0], s1.y_events[0][0]
    assert te == pytest.approx(t_ks, abs=1e-9)
    s2 = solve_ivp(
        locked, (te, te + tau), knee_strike(model, xe), method="DOP853", rtol=1e-12, atol=1e-12
    )
    plastic = s2.y[:, -1]
    inertia = 1.0 / float((J @ np.linalg.solve(model.mass_matrix(xe[:n]), J.T))[0, 0])

    def stop(K):
        c = 2.0 * np.sqrt(K * inertia)  # critically damped: no rebound

        def f(t, x):
            q, qd = x[:n], x[n:]
            k, dk = q[2] - q[1], qd[2] - qd[1]
            torque = -K * k - c * dk if k < 0 else 0.0  # one-sided: only past full extension
            Q = np.array([0.0, -torque, torque])
            return np.concatenate(
                [qd, np.linalg.solve(model.mass_matrix(q), Q - model.bias(q, qd))]
            )

        s = solve_ivp(f, (ta, te + tau), xa, method="Radau", rtol=1e-10, atol=1e-10, max_step=1e-3)
        return np.max(np.abs(s.y[:, -1] - plastic))

    errs = [stop(K) for K in (1e3, 1e4, 1e5)]
    assert errs[0] > errs[1] > errs[2]
    assert errs[1] / errs[2] > 5  # ~1/K
    assert errs[2] < 2e-6


def test_outcomes_are_reported_falls(model, gait):
    x = gait.state.copy()
    x[3] = 4.0  # a fast stance leg: the straight swing knee is driven into hyperextension
    r = step_map(model, x, SLOPE)
    assert r.fell and r.reason == "knee_hyperextension" and r.time == 0.0
    x = np.array([-0.221, 0.322, 0.322, 2.861, -2.847, -2.847])  # swing leg thrown forward
    r = step_map(model, x, SLOPE)
    assert r.fell and r.reason == "heel_strike_before_knee_strike" and r.time > 0
    th1 = -0.241  # on the section: the swing foot on the slope, moving into it
    x = np.array([th1, 2 * SLOPE - th1, 2 * SLOPE - th1, 0.575, -0.775, -0.775])
    r = step_map(model, x, SLOPE)
    assert r.fell and r.reason == "swing_foot_into_ground"
    reasons = fall_reasons(model)
    for name in ("heel_strike_before_knee_strike", "scuff_locked_knee", "knee_hyperextension"):
        assert name in reasons
    w = walk_batch(model, np.vstack([gait.state, x]), SLOPE, 2)
    assert w.steps.tolist() == [2, 0]
    assert w.reasons[w.codes[1]] == "swing_foot_into_ground"


def test_both_backends_and_registry(model):
    got = step_map(model, GUESS, SLOPE, backend="heyoka")
    ref = step_map(model, GUESS, SLOPE, backend="scipy")
    np.testing.assert_allclose(got.x, ref.x, rtol=0, atol=1e-9)
    assert [n for n, _ in got.impact_losses] == ["knee_strike", "heel_strike"]
    assert load_model("kneed") == KneedWalker()
    assert load_model("kneed", {"I_s": "0.001"}).params.I_s == 0.001
    with pytest.raises(ParameterError, match="m_t"):
        load_model("kneed", {"m_t": "-1"})


def test_family_over_slope_keeps_cost_of_transport(model, gait):
    fam = continue_family(
        model, gait, (0.046, 0.054), max_slope_step=0.004, locate=False, doubling=False
    )
    assert fam.slope.min() <= 0.0461 and fam.slope.max() >= 0.0539
    assert np.allclose(fam.cost_of_transport, np.sin(fam.slope), atol=1e-9)
    assert np.all(fam.stable) and np.all(fam.residual < 1e-9)
    assert np.all(np.diff(fam.step_length[np.argsort(fam.slope)]) > 0)  # longer steps downhill


@pytest.mark.slow
def test_family_fold_joins_the_long_and_short_gaits(model, gait):
    """The long (stable) family turns at a fold into the short (unstable) one."""
    fam = continue_family(model, gait, (0.01, 0.08), directions=("down",), doubling=False)
    folds = [b for b in fam.bifurcations if b.kind == "fold"]
    assert folds and 0.025 < folds[0].slope < 0.04
    assert np.allclose(fam.cost_of_transport, np.sin(fam.slope), atol=1e-8)
    assert np.any(~fam.stable)
    scan = find_gait(model, SLOPE, gait="short")
    assert scan.period < gait.period and abs(scan.eigenvalues[0]) > 1
