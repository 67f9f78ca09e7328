"""The compiled step map: DOP853 with event location and the impact, in numba, for any walker model.

How it is built
---------------
For each model (its generated dynamics module and its guard functions) this module writes one
Python source file, ``<cache>/kernels/bipedlab_kernel_<model>_<hash>.py``, holding the hybrid step
as numba functions:

* the swing-phase right-hand side ``M q'' = B u - N - G`` (``M`` and ``N + G`` in one function
  from the model's sympy derivation, with sines and cosines of single coordinates, see
  :func:`fused_mass_bias_source`, checked against the generated ``mass_matrix``/``bias``; an
  in-place ``L D L^T`` solve), and its variational extension (generated ``mass_matrix_dq``,
  ``bias_jacobian``, ``input_matrix_dq``);
* an adaptive DOP853 step with Hairer's coefficients (scipy's copy of the tableau), the same error
  estimator, step-size control and initial step as ``solve_ivp(method="DOP853")``, and its 7th-order
  dense output (the three extra stages are only computed for steps that need the interpolant);
* event location by Brent's method on the guard along the dense output, ``xtol = rtol = 4 eps``
  (~1e-15 s), as ``solve_ivp``; the phases in the order of ``model.phase_guards()``, each restarted
  like a new ``solve_ivp`` call, with ``model.fall_guards()`` armed throughout;
* the plastic impact (the ``(n + 4)``-square KKT system by Gaussian elimination with partial
  pivoting) and the relabelling (an affine map read off ``model.relabel``), so a batch of walks never
  returns to Python between steps.

Nothing is allocated inside the integration loop. Two entry points are ``cache=True``:
``walk_serial`` (steps, walks, dense output) and ``variational_step`` (the step with its variational
equations, compiled only when exact Jacobians are asked for). The file name hashes everything the
compiled code depends on (the kernel source, the generated dynamics module's key, the guards' code
and closure values), so numba's on-disk cache (``__pycache__`` next to the file) is never stale and a
new process loads machine code instead of compiling. The model's Python functions reach the file
through a registry (:data:`_PENDING`) filled just before it is imported.

Measured on the torso walker (2 shared cores): a cold start takes ~3 s of sympy (once per model,
when its kernel file is written) and ~12 s CPU of compiling for ``walk_serial``, as much again for
``variational_step``; from the disk cache, import + load take ~1.5 s for both.

Entry points
------------
* the ``"kernel"`` backend of :func:`bipedlab.passive.dynamics.hybrid.step_map` (registered on import), the
  default. ``dense=True`` is served by the kernel too: samples every ``DENSE_DT`` from the dense
  output of each phase plus each phase's end, laid out exactly as the scipy backend does (only a
  request of more than ``MAX_DENSE_SAMPLES`` samples goes to the scipy reference instead);
* :func:`step_map_batch` — one step from each of many states;
* :func:`walk_batch` — many steps from each of many states under a linear feedback
  ``u_k = U - gain (x_k - x_ref)`` (basins, stabilizers); rows are spread over a thread pool (the
  compiled code releases the GIL), and a row's result never depends on the thread or chunk it ran in;
* :func:`get_kernel` — the compiled functions of a model (used by :mod:`~bipedlab.passive.dynamics.variational`).

Singular-limit models (generated ``impact_velocity``, ``EXPLICIT_IMPACT``) jump in closed form in
the kernel. Models whose class overrides ``impact`` or ``impact_velocity`` otherwise (or whose
``relabel`` is not affine) keep their own jump: the kernel stops at heel strike and
:func:`~bipedlab.passive.dynamics.hybrid.finish_step` applies it (batches then take one kernel call per step).
"""

from __future__ import annotations

import hashlib
import importlib.util
import inspect
import math
import os
import sys
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np

from bipedlab.errors import ParameterError
from bipedlab.passive.dynamics import hybrid
from bipedlab.passive.models.derivation import cache_dir
from bipedlab.passive.dynamics.hybrid import (DEFAULT_ATOL, DEFAULT_RTOL, DEFAULT_T_MAX, DENSE_DT, Fall,
                                     StepResult, Trajectory, finish_step, register_backend)
from bipedlab.passive.models.base import WalkerModel

KERNEL_VERSION = "1"  # bump when the template changes meaning without changing its text
EPS = float(np.finfo(float).eps)

#: functions handed to a generated kernel file while it is imported (key -> name -> function)
_PENDING: dict[str, dict[str, Any]] = {}
_LOCK = threading.RLock()
_MODULES: dict[str, ModuleType] = {}



# ---------------------------------------------------------------------------------------------
# source generation
# ---------------------------------------------------------------------------------------------

_HEADER = '''"""Generated by bipedlab.passive.dynamics.kernel for model {model!r} (dynamics {gen}); do not edit."""
import math

import numba as nb
import numpy as np

from {registry_module} import _PENDING

_F = _PENDING[{key!r}]
_OPTS = dict(nogil=True, error_model="numpy", boundscheck=False)
_CACHED = dict(_OPTS, cache=True)

_INL = dict(_OPTS, inline="always")
_mass_matrix = nb.njit(**_INL)(_F["mass_matrix"])
_bias = nb.njit(**_INL)(_F["bias"])
_input_matrix = nb.njit(**_INL)(_F["input_matrix"])
_energy = nb.njit(**_OPTS)(_F["energy"])
_impact_matrices = nb.njit(**_INL)(_F["impact_matrices"])
_swing_foot = nb.njit(**_INL)(_F["swing_foot"])
_mass_matrix_dq = nb.njit(**_INL)(_F["mass_matrix_dq"])
_bias_jacobian = nb.njit(**_INL)(_F["bias_jacobian"])
_input_matrix_dq = nb.njit(**_INL)(_F["input_matrix_dq"])
{guard_defs}
{explicit_def}

NQ = {nq}
NX = {nx}
NU = {nu}
NXA = {nxa}  # state of the variational system: x, dx/dx0 (NX x NX), dx/du (NX x NU)
NPH = {nph}
NFALL = {nfall}
EXPLICIT = {explicit}  # the jump in closed form (generated impact_velocity) instead of the KKT solve
DIR = {dirs}
CODE_NO_HEEL_STRIKE = NFALL + 1
CODE_FAILED = NFALL + 2
# rows of the integrator workspace W: RK stages 0..15, dense coefficients, scratch vectors
RF = 16
RYT = 23
RYN = 24
RYD = 25
NW = 26
SAFETY = 0.9
MIN_FACTOR = 0.2
MAX_FACTOR = 10.0
EXPONENT = -1.0 / 8.0
TOL4EPS = {tol4eps!r}
{tables}


@nb.njit(**_OPTS)
def _guard(k, x, slope):
{guard_dispatch}
'''

