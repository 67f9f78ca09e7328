"""The hybrid step map: integrate to an event, apply the jump map, restart. Written once, for any model.

``step_map(model, x, slope, u)`` integrates the swing phase from the post-impact state ``x`` through
the model's phase guards (for the walkers here: mid-stance, then heel strike), applies the impact and
relabelling, and returns a :class:`StepResult`; if a fall guard fires first, or no heel strike comes
within ``t_max``, it returns a :class:`Fall` instead. Falls are outcomes, not exceptions.

Two integrators sit behind it: ``"scipy"`` (the reference, ``solve_ivp`` DOP853 with event location)
and ``"kernel"`` (the compiled one, see :mod:`bipedlab.passive.dynamics.kernel`) when it is available.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np
from scipy.integrate import solve_ivp

from bipedlab.errors import ParameterError
from bipedlab.passive.models.base import WalkerModel

DEFAULT_RTOL = 1e-12
DEFAULT_ATOL = 1e-12
DEFAULT_T_MAX = 5.0  # s: no heel strike within this is a fall
DENSE_DT = 1e-3  # s: sampling of the dense trajectory


@dataclass(frozen=True)
class Trajectory:
    """Swing-phase samples of one or more steps: ``t`` (n,), s and ``x`` (n, n_x)."""

    t: np.ndarray
    x: np.ndarray
    events: tuple[tuple[str, float], ...] = ()


@dataclass(frozen=True)
class StepResult:
    """One completed step.

    Attributes
    ----------
    x : ndarray (n_x,)
        State just after heel strike (relabelled): the next step's initial state.
    time : float
        Step duration, s.
    x_minus : ndarray (n_x,)
        State just before heel strike.
    step_length : float
        Distance between the feet at heel strike, m.
    energy_loss : float
        Kinetic energy lost at impact, J (>= 0).
    trajectory : Trajectory | None
        Dense swing-phase samples, when asked for.
    """

    x: np.ndarray
    time: float
    x_minus: np.ndarray
    step_length: float
    energy_loss: float
    trajectory: Trajectory | None = None
    fell: bool = field(default=False, init=False)


@dataclass(frozen=True)
class Fall:
    """The walker fell during a step: ``reason`` (guard name or ``"no_heel_strike"``) at ``time`` (s)."""

    reason: str
    time: float
    x: np.ndarray
    trajectory: Trajectory | None = None
    fell: bool = field(default=True, init=False)


def step_map(model: WalkerModel, x: np.ndarray, slope: float, u: float | np.ndarray = 0.0, *,
             dense: bool = False, t_max: float | None = None, rtol: float = DEFAULT_RTOL,
             atol: float = DEFAULT_ATOL, backend: str | None = None) -> StepResult | Fall:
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
    t_max : float, optional
        No heel strike within ``t_max`` (default: the model's ``time_limit``) counts as a fall.
    backend : {"kernel", "scipy", None}
        Integrator; None picks the compiled kernel when available, else scipy.
    """
    slope = model.check_slope(slope)
    x = model.check_state(x)
    u = model.check_input(u)
    if t_max is None:
        t_max = model.time_limit
    if not t_max > 0:
        raise ParameterError("t_max", t_max, "t_max > 0 s")
    integrate = _select_backend(backend)
    return integrate(model, x, slope, u, dense, t_max, rtol, atol)


def finish_step(model: WalkerModel, x_minus: np.ndarray, t: float,
                trajectory: Trajectory | None) -> StepResult:
    """The jump at heel strike, shared by every backend."""
    x_plus = model.impact(x_minus)
    # T+ must be evaluated with the new stance foot pinned, i.e. on the relabelled state
    t_minus = model.energy(x_minus)[0]
    t_plus = model.energy(x_plus)[0]
    return StepResult(x=x_plus, time=t, x_minus=x_minus, step_length=model.step_length(x_minus),
                      energy_loss=float(t_minus - t_plus), trajectory=trajectory)


