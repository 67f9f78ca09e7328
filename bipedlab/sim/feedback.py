"""Feedback stabilization of a simulated walk, on top of the planned servo targets.

Five strategies, each from the measured torso attitude and CoM (a real robot: IMU and encoders),
correcting the position-servo targets of the *stance* leg(s) (both legs in double support) or, for
the last two, of the swing leg:

* **DCM feedback on the CoM reference.** The divergent component of motion (capture point)
  ``xi = c + c' / omega`` (omega = sqrt(g / z_c)) is the LIPM's unstable part. Its error
  ``e = (xi - f) - (xi_ref - f_ref)`` is measured relative to the support point f (the stance ankle,
  or the ankles weighted by the planned ZMP in double support), so that a foot landing off its
  footprint does not count as an error. The pelvis reference is shifted by ``-k_com e``
  (:attr:`FeedbackGains.com_dcm`), through the linearized leg IK: moving the hips back relative to
  the feet moves the ZMP forward and pushes the DCM back.
* **Ankle strategy.** The stance ankles turn the sole against the torso tilt, its rate and the DCM
  error: ``d(ankle pitch) = k_t pitch + k_r pitch' + k_x e_x / z_c`` and likewise in roll (with
  ``-e_y``), in the canonical convention (pitch about +y, roll about +x): the sole presses its
  leading edge down and the centre of pressure moves toward the fall.
* **Hip strategy.** The stance hips turn the pelvis back toward level against the torso tilt:
  ``d(hip pitch, hip roll) = k_h (pitch, roll)``, which removes the servos' sag under the upper body.
* **Swing-leg levelling.** The swing hip turns by ``-k_s (pitch, roll)`` so that the swing leg keeps
  its planned attitude in the world however the torso tilts: the swing foot is planned in the
  pelvis frame, and a torso pitched forward by 4 degrees would otherwise land it ~1.5 cm short.
* **Foot placement (stepping).** The swing foot lands displaced, relative to the pelvis, by
  ``k_step e`` across the heading (:attr:`FeedbackGains.step_dcm`; along it
  :attr:`FeedbackGains.step_dcm_forward`), reached along a smoothstep by 80 % of the swing: with
  ``k_step = 1`` the DCM then lies where the plan has it relative to the new support foot, which is
  what the LIPM's capture point says a step must do. The displacement fades out over the following
  double support (the trailing foot's target moves with it, so that the legs agree with where the
  feet really stand) and the plan resumes relative to the feet as they landed. A lateral push the
  ankles cannot absorb (the T1's 15 N m ankle-roll servos hold the CoP within 5 cm of the ankle) is
  caught by the next step. Along the heading it is off by default: a robot lagging its plan would
  shorten every step and lag more.

The gains are a :class:`bipedlab.lipm.balance.FeedbackGains`; each strategy is switched off by a
zero gain (``FeedbackGains(ankle_tilt=0, ...)``); the foot placement needs the support phase
(``phase`` of :meth:`BalanceFeedback.corrections`). The default gains
(:data:`bipedlab.lipm.balance.DEFAULT_FEEDBACK`), tuned by hand on the OP3 and the AF10 in MuJoCo,
are

====================  ======  =================================================================
gain                  value   meaning
====================  ======  =================================================================
``com_dcm``           0.1     m of pelvis shift per m of DCM error
``ankle_tilt``        0.5     rad of stance-ankle rotation per rad of torso tilt
``ankle_rate``        0.05    rad per rad/s of torso angular velocity (s)
``ankle_dcm``         0.5     rad per rad of DCM error seen from the ankle (e / z_c)
``hip_tilt``          0.3     rad of stance-hip rotation per rad of torso tilt
``swing_tilt``        1.0     rad of swing-hip rotation per rad of torso tilt (full levelling)
``step_dcm``          1.0     m of sideways foot displacement per m of sideways DCM error
``step_dcm_forward``  0.0     the same along the heading
====================  ======  =================================================================

and every correction is clipped (:attr:`FeedbackGains.max_ankle`, :attr:`FeedbackGains.max_hip`,
:attr:`FeedbackGains.max_shift`, :attr:`FeedbackGains.max_step`). ``--feedback`` scales them to the
robot's profile (:func:`bipedlab.lipm.profile.derive_profile`, through
:func:`bipedlab.lipm.balance.scale_to_robot`): the gains that make torques grow with how soft the
servos are against gravity (``m g z_c / k_p``), 6.6-fold for the Booster T1, whose unscaled
stabilizer lets it fall within 4 s. On the OP3's fast gait (its shipped profile) the stabilizer is
what keeps it up (without it the walk falls); removing one strategy at a time, the swing-leg
levelling is worth ~10 % of the distance walked and the DCM pelvis shift ~3 %, while the ankle and
hip strategies back each other up (either alone suffices there). On the T1 the foot placement is
what makes the walk robust to its gait: over step widths 0.16 and 0.21 m and double supports 0.12
and 0.16 s, the 5 N s lateral push at 4 s felled 3 of 3 walks without it and none with it (on the
derived gait, 0.165 m and 0.14 s, the scaled ankle and hip strategies alone also carry it), and the
walked distance swings less with the gait.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from bipedlab.lipm.balance import FeedbackGains, clamp, pelvis_shift, strategy_angles
from bipedlab.lipm.pendulum import GRAVITY
from bipedlab.lipm.robots import LEG_JOINTS


@dataclass(frozen=True)
class BodyState:
    """What the stabilizer measures at a tick.

    Attributes
    ----------
    roll, pitch : float
        Torso attitude, rad (intrinsic z-y-x angles: heading-independent).
    roll_rate, pitch_rate : float
        Torso angular velocity about its own x and y axes, rad/s.
    com, com_velocity : numpy.ndarray
        (2,) horizontal CoM position (m) and velocity (m/s), world frame.
    support : numpy.ndarray
        (2,) measured support point (the stance ankle(s), weighted as planned), m.
    """

    roll: float
    pitch: float
    roll_rate: float
    pitch_rate: float
    com: np.ndarray
    com_velocity: np.ndarray
    support: np.ndarray


class BalanceFeedback:
    """Balance feedback: joint-angle corrections (pattern convention) from a :class:`BodyState`
    and the plan.

    One instance per walk: the foot placement remembers each foot's displacement from one tick to
    the next (call :meth:`corrections` at every control tick, in order).

    Parameters
    ----------
    gains : FeedbackGains
    joint_signs : numpy.ndarray
        (12,) the robot's joint signs (pattern angle = sign * canonical angle).
    com_height : float
        z_c, m.
    pelvis_sensitivity : numpy.ndarray
        (n, 12, 2) d joint angles / d pelvis (x, y) along the track, rad/m.
    roles : tuple[str, ...]
        Role of each of a leg's six joints (:attr:`bipedlab.lipm.robots.Robot.roles`): which joint
        is the hip roll, the ankle pitch... (default: :data:`~bipedlab.lipm.robots.LEG_JOINTS`).
    """

    def __init__(
        self,
        gains: FeedbackGains,
        joint_signs: np.ndarray,
        com_height: float,
        pelvis_sensitivity: np.ndarray,
        roles: tuple[str, ...] = LEG_JOINTS,
    ):
        self.gains = gains
        self.signs = np.asarray(joint_signs, dtype=float)
        self.com_height = float(com_height)
        self.omega = float(np.sqrt(GRAVITY / com_height))
        self.sensitivity = pelvis_sensitivity
        self.roles = tuple(roles)
        # Foot placement: each foot's displacement relative to the pelvis (world x, y), and where
        # the current support phase started from (see :meth:`_place_feet`).
        self._offset = np.zeros((2, 2))
        self._phase_start = np.zeros((2, 2))
        self._support: int | None = None
        self._lead = 0

    def dcm_error(
        self,
        state: BodyState,
        com_ref: np.ndarray,
        com_velocity_ref: np.ndarray,
        support_ref: np.ndarray,
    ) -> np.ndarray:
        """The DCM error relative to the support point: measured minus planned.

        Parameters
        ----------
        state : BodyState
            Measured CoM (m), its velocity (m/s) and support point (m), world axes.
        com_ref, com_velocity_ref, support_ref : numpy.ndarray
            The plan's CoM (m), CoM velocity (m/s) and support point (m) at this tick.

        Returns
        -------
        numpy.ndarray (2,)
            ``(c + c'/omega - p)_measured - (c + c'/omega - p)_planned``, m, world x and y.
        """
        measured = state.com + state.com_velocity / self.omega - state.support
        planned = com_ref + com_velocity_ref / self.omega - support_ref
        return measured - planned

    def corrections(
        self,
        k: int,
        state: BodyState,
        dcm_error: np.ndarray,
        heading: float,
        support: int,
        *,
        phase: float | None = None,
    ) -> np.ndarray:
        """Joint-angle corrections at tick ``k``: pelvis shift, foot placement, ankle and hip.

        Parameters
        ----------
        k : int
            Tick index into the plan (selects the leg sensitivity).
        state : BodyState
            Measured torso attitude (roll, pitch, rad) and rates (rad/s).
        dcm_error : numpy.ndarray (2,)
            From :meth:`dcm_error`, m.
        heading : float
            Planned pelvis yaw, rad.
        support : int
            Planned support: +1 left, -1 right, 0 double.
        phase : float, optional
            How far the current support phase has run (0 at its start, 1 at its end); the foot
            placement (:attr:`FeedbackGains.step_dcm`) acts only when it is given. Call once per
            tick in order: the object keeps the foot offsets between ticks.

        Returns
        -------
        numpy.ndarray (12,)
            Corrections to add to the planned joint angles, rad, pattern convention.
        """
        g = self.gains
        delta = self.sensitivity[k] @ pelvis_shift(g, dcm_error)  # already the pattern convention
        if phase is not None and g.step_dcm > 0.0:
            offsets = self._place_feet(dcm_error, heading, support, phase)
            for leg in (0, 1):  # a foot moved by o relative to the pelvis = the pelvis moved by -o
                rows = slice(6 * leg, 6 * leg + 6)
                delta[rows] -= self.sensitivity[k][rows] @ offsets[leg]
        legs = strategy_angles(
            g,
            state.roll,
            state.pitch,
            state.roll_rate,
            state.pitch_rate,
            dcm_error,
            heading,
            self.com_height,
            support,
            self.roles,
        )
        return delta + legs * self.signs

    def _place_feet(
        self, dcm_error: np.ndarray, heading: float, support: int, phase: float
    ) -> np.ndarray:
        """(2, 2) displacement of each foot relative to the pelvis (world x, y), m.

        In single support the swing foot moves from where the last phase left it to ``step_dcm x``
        the DCM error (clipped to ``max_step``), along a smoothstep finished at 80 % of the swing,
        and lands there; the stance foot keeps its offset (zero after a double support). In double
        support the landed foot's offset returns to zero and the other foot's follows it, their
        difference kept (it is where the feet really are): the plan then holds relative to the
        feet where they landed, like the DCM error measured against the measured support point.
        """
        g = self.gains
        if support != self._support:  # a new phase: remember where it starts
            if self._support in (1, -1):
                self._lead = 1 if self._support > 0 else 0  # the foot that just swung
            self._phase_start = self._offset.copy()
            self._support = support
        s = _smoothstep(phase / 0.8) if support != 0 else _smoothstep(phase)
        if support != 0:
            swing = 1 if support > 0 else 0
            c, s_ = math.cos(heading), math.sin(heading)
            along = clamp(g.step_dcm_forward * (c * dcm_error[0] + s_ * dcm_error[1]), g.max_step)
            across = clamp(g.step_dcm * (-s_ * dcm_error[0] + c * dcm_error[1]), g.max_step)
            target = np.array([c * along - s_ * across, s_ * along + c * across])
            self._offset[swing] = (1.0 - s) * self._phase_start[swing] + s * target
            # Without a double support the foot that just landed keeps its offset into its stance:
            # it returns to zero here instead (after a double support it is zero already).
            self._offset[1 - swing] = (1.0 - s) * self._phase_start[1 - swing]
        else:
            lead, trail = self._lead, 1 - self._lead
            moved = s * self._phase_start[lead]
            self._offset[lead] = self._phase_start[lead] - moved
            self._offset[trail] = self._phase_start[trail] - moved
        return self._offset


def _smoothstep(x: float) -> float:
    """3 x^2 - 2 x^3 on [0, 1], 0 before and 1 after."""
    x = max(0.0, min(1.0, x))
    return x * x * (3.0 - 2.0 * x)


__all__ = ["BalanceFeedback", "BodyState"]
