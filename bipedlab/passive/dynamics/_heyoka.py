"""The heyoka backend: Taylor integration compiled by LLVM, exact events, SIMD batches, variational
equations, for any walker model, generated from its :class:`~bipedlab.passive.models.derivation.Definition`.

The system
----------
From :func:`~bipedlab.passive.models.derivation.derive` (sympy), with the parameter-only
subexpressions hoisted into run-time parameters ``k``
(:func:`~bipedlab.passive.models.derivation.hoist_parameters`):

* ``x' = (q', M(q)^-1 (B(q) u - h(q, q')))``: the solve is an ``L D L^T`` elimination written as
  heyoka expressions (heyoka has no linear-solve primitive; the mass matrix is symmetric positive
  definite, so no pivoting is needed; entries that are identically 0 are skipped);
* run-time parameters, in order: ``k`` (values from the model's parameters by a compiled function),
  the slope, the inputs ``u``, one gate per phase guard. One compiled integrator serves every slope,
  input, parameter set and thread;
* the events: phase guard ``i`` is the terminal event ``gate_i g_i + (1 - gate_i)`` with its direction
  (a constant 1, never zero, unless its gate is open: the step opens the gates one after the other,
  per lane in a batch), each fall guard a terminal event armed throughout.

The jump (plastic impact + relabelling) is one compiled function of ``x-`` (batch-capable): the
floating-base impact ``D_e (q_e'+ - q_e'-) = E^T F``, ``E q_e'+ = 0``, solved through the Schur
complement ``F = -(E D_e^-1 E^T)^-1 E q_e'-`` (``D_e`` positive definite: ``L D L^T`` again; a 2x2
closed form for ``F``), or a singular-limit model's closed-form impact; then the relabelling as the
affine map read off ``model.relabel``. It also returns the step length and the energy lost. Its
derivative ``D Delta`` and the heel-strike guard's gradient are compiled from heyoka's symbolic
derivatives (``diff_tensors``): exact, no stencil. Models that override ``impact`` (or whose
relabelling is not affine) keep their own Python jump.

The variational integrator is ``var_ode_sys(sys, [x, u], order=1)``: ``Phi = dx/dx0`` and
``Psi = dx/du`` integrated with the state, same events.

All compiled objects live in the on-disk cache (:mod:`bipedlab.passive.dynamics._cache`).
"""

from __future__ import annotations

import threading
from dataclasses import dataclass
from typing import Any

import heyoka as hy
import numpy as np
import sympy as sp

from bipedlab.errors import ParameterError
from bipedlab.passive.dynamics import _cache
from bipedlab.passive.dynamics._results import (
    DEFAULT_ATOL,
    DEFAULT_RTOL,
    DENSE_DT,
    Fall,
    StepResult,
    Trajectory,
    finish_step,
)
from bipedlab.passive.models.base import WalkerModel
from bipedlab.passive.models.derivation import Derived, derive, hoist_parameters, keyed_by_code

#: lanes of the batch integrator (a multiple of the SIMD width: fewer stops per lane-step)
BATCH_LANES = 4 * max(1, hy.recommended_simd_size())
_EV_POS = {
    1: hy.event_direction.positive,
    -1: hy.event_direction.negative,
    0: hy.event_direction.any,
}
_TIME_LIMIT = int(hy.taylor_outcome.time_limit)


def _relabel_map(model: WalkerModel) -> tuple[np.ndarray, np.ndarray] | None:
    """``relabel`` as an affine map ``c + R x`` (None if it is not affine)."""
    n = model.n_x
    c = np.asarray(model.relabel(np.zeros(n)), dtype=float)
    R = np.empty((n, n))
    for j in range(n):
        e = np.zeros(n)
        e[j] = 1.0
        R[:, j] = np.asarray(model.relabel(e), dtype=float) - c
    rng = np.random.default_rng(7)
    for _ in range(3):
        x = rng.normal(size=n)
        if not np.allclose(c + R @ x, model.relabel(x), rtol=0, atol=1e-13):
            return None
    return R, c


def compiled_jump(model: WalkerModel) -> bool:
    """Whether the compiled jump is the model's.

    True when ``impact`` and ``impact_velocity`` are not overridden (or, for a singular-limit model,
    its ``impact_velocity`` is the generated closed form), the relabelling is affine and ``D_e`` is
    invertible.

    Parameters
    ----------
    model : WalkerModel
        The walker.

    Returns
    -------
    bool
        Whether :class:`Compiled`'s jump function may replace ``model.impact``.
    """
    cls = type(model)
    if cls.impact is not WalkerModel.impact or _relabel_map(model) is None:
        return False
    # asked of the derivation, not of the generated module: on a cold cache the backend needs the
    # derivation anyway, and generating the module's source costs ~1 s more (torso walker)
    d = derive(model.definition())
    if d.impact is not None:
        return True  # the model's impact_velocity calls the same generated expression
    return cls.impact_velocity is WalkerModel.impact_velocity and _regular_floating_inertia(
        model, d
    )


