"""The period-doubling route to chaos: flips, period-2^n gaits, and the bifurcation diagram.

For any :class:`~bipedlab.passive.models.base.WalkerModel`:

* :func:`periodic_orbit` — a period-``k`` gait, a fixed point of ``S^k`` that is not one of ``S^d``
  for a divisor ``d`` of ``k``, by Newton on the Poincare section (``n_x - 1`` unknowns, central
  finite differences, backtracking), with its Floquet multipliers (eigenvalues of
  ``d S^k / dx = A_{k-1} ... A_0``, the product of the one-step Jacobians along the orbit).
* :func:`follow_branch` — natural-parameter continuation of a period-``k`` gait over slopes (secant
  predictor on the whole orbit, so the order of its steps is kept; substeps halved on failure).
* :func:`locate_flip` — a flip (period doubling: a real multiplier through -1) bracketed between two
  orbits of a branch, located by bracketing root finding (Illinois secant steps safeguarded by
  bisection) on the test function ``det(I + d S^k / dx)`` until the bracket is narrower than ``tol``
  (default 1e-7 rad); complex pairs contribute ``|1 + lambda|^2 > 0``, so only a real multiplier
  crossing -1 changes its sign.
* :func:`period_doubled_orbit` — the period-``2k`` gait born at a flip, from the critical eigenvector.
* :func:`period_doubling_cascade` — all of the above in a row: the period-1 branch from
  :func:`~bipedlab.passive.analysis.gaits.find_gait`, its first flip, the period-2 branch, its flip, the period-4
  branch... up to ``max_period``.
* :func:`attractor_diagram` — the classic diagram from long walks: at each slope (ascending, each walk
  starting where the previous one ended), ``n_transient`` steps are discarded and the next ``n_keep``
  recorded (step period, step length and stance angle). It uses the compiled kernel's
  :func:`~bipedlab.passive.dynamics.walk_batch` for the transients when the kernel is available, reports
  progress through a callback, and can checkpoint to an ``.npz`` file (written atomically) so an
  interrupted run resumes where it stopped.
* :func:`plot_bifurcation` — the attractor points with the continued branches drawn over them.
"""

from __future__ import annotations

import hashlib
import math
import os
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np

from bipedlab.errors import GaitNotFoundError, ParameterError
from bipedlab.passive.analysis.gaits import find_gait, newton_fixed_point, state_jacobian
from bipedlab.passive.dynamics.hybrid import step_map
from bipedlab.passive.models.base import WalkerModel

#: residual ``|S^k(x) - x|`` accepted for a period-k gait (``S^k`` amplifies integration error)
ORBIT_TOL = {1: 1e-10}
DEFAULT_ORBIT_TOL = 1e-9
#: a period-k orbit whose ``|S^d(x) - x|`` (d a proper divisor of k) is below this has collapsed
MIN_SEPARATION = 1e-6
#: default width of the final bracket of a located flip, rad
FLIP_TOL = 1e-7
QUANTITIES = ("period", "step_length", "stance")
QUANTITY_LABELS = {"period": "step period", "step_length": "step length",
                   "stance": "stance angle after impact (coordinate 0)"}


class _Fell(Exception):
    pass


# ------------------------------------------------------------------------------------------------
# results
# ------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class PeriodicOrbit:
    """A period-``k`` gait ``x_0 -> x_1 -> ... -> x_{k-1} -> x_0`` on ``slope`` (rad).

    Attributes
    ----------
    states : ndarray (k, n_x)
        The post-impact states, in walking order.
    times, step_lengths : ndarray (k,)
        Duration (model time unit) and length (model length unit) of each step, from ``states[i]``.
    multipliers : ndarray (n_x,), complex
        Eigenvalues of ``d S^k / dx`` at ``states[0]``, by decreasing modulus (one is the section's 0).
    residual : float
        ``|S^k(x_0) - x_0|``.
    """

    slope: float
    period: int
    states: np.ndarray
    times: np.ndarray
    step_lengths: np.ndarray
    multipliers: np.ndarray
    residual: float
    monodromy: np.ndarray = field(repr=False, default=None)

    @property
    def max_abs_multiplier(self) -> float:
        return float(np.max(np.abs(self.multipliers)))

    @property
    def stable(self) -> bool:
        return self.max_abs_multiplier < 1.0

    @property
    def flip_test(self) -> float:
        """``det(I + d S^k / dx)``: changes sign where a real multiplier crosses -1."""
        return float(np.real(np.prod(1.0 + self.multipliers)))

    def values(self, quantity: str) -> np.ndarray:
        """The ``k`` values of ``quantity`` (see :data:`QUANTITIES`) along the orbit."""
        if quantity == "period":
            return self.times
        if quantity == "step_length":
            return self.step_lengths
        if quantity == "stance":
            return self.states[:, 0]
        raise ParameterError("quantity", quantity, f"one of {', '.join(QUANTITIES)}")

    def to_dict(self) -> dict[str, Any]:
        return {"slope": self.slope, "period": self.period, "states": self.states.tolist(),
                "times": self.times.tolist(), "step_lengths": self.step_lengths.tolist(),
                "multipliers": [[float(e.real), float(e.imag)] for e in self.multipliers],
                "max_abs_multiplier": self.max_abs_multiplier, "stable": self.stable,
                "residual": self.residual}


