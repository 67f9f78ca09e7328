"""Symbolic derivation of a planar point-mass walker, and code generation from it.

A walker is described by :class:`Definition`: its generalized coordinates, its point masses and their
positions (stance foot at the origin), the swing-foot position and the generalized forces of its
inputs. From that alone this module derives, with sympy,

* the swing-phase equations of motion by Lagrange, ``M(q) q'' + N(q, q') + G(q) = B(q) u``,
* the energies ``T`` and ``V``,
* the heel-strike impact in floating-base form: the stance foot position ``(x_s, y_s)`` is added to
  ``q`` to give the extended inertia ``D_e``, and the swing-foot Jacobian ``E`` gives the plastic impact
  ``D_e (q_e'+ - q_e'-) = E^T F``, ``E q_e'+ = 0``,
* the partial derivatives used by the variational equations,
* rigid bodies (``Definition.bodies``, :mod:`~bipedlab.passive.models.bodies`) add
  ``1/2 m v_c^2 + 1/2 I w^2`` and ``m g y_c`` to the point masses' energies,
* optionally, a singular mass limit (``Definition.limit``): some masses are ``limit * mass`` and the
  equations are those of ``limit -> 0`` (rows that vanish are divided by ``limit`` first), with the
  impact as the limit of the plastic-impact solution (Garcia et al.'s simplest walker, m/M -> 0),

and writes them as plain-Python functions (``math`` calls into preallocated arrays; the scipy backend
and the model's own numeric methods use them). The source is cached on disk keyed by a hash of the
definition, so sympy runs once per model, not once per process. The heyoka backend
(:mod:`bipedlab.passive.dynamics`) builds its integrators from :func:`derive` directly, with the
parameter-only subexpressions hoisted out (:func:`hoist_parameters`).
"""

from __future__ import annotations

import hashlib
import importlib.metadata
import importlib.util
import json
import os
import pickle
import sys
import tempfile
from dataclasses import dataclass, field, replace
from functools import lru_cache
from pathlib import Path
from types import ModuleType

import sympy as sp
from sympy.printing.pycode import PythonCodePrinter

from bipedlab._io import atomic_path, atomic_write

CODEGEN_VERSION = "4"
LIMIT_VERSION = "2"


@dataclass(frozen=True)
class PointMass:
    """A point mass ``mass`` at ``position = (x, y)``.

    Attributes
    ----------
    name : str
        Point name (also a drawing point).
    mass : sympy.Expr
        Mass, kg, in the parameters.
    position : tuple of sympy.Expr
        ``(x, y)``, m, in q and the parameters; stance foot at the origin, y up.
    """

    name: str
    mass: sp.Expr
    position: tuple[sp.Expr, sp.Expr]


