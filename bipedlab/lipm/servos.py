"""The servos that drive a robot's leg joints: as its model declares them, or bipedlab's joint PD.

**As declared** (:func:`read_servo`), in joint space (a transmission's ``gear`` g folded in: a joint
sees g^2 kp and g times the actuator's force): a MuJoCo position servo gives its gains ``kp``,
``kv`` and its torque limit (``forcerange``, and the joint's ``actuatorfrcrange``, whichever is
tighter); a torque motor its torque limit, g x gain x ``ctrlrange``; every joint its rotor
``armature`` and ``damping``.

**Derived** (:func:`derive_servo`): a torque motor (``<motor>``), a joint with no actuator (a URDF),
and a position servo too weak to hold the robot up (:func:`too_weak`) are driven in simulation by
bipedlab's own joint PD, a position servo with these gains, the joint's torque limit kept:

* the load of a joint, ``tau_load``: the largest static torque about it when the robot stands on
  that one leg in its standing pose, its whole weight m g on the sole at any corner of the sole
  rectangle (:func:`stance_loads`): the knee's and hip's torque under m g, the ankle's to move the
  centre of pressure to the sole's edge;
* ``kp = max(tau_load / SAG_ANGLE, STIFFNESS_FLOOR m g l)``: under its load the joint sags by at most
  :data:`SAG_ANGLE`; no joint (a hip yaw carries no static load) is softer than
  :data:`STIFFNESS_FLOOR` times the gravity stiffness m g l of the whole robot on a leg of length l;
* ``kv = 2 DAMPING_RATIO sqrt(kp I)``, I the joint's inertia at the standing pose with the other
  joints locked (the links below it and the rotor's armature), DAMPING_RATIO 0.5: the servo lags
  a moving target by ``kv / kp = sqrt(I / kp)`` (10-50 ms on the humanoids tried; their own
  servos lag 10-30 ms), overshooting a step by 16 %. Critically damped (1.0), the G1's hip roll
  lagged 107 ms, and its MJX model fell turning and sidestepping (both walk now);
* both capped for the model's time step dt, so that a joint swinging free (a swing foot's ankle)
  stays stable: MuJoCo integrates a servo's stiffness explicitly (stable for sqrt(kp / I) dt < 2)
  and, with its Euler integrator, its damping too (stable for kv dt / I < 2); the caps are
  ``sqrt(kp / I) dt <= STABLE_STEP_FRACTION`` and ``kv dt / I <= STABLE_STEP_FRACTION``, half
  those bounds. A light foot's ankle is where they bind.

A position servo is **too weak** when it would have to be off by more than :data:`WEAK_ANGLE` to
carry its joint's load: ``kp WEAK_ANGLE < tau_load``. No servo that compliant holds the robot on one
leg, even with a feedforward on its target: the Berkeley Humanoid's knees and ankles (1 N m/rad
under 20 and 7 N m) are; the Booster T1's knees (75 N m/rad under 68 N m: 0.9 rad, which the
walking feedforward carries), the OP3's and the Unitree G1's are not.

The other joints a motor drives (arms, waist, head) are held at the standing pose by a PD of the
same kind (:func:`hold_servo`): ``kp = max(tau_gravity / SAG_ANGLE, I (2 pi HOLD_FREQUENCY)^2)``,
damped likewise, capped as above; ``tau_gravity`` is the torque gravity exerts about the joint in
the standing pose.

A robot profile may replace any of these (:attr:`bipedlab.lipm.robots.Robot.servos` is data, and
:func:`bipedlab.sim.models.load_sim_model` applies whatever it holds).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from bipedlab.lipm.leg_ik import LegChain, chain_transforms

SAG_ANGLE = 0.05
"""Largest static sag of a derived servo under its joint's single-support load, rad."""

STIFFNESS_FLOOR = 1.0
"""Softest derived servo, in units of the robot's gravity stiffness m g l (N m/rad)."""

DAMPING_RATIO = 0.5
"""Damping ratio of a derived servo on its joint's inertia."""

STABLE_STEP_FRACTION = 1.0
"""A derived servo's sqrt(kp / I) dt and kv dt / I are at most this (half their stability bound)."""

HOLD_FREQUENCY = 3.0
"""Slowest natural frequency of a joint held by :func:`hold_servo`, Hz."""

WEAK_ANGLE = 1.0
"""A position servo that would be off by more than this (rad) under its joint's load is too weak."""