_BODY = r'''

@nb.njit(inline="always", **_OPTS)
def _ldl_solve(M, b, off):
    """Solve M z = b[off:off + NQ] in place by M = L D L^T (M symmetric positive definite).

    M is overwritten by the factor: L (unit diagonal) below the diagonal, D on it.
    """
    for j in range(NQ):
        d = M[j, j]
        for k in range(j):
            d -= M[j, k] * M[j, k] * M[k, k]
        M[j, j] = d
        inv = 1.0 / d
        for i in range(j + 1, NQ):
            s = M[i, j]
            for k in range(j):
                s -= M[i, k] * M[j, k] * M[k, k]
            M[i, j] = s * inv
    for i in range(NQ):
        s = b[off + i]
        for k in range(i):
            s -= M[i, k] * b[off + k]
        b[off + i] = s
    for i in range(NQ):
        b[off + i] /= M[i, i]
    for i in range(NQ - 1, -1, -1):
        s = b[off + i]
        for k in range(i + 1, NQ):
            s -= M[k, i] * b[off + k]
        b[off + i] = s


@nb.njit(inline="always", **_OPTS)
def _ldl_solve_cols(L, B, ncol):
    """Solve (L D L^T) Z = B in place for the first ncol columns of B (factor from _ldl_solve)."""
    for c in range(ncol):
        for i in range(NQ):
            s = B[i, c]
            for k in range(i):
                s -= L[i, k] * B[k, c]
            B[i, c] = s
        for i in range(NQ):
            B[i, c] /= L[i, i]
        for i in range(NQ - 1, -1, -1):
            s = B[i, c]
            for k in range(i + 1, NQ):
                s -= L[k, i] * B[k, c]
            B[i, c] = s


@nb.njit(**_OPTS)
def _rhs(y, u, p, ws, out):
    """Swing phase: out = (q', M^-1 (B u - N - G))."""
    M, hb, Bm = ws[0], ws[1], ws[2]
    _mass_bias(y, y[NQ:], p, M, hb)
    if NU > 0:
        _input_matrix(y, p, Bm)
    for i in range(NQ):
        s = -hb[i]
        for j in range(NU):
            s += Bm[i, j] * u[j]
        out[i] = y[NQ + i]
        out[NQ + i] = s
    _ldl_solve(M, out, NQ)


@nb.njit(**_OPTS)
def _rhs_var(y, u, p, ws, out):
    """The state and its variational equations: Phi' = (df/dx) Phi, Psi' = (df/dx) Psi + df/du.

    df/dx = [[0, I], [Aq, Aqd]] with Aq[:, k] = M^-1 (dB/dq_k u - dh/dq_k - dM/dq_k q''),
    Aqd = -M^-1 dh/dq', df/du = [0; M^-1 B]; J holds [Aq | Aqd | M^-1 B] (NQ x (NX + NU)).
    """
    M, hb, Bm, J, dM, hq, hqd, dB = ws
    _mass_bias(y, y[NQ:], p, M, hb)
    _mass_matrix_dq(y, p, dM)
    _bias_jacobian(y, y[NQ:], p, hq, hqd)
    if NU > 0:
        _input_matrix(y, p, Bm)
        _input_matrix_dq(y, p, dB)
    for i in range(NQ):
        s = -hb[i]
        for j in range(NU):
            s += Bm[i, j] * u[j]
        out[i] = y[NQ + i]
        out[NQ + i] = s
    _ldl_solve(M, out, NQ)  # M now holds its L D L^T factor
    for i in range(NQ):
        for k in range(NQ):
            s = -hq[i, k]
            for j in range(NQ):
                s -= dM[k, i, j] * out[NQ + j]
            for j in range(NU):
                s += dB[k, i, j] * u[j]
            J[i, k] = s
            J[i, NQ + k] = -hqd[i, k]
        for j in range(NU):
            J[i, NX + j] = Bm[i, j]
    _ldl_solve_cols(M, J, NX + NU)
    # Phi (row-major at NX), Psi (row-major at NX + NX * NX)
    for r in range(NQ):
        for c in range(NX):
            out[NX + r * NX + c] = y[NX + (NQ + r) * NX + c]
        for c in range(NU):
            out[NX + NX * NX + r * NU + c] = y[NX + NX * NX + (NQ + r) * NU + c]
    for r in range(NQ):
        for c in range(NX):
            s = 0.0
            for k in range(NX):
                s += J[r, k] * y[NX + k * NX + c]
            out[NX + (NQ + r) * NX + c] = s
        for c in range(NU):
            s = J[r, NX + c]
            for k in range(NX):
                s += J[r, k] * y[NX + NX * NX + k * NU + c]
            out[NX + NX * NX + (NQ + r) * NU + c] = s


@nb.njit(**_OPTS)
def _dense_eval(tq, t_old, h, y_old, W, ncomp, out):
    """DOP853's 7th-order dense output of the last step at time tq, first ncomp components."""
    x = (tq - t_old) / h
    x1 = 1.0 - x
    for i in range(ncomp):
        v = W[RF + 6, i]
        v *= x
        v += W[RF + 5, i]
        v *= x1
        v += W[RF + 4, i]
        v *= x
        v += W[RF + 3, i]
        v *= x1
        v += W[RF + 2, i]
        v *= x
        v += W[RF + 1, i]
        v *= x1
        v += W[RF + 0, i]
        v *= x
        out[i] = v + y_old[i]


@nb.njit(**_OPTS)
def _brent(k, slope, t_a, t_b, t_old, h, y_old, W):
    """Root of guard k along the dense output in [t_a, t_b]: scipy's brentq (xtol = rtol = 4 eps)."""
    yd = W[RYD]
    xpre = t_a
    xcur = t_b
    _dense_eval(xpre, t_old, h, y_old, W, NX, yd)
    fpre = _guard(k, yd, slope)
    _dense_eval(xcur, t_old, h, y_old, W, NX, yd)
    fcur = _guard(k, yd, slope)
    if fpre == 0.0:
        return xpre
    if fcur == 0.0:
        return xcur
    xblk = 0.0
    fblk = 0.0
    spre = 0.0
    scur = 0.0
    for _ in range(100):
        if fpre != 0.0 and fcur != 0.0 and ((fpre < 0.0) != (fcur < 0.0)):
            xblk = xpre
            fblk = fpre
            spre = xcur - xpre
            scur = spre
        if abs(fblk) < abs(fcur):
            xpre = xcur
            xcur = xblk
            xblk = xpre
            fpre = fcur
            fcur = fblk
            fblk = fpre
        delta = (TOL4EPS + TOL4EPS * abs(xcur)) / 2.0
        sbis = (xblk - xcur) / 2.0
        if fcur == 0.0 or abs(sbis) < delta:
            return xcur
        if abs(spre) > delta and abs(fcur) < abs(fpre):
            if xpre == xblk:
                stry = -fcur * (xcur - xpre) / (fcur - fpre)
            else:
                dpre = (fpre - fcur) / (xpre - xcur)
                dblk = (fblk - fcur) / (xblk - xcur)
                stry = -fcur * (fblk * dblk - fpre * dpre) / (dblk * dpre * (fblk - fpre))
            if 2.0 * abs(stry) < min(abs(spre), 3.0 * abs(sbis) - delta):
                spre = scur
                scur = stry
            else:
                spre = sbis
                scur = sbis
        else:
            spre = sbis
            scur = sbis
        xpre = xcur
        fpre = fcur
        if abs(scur) > delta:
            xcur += scur
        else:
            xcur += delta if sbis > 0.0 else -delta
        _dense_eval(xcur, t_old, h, y_old, W, NX, yd)
        fcur = _guard(k, yd, slope)
    return xcur
'''