@dataclass(frozen=True)
class Definition:
    """Everything a planar walker's equations are derived from.

    Attributes
    ----------
    name : str
        Model name, used for the cache file.
    q : tuple of sympy.Symbol
        Generalized coordinates (angles, rad).
    params : tuple of sympy.Symbol
        Parameters, in the order of the walker's parameter vector (the spec's ``[parameters]``).
    gravity : sympy.Symbol
        The gravity parameter (one of ``params``), m/s^2; potential is ``sum m g y``.
    masses : tuple of PointMass
        The point masses, positions with the stance foot at the origin, y up (horizontal ground).
    swing_foot : (x, y)
        Swing-foot position, same frame.
    inputs : tuple of tuple
        Generalized force of each unit input on ``q`` (one row per input).
    draw_points : tuple of (name, (x, y))
        Extra points for drawing (hip, feet), same frame.
    bodies : tuple of RigidBody
        Rigid links with a moment of inertia (:class:`~bipedlab.passive.models.bodies.RigidBody`):
        their ``1/2 m v_c^2 + 1/2 I w^2`` and ``m g y_c`` join the point masses' energies.
    limit : sympy.Symbol, optional
        A mass-ratio symbol (not a parameter) that multiplies some masses and is taken to 0: the
        equation rows that vanish at ``limit = 0`` are divided by it first (the massless limb keeps
        its own, leading-order equation), the equations are then solved for the accelerations
        (``M = I``), energies are those at ``limit = 0``, and the impact is the ``limit -> 0`` limit of
        the plastic-impact solution, generated as ``impact_velocity`` (``EXPLICIT_IMPACT = True``).
    """

    name: str
    q: tuple[sp.Symbol, ...]
    params: tuple[sp.Symbol, ...]
    gravity: sp.Symbol
    masses: tuple[PointMass, ...]
    swing_foot: tuple[sp.Expr, sp.Expr]
    inputs: tuple[tuple[sp.Expr, ...], ...] = ()
    draw_points: tuple[tuple[str, tuple[sp.Expr, sp.Expr]], ...] = field(default=())
    limit: sp.Symbol | None = None
    bodies: tuple = ()

    def key(self) -> str:
        """A stable hash of the definition (used to name the generated module).

        Returns
        -------
        str
            16 hex digits.
        """
        text = CODEGEN_VERSION + sp.srepr(
            (
                self.q,
                self.params,
                self.gravity,
                [(m.name, m.mass, m.position) for m in self.masses],
                self.swing_foot,
                self.inputs,
                self.draw_points,
            )
        )
        if self.limit is not None:  # only then: the keys of regular models stay as they were
            text += f"|limit {LIMIT_VERSION} " + sp.srepr(self.limit)
        if self.bodies:  # likewise: point-mass models keep their keys
            text += "|bodies " + sp.srepr([b.key_terms() for b in self.bodies])
        return hashlib.sha256(text.encode()).hexdigest()[:16]


@dataclass(frozen=True)
class Derived:
    """The derived symbolic model (sympy matrices).

    Attributes
    ----------
    definition : Definition
        What it was derived from.
    qd : tuple of sympy.Symbol
        The rate symbols (rad/s).
    M, N, G, B : sympy.Matrix
        ``M(q) q'' + N(q, q') + G(q) = B(q) u``: kg m^2, N m, N m, per unit input.
    T, V : sympy.Expr
        Kinetic and potential energy, J.
    De, E : sympy.Matrix
        Floating-base impact inertia ``(n+2, n+2)`` and swing-foot Jacobian ``(2, n+2)``.
    impact : sympy.Matrix or None
        Post-impact rates (singular-limit models only).
    """

    definition: Definition
    qd: tuple[sp.Symbol, ...]
    M: sp.Matrix
    N: sp.Matrix
    G: sp.Matrix
    B: sp.Matrix
    T: sp.Expr
    V: sp.Expr
    De: sp.Matrix
    E: sp.Matrix
    #: post-impact rates (before relabelling) in terms of the pre-impact state, when the definition
    #: has a singular ``limit`` (the KKT system is singular there); None otherwise
    impact: sp.Matrix | None = None


def derive(defn: Definition) -> Derived:
    """Lagrange's equations and the impact matrices of ``defn`` (sympy, no numbers).

    Derived once per definition: kept in memory for the process and pickled beside the generated
    module (``derived_<name>_<key>_<sympy version>.pkl``, written atomically; a file that cannot be
    read is derived again), so the code generation and the heyoka backend share one derivation and
    a later process with a cold compiled-code cache does not run sympy's simplification again.

    Parameters
    ----------
    defn : Definition
        The walker's description.

    Returns
    -------
    Derived
        The sympy equations, energies and impact matrices.
    """
    key = defn.key()
    d = _DERIVED.get(key)
    if d is None:
        path = cache_dir() / f"derived_{defn.name}_{key}_{sp.__version__}.pkl"
        d = _read_pickle(path)
        if not isinstance(d, Derived):
            d = _derive(defn)
            _write_pickle(path, d)
        d = _DERIVED[key] = replace(d, definition=defn)
    return d


_DERIVED: dict[str, Derived] = {}


def _read_pickle(path: Path):
    try:
        with open(path, "rb") as f:
            return pickle.load(f)
    except FileNotFoundError:
        return None
    except Exception:  # noqa: BLE001 - truncated or written by another sympy: derive again
        return None


