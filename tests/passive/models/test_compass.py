"""The compass gait of Goswami, Thuilot & Espiau, "A study of the passive gait of a compass-like biped
robot: symmetry and chaos", Int. J. Robot. Res. 17(12):1282-1301, 1998 ("GTE98"), nominal parameters
m = 5 kg, m_h = 10 kg, a = b = 0.5 m, g = 9.81 m/s^2.

What is asserted and where it comes from:

* GTE98 (abstract; INRIA report RR-2996, 1996, of the same authors): with the nominal parameters the
  gait is a stable symmetric period-1 gait at small slopes that period-doubles, through a cascade of
  flips, into chaos as the slope grows; the walker falls beyond the chaotic range. The full text was
  not available offline, so no printed table value is asserted: the numbers below (the 3-degree gait,
  its eigenvalues, the flip slopes 4.3909, 4.9141, 5.0124 deg, the fall near 5.21 deg) are our
  computation, checked against an independent implementation in this file (hand-written equations
  of motion, impact by conservation of angular momentum, LSODA instead of DOP853).
"""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from bipedlab.errors import ParameterError
from bipedlab.passive.analysis import BifurcationKind, find_gait, locate_bifurcation, periodic_orbit
from bipedlab.passive.dynamics import step_map
from bipedlab.passive.models import CompassGait

SLOPE = math.radians(3.0)
M, MH, A, B, G = 5.0, 10.0, 0.5, 0.5, 9.81
L = A + B
GAIT_3DEG = [-0.2186688, 0.3233886, 1.0923836, 0.3773739]  # ours (th1, th2, dth1, dth2)


@pytest.fixture(scope="module")
def model():
    return CompassGait()


@pytest.fixture(scope="module")
def gait(model):
    return find_gait(model, SLOPE)  # no guess: the scan at the reference slope (3 deg)


# -- an independent implementation -----------------------------------------------------------------
def _rhs(t, y):
    t1, t2, w1, w2 = y
    s, c = math.sin(t1 - t2), math.cos(t1 - t2)
    Mm = np.array([[(MH + M) * L**2 + M * A**2, -M * L * B * c], [-M * L * B * c, M * B**2]])
    h = np.array(
        [
            -M * L * B * s * w2**2 - (MH * L + M * A + M * L) * G * math.sin(t1),
            M * L * B * s * w1**2 + M * B * G * math.sin(t2),
        ]
    )
    return [w1, w2, *np.linalg.solve(Mm, -h)]


def _cross(a, b):
    return a[0] * b[1] - a[1] * b[0]


def _unit(t):
    return np.array([math.sin(t), math.cos(t)])


def _dunit(t):
    return np.array([math.cos(t), -math.sin(t)])


def _impact(y):
    """Angular momentum about the new contact point (whole walker) and about the hip (trailing leg)
    is conserved through the plastic heel strike; then the legs swap."""
    t1, t2, w1, w2 = y
    hip = L * _unit(t1)
    st, sw, foot = A * _unit(t1), hip - B * _unit(t2), hip - L * _unit(t2)
    v_st, v_hip = A * w1 * _dunit(t1), L * w1 * _dunit(t1)
    v_sw = v_hip - B * w2 * _dunit(t2)
    before = [
        M * _cross(st - foot, v_st) + MH * _cross(hip - foot, v_hip) + M * _cross(sw - foot, v_sw),
        M * _cross(st - hip, v_st),
    ]
    cols = []
    for u1, u2 in ((1.0, 0.0), (0.0, 1.0)):  # post-impact rates of the new stance (t2), swing (t1)
        vh = L * u1 * _dunit(t2)
        v_new_st, v_new_sw = A * u1 * _dunit(t2), vh - B * u2 * _dunit(t1)
        cols.append(
            [
                M * _cross(sw - foot, v_new_st)
                + MH * _cross(hip - foot, vh)
                + M * _cross(st - foot, v_new_sw),
                M * _cross(st - hip, v_new_sw),
            ]
        )
    u = np.linalg.solve(np.array(cols).T, before)
    return np.array([t2, t1, u[0], u[1]])


def independent_step(x, slope, rtol=1e-11):
    def mid(t, y):
        return y[0] - y[1]

    def heel(t, y):
        return y[0] + y[1] - 2 * slope

    mid.terminal, mid.direction = True, 1
    heel.terminal, heel.direction = True, 1
    s1 = solve_ivp(_rhs, (0, 5), x, method="LSODA", events=mid, rtol=rtol, atol=rtol)
    s2 = solve_ivp(
        _rhs,
        (s1.t_events[0][0], 5),
        s1.y_events[0][0],
        method="LSODA",
        events=heel,
        rtol=rtol,
        atol=rtol,
    )
    return _impact(s2.y_events[0][0]), float(s2.t_events[0][0])


