"""The dynamics calls every analysis makes, in one place: a step that must not fall, a step with its
Jacobians, and the batch walker.

The analyses and the stabilizer take their steps and Jacobians through these functions; which
integrator serves them is the dynamics' choice (:func:`bipedlab.passive.dynamics.get_backend`).
"""

from __future__ import annotations

import numpy as np

from bipedlab.errors import GaitNotFoundError
from bipedlab.passive.dynamics import StepResult, fall_reasons, step_jacobian, step_map, walk_batch
from bipedlab.passive.models.base import WalkerModel

#: central-difference step (state units) where a derivative has no variational form: the slope
#: column of the continuation Jacobian and the independent check of the closed loop
FD_STEP = 1e-6


def step(
    model: WalkerModel,
    x: np.ndarray,
    slope: float,
    u: float | np.ndarray = 0.0,
    *,
    dense: bool = False,
    backend: str | None = None,
) -> StepResult:
    """One step of the step map that must not fall.

    Parameters
    ----------
    model : WalkerModel
    x : ndarray (n_x,)
        Post-impact state (rad, rad/s).
    slope : float
        Ground slope, rad.
    u : float or ndarray (n_u,)
        Input held during the step, N m.
    dense : bool
        Also record the trajectory.
    backend : str, optional
        Integrator (``None``: the dynamics' default).

    Returns
    -------
    StepResult

    Raises
    ------
    GaitNotFoundError
        When the walker falls during the step.
    """
    r = step_map(model, x, slope, u, dense=dense, backend=backend)
    if r.fell:
        raise GaitNotFoundError(f"the walker fell ({r.reason} at t = {r.time:.3f} s)")
    return r


def linearized_step(
    model: WalkerModel,
    x: np.ndarray,
    slope: float,
    u: float | np.ndarray = 0.0,
    *,
    backend: str | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(S(x, u), dS/dx, dS/du)`` of one step, from the variational equations.

    Parameters
    ----------
    model, x, slope, u, backend
        As in :func:`step` (``x`` in rad and rad/s, ``slope`` in rad, ``u`` in N m).

    Returns
    -------
    x_next : ndarray (n_x,)
        Post-impact state after the step.
    A : ndarray (n_x, n_x)
        ``dS/dx`` (1).
    B : ndarray (n_x, n_u)
        ``dS/du`` (state units per N m).

    Raises
    ------
    GaitNotFoundError
        When the walker falls during the step.
    """
    j = step_jacobian(model, x, slope, u, backend=backend)
    return j.result.x, j.A, j.B


__all__ = ["step", "linearized_step", "walk_batch", "fall_reasons", "FD_STEP"]