def _write_pickle(path: Path, obj) -> None:
    """Best effort (a definition holding something pickle cannot write is just not kept)."""
    try:
        with atomic_path(path) as tmp, open(tmp, "wb") as f:
            pickle.dump(obj, f, protocol=pickle.HIGHEST_PROTOCOL)
    except (pickle.PicklingError, TypeError, AttributeError, OSError):
        pass


def _derive(defn: Definition) -> Derived:
    n = len(defn.q)
    qd = sp.symbols(f"qd0:{n}", real=True)

    def velocity(pos, coords, rates):
        return sp.Matrix([sum(sp.diff(c, s) * r for s, r in zip(coords, rates)) for c in pos])

    T = sp.Integer(0)
    V = sp.Integer(0)
    for pm in defn.masses:
        v = velocity(pm.position, defn.q, qd)
        T += sp.Rational(1, 2) * pm.mass * (v.T * v)[0, 0]
        V += pm.mass * defn.gravity * pm.position[1]
    for body in defn.bodies:
        T += body.kinetic_energy(defn.q, qd)
        V += body.potential_energy(defn.gravity)
    T = sp.expand(T)
    # (with a singular limit these are intermediate and simplified after the limit instead)
    simp = _trig_collect if defn.limit is None else sp.expand
    M = sp.Matrix(n, n, lambda i, j: simp(sp.diff(T, qd[i], qd[j])))
    # N_i = sum_jk dM_ij/dq_k qd_j qd_k - dT/dq_i  (Coriolis and centrifugal terms)
    N = sp.Matrix(
        [
            simp(
                sp.expand(
                    sum(
                        sp.diff(M[i, j], defn.q[k]) * qd[j] * qd[k]
                        for j in range(n)
                        for k in range(n)
                    )
                    - sp.diff(T, defn.q[i])
                )
            )
            for i in range(n)
        ]
    )
    G = sp.Matrix([simp(sp.diff(V, s)) for s in defn.q])
    B = (
        sp.Matrix(n, len(defn.inputs), lambda i, j: defn.inputs[j][i])
        if defn.inputs
        else sp.zeros(n, 0)
    )

    # Extended coordinates: the stance foot free in the plane.
    xs, ys = sp.symbols("x_s y_s", real=True)
    qe = (xs, ys) + tuple(defn.q)
    qed = sp.symbols(f"qed0:{n + 2}", real=True)
    Te = sp.Integer(0)
    for pm in defn.masses:
        pos = (pm.position[0] + xs, pm.position[1] + ys)
        v = velocity(pos, qe, qed)
        Te += sp.Rational(1, 2) * pm.mass * (v.T * v)[0, 0]
    for body in defn.bodies:
        Te += body.kinetic_energy(qe, qed, offset=(xs, ys))
    Te = sp.expand(Te)
    De = sp.Matrix(n + 2, n + 2, lambda i, j: simp(sp.diff(Te, qed[i], qed[j])))
    foot = (defn.swing_foot[0] + xs, defn.swing_foot[1] + ys)
    E = sp.Matrix(2, n + 2, lambda i, j: sp.diff(foot[i], qe[j]))
    if defn.limit is None:
        return Derived(defn, qd, M, N, G, B, T, V, De, E)
    eps = defn.limit
    impact = _impact_limit(defn, De, E, qd)
    M, N, G, B = _singular_limit(defn, M, N, G, B)
    z = {eps: 0}
    De0, E0 = De.subs(z).applyfunc(sp.trigsimp), E.subs(z).applyfunc(sp.trigsimp)
    return Derived(
        defn, qd, M, N, G, B, sp.trigsimp(T.subs(z)), sp.trigsimp(V.subs(z)), De0, E0, impact
    )