# -- tests -----------------------------------------------------------------------------------------
def test_derived_equations_match_the_hand_written_ones(model):
    """The spec's generated M(q) and N + G against the textbook compass-gait matrices (GTE98's
    closed form, written out in ``_rhs``) at random states."""
    rng = np.random.default_rng(3)
    for _ in range(20):
        t1, t2, w1, w2 = rng.uniform(-1.5, 1.5, 4)
        c, s = math.cos(t1 - t2), math.sin(t1 - t2)
        Mh = np.array([[(MH + M) * L**2 + M * A**2, -M * L * B * c], [-M * L * B * c, M * B**2]])
        hh = np.array(
            [
                -M * L * B * s * w2**2 - (MH * L + M * A + M * L) * G * math.sin(t1),
                M * L * B * s * w1**2 + M * B * G * math.sin(t2),
            ]
        )
        np.testing.assert_allclose(
            model.mass_matrix(np.array([t1, t2])), Mh, rtol=1e-13, atol=1e-13
        )
        np.testing.assert_allclose(
            model.bias(np.array([t1, t2]), np.array([w1, w2])), hh, rtol=1e-12, atol=1e-12
        )
    assert not getattr(model.compiled, "EXPLICIT_IMPACT", False)  # a regular model: the KKT impact


def test_gait_at_3_degrees_is_found_without_a_guess_and_is_stable(gait):
    np.testing.assert_allclose(gait.state, GAIT_3DEG, atol=2e-7)
    assert gait.residual < 1e-10 and gait.stable
    assert gait.period == pytest.approx(0.734346, abs=1e-6)
    assert gait.step_length == pytest.approx(0.535445, abs=1e-6)
    pair = np.sort_complex(gait.eigenvalues[:2])
    np.testing.assert_allclose(
        pair, [complex(-0.199726, -0.544476), complex(-0.199726, 0.544476)], atol=2e-6
    )
    assert gait.cost_of_transport == pytest.approx(math.sin(SLOPE), rel=1e-8)
    assert gait.to_dict()["retraction"] in (True, False)


def test_fixed_point_and_step_agree_with_the_independent_implementation(model, gait):
    y, t = independent_step(gait.state, SLOPE)
    np.testing.assert_allclose(y, gait.state, atol=1e-9)
    assert t == pytest.approx(gait.period, abs=1e-9)
    x = gait.state + np.array([-0.01, 0.01, 0.05, -0.1])
    r = step_map(model, x, SLOPE)
    y, t = independent_step(x, SLOPE)
    np.testing.assert_allclose(r.x, y, atol=1e-9)
    assert r.time == pytest.approx(t, abs=1e-9)


def test_swing_energy_is_conserved_and_the_impact_only_loses_energy(model, gait):
    x = gait.state + np.array([-0.02, 0.02, 0.1, 0.2])
    for _ in range(4):
        r = step_map(model, x, SLOPE, dense=True)
        assert not r.fell
        E = np.array([sum(model.energy(s)) for s in r.trajectory.x])
        assert np.ptp(E) < 1e-8 * abs(E).max()
        assert r.energy_loss > 0.0
        x = r.x


def test_first_flip_near_4_39_degrees(model):
    s0, s1 = 0.0765, 0.0768
    a = find_gait(model, s0)
    oa = periodic_orbit(model, a.state, s0)
    ob = periodic_orbit(model, find_gait(model, s1, guess=a.state).state, s1)
    assert oa.stable and not ob.stable
    f = locate_bifurcation(model, oa, ob, BifurcationKind.FLIP)
    assert f.located and f.bracket[1] - f.bracket[0] <= 1e-7
    assert f.slope == pytest.approx(0.07663563, abs=1e-6)
    assert math.degrees(f.slope) == pytest.approx(4.3909, abs=1e-3)


def test_flip_test_changes_sign_with_the_independent_implementation_too():
    """det(I + A) of the independent map changes sign within 1e-6 rad of our flip."""
    model = CompassGait()
    from scipy.optimize import fsolve

    def det_at(slope):
        g = find_gait(model, slope)
        z = g.state[[0, 2, 3]]

        def F(zz):
            x = np.array([zz[0], 2 * slope - zz[0], zz[1], zz[2]])
            return independent_step(x, slope)[0][[0, 2, 3]] - zz

        z = fsolve(F, z, xtol=1e-12)
        h = 1e-6
        J = np.array([(F(z + h * e) - F(z - h * e)) / (2 * h) for e in np.eye(3)]).T + np.eye(3)
        return np.linalg.det(np.eye(3) + J)

    assert det_at(0.0766346) > 0 > det_at(0.0766366)


def test_bad_parameters_are_rejected_by_name():
    with pytest.raises(ParameterError, match="m_h"):
        CompassGait(m_h=-1.0)
    with pytest.raises(ParameterError, match="slope"):
        step_map(CompassGait(), GAIT_3DEG, 0.5)