def _regular_floating_inertia(model: WalkerModel, d: Derived) -> bool:
    """Whether ``D_e`` is invertible (the compiled jump eliminates through ``D_e^-1``).

    A walker whose point masses have fewer degrees of freedom than its floating-base coordinates
    (the rimless wheel: one hub mass, three coordinates) has a singular ``D_e``; its impact is
    still well posed as the full KKT system, which the model's own ``impact`` solves.
    """
    defn = d.definition
    q = np.random.default_rng(3).uniform(-0.3, 0.3, model.n_q)
    values = dict(zip(defn.q, q.tolist())) | dict(zip(defn.params, model.p.tolist()))
    De = np.array(d.De.xreplace({k: sp.Float(v) for k, v in values.items()}), dtype=float)
    return bool(np.linalg.cond(De) < 1e10)


def _ldl_solve(M: list[list[Any]], cols: list[list[Any]]) -> list[list[Any]]:
    """``M^-1 b`` for each ``b`` in ``cols`` as expressions (``None`` entries are zero)."""
    n = len(M)
    L = [[None] * n for _ in range(n)]
    Dinv = [None] * n
    D = [None] * n
    for j in range(n):
        s = M[j][j]
        for k in range(j):
            if L[j][k] is not None:
                s = s - L[j][k] * L[j][k] * D[k]
        D[j] = s
        Dinv[j] = 1.0 / s
        for i in range(j + 1, n):
            s = M[i][j]
            for k in range(j):
                if L[i][k] is not None and L[j][k] is not None:
                    t = L[i][k] * L[j][k] * D[k]
                    s = -t if s is None else s - t
            L[i][j] = None if s is None else s * Dinv[j]
    out = []
    for b in cols:
        y = list(b)
        for i in range(n):
            for k in range(i):
                if L[i][k] is not None and y[k] is not None:
                    y[i] = -L[i][k] * y[k] if y[i] is None else y[i] - L[i][k] * y[k]
        z = [None if y[i] is None else y[i] * Dinv[i] for i in range(n)]
        for i in reversed(range(n)):
            for k in range(i + 1, n):
                if L[k][i] is not None and z[k] is not None:
                    z[i] = -L[k][i] * z[k] if z[i] is None else z[i] - L[k][i] * z[k]
        out.append(z)
    return out


def _z(e):
    return 0.0 if e is None else e


@dataclass
class Symbolic:
    """The heyoka expressions of one model (built from sympy on a cache miss only).

    Attributes
    ----------
    x : list
        State variables ``x0 .. x{n_x-1}`` (rad, rad/s).
    sys : list
        The ODE system ``(variable, rhs)``, parameters as in the module docstring.
    k_values, p_vars : list
        Hoisted parameter values as expressions in the model parameters ``p*``, and those variables.
    events : list
        ``(expr, direction)`` per phase guard (gated), then per fall guard.
    jump, jump_jac, guard_grad, rhs : list
        ``x+`` then step length (m) and energy loss (J); ``d x+ / d x-`` row-major; the heel-strike
        guard's gradient; the vector field.
    u_pars : list
        The input parameters; ``n_k`` the number of hoisted parameters.
    """

    x: list
    sys: list
    k_values: list  # hoisted parameter values, expressions in the model parameters (vars p*)
    p_vars: list
    events: list  # (expr, direction) per phase guard, then per fall guard
    jump: list  # x+ (n_x), step length, energy loss
    jump_jac: list  # d x+ / d x- (n_x * n_x), row-major
    guard_grad: list  # d g_heel / dx (n_x)
    rhs: list  # f(x) (n_x)
    u_pars: list
    n_k: int


