"""The period-doubling route to chaos: the cascade of flips and period-2^n gaits, and the attractor of
long walks.

For any :class:`~bipedlab.passive.models.base.WalkerModel`:

* :func:`period_doubling_cascade` -- the period-1 branch from
  :func:`~bipedlab.passive.analysis.gaits.find_gait` (its ``long`` family) followed over a grid of
  slopes by :func:`~bipedlab.passive.analysis.continuation.follow` (the one continuation engine), its
  first flip located by :func:`~bipedlab.passive.analysis.continuation.locate_bifurcation` (the one
  locator: Illinois on the test function ``det(I + d S^k / dx)``, where complex pairs contribute
  ``|1 + lambda|^2 > 0`` so only a real multiplier crossing -1 changes its sign), the period-2
  branch born there (:func:`~bipedlab.passive.analysis.continuation.period_doubled_orbit`), its flip,
  the period-4 branch... up to ``max_period``. Every orbit is a
  :class:`~bipedlab.passive.analysis.orbits.PeriodicOrbit` from the one period-k solver.
* :func:`attractor_diagram` -- the classic diagram from long walks: at each slope (ascending, each walk
  starting where the previous one ended), ``n_transient`` steps are discarded and the next ``n_keep``
  recorded (step period, step length and stance angle). The transients run on the compiled batch
  walker; progress goes to a callback, and an ``.npz`` checkpoint (written atomically) lets an
  interrupted run resume where it stopped.

The figure is :func:`bipedlab.viz.passive_plots.plot_bifurcation`.
"""

from __future__ import annotations

import hashlib
import os
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np

from bipedlab._io import atomic_path
from bipedlab.errors import GaitNotFoundError, ParameterError
from bipedlab.passive.analysis.continuation import (
    Bifurcation,
    BifurcationKind,
    BranchEndError,
    EndReason,
    follow,
    locate_bifurcation,
    period_doubled_orbit,
)
from bipedlab.passive.analysis.gaits import find_gait
from bipedlab.passive.analysis.orbits import QUANTITIES, PeriodicOrbit
from bipedlab.passive.analysis.stepping import walk_batch
from bipedlab.passive.dynamics import step_map
from bipedlab.passive.models.base import WalkerModel

#: default width of the final bracket of a located flip (arclength, about rad of slope)
FLIP_TOL = 1e-9
#: steps a long walk discards at each slope before it records (the attractor's transient)
DEFAULT_TRANSIENT = 300
#: steps it then records at each slope
DEFAULT_KEEP = 64
QUANTITY_LABELS = {
    "period": "step period",
    "step_length": "step length",
    "stance": "stance angle after impact (coordinate 0)",
}


@dataclass(frozen=True)
class Branch:
    """A period-``k`` branch followed over a slope grid: ``orbits`` by increasing slope.

    ``end``: why it stopped (an :class:`~bipedlab.passive.analysis.continuation.EndReason`:
    ``SLOPE_RANGE`` at the grid's end, ``FALL``/``CORRECTOR_FAILED`` when the continuation lost it,
    ``COLLAPSED`` when it merged into a lower period, ``UNSTABLE`` once its largest multiplier passed
    ``max_multiplier``); ``detail``: in words.
    """

    k: int
    orbits: tuple[PeriodicOrbit, ...]
    end: EndReason = EndReason.SLOPE_RANGE
    detail: str = ""

    @property
    def slopes(self) -> np.ndarray:
        """Slopes of the orbits, rad."""
        return np.array([o.slope for o in self.orbits])

    @property
    def stable(self) -> np.ndarray:
        """Whether each orbit is stable."""
        return np.array([o.stable for o in self.orbits], dtype=bool)

    @property
    def flip_tests(self) -> np.ndarray:
        """``det(I + d S^k / dx)`` of each orbit."""
        return np.array([o.flip_test for o in self.orbits])

    def values(self, quantity: str) -> np.ndarray:
        """The values of one quantity along the branch.

        Parameters
        ----------
        quantity : str
            One of :data:`~bipedlab.passive.analysis.orbits.QUANTITIES`: ``"period"`` (s),
            ``"step_length"`` (m) or ``"stance"`` (rad).

        Returns
        -------
        ndarray (n_orbits, k)
            One row per orbit, its ``k`` steps' values.
        """
        return np.array([o.values(quantity) for o in self.orbits]).reshape(len(self.orbits), self.k)

    def to_dict(self) -> dict[str, Any]:
        """Plain-JSON summary of the branch.

        Returns
        -------
        dict
            ``period`` (``k``), ``n_points``, ``slope_range`` and ``stable_slopes`` (rad, or None),
            ``end`` and ``detail``.
        """
        s, st = self.slopes, self.stable
        return {
            "period": self.k,
            "n_points": len(self.orbits),
            "slope_range": [float(s[0]), float(s[-1])] if len(s) else None,
            "stable_slopes": [float(s[st][0]), float(s[st][-1])] if st.any() else None,
            "end": str(self.end),
            "detail": self.detail,
        }