@dataclass(frozen=True)
class Servo:
    """The actuator of one leg joint: as the model declares it, or bipedlab's joint PD.

    Attributes
    ----------
    joint : str
    kind : str
        ``position`` (a PD servo: kp, kv), ``motor`` (torque), ``velocity``, ``general`` or ``none``.
    kp : float
        Position gain, N m/rad (0 for other kinds).
    kv : float
        Velocity gain (damping), N m s/rad.
    torque_limit : float
        Largest |torque|, N m (``inf`` when unlimited).
    armature : float
        Rotor inertia reflected to the joint, kg m^2.
    damping : float
        Joint damping, N m s/rad.
    source : str
        ``"model"`` (as the file declares it), ``"derived"`` (bipedlab's PD, :func:`derive_servo`)
        or whatever a profile names itself.
    note : str
        Why the servo is not the model's (``"torque motor"``, ``"position servo kp 1 too weak"``).
    """

    joint: str
    kind: str
    kp: float
    kv: float
    torque_limit: float
    armature: float
    damping: float
    source: str = "model"
    note: str = ""


def read_servo(mujoco, model, j: int, name: str) -> Servo:
    """The actuator of joint ``j`` as the model declares it, in joint space (module docstring).

    Parameters
    ----------
    mujoco : module
    model : mujoco.MjModel
    j : int
        The joint.
    name : str
        Its name.

    Returns
    -------
    Servo
        ``source="model"``; kind ``none`` when no actuator drives the joint.
    """
    dof = int(model.jnt_dofadr[j])
    acts = [
        a
        for a in range(model.nu)
        if model.actuator_trnid[a, 0] == j
        and model.actuator_trntype[a] == mujoco.mjtTrn.mjTRN_JOINT
    ]
    armature, damping = float(model.dof_armature[dof]), float(model.dof_damping[dof])
    joint_limit = np.inf
    if model.jnt_actfrclimited[j]:
        joint_limit = float(np.max(np.abs(model.jnt_actfrcrange[j])))
    if not acts:
        return Servo(name, "none", 0.0, 0.0, joint_limit, armature, damping)
    a = acts[0]
    gear = abs(float(model.actuator_gear[a, 0]))
    gain, bias = model.actuator_gainprm[a], model.actuator_biasprm[a]
    kp = float(gain[0])
    # MuJoCo's position servo: force = kp ctrl - kp q - kv qdot (biasprm = 0, -kp, -kv).
    if (
        model.actuator_biastype[a] == mujoco.mjtBias.mjBIAS_AFFINE
        and abs(bias[1] + kp) < 1e-9 * max(kp, 1.0)
        and kp > 0
    ):
        kind, kp, kv = "position", kp * gear**2, float(-bias[2]) * gear**2 + 0.0
    elif model.actuator_biastype[a] == mujoco.mjtBias.mjBIAS_NONE:
        kind, kp, kv = "motor", 0.0, 0.0
    elif (
        model.actuator_biastype[a] == mujoco.mjtBias.mjBIAS_AFFINE and bias[1] == 0 and bias[2] < 0
    ):
        kind, kp, kv = "velocity", 0.0, float(-bias[2]) * gear**2
    else:
        kind, kv = "general", 0.0
    limit = np.inf
    if model.actuator_forcelimited[a]:
        limit = gear * float(np.max(np.abs(model.actuator_forcerange[a])))
    if kind == "motor" and model.actuator_ctrllimited[a]:
        limit = min(
            limit, gear * abs(float(gain[0])) * float(np.max(np.abs(model.actuator_ctrlrange[a])))
        )
    return Servo(name, kind, kp, kv, min(limit, joint_limit), armature, damping)


def stance_loads(chain: LegChain, q, sole_rect, weight: float) -> tuple[np.ndarray, np.ndarray]:
    """Static torques about a leg's joints holding the robot up in a pose.

    The ground pushes up with ``weight`` (N) on the sole; joint i, axis w_i through a_i, then carries
    ``|w_i . ((p - a_i) x F)|`` (the leg's own weight neglected).

    Parameters
    ----------
    chain : LegChain
        The leg at its zero pose (pelvis frame).
    q : array_like
        (6,) the standing pose's joint angles, rad.
    sole_rect : tuple of float
        The sole rectangle (x_min, x_max, y_min, y_max) of this leg at the zero pose in its sole
        frame, m: its corners move with the foot.
    weight : float
        m g, N.

    Returns
    -------
    single : numpy.ndarray
        (6,) the largest torque with the whole weight on any corner of the sole, N m.
    double : numpy.ndarray
        (6,) the torque with half the weight under the ankle (the sole point), N m.
    """
    rots, trans = chain_transforms(chain, np.asarray(q, dtype=float)[None])
    rots, trans = rots[0], trans[0]
    axes = np.einsum("kij,kj->ki", rots[:6], chain.axis_array)
    anchors = np.einsum("kij,kj->ki", rots[:6], chain.anchor_array) + trans[:6]
    r_sole = chain.sole_matrix
    z = (r_sole.T @ np.asarray(chain.sole))[2]
    x0, x1, y0, y1 = sole_rect
    corners = np.array([[x, y, z] for x in (x0, x1) for y in (y0, y1)]) @ r_sole.T
    points = corners @ rots[6].T + trans[6]
    sole = rots[6] @ np.asarray(chain.sole) + trans[6]
    force = np.array([0.0, 0.0, weight])

    def torque(p, f):
        return np.abs(np.einsum("ki,ki->k", axes, np.cross(p - anchors, f)))

    single = np.max([torque(p, force) for p in points], axis=0)
    return single, torque(sole, 0.5 * force)


