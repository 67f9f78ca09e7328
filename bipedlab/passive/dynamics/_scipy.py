"""The scipy reference backend: ``solve_ivp(DOP853)`` to each guard in turn.

The right-hand side calls the generated ``mass_matrix``/``bias`` functions and ``numpy.linalg.solve``;
each phase is a new ``solve_ivp`` call with the phase guard and the fall guards (those armed
throughout and the phase's own) as terminal events, and the phase's own vector field (a phase with a
``constraint``, e.g. a locked knee, solves the constrained Lagrangian's KKT system). A fall decided
by the initial state (:meth:`~bipedlab.passive.models.base.WalkerModel.start_fall`) is reported
before integrating; an intermediate jump's energy loss is recorded in ``StepResult.impact_losses``.
Its step Jacobian is the 5-point central difference of this step map (an independent check of the
heyoka backend's variational equations, not a fast path).
"""

from __future__ import annotations

from typing import Callable

import numpy as np
from scipy.integrate import solve_ivp

from bipedlab.errors import GaitNotFoundError, ParameterError
from bipedlab.passive.dynamics._results import (
    DENSE_DT,
    REFERENCE_TOL,
    Fall,
    StepResult,
    Trajectory,
    finish_step,
)
from bipedlab.passive.models.base import WalkerModel, phase_constraint

#: step of the central differences of the Jacobian (state and input units)
FD_STEP = 1e-5