# The integrator, instantiated for the plain state ({S} = "", NS = NX) and the variational one
# ({S} = "_var", NS = NXA); the RK stage sums are generated from the tableau.
_INTEGRATOR = r'''

@nb.njit(inline="always", **_OPTS)
def _stage{S}(s, y, h, W):
    """W[RYT] = y + h sum_j A[s, j] K_j (the tableau's non-zero entries only)."""
    a0 = ST_PTR[s]
    a1 = ST_PTR[s + 1]
    for i in range({NS}):
        acc = 0.0
        for t in range(a0, a1):
            acc += ST_VAL[t] * W[ST_IDX[t], i]
        W[RYT, i] = y[i] + h * acc


@nb.njit(**_OPTS)
def _rk_step{S}(y, h, u, p, W, ws):
    """One DOP853 step of size h from y (W[0] = f(y)): stages in W[0..12], y_new in W[RYN]."""
    for s in range(1, 12):
        _stage{S}(s, y, h, W)
        {RHS}(W[RYT], u, p, ws, W[s])
    for i in range({NS}):
        acc = 0.0
        for t in range(NB):
            acc += B_VAL[t] * W[B_IDX[t], i]
        W[RYN, i] = y[i] + h * acc
    {RHS}(W[RYN], u, p, ws, W[12])


@nb.njit(inline="always", **_OPTS)
def _err_norm{S}(y, h, rtol, atol, W):
    e5 = 0.0
    e3 = 0.0
    for i in range({NS}):
        sc = atol + max(abs(y[i]), abs(W[RYN, i])) * rtol
        a5 = 0.0
        a3 = 0.0
        for t in range(NE5):
            a5 += E5_VAL[t] * W[E5_IDX[t], i]
        for t in range(NE3):
            a3 += E3_VAL[t] * W[E3_IDX[t], i]
        a5 /= sc
        a3 /= sc
        e5 += a5 * a5
        e3 += a3 * a3
    if e5 == 0.0 and e3 == 0.0:
        return 0.0
    return abs(h) * e5 / math.sqrt((e5 + 0.01 * e3) * {NS})


@nb.njit(**_OPTS)
def _dense_coeffs{S}(y, h, u, p, W, ws):
    """Extra stages 13..15 and the interpolant's coefficients F (rows RF..RF + 6) of the last step."""
    for s in range(13, 16):
        _stage{S}(s, y, h, W)
        {RHS}(W[RYT], u, p, ws, W[s])
    for i in range({NS}):
        dy = W[RYN, i] - y[i]
        W[RF + 0, i] = dy
        W[RF + 1, i] = h * W[0, i] - dy
        W[RF + 2, i] = 2.0 * dy - h * (W[12, i] + W[0, i])
        for r in range(4):
            acc = 0.0
            for j in range(16):
                acc += D[r, j] * W[j, i]
            W[RF + 3 + r, i] = h * acc


@nb.njit(**_OPTS)
def _initial_step{S}(y, u, p, rtol, atol, interval, W, ws):
    """scipy's select_initial_step for an error estimator of order 7 (W[0] = f(y))."""
    d0 = 0.0
    d1 = 0.0
    for i in range({NS}):
        sc = atol + abs(y[i]) * rtol
        d0 += (y[i] / sc) ** 2
        d1 += (W[0, i] / sc) ** 2
    d0 = math.sqrt(d0) / math.sqrt({NS})
    d1 = math.sqrt(d1) / math.sqrt({NS})
    if d0 < 1e-5 or d1 < 1e-5:
        h0 = 1e-6
    else:
        h0 = 0.01 * d0 / d1
    h0 = min(h0, interval)
    yt = W[RYT]
    for i in range({NS}):
        yt[i] = y[i] + h0 * W[0, i]
    f1 = W[RYD]
    {RHS}(yt, u, p, ws, f1)
    d2 = 0.0
    for i in range({NS}):
        sc = atol + abs(y[i]) * rtol
        d2 += ((f1[i] - W[0, i]) / sc) ** 2
    d2 = math.sqrt(d2) / math.sqrt({NS}) / h0
    if d1 <= 1e-15 and d2 <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** (1.0 / 8.0)
    return min(100.0 * h0, h1, interval)


@nb.njit(**_OPTS)
def _integrate{S}(y, slope, u, p, t_max, rtol, atol, W, ws, g, dense, dt, buf_t, buf_x, info):
    """Integrate from y (overwritten with the end state) through the phases.

    Returns the code (0: the last phase guard was reached, y is the pre-impact state; 1 + i: fall
    guard i; NFALL + 1: t_max reached; NFALL + 2: step size underflow). info[0] = end time,
    info[1] = number of dense samples written, info[2 + ph] = time phase ph ended.
    """
    t = 0.0
    ns = 0
    nbuf = buf_t.shape[0]
    yn = W[RYN]
    for ph in range(NPH):
        info[2 + ph] = np.nan
    for ph in range(NPH):
        {RHS}(y, u, p, ws, W[0])
        h_abs = _initial_step{S}(y, u, p, rtol, atol, t_max - t, W, ws)
        g[0] = _guard(ph, y, slope)
        for e in range(NFALL):
            g[1 + e] = _guard(NPH + e, y, slope)
        t0 = t
        kd = 0
        while True:
            min_step = 10.0 * abs(np.nextafter(t, np.inf) - t)
            if h_abs < min_step:
                h_abs = min_step
            rejected = False
            while True:
                if h_abs < min_step:
                    info[0] = t
                    info[1] = ns
                    return CODE_FAILED
                t_new = t + h_abs
                if t_new - t_max > 0.0:
                    t_new = t_max
                h = t_new - t
                h_abs = abs(h)
                _rk_step{S}(y, h, u, p, W, ws)
                err = _err_norm{S}(y, h, rtol, atol, W)
                if err < 1.0:
                    if err == 0.0:
                        factor = MAX_FACTOR
                    else:
                        factor = min(MAX_FACTOR, SAFETY * err ** EXPONENT)
                    if rejected:
                        factor = min(1.0, factor)
                    h_abs *= factor
                    break
                h_abs *= max(MIN_FACTOR, SAFETY * err ** EXPONENT)
                rejected = True
            finished = t_new - t_max >= 0.0
            have_dense = False
            hit = -1
            root = np.inf
            for e in range(1 + NFALL):
                k = ph if e == 0 else NPH + e - 1
                gn = _guard(k, yn, slope)
                d = DIR[k]
                up = g[e] <= 0.0 and gn >= 0.0
                down = g[e] >= 0.0 and gn <= 0.0
                if (d > 0 and up) or (d < 0 and down) or (d == 0 and (up or down)):
                    if not have_dense:
                        _dense_coeffs{S}(y, h, u, p, W, ws)
                        have_dense = True
                    r = _brent(k, slope, t, t_new, t, h, y, W)
                    if r < root:
                        root = r
                        hit = e
                g[e] = gn
            t_stop = root if hit >= 0 else t_new
            if dense:
                if not have_dense:
                    _dense_coeffs{S}(y, h, u, p, W, ws)
                    have_dense = True
                last = hit >= 0 or finished
                while ns < nbuf:
                    ts = t0 + kd * dt
                    if ts > t_stop or (last and ts >= t_stop):
                        break
                    buf_t[ns] = ts
                    _dense_eval(ts, t, h, y, W, NX, buf_x[ns])
                    ns += 1
                    kd += 1
            if hit >= 0:
                _dense_eval(root, t, h, y, W, {NS}, W[RYD])
                for i in range({NS}):
                    y[i] = W[RYD, i]
                t = root
                if dense and ns < nbuf:
                    buf_t[ns] = t
                    for i in range(NX):
                        buf_x[ns, i] = y[i]
                    ns += 1
                if hit > 0:
                    info[0] = t
                    info[1] = ns
                    return hit
                info[2 + ph] = t
                break
            for i in range({NS}):
                y[i] = yn[i]
                W[0, i] = W[12, i]
            t = t_new
            if finished:
                if dense and ns < nbuf:
                    buf_t[ns] = t
                    for i in range(NX):
                        buf_x[ns, i] = y[i]
                    ns += 1
                info[0] = t
                info[1] = ns
                return CODE_NO_HEEL_STRIKE
    info[0] = t
    info[1] = ns
    return 0
'''