def _trig_collect(expr: sp.Expr) -> sp.Expr:
    """``expr`` (a polynomial in sines and cosines of the coordinates) with its products of sines
    and cosines turned into sums (sympy's ``TR8``: ``sin a sin b + cos a cos b = cos(a - b)``,
    ``sin^2 + cos^2 = 1``), the terms collected by trigonometric factor and their coefficients
    factored. The same function as ``trigsimp`` gives (equal to ~1e-16 at random points for the
    built-in walkers), in a similar form, at a third of the cost (0.7 s instead of 2.3 s CPU for
    the torso walker, 2.6 s instead of 9.5 s for the kneed one: the cold start is bound by it)."""
    from sympy.simplify.fu import TR8

    e = sp.expand(TR8(sp.expand(expr)))
    trig = sorted(e.atoms(sp.sin, sp.cos), key=sp.default_sort_key)
    return sp.collect(e, trig, func=sp.factor) if trig else sp.factor(e)


def _trig_polynomial(exprs, q):
    """``exprs`` as polynomials in ``c_i = cos(q_i)``, ``s_i = sin(q_i)``; also the back-substitution
    and the circle relations ``c_i^2 + s_i^2 - 1`` (a Groebner basis for ``c > s``)."""
    cs = [sp.Symbol(f"_c{i}") for i in range(len(q))]
    ss = [sp.Symbol(f"_s{i}") for i in range(len(q))]
    fwd = {}
    for qi, c, s in zip(q, cs, ss):
        fwd[sp.cos(qi)] = c
        fwd[sp.sin(qi)] = s
    polys = [sp.expand(sp.expand_trig(sp.sympify(e))).xreplace(fwd) for e in exprs]
    for e in polys:
        if e.has(*q):
            raise ValueError(f"{e} is not polynomial in sin/cos of the coordinates")
    back = {v: k for k, v in fwd.items()}
    circles = [c**2 + s**2 - 1 for c, s in zip(cs, ss)]
    return polys, back, cs + ss, circles


def _normal_form(poly: sp.Expr, gens: list, circles: list) -> sp.Expr:
    """Canonical remainder of ``poly`` modulo the circle relations (0 iff identically 0)."""
    poly = sp.expand(poly)
    if poly == 0:
        return poly
    free = sorted(poly.free_symbols - set(gens), key=str)
    return sp.reduced(poly, circles, *gens, *free)[1]


def _singular_limit(defn: Definition, M, N, G, B):
    """The ``limit -> 0`` swing-phase equations, solved for the accelerations (``M = I``)."""
    eps, n, nu = defn.limit, M.shape[0], B.shape[1]
    rows = []
    for i in range(n):
        row = [M[i, j] for j in range(n)] + [N[i], G[i]] + [B[i, j] for j in range(nu)]
        row = [sp.expand(e) for e in row]
        if any(sp.diff(e, eps, 2) != 0 for e in row):
            raise ValueError(
                f"the masses of {defn.name!r} must be linear in the limit symbol {eps}"
            )
        lead = [e.subs(eps, 0) for e in row]
        polys, _, gens, circles = _trig_polynomial(lead, defn.q)
        if all(_normal_form(e, gens, circles) == 0 for e in polys):
            lead = [sp.diff(e, eps) for e in row]  # a massless limb: its own leading-order equation
        rows.append(lead)
    M0 = sp.Matrix(n, n, lambda i, j: rows[i][j])
    N0 = sp.Matrix([rows[i][n] for i in range(n)])
    G0 = sp.Matrix([rows[i][n + 1] for i in range(n)])
    B0 = sp.Matrix(n, nu, lambda i, j: rows[i][n + 2 + j]) if nu else sp.zeros(n, 0)
    det = sp.simplify(M0.det())
    if det == 0:
        raise ValueError(f"the {eps} -> 0 limit of {defn.name!r} leaves a singular mass matrix")
    Minv = sp.simplify(M0.adjugate() / det)

    def solve(v):
        return (Minv * v).applyfunc(lambda e: sp.trigsimp(sp.expand(e)))

    return sp.eye(n), solve(N0), solve(G0), solve(B0) if nu else B0


