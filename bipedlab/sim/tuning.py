"""Gaits tuned in MuJoCo: what each robot walks with by default in ``bipedlab sim``.

The robot descriptions' default gaits (:attr:`bipedlab.lipm.robots.Robot.gait`) are the open-loop
gaits validated here. In MuJoCo the OP3's servos (5 N m, 1.084 N m s/rad of joint damping,
0.045 kg m^2 of rotor inertia) cannot move a swing leg through the description's 0.25 s swing: the
servos saturate, steps land short and the open-loop walk falls. The gaits below were found by
sweeping step length, single and double support and step height on the 2.8 m walk (see
:mod:`bipedlab.sim.study`):

* ``op3`` open loop (the description's default): 0.08 m steps, T_s = 0.30 s, T_d = 0.05 s, 0.03 m
  lift (~0.21 m/s);
* ``op3`` with feedback: 0.10 m steps, T_s = 0.32 s, no double support, 0.025 m lift and 0.25 s start
  and stop shifts (~0.26 m/s): faster than the servos can follow open loop (the swing servos
  saturate ~60 % of the time and steps land ~8 % short), which the stabilizer makes up for;
* ``af10``: the paper's demo as described (0.2 m, 0.05 m, T_s = 0.34 s, z_c = 0.3 m).

Every other robot, the Booster T1 included, walks its derived gait untuned
(:func:`bipedlab.lipm.robots.derive_gait`): with ``--feedback`` the T1 walks the 2.8 m, the 90 deg
turn over 1.5 m and a 5 N s lateral push at 4 s on it, with the stabilizer's gains scaled to its
mass and servos (:func:`bipedlab.sim.feedback.robot_gains`).
"""

from __future__ import annotations

from dataclasses import replace

from bipedlab.lipm.robots import Robot, get_robot

SIM_GAITS: dict[tuple[str, bool], dict[str, float]] = {
    # ("op3", False) is the robot description's own default gait (validated here)
    ("op3", True): dict(
        step_length=0.10,
        single_support=0.32,
        double_support=0.0,
        step_height=0.025,
        start_shift=0.25,
        stop_shift=0.25,
    ),
}
"""Gait changes per (robot, feedback) over the robot's default gait; absent: none."""


def sim_robot(robot: Robot | str, feedback: bool = False) -> Robot:
    """``robot`` with its default gait replaced by the one tuned in MuJoCo (:data:`SIM_GAITS`).

    Parameters
    ----------
    robot : Robot or str
        A robot or a name/model path for :func:`~bipedlab.lipm.robots.get_robot`.
    feedback : bool
        Whether the walk runs with the feedback stabilizer (the tuned gaits differ).

    Returns
    -------
    Robot
        A copy with the tuned gait, or the robot unchanged when none is tuned for it.
    """
    robot = get_robot(robot)
    changes = SIM_GAITS.get((robot.name, bool(feedback)))
    return replace(robot, gait=robot.gait.with_(**changes)) if changes else robot
