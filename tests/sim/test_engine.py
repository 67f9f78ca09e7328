"""The loop's servo targets: the feedforward sent through the position servo, and the torque clip
checked against the force MuJoCo's actuator computes."""

import mujoco
import numpy as np

from bipedlab.sim import engine
from bipedlab.sim.controller import Targets
from bipedlab.sim.engine import CLIP_MARGIN


def _actuator_force(sim, ctrl, q, qd):
    """MuJoCo's own leg actuator forces for targets ``ctrl`` (model convention) at joint angles
    ``q`` and speeds ``qd`` (pattern convention)."""
    m = sim.model
    d = mujoco.MjData(m)
    d.qpos[sim.leg_qpos] = q * sim.leg_signs
    d.qvel[sim.leg_dofs] = qd * sim.leg_signs
    d.ctrl[sim.leg_actuators] = ctrl
    mujoco.mj_forward(m, d)
    return d.actuator_force[sim.leg_actuators] * sim.leg_signs


def _mid_range(sim):
    """(12,) the middle of each leg joint's range, pattern convention (a model target is held to
    the joint's range: ``inheritrange``)."""
    lo, hi = sim.model.jnt_range[[sim.model.dof_jntid[d] for d in sim.leg_dofs]].T
    return 0.5 * (lo + hi) * sim.leg_signs


def test_the_clip_keeps_the_servo_force_within_its_limit_at_the_measured_speed(t1_sim):
    sim = t1_sim
    assert np.all(sim.leg_kv > 0)  # the T1's servos have a velocity gain: the case that matters
    rng = np.random.default_rng(3)
    limit = sim.torque_limit
    for _ in range(20):
        q = _mid_range(sim) + rng.uniform(-0.05, 0.05, 12)
        qd = rng.uniform(-2.0, 2.0, 12)
        far = Targets(q + rng.uniform(-1.0, 1.0, 12))
        ctrl, clipped = engine.servo_targets(sim, far, q, True, qd)
        force = _actuator_force(sim, ctrl, q, qd)
        assert clipped
        assert np.all(np.abs(force) <= CLIP_MARGIN * limit + 1e-9)
        # the clip cuts only what would exceed the margin: a joint inside it keeps its target
        near = Targets(q + qd * sim.leg_kv / sim.leg_kp + 0.5 * CLIP_MARGIN * limit / sim.leg_kp)
        ctrl, clipped = engine.servo_targets(sim, near, q, True, qd)
        assert not clipped
        np.testing.assert_allclose(
            _actuator_force(sim, ctrl, q, qd), 0.5 * CLIP_MARGIN * limit, rtol=1e-9
        )


def test_feedforward_torque_arrives_as_actuator_force(t1_sim):
    sim = t1_sim
    q = _mid_range(sim)
    tau = np.linspace(-5.0, 5.0, 12)
    ctrl, clipped = engine.servo_targets(sim, Targets(q, tau), q, False)
    assert not clipped
    np.testing.assert_allclose(_actuator_force(sim, ctrl, q, np.zeros(12)), tau, atol=1e-9)