_TAIL = r'''

@nb.njit(**_OPTS)
def {kkt_name}(x, p, R, c, De, E, A, z, out):
    """Plastic impact (floating-base KKT solve, partial pivoting) then the relabelling out = c + R v."""
    NE = NQ + 2
    NK = NQ + 4
    _impact_matrices(x, p, De, E)
    for i in range(NK):
        for j in range(NK):
            A[i, j] = 0.0
    for i in range(NE):
        for j in range(NE):
            A[i, j] = De[i, j]
        for j in range(2):
            A[i, NE + j] = -E[j, i]
            A[NE + j, i] = E[j, i]
    for i in range(NE):
        s = 0.0
        for j in range(NQ):
            s += De[i, 2 + j] * x[NQ + j]
        z[i] = s
    z[NE] = 0.0
    z[NE + 1] = 0.0
    for col in range(NK):
        piv = col
        best = abs(A[col, col])
        for r in range(col + 1, NK):
            if abs(A[r, col]) > best:
                best = abs(A[r, col])
                piv = r
        if piv != col:
            for j in range(NK):
                tmp = A[col, j]
                A[col, j] = A[piv, j]
                A[piv, j] = tmp
            tmp = z[col]
            z[col] = z[piv]
            z[piv] = tmp
        for r in range(col + 1, NK):
            f = A[r, col] / A[col, col]
            if f != 0.0:
                for j in range(col, NK):
                    A[r, j] -= f * A[col, j]
                z[r] -= f * z[col]
    for r in range(NK - 1, -1, -1):
        s = z[r]
        for j in range(r + 1, NK):
            s -= A[r, j] * z[j]
        z[r] = s / A[r, r]
    for i in range(NX):
        s = c[i]
        for j in range(NQ):
            s += R[i, j] * x[j] + R[i, NQ + j] * z[2 + j]
        out[i] = s


{explicit_impact}
@nb.njit(**_OPTS)
def _alloc(ns):
    """Integrator workspace for a state of size ns: W, the RHS scratch tuple, guard values."""
    ws = (np.empty((NQ, NQ)), np.empty(NQ), np.empty((NQ, max(NU, 1))), np.empty((NQ, NX + NU)),
          np.empty((NQ, NQ, NQ)), np.empty((NQ, NQ)), np.empty((NQ, NQ)),
          np.empty((NQ, NQ, max(NU, 1))))
    return np.empty((NW, ns)), ws, np.empty(1 + NFALL)


@nb.njit(inline="always", **_OPTS)
def _walk_one(x, xm, uff, K, xref, n_steps, slope, p, t_max, rtol, atol, R, c, do_impact, dense,
              dt, buf_t, buf_x, info, res):
    """n_steps steps from x under u = uff - K (x - xref).

    On return x is the last post-impact state (or the state at the fall), xm the last pre-impact
    state (or the fall state), res = [total time, duration, step length and energy loss of the last
    step], info as _integrate's for the last step. Returns (steps completed, code: 0 when all steps
    were walked, else the code of the step that ended the walk).
    """
    W, ws, g = _alloc(NX)
    De = np.empty((NQ + 2, NQ + 2))
    E = np.empty((2, NQ + 2))
    A = np.empty((NQ + 4, NQ + 4))
    z = np.empty(NQ + 4)
    u = np.empty(max(NU, 1))
    foot = np.empty(2)
    total = 0.0
    for k in range(n_steps):
        for i in range(NU):
            s = uff[i]
            for j in range(NX):
                s -= K[i, j] * (x[j] - xref[j])
            u[i] = s
        for i in range(NX):
            xm[i] = x[i]
        code = _integrate(xm, slope, u, p, t_max, rtol, atol, W, ws, g, dense, dt, buf_t, buf_x,
                          info)
        total += info[0]
        res[0] = total
        res[1] = info[0]
        if code != 0:
            for i in range(NX):
                x[i] = xm[i]
            return k, code
        _swing_foot(xm, p, foot)
        res[2] = math.hypot(foot[0], foot[1])
        if not do_impact:
            return k + 1, 0
        _impact(xm, p, R, c, De, E, A, z, x)
        res[3] = _energy(xm, xm[NQ:], p)[0] - _energy(x, x[NQ:], p)[0]
    return n_steps, 0


@nb.njit(**_CACHED)
def walk_serial(X, XM, UFF, K, xref, n_steps, slope, p, t_max, rtol, atol, R, c, do_impact, dense,
                dt, buf_t, buf_x, info, steps, codes, res):
    """For each row i of X (overwritten): _walk_one; XM[i], steps[i], codes[i], res[i] its outputs."""
    for i in range(X.shape[0]):
        s, code = _walk_one(X[i], XM[i], UFF[i], K, xref, n_steps, slope, p, t_max, rtol, atol, R,
                            c, do_impact, dense, dt, buf_t, buf_x, info, res[i])
        steps[i] = s
        codes[i] = code


@nb.njit(**_CACHED)
def variational_step(y, slope, u, p, t_max, rtol, atol, R, c, do_impact, h_imp, info, fm, Dd,
                     x_plus):
    """The step with its variational equations, and the jump's derivative at heel strike.

    y = (x0, I, 0) in; out: y = (x-, Phi = dx-/dx0 at fixed time, Psi = dx-/du), fm = f(x-, u),
    x_plus = the post-impact state, Dd = d(jump)/dx at x- (q columns by a 5-point stencil of step
    h_imp, q' columns exact: the jump is linear in q'). Returns the code of _integrate.
    """
    W, ws, g = _alloc(NXA)
    buf_t = np.empty(1)
    buf_x = np.empty((1, NX))
    code = _integrate_var(y, slope, u, p, t_max, rtol, atol, W, ws, g, h_imp < 0.0, 1.0, buf_t,
                          buf_x, info)
    if code != 0:
        return code
    xm = np.empty(NX)
    for i in range(NX):
        xm[i] = y[i]
    _rhs(xm, u, p, ws, fm)
    if do_impact:
        De = np.empty((NQ + 2, NQ + 2))
        E = np.empty((2, NQ + 2))
        A = np.empty((NQ + 4, NQ + 4))
        z = np.empty(NQ + 4)
        xq = np.empty(NX)
        o = np.empty(NX)
        nst = NX if EXPLICIT else NQ  # the KKT jump is linear in q': exact columns below
        for k in range(nst):
            for i in range(NX):
                Dd[i, k] = 0.0
            for m in range(4):
                step = (-2.0, -1.0, 1.0, 2.0)[m]
                w = (1.0, -8.0, 8.0, -1.0)[m]
                for i in range(NX):
                    xq[i] = xm[i]
                xq[k] = xm[k] + step * h_imp
                _impact(xq, p, R, c, De, E, A, z, o)
                for i in range(NX):
                    Dd[i, k] += w * o[i]
            for i in range(NX):
                Dd[i, k] /= 12.0 * h_imp
        for i in range(NX):
            xq[i] = xm[i] if i < NQ else 0.0
        _impact(xq, p, R, c, De, E, A, z, o)
        for j in range(NQ if not EXPLICIT else 0):
            xq[NQ + j] = 1.0
            _impact(xq, p, R, c, De, E, A, z, buf_x[0])
            for i in range(NX):
                Dd[i, NQ + j] = buf_x[0, i] - o[i]
            xq[NQ + j] = 0.0
        _impact(xm, p, R, c, De, E, A, z, x_plus)
    return 0
'''


_EXPLICIT_IMPACT = '''
@nb.njit(**_OPTS)
def _impact(x, p, R, c, De, E, A, z, out):
    """The jump in closed form (the model's generated impact_velocity), then the relabelling."""
    _impact_velocity(x, x[NQ:], p, z)
    for i in range(NX):
        s = c[i]
        for j in range(NQ):
            s += R[i, j] * x[j] + R[i, NQ + j] * z[j]
        out[i] = s

'''


def _integrator_source(suffix: str, ns: str, rhs: str) -> str:
    src = _INTEGRATOR
    for key, val in {"{S}": suffix, "{NS}": ns, "{RHS}": rhs}.items():
        src = src.replace(key, val)
    return src


