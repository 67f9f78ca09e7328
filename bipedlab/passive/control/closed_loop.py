"""Closed-loop walking: the step-to-step stabilizer in the loop, with disturbances.

At each heel strike the controller measures the post-impact state ``x_k`` (optionally with seeded
Gaussian noise), sets ``u_k = u* - L (x_k - x*)`` (optionally saturated at ``+/- torque_limit``) and
holds it for the step. The walking itself is :func:`bipedlab.passive.dynamics.hybrid.simulate` with a
controller callback; disturbances that change the state or the ground between steps (a push, a slope
change) split the walk into segments, each one a ``simulate`` call from where the last one ended.
Falls are outcomes (``fell``, ``fall_reason``), not exceptions.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Sequence

import numpy as np

from bipedlab.errors import ParameterError, check_range, check_seed
from bipedlab.passive.control.stabilizer import Stabilizer, stabilize
from bipedlab.passive.dynamics.hybrid import Fall, StepResult, Walk, simulate
from bipedlab.passive.models.base import WalkerModel

#: steps between the checks of ``stop_below``
STOP_CHECK = 5


@dataclass(frozen=True)
class Push:
    """An impulsive push: the rates jump by ``velocity_change`` (rad/s, one per coordinate:
    ``dth1, dth2, dth3``) at the start of step ``step``, before the controller measures the state."""

    step: int
    velocity_change: tuple[float, ...]


@dataclass(frozen=True)
class SlopeChange:
    """The ground slope becomes ``slope`` from step ``step`` on (the stabilizer is not redesigned).

    Attributes
    ----------
    step : int
        The first step on the new slope, ``0 .. n_steps - 1``.
    slope : float
        The new ground slope, rad, in the model's range.
    """

    step: int
    slope: float


@dataclass(frozen=True, eq=False)
class ClosedLoopWalk:
    """A closed-loop walk.

    Attributes
    ----------
    stabilizer : Stabilizer
        The controller (``method = "none"`` for the passive walker).
    states : ndarray (steps_walked + 1, n_x)
        Post-impact state at the start of each step (after any push), the last one where the walk
        ended (the start of the step that fell, if it fell).
    torques : ndarray (n_started,)
        Input applied during each started step (after saturation), N m.
    commanded : ndarray (n_started,)
        Input the linear law asked for (before saturation), N m.
    saturated : ndarray (n_started,) of bool
        Steps whose command exceeded the torque limit.
    errors : ndarray (steps_walked + 1,)
        ``|x_k - x*|`` (2-norm in state coordinates).
    work : ndarray (steps_walked,)
        Work done by the actuator during each completed step, J.
    impact_loss : ndarray (steps_walked,)
        Kinetic energy lost at each heel strike, J.
    step_times : ndarray (steps_walked,)
        Duration of each step, s.
    step_lengths : ndarray (steps_walked,)
        Distance between the feet at each heel strike, m.
    fall : Fall | None
    slopes : ndarray (n_started,)
        Ground slope of each step, rad.
    torque_limit : float | None
    stopped_converged : bool
        The walk stopped early because the error fell below ``stop_below``.
    """

    stabilizer: Stabilizer
    states: np.ndarray
    torques: np.ndarray
    commanded: np.ndarray
    saturated: np.ndarray
    errors: np.ndarray
    work: np.ndarray
    impact_loss: np.ndarray
    step_times: np.ndarray
    step_lengths: np.ndarray
    fall: Fall | None
    slopes: np.ndarray
    torque_limit: float | None = None
    stopped_converged: bool = False
    events: tuple[str, ...] = field(default=())

    @property
    def fell(self) -> bool:
        """Whether the walk ended in a fall (:attr:`fall` is set)."""
        return self.fall is not None

    @property
    def steps_walked(self) -> int:
        """Steps completed (a step that fell does not count)."""
        return len(self.step_times)

    @property
    def final_error_norm(self) -> float:
        """``|x_k - x*|`` where the walk ended (2-norm, rad and rad/s mixed)."""
        return float(self.errors[-1])

    @property
    def max_abs_torque(self) -> float:
        """Largest ``|u|`` applied over the walk, N m (0 for an empty walk)."""
        return float(np.max(np.abs(self.torques))) if self.torques.size else 0.0

    def to_dict(self) -> dict[str, Any]:
        """Plain-JSON summary with per-step series.

        Returns
        -------
        dict
            The controller, its gain and gait; the outcome (``fell``, ``fall_reason``, ``fall_time`` s,
            ``steps_walked``, ``stopped_converged``, ``final_error_norm``); the effort
            (``max_abs_torque`` N m, ``torque_limit``, ``saturated_steps``, ``total_work`` and
            ``total_abs_work`` J); and every series of the attributes, as lists.
        """
        return {
            "controller": self.stabilizer.method,
            "gain": self.stabilizer.L.ravel().tolist(),
            "gait_state": self.stabilizer.x_star.tolist(),
            "fell": self.fell,
            "fall_reason": self.fall.reason if self.fall else None,
            "fall_time": self.fall.time if self.fall else None,
            "steps_walked": self.steps_walked,
            "stopped_converged": self.stopped_converged,
            "final_error_norm": self.final_error_norm,
            "max_abs_torque": self.max_abs_torque,
            "torque_limit": self.torque_limit,
            "saturated_steps": int(np.count_nonzero(self.saturated)),
            "total_work": float(np.sum(self.work)),
            "total_abs_work": float(np.sum(np.abs(self.work))),
            "states": self.states.tolist(),
            "torques": self.torques.tolist(),
            "commanded_torques": self.commanded.tolist(),
            "saturated": self.saturated.tolist(),
            "errors": self.errors.tolist(),
            "work": self.work.tolist(),
            "impact_loss": self.impact_loss.tolist(),
            "step_times": self.step_times.tolist(),
            "step_lengths": self.step_lengths.tolist(),
            "slopes": self.slopes.tolist(),
            "events": list(self.events),
        }


def closed_loop_walk(
    model: WalkerModel,
    slope: float,
    n_steps: int,
    *,
    controller: str | Stabilizer | None = None,
    gain: Sequence[float] | None = None,
    perturbation: Sequence[float] | None = None,
    x0: Sequence[float] | None = None,
    torque_limit: float | None = None,
    noise: float = 0.0,
    seed: int = 0,
    push: Push | None = None,
    slope_change: SlopeChange | None = None,
    stop_below: float | None = None,
    gait: str = "long",
    backend: str | None = None,
    **design: Any,
) -> ClosedLoopWalk:
    """Walk ``n_steps`` steps under the stabilizer, from ``x0`` (default the gait) plus ``perturbation``.

    At each heel strike ``k`` the controller measures the post-impact state (plus noise) and holds
    ``u_k = u* - L (x_k - x*)`` (torque between the torso and the stance leg, N m, positive as in
    the model) over the step, saturated at ``torque_limit``. A fall ends the walk and is returned,
    not raised.

    Parameters
    ----------
    model : WalkerModel
    slope : float
        Slope of the gait being stabilized (and of the ground until a ``slope_change``), rad.
    n_steps : int
        Steps to walk, >= 1.
    controller : {"pole", "lqr", "deadbeat", "gain", "none"} or Stabilizer, optional
        A name designs one with :func:`~bipedlab.passive.control.stabilizer.stabilize` (``design``
        keywords: ``poles``, ``Q``, ``R``; default as there); a :class:`Stabilizer` is used as it is.
    gain : sequence of n_x floats, optional
        The gain ``L`` of ``controller="gain"`` (N m/rad, N m s/rad).
    perturbation : sequence of n_x floats, optional
        Initial state ``x0 = x* + perturbation`` (rad, rad/s). A perturbation with
        ``d1 + d2 != 0`` starts the walker off the section (swing foot off the ground).
    x0 : sequence of n_x floats, optional
        Initial post-impact state instead of the gait ``x*`` (the controller still regulates to
        ``x*``).
    torque_limit : float, optional
        Saturate ``|u|`` at this, N m (saturated steps are reported).
    noise : float
        Standard deviation of Gaussian noise added to each measured state component (rad, rad/s),
        drawn from ``numpy.random.default_rng(seed)``.
    seed : int
        Seed of the noise (default 0).
    push : Push, optional
        A velocity change at the start of one step.
    slope_change : SlopeChange, optional
    stop_below : float, optional
        Stop early once ``|x_k - x*|`` falls below this (the walk has converged; used by the
        robustness study). Checked every ``STOP_CHECK`` (5) steps.
    gait : str
        The family whose gait is stabilized when a controller is designed here (default
        ``"long"``).
    backend : str, optional
        ``"heyoka"`` or ``"scipy"`` (default: the best installed).
    **design
        Passed to :func:`~bipedlab.passive.control.stabilizer.stabilize`.

    Returns
    -------
    ClosedLoopWalk

    Raises
    ------
    ParameterError
        Any input out of range (checked before the gait search), naming it.
    GaitNotFoundError
        No gait to stabilize at ``slope``.
    """
    n_steps = check_held_steps(n_steps)
    # check everything before the (slow) gait search
    if isinstance(controller, Stabilizer) and gain is not None:
        raise ParameterError("gain", gain, "no gain with a ready Stabilizer")
    if torque_limit is not None:
        torque_limit = check_range(
            "torque_limit", torque_limit, 0.0, None, low_open=True, unit="N m"
        )
    noise = check_range("noise", noise, 0.0, None, unit="rad, rad/s")
    seed = check_seed(seed)
    if stop_below is not None:
        stop_below = check_range("stop_below", stop_below, 0.0, None, low_open=True)
    if perturbation is not None:
        perturbation = model.check_state(perturbation, "perturbation")
    if x0 is not None:
        x0 = model.check_state(x0, "x0")
    if push is not None:
        _check_push(push, model, n_steps)
    if slope_change is not None:
        if int(slope_change.step) != slope_change.step or not 0 <= slope_change.step < n_steps:
            raise ParameterError(
                "slope_change.step",
                slope_change.step,
                f"an integer 0..{n_steps - 1} (a step of the walk)",
            )
        try:
            model.check_slope(slope_change.slope)
        except ParameterError as exc:
            raise ParameterError("slope_change.slope", slope_change.slope, exc.valid) from None
    ground = model.check_slope(slope)
    if isinstance(controller, Stabilizer):
        stab = controller
    else:
        stab = stabilize(model, slope, controller, gain=gain, gait=gait, backend=backend, **design)
    x = stab.x_star.copy() if x0 is None else x0
    if perturbation is not None:
        x = x + perturbation
    breaks = {n_steps}
    if push is not None:
        breaks.add(int(push.step))
    if slope_change is not None:
        breaks.add(int(slope_change.step))
    if stop_below is not None:
        breaks.update(range(STOP_CHECK, n_steps, STOP_CHECK))
    rng = np.random.default_rng(seed)
    commanded: list[float] = []

    def control_law(k: int, xk: np.ndarray) -> np.ndarray:
        measured = xk + rng.normal(0.0, noise, xk.shape) if noise > 0 else xk
        u = stab.u(measured)
        commanded.append(u.copy())
        return u if torque_limit is None else np.clip(u, -torque_limit, torque_limit)

    states, inputs, steps, slopes, events = [x], [], [], [], []
    fall: Fall | None = None
    converged = False
    bounds = sorted(breaks | {0})
    for start, end in zip(bounds, bounds[1:]):
        if push is not None and push.step == start:
            x = x.copy()
            x[model.n_q :] += np.asarray(push.velocity_change, dtype=float)
            states[-1] = x
            events.append(f"step {start}: push, rate change {list(push.velocity_change)} rad/s")
        if slope_change is not None and slope_change.step == start:
            ground = float(slope_change.slope)
            events.append(f"step {start}: slope {ground:g} rad")
        walk: Walk = simulate(
            model, x, ground, end - start, controller=control_law, backend=backend
        )
        states.extend(walk.states[1:])
        inputs.extend(walk.inputs)
        steps.extend(walk.steps)
        slopes.extend([ground] * len(walk.inputs))
        x = walk.states[-1]
        if walk.fell:
            fall = walk.fall
            break
        if (
            stop_below is not None
            and end < n_steps
            and np.linalg.norm(x - stab.x_star) < stop_below
        ):
            converged = True
            break
    X = np.array(states)
    n_u = int(model.n_u)
    U = np.array(inputs, dtype=float).reshape(len(inputs), n_u)
    C = np.array(commanded, dtype=float).reshape(len(commanded), n_u)
    return ClosedLoopWalk(
        stabilizer=stab,
        states=X,
        torques=_squeeze(U),
        commanded=_squeeze(C),
        saturated=np.any(np.abs(C) > torque_limit, axis=1)
        if torque_limit
        else np.zeros(len(C), bool),
        errors=np.linalg.norm(X - stab.x_star, axis=1),
        work=np.array([_actuator_work(model, X[i], s, U[i]) for i, s in enumerate(steps)]),
        impact_loss=np.array([s.energy_loss for s in steps]),
        step_times=np.array([s.time for s in steps]),
        step_lengths=np.array([s.step_length for s in steps]),
        fall=fall,
        slopes=np.array(slopes),
        torque_limit=torque_limit,
        stopped_converged=converged,
        events=tuple(events),
    )


def _actuator_work(model: WalkerModel, x0: np.ndarray, step: StepResult, u: np.ndarray) -> float:
    """Work of the constant input over a step: ``(B_q u) . (q^- - q_0)`` (exact for a constant
    input matrix, as the torso walker's relative joint torque), J."""
    n = model.n_q
    return float((model.input_matrix(x0[:n]) @ u) @ (step.x_minus[:n] - x0[:n]))


#: most steps a walk holds in memory: each costs about 1 kB (its StepResult, its state row and their
#: JSON), so this is about 1 GB; longer walks are refused rather than exhausting the machine
MAX_HELD_STEPS = 1_000_000


def check_held_steps(n_steps, name: str = "steps") -> int:
    """``n_steps`` as an int in ``0 .. MAX_HELD_STEPS``, else :class:`ParameterError` naming ``name``.

    Parameters
    ----------
    n_steps : int
        Steps of a walk whose per-step results are kept.
    name : str
        The option or argument name for the error.

    Returns
    -------
    int
    """
    try:
        ok = int(n_steps) == n_steps and n_steps >= 0
    except (TypeError, ValueError):
        ok = False
    if not ok or n_steps > MAX_HELD_STEPS:
        raise ParameterError(
            name,
            n_steps,
            f"an integer 0 <= steps <= {MAX_HELD_STEPS:,} (every step's "
            "result is held in memory, about 1 kB each: the limit is about 1 GB)",
        )
    return int(n_steps)


def _check_push(push: Push, model: WalkerModel, n_steps: int) -> None:
    if int(push.step) != push.step or not 0 <= push.step < n_steps:
        raise ParameterError(
            "push.step", push.step, f"an integer 0..{n_steps - 1} (a step of the walk)"
        )
    dv = np.asarray(push.velocity_change, dtype=float)
    if dv.shape != (model.n_q,) or not np.all(np.isfinite(dv)):
        names = ", ".join(model.state_names[model.n_q :])
        raise ParameterError(
            "push", push.velocity_change, f"{model.n_q} finite rate changes ({names}), rad/s"
        )


def _squeeze(U: np.ndarray) -> np.ndarray:
    return U[:, 0] if U.ndim == 2 and U.shape[1] == 1 else U