def _impact_limit(defn: Definition, De: sp.Matrix, E: sp.Matrix, qd) -> sp.Matrix:
    """``lim_{limit -> 0}`` of the plastic-impact rates, by Cramer's rule over polynomial rings.

    The KKT matrix and right-hand side are polynomials in ``limit``, ``cos q_i``, ``sin q_i``, the
    rates and the parameters; each determinant's lowest-order coefficient in ``limit`` that does not
    vanish modulo ``cos^2 + sin^2 = 1`` gives the limit.
    """
    from sympy.polys.matrices import DomainMatrix

    eps, n = defn.limit, len(defn.q)
    K = sp.zeros(n + 4, n + 4)
    K[: n + 2, : n + 2] = De
    K[: n + 2, n + 2 :] = -E.T
    K[n + 2 :, : n + 2] = E
    rhs = sp.Matrix.vstack(De * sp.Matrix([0, 0, *qd]), sp.zeros(2, 1))
    flat, back, tgens, circles = _trig_polynomial(list(K) + list(rhs), defn.q)
    Kp = sp.Matrix(n + 4, n + 4, flat[: (n + 4) ** 2])
    rp = flat[(n + 4) ** 2 :]
    params = [s for s in defn.params if isinstance(s, sp.Symbol)]
    dom = sp.QQ[tuple([eps, *tgens, *params])]
    dom_qd = sp.QQ[tuple([eps, *tgens, *params, *qd])]
    # K^-1 = adj(K) / det(K), both division-free (Berkowitz); the solution is adj(K) rhs / det(K)
    adj, det = DomainMatrix.from_list_sympy(n + 4, n + 4, Kp.tolist()).convert_to(dom).adj_det()
    r = DomainMatrix.from_list_sympy(n + 4, 1, [[e] for e in rp]).convert_to(dom_qd)
    num = (adj.convert_to(dom_qd) * r).to_Matrix()

    def lowest(expr):
        P = sp.Poly(expr, eps)
        for k in range(P.degree() + 1):
            ck = _normal_form(P.coeff_monomial(eps**k), tgens, circles)
            if ck != 0:
                return k, ck
        return None, sp.Integer(0)

    kd, cd = lowest(dom.to_sympy(det))
    if kd is None:
        raise ValueError(f"the impact matrix of {defn.name!r} is singular for every {eps}")
    out = []
    for k in range(n):
        kn, cn = lowest(num[2 + k])
        if kn is None or kn > kd:
            out.append(sp.Integer(0))
            continue
        if kn < kd:
            raise ValueError(f"the impact of {defn.name!r} has no finite {eps} -> 0 limit")
        val = sp.cancel(cn / cd).xreplace(back)
        out.append(sp.trigsimp(val) if sp.count_ops(val) < 400 else val)
    return sp.Matrix(out)


class _Printer(PythonCodePrinter):
    def _print_Symbol(self, expr):  # noqa: N802 - sympy's naming
        return expr.name


def _function(
    name: str,
    args: list[str],
    outputs: list[tuple[str, sp.Expr]],
    subs: dict,
    returns: list[sp.Expr] | None = None,
) -> str:
    """Source of ``def name(args)`` computing ``outputs`` (target, expr) with common subexpressions."""
    printer = _Printer({"fully_qualified_modules": True, "standard": "python3"})
    exprs = [e.subs(subs) for _, e in outputs] + [e.subs(subs) for e in (returns or [])]
    reps, reduced = sp.cse(exprs, symbols=sp.numbered_symbols("c"), optimizations="basic")
    lines = [f"def {name}({', '.join(args)}):"]
    for sym, e in reps:
        lines.append(f"    {sym} = {printer.doprint(e)}")
    for (target, _), e in zip(outputs, reduced[: len(outputs)]):
        lines.append(f"    {target} = {printer.doprint(sp.Float(e) if e.is_number else e)}")
    if returns:
        rets = ", ".join(printer.doprint(e) for e in reduced[len(outputs) :])
        lines.append(f"    return ({rets},)" if len(returns) == 1 else f"    return {rets}")
    elif not outputs:
        lines.append("    return None")
    return "\n".join(lines)


