"""Ankle, hip and swing-leg strategies: joint-angle corrections against torso tilt and DCM error.

The math shared by the simulator's balance feedback (:class:`bipedlab.sim.feedback.BalanceFeedback`,
its gains :class:`FeedbackGains`)
and the walking controller (:class:`bipedlab.lipm.walking_controller.WalkingController`). With the
torso attitude (roll, pitch, rad; rates, rad/s), the DCM error ``e`` (measured - reference, m) in
the heading frame (``e_x`` along, ``e_y`` across) and the CoM height z_c, in the canonical
convention (pitch about +y, roll about +x):

* **Ankle strategy** (stance legs): ``d(ankle pitch) = k_t pitch + k_r pitch' + k_x e_x / z_c`` and
  ``d(ankle roll) = k_t roll + k_r roll' - k_x e_y / z_c``: the sole presses its leading edge down
  and the centre of pressure moves toward the fall.
* **Hip strategy** (stance legs): ``d(hip pitch, hip roll) = k_h (pitch, roll)``, which turns the
  pelvis back toward level and removes the servos' sag under the upper body.
* **Swing-leg levelling** (swing leg): ``d(hip pitch, hip roll) = -k_s (pitch, roll)``: the pelvis
  tilted by +a carries the swing leg with it, the hip turns it back so that it keeps its planned
  attitude in the world.

Each correction is clipped (``max_ankle``, ``max_hip``); the pelvis shift ``-k_com e`` (clipped to
``max_shift``) is :func:`pelvis_shift`. Both legs are stance legs in double support.

**Scaling to a robot** (:func:`robot_scale`, :func:`scale_to_robot`). The default gains were tuned
on the OP3. A correction d (rad) of a position-servo target makes the servo push with k_p d (N m)
against gravity's toppling torque m g z_c per rad of tilt, so the gains that make torques are
multiplied by ``s = max(1, (m g z_c / k_p) / 0.345)`` (0.345: the OP3's ratio) and the length
limits by ``max(1, leg / 0.22 m)``. The simulator's balance feedback and the walking controller
both scale through these two functions.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from bipedlab.lipm.pendulum import GRAVITY
from bipedlab.lipm.robots import LEG_JOINTS

REFERENCE_STIFFNESS_RATIO = 0.345
"""m g z_c / k_p of the OP3 (3.15 kg, z_c = 0.236 m, k_p = 21.1 N m/rad), on which the default
gains were tuned: how soft its servos are against gravity's toppling stiffness."""

REFERENCE_LEG = 0.22
"""Leg length of the OP3, m: the length limits of the default gains are for it."""


@dataclass(frozen=True)
class BalanceGains:
    """Gains of the ankle, hip and swing-leg strategies and of the DCM pelvis shift (SI units, rad).

    Attributes
    ----------
    com_dcm : float
        Pelvis shift per unit DCM error, m/m.
    ankle_tilt : float
        Stance-ankle angle per unit torso tilt, rad/rad.
    ankle_rate : float
        Stance-ankle angle per unit torso angular velocity, rad/(rad/s), i.e. s.
    ankle_dcm : float
        Stance-ankle angle per unit DCM error over z_c, rad/rad.
    hip_tilt : float
        Stance-hip angle per unit torso tilt, rad/rad.
    swing_tilt : float
        Swing-hip angle per unit torso tilt, rad/rad (1: the swing leg ignores the torso's tilt).
    max_ankle : float
        Largest ankle correction, rad.
    max_hip : float
        Largest hip correction, rad.
    max_shift : float
        Largest pelvis shift, m.
    """

    com_dcm: float = 0.1
    ankle_tilt: float = 0.5
    ankle_rate: float = 0.05
    ankle_dcm: float = 0.5
    hip_tilt: float = 0.3
    swing_tilt: float = 1.0
    max_ankle: float = 0.3
    max_hip: float = 0.2
    max_shift: float = 0.03


@dataclass(frozen=True)
class FeedbackGains(BalanceGains):
    """Gains of a planned walk's stabilizer (:class:`bipedlab.sim.feedback.BalanceFeedback`): those
    of the ankle, hip and swing-leg strategies and the pelvis shift (:class:`BalanceGains`) and of
    the foot placement.

    Attributes
    ----------
    step_dcm : float
        Sideways swing-foot displacement per unit sideways DCM error, m/m (foot placement; 0: off).
    step_dcm_forward : float
        The same along the heading, m/m.
    max_step : float
        Largest swing-foot displacement, m, on each horizontal axis.
    """

    step_dcm: float = 1.0
    step_dcm_forward: float = 0.0
    max_step: float = 0.02


DEFAULT_FEEDBACK = FeedbackGains()
"""The stabilizer's gains before :func:`scale_to_robot` scales them to a robot (tuned on the OP3)."""


def robot_scale(
    *, mass: float, com_height: float, servo_kp: float, leg_length: float
) -> tuple[float, float]:
    """How much a robot's balance gains are scaled against the OP3's.

    Parameters
    ----------
    mass : float
        Robot mass, kg.
    com_height : float
        z_c, m.
    servo_kp : float
        Position gain of the ankle-pitch servo, N m/rad.
    leg_length : float
        m.

    Returns
    -------
    tuple[float, float]
        ``s = max(1, (m g z_c / k_p) / REFERENCE_STIFFNESS_RATIO)`` for the torque-making gains and
        their clips (1 for the OP3 and the stiffer AF10, 6.6 for the Booster T1), and
        ``max(1, leg / REFERENCE_LEG)`` for the length limits.
    """
    s = max(1.0, mass * GRAVITY * com_height / servo_kp / REFERENCE_STIFFNESS_RATIO)
    return s, max(1.0, leg_length / REFERENCE_LEG)


