"""Rigid links with inertia: a compass gait whose legs are uniform rods (mass m, length l, centre of
mass at l/2, I = m l^2 / 12) and a hip point mass, written as a spec.

Independent checks: the derived M, N, G against a hand derivation (below), energy conserved in swing
(scipy DOP853), and angular momentum through the impact (about the new contact point for the whole
walker, about the hip for the trailing leg), computed from positions and finite-difference
velocities, not from the derived matrices.
"""

import math

import numpy as np
import pytest
import sympy as sp

from bipedlab.passive.analysis.gaits import find_gait
from bipedlab.passive.dynamics.hybrid import step_map
from bipedlab.passive.models import WalkerModel, parse_spec
from bipedlab.passive.models.derivation import derive

SPEC = """
[model]
name = "compass_rods"
description = "compass gait with uniform-rod legs"
coordinates = ["th1", "th2"]
slope_range = [0.0, 0.3]
reference_slope = 0.05

[parameters]
m = { default = 5.0, unit = "kg", doc = "mass of each leg", range = "(0, 1e4]" }
m_h = { default = 10.0, unit = "kg", doc = "hip point mass", range = "[0, 1e4]" }
l = { default = 1.0, unit = "m", doc = "leg length", range = "(0, 10]" }
g = { default = 9.81, unit = "m/s^2", doc = "gravity", range = "(0, 100]" }

[[links]]
name = "stance_leg"
from = "stance_foot"
end = "hip"
angle = "th1"
length = "l"
mass = "m"
com = "l/2"
inertia = "m*l**2/12"

[[links]]
name = "swing_leg"
from = "hip"
end = "swing_foot"
angle = "th2 + pi"
length = "l"
mass = "m"
com = "l/2"
inertia = "m*l**2/12"

[[masses]]
name = "hip"
at = "hip"
mass = "m_h"

[contact]
swing_foot = "swing_foot"

[[phases]]
name = "mid_stance"
guard = "th1 - th2"
direction = "+"

[[phases]]
name = "heel_strike"
guard = "th1 + th2 - 2*slope"
direction = "+"

[[falls]]
name = "hip_on_ground"
guard = "cos(th1 - slope)"
direction = "-"

[impact]
relabel = { th1 = "th2", th2 = "th1" }

[section]
equation = "th1 + th2 = 2*slope"

[gaits]
seeds = { th1 = [-0.45, -0.05], th2 = [0.0, 0.0], dth1 = [0.3, 2.5], dth2 = [-3.0, 1.0] }
upright = ["th1 < 0", "dth1 > 0"]
"""

SLOPE = 0.05


@pytest.fixture(scope="module")
def model():
    return WalkerModel(parse_spec(SPEC, "compass_rods.toml"))


def test_equations_match_the_hand_derivation(model):
    d = derive(model.definition())
    m, m_h, l, g = model.spec.param_symbols
    th1, th2 = model.spec.q
    w1, w2 = d.qd
    c, s = sp.cos(th1 - th2), sp.sin(th1 - th2)
    # T = 1/2 (m l^2/3 + m_h l^2 + m l^2) w1^2 - 1/2 m l^2 c w1 w2 + 1/2 (m l^2/3) w2^2
    M = sp.Matrix(
        [
            [m * l**2 / 3 + m_h * l**2 + m * l**2, -m * l**2 / 2 * c],
            [-m * l**2 / 2 * c, m * l**2 / 3],
        ]
    )
    N = sp.Matrix([-m * l**2 / 2 * s * w2**2, m * l**2 / 2 * s * w1**2])
    G = sp.Matrix([-(m * l / 2 + m_h * l + m * l) * g * sp.sin(th1), m * g * l / 2 * sp.sin(th2)])
    for name, got, want in (("M", d.M, M), ("N", d.N, N), ("G", d.G, G)):
        diff = (got - want).applyfunc(lambda e: sp.simplify(sp.expand_trig(e)))
        assert diff == sp.zeros(*want.shape), name
    assert d.definition.bodies and not d.definition.masses[:-1]  # two rods, one point mass


@pytest.fixture(scope="module")
def gait(model):
    return find_gait(model, SLOPE, backend="scipy")


def test_energy_is_conserved_in_swing(model, gait):
    r = step_map(model, gait.state, SLOPE, dense=True, backend="scipy")
    E = np.array([sum(model.energy(x)) for x in r.trajectory.x])
    assert np.ptp(E) / abs(E[0]) < 1e-10
    # passive gait: the impact loss equals the potential energy released per step
    drop = model.total_mass() * model.gravity() * r.step_length * math.sin(SLOPE)
    assert r.energy_loss == pytest.approx(drop, rel=1e-8)


def _momenta(model, x, origin, point):
    """Angular momentum (kg m^2/s, counter-clockwise positive) about the world point ``point`` of the
    whole walker and of each rigid body, with the stance foot at ``origin``: ``sum m (r - P) x v +
    I w`` from the positions and their finite-difference velocities (not the derived matrices)."""
    n = model.n_q
    q, qd = x[:n], x[n:]
    h = 1e-6
    pv = dict(zip(model.spec.param_symbols, model.p))

    def pts(qq):
        return {k: v + origin for k, v in model.points(np.concatenate([qq, qd])).items()}

    p0, pp, pm = pts(q), pts(q + h * qd), pts(q - h * qd)

    def moment(name, mass):
        v = (pp[name] - pm[name]) / (2 * h)
        d = p0[name] - point
        return mass * (d[0] * v[1] - d[1] * v[0])

    parts = {}
    for b in model.spec.bodies:
        # the angles are clockwise: the counter-clockwise rate is -d(angle)/dt
        w = -float(sum(sp.diff(b.angle, s) * r for s, r in zip(model.spec.q, qd)).subs(pv))
        parts[b.name] = moment(b.name, float(b.mass.subs(pv))) + float(b.inertia.subs(pv)) * w
    for pm_ in model.spec.masses:
        parts[pm_.name] = moment(pm_.name, float(pm_.mass.subs(pv)))
    return sum(parts.values()), parts


def test_angular_momentum_through_the_impact(model, gait):
    r = step_map(model, gait.state, SLOPE, backend="scipy")
    foot = model.swing_foot(r.x_minus)  # the new contact point (the old stance foot at the origin)
    hip = model.points(r.x_minus)["hip"]
    # the impulse acts at the new contact: the whole walker's momentum about it is conserved
    H_minus, _ = _momenta(model, r.x_minus, np.zeros(2), foot)
    H_plus, _ = _momenta(model, r.x, foot, foot)  # relabelled: the new stance foot is the origin
    assert H_plus == pytest.approx(H_minus, rel=1e-8)
    # the trailing leg is pushed only through the hip: its momentum about the hip is conserved
    _, minus = _momenta(model, r.x_minus, np.zeros(2), hip)
    _, plus = _momenta(model, r.x, foot, hip)
    assert plus["swing_leg"] == pytest.approx(minus["stance_leg"], rel=1e-8)
    assert abs(H_minus) > 1.0 and r.energy_loss > 0.0
