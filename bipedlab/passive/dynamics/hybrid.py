"""The hybrid step map: integrate to an event, apply the jump map, restart. Written once, for any model.

``step_map(model, x, slope, u)`` integrates the swing phase from the post-impact state ``x`` through
the model's phase guards (for the walkers here: mid-stance, then heel strike), applies the impact and
relabelling, and returns a :class:`StepResult`; if a fall guard fires first, or no heel strike comes
within ``t_max``, it returns a :class:`Fall` instead. Falls are outcomes, not exceptions.

Two backends sit behind it, chosen in one place (:func:`~bipedlab.passive.dynamics.get_backend`):
``"heyoka"`` (Taylor integration compiled by LLVM, events located as roots of the Taylor
polynomial, the default where heyoka is installed) and ``"scipy"`` (the reference: ``solve_ivp``
DOP853 with event location). Both run the same hybrid loop: the phase guards in order, each a
terminal event with its direction, the fall guards armed throughout; a phase guard may carry its own
jump, and the last one (heel strike) applies :meth:`~bipedlab.passive.models.base.WalkerModel.impact`.
A phase may also have its own vector field and fall guards (``Guard.constraint``, ``Guard.falls``:
the kneed walker's locked knee), on either backend; ``StepResult.energy_loss`` sums every impact's
loss (``StepResult.impact_losses``). A phase that starts on its guard does not end there at once (a
crossing within ``START_TIME`` of its start is none, as the reference sees none in its first step).
"""

from __future__ import annotations

import math
from typing import Callable

import numpy as np

from bipedlab.errors import ParameterError
from bipedlab.passive.dynamics._backends import get_backend
from bipedlab.passive.dynamics._results import (
    DEFAULT_ATOL,
    DEFAULT_RTOL,
    DEFAULT_T_MAX,
    DENSE_DT,
    REFERENCE_TOL,
    Fall,
    StepResult,
    Trajectory,
    Walk,
)
from bipedlab.passive.models.base import WalkerModel


def step_map(
    model: WalkerModel,
    x: np.ndarray,
    slope: float,
    u: float | np.ndarray = 0.0,
    *,
    dense: bool = False,
    rtol: float | None = None,
    atol: float | None = None,
    t_max: float | None = None,
    backend: str | None = None,
) -> StepResult | Fall:
    """One step of the walker from the post-impact state ``x`` on ``slope`` (rad) with input ``u``.

    Parameters
    ----------
    model : WalkerModel
    x : array (n_x,)
        Initial state (rad, rad/s), normally on the section (just after an impact).
    slope : float
        Ground slope, rad.
    u : float or array (n_u,)
        Inputs held constant during the step (for the torso walker: hip torque, N m).
    dense : bool
        Also return the swing-phase trajectory sampled every 1 ms.
    rtol, atol : float, optional
        Integration tolerances (default: the backend's, :data:`DEFAULT_RTOL` for heyoka,
        :data:`REFERENCE_TOL` for scipy).
    t_max : float, optional
        No heel strike within ``t_max`` (default: the model's ``time_limit``) counts as a fall.
    backend : {"heyoka", "scipy", None}
        Integrator; None: heyoka where installed, else scipy (see ``get_backend``).

    Returns
    -------
    StepResult or Fall
    """
    lo, hi = model.slope_range
    if not (type(slope) is float and lo < slope < hi):
        slope = model.check_slope(slope)
    x = _state(model, x)
    u = _input(model, u)
    if t_max is None:
        t_max = model.time_limit
    if not t_max > 0:
        raise ParameterError("t_max", t_max, "t_max > 0 s")
    b = get_backend(backend)
    rtol, atol = b.tolerances(rtol, atol)
    r = b.step(model, x, slope, u, dense, t_max, rtol, atol)
    if r.fell and r.reason == "integration_failed":
        model.check_state(x)  # a start that is not finite is bad input, not a fall
    return r


_FLOAT64 = np.dtype(np.float64)  # a singleton: "is" is the quick test


def _state(model: WalkerModel, x) -> np.ndarray:
    """``model.check_state(x)``, with a quick accept for a float array of the right shape (the step
    map's common case: a state it returned itself). Its entries are not looked at here: a state
    that is not finite fails the integration, and :func:`step_map` then checks it in full."""
    if (
        type(x) is np.ndarray
        and x.dtype is _FLOAT64
        and x.ndim == 1
        and x.size == 2 * len(model.coordinate_names)
    ):
        return x
    return model.check_state(x)


_ONE = {}  # float -> the 1-input array (read-only, shared): inputs are mostly 0 or a few values


def _input(model: WalkerModel, u) -> np.ndarray:
    """``model.check_input(u)``, with a quick path for a finite float on a one-input model."""
    if type(u) is float and len(model.input_names) == 1 and math.isfinite(u):
        a = _ONE.get(u)
        if a is None:
            if len(_ONE) > 256:
                _ONE.clear()
            a = _ONE[u] = np.array([u])
            a.flags.writeable = False
        return a
    return model.check_input(u)


def simulate(
    model: WalkerModel,
    x0: np.ndarray,
    slope: float,
    n_steps: int,
    *,
    controller: Callable[[int, np.ndarray], float | np.ndarray] | None = None,
    dense: bool = False,
    **kwargs,
) -> Walk:
    """Walk ``n_steps`` steps from ``x0``: repeated :func:`step_map`, stopping at a fall.

    Parameters
    ----------
    model : WalkerModel
        The walker.
    x0 : array_like
        Initial post-impact state ``(n_x,)``, rad and rad/s.
    slope : float
        Slope angle, rad.
    n_steps : int
        Steps to walk, >= 0.
    controller : callable, optional
        ``controller(k, x_k)`` gives the input (N m) held during step ``k``; default 0.
    dense : bool
        Keep each step's swing-phase samples.
    **kwargs
        Passed to :func:`step_map` (``rtol``, ``atol``, ``t_max``, ``backend``).

    Returns
    -------
    Walk
        The states, inputs, completed steps and the fall, if any (a fall is an outcome).

    Raises
    ------
    ParameterError
        If ``n_steps`` is not an integer >= 0, or ``x0``, ``slope`` or an input is invalid.
    """
    if int(n_steps) != n_steps or n_steps < 0:
        raise ParameterError("steps", n_steps, "an integer >= 0")
    x = model.check_state(x0)
    states, inputs, results = [x], [], []
    fall = None
    for k in range(int(n_steps)):
        u = 0.0 if controller is None else controller(k, x)
        r = step_map(model, x, slope, u, dense=dense, **kwargs)
        inputs.append(np.atleast_1d(np.asarray(u, dtype=float)))
        results.append(r)
        if r.fell:
            fall = r
            break
        x = r.x
        states.append(x)
    width = inputs[0].size if inputs else max(int(getattr(model, "n_u", 1)), 1)
    return Walk(
        states=np.array(states),
        inputs=np.array(inputs, dtype=float).reshape(len(inputs), width),
        steps=tuple(r for r in results if not r.fell),
        fall=fall,
    )


__all__ = [
    "step_map",
    "simulate",
    "StepResult",
    "Fall",
    "Walk",
    "Trajectory",
    "DEFAULT_RTOL",
    "DEFAULT_ATOL",
    "REFERENCE_TOL",
    "DEFAULT_T_MAX",
    "DENSE_DT",
]