@dataclass(frozen=True)
class Cascade:
    """The period-doubling cascade of a model: the branches of period 1, 2, 4... and their flips.

    Attributes
    ----------
    model : str
        The walker's name.
    branches : tuple of Branch
        By increasing period.
    flips : tuple of Bifurcation
        ``flips[i]`` is where ``branches[i]`` period-doubles (slope in rad); one fewer than the
        branches when the cascade ended on a branch without a flip.
    """

    model: str
    branches: tuple[Branch, ...]
    flips: tuple[Bifurcation, ...]

    def to_dict(self) -> dict[str, Any]:
        """Plain-JSON summary.

        Returns
        -------
        dict
            ``model``, ``branches`` (:meth:`Branch.to_dict` each) and ``flips``.
        """
        return {
            "model": self.model,
            "branches": [b.to_dict() for b in self.branches],
            "flips": [f.to_dict() for f in self.flips],
        }


def follow_grid(
    model: WalkerModel,
    start: PeriodicOrbit,
    slopes: Sequence[float],
    *,
    max_multiplier: float = 100.0,
    backend: str | None = None,
    progress: Callable[[PeriodicOrbit], None] | None = None,
) -> Branch:
    """The branch of ``start`` at each of ``slopes`` beyond ``start.slope`` (in that direction).

    Parameters
    ----------
    model : WalkerModel
    start : PeriodicOrbit
    slopes : sequence of float
        Grid, rad (those on the far side of ``start.slope`` are used, in order).
    max_multiplier : float
        The branch ends once its largest multiplier exceeds this.
    backend : str, optional
    progress : callable(orbit), optional

    Returns
    -------
    Branch
    """
    grid = [float(s) for s in slopes]
    sgn = -1.0 if grid and grid[-1] < start.slope else 1.0
    orbits = [start]
    for target in (s for s in grid if sgn * (s - start.slope) > 1e-12):
        cur = orbits[-1]
        try:
            orb = follow(model, cur.state, cur.slope, target, period=start.k, backend=backend)
        except BranchEndError as exc:
            return Branch(start.k, tuple(orbits), exc.end.reason, exc.end.detail)
        except GaitNotFoundError as exc:
            return Branch(start.k, tuple(orbits), EndReason.CORRECTOR_FAILED, str(exc))
        orbits.append(orb)
        if progress is not None:
            progress(orb)
        if orb.max_abs_eigenvalue > max_multiplier:
            return Branch(
                start.k,
                tuple(orbits),
                EndReason.UNSTABLE,
                f"max |multiplier| {orb.max_abs_eigenvalue:.3g} > {max_multiplier:g}",
            )
    return Branch(start.k, tuple(orbits))


def first_flip(
    model: WalkerModel, branch: Branch, *, tol: float = FLIP_TOL, backend: str | None = None
) -> Bifurcation | None:
    """The first flip along ``branch`` (the first sign change of its flip test), located.

    Parameters
    ----------
    model : WalkerModel
    branch : Branch
    tol : float
        Final bracket width.
    backend : str, optional

    Returns
    -------
    Bifurcation or None
    """
    f = branch.flip_tests
    for i in range(len(f) - 1):
        if f[i] != 0 and f[i + 1] != 0 and (f[i] > 0) != (f[i + 1] > 0):
            return locate_bifurcation(
                model,
                branch.orbits[i],
                branch.orbits[i + 1],
                BifurcationKind.FLIP,
                tol=tol,
                backend=backend,
            )
    return None


