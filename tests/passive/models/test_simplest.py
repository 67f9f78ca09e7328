"""The simplest walker against Garcia, Chatterjee, Ruina & Coleman (1998), "The simplest walking model:
stability, complexity, and scaling", J. Biomech. Eng. 120(2):281-288 ("GCRC98" below).

Sources of the numbers asserted here:

* GCRC98, abstract: "two period-one gait cycles, one of which is stable when 0 < gamma < 0.015 rad";
  "stance angle is proportional to gamma^(1/3)"; equations of motion and heel-strike/impact, eqs. (3)-(6)
  (the exact m/M -> 0 forms quoted in the test docstrings).
* The fixed points and eigenvalues at gamma = 0.009 printed in M. Garcia's 1998 simulation code for the
  paper (comment lines of its MATLAB driver: "initial conditions gam=0.009 long step to 1e-10,
  loc = -0.19120868949940 +/- 0.55633363687106i, theta1 = 0.20031090049483, theta1dot =
  -0.19983247291764"; short step "theta1 = 0.19393736960624, theta1dot = -0.20386692731962,
  loc = 4.000, 0.459"). The full text of the paper was not available offline to cite a table and page
  for these digits; they agree with what the paper is quoted for (theta* = 0.2003, theta'* = -0.1998).
  The eigenvalues we compute (-0.190100 +/- 0.557599i) are confirmed to 1e-6 by an independent
  solve_ivp (Radau) step map below; the code comment's value is 1e-3 away (its tolerance was 1e-10 with
  finite differences), so it is checked to 2e-3. (An "-0.19 +/- 0.58i" quoted in the issue does not
  match either and is not asserted.)
* The flip (period-doubling) slope is our computation, 0.0150884 rad, consistent with the abstract's
  "stable when 0 < gamma < 0.015" to the two digits printed.
"""

import json
import math

import numpy as np
import pytest
import sympy as sp
from scipy.integrate import solve_ivp

from bipedlab.passive.analysis import BifurcationKind, find_gait, locate_bifurcation, periodic_orbit
from bipedlab.passive.dynamics import StepResult, simulate, step_map
from bipedlab.passive.models import SimplestWalker
from bipedlab.passive.models.derivation import derive

GAMMA = 0.009
# M. Garcia's code for GCRC98 (see the module docstring): theta, theta' after heel strike
LONG = {
    "theta": 0.20031090049483,
    "theta_dot": -0.19983247291764,
    "eig": complex(-0.19120868949940, 0.55633363687106),
}
SHORT = {"theta": 0.19393736960624, "theta_dot": -0.20386692731962, "eig_abs": (4.000, 0.459)}


def to_paper(x, slope):
    """GCRC98's ``(theta, phi, theta', phi')`` (theta from the slope normal) from the spec's state
    ``(th, phi, dth, dphi)`` (th from the vertical): ``theta = th + gamma``."""
    x = np.asarray(x, dtype=float)
    return np.array([x[0] + slope, x[1], x[2], x[3]])


def from_paper(y, slope):
    """The spec's state from GCRC98's ``(theta, phi, theta', phi')``."""
    y = np.asarray(y, dtype=float)
    return np.array([y[0] - slope, y[1], y[2], y[3]])


@pytest.fixture(scope="module")
def model():
    return SimplestWalker()


@pytest.fixture(scope="module")
def long_gait(model):
    return find_gait(model, GAMMA)  # no guess: the scan at the reference slope (0.009)


def paper_step(y, gam, rtol=1e-12):
    """One step in the paper's own coordinates y = (theta, phi, theta', phi'), integrated with Radau
    directly from GCRC98's printed equations: theta'' = sin(theta - gamma),
    phi'' = theta'' + theta'^2 sin(phi) - cos(theta - gamma) sin(phi); heel strike phi - 2 theta = 0
    after theta has passed 0 (scuffing ignored); impact theta+ = -theta-, phi+ = -2 theta-,
    theta'+ = cos(2 theta-) theta'-, phi'+ = cos(2 theta-)(1 - cos(2 theta-)) theta'-."""

    def f(t, s):
        th, ph, dth, dph = s
        a = math.sin(th - gam)
        return [dth, dph, a, a + dth**2 * math.sin(ph) - math.cos(th - gam) * math.sin(ph)]

    def past_normal(t, s):
        return s[0]

    def heel(t, s):
        return s[1] - 2 * s[0]

    past_normal.terminal, past_normal.direction = True, -1
    heel.terminal, heel.direction = True, 1
    s1 = solve_ivp(f, (0, 10), y, method="Radau", events=past_normal, rtol=rtol, atol=rtol)
    s2 = solve_ivp(
        f,
        (s1.t_events[0][0], 10),
        s1.y_events[0][0],
        method="Radau",
        events=heel,
        rtol=rtol,
        atol=rtol,
    )
    th, _, dth, _ = s2.y_events[0][0]
    c = math.cos(2 * th)
    return np.array([-th, -2 * th, c * dth, c * (1 - c) * dth]), float(s2.t_events[0][0])