@dataclass(frozen=True)
class Flip:
    """A located flip of the period-``period`` branch: a period-``2 period`` branch is born there.

    ``slope`` is the middle of the final bracket ``(low, high)`` (``high - low <= tol``);
    ``orbit`` the period-``period`` gait there; ``eigenvector`` the critical one (multiplier -1).
    """

    period: int
    slope: float
    low: float
    high: float
    orbit: PeriodicOrbit
    eigenvector: np.ndarray
    evaluations: int
    #: whether the period-k gait is flip-unstable above the flip slope (below it otherwise)
    unstable_above: bool = True

    @property
    def critical(self) -> complex:
        m = self.orbit.multipliers
        return complex(m[np.argmin(np.abs(m + 1.0))])

    def to_dict(self) -> dict[str, Any]:
        c = self.critical
        return {"period": self.period, "slope": self.slope, "bracket": [self.low, self.high],
                "slope_deg": math.degrees(self.slope), "critical": [c.real, c.imag],
                "state": self.orbit.states[0].tolist(), "evaluations": self.evaluations}


@dataclass(frozen=True)
class Branch:
    """A period-``period`` gait continued over slope: ``orbits`` by increasing slope.

    ``end``: why it stopped (``"range_end"``, ``"lost"``: Newton failed even with small substeps,
    ``"collapsed"``: it merged into a lower period, ``"unstable"``: its largest multiplier passed
    ``max_multiplier``, beyond which finite differences of ``S^k`` mean little).
    """

    period: int
    orbits: tuple[PeriodicOrbit, ...]
    end: str = "range_end"
    detail: str = ""

    @property
    def slopes(self) -> np.ndarray:
        return np.array([o.slope for o in self.orbits])

    @property
    def stable(self) -> np.ndarray:
        return np.array([o.stable for o in self.orbits], dtype=bool)

    @property
    def flip_tests(self) -> np.ndarray:
        return np.array([o.flip_test for o in self.orbits])

    def values(self, quantity: str) -> np.ndarray:
        """``(n_orbits, period)`` values of ``quantity``."""
        return np.array([o.values(quantity) for o in self.orbits]).reshape(len(self.orbits), self.period)

    def to_dict(self) -> dict[str, Any]:
        s, st = self.slopes, self.stable
        return {"period": self.period, "n_points": len(self.orbits),
                "slope_range": [float(s[0]), float(s[-1])] if len(s) else None,
                "stable_slopes": [float(s[st][0]), float(s[st][-1])] if st.any() else None,
                "end": self.end, "detail": self.detail}


@dataclass(frozen=True)
class Cascade:
    """The period-doubling cascade of a model: the branches of period 1, 2, 4... and their flips."""

    model: str
    branches: tuple[Branch, ...]
    flips: tuple[Flip, ...]

    def to_dict(self) -> dict[str, Any]:
        return {"model": self.model, "branches": [b.to_dict() for b in self.branches],
                "flips": [f.to_dict() for f in self.flips]}


# ------------------------------------------------------------------------------------------------
# periodic orbits
# ------------------------------------------------------------------------------------------------
def _steps(model: WalkerModel, x: np.ndarray, slope: float, k: int, backend: str | None) -> list:
    out = []
    for _ in range(k):
        r = step_map(model, x, slope, backend=backend)
        if r.fell:
            raise _Fell(f"the walker fell ({r.reason} at t = {r.time:.3f})")
        out.append(r)
        x = r.x
    return out


def _tol(k: int) -> float:
    return ORBIT_TOL.get(k, DEFAULT_ORBIT_TOL)


