"""The passive walker in MuJoCo: its MJCF against the walker's own parameters and equations, and its
walks against the hybrid model (the 100-step targets of issue 23 in full behind ``slow``, a 10-step
form by default)."""

import math

import numpy as np
import pytest
from PIL import Image
from scipy.integrate import solve_ivp

from bipedlab.errors import ParameterError
from bipedlab.passive.analysis import find_gait
from bipedlab.passive.models import load_model
from bipedlab.sim import walk_in_mujoco
from bipedlab.sim.passive_mjcf import (
    MJCF_WALKERS,
    ContactModel,
    compile_passive,
    passive_mjcf,
    planar_biped,
    walker_mass_matrix,
)
from bipedlab.sim.passive_walker import PassiveSim
from bipedlab.sim.render import VIDEO_MARK, check_video_path

SLOPE = 0.05
SHORT = 10  # torso walker; the compass gait, stable, 6
FULL = 100

# the built-in parameters and others: nothing in the MJCF may be the defaults typed by hand
WALKERS = [
    ("torso", {}),
    ("torso", {"m_h": 0.05, "m_u": 7.0, "l_u": 0.7, "m_l": 3.0, "l_a": 0.6, "l_b": 0.3}),
    ("compass", {}),
    ("compass", {"m": 2.0, "m_h": 4.0, "a": 0.3, "b": 0.6, "g": 3.7}),
]


@pytest.fixture(scope="module", params=WALKERS, ids=lambda w: f"{w[0]}{w[1] or ''}")
def built(request):
    name, params = request.param
    model = load_model(name, params)
    body = planar_biped(model)
    return model, body, compile_passive(body, SLOPE)


@pytest.fixture(scope="module")
def torso_gait():
    return find_gait(load_model("torso"), SLOPE)


@pytest.fixture(scope="module")
def compass_gait():
    return find_gait(load_model("compass"), SLOPE)


def _data_at(mj_model, q, qd=None):
    import mujoco

    data = mujoco.MjData(mj_model)
    data.qpos[2 : 2 + len(q)] = q
    if qd is not None:
        data.qvel[2 : 2 + len(qd)] = qd
    mujoco.mj_forward(mj_model, data)
    return data


def test_total_mass_is_the_walkers(built):
    model, body, mj = built
    assert mj.body_mass.sum() == pytest.approx(model.total_mass(), rel=1e-12)


def test_centre_of_mass_height_is_the_walkers(built):
    # the walker's potential energy V = M g y_com (stance foot at height 0, horizontal ground)
    model, body, mj = built
    rng = np.random.default_rng(1)
    for _ in range(3):
        q = rng.uniform(-0.5, 0.5, model.n_q)
        data = _data_at(mj, q)
        foot = np.array([data.qpos[0], data.qpos[1]]) - body.leg_length * np.array(
            [math.sin(q[0]), math.cos(q[0])]
        )
        _, V = model.energy(np.concatenate([q, np.zeros(model.n_q)]))
        com_height = data.subtree_com[0][2] - foot[1]
        assert com_height == pytest.approx(V / (model.total_mass() * model.gravity()), abs=1e-9)


def test_leg_inertia_about_the_hip_is_the_walkers(built):
    # the swing leg's own term of the walker's mass matrix: m_l l_b^2 about the hip
    model, body, mj = built
    data = _data_at(mj, np.zeros(model.n_q))
    leg_b = mj.joint("leg_b").dofadr[0]
    import mujoco

    full = np.zeros((mj.nv, mj.nv))
    mujoco.mj_fullM(mj, data, full)
    walker = model.mass_matrix(np.zeros(model.n_q))
    assert full[leg_b, leg_b] == pytest.approx(walker[1, 1], rel=1e-8)
    assert full[leg_b, leg_b] == pytest.approx(body.leg_mass * body.leg_mass_below_hip**2, rel=1e-8)


def test_mass_matrix_in_walker_coordinates_is_the_walkers(built):
    model, body, mj = built
    rng = np.random.default_rng(2)
    for _ in range(5):
        q = rng.uniform(-0.8, 0.8, model.n_q)
        np.testing.assert_allclose(
            walker_mass_matrix(mj, body, q), model.mass_matrix(q), rtol=1e-8, atol=1e-12
        )