def period_doubling_cascade(
    model: WalkerModel,
    slopes: Sequence[float],
    *,
    max_period: int = 4,
    tol: float = FLIP_TOL,
    backend: str | None = None,
    start: PeriodicOrbit | None = None,
    progress: Callable[[str], None] | None = None,
) -> Cascade:
    """Period-1, 2, ..., ``max_period`` branches over ``slopes`` and their flips.

    Parameters
    ----------
    model : WalkerModel
    slopes : sequence of float
        Grid, rad (sorted ascending here), at least two.
    max_period : int
        Largest branch period followed; the flip of the last branch (the onset of period
        ``2 max_period``) is located too when it lies in the range.
    tol : float
        Flip bracket width.
    backend : str, optional
    start : PeriodicOrbit, optional
        First orbit (default: :func:`~bipedlab.passive.analysis.gaits.find_gait` at ``slopes[0]``).
    progress : callable(message), optional

    Returns
    -------
    Cascade
    """
    grid = np.sort(np.asarray(slopes, dtype=float))
    if grid.size < 2:
        raise ParameterError("slopes", list(grid), "at least two slopes")
    say = progress or (lambda msg: None)
    orbit = start if start is not None else find_gait(model, float(grid[0]), backend=backend)
    branches: list[Branch] = []
    flips: list[Bifurcation] = []
    while True:
        k = orbit.k
        say(f"period-{k} branch from slope {orbit.slope:.6g}")
        br = follow_grid(model, orbit, grid, backend=backend)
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
    return Cascade(model.name, tuple(branches), tuple(flips))


