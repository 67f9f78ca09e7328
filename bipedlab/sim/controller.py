"""The one protocol every controller the MuJoCo loop runs follows: :class:`Controller`.

A controller turns a :class:`~bipedlab.sim.sensing.Measurement` into leg-joint targets every control
tick. Three implement it: the planned walk played back open loop
(:class:`~bipedlab.sim.playback.PlannedWalk`), walking on command
(:class:`~bipedlab.sim.command_walk.CommandedWalk`, the
:class:`~bipedlab.lipm.walking_controller.WalkingController` with its servo feedforward), and a
planned walk's footsteps walked by that controller
(:class:`~bipedlab.sim.command_walk.FootstepWalk`). The loop
(:func:`bipedlab.sim.engine.run`) owns the clock, the sensors, the servos, the pushes, the fall
checks and the trace; a controller owns only its decisions.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from bipedlab.sim.sensing import Measurement

__all__ = ["Controller", "Reference", "StartPose", "Targets"]


@dataclass(frozen=True)
class StartPose:
    """Where a walk starts: the pelvis (level) and the leg joints; the loop lowers it onto the floor.

    Attributes
    ----------
    pelvis : numpy.ndarray
        (3,) pelvis origin, world frame, m.
    yaw : float
        Pelvis heading, rad.
    joint_angles : numpy.ndarray
        (12,) leg joint angles, pattern convention, rad.
    """

    pelvis: np.ndarray
    yaw: float
    joint_angles: np.ndarray


@dataclass(frozen=True)
class Targets:
    """A controller's output for one tick.

    Attributes
    ----------
    joint_angles : numpy.ndarray
        (12,) leg joint targets, pattern convention, rad.
    torque : numpy.ndarray or None
        (12,) feedforward torques the servos should add, pattern convention, N m (a position servo
        gets ``torque / kp`` added to its target).
    """

    joint_angles: np.ndarray
    torque: np.ndarray | None = None


@dataclass(frozen=True)
class Reference:
    """What the controller plans at this tick, recorded beside the measurement.

    Attributes
    ----------
    com : numpy.ndarray
        (3,) reference CoM, m.
    zmp : numpy.ndarray
        (2,) reference ZMP, m.
    support : int
        Planned support: +1 left, -1 right, 0 double.
    command : tuple[float, float, float]
        The velocity command in effect (vx, vy m/s, wz rad/s); zeros for a planned walk.
    rate_limited : bool
        Whether the targets were slowed to the servos' speed.
    """

    com: np.ndarray
    zmp: np.ndarray
    support: int
    command: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rate_limited: bool = False


class Controller(Protocol):
    """What :func:`bipedlab.sim.engine.run` needs of a controller."""

    dt: float
    """Control period, s (a multiple of the physics step)."""

    def start_pose(self) -> StartPose:
        """The pose the walk starts in (called once, before the first tick)."""

    def step(self, sensed: Measurement) -> Targets:
        """The targets for the next ``dt`` from what is measured now (``sensed.time`` < 0 while
        the robot settles before the walk)."""

    def reference(self) -> Reference:
        """The plan at the last :meth:`step`."""

    def finished(self, sensed: Measurement) -> bool:
        """Whether the walk is over (the loop stops at the first True)."""

    def gait_phase(self) -> tuple[int, float]:
        """(steps landed so far, share of the current step elapsed), for pushes at a gait phase."""