def _tables_source() -> str:
    """DOP853's tableau (scipy's copy of Hairer's coefficients) as sparse constant arrays."""
    from scipy.integrate._ivp import dop853_coefficients as dc

    def arr(vals, dtype):
        if dtype == "int64":
            return "np.array([" + ", ".join(str(int(v)) for v in vals) + "], dtype=np.int64)"
        return "np.array([" + ", ".join(repr(float(v)) for v in vals) + "])"

    ptr, idx, val = [0, 0], [], []
    for s in range(1, dc.N_STAGES_EXTENDED):
        for j in range(s):
            if dc.A[s, j] != 0.0:
                idx.append(j)
                val.append(dc.A[s, j])
        ptr.append(len(idx))
    lines = [f"ST_PTR = {arr(ptr, 'int64')}", f"ST_IDX = {arr(idx, 'int64')}",
             f"ST_VAL = {arr(val, 'float')}"]
    for name, vec in (("B", dc.B), ("E5", dc.E5), ("E3", dc.E3)):
        nz = np.nonzero(vec)[0]
        lines += [f"{name}_IDX = {arr(nz, 'int64')}", f"{name}_VAL = {arr(vec[nz], 'float')}",
                  f"N{name} = {len(nz)}"]
    lines.append("D = np.array([" + ", ".join(
        "[" + ", ".join(repr(float(v)) for v in row) + "]" for row in dc.D) + "])")
    return "\n".join(lines)


def _function_fingerprint(fun: Any, depth: int = 0) -> str:
    """What a compiled callee depends on: its code, constants, names, closure values (and globals).

    Deterministic across processes (no object addresses), so the kernel file and its numba cache are
    reused by the next process.
    """
    code = getattr(fun, "__code__", None)
    if code is None:
        return _stable_repr(fun)
    parts = [getattr(fun, "__module__", ""), getattr(fun, "__qualname__", ""), _code_text(code)]
    for cell in getattr(fun, "__closure__", None) or ():
        try:
            v = cell.cell_contents
        except ValueError:  # empty cell
            v = None
        parts.append(_function_fingerprint(v, depth + 1) if callable(v) and depth < 2
                     else _stable_repr(v))
    if depth < 2:
        glb = getattr(fun, "__globals__", {})
        for name in code.co_names:
            v = glb.get(name)
            if callable(v) and hasattr(v, "__code__"):
                parts.append(name + ":" + _function_fingerprint(v, depth + 1))
    return "|".join(parts)


def _code_text(code: Any) -> str:
    consts = [_code_text(c) if hasattr(c, "co_code") else _stable_repr(c) for c in code.co_consts]
    return "|".join([code.co_code.hex(), repr(consts), repr(code.co_names), repr(code.co_varnames)])


def _stable_repr(v: Any) -> str:
    text = repr(v)
    return type(v).__qualname__ if " at 0x" in text else text


# ---------------------------------------------------------------------------------------------
# the compiled kernel of a model
# ---------------------------------------------------------------------------------------------

@dataclass
class Kernel:
    """The compiled step of one model class (parameters are run-time data).

    Attributes
    ----------
    module : module
        The generated kernel module (its ``walk_serial`` and ``variational_step`` are the cached
        numba entry points).
    phase_names, fall_names : tuple of str
    R, c : arrays
        The relabelling ``x+ = c + R (q, q'+)``.
    impact_in_kernel : bool
        Whether the kernel applies the jump (False when the model overrides ``impact``).
    path : Path
        The generated source file.
    """

    module: ModuleType
    phase_names: tuple[str, ...]
    fall_names: tuple[str, ...]
    R: np.ndarray
    c: np.ndarray
    impact_in_kernel: bool
    path: Path
    n_x: int
    n_u: int
    K0: np.ndarray  # a zero gain, (max(n_u, 1), n_x)
    x0: np.ndarray  # a zero state, (n_x,)

    @property
    def reasons(self) -> tuple[str, ...]:
        """Outcome name by code: ``reasons[code]`` (0 is a completed step)."""
        return ("ok",) + self.fall_names + ("no_heel_strike", "integration_failed")

    @property
    def code_no_heel_strike(self) -> int:
        return len(self.fall_names) + 1

    @property
    def code_failed(self) -> int:
        return len(self.fall_names) + 2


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


def _kernel_can_jump(model: WalkerModel) -> bool:
    """Whether the compiled jump is the model's: the default KKT impact (``impact`` and
    ``impact_velocity`` not overridden), or a generated closed-form ``impact_velocity`` that the
    model's own ``impact_velocity`` reproduces (checked on random states)."""
    cls = type(model)
    if cls.impact is not WalkerModel.impact:
        return False
    mc = model.compiled
    if not getattr(mc, "EXPLICIT_IMPACT", False):
        return cls.impact_velocity is WalkerModel.impact_velocity
    n = model.n_q
    rng = np.random.default_rng(11)
    out = np.empty(n)
    for _ in range(3):
        x = rng.uniform(-0.5, 0.5, 2 * n)
        mc.impact_velocity(x[:n], x[n:], model.p, out)
        try:
            ref = np.asarray(model.impact_velocity(x), dtype=float)
        except Exception:  # noqa: BLE001 - a model that cannot evaluate it there: keep its own
            return False
        if ref.shape != (n,) or not np.allclose(out, ref, rtol=1e-12, atol=1e-12):
            return False
    return True


def kernel_dir() -> Path:
    """Where generated kernel files (and numba's cache of them) live."""
    path = cache_dir().parent / "kernels"
    path.mkdir(parents=True, exist_ok=True)
    return path


FUSED_VERSION = "1"

_FALLBACK_MASS_BIAS = '''
@nb.njit(inline="always", **_OPTS)
def _mass_bias(q, qd, p, M, h):
    """M(q) and h = N(q, q') + G(q), from the generated functions."""
    _mass_matrix(q, p, M)
    _bias(q, qd, p, h)
'''


def _sympy_version() -> str:
    import importlib.metadata

    try:
        return importlib.metadata.version("sympy")
    except importlib.metadata.PackageNotFoundError:  # pragma: no cover
        return "?"


def fused_mass_bias_source(model: WalkerModel) -> str:
    """Source of ``_mass_bias(q, qd, p, M, h)``: ``M`` and ``h = N + G`` in one function.

    From the model's sympy derivation (:func:`bipedlab.passive.models.derivation.derive`, the same
    equations the generated module holds): trigonometric functions of sums of coordinates are
    expanded into sines and cosines of single coordinates, which are computed once each (LLVM pairs
    them into ``sincos``), and common subexpressions are shared between ``M`` and ``h``. That halves
    the cost of the right-hand side of the torso walker (7 -> 3 ``sincos``; measured 110 -> 60 ns).
    The result is checked against the generated ``mass_matrix`` and ``bias`` on random states; if it
    does not match, or is not cheaper, the generated functions are used instead.
    """
    try:
        text = _fused_source(model)
    except Exception:  # noqa: BLE001 - an optimisation only: the generated functions always work
        text = None
    return text if text is not None else _FALLBACK_MASS_BIAS