def newton_periodic(model: WalkerModel, guess: np.ndarray, slope: float, period: int = 1, *,
                    tol: float | None = None, max_iter: int = 25,
                    backend: str | None = None) -> np.ndarray:
    """A state ``x`` on the section with ``S^period(x) = x`` near ``guess`` (Newton on the section,
    :func:`bipedlab.passive.analysis.gaits.newton_fixed_point`).

    Raises :class:`~bipedlab.errors.GaitNotFoundError` (with the residual history) when it fails.
    """
    k = _check_period(period)
    return newton_fixed_point(model, guess, slope, tol=_tol(k) if tol is None else tol,
                              max_iter=max_iter, backend=backend, period=k)


def analyze_orbit(model: WalkerModel, x: np.ndarray, slope: float, period: int = 1, *,
                  backend: str | None = None, check_minimal: bool = True) -> PeriodicOrbit:
    """The :class:`PeriodicOrbit` through the fixed point ``x`` of ``S^period``."""
    k = _check_period(period)
    try:
        rs = _steps(model, np.asarray(x, dtype=float), slope, k, backend)
    except _Fell as exc:
        raise GaitNotFoundError(f"period-{k} orbit: {exc}") from None
    states = np.array([np.asarray(x, dtype=float)] + [r.x for r in rs[:-1]])
    if check_minimal:
        for d in range(1, k):
            if k % d == 0 and np.linalg.norm(states[d % k] - states[0]) < MIN_SEPARATION:
                raise GaitNotFoundError(f"the period-{k} search converged to a period-{d} gait")
    mono = np.eye(model.n_x)
    for s in states:
        A = state_jacobian(model, s, slope, backend=backend)
        mono = A @ mono
    mult = np.linalg.eigvals(mono)
    mult = mult[np.argsort(-np.abs(mult), kind="stable")]
    return PeriodicOrbit(slope=float(slope), period=k, states=states,
                         times=np.array([r.time for r in rs]),
                         step_lengths=np.array([r.step_length for r in rs]), multipliers=mult,
                         residual=float(np.linalg.norm(rs[-1].x - states[0])), monodromy=mono)


def periodic_orbit(model: WalkerModel, guess: np.ndarray, slope: float, period: int = 1, *,
                   tol: float | None = None, max_iter: int = 25,
                   backend: str | None = None) -> PeriodicOrbit:
    """A period-``period`` gait near ``guess`` on ``slope`` (rad): Newton on ``S^period``, then
    :func:`analyze_orbit`. Raises :class:`~bipedlab.errors.GaitNotFoundError` if Newton fails or lands
    on a gait of a lower period."""
    slope = model.check_slope(slope)
    x = newton_periodic(model, guess, slope, period, tol=tol, max_iter=max_iter, backend=backend)
    return analyze_orbit(model, x, slope, period, backend=backend)


def _check_period(period: int) -> int:
    if int(period) != period or period < 1:
        raise ParameterError("period", period, "an integer >= 1")
    return int(period)


# ------------------------------------------------------------------------------------------------
# continuation over slope
# ------------------------------------------------------------------------------------------------
def _orbit_at(model, slope, k, guess, backend, max_iter=12) -> PeriodicOrbit:
    return periodic_orbit(model, guess, slope, k, max_iter=max_iter, backend=backend)


