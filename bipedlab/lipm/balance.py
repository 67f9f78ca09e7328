"""Ankle, hip and swing-leg strategies: joint-angle corrections against torso tilt and DCM error.

The math shared by the simulator's balance feedback (:class:`bipedlab.sim.feedback.BalanceFeedback`)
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
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from bipedlab.lipm.robots import LEG_JOINTS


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


def pelvis_shift(gains: BalanceGains, dcm_error) -> np.ndarray:
    """``-k_com e`` clipped to ``max_shift`` per axis, m (same axes as ``dcm_error``)."""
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
    """``value`` clipped to [-limit, limit] (scalars: much cheaper than numpy's clip)."""
    return max(-limit, min(limit, value))


__all__ = ["BalanceGains", "clamp", "pelvis_shift", "strategy_angles"]