def generate_source(d: Derived) -> str:
    """Python source of the numeric model functions (see module docstring for the list).

    Parameters
    ----------
    d : Derived
        The derived model.

    Returns
    -------
    str
        Module source: ``mass_matrix``, ``bias``, ``input_matrix``, ``energy``, ``impact_matrices``,
        ``points``, ``swing_foot``, their partial derivatives, and ``impact_velocity`` for a
        singular-limit model; each fills preallocated arrays from ``(q, qd, p)``.
    """
    defn = d.definition
    n = len(defn.q)
    nu = d.B.shape[1]
    qs = [sp.Symbol(f"q_{i}") for i in range(n)]
    qds = [sp.Symbol(f"qd_{i}") for i in range(n)]
    ps = [sp.Symbol(f"p_{i}") for i in range(len(defn.params))]
    subs = dict(zip(defn.q, qs)) | dict(zip(d.qd, qds)) | dict(zip(defn.params, ps))
    unpack_q = [f"    q_{i} = q[{i}]" for i in range(n)]
    unpack_qd = [f"    qd_{i} = qd[{i}]" for i in range(n)]
    unpack_p = [f"    p_{i} = p[{i}]" for i in range(len(defn.params))]

    def with_unpack(src: str, use_q=True, use_qd=False) -> str:
        head, body = src.split("\n", 1) if "\n" in src else (src, "")
        pre = (unpack_q if use_q else []) + (unpack_qd if use_qd else []) + unpack_p
        return "\n".join([head] + pre + ([body] if body else []))

    h = d.N + d.G
    funcs = []
    funcs.append(
        with_unpack(
            _function(
                "mass_matrix",
                ["q", "p", "out"],
                [(f"out[{i}, {j}]", d.M[i, j]) for i in range(n) for j in range(n)],
                subs,
            )
        )
    )
    funcs.append(
        with_unpack(
            _function(
                "bias", ["q", "qd", "p", "out"], [(f"out[{i}]", h[i]) for i in range(n)], subs
            ),
            use_qd=True,
        )
    )
    funcs.append(
        with_unpack(
            _function(
                "input_matrix",
                ["q", "p", "out"],
                [(f"out[{i}, {j}]", d.B[i, j]) for i in range(n) for j in range(nu)],
                subs,
            )
        )
    )
    funcs.append(
        with_unpack(
            _function("energy", ["q", "qd", "p"], [], subs, returns=[d.T, d.V]), use_qd=True
        )
    )
    funcs.append(
        with_unpack(
            _function(
                "impact_matrices",
                ["q", "p", "De", "E"],
                [(f"De[{i}, {j}]", d.De[i, j]) for i in range(n + 2) for j in range(n + 2)]
                + [(f"E[{i}, {j}]", d.E[i, j]) for i in range(2) for j in range(n + 2)],
                subs,
            )
        )
    )
    pts = [(pm.name, pm.position) for pm in defn.masses] + list(defn.draw_points)
    funcs.append(
        with_unpack(
            _function(
                "points",
                ["q", "p", "out"],
                [(f"out[{k}, {c}]", pos[c]) for k, (_, pos) in enumerate(pts) for c in range(2)],
                subs,
            )
        )
    )
    funcs.append(
        with_unpack(
            _function(
                "swing_foot",
                ["q", "p", "out"],
                [(f"out[{c}]", defn.swing_foot[c]) for c in range(2)],
                subs,
            )
        )
    )
    # Partial derivatives for the variational equations: dM/dq_k, dh/dq, dh/dqd, dB/dq_k.
    funcs.append(
        with_unpack(
            _function(
                "mass_matrix_dq",
                ["q", "p", "out"],
                [
                    (f"out[{k}, {i}, {j}]", sp.diff(d.M[i, j], defn.q[k]))
                    for k in range(n)
                    for i in range(n)
                    for j in range(n)
                ],
                subs,
            )
        )
    )
    funcs.append(
        with_unpack(
            _function(
                "bias_jacobian",
                ["q", "qd", "p", "out_q", "out_qd"],
                [(f"out_q[{i}, {k}]", sp.diff(h[i], defn.q[k])) for i in range(n) for k in range(n)]
                + [
                    (f"out_qd[{i}, {k}]", sp.diff(h[i], d.qd[k]))
                    for i in range(n)
                    for k in range(n)
                ],
                subs,
            ),
            use_qd=True,
        )
    )
    funcs.append(
        with_unpack(
            _function(
                "input_matrix_dq",
                ["q", "p", "out"],
                [
                    (f"out[{k}, {i}, {j}]", sp.diff(d.B[i, j], defn.q[k]))
                    for k in range(n)
                    for i in range(n)
                    for j in range(nu)
                ],
                subs,
            )
        )
    )
    extra = ""
    if (
        d.impact is not None
    ):  # singular-limit models: the impact in closed form (see Definition.limit)
        funcs.append(
            with_unpack(
                _function(
                    "impact_velocity",
                    ["q", "qd", "p", "out"],
                    [(f"out[{i}]", d.impact[i]) for i in range(n)],
                    subs,
                ),
                use_qd=True,
            )
        )
        extra = "EXPLICIT_IMPACT = True\n"
    header = (
        f'"""Generated by bipedlab.passive.models.derivation for model {defn.name!r} '
        f'(key {defn.key()}); do not edit."""\nimport math\n\n'
        f"N_Q = {n}\nN_U = {nu}\nPOINT_NAMES = {tuple(name for name, _ in pts)!r}\n{extra}\n"
    )
    return header + "\n\n\n".join(funcs) + "\n"