def follow_branch(model: WalkerModel, start: PeriodicOrbit, slopes: Sequence[float], *,
                  backend: str | None = None, min_substep: float = 1e-6,
                  max_multiplier: float = 100.0,
                  progress: Callable[[PeriodicOrbit], None] | None = None) -> Branch:
    """Continue the gait ``start`` to each of ``slopes`` beyond ``start.slope`` (in that direction).

    Natural-parameter continuation with a secant predictor on the whole orbit; a failed target is
    approached in halved substeps down to ``min_substep`` rad, after which the branch ends. The
    branch also ends once its largest multiplier exceeds ``max_multiplier``.
    """
    k = start.period
    orbits = [start]
    sgn = 1.0
    targets = [float(s) for s in slopes]
    if targets and targets[-1] < start.slope:
        sgn = -1.0
    targets = [s for s in targets if sgn * (s - start.slope) > 1e-12]
    end, detail = "range_end", ""
    for target in targets:
        while True:
            cur = orbits[-1]
            step = target - cur.slope
            if abs(step) < 1e-14:
                break
            done = False
            h = step
            while abs(h) >= min_substep or h == step:
                s_new = cur.slope + h
                guess = cur.states[0]
                if len(orbits) > 1:
                    prev = orbits[-2]
                    guess = cur.states[0] + (cur.states[0] - prev.states[0]) * h / (cur.slope - prev.slope)
                try:
                    orb = _orbit_at(model, s_new, k, guess, backend)
                except GaitNotFoundError as exc:
                    detail = str(exc)
                    h /= 2.0
                    continue
                jump = np.linalg.norm(orb.states[0] - guess)
                if jump > 0.02 + 3.0 * np.linalg.norm(guess - cur.states[0]):
                    detail = f"Newton jumped {jump:.3g} away from the predictor at slope {s_new:.6g}"
                    h /= 2.0
                    continue
                orbits.append(orb)
                if progress is not None:
                    progress(orb)
                done = True
                break
            if done and orbits[-1].max_abs_multiplier > max_multiplier:
                return Branch(k, tuple(orbits), "unstable",
                              f"max |multiplier| {orbits[-1].max_abs_multiplier:.3g} > {max_multiplier:g}")
            if not done:
                low = any(w in detail for w in ("converged to a period",))
                return Branch(k, tuple(orbits), "collapsed" if low else "lost", detail)
            if orbits[-1].slope == target:
                break
    return Branch(k, tuple(orbits), end, "")


def locate_flip(model: WalkerModel, a: PeriodicOrbit, b: PeriodicOrbit, *, tol: float = FLIP_TOL,
                backend: str | None = None, max_evals: int = 60) -> Flip:
    """The flip between the orbits ``a`` and ``b`` of one branch (their flip tests differ in sign).

    Illinois (modified regula falsi) on ``det(I + d S^k / dx)`` with a bisection step whenever the
    bracket has not halved in two iterations, until ``high - low <= tol`` (rad).
    """
    if a.period != b.period:
        raise ParameterError("b", b.period, f"an orbit of period {a.period}")
    k = a.period
    if a.slope > b.slope:
        a, b = b, a
    fa, fb = a.flip_test, b.flip_test
    if fa == 0.0 or fb == 0.0 or (fa > 0) == (fb > 0):
        raise ParameterError("orbits", (a.slope, b.slope), "two orbits whose flip tests differ in sign")
    lo, hi, olo, ohi = a.slope, b.slope, a, b
    side = 0
    evals = 0
    width0 = hi - lo
    since = 0
    while hi - lo > tol and evals < max_evals:
        if since >= 2 and (hi - lo) > 0.5 * width0:
            s = 0.5 * (lo + hi)
            since, width0 = 0, hi - lo
        else:
            s = (lo * fb - hi * fa) / (fb - fa)
            # keep well inside the bracket so both ends move
            margin = 0.05 * tol
            s = min(max(s, lo + margin), hi - margin)
        t = (s - lo) / (hi - lo)
        guess = (1 - t) * olo.states[0] + t * ohi.states[0]
        orb = _orbit_at(model, s, k, guess, backend, max_iter=20)
        evals += 1
        since += 1
        f = orb.flip_test
        if f == 0.0:
            lo = hi = s
            olo = ohi = orb
            break
        if (f > 0) == (fa > 0):
            lo, fa, olo = s, f, orb
            if side == -1:
                fb *= 0.5
            side = -1
        else:
            hi, fb, ohi = s, f, orb
            if side == +1:
                fa *= 0.5
            side = +1
        if hi - lo <= 0.5 * width0:
            since, width0 = 0, hi - lo
    s = 0.5 * (lo + hi)
    t = 0.5 if hi == lo else (s - lo) / (hi - lo)
    orb = _orbit_at(model, s, k, (1 - t) * olo.states[0] + t * ohi.states[0], backend, max_iter=20)
    evals += 1
    w, V = np.linalg.eig(orb.monodromy)
    i = int(np.argmin(np.abs(w + 1.0)))
    v = np.real(V[:, i])
    v = v / np.linalg.norm(v)
    return Flip(period=k, slope=float(s), low=float(lo), high=float(hi), orbit=orb, eigenvector=v,
                evaluations=evals, unstable_above=bool(b.flip_test < 0))