class ScipyBackend:
    """``solve_ivp(DOP853)`` with event location; the reference for tests and platforms without heyoka.

    Its step Jacobian is the 5-point central difference of :meth:`step` (step :data:`FD_STEP`).
    """

    name = "scipy"

    def tolerances(self, rtol: float | None, atol: float | None) -> tuple[float, float]:
        """The tolerances this backend integrates with.

        Parameters
        ----------
        rtol, atol : float or None
            Requested tolerances; None: :data:`REFERENCE_TOL`. ``rtol`` is raised to at least 100
            machine epsilons.

        Returns
        -------
        tuple of float
            ``(rtol, atol)``.

        Raises
        ------
        ParameterError
            If ``atol`` is negative.
        """
        rtol = REFERENCE_TOL if rtol is None else max(float(rtol), 100 * np.finfo(float).eps)
        atol = REFERENCE_TOL if atol is None else float(atol)
        if not atol >= 0:
            raise ParameterError("atol", atol, "atol >= 0")
        return rtol, atol

    def step(
        self,
        model: WalkerModel,
        x0: np.ndarray,
        slope: float,
        u: np.ndarray,
        dense: bool,
        t_max: float,
        rtol: float,
        atol: float,
    ) -> StepResult | Fall:
        """One step of the hybrid map: each phase a ``solve_ivp`` call to its guard, then the jump.

        Parameters
        ----------
        model : WalkerModel
            The walker.
        x0 : numpy.ndarray
            Post-impact state ``(n_x,)``, rad and rad/s (checked by the caller).
        slope : float
            Slope angle, rad.
        u : numpy.ndarray
            Inputs ``(n_u,)`` held during the step, N m.
        dense : bool
            Also return samples every :data:`DENSE_DT` s.
        t_max : float
            No heel strike within this (s) is the fall ``no_heel_strike``.
        rtol, atol : float
            Tolerances (from :meth:`tolerances`).

        Returns
        -------
        StepResult or Fall
            The completed step, or the fall (a reported outcome, not an exception).
        """
        n = model.n_q
        mc = model.compiled
        p = model.p
        M = np.empty((n, n))
        h = np.empty(n)
        Bu = model.input_matrix(x0[:n]) @ u if model.n_u else np.zeros(n)
        constant_input = model.n_u == 0 or not np.any(u)

        def field(J):
            """The vector field of a phase: free, or under the constant constraint ``J q' = 0``."""
            r = 0 if J is None else len(J)
            K = np.zeros((n + r, n + r))
            rhs = np.zeros(n + r)
            if r:
                K[:n, n:] = J.T
                K[n:, :n] = J

            def f(t, x):
                q, qd = x[:n], x[n:]
                mc.mass_matrix(q, p, M)
                mc.bias(q, qd, p, h)
                tau = Bu if constant_input else model.input_matrix(q) @ u
                if not r:
                    return np.concatenate([qd, np.linalg.solve(M, tau - h)])
                K[:n, :n] = M
                rhs[:n] = tau - h
                return np.concatenate([qd, np.linalg.solve(K, rhs)[:n]])

            return f

        t, x = 0.0, x0
        sols, events, losses = [], [], []
        start = model.start_fall(x0, slope)
        if start is not None:
            traj = Trajectory(np.zeros(1), x0[None, :].copy(), ()) if dense else None
            return Fall(start, 0.0, x0.copy(), traj)
        phases = model.phase_guards()
        for k, guard in enumerate(phases):
            # fall guards armed throughout, then this phase's own
            fall_guards = model.fall_guards() + tuple(guard.falls)
            falls = [_event(g.fun, slope, g.direction) for g in fall_guards]
            target = _event(guard.fun, slope, guard.direction)
            sol = solve_ivp(
                field(phase_constraint(guard, n)),
                (t, t_max),
                x,
                method="DOP853",
                rtol=rtol,
                atol=atol,
                events=[target] + falls,
                dense_output=dense,
            )
            if dense:
                sols.append(sol)
            if sol.status == -1:
                return Fall(
                    "integration_failed",
                    float(sol.t[-1]),
                    sol.y[:, -1].copy(),
                    _sample(sols, events) if dense else None,
                )
            hit = [
                (sol.t_events[i][0], i) for i in range(len(sol.t_events)) if len(sol.t_events[i])
            ]
            if not hit:
                return Fall(
                    "no_heel_strike",
                    float(sol.t[-1]),
                    sol.y[:, -1].copy(),
                    _sample(sols, events) if dense else None,
                )
            te, i = min(hit)
            xe = sol.y_events[i][0].copy()
            if i > 0:
                name = fall_guards[i - 1].name
                events.append((name, float(te)))
                return Fall(name, float(te), xe, _sample(sols, events) if dense else None)
            events.append((guard.name, float(te)))
            t, x = float(te), xe
            if guard.jump is not None and k < len(phases) - 1:
                x = np.asarray(guard.jump(x), dtype=float)
                losses.append((guard.name, float(model.energy(xe)[0] - model.energy(x)[0])))
        return finish_step(model, x, t, _sample(sols, events) if dense else None, tuple(losses))

    def jacobian(
        self,
        model: WalkerModel,
        x: np.ndarray,
        slope: float,
        u: np.ndarray,
        t_max: float,
        rtol: float,
        atol: float,
    ):
        """The step and its derivatives by 5-point central differences of :meth:`step`.

        Parameters
        ----------
        model, x, slope, u, t_max, rtol, atol
            As for :meth:`step` (rad, rad/s, N m, s).

        Returns
        -------
        tuple
            ``(A, B, result)``: ``dS/dx`` ``(n_x, n_x)``, ``dS/du`` ``(n_x, n_u)`` (rad/s per N m for
            rates) and the :class:`StepResult` at ``(x, u)``.

        Raises
        ------
        GaitNotFoundError
            If the walker falls at ``x`` or within the difference stencil.
        """
        r = self.step(model, x, slope, u, False, t_max, rtol, atol)
        if r.fell:
            raise GaitNotFoundError(
                f"the walker fell ({r.reason} at t = {r.time:.3f} s): "
                "the step map has no Jacobian there"
            )

        def S(z, v):
            s = self.step(model, z, slope, v, False, t_max, rtol, atol)
            if s.fell:
                raise GaitNotFoundError("the walker falls within the finite-difference step")
            return s.x

        A = stencil(lambda z: S(z, u), x, FD_STEP)
        B = stencil(lambda v: S(x, v), u, FD_STEP) if model.n_u else np.zeros((model.n_x, 0))
        return A, B, r


def stencil(fun: Callable, x: np.ndarray, h: float) -> np.ndarray:
    """``d fun / dx`` by the 5-point central stencil (error ~h^4 f^(5) / 30 + eps |f| / h).

    Parameters
    ----------
    fun : callable
        ``fun(x)`` returning an array.
    x : numpy.ndarray
        Where to differentiate ``(n,)``.
    h : float
        Step, in the units of ``x``.

    Returns
    -------
    numpy.ndarray
        The Jacobian ``(fun(x).size, n)``.
    """
    f0 = np.asarray(fun(x), dtype=float)
    J = np.empty((f0.size, x.size))
    for j in range(x.size):
        cols = []
        for s in (-2.0, -1.0, 1.0, 2.0):
            z = np.array(x, dtype=float)
            z[j] += s * h
            cols.append(np.asarray(fun(z), dtype=float))
        J[:, j] = (cols[0] - 8.0 * cols[1] + 8.0 * cols[2] - cols[3]) / (12.0 * h)
    return J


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
        tt = np.append(np.arange(t0, t1, DENSE_DT), t1)
        t_all.append(tt)
        x_all.append(sol.sol(tt).T)
    return Trajectory(np.concatenate(t_all), np.vstack(x_all), tuple(events))