@pytest.fixture(scope="module")
def derived():
    return derive(SimplestWalker().definition())


def test_derived_equations_are_the_papers_m_over_M_to_zero_limit(derived):
    """The beta -> 0 limit of the point-mass Lagrange equations is exactly GCRC98 eqs. (3)-(4) with
    theta - gamma = th: th'' = sin th, phi'' = th'' + th'^2 sin phi - cos th sin phi."""
    d = derived
    th, phi = sp.symbols("th phi", real=True)
    dth, dphi = sp.symbols("qd0:2", real=True)
    assert d.M == sp.eye(2)
    acc = -(d.N + d.G)
    paper = sp.Matrix([sp.sin(th), sp.sin(th) + dth**2 * sp.sin(phi) - sp.cos(th) * sp.sin(phi)])
    assert all(sp.simplify(acc[i] - paper[i]) == 0 for i in range(2))
    assert sp.simplify(d.T - dth**2 / 2) == 0 and sp.simplify(d.V - sp.cos(th)) == 0


def test_derived_impact_is_the_papers_on_the_heel_strike_surface(model, derived):
    """The beta -> 0 limit of the plastic impact, relabelled, is GCRC98's impact (the collision
    condition phi = 2 theta makes cos(2 theta) = cos(phi))."""
    d = derived
    phi = sp.symbols("phi", real=True)
    dth = sp.symbols("qd0", real=True)
    new_dth = d.impact[0] - d.impact[1]  # relabel: th+ = th - phi, so th'+ = th' - phi'
    new_dphi = -d.impact[1]
    assert sp.simplify(new_dth - sp.cos(phi) * dth) == 0
    assert sp.simplify(new_dphi - sp.cos(phi) * (1 - sp.cos(phi)) * dth) == 0
    # and numerically through the model's jump map, from a pre-impact state on the guard
    theta = -0.21
    x_minus = from_paper([theta, 2 * theta, -0.23, -0.1], GAMMA)
    y_plus = to_paper(model.impact(x_minus), GAMMA)
    c = math.cos(2 * theta)
    np.testing.assert_allclose(
        y_plus, [-theta, -2 * theta, c * -0.23, c * (1 - c) * -0.23], rtol=0, atol=1e-15
    )


def test_long_gait_without_a_guess_matches_garcia_at_gamma_0009(model, long_gait):
    y = to_paper(long_gait.state, GAMMA)
    assert y[0] == pytest.approx(LONG["theta"], abs=1e-8)
    assert y[2] == pytest.approx(LONG["theta_dot"], abs=1e-8)
    assert y[1] == pytest.approx(2 * LONG["theta"], abs=1e-8)  # phi* = 2 theta* (on the section)
    # phi'* = (1 - cos 2 theta*) theta'* from the impact: -0.015823
    assert y[3] == pytest.approx((1 - math.cos(2 * LONG["theta"])) * LONG["theta_dot"], abs=1e-8)
    assert y[3] == pytest.approx(-0.015823, abs=1e-6)
    assert long_gait.residual < 1e-10
    assert long_gait.family == "long" and long_gait.period == pytest.approx(3.88246, abs=1e-5)


def test_long_gait_is_stable_with_the_published_eigenvalues(long_gait):
    assert long_gait.stable
    pair = long_gait.eigenvalues[:2]
    assert abs(pair[0].imag + pair[1].imag) < 1e-9  # a complex-conjugate pair
    e = pair[0] if pair[0].imag > 0 else pair[1]
    assert abs(e - LONG["eig"]) < 2e-3  # Garcia's code value (tolerance 1e-10, finite differences)
    assert abs(e - complex(-0.190100, 0.557599)) < 2e-6  # ours, confirmed by the Radau map below
    assert np.all(
        np.abs(long_gait.eigenvalues[2:]) < 1e-8
    )  # the section's 0 and phi'+ fixed by theta'+


def test_eigenvalues_agree_with_an_independent_solve_ivp_step_map(long_gait, model):
    """Finite differences of the Radau map of the paper's equations, on (theta, theta')."""
    y = to_paper(long_gait.state, GAMMA)

    def reduced(z):
        th, dth = z
        out, _ = paper_step(np.array([th, 2 * th, dth, (1 - math.cos(2 * th)) * dth]), GAMMA)
        return out[[0, 2]]

    h = 1e-6
    z = y[[0, 2]]
    J = np.array([(reduced(z + h * e) - reduced(z - h * e)) / (2 * h) for e in np.eye(2)]).T
    ours = np.sort_complex(long_gait.eigenvalues[:2])
    np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(J)), ours, atol=1e-6)


def test_step_map_agrees_with_the_independent_integration(model, long_gait):
    for y0 in (
        to_paper(long_gait.state, GAMMA),
        np.array([0.195, 0.39, -0.205, -0.01]),
        np.array([0.21, 0.42, -0.21, -0.01]),
    ):
        r = step_map(model, from_paper(y0, GAMMA), GAMMA)
        y1, t = paper_step(y0, GAMMA)
        assert isinstance(r, StepResult)
        np.testing.assert_allclose(to_paper(r.x, GAMMA), y1, atol=1e-9)
        assert r.time == pytest.approx(t, abs=1e-9)