def first_flip(model: WalkerModel, branch: Branch, *, tol: float = FLIP_TOL,
               backend: str | None = None) -> Flip | None:
    """The first flip along ``branch`` (the first sign change of its flip test), located."""
    f = branch.flip_tests
    for i in range(len(f) - 1):
        if f[i] != 0 and f[i + 1] != 0 and (f[i] > 0) != (f[i + 1] > 0):
            return locate_flip(model, branch.orbits[i], branch.orbits[i + 1], tol=tol, backend=backend)
    return None


#: near its flip the period-2k orbit's critical multiplier is close to +1 and the others are about
#: the period-k ones squared: a candidate with a multiplier above this factor times that is another orbit
BORN_MULTIPLIER_MAX = 3.0


def period_doubled_orbit(model: WalkerModel, flip: Flip, *, offsets: Sequence[float] = (1e-4, 3e-4, 1e-3),
                         amplitudes: Sequence[float] = (1e-2, 3e-3, 3e-2, 1e-3),
                         backend: str | None = None) -> PeriodicOrbit:
    """The period-``2k`` gait born at ``flip``, found a little past it.

    Tries slopes ``flip.slope +/- offset`` (past the flip first: a supercritical flip's new orbit is on
    the side where the period-``k`` gait is unstable) and guesses ``x* + a v`` (``v`` the critical
    eigenvector) with Newton on ``S^{2k}``; falls back to a short walk from ``x* + a v``.
    """
    k = flip.period
    o = flip.orbit
    past = 1.0 if flip.unstable_above else -1.0
    # the born orbit's multipliers are about the parent's squared, and its critical one about +1
    bound = BORN_MULTIPLIER_MAX * max(1.0, float(np.max(np.abs(o.multipliers))) ** 2)
    last = ""
    for direction in (past, -past):
        for ds in offsets:
            s = flip.slope + direction * ds
            try:
                s = model.check_slope(s)
                base = newton_periodic(model, o.states[0], s, k, backend=backend)
            except (GaitNotFoundError, ParameterError) as exc:
                last = str(exc)
                continue
            for amp in amplitudes:
                for sign in (1.0, -1.0):
                    guess = base + sign * amp * flip.eigenvector
                    try:
                        orbit = periodic_orbit(model, guess, s, 2 * k, backend=backend)
                    except GaitNotFoundError as exc:
                        last = str(exc)
                        continue
                    # the orbit born at the flip has a multiplier near +1 and stays near x*:
                    # Newton from a large amplitude can land on an unrelated period-2k orbit
                    if (np.max(np.abs(orbit.multipliers)) < bound
                            and np.linalg.norm(orbit.states[0] - base) < 10 * amp):
                        return orbit
                    last = (f"Newton from amplitude {amp:g} found a period-{2 * k} orbit that was not "
                            f"born at the flip (max |multiplier| {np.max(np.abs(orbit.multipliers)):.3g})")
            try:  # a supercritical flip: the new orbit attracts; walk to it, then polish
                x = base + 1e-3 * flip.eigenvector
                for r in _steps(model, x, s, 400 * k, backend):
                    x = r.x
                return periodic_orbit(model, x, s, 2 * k, backend=backend)
            except (GaitNotFoundError, _Fell) as exc:
                last = str(exc)
    raise GaitNotFoundError(f"no period-{2 * k} gait found near the flip at slope {flip.slope:.7f} "
                            f"({last})")


def period_doubling_cascade(model: WalkerModel, slopes: Sequence[float], *, max_period: int = 4,
                            tol: float = FLIP_TOL, backend: str | None = None,
                            start: PeriodicOrbit | None = None,
                            progress: Callable[[str], None] | None = None) -> Cascade:
    """Period-1, 2, ..., ``max_period`` branches over ``slopes`` (ascending, rad) and their flips.

    The period-1 gait at ``slopes[0]`` comes from :func:`~bipedlab.passive.analysis.gaits.find_gait` (its
    ``long`` family) unless ``start`` is given. Each branch is continued over the grid; its first
    flip is located to ``tol`` and the doubled branch started there. The flip of the last branch
    (the onset of period ``2 max_period``) is located too when it lies in the range.
    """
    grid = np.sort(np.asarray(slopes, dtype=float))
    if grid.size < 2:
        raise ParameterError("slopes", list(grid), "at least two slopes")
    say = progress or (lambda msg: None)
    if start is None:
        g = find_gait(model, float(grid[0]), backend=backend)
        start = analyze_orbit(model, g.state, g.slope, 1, backend=backend)
    branches: list[Branch] = []
    flips: list[Flip] = []
    orbit = start
    k = orbit.period
    while True:
        say(f"period-{k} branch from slope {orbit.slope:.6g}")
        br = follow_branch(model, orbit, grid, backend=backend)
        branches.append(br)
        say(f"period-{k} branch: {len(br.orbits)} points to slope {br.slopes[-1]:.6g} ({br.end})")
        flip = first_flip(model, br, tol=tol, backend=backend)
        if flip is None:
            break
        flips.append(flip)
        say(f"flip of the period-{k} branch at slope {flip.slope:.8f}")
        if 2 * k > max_period:
            break
        try:
            orbit = period_doubled_orbit(model, flip, backend=backend)
        except GaitNotFoundError as exc:
            say(str(exc))
            break
        k *= 2
    return Cascade(model.name, tuple(branches), tuple(flips))


