"""Step-to-step control of a walker: stabilizer designs (pole placement, deadbeat, LQR) on the
linearized step map, closed-loop walks with disturbances, and robustness studies.

Figures: :func:`bipedlab.viz.passive_analysis.plot_robustness` and :mod:`bipedlab.viz.control_plots`.
"""

from bipedlab.passive.control.closed_loop import ClosedLoopWalk, Push, SlopeChange, closed_loop_walk
from bipedlab.passive.control.robustness import (
    Margin,
    RobustnessStudy,
    robustness_study,
    survival_margin,
)
from bipedlab.passive.control.stabilizer import (
    CONTROLLERS,
    Stabilizer,
    closed_loop_eigenvalues,
    closed_loop_jacobian,
    design_deadbeat,
    design_lqr,
    design_pole_placement,
    linearize,
    nonlinear_closed_loop_eigenvalues,
    stabilize,
)

__all__ = [
    "Stabilizer",
    "stabilize",
    "linearize",
    "CONTROLLERS",
    "design_pole_placement",
    "design_deadbeat",
    "design_lqr",
    "closed_loop_eigenvalues",
    "closed_loop_jacobian",
    "nonlinear_closed_loop_eigenvalues",
    "ClosedLoopWalk",
    "closed_loop_walk",
    "Push",
    "SlopeChange",
    "RobustnessStudy",
    "Margin",
    "robustness_study",
    "survival_margin",
]