# ------------------------------------------------------------------------------------------------
# the attractor diagram from long walks
# ------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class AttractorDiagram:
    """Steady-state steps of long walks over slope.

    Attributes
    ----------
    model : str
        The walker's name.
    slopes : ndarray (m,)
        Ascending, rad.
    period, step_length, stance : ndarray (m, n_keep)
        The kept steps' duration (s), length (m) and post-impact coordinate 0 (rad); NaN after a
        fall.
    fell : ndarray (m,) bool
        The walk fell at that slope (during the transient or the kept steps).
    states : ndarray (m, n_x)
        The last state of each walk.
    n_transient, n_keep : int
        Steps discarded and kept at each slope.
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
        """The kept steps' values of one quantity.

        Parameters
        ----------
        quantity : str
            ``"period"`` (s), ``"step_length"`` (m) or ``"stance"`` (rad).

        Returns
        -------
        ndarray (m, n_keep)

        Raises
        ------
        ParameterError
            Another name.
        """
        if quantity not in QUANTITIES:
            raise ParameterError("quantity", quantity, f"one of {', '.join(QUANTITIES)}")
        return getattr(self, quantity)

    def distinct_values(self, quantity: str = "period", decimals: int = 6) -> np.ndarray:
        """Number of distinct kept values per slope.

        Parameters
        ----------
        quantity : str
            As in :meth:`values` (default ``"period"``).
        decimals : int
            Values equal after rounding to this many decimals count once (default 6).

        Returns
        -------
        ndarray (m,) int
            1: period 1, 2: period 2, many: chaos; 0: fell before keeping a step.
        """
        v = self.values(quantity)
        return np.array([len(np.unique(np.round(r[np.isfinite(r)], decimals))) for r in v])

    def to_dict(self) -> dict[str, Any]:
        """Plain-JSON summary.

        Returns
        -------
        dict
            ``model``, ``n_slopes``, ``n_transient``, ``n_keep``, ``fallen_slopes`` (rad) and
            ``distinct_periods`` (per slope).
        """
        return {
            "model": self.model,
            "n_slopes": int(self.slopes.size),
            "n_transient": self.n_transient,
            "n_keep": self.n_keep,
            "fallen_slopes": self.slopes[self.fell].tolist(),
            "distinct_periods": self.distinct_values("period").tolist(),
        }


def _run_key(
    model: WalkerModel, slopes: np.ndarray, n_transient: int, n_keep: int, x0: np.ndarray | None
) -> str:
    h = hashlib.sha256()
    h.update(repr((model.spec.key, model.params.as_dict())).encode())
    h.update(np.ascontiguousarray(slopes, dtype=float).tobytes())
    h.update(f"{n_transient},{n_keep}".encode())
    if x0 is not None:
        h.update(np.ascontiguousarray(x0, dtype=float).tobytes())
    return h.hexdigest()[:20]


def _checked_grid(model: WalkerModel, slopes: Sequence[float]) -> np.ndarray:
    grid = np.sort(np.asarray(slopes, dtype=float).ravel())
    if grid.size < 1:
        raise ParameterError("slopes", list(grid), "at least one slope")
    for s in grid:
        model.check_slope(s)
    return grid


def _checked_steps(n_transient: int, n_keep: int) -> tuple[int, int]:
    if int(n_transient) != n_transient or n_transient < 0:
        raise ParameterError("transient", n_transient, "an integer >= 0")
    if int(n_keep) != n_keep or n_keep < 1:
        raise ParameterError("keep", n_keep, "an integer >= 1")
    return int(n_transient), int(n_keep)


def _save_npz(path: Path, **arrays) -> None:
    with atomic_path(path) as tmp, open(tmp, "wb") as fh:  # a reader sees one whole checkpoint
        np.savez(fh, **arrays)


def attractor_diagram(
    model: WalkerModel,
    slopes: Sequence[float],
    *,
    n_transient: int = DEFAULT_TRANSIENT,
    n_keep: int = DEFAULT_KEEP,
    x0: np.ndarray | None = None,
    checkpoint: str | os.PathLike | None = None,
    progress: Callable[[int, int], None] | None = None,
    backend: str | None = None,
    checkpoint_every: float = 5.0,
) -> AttractorDiagram:
    """Long walks over ``slopes`` (sorted ascending): discard ``n_transient`` steps, keep ``n_keep``.

    The walk at each slope starts from where the previous one ended (following the attractor); the
    first from ``x0`` (default: the period-1 gait at the first slope). After a fall the next slope
    restarts from the last state that did not fall. With ``checkpoint`` (an ``.npz`` path) finished
    slopes are saved atomically every ``checkpoint_every`` s and at the end; a rerun with the same
    model, slopes and step counts resumes from it.

    Parameters
    ----------
    model : WalkerModel
    slopes : sequence of float
        Ground slopes, rad (sorted here), each in the model's range.
    n_transient : int
        Steps walked and discarded at each slope (default :data:`DEFAULT_TRANSIENT`).
    n_keep : int
        Steps recorded after them (default :data:`DEFAULT_KEEP`).
    x0 : array (n_x,), optional
        Start of the first walk (rad, rad/s).
    checkpoint : path-like, optional
        ``.npz`` file to save progress to and resume from (a file of another run is overwritten).
    progress : callable(done, total), optional
        Called after each slope.
    backend : str, optional
        ``"heyoka"`` or ``"scipy"`` (default: the best installed,
        :func:`bipedlab.passive.dynamics.get_backend`).
    checkpoint_every : float
        Seconds between checkpoint writes (default 5).

    Returns
    -------
    AttractorDiagram

    Raises
    ------
    ParameterError
        No slope, a slope out of range, or a negative step count.
    """
    grid = _checked_grid(model, slopes)
    n_transient, n_keep = _checked_steps(n_transient, n_keep)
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
            _save_npz(
                ck,
                key=np.array(key),
                done=np.array(done),
                period=period,
                length=length,
                stance=stance,
                fell=fell,
                states=states,
            )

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
    batch = backend in (None, "heyoka")  # the compiled batch walker; else step by step
    last_save = time.monotonic()
    if progress is not None:
        progress(done, m)
    try:
        for i in range(done, m):
            s = float(grid[i])
            x = good.copy()
            ok = True
            if n_transient:
                if batch:
                    w = walk_batch(model, x[None, :], s, n_transient)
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
    return AttractorDiagram(
        model=model.name,
        slopes=grid,
        period=period,
        step_length=length,
        stance=stance,
        fell=fell,
        states=states,
        n_transient=n_transient,
        n_keep=n_keep,
    )


def cascade_slopes(model: WalkerModel) -> np.ndarray:
    """The default slope grid of ``model``'s bifurcation diagram: its spec's ``cascade_slopes``.

    Parameters
    ----------
    model : WalkerModel

    Returns
    -------
    ndarray
        ``start, start + step, ...`` up to ``stop`` (within ``step / 1e9``), rad.

    Raises
    ------
    ParameterError
        Naming ``slopes``, when the spec gives no ``cascade_slopes``.
    """
    if model.spec.cascade_slopes is None:
        raise ParameterError(
            "slopes",
            None,
            f"START:STOP:STEP in rad (the {model.name} spec gives no cascade_slopes)",
        )
    start, stop, step = model.spec.cascade_slopes
    return start + step * np.arange(int(np.floor((stop - start) / step + 1e-9)) + 1)


def bifurcation_diagram(
    model: WalkerModel,
    slopes: Sequence[float] | None = None,
    *,
    n_transient: int = DEFAULT_TRANSIENT,
    n_keep: int = DEFAULT_KEEP,
    max_period: int = 4,
    branches: bool = True,
    checkpoint: str | os.PathLike | None = None,
    progress: Callable[[str, int | None, int | None], None] | None = None,
    backend: str | None = None,
) -> tuple[Cascade | None, AttractorDiagram]:
    """The bifurcation diagram over ``slopes``: the period-doubling cascade and the attractor of
    long walks.

    With ``branches`` (and two slopes or more) :func:`period_doubling_cascade` follows the
    branches of period 1, 2, ... ``max_period`` and locates their flips; then
    :func:`attractor_diagram` walks, starting on the period-1 branch's first gait. Every argument
    is checked before any work starts.

    Parameters
    ----------
    model : WalkerModel
    slopes : sequence of float, optional
        rad (default :func:`cascade_slopes`: the spec's grid).
    n_transient, n_keep : int
        Steps discarded and recorded at each slope (defaults :data:`DEFAULT_TRANSIENT`,
        :data:`DEFAULT_KEEP`).
    max_period : int
        A power of two: the longest period whose branch is followed.
    branches : bool
        Follow the branches and locate the flips (else only the walks).
    checkpoint : path-like, optional
        ``.npz`` file the walks resume from (see :func:`attractor_diagram`).
    progress : callable(message, done, total), optional
        Called as the work goes on; ``done``/``total`` count slopes of the walks (None while the
        branches are followed).
    backend : str, optional

    Returns
    -------
    (Cascade or None, AttractorDiagram)

    Raises
    ------
    ParameterError
        For a slope out of the model's range (or no default grid), a step count or
        ``max_period`` out of range.
    """
    grid = _checked_grid(model, cascade_slopes(model) if slopes is None else slopes)
    n_transient, n_keep = _checked_steps(n_transient, n_keep)
    k = int(max_period) if int(max_period) == max_period else 0
    if k < 1 or k & (k - 1):
        raise ParameterError("max_period", max_period, "a power of two >= 1")
    say = progress or (lambda message, done, total: None)
    cascade = None
    if branches and grid.size >= 2:
        cascade = period_doubling_cascade(
            model, grid, max_period=k, backend=backend, progress=lambda msg: say(msg, None, None)
        )
    x0 = None
    if cascade is not None and cascade.branches and cascade.branches[0].orbits:
        x0 = cascade.branches[0].orbits[0].states[0]
    walking = f"walking {n_transient + n_keep} steps per slope"
    diagram = attractor_diagram(
        model,
        grid,
        n_transient=n_transient,
        n_keep=n_keep,
        x0=x0,
        checkpoint=checkpoint,
        backend=backend,
        progress=lambda done, total: say(walking, done, total),
    )
    return cascade, diagram


__all__ = [
    "Branch",
    "Cascade",
    "AttractorDiagram",
    "follow_grid",
    "first_flip",
    "period_doubling_cascade",
    "attractor_diagram",
    "bifurcation_diagram",
    "cascade_slopes",
    "DEFAULT_TRANSIENT",
    "DEFAULT_KEEP",
    "QUANTITIES",
    "QUANTITY_LABELS",
    "FLIP_TOL",
]