# ------------------------------------------------------------------------------------------------
# the attractor diagram from long walks
# ------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class AttractorDiagram:
    """Steady-state steps of long walks over slope.

    ``slopes`` (m,); ``period``, ``step_length``, ``stance`` (m, n_keep): the kept steps' duration,
    length and post-impact coordinate 0 (NaN after a fall); ``fell`` (m,): the walk fell at that
    slope (during the transient or the kept steps); ``states`` (m, n_x): the last state of each walk.
    """

    model: str
    slopes: np.ndarray
    period: np.ndarray
    step_length: np.ndarray
    stance: np.ndarray
    fell: np.ndarray
    states: np.ndarray
    n_transient: int
    n_keep: int

    def values(self, quantity: str) -> np.ndarray:
        if quantity not in QUANTITIES:
            raise ParameterError("quantity", quantity, f"one of {', '.join(QUANTITIES)}")
        return getattr(self, quantity)

    def distinct_values(self, quantity: str = "period", decimals: int = 6) -> np.ndarray:
        """Number of distinct kept values per slope (1: period 1, 2: period 2, many: chaos; 0: fell)."""
        v = self.values(quantity)
        return np.array([len(np.unique(np.round(r[np.isfinite(r)], decimals))) for r in v])

    def to_dict(self) -> dict[str, Any]:
        return {"model": self.model, "n_slopes": int(self.slopes.size),
                "n_transient": self.n_transient, "n_keep": self.n_keep,
                "fallen_slopes": self.slopes[self.fell].tolist(),
                "distinct_periods": self.distinct_values("period").tolist()}


def _kernel_walk():
    from bipedlab.passive.dynamics import walk_batch

    return walk_batch


def _run_key(model: WalkerModel, slopes: np.ndarray, n_transient: int, n_keep: int,
             x0: np.ndarray | None) -> str:
    h = hashlib.sha256()
    h.update(repr(model).encode())
    h.update(np.ascontiguousarray(slopes, dtype=float).tobytes())
    h.update(f"{n_transient},{n_keep}".encode())
    if x0 is not None:
        h.update(np.ascontiguousarray(x0, dtype=float).tobytes())
    return h.hexdigest()[:20]


def _save_npz(path: Path, **arrays) -> None:
    tmp = path.with_name(path.name + f".tmp{os.getpid()}.npz")
    np.savez(tmp, **arrays)
    os.replace(tmp, path)  # atomic: a reader sees the old or the new checkpoint, never half of one


