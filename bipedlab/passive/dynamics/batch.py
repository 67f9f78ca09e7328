"""Many walks at once: :func:`walk_batch` (basins, stabilizers, bifurcation transients, sweeps).

On the heyoka backend the rows go in fixed chunks of a few ``BATCH_LANES`` to the SIMD batch
integrator (``taylor_adaptive_batch``, see :mod:`._heyoka_lanes`), one chunk after the other or over
threads; each chunk is walked the same way whichever thread takes it, so the result is bit-identical
for any thread count. Threads add little (the Python between heyoka's calls holds the GIL): many
cores are used by processes (:mod:`bipedlab.passive.analysis.distributed`). On scipy each row is a
loop of :func:`~bipedlab.passive.dynamics.hybrid.step_map` calls.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass
from typing import Any

import numpy as np

from bipedlab.errors import ParameterError
from bipedlab.passive.dynamics._backends import get_backend
from bipedlab.passive.dynamics._results import DEFAULT_T_MAX, fall_reasons
from bipedlab.passive.models.base import WalkerModel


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


def walk_batch(
    model: WalkerModel,
    X0: Any,
    slope: float,
    n_steps: int,
    *,
    U: Any = None,
    gain: Any = None,
    x_ref: Any = None,
    t_max: float = DEFAULT_T_MAX,
    rtol: float | None = None,
    atol: float | None = None,
    threads: int | None = None,
    backend: str | None = None,
) -> BatchWalk:
    """``n_steps`` steps from each row of ``X0`` under ``u_k = U - gain (x_k - x_ref)``.

    Parameters
    ----------
    model : WalkerModel
    X0 : array (m, n_x)
        Initial post-impact states (rad, rad/s).
    slope : float
        Ground slope, rad.
    n_steps : int
        Steps to walk from each row.
    U : scalar, (n_u,), (m,) or (m, n_u), optional
        Feed-forward input per row (default 0; N m for the torso walker).
    gain : array (n_x,) or (n_u, n_x), optional
        Feedback gain (``L`` of the stabilizer); default none.
    x_ref : array (n_x,), optional
        The state the feedback regulates to (the gait's fixed point); required with ``gain``.
    t_max : float
        No heel strike within ``t_max`` (s) in a step is a fall ("no_heel_strike").
    rtol, atol : float, optional
        Tolerances (default: the backend's).
    threads : int, optional
        Threads (default 1: the lockstep loop returns to Python between heyoka calls holding the
        GIL, and a second thread measured half the throughput of one on 2 cores — 3.4e4 vs 6.7e4
        steps/s; processes scale, see :mod:`bipedlab.passive.analysis.distributed`);
        Results are bit-identical for any number.
    backend : {"heyoka", "scipy", None}

    Returns
    -------
    BatchWalk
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
    nthreads = _threads(threads)
    b = get_backend(backend)
    rtol, atol = b.tolerances(rtol, atol)
    reasons = fall_reasons(model)
    steps = np.zeros(m, dtype=np.int64)
    codes = np.zeros(m, dtype=np.int64)
    times = np.zeros(m)
    if b.name == "heyoka":
        from bipedlab.passive.dynamics._heyoka_lanes import BATCH_LANES, walk_lanes

        c = b.compiled(model, rtol, atol)
        # fixed chunks (whatever the thread count) of a few batches each: a lane whose row is done
        # takes the chunk's next row, so the lanes stay busy when rows fall early (basins)
        size = CHUNK_BATCHES * BATCH_LANES
        chunks = [(a, min(a + size, m)) for a in range(0, m, size)]

        def run(ab):
            a, e = ab
            s, k, x, t = walk_lanes(
                c, model, X[a:e], float(slope), int(n_steps), UFF[a:e], K, xr, float(t_max)
            )
            steps[a:e], codes[a:e], X[a:e], times[a:e] = s, k, x, t

        if nthreads <= 1 or len(chunks) < 2:
            for ab in chunks:
                run(ab)
        else:
            futures = [_pool(nthreads).submit(run, ab) for ab in chunks]
            try:
                for f in futures:
                    f.result()
            except BaseException:  # interrupted: do not leave queued chunks running behind us
                for f in futures:
                    f.cancel()
                raise
    else:
        for i in range(m):
            x = X[i].copy()
            for s in range(int(n_steps)):
                u = UFF[i] - K @ (x - xr)
                r = b.step(model, x, slope, u[: model.n_u], False, t_max, rtol, atol)
                times[i] += r.time
                x = r.x
                if r.fell:
                    codes[i] = reasons.index(r.reason)
                    break
                steps[i] = s + 1
            X[i] = x
    return BatchWalk(steps, codes, X, times, reasons)


def _as_batch(model: WalkerModel, X: Any, name: str = "X") -> np.ndarray:
    arr = np.array(X, dtype=float, order="C", copy=True)
    if arr.ndim == 1:
        arr = arr[None, :]
    if arr.ndim != 2 or arr.shape[1] != model.n_x or not np.all(np.isfinite(arr)):
        raise ParameterError(
            name, f"array of shape {np.shape(X)}", f"a finite array of shape (m, {model.n_x})"
        )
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
        raise ParameterError(
            name,
            f"array of shape {np.shape(U)}",
            f"a scalar, ({nu},), ({m},) or ({m}, {nu}) finite inputs",
        )
    return np.ascontiguousarray(arr, dtype=float)


def _feedback(model: WalkerModel, gain: Any, x_ref: Any) -> tuple[np.ndarray, np.ndarray]:
    nu = max(model.n_u, 1)
    if gain is None:
        K = np.zeros((nu, model.n_x))
    else:
        K = np.atleast_2d(np.asarray(gain, dtype=float))
        if model.n_u == 0 or K.shape != (model.n_u, model.n_x) or not np.all(np.isfinite(K)):
            raise ParameterError(
                "gain",
                gain,
                f"{model.n_x} finite numbers per input "
                f"(model {model.name!r} has {model.n_u} input(s))",
            )
        K = np.ascontiguousarray(K)
    if x_ref is None:
        if gain is not None:
            raise ParameterError("x_ref", None, "the state the feedback regulates to")
        xr = np.zeros(model.n_x)
    else:
        xr = np.ascontiguousarray(model.check_state(x_ref, "x_ref"))
    return K, xr


def _threads(threads: int | None) -> int:
    if threads is None:
        return 1  # see walk_batch's ``threads``: more threads contend for the GIL
    if int(threads) != threads or threads < 1:
        raise ParameterError("threads", threads, "an integer >= 1")
    return int(threads)


#: batches of rows per thread task
CHUNK_BATCHES = 4
_POOLS: dict[int, Any] = {}
_LOCK = threading.Lock()


def _pool(n: int):
    from concurrent.futures import ThreadPoolExecutor

    with _LOCK:
        pool = _POOLS.get(n)
        if pool is None:
            pool = _POOLS[n] = ThreadPoolExecutor(max_workers=n, thread_name_prefix="bipedlab-walk")
        return pool


__all__ = ["BatchWalk", "walk_batch", "fall_reasons"]