def build_symbolic(model: WalkerModel) -> Symbolic:
    """The heyoka expressions of ``model``: vector field, gated events, jump and its derivatives.

    Parameters
    ----------
    model : WalkerModel
        The walker (its definition is derived with sympy, see :func:`derive`).

    Returns
    -------
    Symbolic
        Everything :class:`Compiled` compiles.
    """
    defn = model.definition()
    d = derive(defn)
    n, nx, nu = model.n_q, model.n_x, model.n_u
    params = tuple(defn.params)
    h = d.N + d.G
    gx, xs, slope_s = zip(*[g.expression(nx) for g in model.phase_guards() + model.fall_guards()])
    xsym = xs[0]
    # every guard in the same symbols
    gexprs = [
        g.xreplace(dict(zip(xx, xsym)) | {s: slope_s[0]}) for g, xx, s in zip(gx, xs, slope_s)
    ]
    to_x = dict(zip(defn.q, xsym[:n])) | dict(zip(d.qd, xsym[n:]))
    exprs = (
        [d.M[i, j] for i in range(n) for j in range(n)]
        + [h[i] for i in range(n)]
        + [d.B[i, j] for i in range(n) for j in range(nu)]
        + [d.De[i, j] for i in range(n + 2) for j in range(n + 2)]
        + [d.E[i, j] for i in range(2) for j in range(n + 2)]
        + [d.T, defn.swing_foot[0], defn.swing_foot[1]]
        + (list(d.impact) if d.impact is not None else [])
    )
    exprs = [sp.sympify(e).xreplace(to_x) for e in exprs]
    red, ksyms, kvals = hoist_parameters(exprs, params)
    x = list(hy.make_vars(*[f"x{i}" for i in range(nx)]))
    nk = len(ksyms)
    par_slope = hy.par[nk]
    u_pars = [hy.par[nk + 1 + j] for j in range(nu)]
    s_dict = (
        dict(zip(xsym, x)) | {s: hy.par[i] for i, s in enumerate(ksyms)} | {slope_s[0]: par_slope}
    )

    def H(e):
        e = sp.sympify(e)
        return None if e == 0 else hy.from_sympy(e, s_dict)

    it = iter(red)
    take = lambda k: [next(it) for _ in range(k)]  # noqa: E731
    Ms = take(n * n)
    hs = take(n)
    Bs = take(n * nu)
    Des = take((n + 2) ** 2)
    Es = take(2 * (n + 2))
    Ts, sfx, sfy = take(3)
    imp = take(n) if d.impact is not None else None
    M = [[H(Ms[i * n + j]) for j in range(n)] for i in range(n)]
    rhs_q = []
    for i in range(n):
        e = None if H(hs[i]) is None else -H(hs[i])
        for j in range(nu):
            b = H(Bs[i * nu + j])
            if b is not None:
                e = b * u_pars[j] if e is None else e + b * u_pars[j]
        rhs_q.append(e)
    qdd = _ldl_solve(M, [rhs_q])[0]
    q, qd = x[:n], x[n:]
    sys = [(q[i], qd[i]) for i in range(n)] + [(qd[i], _z(qdd[i]) * 1.0) for i in range(n)]
    n_ph = len(model.phase_guards())
    gates = [hy.par[nk + 1 + nu + i] for i in range(n_ph)]
    events = []
    for i, g in enumerate(model.phase_guards()):
        events.append((gates[i] * H(gexprs[i]) + (1.0 - gates[i]), g.direction))
    for j, g in enumerate(model.fall_guards()):
        events.append((H(gexprs[n_ph + j]) * 1.0, g.direction))
    # the jump
    if imp is not None:
        qd_plus = [_z(H(e)) for e in imp]
    else:
        De = [[H(Des[i * (n + 2) + j]) for j in range(n + 2)] for i in range(n + 2)]
        E = [[H(Es[i * (n + 2) + j]) for j in range(n + 2)] for i in range(2)]
        qem = [None, None] + list(qd)
        W = _ldl_solve(De, [E[0], E[1]])  # D_e^-1 E^T, by columns

        def dot(a, b):
            s = None
            for ai, bi in zip(a, b):
                if ai is not None and bi is not None:
                    s = ai * bi if s is None else s + ai * bi
            return _z(s)

        S = [[dot(E[r], W[c]) for c in range(2)] for r in range(2)]
        v = [dot(E[r], qem) for r in range(2)]
        det = S[0][0] * S[1][1] - S[0][1] * S[1][0]
        F0 = -(S[1][1] * v[0] - S[0][1] * v[1]) / det
        F1 = -(S[0][0] * v[1] - S[1][0] * v[0]) / det
        qd_plus = [qd[i] + _z(W[0][i + 2]) * F0 + _z(W[1][i + 2]) * F1 for i in range(n)]
    R, c = _relabel_map(model) if _relabel_map(model) is not None else (np.eye(nx), np.zeros(nx))
    post = list(q) + list(qd_plus)
    x_plus = []
    for i in range(nx):
        e = float(c[i]) + 0.0 * x[0]
        for j in range(nx):
            if R[i, j] != 0.0:
                e = e + float(R[i, j]) * post[j]
        x_plus.append(e)
    T = H(Ts)
    T_plus = hy.subs(T, dict(zip([str(v) for v in x], x_plus)))
    length = hy.sqrt(_z(H(sfx)) ** 2 + _z(H(sfy)) ** 2)
    jump = x_plus + [length, T - T_plus]
    jac = hy.diff_tensors(x_plus, diff_args=x, diff_order=1).jacobian
    ggrad = hy.diff_tensors([H(gexprs[n_ph - 1])], diff_args=x, diff_order=1).jacobian
    p_vars = list(hy.make_vars(*[f"p{i}" for i in range(len(params))])) if params else []
    pd = {s: v for s, v in zip(params, p_vars)}
    k_values = [
        hy.from_sympy(sp.sympify(v), pd) * 1.0 if v.free_symbols else hy.expression(float(v))
        for v in kvals
    ]
    rhs = [e for _, e in sys]
    return Symbolic(
        x=x,
        sys=sys,
        k_values=k_values,
        p_vars=p_vars,
        events=events,
        jump=jump,
        jump_jac=[jac[i, j] for i in range(nx) for j in range(nx)],
        guard_grad=[ggrad[0, j] for j in range(nx)],
        rhs=rhs,
        u_pars=u_pars,
        n_k=nk,
    )


def model_key(model: WalkerModel) -> dict[str, Any]:
    """What the compiled code of ``model`` depends on (cache key parts).

    Parameters
    ----------
    model : WalkerModel
        The walker.

    Returns
    -------
    dict
        The definition's key, the symbolic guards, the affine relabelling and the class path.
    """
    nx = model.n_x
    guards = [
        (g.name, g.direction, sp.srepr(g.expression(nx)[0]))
        for g in model.phase_guards() + model.fall_guards()
    ]
    rl = _relabel_map(model)
    return {
        "definition": model.definition().key(),
        "guards": guards,
        "relabel": None if rl is None else [rl[0].tolist(), rl[1].tolist()],
        "class": f"{type(model).__module__}.{type(model).__qualname__}",
    }