def attractor_diagram(model: WalkerModel, slopes: Sequence[float], *, n_transient: int = 200,
                      n_keep: int = 64, x0: np.ndarray | None = None,
                      checkpoint: str | os.PathLike | None = None,
                      progress: Callable[[int, int], None] | None = None,
                      backend: str | None = None, checkpoint_every: float = 5.0) -> AttractorDiagram:
    """Long walks over ``slopes`` (sorted ascending): discard ``n_transient`` steps, keep ``n_keep``.

    The walk at each slope starts from where the previous one ended (following the attractor); the
    first from ``x0`` (default: the period-1 gait at the first slope). After a fall the next slope
    restarts from the last state that did not fall. With ``checkpoint`` (an ``.npz`` path) finished
    slopes are saved atomically every ``checkpoint_every`` s and at the end; a rerun with the same
    model, slopes and step counts resumes from it.
    """
    grid = np.sort(np.asarray(slopes, dtype=float))
    if grid.size < 1:
        raise ParameterError("slopes", list(grid), "at least one slope")
    for s in grid:
        model.check_slope(s)
    if int(n_transient) != n_transient or n_transient < 0:
        raise ParameterError("transient", n_transient, "an integer >= 0")
    if int(n_keep) != n_keep or n_keep < 1:
        raise ParameterError("keep", n_keep, "an integer >= 1")
    n_transient, n_keep = int(n_transient), int(n_keep)
    m = grid.size
    key = _run_key(model, grid, n_transient, n_keep, x0)
    period = np.full((m, n_keep), np.nan)
    length = np.full((m, n_keep), np.nan)
    stance = np.full((m, n_keep), np.nan)
    fell = np.zeros(m, dtype=bool)
    states = np.full((m, model.n_x), np.nan)
    done = 0
    ck = Path(checkpoint) if checkpoint is not None else None
    if ck is not None and ck.exists():
        try:
            with np.load(ck) as z:
                if str(z["key"]) == key:
                    done = int(z["done"])
                    period[:done] = z["period"][:done]
                    length[:done] = z["length"][:done]
                    stance[:done] = z["stance"][:done]
                    fell[:done], states[:done] = z["fell"][:done], z["states"][:done]
        except (OSError, KeyError, ValueError):
            done = 0  # an unreadable or foreign checkpoint: start over (it will be overwritten)

    def save():
        if ck is not None:
            _save_npz(ck, key=np.array(key), done=np.array(done), period=period, length=length,
                      stance=stance, fell=fell, states=states)

    good = None
    for i in range(done - 1, -1, -1):
        if not fell[i] and np.all(np.isfinite(states[i])):
            good = states[i].copy()
            break
    if good is None:
        if x0 is not None:
            good = model.check_state(x0, "x0")
        else:
            good = find_gait(model, float(grid[0]), backend=backend).state
    walk_batch = _kernel_walk() if backend in (None, "kernel", "heyoka") else None
    last_save = time.monotonic()
    if progress is not None:
        progress(done, m)
    try:
        for i in range(done, m):
            s = float(grid[i])
            x = good.copy()
            ok = True
            if n_transient:
                if walk_batch is not None:
                    w = walk_batch(model, x[None, :], s, n_transient, parallel=False)
                    ok = int(w.codes[0]) == 0
                    x = np.asarray(w.x[0], dtype=float)
                else:
                    for _ in range(n_transient):
                        r = step_map(model, x, s, backend=backend)
                        if r.fell:
                            ok = False
                            break
                        x = r.x
            if ok:
                for j in range(n_keep):
                    r = step_map(model, x, s, backend=backend)
                    if r.fell:
                        ok = False
                        break
                    period[i, j], length[i, j], stance[i, j] = r.time, r.step_length, r.x[0]
                    x = r.x
            fell[i] = not ok
            states[i] = x
            if ok:
                good = x.copy()
            done = i + 1
            if progress is not None:
                progress(done, m)
            if ck is not None and time.monotonic() - last_save > checkpoint_every:
                save()
                last_save = time.monotonic()
    finally:  # an interrupted run keeps what it finished
        save()
    return AttractorDiagram(model=model.name, slopes=grid, period=period, step_length=length,
                            stance=stance, fell=fell, states=states, n_transient=n_transient,
                            n_keep=n_keep)


# ------------------------------------------------------------------------------------------------
# the figure
# ------------------------------------------------------------------------------------------------
_BRANCH_COLORS = {1: "tab:blue", 2: "tab:red", 4: "tab:green", 8: "tab:purple", 16: "tab:orange"}