def scale_to_robot(
    gains: BalanceGains, *, mass: float, com_height: float, servo_kp: float, leg_length: float
) -> BalanceGains:
    """``gains`` scaled to a robot, so that they ask of it the torques per weight they ask of the OP3.

    The angle gains that make torques (``ankle_tilt``, ``ankle_rate``, ``ankle_dcm``, ``hip_tilt``)
    and ``max_ankle``, ``max_hip`` are multiplied by the torque factor of :func:`robot_scale`,
    ``max_shift`` (and a :class:`FeedbackGains`' ``max_step``) by its length factor; the kinematic
    gains (``com_dcm``, ``swing_tilt``, ``step_dcm``) are ratios and stay.

    Parameters
    ----------
    gains : BalanceGains
        Or :class:`FeedbackGains`.
    mass : float
        Robot mass, kg.
    com_height : float
        z_c, m.
    servo_kp : float
        Position gain of the ankle-pitch servo, N m/rad.
    leg_length : float
        m.

    Returns
    -------
    BalanceGains
        Of the class of ``gains``.
    """
    s, s_len = robot_scale(
        mass=mass, com_height=com_height, servo_kp=servo_kp, leg_length=leg_length
    )
    lengths = {"max_step": s_len * gains.max_step} if isinstance(gains, FeedbackGains) else {}
    return replace(
        gains,
        ankle_tilt=s * gains.ankle_tilt,
        ankle_rate=s * gains.ankle_rate,
        ankle_dcm=s * gains.ankle_dcm,
        hip_tilt=s * gains.hip_tilt,
        max_ankle=s * gains.max_ankle,
        max_hip=s * gains.max_hip,
        max_shift=s_len * gains.max_shift,
        **lengths,
    )


def pelvis_shift(gains: BalanceGains, dcm_error) -> np.ndarray:
    """The DCM pelvis shift: ``-k_com e`` clipped to ``max_shift`` per axis.

    Parameters
    ----------
    gains : BalanceGains
        ``com_dcm`` (m/m) and ``max_shift`` (m).
    dcm_error : array_like (2,) or (3,)
        Measured minus planned DCM, m, in any fixed axes.

    Returns
    -------
    numpy.ndarray
        The shift of the pelvis target, m, in the axes of ``dcm_error``.
    """
    return np.clip(
        -gains.com_dcm * np.asarray(dcm_error, dtype=float), -gains.max_shift, gains.max_shift
    )


def strategy_angles(
    gains: BalanceGains,
    roll: float,
    pitch: float,
    roll_rate: float,
    pitch_rate: float,
    dcm_error,
    heading: float,
    com_height: float,
    support: int,
    roles: tuple[str, ...] = LEG_JOINTS,
) -> np.ndarray:
    """(12,) ankle, hip and swing-leg corrections, left leg then right, canonical convention, rad.

    Parameters
    ----------
    gains : BalanceGains
        (or any object with its attributes, such as ``bipedlab.sim.feedback.FeedbackGains``).
    roll, pitch : float
        Torso attitude, rad.
    roll_rate, pitch_rate : float
        Torso angular velocity about its own x and y axes, rad/s.
    dcm_error : array_like
        (2,) DCM error (measured - reference), world axes, m.
    heading : float
        Yaw of the heading frame the error is split in, rad.
    com_height : float
        z_c, m.
    support : int
        +1 left stance, -1 right stance, 0 double support.
    roles : tuple[str, ...]
        Role of each of a leg's six joints (:attr:`bipedlab.lipm.robots.Robot.roles`).

    Returns
    -------
    numpy.ndarray
        Multiply by the robot's joint signs for its own convention.
    """
    g = gains
    c, s = math.cos(heading), math.sin(heading)
    ex = c * dcm_error[0] + s * dcm_error[1]
    ey = -s * dcm_error[0] + c * dcm_error[1]
    hip_roll, hip_pitch = roles.index("hip_roll"), roles.index("hip_pitch")
    ankle_pitch, ankle_roll = roles.index("ankle_pitch"), roles.index("ankle_roll")
    stance = np.zeros(6)
    stance[ankle_pitch] = clamp(
        g.ankle_tilt * pitch + g.ankle_rate * pitch_rate + g.ankle_dcm * ex / com_height,
        g.max_ankle,
    )
    stance[ankle_roll] = clamp(
        g.ankle_tilt * roll + g.ankle_rate * roll_rate - g.ankle_dcm * ey / com_height,
        g.max_ankle,
    )
    stance[hip_pitch] = clamp(g.hip_tilt * pitch, g.max_hip)
    stance[hip_roll] = clamp(g.hip_tilt * roll, g.max_hip)
    swing = np.zeros(6)
    swing[hip_pitch] = clamp(-g.swing_tilt * pitch, g.max_hip)
    swing[hip_roll] = clamp(-g.swing_tilt * roll, g.max_hip)
    return np.concatenate([stance if support >= 0 else swing, stance if support <= 0 else swing])


def clamp(value: float, limit: float) -> float:
    """``value`` clipped to ``[-limit, limit]`` (scalars: much cheaper than numpy's clip).

    Parameters
    ----------
    value, limit : float
        The number and the bound (``limit >= 0``), in the same unit.

    Returns
    -------
    float
    """
    return max(-limit, min(limit, value))


__all__ = [
    "BalanceGains",
    "DEFAULT_FEEDBACK",
    "FeedbackGains",
    "REFERENCE_LEG",
    "REFERENCE_STIFFNESS_RATIO",
    "clamp",
    "pelvis_shift",
    "robot_scale",
    "scale_to_robot",
    "strategy_angles",
]