def cache_dir() -> Path:
    """Where generated model modules live: ``$BIPEDLAB_CACHE/models`` or ``~/.cache/bipedlab/models``.

    Falls back to a folder under the system temp directory when that one is not writable.

    Returns
    -------
    pathlib.Path
        The folder (created).
    """
    base = os.environ.get("BIPEDLAB_CACHE") or os.path.join(
        os.path.expanduser("~"), ".cache", "bipedlab"
    )
    path = Path(base) / "models"
    try:
        path.mkdir(parents=True, exist_ok=True)
        probe = path / ".write-test"
        probe.touch()
        probe.unlink()
    except OSError:
        path = Path(tempfile.gettempdir()) / "bipedlab-cache" / "models"
        path.mkdir(parents=True, exist_ok=True)
    return path


def module_name(defn: Definition) -> str:
    """Name of the generated module of ``defn`` (and of its file in :func:`cache_dir`).

    Parameters
    ----------
    defn : Definition

    Returns
    -------
    str
        ``bipedlab_gen_<name>_<key>``: a new key (a changed definition) is a new module.
    """
    return f"bipedlab_gen_{defn.name}_{defn.key()}"


def compile_definition(defn: Definition) -> ModuleType:
    """The generated module of ``defn``: derived and written once, then imported from the cache.

    Parameters
    ----------
    defn : Definition
        The walker's description.

    Returns
    -------
    types.ModuleType
        The generated module (see :func:`generate_source`), kept in ``sys.modules``.
    """
    modname = module_name(defn)
    module = import_generated(modname)
    if module is not None:
        return module
    # atomic: concurrent processes never read half a file
    atomic_write(cache_dir() / f"{modname}.py", generate_source(derive(defn)))
    return import_generated(modname)


def import_generated(modname: str) -> ModuleType | None:
    """The generated module ``modname`` from the cache, imported once per process.

    Parameters
    ----------
    modname : str
        As :func:`module_name` gives it.

    Returns
    -------
    types.ModuleType or None
        None if its file is not in :func:`cache_dir` (yet).
    """
    if modname in sys.modules:
        return sys.modules[modname]
    path = cache_dir() / f"{modname}.py"
    if not path.exists():
        return None
    spec = importlib.util.spec_from_file_location(modname, path)
    module = importlib.util.module_from_spec(spec)
    assert spec.loader is not None
    spec.loader.exec_module(module)
    sys.modules[modname] = module
    return module


