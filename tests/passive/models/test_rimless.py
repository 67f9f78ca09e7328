"""The rimless wheel (shipped spec ``specs/rimless.toml``) against its closed form
(``rimless_closed_form.py`` here: Coleman, Chatterjee & Ruina 1997; Tedrake's notes):
energy conservation in stance, ``w+ = cos(2 alpha) w-`` at impact, the rolling fixed point
``w* = cot(2 alpha) sqrt(4 (g/l) sin alpha sin gamma)``, its eigenvalue ``cos^2(2 alpha)`` and the
basin edge ``w+^2 = (2 g / l)(1 - cos(gamma - alpha))``."""

import math

import numpy as np
import pytest
import rimless_closed_form as R

import bipedlab.passive.analysis.basins as B
from bipedlab.errors import ParameterError
from bipedlab.passive.analysis.gaits import find_gait
from bipedlab.passive.dynamics.hybrid import step_map
from bipedlab.passive.models import load_model

SLOPE = 0.1


@pytest.fixture(scope="module")
def wheel():
    return load_model("rimless")


def test_stance_conserves_energy_and_impact_scales_the_rate_by_cos_2alpha(wheel):
    a = R.half_angle(8)
    x0 = np.array([SLOPE - a, 1.5])
    r = step_map(wheel, x0, SLOPE, dense=True, backend="scipy")
    E = np.array([sum(wheel.energy(x)) for x in r.trajectory.x])
    assert np.ptp(E) / E[0] < 1e-11
    assert r.x_minus[0] == pytest.approx(SLOPE + a, abs=1e-12)  # the next spoke on the slope
    assert r.x_minus[1] == pytest.approx(R.pre_impact_speed(1.5, SLOPE, 8), rel=1e-11)
    assert r.x[1] / r.x_minus[1] == pytest.approx(math.cos(2 * a), rel=1e-12)
    assert r.x[0] == pytest.approx(SLOPE - a, abs=1e-12)  # relabelled onto the section
    # energy lost at impact: (1 - cos^2 2 alpha) of the kinetic energy (unit hub mass, l = 1)
    assert r.energy_loss == pytest.approx(0.5 * r.x_minus[1] ** 2 * math.sin(2 * a) ** 2, rel=1e-11)


@pytest.mark.parametrize(
    "spokes,slope,backend", [(8, SLOPE, None), (6, 0.3, None), (12, 0.05, "scipy")]
)
def test_rolling_gait_and_its_eigenvalue_match_the_closed_form(spokes, slope, backend):
    m = load_model("rimless", {"spokes": spokes, "leg_length": 0.8})
    gait = find_gait(m, slope, guess=np.array([slope - math.pi / spokes, 2.0]), backend=backend)
    w = R.rolling_speed(slope, spokes, leg_length=0.8)
    assert gait.state[1] == pytest.approx(w, rel=1e-9)
    assert gait.state[0] == pytest.approx(slope - math.pi / spokes, abs=1e-12)
    lam = np.sort(np.abs(gait.eigenvalues))[-1]
    assert lam == pytest.approx(R.eigenvalue(spokes), abs=1e-6)
    assert gait.stable
    # the closed-form step map agrees away from the fixed point too
    r = step_map(m, np.array([slope - math.pi / spokes, 1.3 * w]), slope, backend=backend)
    assert r.x[1] == pytest.approx(R.step_speed(1.3 * w, slope, spokes, leg_length=0.8), rel=1e-10)


def test_gait_scan_finds_the_rolling_gait_without_a_guess(wheel):
    gait = find_gait(wheel, SLOPE)
    assert gait.state[1] == pytest.approx(R.rolling_speed(SLOPE, 8), rel=1e-9)


def test_basin_edge_is_the_closed_form_threshold(wheel):
    x_star = np.array([SLOPE - R.half_angle(8), R.rolling_speed(SLOPE, 8)])
    w_min = R.basin_threshold(SLOPE, 8)
    rates = np.linspace(0.2, 2.2, 101)  # dth on the section, 0.02 rad/s apart
    res = B.basin(
        wheel,
        SLOPE,
        x_star,
        plane="th,dth",
        grid=(1, rates.size),
        steps=40,
        span=(0.0, 0.0, rates[0] - x_star[1], rates[-1] - x_star[1]),
    )
    conv = res.converged[0]
    assert conv.any() and not conv.all()
    edge = int(np.argmax(conv))  # the first converging rate
    assert conv[edge:].all(), "every rate above the edge converges (the map is monotone)"
    assert rates[edge - 1] < w_min <= rates[edge]
    assert res.reasons[res.codes[0, edge - 1]] == "stalled"


def test_spokes_are_validated_against_the_declared_range():
    with pytest.raises(ParameterError, match=r"spokes.*5.0 <= value <= 100.0"):
        load_model("rimless", {"spokes": 4})
    with pytest.raises(ParameterError, match="spokes.*an integer"):
        load_model("rimless", {"spokes": "7.5"})
