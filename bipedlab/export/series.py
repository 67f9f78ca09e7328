"""A walk as the exporters see it: :class:`WalkSeries`, from a plan or from a MuJoCo measurement.

Both sources become the same arrays at their own sample times, so that every exporter
(:mod:`~bipedlab.export.ros2_bag`, :mod:`~bipedlab.export.joint_table`) writes either one:

* :func:`planned_series` — a :class:`~bipedlab.lipm.pattern.WalkPattern` at its samples: joint
  angles, the CoM, the planned ZMP and the planned sole poses (the ankle's projection on the sole);
* :func:`measured_series` — a :class:`~bipedlab.sim.metrics.WalkReport` at its control ticks:
  measured joint angles, speeds and servo torques, the measured CoM, the centre of pressure (NaN
  between contact measurements and without load) and the measured ankle centres with the feet's
  headings.

World frame: x forward, y left, z up, the pattern's origin; SI units; joint angles in the robot's
own convention (:attr:`bipedlab.lipm.robots.Robot.joint_axes`: for the OP3 its MJCF's axes and
names).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.interpolate import CubicSpline

from bipedlab.errors import ParameterError
from bipedlab.lipm.pattern import WalkPattern

PLANNED, MEASURED = "planned", "measured"
"""The two sources of a :class:`WalkSeries`."""


@dataclass(frozen=True, eq=False)
class WalkSeries:
    """A walk sampled at ``time`` (n samples), ready to export.

    Attributes
    ----------
    source : str
        :data:`PLANNED` or :data:`MEASURED`.
    robot : str
        The robot's name.
    joint_names : tuple[str, ...]
        The robot's own leg joint names, in column order.
    time : numpy.ndarray
        (n,) s from the start of the walk, increasing.
    positions : numpy.ndarray
        (n, J) joint angles, rad.
    velocities : numpy.ndarray
        (n, J) joint speeds, rad/s: measured, or for a plan the derivative of the cubic spline
        through the planned angles (:func:`joint_spline`).
    efforts : numpy.ndarray or None
        (n, J) servo torques, N m (measured only).
    com : numpy.ndarray
        (n, 3) CoM, m.
    zmp : numpy.ndarray
        (n, 2) planned ZMP or measured centre of pressure (NaN where none was measured), m.
    left_foot, right_foot : numpy.ndarray
        (n, 4) foot x, y, z (m) and heading (rad): the planned sole point below the ankle, or the
        measured ankle centre.
    """

    source: str
    robot: str
    joint_names: tuple[str, ...]
    time: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray
    efforts: np.ndarray | None
    com: np.ndarray
    zmp: np.ndarray
    left_foot: np.ndarray
    right_foot: np.ndarray

    @property
    def n_samples(self) -> int:
        """Number of samples."""
        return len(self.time)

    @property
    def duration(self) -> float:
        """Time of the last sample, s."""
        return float(self.time[-1])

    @property
    def zmp_name(self) -> str:
        """``"zmp"`` for a plan, ``"cop"`` for a measurement (what the ``zmp`` array holds)."""
        return "zmp" if self.source == PLANNED else "cop"


def joint_spline(time: np.ndarray, positions: np.ndarray) -> CubicSpline:
    """The not-a-knot cubic spline through joint angle samples.

    A spline rather than straight lines between samples: a servo fed linearly interpolated targets
    sees a speed step at every pattern sample (every 10 ms at 100 Hz), which the joints feel as the
    jerk OP3 users report; the planned angles themselves are smooth (minimum-jerk feet, a CoM with a
    continuous acceleration).

    Parameters
    ----------
    time : numpy.ndarray
        (n,) sample times, s, increasing.
    positions : numpy.ndarray
        (n, J) joint angles, rad.

    Returns
    -------
    scipy.interpolate.CubicSpline
        ``spline(t)`` gives (len(t), J) angles in rad, ``spline(t, 1)`` velocities in rad/s.
    """
    return CubicSpline(np.asarray(time, dtype=float), np.asarray(positions, dtype=float), axis=0)


def planned_series(pattern: WalkPattern) -> WalkSeries:
    """The plan ``pattern`` at its own samples; see :class:`WalkSeries`.

    Joint velocities are the derivative of :func:`joint_spline`; efforts are ``None``.

    Parameters
    ----------
    pattern : WalkPattern
        The planned walk.

    Returns
    -------
    WalkSeries
        Source ``"planned"``; arrays copied from the pattern (world frame, m, rad).
    """
    spline = joint_spline(pattern.time, pattern.joint_angles)
    return WalkSeries(
        PLANNED,
        pattern.robot,
        tuple(pattern.joint_names),
        np.array(pattern.time),
        np.array(pattern.joint_angles),
        spline(pattern.time, 1),
        None,
        np.array(pattern.com),
        np.array(pattern.zmp),
        np.array(pattern.left_foot),
        np.array(pattern.right_foot),
    )


def measured_series(report, joint_names: tuple[str, ...]) -> WalkSeries:
    """What MuJoCo measured in ``report`` at its control ticks; see :class:`WalkSeries`.

    Parameters
    ----------
    report : bipedlab.sim.metrics.WalkReport
        From :func:`bipedlab.sim.simulate_walk` (a walk that fell exports up to the fall).
    joint_names : tuple[str, ...]
        The pattern's joint names (the trace's joint columns are in that order).

    Returns
    -------
    WalkSeries
        Source ``"measured"``, at the trace's control ticks; the ``zmp`` array holds the measured
        centre of pressure.

    Raises
    ------
    ParameterError
        When the trace has no joint measurements.
    """
    tr = report.trace
    if tr.joint_angles is None:
        raise ParameterError(
            "report",
            "a trace without joint measurements",
            "a WalkReport from bipedlab.sim.simulate_walk",
        )
    feet = [np.column_stack([tr.feet[:, side], tr.feet_yaw[:, side]]) for side in (0, 1)]
    return WalkSeries(
        MEASURED,
        report.robot,
        tuple(joint_names),
        np.array(tr.time),
        np.array(tr.joint_angles),
        np.array(tr.joint_velocities),
        np.array(tr.joint_torque),
        np.array(tr.com),
        np.array(tr.cop),
        *feet,
    )