def code_key(model, extra: tuple[str, ...] = ()) -> str:
    """A hash of what a walker's compiled code comes from: its ``compile_key`` (the hash of its
    spec's text and the parameter values its guards hold), the source files that turn a spec into
    equations and guards (this module, ``bodies.py``, ``spec.py``, ``base.py``), ``extra`` (module
    files) and the sympy version.

    Parameters
    ----------
    model : WalkerModel
        The walker.
    extra : tuple of str
        Further source files the value depends on.

    Returns
    -------
    str
        24 hex digits.
    """
    here = Path(__file__)
    files = {str(here), *(str(here.with_name(f)) for f in ("bodies.py", "spec.py", "base.py"))}
    h = hashlib.sha256(_sources_hash(tuple(sorted(files | set(extra)))).encode())
    h.update(repr(model.compile_key).encode())
    return h.hexdigest()[:24]


@lru_cache(maxsize=None)
def _sources_hash(files: tuple[str, ...]) -> str:
    # once per process: the sources do not change under a running program
    h = hashlib.sha256(importlib.metadata.version("sympy").encode())
    for f in files:
        h.update(f.encode() + b"\0" + Path(f).read_bytes())
    return h.hexdigest()


def keyed_by_code(model, what: str, compute, extra: tuple[str, ...] = ()):
    """``compute()`` (a JSON value) for the walker ``model``, kept on disk under
    :func:`code_key`: with a warm cache, what the walker's spec determines (its definition's key,
    the compiled integrators' key) is read back without building the sympy description (~0.15 s of
    a warm ``passive gait`` for the torso walker). Any change to the spec or to that code, or
    another sympy, names a new file; the file is written atomically.

    Parameters
    ----------
    model : WalkerModel
        The walker.
    what : str
        Name of the value (part of the file name).
    compute : callable
        ``() -> value``; its result must survive a JSON round trip unchanged in meaning.
    extra : tuple of str
        Further source files the value depends on (see :func:`code_key`).

    Returns
    -------
    The value.
    """
    path = cache_dir() / f"code_{model.name}_{what}_{code_key(model, extra)}.json"
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        pass
    value = compute()
    try:
        atomic_write(path, json.dumps(value))
    except OSError:  # a read-only cache: computed again next time
        pass
    return value


def hoist_parameters(
    exprs: list[sp.Expr], params: tuple[sp.Symbol, ...], prefix: str = "_k"
) -> tuple[list[sp.Expr], list[sp.Symbol], list[sp.Expr]]:
    """Replace the parameter-only factors and terms of ``exprs`` by new symbols.

    Returns ``(reduced, symbols, values)``: ``reduced[i]`` is ``exprs[i]`` with each maximal
    parameter-only sub-product or sub-sum (e.g. ``m_l (l_a + l_b) l_b``) replaced by one of
    ``symbols``, whose value is the matching entry of ``values`` (an expression in ``params``).
    An integrator then takes ``values`` as run-time parameters: one compiled integrator serves every
    parameter set, and each step does no arithmetic on parameters alone (measured on the torso
    walker: a Taylor step of the hoisted system costs half that of the one with raw parameters).

    Parameters
    ----------
    exprs : list of sympy.Expr
        Expressions in the state and parameter symbols.
    params : tuple of sympy.Symbol
        The parameter symbols.
    prefix : str
        Name prefix of the new symbols (``_k0``, ``_k1``, ...).
    """
    pset = set(params)
    table: dict[sp.Expr, sp.Symbol] = {}
    values: list[sp.Expr] = []

    def const(e: sp.Expr) -> sp.Expr:
        if e.is_number:
            return e
        if e not in table:
            table[e] = sp.Symbol(f"{prefix}{len(values)}", real=True)
            values.append(e)
        return table[e]

    def walk(e: sp.Expr) -> sp.Expr:
        if e.is_number:
            return e
        if e.free_symbols <= pset:
            return const(e)
        if isinstance(e, (sp.Add, sp.Mul)):
            fixed = [a for a in e.args if a.free_symbols <= pset]
            rest = [walk(a) for a in e.args if not a.free_symbols <= pset]
            if fixed:
                rest.insert(0, const(e.func(*fixed)))
            return e.func(*rest)
        if not e.args:
            return e
        return e.func(*[walk(a) for a in e.args])

    return [walk(sp.sympify(e)) for e in exprs], list(table.values()), values