class Compiled:
    """The compiled functions and integrators of a walker (one per compile_key) at one tolerance.

    Parameters
    ----------
    model : WalkerModel
        A walker with that compile_key (its other parameter values enter at run time only).
    tol : float
        heyoka's tolerance (see :meth:`HeyokaBackend.tol`).

    Notes
    -----
    Run-time parameter vector: the hoisted ``k`` (``n_k``), the slope (rad), the inputs (``n_u``,
    N m), one gate per phase guard; the batch integrator adds a ``run`` flag per lane.
    """

    def __init__(self, model: WalkerModel, tol: float):
        self.name = model.name
        self.tol = tol
        self.n_x, self.n_q, self.n_u = model.n_x, model.n_q, model.n_u
        self.phase_names = tuple(g.name for g in model.phase_guards())
        self.fall_names = tuple(g.name for g in model.fall_guards())
        self.n_ph = len(self.phase_names)
        # read back from the disk cache while the model's code is unchanged (no sympy work)
        self._key = keyed_by_code(model, "heyoka", lambda: model_key(model), (__file__,))
        self._model = model
        self._sym: Symbolic | None = None
        self._lock = threading.RLock()
        self._objs: dict[str, Any] = {}
        self._k_cache: dict[bytes, np.ndarray] = {}
        f = self._get("funcs", self._build_funcs)
        self.n_k = f["n_k"]
        self.k_fun, self.jump_fun, self.jac_fun, self.grad_fun, self.rhs_fun = (
            f["k"],
            f["jump"],
            f["jac"],
            f["grad"],
            f["rhs"],
        )
        self.n_par = self.n_k + 1 + self.n_u + self.n_ph
        self.g0 = self.n_k + 1 + self.n_u  # index of the first gate
        self.jump_ok = compiled_jump(model)  # per compile_key, as this object
        # whether an intermediate phase guard carries a jump (then the step asks the model for it)
        self.phase_jumps = any(g.jump is not None for g in model.phase_guards()[:-1])

    # -- building ---------------------------------------------------------------------------
    def sym(self) -> Symbolic:
        """The model's :class:`Symbolic` expressions, built on first use.

        Returns
        -------
        Symbolic
            The expressions (built only on a cache miss of some compiled object).
        """
        if self._sym is None:
            self._sym = build_symbolic(self._model)
        return self._sym

    def _get(self, kind: str, build):
        with self._lock:
            if kind not in self._objs:
                parts = dict(self._key, kind=kind, tol=None if kind == "funcs" else self.tol)
                self._objs[kind] = _cache.load_or_build(f"{self.name}-{kind}", parts, build)
            return self._objs[kind]

    def _build_funcs(self) -> dict[str, Any]:
        s = self.sym()
        kf = hy.cfunc(s.k_values, s.p_vars) if s.p_vars else None
        if kf is None and s.k_values:
            kf = hy.cfunc(s.k_values, [hy.make_vars("unused")])
        return {
            "n_k": s.n_k,
            "k": kf,
            "jump": hy.cfunc(s.jump, s.x),
            "jac": hy.cfunc(s.jump_jac, s.x),
            "grad": hy.cfunc(s.guard_grad, s.x),
            "rhs": hy.cfunc(s.rhs, s.x),
        }

    def _pars0(self) -> np.ndarray:
        return np.zeros(self.n_par)

    def _build_scalar(self):
        s = self.sym()
        ev = [hy.t_event(e, direction=_EV_POS[d]) for e, d in s.events]
        return hy.taylor_adaptive(
            s.sys, np.zeros(self.n_x), tol=self.tol, pars=self._pars0(), t_events=ev
        )

    def _build_batch(self):
        s = self.sym()
        run = hy.par[self.n_par]  # 1: the lane walks; 0: it is frozen (x' = 0, see walk_lanes)
        sys = [(v, run * e) for v, e in s.sys]
        ev = []
        for i, (e, d) in enumerate(s.events):
            if i < self.n_ph - 1:
                cb = _OpenNext(self.g0 + i, i)
            else:
                cb = _Stop(0 if i == self.n_ph - 1 else i - self.n_ph + 1, self)
            ev.append(hy.t_event_batch(e, direction=_EV_POS[d], callback=cb))
        B = BATCH_LANES
        return hy.taylor_adaptive_batch(
            sys,
            np.zeros((self.n_x, B)),
            tol=self.tol,
            pars=np.zeros((self.n_par + 1, B)),
            t_events=ev,
        )

    def _build_var(self):
        s = self.sym()
        vsys = hy.var_ode_sys(s.sys, args=list(s.x) + list(s.u_pars), order=1)
        ev = [hy.t_event(e, direction=_EV_POS[d]) for e, d in s.events]
        return hy.taylor_adaptive(
            vsys,
            np.zeros(self.n_x),
            tol=self.tol,
            pars=self._pars0(),
            t_events=ev,
            # full (not compact) mode: the same compile time here (~0.2 s for the torso walker)
            # and half the run time of compact mode (0.47 vs 0.92 ms CPU per torso step)
            compact_mode=False,
        )

    # -- per-thread integrators ------------------------------------------------------------
    def integrator(self, kind: str):
        """This thread's copy of the ``kind`` integrator.

        Parameters
        ----------
        kind : {"scalar", "batch", "var"}
            Scalar, SIMD batch (``BATCH_LANES`` lanes) or variational integrator.

        Returns
        -------
        tuple
            ``(ta, init)``: the heyoka integrator and its state as built (for ``"var"``: ``x = 0`` with
            the identity/zero initial conditions of ``Phi`` and ``Psi``).
        """
        local = _LOCAL.__dict__.setdefault("ints", {})
        key = (id(self), kind)
        ta = local.get(key)
        if ta is None:
            build = {
                "scalar": self._build_scalar,
                "batch": self._build_batch,
                "var": self._build_var,
            }[kind]
            proto = self._get(kind, build)
            ta = local[key] = _copy(proto)
            # the state as built: for the variational integrator, x = 0 and the identity/zero
            # initial conditions of Phi and Psi
            local[key + ("init",)] = np.array(ta.state)
        return ta, local[key + ("init",)]

    def scalar(self) -> _Scalar:
        """This thread's scalar integrator with its state and parameter views.

        Returns
        -------
        _Scalar
            The integrator ``ta`` with the views ``state``, ``pars`` and ``jump_pars``.
        """
        local = _LOCAL.__dict__.setdefault("scalar", {})
        r = local.get(id(self))
        if r is None:
            ta, _ = self.integrator("scalar")
            r = local[id(self)] = _Scalar(ta)
        return r

    def set_pars(self, pv: np.ndarray, model: WalkerModel, slope: float, u: np.ndarray) -> None:
        """Write the run-time parameters into ``pv`` (the integrator's parameter view; gates closed).

        Parameters
        ----------
        pv : numpy.ndarray
            Parameter view ``(n_par,)``, written in place.
        model : WalkerModel
            The walker (its parameter values give ``k``).
        slope : float
            Slope angle, rad.
        u : numpy.ndarray
            Inputs ``(n_u,)``, N m.
        """
        pv[: self.n_k] = self.k_values(model.p)
        pv[self.n_k] = slope
        pv[self.n_k + 1 : self.g0] = u
        pv[self.g0 :] = 0.0

    def k_values(self, p: np.ndarray) -> np.ndarray:
        """The hoisted parameters ``k`` for the parameter vector ``p`` (cached per value).

        Parameters
        ----------
        p : numpy.ndarray
            The model's parameter values (``model.p``), in their units.

        Returns
        -------
        numpy.ndarray
            ``k``, ``(n_k,)``.
        """
        key = p.tobytes()
        v = self._k_cache.get(key)
        if v is None:
            if self.n_k == 0:
                v = np.zeros(0)
            elif p.size:
                v = np.asarray(self.k_fun(np.ascontiguousarray(p, dtype=float)), dtype=float)
            else:
                v = np.asarray(self.k_fun(np.zeros(1)), dtype=float)
            self._k_cache[key] = v
        return v