def test_gravity_in_walker_coordinates_is_the_walkers(built):
    # at rest MuJoCo's bias force is gravity; J^T maps it to the pinned-foot coordinates
    model, body, mj = built
    rng = np.random.default_rng(3)
    for _ in range(3):
        q = rng.uniform(-0.8, 0.8, model.n_q)
        data = _data_at(mj, q)
        l = body.leg_length
        J = np.zeros((mj.nv, model.n_q))
        J[0, 0], J[1, 0] = l * math.cos(q[0]), -l * math.sin(q[0])
        J[2:, :] = np.eye(model.n_q)
        np.testing.assert_allclose(
            J.T @ data.qfrc_bias, model.bias(q, np.zeros(model.n_q)), rtol=1e-9, atol=1e-9
        )


def test_slope_is_the_floor_and_its_normal_bisects_heel_strike():
    # a foot on the floor at distance s downhill is s (cos g, -sin g) from the origin
    model = load_model("compass")
    body = planar_biped(model)
    slope = 0.12
    mj = compile_passive(body, slope)
    import mujoco

    data = mujoco.MjData(mj)
    mujoco.mj_forward(mj, data)
    normal = data.geom_xmat[mj.geom("floor").id].reshape(3, 3)[:, 2]
    np.testing.assert_allclose(normal, [math.sin(slope), 0.0, math.cos(slope)], atol=1e-14)


def test_walkers_without_a_mujoco_model_are_refused_by_name():
    with pytest.raises(ParameterError, match="torso, compass") as exc:
        planar_biped(load_model("kneed"))
    assert exc.value.name == "model"
    assert set(MJCF_WALKERS) == {"torso", "compass"}


def test_a_near_massless_hip_is_refused():
    # the model's range allows m_h = 0; MuJoCo's floating walker cannot integrate it (see
    # HIP_MASS_MIN): refused by name, not walked into a false fall
    for name in ("torso", "compass"):
        with pytest.raises(ParameterError, match="total") as exc:
            planar_biped(load_model(name, {"m_h": 0.0}))
        assert exc.value.name == "m_h"
    planar_biped(load_model("compass", {"m_h": 0.02}))  # above 1e-3 of 10.02 kg


def test_an_mjcf_that_does_not_hold_the_walker_is_refused():
    from bipedlab.sim.passive_walker import check_mjcf

    model = load_model("torso")
    other = planar_biped(load_model("torso", {"l_u": 0.8}))
    with pytest.raises(ParameterError, match="mass matrix differs"):
        check_mjcf(model, compile_passive(other, SLOPE), other)


@pytest.mark.parametrize("name", ["torso", "compass"])
def test_stance_phase_follows_the_walkers_swing_ode(name, request):
    """Free swing from the gait's post-impact state for 0.3 s: MuJoCo (its contact holding the
    stance foot) against the walker's own ODE integrated by scipy (RK45, 1e-11)."""
    model = load_model(name)
    x0 = request.getfixturevalue(f"{name}_gait").state
    sim = PassiveSim(planar_biped(model), SLOPE, ContactModel())
    sim.start(x0)
    import mujoco

    horizon = 0.3
    n = int(round(horizon / sim.dt))
    mujoco.mj_step(sim.model, sim.data, nstep=n)
    ref = solve_ivp(lambda t, x: model.rhs(x), (0.0, sim.data.time), x0, rtol=1e-11, atol=1e-11).y[
        :, -1
    ]
    got = sim.state()
    nq = model.n_q
    assert np.max(np.abs(got[:nq] - ref[:nq])) < 2e-5  # rad
    assert np.max(np.abs(got[nq:] - ref[nq:])) < 2e-4  # rad/s
    assert sim.data.ncon == 1  # the stance foot alone touches the floor


# -- walks -------------------------------------------------------------------------------------


def _check_against_hybrid(walk, steps, tol):
    assert not walk.fell, walk.fall_reason
    assert walk.steps_walked == steps
    s = walk.summary()
    # per step and on average: the targets (1 %) with room to spare
    assert s["max_step_time_error"] < tol and s["max_step_length_error"] < tol
    assert abs(s["period_error"]) < tol and abs(s["step_length_error"]) < tol
    # step by step, MuJoCo is the hybrid model's step from the state MuJoCo measured
    np.testing.assert_allclose(walk.step_times, walk.hybrid_times, rtol=2e-4)
    np.testing.assert_allclose(walk.step_lengths, walk.hybrid_lengths, rtol=5e-4)
    # a plastic, non-slipping heel strike: the hybrid model's impact map to 1e-3 rad/s, the
    # stance foot moved less than 20 um along the slope
    assert s["max_impact_error"] < 1e-3
    assert s["max_slip"] < 2e-5
    assert s["max_section_residual"] < 1e-6


