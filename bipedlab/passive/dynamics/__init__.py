"""Dynamics of a walker: the hybrid step map, its outcomes, and its Jacobians.

``step_map(model, x, slope, u)`` is the one expensive primitive every analysis calls: integrate the
swing phase through the model's guards, apply the impact and relabelling, and return a
:class:`StepResult`, or a :class:`Fall` with its reason and time.
"""

from bipedlab.passive.dynamics.hybrid import (DEFAULT_ATOL, DEFAULT_RTOL, Fall, StepResult, Trajectory,
                                              Walk, simulate, step_map)
from bipedlab.passive.dynamics.variational import StepJacobian, exact_jacobian, step_jacobian

__all__ = [
    "step_map", "simulate", "StepResult", "Fall", "Walk", "Trajectory",
    "StepJacobian", "step_jacobian", "exact_jacobian", "DEFAULT_RTOL", "DEFAULT_ATOL",
]