class _Scalar:
    """A scalar integrator and the views of its state and parameters, kept to save the cost of
    asking heyoka for them at every step (the views stay valid while the integrator lives)."""

    __slots__ = ("ta", "state", "pars", "jump_pars")

    def __init__(self, ta):
        self.ta = ta
        self.state = ta.state
        self.pars = ta.pars
        self.jump_pars = None


def _call(cf, x: np.ndarray, pars: np.ndarray) -> np.ndarray:
    """A compiled function of ``x`` (n_x,) or (n_x, m) with the leading parameters it uses."""
    return cf(x, pars=np.ascontiguousarray(pars[: cf.nparams]))


def _copy(obj):
    import copy

    return copy.deepcopy(obj)


_LOCAL = threading.local()
_COMPILED: dict[tuple, Compiled] = {}
_BY_TOL: dict[tuple, Compiled] = {}  # (compile_key, rtol, atol): the step's look-up
_CLOCK = threading.Lock()


def get_compiled(model: WalkerModel, tol: float) -> Compiled:
    """The :class:`Compiled` of ``model``'s compile_key at ``tol``, made once per process (thread-safe).

    Parameters
    ----------
    model : WalkerModel
        The walker.
    tol : float
        heyoka's tolerance.

    Returns
    -------
    Compiled
        The shared compiled object.
    """
    key = (model.compile_key, float(tol))
    c = _COMPILED.get(key)
    if c is None:
        with _CLOCK:
            c = _COMPILED.get(key)
            if c is None:
                c = _COMPILED[key] = Compiled(model, float(tol))
    return c


def _code(oc: int, n_ph: int, n_fall: int) -> tuple[str, int]:
    """``("phase", i)``, ``("fall", j)``, ``("time", 0)`` or ``("failed", 0)`` of an outcome."""
    if -n_ph - n_fall <= oc <= -1:
        i = -oc - 1
        return ("phase", i) if i < n_ph else ("fall", i - n_ph)
    if oc == _TIME_LIMIT:
        return "time", 0
    return "failed", 0


