"""Dynamics of a walker: the hybrid step map, its outcomes, batches of walks, and its Jacobians.

``step_map(model, x, slope, u)`` is the one expensive primitive every analysis calls: integrate the
swing phase through the model's guards, apply the impact and relabelling, and return a
:class:`StepResult`, or a :class:`Fall` with its reason and time. :func:`walk_batch` walks many
states at once; :func:`step_jacobian` gives ``dS/dx`` and ``dS/du``. The integrator behind them is
chosen by :func:`get_backend` (heyoka where installed, else scipy; ``BIPEDLAB_BACKEND=scipy`` forces
scipy). Compiled heyoka integrators are cached on disk under ``$BIPEDLAB_CACHE/heyoka`` (see
:mod:`bipedlab.passive.dynamics._cache`).
"""

from bipedlab.passive.dynamics._backends import get_backend, heyoka_available
from bipedlab.passive.dynamics.batch import BatchWalk, fall_reasons, walk_batch
from bipedlab.passive.dynamics.hybrid import (
    DEFAULT_ATOL,
    DEFAULT_RTOL,
    REFERENCE_TOL,
    Fall,
    StepResult,
    Trajectory,
    Walk,
    simulate,
    step_map,
)
from bipedlab.passive.dynamics.variational import (
    StepJacobian,
    floquet_multipliers,
    step_jacobian,
)

__all__ = [
    "step_map",
    "simulate",
    "walk_batch",
    "BatchWalk",
    "fall_reasons",
    "StepResult",
    "Fall",
    "Walk",
    "Trajectory",
    "StepJacobian",
    "step_jacobian",
    "floquet_multipliers",
    "get_backend",
    "heyoka_available",
    "DEFAULT_RTOL",
    "DEFAULT_ATOL",
    "REFERENCE_TOL",
]