def plot_bifurcation(diagram: AttractorDiagram | None, cascade: Cascade | None,
                     path: str | os.PathLike, *, quantity: str = "period",
                     title: str | None = None, slope_unit: str = "rad") -> Path:
    """Draw the attractor points (black dots) with the continued branches over them (solid where
    stable, dashed where unstable) and the located flips; saved atomically to ``path`` (PNG, PDF, SVG)."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    if quantity not in QUANTITIES:
        raise ParameterError("quantity", quantity, f"one of {', '.join(QUANTITIES)}")
    scale = 180.0 / math.pi if slope_unit == "deg" else 1.0
    fig, ax = plt.subplots(figsize=(9, 5.5), dpi=130)
    if diagram is not None:
        v = diagram.values(quantity)
        xs = np.repeat(diagram.slopes[:, None], v.shape[1], axis=1)
        ok = np.isfinite(v)
        ms = 1.0 if diagram.slopes.size > 120 else 2.0
        ax.plot(xs[ok] * scale, v[ok], ".", color="k", markersize=ms, alpha=0.7, rasterized=True,
                label=f"last {diagram.n_keep} of {diagram.n_transient + diagram.n_keep} steps")
        if diagram.fell.any():
            y0 = np.nanmin(v) if np.isfinite(v).any() else 0.0
            ax.plot(diagram.slopes[diagram.fell] * scale, np.full(diagram.fell.sum(), y0), "x",
                    color="0.6", markersize=3, label="fell")
    lo_x = hi_x = None
    if diagram is not None and diagram.slopes.size:
        lo_x, hi_x = float(diagram.slopes[0]), float(diagram.slopes[-1])
    if cascade is not None:
        births = {2 * f.period: f for f in cascade.flips}
        for br in cascade.branches:
            if not br.orbits:
                continue
            col = _BRANCH_COLORS.get(br.period, "tab:gray")
            s = br.slopes
            vals = br.values(quantity)
            st = br.stable
            f = births.get(br.period)
            if f is not None and f.slope < s[0]:  # start the doubled branch at its flip
                s = np.concatenate([[f.slope], s])
                v0 = np.tile(f.orbit.values(quantity), br.period // f.period)
                # the same phase as the branch's first orbit (its first state may be any of them)
                shifts = [np.roll(v0, -r) for r in range(br.period)]
                v0 = min(shifts, key=lambda w: float(np.sum((w - vals[0]) ** 2)))
                vals = np.vstack([v0[None, :], vals])
                st = np.concatenate([[bool(st[0])], st])
            keep = np.ones(s.size, dtype=bool)
            if lo_x is not None:
                keep = (s >= lo_x - 1e-12) & (s <= hi_x + 1e-12)
            s, vals, st = s[keep] * scale, vals[keep], st[keep]
            if s.size == 0:
                continue
            for j in range(br.period):
                y = vals[:, j]
                ys = np.where(st, y, np.nan)
                yu = np.where(~st, y, np.nan)
                for a in range(len(st) - 1):  # join the stable and unstable pieces where they meet
                    if st[a] != st[a + 1]:
                        yu[a], yu[a + 1] = y[a], y[a + 1]
                ax.plot(s, ys, "-", color=col, lw=1.4,
                        label=f"period {br.period}, stable" if j == 0 and st.any() else None)
                ax.plot(s, yu, "--", color=col, lw=0.9, alpha=0.7,
                        label=f"period {br.period}, unstable" if j == 0 and (~st).any() else None)
        lines = []
        for f in cascade.flips:
            if lo_x is not None and not (lo_x <= f.slope <= hi_x):
                continue
            ax.axvline(f.slope * scale, color=_BRANCH_COLORS.get(2 * f.period, "tab:gray"), lw=0.7,
                       ls=":", alpha=0.9)
            lines.append(f"flip {f.period}\u2192{2 * f.period}: {f.slope:.7f} rad "
                         f"({math.degrees(f.slope):.4f}\u00b0)")
        if lines:
            ax.text(0.01, 0.01, "\n".join(lines), transform=ax.transAxes, fontsize=7, va="bottom",
                    ha="left", family="monospace",
                    bbox=dict(boxstyle="round", facecolor="white", alpha=0.85, edgecolor="0.7"))
    unit = "deg" if slope_unit == "deg" else "rad"
    ax.set_xlabel(f"slope ({unit})")
    ax.set_ylabel(QUANTITY_LABELS[quantity])
    name = diagram.model if diagram is not None else (cascade.model if cascade is not None else "")
    ax.set_title(title or f"Period-doubling route to chaos: the {name} walker")
    ax.legend(loc="upper left", fontsize=7, markerscale=4)
    ax.grid(alpha=0.25)
    if slope_unit != "deg":
        top = ax.secondary_xaxis("top", functions=(np.degrees, np.radians))
        top.set_xlabel("slope (deg)", fontsize=8)
        top.tick_params(labelsize=7)
    fig.tight_layout()
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(f".{out.stem}.tmp{os.getpid()}{out.suffix}")
    fig.savefig(tmp)
    plt.close(fig)
    os.replace(tmp, out)
    return out


__all__ = ["PeriodicOrbit", "Flip", "Branch", "Cascade", "AttractorDiagram", "newton_periodic",
           "analyze_orbit", "periodic_orbit", "follow_branch", "locate_flip", "first_flip",
           "period_doubled_orbit", "period_doubling_cascade", "attractor_diagram", "plot_bifurcation",
           "QUANTITIES"]