def _fused_source(model: WalkerModel) -> str | None:
    import sympy as sp
    from sympy.printing.pycode import PythonCodePrinter

    from bipedlab.passive.models.derivation import derive

    class Printer(PythonCodePrinter):
        def _print_Symbol(self, expr):  # noqa: N802 - sympy's naming
            return expr.name

    defn = model.definition()
    d = derive(defn)
    n = len(defn.q)
    qs = [sp.Symbol(f"q_{i}") for i in range(n)]
    qds = [sp.Symbol(f"qd_{i}") for i in range(n)]
    ps = [sp.Symbol(f"p_{i}") for i in range(len(defn.params))]
    subs = dict(zip(defn.q, qs)) | dict(zip(d.qd, qds)) | dict(zip(defn.params, ps))
    sn = [sp.Symbol(f"s_{i}") for i in range(n)]
    cs = [sp.Symbol(f"c_{i}") for i in range(n)]
    single = {sp.sin(q): s for q, s in zip(qs, sn)} | {sp.cos(q): c for q, c in zip(qs, cs)}
    h = d.N + d.G
    exprs = [sp.expand(sp.expand_trig(e.subs(subs))).xreplace(single) for e in list(d.M) + list(h)]
    reps, reduced = sp.cse(exprs, symbols=sp.numbered_symbols("t"), optimizations="basic")
    printer = Printer({"fully_qualified_modules": True, "standard": "python3"})
    body = [f"    {sym} = {printer.doprint(e)}" for sym, e in reps]
    outs = [f"M[{i}, {j}]" for i in range(n) for j in range(n)] + [f"h[{i}]" for i in range(n)]
    body += [f"    {t} = {printer.doprint(sp.Float(e) if e.is_number else e)}"
             for t, e in zip(outs, reduced)]
    used = set().union(*[e.free_symbols for _, e in reps], *[e.free_symbols for e in reduced])
    head = [f"    q_{i} = q[{i}]" for i in range(n) if qs[i] in used or sn[i] in used or cs[i] in used]
    head += [f"    qd_{i} = qd[{i}]" for i in range(n) if qds[i] in used]
    head += [f"    p_{i} = p[{i}]" for i in range(len(ps)) if ps[i] in used]
    head += [f"    s_{i} = math.sin(q_{i})" for i in range(n) if sn[i] in used]
    head += [f"    c_{i} = math.cos(q_{i})" for i in range(n) if cs[i] in used]
    code = "\n".join(["def _mass_bias(q, qd, p, M, h):",
                      '    """M(q) and h = N(q, q\') + G(q), fused (see kernel.fused_mass_bias_source)."""']
                     + head + body)
    trig_fused = code.count("math.sin(") + code.count("math.cos(")
    src_gen = "".join(inspect.getsource(f) for f in (model.compiled.mass_matrix, model.compiled.bias))
    trig_gen = src_gen.count("math.sin(") + src_gen.count("math.cos(")
    if trig_fused > trig_gen:
        return None
    # the fused function must reproduce the generated ones
    ns: dict[str, Any] = {"math": math}
    exec(compile(code, "<fused>", "exec"), ns)  # noqa: S102 - our own generated code
    rng = np.random.default_rng(5)
    for _ in range(4):
        q, qd = rng.uniform(-1.0, 1.0, n), rng.uniform(-2.0, 2.0, n)
        M1, h1, M2, h2 = np.empty((n, n)), np.empty(n), np.empty((n, n)), np.empty(n)
        ns["_mass_bias"](q, qd, model.p, M1, h1)
        model.compiled.mass_matrix(q, model.p, M2)
        model.compiled.bias(q, qd, model.p, h2)
        scale = 1.0 + max(np.max(np.abs(M2)), np.max(np.abs(h2)))
        if not (np.max(np.abs(M1 - M2)) < 1e-12 * scale and np.max(np.abs(h1 - h2)) < 1e-12 * scale):
            return None
    return '\n@nb.njit(inline="always", **_OPTS)\n' + code + "\n"


def generate_source(model: WalkerModel, key: str = "KEY",
                    mass_bias: str | None = None) -> tuple[str, dict[str, Any]]:
    """The kernel file's source for ``model`` and the functions it takes from the registry.

    ``mass_bias`` is the source of ``_mass_bias`` (see :func:`fused_mass_bias_source`); without it
    a marker stands in its place (enough for the fingerprint, which must not need sympy).
    """
    mc = model.compiled
    phases = model.phase_guards()
    falls = model.fall_guards()
    guards = tuple(phases) + tuple(falls)
    if not phases:
        raise ParameterError("phase_guards", (), "at least one guard (heel strike)")
    funcs: dict[str, Any] = {name: getattr(mc, name) for name in (
        "mass_matrix", "bias", "input_matrix", "energy", "impact_matrices", "swing_foot",
        "mass_matrix_dq", "bias_jacobian", "input_matrix_dq")}
    guard_defs = []
    dispatch = []
    for k, gd in enumerate(guards):
        funcs[f"guard{k}"] = gd.fun
        guard_defs.append(f'_g{k} = nb.njit(**_INL)(_F["guard{k}"])  # {gd.name}')
        dispatch.append(f"    {'if' if k == 0 else 'elif'} k == {k}:\n        return _g{k}(x, slope)")
    dispatch.append("    return np.nan")
    nq, nu = model.n_q, model.n_u
    nx = 2 * nq
    explicit = bool(getattr(mc, "EXPLICIT_IMPACT", False)) and hasattr(mc, "impact_velocity")
    if explicit:
        funcs["impact_velocity"] = mc.impact_velocity
    header = _HEADER.format(
        model=model.name, gen=mc.__name__, registry_module=__name__, key=key,
        guard_defs="\n".join(guard_defs), nq=nq, nx=nx, nu=nu, nxa=nx + nx * nx + nx * nu,
        nph=len(phases), nfall=len(falls), tol4eps=4 * EPS, tables=_tables_source(),
        dirs="(" + ", ".join(f"{float(g.direction)!r}" for g in guards) + ",)",
        guard_dispatch="\n".join(dispatch), explicit=explicit,
        explicit_def=('_impact_velocity = nb.njit(**_INL)(_F["impact_velocity"])' if explicit else ""))
    tail = _TAIL.replace("{kkt_name}", "_impact_kkt" if explicit else "_impact")
    tail = tail.replace("{explicit_impact}", _EXPLICIT_IMPACT if explicit else "")
    if mass_bias is None:
        mass_bias = (f"# _mass_bias: fused v{FUSED_VERSION} from {mc.__name__} "
                     f"(sympy {_sympy_version()})\n")
    src = (header + "\n" + mass_bias + _BODY + _integrator_source("", "NX", "_rhs")
           + _integrator_source("_var", "NXA", "_rhs_var") + tail)
    return src, funcs


def get_kernel(model: WalkerModel) -> Kernel:
    """The compiled kernel of ``model``: its generated module is written, imported and compiled once
    per process (and loaded from numba's disk cache after the first process)."""
    cached = model.__dict__.get("_bipedlab_kernel")
    if cached is not None:
        return cached
    with _LOCK:
        src, funcs = generate_source(model)
        fp_text = "\n".join([KERNEL_VERSION, src, model.compiled.__name__]
                            + [f"{k}:{_function_fingerprint(v)}" for k, v in sorted(funcs.items())
                               if k.startswith("guard")])
        fp = hashlib.sha256(fp_text.encode()).hexdigest()[:16]
        module = _MODULES.get(fp)
        if module is None:
            module = _MODULES[fp] = _load_module(model, fp, funcs)
    relabel = _relabel_map(model)
    in_kernel = relabel is not None and _kernel_can_jump(model)
    if relabel is None:
        relabel = (np.eye(model.n_x), np.zeros(model.n_x))
    kern = Kernel(module=module, phase_names=tuple(g.name for g in model.phase_guards()),
                  fall_names=tuple(g.name for g in model.fall_guards()),
                  R=np.ascontiguousarray(relabel[0]), c=np.ascontiguousarray(relabel[1]),
                  impact_in_kernel=in_kernel, path=Path(module.__file__), n_x=model.n_x,
                  n_u=model.n_u, K0=np.zeros((max(model.n_u, 1), model.n_x)),
                  x0=np.zeros(model.n_x))
    model.__dict__["_bipedlab_kernel"] = kern
    return kern


