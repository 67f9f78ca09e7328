"""3D linear-inverted-pendulum walking (paper 002): footsteps, CoM pattern, leg IK.

Pipeline: :class:`Robot` (``get_robot("af10" | "op3")``) -> :class:`FootstepPlan` (straight, arc, goal,
waypoints; start with a small step, stop with a capture step) -> support phases -> CoM in closed form
(:mod:`~bipedlab.lipm.pendulum`, eqs. 11-15) -> swing feet -> leg IK (:mod:`~bipedlab.lipm.kinematics`,
eqs. 5-8 and a 6-DOF analytic solver) -> :class:`WalkPattern`. :func:`plan_walk` runs it all.

Frames: world and pelvis frames have x forward, y left, z up (ROS/MuJoCo); the paper's x is lateral
and y forward. SI units, radians. ZMP preview control (the second generator) is in
:mod:`bipedlab.lipm.preview`. Walking on command: :class:`WalkingController` (velocity commands,
footsteps replanned every tick from the measured DCM, :mod:`~bipedlab.lipm.dcm`; or a footstep plan
followed with the same feedback, :meth:`WalkingController.follow`), with the ankle and hip strategies
of :mod:`~bipedlab.lipm.balance` as tilts of the pelvis and soles.
What a robot walks with (gait, gains, controller parameters, servo settings, export units) is its
:class:`RobotProfile` (:mod:`~bipedlab.lipm.profile`: derived by rules, or read from a file).
"""

from bipedlab.lipm.balance import BalanceGains
from bipedlab.lipm.dcm import dcm, natural_frequency
from bipedlab.lipm.footsteps import (
    FootstepPlan,
    PathLeg,
    SupportPhases,
    TransitionSizing,
    arc_plan,
    goal_plan,
    place_footprints,
    plan_path,
    straight_plan,
    support_phases,
    transition_sizing,
    waypoint_plan,
)
from bipedlab.lipm.kinematics import (
    LEFT,
    RIGHT,
    SagittalIK,
    leg_fk,
    leg_points,
    pelvis_position,
    sagittal_leg_ik,
    solve_leg_ik,
    walk_ik,
)
from bipedlab.lipm.pattern import WalkPattern, generate_pattern, plan_walk
from bipedlab.lipm.pendulum import (
    GRAVITY,
    Primitive,
    lipm_state,
    orbital_energy,
    periodic_state,
    time_constant,
    transition_matrix,
    walking_primitive,
)
from bipedlab.lipm.profile import (
    RobotProfile,
    ServoSettings,
    ServoUnits,
    derive_profile,
    load_profile,
    robot_profile,
)
from bipedlab.lipm.robots import ROBOT_NAMES, GaitDefaults, Robot, StepLimits, get_robot
from bipedlab.lipm.walking_controller import MeasuredState, WalkingController, WalkingParams

__all__ = [
    "GRAVITY",
    "LEFT",
    "RIGHT",
    "ROBOT_NAMES",
    "BalanceGains",
    "RobotProfile",
    "ServoSettings",
    "ServoUnits",
    "FootstepPlan",
    "GaitDefaults",
    "MeasuredState",
    "PathLeg",
    "Primitive",
    "Robot",
    "SagittalIK",
    "StepLimits",
    "SupportPhases",
    "TransitionSizing",
    "WalkPattern",
    "WalkingController",
    "WalkingParams",
    "arc_plan",
    "dcm",
    "derive_profile",
    "load_profile",
    "natural_frequency",
    "robot_profile",
    "generate_pattern",
    "get_robot",
    "goal_plan",
    "leg_fk",
    "leg_points",
    "lipm_state",
    "orbital_energy",
    "pelvis_position",
    "periodic_state",
    "place_footprints",
    "plan_path",
    "plan_walk",
    "sagittal_leg_ik",
    "solve_leg_ik",
    "straight_plan",
    "support_phases",
    "time_constant",
    "transition_matrix",
    "transition_sizing",
    "walk_ik",
    "walking_primitive",
    "waypoint_plan",
]