class HeyokaBackend:
    """Taylor integration with heyoka (see the module docstring).

    Steps on the scalar integrator; Jacobians from the variational integrator (exact, no stencil);
    batches on the SIMD batch integrator (:func:`walk_lanes`).
    """

    name = "heyoka"

    def tolerances(self, rtol: float | None, atol: float | None) -> tuple[float, float]:
        """The tolerances this backend integrates with.

        Parameters
        ----------
        rtol, atol : float or None
            Requested tolerances; None: :data:`DEFAULT_RTOL`, :data:`DEFAULT_ATOL`.

        Returns
        -------
        tuple of float
            ``(rtol, atol)``.

        Raises
        ------
        ParameterError
            If ``atol`` is negative or ``rtol`` not positive.
        """
        rtol = DEFAULT_RTOL if rtol is None else float(rtol)
        atol = DEFAULT_ATOL if atol is None else float(atol)
        if not atol >= 0:
            raise ParameterError("atol", atol, "atol >= 0")
        if not rtol > 0:
            raise ParameterError("rtol", rtol, "rtol > 0")
        return rtol, atol

    @staticmethod
    def tol(rtol: float, atol: float) -> float:
        """heyoka's one tolerance (absolute below 1, relative above): the tighter of the two.

        Parameters
        ----------
        rtol, atol : float
            Relative and absolute tolerances (``atol = 0``: ``rtol`` alone).

        Returns
        -------
        float
            The tolerance, at least 1e-15.
        """
        t = min(rtol, atol) if atol > 0 else rtol
        return max(t, 1e-15)

    def compiled(self, model: WalkerModel, rtol: float, atol: float) -> Compiled:
        """The :class:`Compiled` of ``model`` at these tolerances (looked up once per triple).

        Parameters
        ----------
        model : WalkerModel
            The walker.
        rtol, atol : float
            Tolerances (see :meth:`tol`).

        Returns
        -------
        Compiled
            The compiled object.
        """
        c = _BY_TOL.get((model.compile_key, rtol, atol))
        if c is None:
            c = _BY_TOL[model.compile_key, rtol, atol] = get_compiled(model, self.tol(rtol, atol))
        return c

    # -- one step --------------------------------------------------------------------------
    def _run_phases(
        self,
        c: Compiled,
        model: WalkerModel,
        ta,
        pv: np.ndarray,
        t_max: float,
        dense: bool,
    ):
        """Integrate the phases in order from the state in ``ta`` (its first ``n_x`` entries),
        with the parameters already in ``pv`` (``ta``'s parameter view, gates closed).

        Returns ``(status, t, events, samples)`` with status "ok" (heel strike reached, state in
        ``ta``) or a fall reason. The phase guard ``i`` is open while phase ``i`` runs: its event
        (code ``-1 - i``) ends the phase."""
        g0, n_ph = c.g0, c.n_ph
        ta.time = 0.0
        ta.reset_cooldowns()
        events, ts, xs = [], [], []
        guards = model.phase_guards() if c.phase_jumps else None
        for i in range(n_ph):
            if i:
                pv[g0 + i - 1] = 0.0
            pv[g0 + i] = 1.0
            if dense:
                t0 = ta.time
                res = ta.propagate_until(t_max, c_output=True)
                t1 = ta.time
                tt = np.append(np.arange(t0, t1, DENSE_DT), t1)
                ts.append(tt)
                xs.append(np.atleast_2d(res[4](tt))[:, : c.n_x])
            else:
                res = ta.propagate_until(t_max)
            oc = int(res[0])
            if oc == -1 - i:
                if dense:
                    events.append((c.phase_names[i], float(ta.time)))
                if guards is not None and guards[i].jump is not None and i < n_ph - 1:
                    ta.state[: c.n_x] = guards[i].jump(np.array(ta.state[: c.n_x]))
                    ta.reset_cooldowns()
                continue
            samples = (ts, xs) if dense else None
            kind, j = _code(oc, n_ph, len(c.fall_names))
            if kind == "fall":
                events.append((c.fall_names[j], float(ta.time)))
                return c.fall_names[j], float(ta.time), events, samples
            if kind == "time":
                return "no_heel_strike", float(ta.time), events, samples
            return "integration_failed", float(ta.time), events, samples
        return "ok", float(ta.time), events, (ts, xs) if dense else None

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
        """One step of the hybrid map on this thread's scalar integrator, then the compiled jump.

        Parameters
        ----------
        model : WalkerModel
            The walker.
        x0 : numpy.ndarray
            Post-impact state ``(n_x,)``, rad and rad/s.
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
        c = self.compiled(model, rtol, atol)
        r = c.scalar()
        ta, pv = r.ta, r.pars
        r.state[:] = x0
        c.set_pars(pv, model, slope, u)
        status, t, events, samples = self._run_phases(c, model, ta, pv, t_max, dense)
        traj = None
        if dense:
            traj = Trajectory(np.concatenate(samples[0]), np.vstack(samples[1]), tuple(events))
        x_minus = np.array(r.state)
        if status != "ok":
            return Fall(status, t, x_minus, traj)
        if not c.jump_ok:
            return finish_step(model, x_minus, t, traj)
        jp = r.jump_pars
        if jp is None:  # a view on the leading parameters the jump reads (slope, hoisted k)
            jp = r.jump_pars = pv[: c.jump_fun.nparams]
        out = c.jump_fun(x_minus, pars=jp)
        nx = c.n_x
        return StepResult(
            x=out[:nx],
            time=t,
            x_minus=x_minus,
            step_length=float(out[nx]),
            energy_loss=float(out[nx + 1]),
            trajectory=traj,
        )

    # -- Jacobian --------------------------------------------------------------------------
    def jacobian(
        self,
        model: WalkerModel,
        x0: np.ndarray,
        slope: float,
        u: np.ndarray,
        t_max: float,
        rtol: float,
        atol: float,
    ):
        """The step's parts for exact derivatives, from the variational equations.

        Parameters
        ----------
        model, x0, slope, u, t_max, rtol, atol
            As for :meth:`step` (rad, rad/s, N m, s).

        Returns
        -------
        tuple
            ``(Phi, Psi, f_minus, g_x, D_delta, result)``: the flow's derivatives ``dx/dx0``
            ``(n_x, n_x)`` and ``dx/du`` ``(n_x, n_u)`` at heel strike, the vector field and the
            heel-strike guard's gradient at ``x-``, the jump's derivative ``(n_x, n_x)``, and the
            :class:`StepResult`. :func:`~bipedlab.passive.dynamics.step_jacobian` combines them.

        Raises
        ------
        GaitNotFoundError
            If the walker falls during the step.
        NotImplementedError
            For a model with a jump at an intermediate phase guard.
        """
        from bipedlab.errors import GaitNotFoundError

        c = self.compiled(model, rtol, atol)
        if any(g.jump is not None for g in model.phase_guards()[:-1]):
            raise NotImplementedError("exact Jacobians through intermediate jumps")
        ta, init = c.integrator("var")
        nx, nu = c.n_x, c.n_u
        st = init.copy()
        st[:nx] = x0
        ta.state[:] = st
        pv = ta.pars
        c.set_pars(pv, model, slope, u)
        status, t, _, _ = self._run_phases(c, model, ta, pv, t_max, False)
        if status != "ok":
            raise GaitNotFoundError(
                f"the walker fell ({status} at t = {t:.3f} s): the step map has no Jacobian there"
            )
        y = np.array(ta.state)
        x_minus = y[:nx].copy()
        V = y[nx:].reshape(nx, nx + nu)
        Phi, Psi = V[:, :nx], V[:, nx:]
        pv = np.array(ta.pars)
        fm = _call(c.rhs_fun, x_minus, pv)
        gx = _call(c.grad_fun, x_minus, pv)
        if c.jump_ok:
            out = _call(c.jump_fun, x_minus, pv)
            Dd = _call(c.jac_fun, x_minus, pv).reshape(nx, nx)
            result = StepResult(
                x=out[:nx],
                time=t,
                x_minus=x_minus,
                step_length=float(out[nx]),
                energy_loss=float(out[nx + 1]),
            )
        else:
            from bipedlab.passive.dynamics._scipy import stencil

            result = finish_step(model, x_minus, t, None)
            Dd = stencil(model.impact, x_minus, IMPACT_STEP)
        return Phi, Psi, fm, gx, Dd, result


#: step (rad) of the 5-point stencil of a model's own Python impact map
IMPACT_STEP = 1e-3


class _OpenNext:
    """Batch event callback of phase guard ``i`` (not the last): close its gate and open the next
    one in that lane (applying the guard's own jump, if any), and let the batch go on."""

    def __init__(self, gate: int, i: int):
        self.gate, self.i = gate, i

    def __call__(self, ta, d_sgn, lane: int) -> bool:
        pv = ta.pars
        pv[self.gate, lane] = 0.0
        pv[self.gate + 1, lane] = 1.0
        w = _LOCAL.walk
        if w.guards is not None and w.guards[self.i].jump is not None:
            st = ta.state
            st[:, lane] = w.guards[self.i].jump(np.array(st[:, lane]))
        return True


class _Stop:
    """Batch event callback of heel strike (code 0) or fall guard ``code - 1``: record the code and
    the time in the walk's arrays, and freeze the lane (``run = 0``, gates closed) until the step's
    end; the other lanes go on."""

    def __init__(self, code: int, c: Compiled):
        self.code, self.run, self.g0, self.g1 = code, c.n_par, c.g0, c.g0 + c.n_ph

    def __call__(self, ta, d_sgn, lane: int) -> bool:
        w = _LOCAL.walk
        if w.code[lane] < 0:  # a frozen lane's guards are constant: never a second stop
            w.code[lane] = self.code
            w.t_stop[lane] = ta.time[lane]
            pv = ta.pars
            pv[self.run, lane] = 0.0
            pv[self.g0 : self.g1, lane] = 0.0
        return True


class _Walk:
    """What the batch callbacks of one thread write to (see :func:`walk_lanes`)."""

    def __init__(self, B: int, guards):
        self.code = np.full(B, -1, dtype=np.int64)
        self.t_stop = np.zeros(B)
        self.guards = guards


def walk_lanes(
    c: Compiled,
    model: WalkerModel,
    X: np.ndarray,
    slope: float,
    n_steps: int,
    UFF: np.ndarray,
    K: np.ndarray,
    xr: np.ndarray,
    t_max: float,
):
    """Walk the rows of ``X`` on this thread's batch integrator, ``BATCH_LANES`` at a time.

    The lanes walk in lockstep, one step per ``propagate_until`` call: the event callbacks open the
    next phase guard in a lane at mid-stance, and at heel strike or a fall record it and freeze the
    lane (its right-hand side times ``run = 0``), so the call returns once per step of all lanes,
    not once per event of one of them. Between calls, vectorised over the lanes: the compiled jump,
    the inputs, and the lanes whose row is done take the next row. Each lane's arithmetic is its
    own (its steps, its events), so a row's result does not depend on the other rows.

    Returns ``(steps, codes, x, time)``.

    Parameters
    ----------
    c : Compiled
        The model's compiled object.
    model : WalkerModel
        The walker.
    X : numpy.ndarray
        Initial post-impact states ``(m, n_x)``, rad and rad/s.
    slope : float
        Slope angle, rad.
    n_steps : int
        Steps per row.
    UFF, K, xr : numpy.ndarray
        Feedforward inputs ``(m, n_u)`` (N m), gain ``(n_u, n_x)`` and reference state ``(n_x,)``:
        ``u_k = UFF - K (x_k - xr)``.
    t_max : float
        No heel strike within this (s) ends a row with ``no_heel_strike``.
    """
    m = X.shape[0]
    B = BATCH_LANES
    nx, nu, n_ph, nk, g0 = c.n_x, c.n_u, c.n_ph, c.n_k, c.g0
    n_fall = len(c.fall_names)
    code_nhs, code_fail = n_fall + 1, n_fall + 2
    ta, _ = c.integrator("batch")
    pv, sv = ta.pars, ta.state  # views (n_par + 1, B) and (n_x, B)
    w = _LOCAL.walk = _Walk(B, model.phase_guards() if c.phase_jumps else None)
    steps = np.zeros(m, dtype=np.int64)
    codes = np.zeros(m, dtype=np.int64)
    t_walk = np.zeros(m)
    x_out = X.copy()
    row = np.full(B, -1, dtype=np.int64)  # the row each lane walks (-1: idle)
    pv[:nk] = c.k_values(model.p)[:, None]
    pv[nk] = slope
    x_lane = np.zeros((B, nx))
    nxt = 0
    if n_steps > 0:
        k = min(B, m)
        row[:k] = np.arange(k)
        x_lane[:k] = X[:k]
        nxt = k
    jp = c.jump_fun.nparams
    tf = np.full(B, float(t_max))
    zeros = np.zeros(B)
    while (row >= 0).any():
        alive = row >= 0
        # start a step in every walking lane; idle lanes frozen
        sv[:] = x_lane.T
        ta.set_time(zeros)
        ta.reset_cooldowns()
        if nu:
            # u = U - K (x - x_ref), summed term by term: the same operations in every lane
            # (a matrix product's rounding can depend on how many rows it is given)
            dx = x_lane - xr
            for j in range(nu):
                uj = UFF[np.maximum(row, 0), j].copy()
                for i in range(nx):
                    uj -= K[j, i] * dx[:, i]
                pv[nk + 1 + j] = np.where(alive, uj, 0.0)
        pv[g0 : g0 + n_ph] = 0.0
        pv[g0, alive] = 1.0
        pv[c.n_par] = alive
        w.code[:] = -1
        x_fail = {}
        while True:
            ta.propagate_until(tf)
            free = alive & (w.code < 0)
            if not free.any():  # the common case: every lane stopped in a callback
                break
            oc = np.array([int(q[0]) for q in ta.propagate_res], dtype=np.int64)
            failed = free & (oc != _SUCCESS) & (oc != _TIME_LIMIT)
            for lane in np.flatnonzero(failed):  # non-finite state: record it, freeze the lane
                x_fail[lane] = np.array(sv[:, lane])
                w.code[lane] = code_fail
                w.t_stop[lane] = ta.time[lane]
                sv[:, lane] = 0.0
                pv[c.n_par, lane] = 0.0
                pv[g0 : g0 + n_ph, lane] = 0.0
            # a lane that neither stopped nor reached t_max: the batch stopped on another lane's
            # error; go on with it
            if not (free & ~failed & (oc == _SUCCESS)).any():
                break
        st = np.array(sv).T  # (B, n_x)
        for lane, xf in x_fail.items():
            st[lane] = xf
        code = w.code
        heel = alive & (code == 0)
        ended = alive & ~heel
        if heel.any():
            lanes = np.flatnonzero(heel)
            xm = np.ascontiguousarray(st[lanes].T)
            if c.jump_ok:
                # over all lanes, so that each lane goes through the same (SIMD) code path of the
                # compiled function whichever lanes strike together
                out = _call(c.jump_fun, np.ascontiguousarray(st.T), np.ascontiguousarray(pv[:jp]))
                x_lane[lanes] = out[:nx, lanes].T
            else:
                x_lane[lanes] = [model.impact(xm[:, j]) for j in range(lanes.size)]
            rr = row[lanes]
            steps[rr] += 1
            t_walk[rr] += w.t_stop[lanes]
            done = lanes[steps[rr] >= n_steps]
            x_out[row[done]] = x_lane[done]
            ended[done] = True
        if ended.any():
            lanes = np.flatnonzero(ended & ~heel)
            if lanes.size:
                rr = row[lanes]
                cl = code[lanes]
                timeout = cl < 0  # no stop before t_max
                codes[rr] = np.where(timeout, code_nhs, cl)
                t_walk[rr] += np.where(timeout, np.array(ta.time)[lanes], w.t_stop[lanes])
                x_out[rr] = st[lanes]
            # the lanes whose row is done take the next rows
            for lane in np.flatnonzero(ended):
                if nxt < m:
                    row[lane] = nxt
                    x_lane[lane] = X[nxt]
                    nxt += 1
                else:
                    row[lane] = -1
                    x_lane[lane] = 0.0
    return steps, codes, x_out, t_walk


_SUCCESS = int(hy.taylor_outcome.success)