def kernel_fingerprint(model: WalkerModel) -> str:
    """The hash naming ``model``'s kernel file (changes whenever the compiled code would)."""
    return Path(get_kernel(model).path).stem.rsplit("_", 1)[-1]


def _load_module(model: WalkerModel, fp: str, funcs: dict[str, Any]) -> ModuleType:
    modname = f"bipedlab_kernel_{model.name}_{fp}"
    path = kernel_dir() / f"{modname}.py"
    # the name hashes everything the file is made of: an existing file is never rewritten (its
    # mtime is part of numba's cache key), a missing one is generated (with sympy, once)
    if not path.exists():
        src, _ = generate_source(model, key=modname, mass_bias=fused_mass_bias_source(model))
        tmp = path.with_suffix(f".tmp{os.getpid()}")
        tmp.write_text(src)
        os.replace(tmp, path)
    _PENDING[modname] = funcs
    module = sys.modules.get(modname)
    if module is None:
        spec = importlib.util.spec_from_file_location(modname, path)
        module = importlib.util.module_from_spec(spec)
        assert spec.loader is not None
        spec.loader.exec_module(module)
        sys.modules[modname] = module
    return module


# ---------------------------------------------------------------------------------------------
# Python entry points
# ---------------------------------------------------------------------------------------------

_DUMMY_T = np.empty(1)
#: dense requests with more samples than this (t_max / DENSE_DT) go to the scipy reference
MAX_DENSE_SAMPLES = 1_000_000
_NO_INPUT = np.zeros(1)


_MIN_RTOL = 100 * EPS
_LOCAL = threading.local()


def _scratch(k: "Kernel"):
    """This thread's scratch arrays for single steps of kernel ``k``'s shape."""
    key = (k.n_x, len(k.phase_names))
    sc = getattr(_LOCAL, "scratch", None)
    if sc is None or sc.key != key:
        sc = _LOCAL.scratch = type("Scratch", (), {})()
        sc.key = key
        sc.info = np.zeros(2 + key[1])
        sc.res = np.zeros((1, 4))
        sc.steps = np.zeros(1, dtype=np.int64)
        sc.codes = np.zeros(1, dtype=np.int64)
        sc.buf_x = np.empty((1, key[0]))
    return sc


def _clean_tol(rtol: float, atol: float) -> tuple[float, float]:
    rtol = max(float(rtol), 100 * EPS)  # as solve_ivp
    atol = float(atol)
    if not atol >= 0:
        raise ParameterError("atol", atol, "atol >= 0")
    return rtol, atol


def _kernel_step(model: WalkerModel, x0: np.ndarray, slope: float, u: np.ndarray, dense: bool,
                 t_max: float, rtol: float, atol: float) -> StepResult | Fall:
    """The ``"kernel"`` backend of :func:`~bipedlab.passive.dynamics.hybrid.step_map`."""
    if dense and t_max / DENSE_DT > MAX_DENSE_SAMPLES:  # the sample buffer is preallocated
        return hybrid._scipy_step(model, x0, slope, u, dense, t_max, rtol, atol)
    k = model.__dict__.get("_bipedlab_kernel") or get_kernel(model)
    nx = k.n_x
    nph = len(k.phase_names)
    rtol = rtol if rtol >= _MIN_RTOL else _MIN_RTOL  # as solve_ivp
    if not atol >= 0:
        raise ParameterError("atol", atol, "atol >= 0")
    X = np.array(x0, dtype=float).reshape(1, nx)
    XM = np.empty((1, nx))
    UFF = (u if k.n_u else _NO_INPUT).reshape(1, -1)
    scratch = _scratch(k)  # per-thread buffers that are not part of the result
    info, res, steps, codes = scratch.info, scratch.res, scratch.steps, scratch.codes
    if dense:
        nbuf = int(math.ceil(t_max / DENSE_DT)) + 2 * nph + 4
        buf_t = np.empty(nbuf)
        buf_x = np.empty((nbuf, nx))
    else:
        buf_t, buf_x = _DUMMY_T, scratch.buf_x
    k.module.walk_serial(X, XM, UFF, k.K0, k.x0, 1, float(slope), model.p, float(t_max),
                         float(rtol), float(atol), k.R, k.c, k.impact_in_kernel, bool(dense),
                         DENSE_DT, buf_t, buf_x, info, steps, codes, res)
    code = int(codes[0])
    t = float(res[0, 1])
    traj = None
    if dense:
        ns = int(info[1])
        events = [(name, float(info[2 + i])) for i, name in enumerate(k.phase_names)
                  if not math.isnan(info[2 + i])]
        if 0 < code <= len(k.fall_names):
            events.append((k.fall_names[code - 1], t))
        traj = Trajectory(buf_t[:ns].copy(), buf_x[:ns].copy(), tuple(events))
    if code == 0:
        if not k.impact_in_kernel:
            return finish_step(model, XM[0], t, traj)
        return StepResult(x=X[0], time=t, x_minus=XM[0], step_length=float(res[0, 2]),
                          energy_loss=float(res[0, 3]), trajectory=traj)
    return Fall(k.reasons[code], t, X[0], traj)


def _as_batch(model: WalkerModel, X: Any, name: str = "X") -> np.ndarray:
    arr = np.array(X, dtype=float, order="C", copy=True)
    if arr.ndim == 1:
        arr = arr[None, :]
    if arr.ndim != 2 or arr.shape[1] != model.n_x or not np.all(np.isfinite(arr)):
        raise ParameterError(name, f"array of shape {np.shape(X)}",
                             f"a finite array of shape (m, {model.n_x})")
    return arr


def _as_inputs(model: WalkerModel, U: Any, m: int, name: str = "U") -> np.ndarray:
    nu = max(model.n_u, 1)
    if U is None:
        return np.zeros((m, nu))
    arr = np.asarray(U, dtype=float)
    if model.n_u == 0:
        if np.any(arr != 0):
            raise ParameterError(name, "non-zero inputs", f"0: model {model.name!r} has no inputs")
        return np.zeros((m, 1))
    if arr.ndim == 0:
        arr = np.full((m, nu), float(arr))
    elif arr.ndim == 1 and arr.shape == (m,) and nu == 1:
        arr = arr[:, None]
    elif arr.ndim == 1 and arr.shape == (nu,):
        arr = np.broadcast_to(arr, (m, nu))
    if arr.shape != (m, nu) or not np.all(np.isfinite(arr)):
        raise ParameterError(name, f"array of shape {np.shape(U)}",
                             f"a scalar, ({nu},), ({m},) or ({m}, {nu}) finite inputs")
    return np.ascontiguousarray(arr, dtype=float)


@dataclass(frozen=True)
class BatchWalk:
    """Outcome of :func:`walk_batch` for each of m initial states.

    ``steps`` (m,) int: steps completed; ``codes`` (m,) int: 0 if all ``n_steps`` were walked, else
    the code of the fall (``reasons[code]`` names it); ``x`` (m, n_x): the last post-impact state,
    or the state at the fall; ``time`` (m,): total time walked, s.
    """

    steps: np.ndarray
    codes: np.ndarray
    x: np.ndarray
    time: np.ndarray
    reasons: tuple[str, ...]