def test_short_gait_is_the_papers_unstable_one(model):
    g = find_gait(model, GAMMA, gait="short")
    y = to_paper(g.state, GAMMA)
    assert y[0] == pytest.approx(SHORT["theta"], abs=1e-8)
    assert y[2] == pytest.approx(SHORT["theta_dot"], abs=1e-8)
    mods = np.abs(g.eigenvalues[:2])
    np.testing.assert_allclose(mods, SHORT["eig_abs"], rtol=2e-3)  # printed as 4.000, 0.459
    assert not g.stable


def test_swing_energy_is_conserved_and_the_impact_only_loses_energy(model, long_gait):
    r = step_map(model, long_gait.state, GAMMA, dense=True)
    T_V = np.array([sum(model.energy(x)) for x in r.trajectory.x])
    assert np.ptp(T_V) < 1e-10  # T + V = th'^2 / 2 + cos th in the swing phase
    x = from_paper([0.21, 0.42, -0.21, -0.01], GAMMA)
    for _ in range(5):
        s = step_map(model, x, GAMMA)
        assert not s.fell and s.energy_loss >= 0.0
        # the loss is (1 - cos^2 2 theta) th'^2 / 2 and, over a gait, the potential released
        theta = to_paper(s.x_minus, GAMMA)[0]
        assert s.energy_loss == pytest.approx(
            0.5 * s.x_minus[2] ** 2 * math.sin(2 * theta) ** 2, rel=1e-12
        )
        x = s.x
    assert long_gait.cost_of_transport == pytest.approx(math.sin(GAMMA), rel=1e-8)


def test_scuffing_at_mid_stance_is_not_heel_strike(model, long_gait):
    r = step_map(model, long_gait.state, GAMMA, dense=True)
    names = [n for n, _ in r.trajectory.events]
    assert names == ["mid_stance", "heel_strike"]
    h = r.trajectory.x[:, 1] - 2 * r.trajectory.x[:, 0] - 2 * GAMMA  # phi - 2 theta
    t_mid = r.trajectory.events[0][1]
    # the collision function is positive early, crosses zero (scuffing) and comes back at heel strike
    assert np.any(h[r.trajectory.t < t_mid + 0.5] < 0) and np.max(h) > 0.1
    assert r.time > 3.5 and to_paper(r.x_minus, GAMMA)[0] < -0.19


def test_stance_angle_scales_as_gamma_to_the_one_third(model):
    """GCRC98 (abstract, and its small-gamma analysis): stance angle proportional to gamma^(1/3)."""
    gammas = np.geomspace(1e-4, 1e-3, 4)
    theta = [to_paper(find_gait(model, g).state, g)[0] for g in gammas]
    exponent = np.polyfit(np.log(gammas), np.log(theta), 1)[0]
    assert exponent == pytest.approx(1 / 3, rel=0.02)


def test_first_flip_is_just_above_0015_located_to_1e_7(model):
    a = find_gait(model, 0.0150)
    b = find_gait(model, 0.0152, guess=a.state)
    oa = periodic_orbit(model, a.state, 0.0150)
    ob = periodic_orbit(model, b.state, 0.0152)
    assert oa.stable and not ob.stable
    f = locate_bifurcation(model, oa, ob, BifurcationKind.FLIP)
    assert f.located and f.bracket[1] - f.bracket[0] <= 1e-7
    assert 0.0150 < f.slope < 0.0152  # GCRC98 abstract: stable when 0 < gamma < 0.015 rad
    assert f.slope == pytest.approx(0.01508844, abs=1e-6)  # our computation (see module docstring)
    assert f.critical.real == pytest.approx(-1.0, abs=1e-4) and abs(f.critical.imag) < 1e-9


def test_a_period_two_gait_attracts_past_the_flip(model):
    g1 = find_gait(model, 0.0160)
    walk = simulate(model, g1.state + np.array([0.0, 0.0, -1e-4, 0.0]), 0.0160, 200)
    assert not walk.fell
    o2 = periodic_orbit(model, walk.states[-1], 0.0160, 2)
    assert np.linalg.norm(o2.states[0] - walk.states[-1]) < 1e-6  # the walk had settled on it
    assert o2.k == 2 and o2.stable
    assert np.linalg.norm(o2.states[1] - o2.states[0]) > 1e-3
    assert abs(o2.times[0] - o2.times[1]) > 0.1  # a long and a short step


def test_gait_json_and_coordinates(model, long_gait):
    d = long_gait.to_dict()
    json.dumps(d)
    assert len(d["state"]) == 4 and model.state_names == ("th", "phi", "dth", "dphi")
    assert model.params.describe() == [] and len(model.params) == 0
    np.testing.assert_allclose(from_paper(to_paper(long_gait.state, 0.01), 0.01), long_gait.state)
    assert model.on_section(long_gait.state, GAMMA) == pytest.approx(0, abs=1e-12)
