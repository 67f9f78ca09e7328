"""What a simulated walk measured: the per-tick trace and the :class:`WalkReport` summary."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import numpy as np


@dataclass(frozen=True, eq=False)
class WalkTrace:
    """Measurements at every control tick from the start of the walk (arrays with n rows).

    Attributes
    ----------
    time : numpy.ndarray
        (n,) walk time, s (0 = the pattern's t = 0, after settling).
    com : numpy.ndarray
        (n, 3) measured CoM, m.
    cop : numpy.ndarray
        (n, 2) measured centre of pressure of the sole contacts, m (NaN without contact, and on
        the ticks between contact measurements, every ``playback.CONTACT_PERIOD``).
    normal_force : numpy.ndarray
        (n,) total normal force of the sole contacts, N (NaN between contact measurements).
    foot_force : numpy.ndarray
        (n, 2) normal force on the left and right sole, N (NaN between contact measurements).
    zmp_reference : numpy.ndarray
        (n, 2) planned ZMP, m.
    com_reference : numpy.ndarray
        (n, 3) planned CoM, m.
    torso_rpy : numpy.ndarray
        (n, 3) torso roll, pitch, yaw (intrinsic z-y-x), rad.
    feet : numpy.ndarray
        (n, 2, 3) measured left and right ankle centres, m.
    feet_yaw : numpy.ndarray
        (n, 2) measured left and right foot headings, rad.
    support : numpy.ndarray
        (n,) planned support (+1 left, -1 right, 0 double), kept after the plan's end.
    torque_ratio : numpy.ndarray
        (n,) largest ``|torque| / torque limit`` over the leg servos (1: saturated).
    joint_angles, joint_velocities : numpy.ndarray or None
        (n, 12) measured leg joint angles (rad) and speeds (rad/s), in the pattern's joint order and
        convention (:attr:`bipedlab.lipm.pattern.WalkPattern.joint_angles`).
    joint_reference : numpy.ndarray or None
        (n, 12) planned leg joint angles at the ticks, same convention, rad.
    joint_torque : numpy.ndarray or None
        (n, 12) leg servo torques, same convention (positive turns the joint's angle up), N m.
    torque_limit : numpy.ndarray or None
        (12,) the leg servos' torque limits, N m.
    """

    time: np.ndarray
    com: np.ndarray
    cop: np.ndarray
    normal_force: np.ndarray
    foot_force: np.ndarray
    zmp_reference: np.ndarray
    com_reference: np.ndarray
    torso_rpy: np.ndarray
    feet: np.ndarray
    feet_yaw: np.ndarray
    support: np.ndarray
    torque_ratio: np.ndarray
    joint_angles: np.ndarray | None = None
    joint_velocities: np.ndarray | None = None
    joint_reference: np.ndarray | None = None
    joint_torque: np.ndarray | None = None
    torque_limit: np.ndarray | None = None

    @property
    def tilt(self) -> np.ndarray:
        """(n,) angle between the torso's z axis and the vertical, rad."""
        r, p = self.torso_rpy[:, 0], self.torso_rpy[:, 1]
        return np.arccos(np.clip(np.cos(r) * np.cos(p), -1.0, 1.0))


@dataclass(frozen=True, eq=False)
class WalkReport:
    """The outcome of :func:`bipedlab.sim.simulate_walk` (SI units; angles in degrees where named so).

    Attributes
    ----------
    robot : str
    model_source : str
        Where the MuJoCo model came from.
    feedback : bool
        Whether the stabilizer ran.
    push : str
        The push applied ("" for none).
    fell : bool
    fall_time : float | None
        Walk time of the fall, s.
    fall_reason : str
    standing_at_end : bool
        Not fallen and the CoM at rest (< 0.05 m/s) at the end of the hold.
    distance : float
        Path length of the measured midpoint between the feet, sampled in the planned double
        supports and at every planned support exchange, m (the plan's path length is
        :attr:`bipedlab.lipm.pattern.WalkPattern.distance`).
    planned_distance : float
        m.
    duration : float
        Planned walking time, from standing to the ZMP at rest between the final feet, s.
    speed : float
        distance / duration, m/s.
    lateral_drift : float
        Final position error of the midpoint between the feet, across the planned final heading,
        positive to the left, m.
    forward_error : float
        The same, along the planned final heading, m.
    heading_error_deg : float
        Final torso yaw minus planned final pelvis yaw, degrees.
    max_tilt_deg : float
        Largest torso tilt from vertical during the walk and the hold, degrees.
    max_foot_slip : float
        Largest horizontal slide of a foot while it was on the ground as a stance foot, m.
    cop_tracking_rms : float
        RMS distance between the measured centre of pressure and the planned ZMP while walking and
        loaded, each taken relative to its support point (the measured ankles / the planned
        footprints, weighted by the planned load share), m.
    cop_tracking_max : float
        Its maximum, m.
    max_torque_ratio : float
        Largest ``|servo torque| / torque limit`` of the leg servos while walking (1: saturated).
    saturated_fraction : float
        Share of walking ticks with at least one leg servo saturated.
    sim_time : float
        Simulated time including settling and hold, s.
    wall_time : float
        Wall-clock time of the physics loop, s.
    real_time_factor : float
        sim_time / wall_time (with a video, the rendering counts too).
    video : str
        The video written, ``"skipped: <why>"``, or ``""`` when none was asked for.
    trace : WalkTrace
    """

    robot: str
    model_source: str
    feedback: bool
    push: str
    fell: bool
    fall_time: float | None
    fall_reason: str
    standing_at_end: bool
    distance: float
    planned_distance: float
    duration: float
    speed: float
    lateral_drift: float
    forward_error: float
    heading_error_deg: float
    max_tilt_deg: float
    max_foot_slip: float
    cop_tracking_rms: float
    cop_tracking_max: float
    max_torque_ratio: float
    saturated_fraction: float
    sim_time: float
    wall_time: float
    real_time_factor: float
    video: str
    trace: WalkTrace = field(repr=False)

    def summary(self) -> dict:
        """The scalar fields as a JSON-ready dict (no trace; NaN becomes None).

        Returns
        -------
        dict
            Every field except ``trace``, in the units of the class's attributes.
        """
        out = {k: v for k, v in asdict(self).items() if k != "trace"}
        return {
            k: (None if isinstance(v, float) and not math.isfinite(v) else v)
            for k, v in out.items()
        }


def midpoint_path_length(feet: np.ndarray, support: np.ndarray) -> float:
    """Path length of the midpoint between the feet.

    Sampled in double support and at every support exchange (a gait without double support
    exchanges instantly), so the swing foot's travel does not count.

    Parameters
    ----------
    feet : numpy.ndarray
        (n, 2, >= 2) left and right foot positions per tick, world frame, m.
    support : numpy.ndarray
        (n,) support code per tick (+1 left, -1 right, 0 double).

    Returns
    -------
    float
        Length of the polyline through those midpoints, m (0 with fewer than two).
    """
    exchange = np.concatenate([[False], support[1:] != support[:-1]])
    mids = 0.5 * (feet[:, 0, :2] + feet[:, 1, :2])[(support == 0) | exchange]
    return float(np.sum(np.linalg.norm(np.diff(mids, axis=0), axis=1))) if len(mids) > 1 else 0.0


def wrap(angle: float) -> float:
    """Angle wrapped to [-pi, pi].

    Parameters
    ----------
    angle : float
        Angle, rad.

    Returns
    -------
    float
        ``angle`` minus the nearest multiple of 2 pi, rad.
    """
    return float(math.remainder(angle, 2 * math.pi))