def walk_batch(model: WalkerModel, X0: Any, slope: float, n_steps: int, *, U: Any = None,
               gain: Any = None, x_ref: Any = None, t_max: float = DEFAULT_T_MAX,
               rtol: float = DEFAULT_RTOL, atol: float = DEFAULT_ATOL,
               parallel: bool = True, threads: int | None = None) -> BatchWalk:
    """``n_steps`` steps from each row of ``X0`` under ``u_k = U - gain (x_k - x_ref)``.

    Parameters
    ----------
    X0 : array (m, n_x)
        Initial post-impact states.
    U : scalar, (n_u,), (m,) or (m, n_u), optional
        Feed-forward input per row (default 0).
    gain : array (n_x,) or (n_u, n_x), optional
        Feedback gain (``L`` of the stabilizer); default none.
    x_ref : array (n_x,), optional
        The state the feedback regulates to (the gait's fixed point); required with ``gain``.
    parallel : bool
        Spread the rows over ``threads`` threads (default: the CPU count); results are identical
        either way.
    """
    slope = model.check_slope(slope)
    if int(n_steps) != n_steps or n_steps < 0:
        raise ParameterError("steps", n_steps, "an integer >= 0")
    if not t_max > 0:
        raise ParameterError("t_max", t_max, "t_max > 0 s")
    X = _as_batch(model, X0, "X0")
    m = X.shape[0]
    UFF = _as_inputs(model, U, m)
    K, xr = _feedback(model, gain, x_ref)
    rtol, atol = _clean_tol(rtol, atol)
    k = get_kernel(model)
    steps = np.zeros(m, dtype=np.int64)
    codes = np.zeros(m, dtype=np.int64)
    res = np.zeros((m, 4))
    XM = np.empty_like(X)
    if not k.impact_in_kernel:
        _walk_python(model, X, UFF, K, xr, int(n_steps), slope, t_max, rtol, atol, steps, codes,
                     res)
    else:
        args = (int(n_steps), float(slope), model.p, float(t_max), rtol, atol, k.R, k.c)
        nthreads = _threads(threads) if parallel else 1
        if nthreads <= 1 or m < 2:
            _walk_rows(k, X, XM, UFF, K, xr, args, steps, codes, res, 0, m)
        else:
            # rows in chunks handed to a thread pool: walk_serial releases the GIL, and a row's
            # result does not depend on which thread or chunk it ran in
            chunk = max(1, min(64, m // (4 * nthreads)))
            pool = _pool(nthreads)
            futures = [pool.submit(_walk_rows, k, X, XM, UFF, K, xr, args, steps, codes, res, a,
                                   min(a + chunk, m)) for a in range(0, m, chunk)]
            try:
                for f in futures:
                    f.result()
            except BaseException:  # interrupted: do not leave queued chunks running behind us
                for f in futures:
                    f.cancel()
                raise
    times = res[:, 0].copy()
    return BatchWalk(steps, codes, X, times, k.reasons)


def _walk_rows(k, X, XM, UFF, K, xr, args, steps, codes, res, a, b):
    info = np.zeros(2 + len(k.phase_names))
    n_steps, slope, p, t_max, rtol, atol, R, c = args
    k.module.walk_serial(X[a:b], XM[a:b], UFF[a:b], K, xr, n_steps, slope, p, t_max, rtol, atol, R,
                         c, True, False, DENSE_DT, _DUMMY_T, np.empty((1, X.shape[1])), info,
                         steps[a:b], codes[a:b], res[a:b])


_POOLS: dict[int, Any] = {}


def _threads(threads: int | None) -> int:
    if threads is None:
        return max(1, len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity")
                   else (os.cpu_count() or 1))
    if int(threads) != threads or threads < 1:
        raise ParameterError("threads", threads, "an integer >= 1")
    return int(threads)


def _pool(n: int):
    from concurrent.futures import ThreadPoolExecutor

    with _LOCK:
        pool = _POOLS.get(n)
        if pool is None:
            pool = _POOLS[n] = ThreadPoolExecutor(max_workers=n, thread_name_prefix="bipedlab-kernel")
        return pool


def _feedback(model: WalkerModel, gain: Any, x_ref: Any) -> tuple[np.ndarray, np.ndarray]:
    nu = max(model.n_u, 1)
    if gain is None:
        K = np.zeros((nu, model.n_x))
    else:
        K = np.atleast_2d(np.asarray(gain, dtype=float))
        if model.n_u == 0 or K.shape != (model.n_u, model.n_x) or not np.all(np.isfinite(K)):
            raise ParameterError("gain", gain, f"{model.n_x} finite numbers per input "
                                 f"(model {model.name!r} has {model.n_u} input(s))")
        K = np.ascontiguousarray(K)
    if x_ref is None:
        if gain is not None:
            raise ParameterError("x_ref", None, "the state the feedback regulates to")
        xr = np.zeros(model.n_x)
    else:
        xr = np.ascontiguousarray(model.check_state(x_ref, "x_ref"))
    return K, xr


def _walk_python(model, X, UFF, K, xr, n_steps, slope, t_max, rtol, atol, steps, codes, res):
    """One kernel call per step, for models whose jump is Python (``impact`` overridden)."""
    reasons = fall_reasons(model)
    for i in range(X.shape[0]):
        x = X[i].copy()
        for s in range(n_steps):
            u = UFF[i] - K @ (x - xr)
            r = _kernel_step(model, x, slope, u[: model.n_u], False, t_max, rtol, atol)
            res[i, 0] += r.time
            x = r.x
            if r.fell:
                codes[i] = reasons.index(r.reason)
                break
            steps[i] = s + 1
        X[i] = x


def step_map_batch(model: WalkerModel, X: Any, slope: float, U: Any = None, *,
                   t_max: float = DEFAULT_T_MAX, rtol: float = DEFAULT_RTOL,
                   atol: float = DEFAULT_ATOL,
                   parallel: bool = True) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One step from each row of ``X`` (m, n_x) with inputs ``U``: ``(X_next, times, fell_codes)``.

    ``X_next`` (m, n_x): post-impact states (for a fallen row: the state at the fall); ``times``
    (m,): step or fall times, s; ``fell_codes`` (m,) int: 0 for a step, else the fall's code
    (:func:`fall_reasons` names them).
    """
    w = walk_batch(model, X, slope, 1, U=U, t_max=t_max, rtol=rtol, atol=atol, parallel=parallel)
    return w.x, w.time, w.codes


def fall_reasons(model: WalkerModel) -> tuple[str, ...]:
    """Names of the codes of :func:`step_map_batch`: ``("ok", <fall guards>..., "no_heel_strike",
    "integration_failed")``."""
    return ("ok",) + tuple(g.name for g in model.fall_guards()) + ("no_heel_strike",
                                                                   "integration_failed")


def warm_up(model: WalkerModel, variational: bool = False) -> dict[str, float]:
    """Compile (or load from the disk cache) the kernel entry points; seconds for each."""
    times = {}
    t0 = time.perf_counter()
    get_kernel(model)
    times["generate_and_import"] = time.perf_counter() - t0
    x = np.zeros(model.n_x)
    x[model.n_q] = 1.0
    slope = 0.5 * (model.slope_range[0] + min(model.slope_range[1], 1.0))
    t0 = time.perf_counter()
    _kernel_step(model, x, slope, np.zeros(model.n_u), False, 0.01, 1e-6, 1e-6)
    times["walk_serial"] = time.perf_counter() - t0
    if variational:
        from bipedlab.passive.dynamics.variational import exact_jacobian

        t0 = time.perf_counter()
        try:
            exact_jacobian(model, x, slope, t_max=0.01)
        except Exception:  # noqa: BLE001 - a fall is fine, the compile is what counts
            pass
        times["integrate_variational"] = time.perf_counter() - t0
    return times


register_backend("kernel", _kernel_step)

__all__ = ["Kernel", "BatchWalk", "get_kernel", "step_map_batch", "walk_batch", "fall_reasons",
           "warm_up", "kernel_dir", "kernel_fingerprint", "generate_source"]