def _scipy_step(model: WalkerModel, x0: np.ndarray, slope: float, u: np.ndarray, dense: bool,
                t_max: float, rtol: float, atol: float) -> StepResult | Fall:
    """Reference integrator: ``solve_ivp(DOP853)`` to each guard in turn."""
    n = model.n_q
    mc = model.compiled
    p = model.p
    M = np.empty((n, n))
    h = np.empty(n)
    Bu = model.input_matrix(x0[:n]) @ u if model.n_u else np.zeros(n)
    constant_input = model.n_u == 0 or not np.any(u)

    def f(t, x):
        q, qd = x[:n], x[n:]
        mc.mass_matrix(q, p, M)
        mc.bias(q, qd, p, h)
        tau = Bu if constant_input else model.input_matrix(q) @ u
        return np.concatenate([qd, np.linalg.solve(M, tau - h)])

    falls = [_event(g.fun, slope, g.direction) for g in model.fall_guards()]
    t, x = 0.0, x0
    ts, xs, events = [], [], []
    for guard in model.phase_guards():
        target = _event(guard.fun, slope, guard.direction)
        sol = solve_ivp(f, (t, t_max), x, method="DOP853", rtol=rtol, atol=atol,
                        events=[target] + falls, dense_output=dense)
        if dense:
            ts.append(sol)
        if sol.status == -1:
            return Fall("integration_failed", float(sol.t[-1]), sol.y[:, -1].copy(),
                        _sample(ts, events) if dense else None)
        hit = [(sol.t_events[i][0], i) for i in range(len(sol.t_events)) if len(sol.t_events[i])]
        if not hit:
            return Fall("no_heel_strike", float(sol.t[-1]), sol.y[:, -1].copy(),
                        _sample(ts, events) if dense else None)
        te, i = min(hit)
        xe = sol.y_events[i][0].copy()
        if i > 0:
            name = model.fall_guards()[i - 1].name
            events.append((name, float(te)))
            return Fall(name, float(te), xe, _sample(ts, events) if dense else None)
        events.append((guard.name, float(te)))
        t, x = float(te), xe
    return finish_step(model, x, t, _sample(ts, events) if dense else None)


def _event(fun: Callable, slope: float, direction: int):
    def ev(t, x):
        return fun(x, slope)

    ev.terminal = True
    ev.direction = direction
    return ev


def _sample(sols: list, events: list) -> Trajectory:
    """Uniform 1 ms samples of the dense solutions, plus each phase's end point."""
    t_all, x_all = [], []
    for sol in sols:
        t0, t1 = float(sol.t[0]), float(sol.t[-1])
        tt = np.arange(t0, t1, DENSE_DT)
        tt = np.append(tt, t1)
        t_all.append(tt)
        x_all.append(sol.sol(tt).T)
    return Trajectory(np.concatenate(t_all), np.vstack(x_all), tuple(events))


_BACKENDS: dict[str, Callable] = {"scipy": _scipy_step}


def register_backend(name: str, fn: Callable) -> None:
    """Make an integrator selectable by ``backend=name`` (the compiled kernel registers itself)."""
    _BACKENDS[name] = fn


def _select_backend(backend: str | None) -> Callable:
    if backend is None:
        if "kernel" not in _BACKENDS:
            try:  # the compiled kernel is the default when it can be imported
                import bipedlab.passive.dynamics.kernel  # noqa: F401
            except ImportError:
                pass
        backend = "kernel" if "kernel" in _BACKENDS else "scipy"
    if backend not in _BACKENDS:
        if backend == "kernel":
            import bipedlab.passive.dynamics.kernel  # noqa: F401
        else:
            raise ParameterError("backend", backend, f"one of {sorted(_BACKENDS) + ['kernel']}")
    return _BACKENDS[backend]


def simulate(model: WalkerModel, x0: np.ndarray, slope: float, n_steps: int, *,
             controller: Callable[[int, np.ndarray], float | np.ndarray] | None = None,
             dense: bool = False, **kwargs) -> "Walk":
    """Walk ``n_steps`` steps from ``x0``: repeated :func:`step_map`, stopping at a fall.

    ``controller(k, x_k)`` gives the input held during step ``k`` (default 0).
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
    return Walk(states=np.array(states), inputs=np.array(inputs, dtype=float).reshape(len(inputs), width),
                steps=tuple(r for r in results if not r.fell), fall=fall)


@dataclass(frozen=True)
class Walk:
    """A sequence of steps: ``states`` (n_steps + 1, n_x) post-impact states, and the fall if any."""

    states: np.ndarray
    inputs: np.ndarray
    steps: tuple[StepResult, ...]
    fall: Fall | None

    @property
    def fell(self) -> bool:
        return self.fall is not None

    @property
    def steps_walked(self) -> int:
        return len(self.steps)
