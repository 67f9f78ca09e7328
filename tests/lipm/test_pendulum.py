"""The closed-form 3D-LIPM (paper 002, eqs. 10-15) and the DCM chain solver."""

import math

import numpy as np
import pytest

from bipedlab.errors import ParameterError
from bipedlab.lipm.dcm import dcm
from bipedlab.lipm.pendulum import (
    GRAVITY,
    lipm_state,
    orbital_energy,
    periodic_state,
    sample_phases,
    solve_chain,
    time_constant,
    transition_matrix,
    walking_primitive,
)

Z, TS = 0.3, 0.34  # the paper's demo
TC = math.sqrt(Z / GRAVITY)


def test_time_constant_and_its_validation():
    assert time_constant(0.3) == pytest.approx(0.174874, abs=1e-6)
    with pytest.raises(ParameterError, match="com_height"):
        time_constant(-0.3)


def test_lipm_state_is_eqs_11_12():
    rng = np.random.default_rng(1)
    x0, v0, t = rng.normal(size=3)
    t = abs(t)
    x, v = lipm_state(t, x0, v0, TC)
    assert x == pytest.approx(x0 * math.cosh(t / TC) + TC * v0 * math.sinh(t / TC), rel=1e-14)
    assert v == pytest.approx(x0 / TC * math.sinh(t / TC) + v0 * math.cosh(t / TC), rel=1e-14)


def test_lipm_state_with_a_moving_zmp_solves_eq_10():
    # x'' = (g / z) (x - p) with p = p0 + r t, checked by central differences.
    h = 1e-4
    t = np.array([0.2 - h, 0.2, 0.2 + h])
    x, v = lipm_state(t, 0.01, -0.2, TC, zmp=0.03, zmp_rate=0.1)
    acc = (x[2] - 2 * x[1] + x[0]) / h**2
    assert acc == pytest.approx(GRAVITY / Z * (x[1] - (0.03 + 0.1 * 0.2)), rel=1e-6)
    assert v[1] == pytest.approx((x[2] - x[0]) / (2 * h), rel=1e-7)


def test_transition_matrices_compose_and_conserve_orbital_energy():
    a, b = transition_matrix(0.13, TC), transition_matrix(0.21, TC)
    assert np.allclose(a @ b, transition_matrix(0.34, TC), atol=1e-14)
    x, v = lipm_state(np.linspace(0, 0.5, 7), 0.05, -0.1, TC)
    energy = orbital_energy(x, v, TC)
    assert np.ptp(energy) < 1e-14 * np.max(v * v)  # round-off of the terms only
    assert energy[0] == pytest.approx(0.5 * 0.01 - 0.5 * GRAVITY / Z * 0.0025, rel=1e-12)


def test_a_zmp_at_the_capture_point_brings_the_com_to_rest_above_it():
    x0, v0 = 0.0, 0.4
    xi = float(dcm(x0, v0, 1.0 / TC))  # the capture point: the DCM, omega = 1 / T_c
    assert xi == pytest.approx(TC * 0.4)
    t = np.array([0.5, 1.0])
    x, v = lipm_state(t, x0, v0, TC, zmp=xi)
    # only the convergent mode is left: x - xi = (x0 - xi) exp(-t / T_c), v = -(x - xi) / T_c
    assert np.allclose(x - xi, (x0 - xi) * np.exp(-t / TC), rtol=1e-9, atol=0)
    assert np.allclose(v, -(x - xi) / TC, rtol=1e-8, atol=0)


def test_walking_primitive_end_velocity_is_eq_13_and_consistent_with_eqs_11_12():
    y, x = 0.1, 0.025
    c, s = math.cosh(TS / TC), math.sinh(TS / TC)
    for n in (1, 2):
        prim = walking_primitive(n, y, x, TS, TC)
        vx = (-1) ** (n + 1) * x * (c - 1) / (TC * s)  # eq. 13, paper frame (x lateral)
        vy = y * (c + 1) / (TC * s)
        assert np.allclose(prim.end_velocity, [vy, -vx], atol=1e-15)  # ours: (forward, left)
        assert np.allclose(prim.end_position, [y, -((-1) ** (n + 1)) * x], atol=1e-15)
        xe, ve = lipm_state(TS, prim.start_position, prim.start_velocity, TC)
        assert np.allclose(xe, prim.end_position, atol=1e-14)
        assert np.allclose(ve, prim.end_velocity, atol=1e-14)


def test_turning_rotates_the_primitive_eqs_14_15():
    straight = walking_primitive(1, 0.1, 0.025, TS, TC)
    turned = walking_primitive(1, 0.1, 0.025, TS, TC, heading=math.radians(30))
    c, s = math.cos(math.radians(30)), math.sin(math.radians(30))
    rot = np.array([[c, -s], [s, c]])
    assert np.allclose(turned.end_position, rot @ straight.end_position, atol=1e-15)
    assert np.allclose(turned.end_velocity, rot @ straight.end_velocity, atol=1e-15)


def test_periodic_state_without_double_support_is_the_paper_primitive():
    x, v = periodic_state(np.array([0.2, 0.05]), np.array([1.0, -1.0]), TS, 0.0, TC)
    prim = walking_primitive(2, 0.1, 0.025, TS, TC)  # support right: CoM on its left
    assert np.allclose(x, prim.start_position, atol=1e-13)
    assert np.allclose(v, prim.start_velocity, atol=1e-13)


def test_periodic_state_with_double_support_repeats_after_one_step():
    td, step, width = 0.05, 0.08, 0.07
    x, v = periodic_state(np.array([step, width]), np.array([1.0, -1.0]), 0.25, td, TC)
    x1, v1 = lipm_state(0.25, x, v, TC)
    x2, v2 = lipm_state(td, x1, v1, TC, zmp=0.0, zmp_rate=np.array([step, width]) / td)
    rel_x = (x2 - [step, width]) * [1, -1]
    assert np.allclose(rel_x, x, atol=1e-14) and np.allclose(v2 * [1, -1], v, atol=1e-13)


def test_solve_chain_starts_and_ends_at_rest_and_is_continuous():
    rng = np.random.default_rng(3)
    m = 9
    dur = rng.uniform(0.1, 0.5, m)
    dur[-1] = 3.0  # settle
    z0 = rng.uniform(-0.1, 0.1, (m, 2))
    z1 = z0.copy()
    z1[-2:] = z1[-1] = z0[-1]
    sol = solve_chain(dur, z0, z1, np.zeros(2), TC)
    assert np.allclose(sol.com_velocity[0], 0.0, atol=1e-15)
    assert np.allclose(sol.dcm[-1], z1[-1], atol=1e-15)
    start = np.concatenate([[0.0], np.cumsum(dur)[:-1]])
    # sampled from the phase before a boundary and from the one after it: the same state
    before = start[1:] - 1e-12
    x_b, v_b, _, _, _ = sample_phases(
        before, start, dur, sol.zmp_start, sol.zmp_end, sol.com, sol.com_velocity, TC
    )
    assert np.allclose(x_b, sol.com[1:-1], atol=1e-11)
    assert np.allclose(v_b, sol.com_velocity[1:-1], atol=1e-10)
    assert np.max(np.abs(sol.com_velocity[-1])) < 1e-3  # settled