def too_weak(servo: Servo, load: float) -> bool:
    """Whether a position servo would be off by more than :data:`WEAK_ANGLE` under ``load``.

    Parameters
    ----------
    servo : Servo
    load : float
        The joint's single-support load ``tau_load`` (:func:`stance_loads`), N m.

    Returns
    -------
    bool
        ``kp WEAK_ANGLE < load`` for a position servo; ``False`` for other kinds.
    """
    return servo.kind == "position" and servo.kp * WEAK_ANGLE < load


def _capped(kp: float, inertia: float, timestep: float) -> tuple[float, float]:
    """(kp, kv) damped by DAMPING_RATIO on ``inertia``, within the time step's caps (module
    docstring)."""
    if inertia > 0 and timestep > 0:
        kp = min(kp, inertia * (STABLE_STEP_FRACTION / timestep) ** 2)
    kv = 2.0 * DAMPING_RATIO * math.sqrt(kp * max(inertia, 0.0))
    if inertia > 0 and timestep > 0:
        kv = min(kv, STABLE_STEP_FRACTION * inertia / timestep)
    return kp, kv


def derive_servo(
    servo: Servo, load: float, inertia: float, gravity_stiffness: float, timestep: float, note: str
) -> Servo:
    """bipedlab's joint PD for a joint (module docstring), its torque limit and rotor kept.

    Parameters
    ----------
    servo : Servo
        The joint's actuator as declared.
    load : float
        Its single-support load ``tau_load``, N m.
    inertia : float
        Its inertia at the standing pose (links below, armature), kg m^2.
    gravity_stiffness : float
        m g l of the robot, N m/rad.
    timestep : float
        The model's time step, s.
    note : str
        Why (recorded in the result).

    Returns
    -------
    Servo
        ``kind="position"``, ``source="derived"``.
    """
    kp = max(load / SAG_ANGLE, STIFFNESS_FLOOR * gravity_stiffness)
    return _pd_servo(servo, kp, inertia, timestep, note)


def hold_servo(servo: Servo, gravity_torque: float, inertia: float, timestep: float) -> Servo:
    """bipedlab's PD holding a joint other than the legs' (module docstring).

    Parameters
    ----------
    servo : Servo
        The joint's actuator as declared.
    gravity_torque : float
        The torque gravity exerts about the joint in the standing pose, N m.
    inertia : float
        Its inertia in that pose, kg m^2.
    timestep : float
        The model's time step, s.

    Returns
    -------
    Servo
        ``kind="position"``, ``source="derived"``, note ``"holds the standing pose (KIND)"``.
    """
    kp = max(abs(gravity_torque) / SAG_ANGLE, inertia * (2.0 * math.pi * HOLD_FREQUENCY) ** 2)
    return _pd_servo(servo, kp, inertia, timestep, f"holds the standing pose ({servo.kind})")


def _pd_servo(servo: Servo, kp: float, inertia: float, timestep: float, note: str) -> Servo:
    """bipedlab's PD of stiffness ``kp`` in place of ``servo`` (damped and capped by
    :func:`_capped`), its torque limit, rotor and joint damping kept."""
    kp, kv = _capped(kp, inertia, timestep)
    return Servo(
        servo.joint,
        "position",
        round(kp, 6),
        round(kv, 6),
        servo.torque_limit,
        servo.armature,
        servo.damping,
        "derived",
        note,
    )


__all__ = [
    "DAMPING_RATIO",
    "HOLD_FREQUENCY",
    "SAG_ANGLE",
    "STABLE_STEP_FRACTION",
    "STIFFNESS_FLOOR",
    "WEAK_ANGLE",
    "Servo",
    "derive_servo",
    "hold_servo",
    "read_servo",
    "stance_loads",
    "too_weak",
]
