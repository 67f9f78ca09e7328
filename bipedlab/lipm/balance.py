"""The walking controller's balance strategies, as tilts of the commanded pelvis and soles.

:class:`bipedlab.lipm.walking_controller.WalkingController` turns them into joint angles through
its leg IK, so that every joint layout (tilted hip axes, any joint order) gets them. With the torso
attitude (roll, pitch, rad; rates, rad/s), the DCM error ``e`` (measured - reference, m) in the
heading frame (``e_x`` along, ``e_y`` across) and the CoM height z_c:

* **Ankle strategy** (stance soles): each stance sole is tilted by ``k_t pitch + k_r pitch' +
  k_x e_x / z_c`` about its lateral axis and ``k_t roll + k_r roll' - k_x e_y / z_c`` about its
  forward axis: it presses its leading edge down and the centre of pressure moves toward the fall.
* **Hip strategy** (stance legs): the commanded pelvis is tilted by ``-k_h (pitch, roll)``, the
  stance hips turning the torso back toward level (a position servo's sag under the upper body).
* **Swing-leg levelling** (swing leg): its IK uses the pelvis as measured, tilted by ``k_s`` of
  the torso's tilt (1: the swing foot keeps its course in the world however the torso tilts).

Each tilt is clipped (``max_ankle``, ``max_hip``).
"""

from __future__ import annotations

from dataclasses import dataclass

REFERENCE_LEG = 0.22
"""Leg length of the OP3, m: the reference of the command limits' scaling
(:data:`bipedlab.lipm.profile.REFERENCE_SPEEDS`)."""


@dataclass(frozen=True)
class BalanceGains:
    """Gains of the ankle, hip and swing-leg strategies (rad, s).

    Attributes
    ----------
    ankle_tilt : float
        Stance-sole tilt per unit torso tilt, rad/rad.
    ankle_rate : float
        Stance-sole tilt per unit torso angular velocity, rad/(rad/s), i.e. s.
    ankle_dcm : float
        Stance-sole tilt per unit DCM error over z_c, rad/rad.
    hip_tilt : float
        Commanded pelvis tilt against the torso's, per unit torso tilt, rad/rad.
    swing_tilt : float
        Share of the torso's tilt the swing leg's IK takes from the measured pelvis (1: all).
    max_ankle : float
        Largest sole tilt, rad.
    max_hip : float
        Largest pelvis tilt, rad.
    """

    ankle_tilt: float = 0.5
    ankle_rate: float = 0.05
    ankle_dcm: float = 0.5
    hip_tilt: float = 0.3
    swing_tilt: float = 1.0
    max_ankle: float = 0.3
    max_hip: float = 0.2


def clamp(value: float, limit: float) -> float:
    """``value`` clipped to ``[-limit, limit]`` (scalars: much cheaper than numpy's clip)."""
    return max(-limit, min(limit, value))


__all__ = ["REFERENCE_LEG", "BalanceGains", "clamp"]
