"""A walker in heyoka expressions: the vector field of every phase, the events, the jumps and their
derivatives, the start checks; built from the model's derivation, for any walker.

Run-time parameters (the layout every compiled object shares): the hoisted parameter values ``k``
(:func:`~bipedlab.passive.models.derivation.hoist_parameters`), the slope, the inputs ``u``, one
gate per phase guard (1 while that phase runs, else 0), and in the batch integrator a ``run`` flag
per lane (0 freezes the lane).

* **Fields.** ``q'' = a - sum_c G_c W_c S_c^-1 J_c a``: ``a = M^-1 (B u - N - G)`` the free
  accelerations, and for each distinct phase constraint ``J_c q' = 0`` (a locked knee) its
  correction (``W_c = M^-1 J_c^T``, ``S_c = J_c W_c``: the constrained Lagrangian solved by its
  Schur complement), switched on by ``G_c``, the sum of the gates of the phases it holds in. So one
  compiled integrator serves every phase, the phase a run-time parameter. ``M`` is factored once
  (``L D L^T`` written as expressions: heyoka has no linear solve; ``M`` is symmetric positive
  definite, so the pivot order, :func:`_pivot_order`, is free to follow the cost alone).
* **Events.** The phase guards as one event, ``sum_i gate_i d_i g_i + (1 - sum_i gate_i)`` crossed
  upward (``d_i`` the guard's direction: only the open guard counts, and with every gate closed it
  is the constant 1); each phase's own fall guards gated by its gate; the fall guards armed
  throughout (gated by ``run`` in the batch integrator, so a frozen lane has no event).
* **Jumps.** A phase guard that engages a lock: the plastic lock impact ``q'+ = q'- - W S^-1 J q'-``
  onto the next phase's constraint, and the kinetic energy it takes. Heel strike: the floating-base
  impact ``D_e (q_e'+ - q_e'-) = E^T F``, ``E q_e'+ = 0`` (``E`` with the last phase's constraint
  rows: the lock holds through it) through the Schur complement, or a singular-limit model's closed
  form; then the affine relabelling, the step length and the energy lost. Their derivatives and the
  guards' gradients come from heyoka's symbolic differentiation (exact).
* **Start checks.** The spec's ``start_fall`` guards (the rule of
  :meth:`~bipedlab.passive.models.base.WalkerModel.start_fall`: on the first phase's guard at rest
  and accelerated across it, or on a fall guard moving across it) as ``g, g', g''`` along the first
  phase's field, so that the step decides them in compiled code.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import heyoka as hy
import numpy as np
import sympy as sp

from bipedlab.passive.models.base import WalkerModel, phase_constraint
from bipedlab.passive.models.derivation import derive, hoist_parameters

#: the batch integrator's clock runs at this rate (a power of 2: exact), so that the clock state,
#: which records each lane's time in its step, stays below 1 and leaves heyoka's step-size control
#: (relative to the largest state component above 1) as the scalar integrator's
CLOCK_RATE = 2.0**-10
#: a phase guard crossed within this time (s, or the model's time unit) of its phase's start is
#: not a crossing: the phase started on the guard (a knee at full extension after heel strike,
#: with the rounding of the relabelling, or a step's state perturbed off the tie of knee and thigh
#: by a difference stencil), which the reference integrator, seeing no crossing in its first step,
#: does not count either; so the step map stays smooth there
START_TIME = 1e-6


def affine_relabel(model: WalkerModel) -> tuple[np.ndarray, np.ndarray] | None:
    """``model.relabel`` as an affine map ``c + R x`` (None if it is not affine).

    Parameters
    ----------
    model : WalkerModel
        The walker.

    Returns
    -------
    tuple of numpy.ndarray or None
        ``(R, c)``, or None when the map is not affine at three random states.
    """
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


def _guards(model: WalkerModel, xsym, slope_s) -> tuple[list, list, list]:
    """Phase guards, each phase's falls and the falls armed throughout, as sympy expressions in
    ``xsym`` and ``slope_s`` (the parameter values a guard holds are numbers in it: they are part
    of the walker's ``compile_key``)."""
    nx = model.n_x

    def expr(g):
        e, xx, s = g.expression(nx)
        return e.xreplace(dict(zip(xx, xsym)) | {s: slope_s})

    phases = [expr(g) for g in model.phase_guards()]
    pfalls = [[expr(f) for f in g.falls] for g in model.phase_guards()]
    falls = [expr(g) for g in model.fall_guards()]
    return phases, pfalls, falls


def _start_guards(model: WalkerModel, xsym, slope_s) -> list[tuple[str, bool, int, sp.Expr]]:
    """``(outcome, at_rest, direction, g)`` of the walker's start checks, in its spec's order:
    the first phase's guard (at rest), its falls, the falls armed throughout
    (:meth:`~bipedlab.passive.models.base.WalkerModel.start_fall`). None for a walker that brings
    its own ``start_fall``."""
    if type(model).start_fall is not WalkerModel.start_fall:
        return None
    spec = model.spec
    values = {k: sp.Float(float(v)) for k, v in zip(spec.param_symbols, model.p)}
    sub = dict(zip(spec.state_symbols, xsym)) | {spec.slope: slope_s}
    first = spec.phases[0]
    todo = [(first, True)] + [(f, False) for f in first.falls] + [(f, False) for f in spec.falls]
    return [
        (g.start_fall, at_rest, g.direction, g.expr.xreplace(values).xreplace(sub))
        for g, at_rest in todo
        if g.start_fall
    ]


def _pivot_order(M: list[list[Any]]) -> list[int]:
    """The elimination order of the symmetric solve: cheapest pivot first.

    A state-free diagonal (a run-time parameter) first, since dividing by it costs O(1) per Taylor
    order and dividing by a series O(order); among those the one with the fewest coupled entries
    (minimum degree: the least fill). Decided on the pattern alone (0: zero, 1: state-free,
    2: state-dependent), updated as each pivot is eliminated. For the torso walker this halves the
    divisions by series (the stance leg's diagonal, the only one that depends on the state after
    elimination, goes last): a Taylor step costs 17 % less.
    """
    n = len(M)

    def kind_of(e):
        if e is None or (isinstance(e, float) and e == 0.0):
            return 0
        return 1 if isinstance(e, float) or not hy.get_variables(e) else 2

    kind = [[kind_of(e) for e in row] for row in M]
    left = list(range(n))
    order = []
    while left:
        k = min(
            left,
            key=lambda i: (kind[i][i] == 2, sum(kind[i][j] > 0 for j in left if j != i), i),
        )
        left.remove(k)
        order.append(k)
        for i in left:
            for j in left:
                if kind[i][k] and kind[k][j]:
                    kind[i][j] = max(kind[i][j], kind[i][k], kind[k][j], kind[k][k])
    return order


def ldl_solve(M: list[list[Any]], cols: list[list[Any]]) -> list[list[Any]]:
    """``M^-1 b`` for each ``b`` in ``cols``, as expressions (``None`` entries are zero).

    ``M`` is symmetric positive definite (no pivoting needed for stability); the pivots are taken in
    :func:`_pivot_order`, which only changes the cost of the expressions.

    Parameters
    ----------
    M : list of list
        Entries (heyoka expressions, numbers or None).
    cols : list of list
        Right-hand sides, each ``n`` entries.

    Returns
    -------
    list of list
        One solution per right-hand side (None where identically zero).
    """
    n = len(M)

    def nz(e):
        return None if isinstance(e, float) and e == 0.0 else e

    perm = _pivot_order(M)
    M = [[nz(M[perm[i]][perm[j]]) for j in range(n)] for i in range(n)]
    cols = [[nz(b[perm[i]]) for i in range(n)] for b in cols]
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
        sol = [None] * n
        for i in range(n):
            sol[perm[i]] = z[i]
        out.append(sol)
    return out


def make_vars(prefix: str, n: int) -> list:
    """``n`` heyoka variables ``prefix0 .. prefix{n-1}`` (a list, whatever ``n``)."""
    return [hy.make_vars(f"{prefix}{i}") for i in range(n)]


def _z(e):
    return 0.0 if e is None else e


def _dot(a, b):
    """``sum a_i b_i`` over the entries that are not None (numbers 0 count as None)."""
    s = None
    for ai, bi in zip(a, b):
        if ai is None or bi is None or (isinstance(ai, float) and ai == 0.0):
            continue
        if isinstance(ai, float) and ai in (1.0, -1.0):
            t = bi if ai == 1.0 else -bi  # a constraint row's unit entries: no product
        else:
            t = ai * bi
        s = t if s is None else s + t
    return s


def _constraint_rows(J: np.ndarray) -> list[list[float | None]]:
    return [[None if v == 0.0 else float(v) for v in row] for row in J]


@dataclass
class Constraint:
    """One distinct phase constraint ``J q' = 0``, with its Schur-complement pieces (expressions).

    ``W`` (n x r) is ``M^-1 J^T`` by columns, ``S`` (r x r) is ``J W``.
    """

    J: np.ndarray
    W: list
    S: list


@dataclass
class HeyokaSystem:
    """Everything the compiled objects of one model are made of (built on a cache miss only).

    Attributes
    ----------
    x : list
        State variables ``x0 .. x{n_x-1}`` (rad, rad/s).
    n_k : int
        Number of hoisted parameters.
    fields : list
        ``x'`` (n_x expressions; the phase by its gate parameters).
    events : list of (expression, direction)
        Scalar and variational integrators: the phase event (``n_phase_events`` of them, one per
        phase guard, when a guard counts crossings either way), then each phase's falls, then the
        falls armed throughout; ``event_falls`` names the fall of each event after those.
    batch_events : list of (expression, direction)
        The same for the batch integrator (falls armed throughout gated by ``run``).
    jumps : dict of int to list
        Per phase guard with a compiled jump: ``x+`` (n_x) then the energy lost (J); for heel strike
        (the last phase) ``x+``, the step length (m) and the energy lost. Inputs: ``x``, ``k``, slope.
    jump_jacs : dict of int to list
        ``d x+ / d x-`` (row-major) of each compiled jump.
    guard_grads : list of list
        Each phase guard's gradient ``d g / d x``.
    start : list
        ``g, g', g''`` of each start check (inputs as the jumps), and ``start_info`` their
        ``(outcome, at_rest, direction)``.
    begin, heel_begin : list
        For a batch lane starting a step at ``x``: the feedback input ``U - K (x - x_ref)``, then
        the start checks; ``heel_begin``: heel strike's jump followed by the same at ``x+``.
        Inputs ``walk_vars``: ``x``, ``k``, slope, ``U`` (n_u), ``K`` (n_u x n_x row-major),
        ``x_ref`` (n_x).
    k_values, p_vars : list
        The hoisted parameters as expressions in the model parameters ``p*``, and those variables.
    """

    x: list
    n_k: int
    n_u: int
    fields: list
    events: list
    batch_events: list
    n_phase_events: int
    event_falls: list
    jumps: dict
    jump_jacs: dict
    guard_grads: list
    start: list
    start_info: list
    k_values: list
    p_vars: list
    in_vars: list = field(default_factory=list)  # x, then k, then slope: the jumps' inputs
    u_pars: list = field(default_factory=list)
    begin: list = field(default_factory=list)
    heel_begin: list | None = None
    walk_vars: list = field(default_factory=list)


def build_system(model: WalkerModel, heel_jump: bool) -> HeyokaSystem:
    """The heyoka expressions of ``model`` (see the module docstring).

    Parameters
    ----------
    model : WalkerModel
        The walker (its definition is derived with sympy, see :func:`derive`).
    heel_jump : bool
        Whether to build the heel-strike jump (a model with its own ``impact`` keeps it).

    Returns
    -------
    HeyokaSystem
    """
    defn = model.definition()
    d = derive(defn)
    n, nx, nu = model.n_q, model.n_x, model.n_u
    params = tuple(defn.params)
    phases = model.phase_guards()
    n_ph = len(phases)
    xsym = sp.symbols(f"x0:{nx}", real=True)
    slope_s = sp.Symbol("slope", real=True)
    g_ph, g_pf, g_f = _guards(model, xsym, slope_s)
    starts = _start_guards(model, xsym, slope_s) or []
    qdd_s = sp.symbols(f"qdd0:{n}", real=True)
    rate = list(xsym[n:]) + list(qdd_s)

    def deriv(e):
        return sum((sp.diff(e, v) * r for v, r in zip(xsym, rate)), sp.Integer(0))

    start_exprs = []
    for _, at_rest, _, g in starts:
        g1 = deriv(g)
        start_exprs += [g, g1, deriv(g1) if at_rest else sp.Integer(0)]
    to_x = dict(zip(defn.q, xsym[:n])) | dict(zip(d.qd, xsym[n:]))
    exprs = (
        [d.M[i, j] for i in range(n) for j in range(n)]
        + [d.N[i] + d.G[i] for i in range(n)]
        + [d.B[i, j] for i in range(n) for j in range(nu)]
        + [d.De[i, j] for i in range(n + 2) for j in range(n + 2)]
        + [d.E[i, j] for i in range(2) for j in range(n + 2)]
        + [d.T, defn.swing_foot[0], defn.swing_foot[1]]
        + (list(d.impact) if d.impact is not None else [])
    )
    exprs = [sp.sympify(e).xreplace(to_x) for e in exprs]
    n_guard = len(g_ph) + sum(len(f) for f in g_pf) + len(g_f)
    red, ksyms, kvals = hoist_parameters(
        exprs + g_ph + [e for f in g_pf for e in f] + g_f + start_exprs, params
    )
    x = make_vars("x", nx)
    nk = len(ksyms)
    par_slope = hy.par[nk]
    u_pars = [hy.par[nk + 1 + j] for j in range(nu)]
    gates = [hy.par[nk + 1 + nu + i] for i in range(n_ph)]
    run = hy.par[nk + 1 + nu + n_ph]
    s_dict = dict(zip(xsym, x)) | {s: hy.par[i] for i, s in enumerate(ksyms)} | {slope_s: par_slope}

    def H(e, extra=None):
        e = sp.sympify(e)
        return None if e == 0 else hy.from_sympy(e, s_dict if extra is None else s_dict | extra)

    it = iter(red)

    def take(k):
        return [next(it) for _ in range(k)]

    Ms, hs, Bs = take(n * n), take(n), take(n * nu)
    Des, Es = take((n + 2) ** 2), take(2 * (n + 2))
    Ts, sfx, sfy = take(3)
    imp = take(n) if d.impact is not None else None
    r_ph = take(len(g_ph))
    r_pf = [take(len(f)) for f in g_pf]
    r_f = take(len(g_f))
    r_start = take(len(start_exprs))
    assert len(r_ph) + sum(len(f) for f in r_pf) + len(r_f) == n_guard
    q, qd = x[:n], x[n:]

    # -- the fields --------------------------------------------------------------------------
    M = [[H(Ms[i * n + j]) for j in range(n)] for i in range(n)]
    rhs_q = []
    for i in range(n):
        e = None if H(hs[i]) is None else -H(hs[i])
        for j in range(nu):
            b = H(Bs[i * nu + j])
            if b is not None:
                e = b * u_pars[j] if e is None else e + b * u_pars[j]
        rhs_q.append(e)
    Js = [phase_constraint(g, n) for g in phases]
    distinct: list[np.ndarray] = []
    phase_c = []
    for J in Js:
        if J is None:
            phase_c.append(None)
            continue
        for ci, K in enumerate(distinct):
            if K.shape == J.shape and np.array_equal(K, J):
                phase_c.append(ci)
                break
        else:
            distinct.append(J)
            phase_c.append(len(distinct) - 1)
    # the heel strike's rows join E below; the lock jumps use the constraint of the next phase
    cols = [rhs_q] + [list(row) for J in distinct for row in _constraint_rows(J)]
    sol = ldl_solve(M, cols)
    a = sol[0]
    cons = []
    pos = 1
    for J in distinct:
        r = len(J)
        rows = _constraint_rows(J)
        W = sol[pos : pos + r]
        pos += r
        S = [[_z(_dot(rows[i], W[j])) for j in range(r)] for i in range(r)]
        cons.append(Constraint(J=J, W=W, S=S))

    def correction(c: Constraint, v: list) -> list:
        """``W S^-1 J v`` for the rates or accelerations ``v`` (n entries)."""
        rows = _constraint_rows(c.J)
        Jv = [_dot(row, v) for row in rows]
        if len(rows) == 1:
            lam = [None if Jv[0] is None else Jv[0] / c.S[0][0]]
        else:
            lam = ldl_solve(c.S, [Jv])[0]
        return [_dot(lam, [c.W[j][i] for j in range(len(rows))]) for i in range(n)]

    qdd = [_z(e) for e in a]
    for ci, c in enumerate(cons):
        gsum = None
        for i in range(n_ph):
            if phase_c[i] == ci:
                gsum = gates[i] if gsum is None else gsum + gates[i]
        corr = correction(c, a)
        qdd = [e if k is None else e - gsum * k for e, k in zip(qdd, corr)]
    fields = list(qd) + [e * 1.0 for e in qdd]

    # -- the events --------------------------------------------------------------------------
    if all(g.direction for g in phases):
        gsum_all = None
        phase_ev = None
        for i, g in enumerate(phases):
            term = gates[i] * (float(g.direction) * H(r_ph[i]))
            phase_ev = term if phase_ev is None else phase_ev + term
            gsum_all = gates[i] if gsum_all is None else gsum_all + gates[i]
        events = [(phase_ev + (1.0 - gsum_all), 1)]
    else:  # a guard crossed either way: one gated event per phase guard
        events = [
            (gates[i] * H(r_ph[i]) + (1.0 - gates[i]), g.direction) for i, g in enumerate(phases)
        ]
    batch_events = list(events)
    n_phase_events = len(events)
    event_falls = []
    for i, g in enumerate(phases):
        for f, e in zip(g.falls, r_pf[i]):
            ev = (gates[i] * H(e) + (1.0 - gates[i]), f.direction)
            events.append(ev)
            batch_events.append(ev)
            event_falls.append(f.name)
    for f, e in zip(model.fall_guards(), r_f):
        events.append((H(e) * 1.0, f.direction))
        batch_events.append((run * H(e) + (1.0 - run), f.direction))
        event_falls.append(f.name)

    # -- the jumps ---------------------------------------------------------------------------
    T = H(Ts)
    x_names = [str(v) for v in x]

    def kinetic_at(state):
        return hy.subs(T, dict(zip(x_names, state)))

    jumps, jump_jacs = {}, {}
    for i in range(n_ph - 1):
        ci = phase_c[i + 1]
        if phases[i].jump is None or ci is None or ci == phase_c[i]:
            continue
        corr = correction(cons[ci], list(qd))
        x_plus = list(q) + [v if k is None else v - k for v, k in zip(qd, corr)]
        jumps[i] = x_plus + [T - kinetic_at(x_plus)]
        jump_jacs[i] = hy.diff_tensors(x_plus, diff_args=x, diff_order=1).jacobian
    rl = affine_relabel(model)
    if heel_jump and rl is not None:
        J_last = Js[-1]
        if imp is not None:
            qd_plus = [_z(H(e)) for e in imp] if J_last is None else None
        else:
            De = [[H(Des[i * (n + 2) + j]) for j in range(n + 2)] for i in range(n + 2)]
            E = [[H(Es[i * (n + 2) + j]) for j in range(n + 2)] for i in range(2)]
            if J_last is not None:
                E += [[None, None] + row for row in _constraint_rows(J_last)]
            qem = [None, None] + list(qd)
            W = ldl_solve(De, E)  # D_e^-1 E^T, by columns
            S = [[_z(_dot(E[r], W[c])) for c in range(len(E))] for r in range(len(E))]
            v = [_dot(E[r], qem) for r in range(len(E))]
            F = ldl_solve(S, [[None if e is None else -e for e in v]])[0]
            qd_plus = [qd[i] + _z(_dot(F, [W[c][i + 2] for c in range(len(E))])) for i in range(n)]
        if qd_plus is not None:
            R, c = rl
            post = list(q) + list(qd_plus)
            x_plus = []
            for i in range(nx):
                e = float(c[i]) + 0.0 * x[0]
                for j in range(nx):
                    if R[i, j] != 0.0:
                        e = e + float(R[i, j]) * post[j]
                x_plus.append(e)
            length = hy.sqrt(_z(H(sfx)) ** 2 + _z(H(sfy)) ** 2)
            jumps[n_ph - 1] = x_plus + [length, T - kinetic_at(x_plus)]
            jump_jacs[n_ph - 1] = hy.diff_tensors(x_plus, diff_args=x, diff_order=1).jacobian
    guard_grads = []
    for i in range(n_ph):
        gg = hy.diff_tensors([H(r_ph[i]) * 1.0], diff_args=x, diff_order=1).jacobian
        guard_grads.append([gg[0, j] for j in range(nx)])

    # -- the start checks: along the first phase's field --------------------------------------
    start = []
    if starts:
        c0 = phase_c[0]
        acc = [_z(e) for e in a]
        if c0 is not None:
            acc = [e if k is None else e - k for e, k in zip(acc, correction(cons[c0], a))]
        extra = dict(zip(qdd_s, acc))
        start = [_z(H(e, extra)) * 1.0 + 0.0 * x[0] for e in r_start]

    p_vars = make_vars("p", len(params))
    pd = {s: v for s, v in zip(params, p_vars)}
    k_values = [
        hy.from_sympy(sp.sympify(v), pd) * 1.0 if v.free_symbols else hy.expression(float(v))
        for v in kvals
    ]
    k_vars = make_vars("k", nk)
    slope_var = hy.make_vars("slope_")
    to_in = {hy.par[i]: k_vars[i] for i in range(nk)} | {par_slope: slope_var}

    def inputs_only(es, inputs=False):
        m = to_in | ({u: hy.expression(0.0) for u in u_pars} if inputs else {})
        return [hy.subs(e, m) for e in es]

    jumps_in = {i: inputs_only(v) for i, v in jumps.items()}
    start_in = inputs_only(start, inputs=True)
    # what a lane of the batch needs at the start of each step: the feedback's input and the
    # start checks, at a state; and the same right after heel strike (composed with the jump)
    U_v, K_v, r_v = make_vars("U", nu), make_vars("K", nu * nx), make_vars("r", nx)

    def begin_at(xe):
        u = []
        for j in range(nu):
            e = U_v[j]
            for i in range(nx):
                e = e - K_v[j * nx + i] * (xe[i] - r_v[i])
            u.append(e)
        return u + [hy.subs(e, dict(zip(x_names, xe))) for e in start_in]

    last = n_ph - 1
    return HeyokaSystem(
        x=x,
        n_k=nk,
        n_u=nu,
        fields=fields,
        events=events,
        batch_events=batch_events,
        n_phase_events=n_phase_events,
        event_falls=event_falls,
        jumps=jumps_in,
        jump_jacs={
            i: inputs_only([J[r, s] for r in range(nx) for s in range(nx)])
            for i, J in jump_jacs.items()
        },
        guard_grads=[inputs_only(g) for g in guard_grads],
        start=start_in,
        start_info=[(name, at_rest, direction) for name, at_rest, direction, _ in starts],
        k_values=k_values,
        p_vars=p_vars,
        in_vars=x + k_vars + [slope_var],
        u_pars=u_pars,
        begin=begin_at(list(x)),
        heel_begin=(jumps_in[last] + begin_at(jumps_in[last][:nx]) if last in jumps_in else None),
        walk_vars=x + k_vars + [slope_var] + U_v + K_v + r_v,
    )