@pytest.fixture(scope="module")
def torso_walk(torso_gait):
    return walk_in_mujoco(load_model("torso"), SLOPE, SHORT, "pole", gait=torso_gait)


@pytest.fixture(scope="module")
def compass_walk(compass_gait):
    return walk_in_mujoco(load_model("compass"), SLOPE, 6, "none", gait=compass_gait)


def test_torso_walker_stabilized_from_mujocos_state(torso_walk):
    _check_against_hybrid(torso_walk, SHORT, 0.005)
    assert torso_walk.controller == "pole_placement"
    # the torque stays small: MuJoCo's walker is near the gait, never fought back from afar
    assert np.max(np.abs(torso_walk.torques)) < 0.5
    assert np.max(np.abs(torso_walk.states[-1] - torso_walk.x_star)) < 0.01


def test_compass_gait_walks_passively(compass_walk):
    _check_against_hybrid(compass_walk, 6, 0.005)
    assert compass_walk.controller == "none"
    assert np.all(compass_walk.torques == 0.0)
    assert np.max(np.abs(compass_walk.states[-1] - compass_walk.x_star)) < 2e-3


def test_the_unstable_gait_falls_without_the_stabilizer_and_says_how(torso_gait):
    walk = walk_in_mujoco(load_model("torso"), SLOPE, 30, "none", gait=torso_gait)
    assert walk.fell and walk.steps_walked < 30
    assert walk.fall_reason in ("torso_past_horizontal", "hip_on_ground", "no_heel_strike")
    assert 0.0 < walk.fall_time < 5.0
    assert len(walk.states) == walk.steps_walked + 1 and len(walk.torques) == walk.steps_walked + 1


@pytest.mark.slow
def test_torso_walker_100_steps_stabilized():
    walk = walk_in_mujoco(load_model("torso"), SLOPE, FULL, "pole")
    _check_against_hybrid(walk, FULL, 0.01)


@pytest.mark.slow
def test_compass_gait_100_steps_passive():
    walk = walk_in_mujoco(load_model("compass"), SLOPE, FULL, "none")
    _check_against_hybrid(walk, FULL, 0.01)


def test_bad_input_is_refused_before_simulating(compass_gait):
    compass = load_model("compass")
    with pytest.raises(ParameterError, match="slope"):
        walk_in_mujoco(compass, 0.5, 5)
    for steps in (0, 1001, 2.5):
        with pytest.raises(ParameterError, match="steps"):
            walk_in_mujoco(compass, SLOPE, steps)
    with pytest.raises(ParameterError, match="input"):
        walk_in_mujoco(compass, SLOPE, 5, "pole", gait=compass_gait)
    with pytest.raises(ParameterError, match="video"):
        walk_in_mujoco(compass, SLOPE, 5, video="walk.avi")


def test_video_of_a_step_carries_the_mark_and_foreign_files_are_kept(compass_gait, tmp_path):
    foreign = tmp_path / "mine.gif"
    foreign.write_bytes(b"GIF89a not ours")
    with pytest.raises(ParameterError, match="did not write"):
        walk_in_mujoco(load_model("compass"), SLOPE, 1, gait=compass_gait, video=foreign)
    assert foreign.read_bytes() == b"GIF89a not ours"
    path = tmp_path / "walk.gif"
    assert check_video_path(path) == path
    walk = walk_in_mujoco(load_model("compass"), SLOPE, 1, gait=compass_gait, video=path)
    if walk.video is None:
        assert "OpenGL" in walk.video_skipped
        pytest.skip(f"no GL here: {walk.video_skipped}")
    with Image.open(path) as im:
        assert im.n_frames >= 10 and im.info.get("comment") == VIDEO_MARK
    assert check_video_path(path) == path  # ours: it may be written again


def test_mjcf_text_is_one_model_per_parameter_set():
    a = passive_mjcf(planar_biped(load_model("compass")), SLOPE)
    b = passive_mjcf(planar_biped(load_model("compass", {"m_h": 12.0})), SLOPE)
    assert a != b and 'mass="12"' in b
