"""Step-to-step control of a walker: stabilizer designs (pole placement, deadbeat, LQR), closed-loop
walks with disturbances, and robustness studies."""

from bipedlab.passive.control.closed_loop import ClosedLoopWalk, closed_loop_walk
from bipedlab.passive.control.robustness import RobustnessStudy, robustness_study
from bipedlab.passive.control.stabilizer import Stabilizer, linearize, stabilize

__all__ = [
    "Stabilizer", "stabilize", "linearize",
    "ClosedLoopWalk", "closed_loop_walk",
    "RobustnessStudy", "robustness_study",
]
