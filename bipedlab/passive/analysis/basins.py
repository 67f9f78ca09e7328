"""Basins of attraction of a gait: which perturbations of the fixed point the walker survives.

For each point of a grid in a plane of two state coordinates, the walker starts from the gait's
post-impact state ``x*`` perturbed in those two coordinates and walks up to ``steps`` steps under the
feedback ``u_k = u* - L (x_k - x*)`` (``L = 0``: the passive walker). Recorded per point: the steps
survived, the outcome code (0: walked them all, else the fall's guard, see
:func:`bipedlab.passive.dynamics.fall_reasons`), and the distance ``max |x_N - x*|`` at the end; a
point *converged* when it walked every step and ended within ``conv_tol`` of ``x*``.

The start stays on the Poincare section ``c . x = d``: when a perturbed coordinate has a component
along ``c`` (``th1`` for the torso walker), another coordinate on the section normal that is not in
the plane (``th2``) absorbs it. A plane of two such coordinates is rejected.

The grid is cut into tiles of ``tile_size`` points (row-major over the grid). With ``out`` given,
each finished tile is written atomically to ``<out>.tiles/<key>/`` (``key`` hashes everything the
result depends on); a rerun with the same settings loads those tiles and computes only the missing
ones, and gives the same bits (every point is computed by the same compiled code, whatever tile,
thread or machine it ran on). The tiles are removed once the result is saved to ``out``.

Where the tiles run is :mod:`bipedlab.passive.analysis.distributed`'s business: by default in this
process; ``workers=N`` on N processes of this machine (one per core is what scales: the batch
walker holds the GIL between heyoka's calls, so threads do not); ``scheduler="threads"``/
``"processes"`` on Dask's local schedulers; ``"tcp://HOST:PORT"`` on a dask.distributed cluster.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import shutil
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np

from bipedlab._io import atomic_path, to_jsonable
from bipedlab.errors import ParameterError, check_range
from bipedlab.passive.analysis import distributed
from bipedlab.passive.analysis.stepping import fall_reasons, walk_batch
from bipedlab.passive.models.base import WalkerModel
from bipedlab.passive.models.spec import parse_spec

BASIN_VERSION = "1"
DEFAULT_TILE = 1024
DEFAULT_RTOL = 1e-9
DEFAULT_CONV_TOL = 1e-6
MAX_POINTS = 4_000_000


# -- input parsing (shared with the CLI) -------------------------------------------------------


def parse_plane(model: WalkerModel, plane: str | Sequence[str] | None = None) -> tuple[int, int]:
    """Indices of the two state coordinates of a basin's plane.

    Parameters
    ----------
    model : WalkerModel
        The walker whose ``state_names`` the plane names.
    plane : str or sequence of str, optional
        ``"th3,dth3"`` or a pair of names, two different coordinates (default: the spec's
        ``basin_plane``).

    Returns
    -------
    (int, int)
        Their indices into the state vector.

    Raises
    ------
    ParameterError
        Unknown or repeated names, or a plane of two coordinates that both lie on the Poincare
        section's normal with no third one left to keep the start on the section.
    """
    plane = model.spec.basin_plane if plane is None else plane
    names = [s.strip() for s in plane.split(",")] if isinstance(plane, str) else list(plane)
    valid = f"two different state names of the {model.name} walker: {', '.join(model.state_names)}"
    if len(names) != 2 or names[0] == names[1] or any(n not in model.state_names for n in names):
        raise ParameterError("plane", plane if isinstance(plane, str) else ",".join(plane), valid)
    i, j = (model.state_names.index(n) for n in names)
    c = np.asarray(model.section_normal, dtype=float)
    if c[i] != 0 and c[j] != 0 and not _compensator(model, (i, j)):
        raise ParameterError(
            "plane",
            ",".join(names),
            "a plane that leaves a coordinate on the "
            "section normal free to keep the start on the Poincare section",
        )
    return i, j


def parse_grid(grid: str | Sequence[int]) -> tuple[int, int]:
    """The grid's size from ``"NxM"`` or a pair.

    Parameters
    ----------
    grid : str or sequence of int
        ``"400x400"`` or ``(400, 400)``: points along the first and the second plane coordinate.

    Returns
    -------
    (int, int)
        ``(N, M)``, each >= 1 and ``N * M <= 4e6`` (:data:`MAX_POINTS`).

    Raises
    ------
    ParameterError
        Anything else.
    """
    text = grid if isinstance(grid, str) else "x".join(str(g) for g in grid)
    m = re.fullmatch(r"\s*(\d+)\s*[xX]\s*(\d+)\s*", text)
    if not m:
        raise ParameterError("grid", text, "NxM with positive integers, e.g. 400x400")
    n1, n2 = int(m.group(1)), int(m.group(2))
    if n1 < 1 or n2 < 1 or n1 * n2 > MAX_POINTS:
        raise ParameterError("grid", text, f"NxM with N, M >= 1 and N*M <= {MAX_POINTS}")
    return n1, n2


def parse_span(span: str | Sequence[float]) -> tuple[tuple[float, float], tuple[float, float]]:
    """The perturbation ranges of the two plane coordinates.

    Parameters
    ----------
    span : str or sequence of float
        ``"a,b"`` (half-widths: ``[-a, a] x [-b, b]``, a, b >= 0) or ``"a0,a1,b0,b1"`` (explicit
        ranges, a0 <= a1, b0 <= b1), in the coordinates' units (rad, rad/s); or the same numbers as
        a sequence.

    Returns
    -------
    ((float, float), (float, float))
        ``((a0, a1), (b0, b1))``: the offsets added to ``x*``.

    Raises
    ------
    ParameterError
        Not 2 or 4 finite numbers, a negative half-width or a reversed range.
    """
    if isinstance(span, str):
        try:
            vals = [float(s) for s in span.split(",") if s.strip() != ""]
        except ValueError:
            raise ParameterError("span", span, "2 or 4 comma-separated numbers") from None
        text = span
    else:
        vals = [float(v) for v in span]
        text = ",".join(str(v) for v in span)
    if len(vals) not in (2, 4) or not all(np.isfinite(vals)):
        raise ParameterError(
            "span",
            text,
            "2 numbers (half-widths a,b: the grid spans [-a, a] x "
            "[-b, b]) or 4 (a0,a1,b0,b1), finite",
        )
    if len(vals) == 2:
        if vals[0] < 0 or vals[1] < 0:
            raise ParameterError("span", text, "half-widths >= 0")
        return (-vals[0], vals[0]), (-vals[1], vals[1])
    if vals[1] < vals[0] or vals[3] < vals[2]:
        raise ParameterError("span", text, "a0 <= a1 and b0 <= b1")
    return (vals[0], vals[1]), (vals[2], vals[3])


def _compensator(model: WalkerModel, plane: tuple[int, int]) -> int | None:
    """The coordinate that keeps the start on the section (on the normal, not in the plane)."""
    c = np.asarray(model.section_normal, dtype=float)
    for k in range(model.n_x):
        if k not in plane and c[k] != 0:
            return k
    return None


# -- the specification of a basin -------------------------------------------------------------


@dataclass(frozen=True)
class BasinSpec:
    """Everything a basin's numbers depend on (plain data: it travels to Dask workers).

    Built by :func:`make_spec`, which checks every field; two runs with equal specifications give the
    same bits, and :meth:`key` names their tile folder.

    Attributes
    ----------
    walker : str
        The walker's spec, TOML text (parsed again by :meth:`model` on a worker).
    params : dict of str to float
        The walker's parameters (SI units).
    slope : float
        Ground slope, rad.
    x_star : tuple of float
        The gait's post-impact state (rad, rad/s).
    plane : (int, int)
        Indices of the two perturbed coordinates.
    range_a, range_b : (float, float)
        Perturbation ranges of the two coordinates, their units.
    grid : (int, int)
        Points along each.
    steps : int
        Steps walked from each point.
    gain : tuple of float or None
        The feedback ``L`` flattened row-major from ``(n_u, n_x)``; None: passive.
    u_star : tuple of float
        Input on the gait (N m).
    conv_tol : float
        Convergence threshold on ``max |x_N - x*|``.
    rtol, atol : float
        Integration tolerances.
    t_max : float
        Longest step before it counts as a fall, s.
    tile_size : int
        Points per tile.
    """

    walker: str  # the spec's TOML text
    params: dict[str, float]
    slope: float
    x_star: tuple[float, ...]
    plane: tuple[int, int]
    range_a: tuple[float, float]
    range_b: tuple[float, float]
    grid: tuple[int, int]
    steps: int
    gain: tuple[float, ...] | None  # flattened (n_u, n_x)
    u_star: tuple[float, ...]
    conv_tol: float
    rtol: float
    atol: float
    t_max: float
    tile_size: int

    @property
    def n_points(self) -> int:
        """Points of the grid, ``N * M``."""
        return self.grid[0] * self.grid[1]

    @property
    def n_tiles(self) -> int:
        """Tiles the grid is cut into (the last one may be shorter)."""
        return -(-self.n_points // self.tile_size)

    def key(self) -> str:
        """Hash of the specification (names the tile folder).

        Returns
        -------
        str
            16 hex digits of the SHA-256 of the fields and :data:`BASIN_VERSION`.
        """
        text = json.dumps([BASIN_VERSION, asdict(self)], sort_keys=True, default=repr)
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    def offsets(self) -> tuple[np.ndarray, np.ndarray]:
        """The perturbations along the grid's two axes.

        Returns
        -------
        (ndarray (N,), ndarray (M,))
            Evenly spaced over ``range_a`` and ``range_b`` (the coordinates' units).
        """
        return (np.linspace(*self.range_a, self.grid[0]), np.linspace(*self.range_b, self.grid[1]))

    def tile_range(self, t: int) -> tuple[int, int]:
        """The flat grid points of one tile.

        Parameters
        ----------
        t : int
            Tile index, ``0 .. n_tiles - 1``.

        Returns
        -------
        (int, int)
            ``(a, b)``: the tile holds points ``a .. b-1`` (row-major).
        """
        return t * self.tile_size, min((t + 1) * self.tile_size, self.n_points)

    def model(self) -> WalkerModel:
        """The walker, rebuilt from its spec and parameters (cached per process).

        Returns
        -------
        WalkerModel
        """
        key = (self.walker, tuple(sorted(self.params.items())))
        m = _MODELS.get(key)
        if m is None:
            m = _MODELS[key] = WalkerModel(parse_spec(self.walker), self.params)
        return m


_MODELS: dict[tuple, WalkerModel] = {}


def initial_states(model: WalkerModel, spec: BasinSpec, a: int, b: int) -> np.ndarray:
    """Start states of the flat grid points ``a .. b-1`` (row-major: first plane coordinate slowest).

    Parameters
    ----------
    model : WalkerModel
    spec : BasinSpec
    a, b : int
        The range of flat point indices.

    Returns
    -------
    ndarray (b - a, n_x)
        ``x*`` plus each point's offsets (rad, rad/s), moved back onto the Poincare section
        ``c . x = d`` along the compensating coordinate where an offset has a component on ``c``.
    """
    va, vb = spec.offsets()
    idx = np.arange(a, b)
    i, j = spec.plane
    X = np.tile(np.asarray(spec.x_star, dtype=float), (b - a, 1))
    X[:, i] += va[idx // spec.grid[1]]
    X[:, j] += vb[idx % spec.grid[1]]
    k = _compensator(model, spec.plane)
    c = np.asarray(model.section_normal, dtype=float)
    if k is not None and (c[i] != 0 or c[j] != 0):
        X[:, k] -= (X @ c - model.section_offset(spec.slope)) / c[k]
    return X


def compute_tile(
    spec: BasinSpec, t: int, model: WalkerModel | None = None
) -> dict[str, np.ndarray]:
    """Steps survived, outcome codes and final distances of tile ``t`` (the unit of work).

    Parameters
    ----------
    spec : BasinSpec
    t : int
        Tile index.
    model : WalkerModel, optional
        The walker (default: rebuilt from ``spec``; pass it to skip the rebuild).

    Returns
    -------
    dict of str to ndarray
        ``"steps"`` (int32, steps survived), ``"codes"`` (int8, 0 or the fall's code) and
        ``"dist"`` (``max |x_N - x*|`` at the end, rad and rad/s mixed), one entry per point.
    """
    model = spec.model() if model is None else model
    a, b = spec.tile_range(t)
    X0 = initial_states(model, spec, a, b)
    gain = None if spec.gain is None else np.asarray(spec.gain).reshape(max(model.n_u, 1), -1)
    x_star = np.asarray(spec.x_star)
    w = walk_batch(
        model,
        X0,
        spec.slope,
        spec.steps,
        U=np.asarray(spec.u_star) if model.n_u else None,
        gain=gain,
        x_ref=x_star if gain is not None else None,
        t_max=spec.t_max,
        rtol=spec.rtol,
        atol=spec.atol,
    )
    dist = np.max(np.abs(w.x - x_star), axis=1)
    return {"steps": w.steps.astype(np.int32), "codes": w.codes.astype(np.int8), "dist": dist}


def _tile_task(spec: BasinSpec, t: int) -> tuple[int, dict[str, np.ndarray]]:
    """A tile on a worker (a pool's process, a Dask thread or process, a cluster)."""
    return t, compute_tile(spec, t)


# -- the result ---------------------------------------------------------------------------------


@dataclass(frozen=True)
class Basin:
    """A basin of attraction on a grid (arrays indexed ``[i_a, i_b]``).

    Attributes
    ----------
    steps : ndarray (N, M) int
        Steps survived (``n_steps`` if the walker never fell).
    converged : ndarray (N, M) bool
        Walked every step and ended within ``conv_tol`` of the gait.
    codes : ndarray (N, M) int
        0, or the fall's code (``reasons[code]``).
    distance : ndarray (N, M)
        ``max |x_N - x*|`` at the end (rad, rad/s).
    offsets_a, offsets_b : ndarray
        Perturbations of the two plane coordinates (their units).
    plane : (str, str)
    spec : BasinSpec
    reasons : tuple of str
    elapsed : float
        Seconds this run spent computing tiles.
    steps_integrated : int
        Steps this run integrated (falls count as one).
    """

    steps: np.ndarray
    converged: np.ndarray
    codes: np.ndarray
    distance: np.ndarray
    offsets_a: np.ndarray
    offsets_b: np.ndarray
    plane: tuple[str, str]
    spec: BasinSpec
    reasons: tuple[str, ...]
    model_name: str = ""
    elapsed: float = 0.0
    steps_integrated: int = 0
    tiles_resumed: int = 0
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def steps_per_second(self) -> float:
        """Steps integrated per second of this run (NaN when nothing was computed)."""
        return self.steps_integrated / self.elapsed if self.elapsed > 0 else float("nan")

    def summary(self) -> dict[str, Any]:
        """The basin's numbers as one JSON-able dict.

        Returns
        -------
        dict
            The specification (model, slope, plane, grid, ranges, steps), the counts (``points``,
            ``converged``, ``converged_fraction``, ``survived_all``, ``mean_steps_survived``, the falls
            per reason) and the run's cost (``elapsed_s``, ``steps_integrated``, ``steps_per_second``,
            ``tiles_resumed``).
        """
        n = self.steps.size
        return {
            "model": self.model_name,
            "slope": self.spec.slope,
            "plane": list(self.plane),
            "grid": list(self.spec.grid),
            "range_a": list(self.spec.range_a),
            "range_b": list(self.spec.range_b),
            "steps": self.spec.steps,
            "points": n,
            "converged": int(self.converged.sum()),
            "converged_fraction": float(self.converged.sum() / n) if n else 0.0,
            "survived_all": int((self.codes == 0).sum()),
            "mean_steps_survived": float(self.steps.mean()) if n else 0.0,
            "falls": {
                r: int((self.codes == c).sum())
                for c, r in enumerate(self.reasons)
                if c > 0 and (self.codes == c).any()
            },
            "elapsed_s": self.elapsed,
            "steps_integrated": self.steps_integrated,
            "steps_per_second": self.steps_per_second,
            "tiles_resumed": self.tiles_resumed,
            "controlled": self.spec.gain is not None,
            "x_star": list(self.spec.x_star),
        } | self.extra

    def save(self, path: str | os.PathLike) -> Path:
        """Write the basin as an ``.npz`` (atomically: a temporary file, then a rename).

        Parameters
        ----------
        path : path-like
            The file (overwritten; :func:`check_out` guards the CLI's ``--out``).

        Returns
        -------
        pathlib.Path
            ``path``. :func:`load_basin` reads it back.
        """
        path = Path(path)
        with atomic_path(path) as tmp, open(tmp, "wb") as fh:
            np.savez(
                fh,
                steps=self.steps,
                converged=self.converged,
                codes=self.codes,
                distance=self.distance,
                offsets_a=self.offsets_a,
                offsets_b=self.offsets_b,
                plane=np.array(self.plane),
                reasons=np.array(self.reasons),
                x_star=np.array(self.spec.x_star),
                gain=np.array(self.spec.gain if self.spec.gain is not None else []),
                spec=np.array(json.dumps(asdict(self.spec))),
                summary=np.array(json.dumps(to_jsonable(self.summary()))),
            )
        return path


def load_basin(path: str | os.PathLike) -> Basin:
    """Read a basin written by :meth:`Basin.save`.

    Parameters
    ----------
    path : path-like
        The ``.npz`` file.

    Returns
    -------
    Basin
        With its specification, arrays and the run's cost; ``tiles_resumed`` is 0.

    Raises
    ------
    OSError, KeyError, ValueError
        The file is missing or not a basin file (:func:`check_out` turns these into a
        :class:`~bipedlab.errors.ParameterError`).
    """
    with np.load(path, allow_pickle=False) as z:
        d = json.loads(str(z["spec"]))
        for k in ("x_star", "plane", "range_a", "range_b", "grid", "u_star"):
            d[k] = tuple(d[k])
        d["gain"] = None if d["gain"] is None else tuple(d["gain"])
        try:
            spec = BasinSpec(**d)
        except TypeError as exc:  # another version's fields
            raise ValueError(f"not a basin file of this bipedlab version ({exc})") from None
        summ = json.loads(str(z["summary"]))
        return Basin(
            steps=z["steps"],
            converged=z["converged"],
            codes=z["codes"],
            distance=z["distance"],
            offsets_a=z["offsets_a"],
            offsets_b=z["offsets_b"],
            plane=tuple(str(s) for s in z["plane"]),
            spec=spec,
            reasons=tuple(str(s) for s in z["reasons"]),
            model_name=summ.get("model", ""),
            elapsed=summ.get("elapsed_s", 0.0),
            steps_integrated=summ.get("steps_integrated", 0),
        )


# -- tiles on disk ------------------------------------------------------------------------------


def tile_dir(out: str | os.PathLike, spec: BasinSpec) -> Path:
    """Where the finished tiles of ``spec`` computed for ``out`` are kept.

    Parameters
    ----------
    out : path-like
        The basin file.
    spec : BasinSpec

    Returns
    -------
    pathlib.Path
        ``<out>.tiles/<spec.key()>/``.
    """
    return Path(f"{out}.tiles") / spec.key()


def _tile_path(d: Path, t: int) -> Path:
    return d / f"tile_{t:06d}.npz"


def _save_tile(d: Path, t: int, res: dict[str, np.ndarray]) -> None:
    d.mkdir(parents=True, exist_ok=True)
    with atomic_path(_tile_path(d, t)) as tmp, open(tmp, "wb") as fh:
        np.savez(fh, **res)


def _load_tile(d: Path, t: int, n: int) -> dict[str, np.ndarray] | None:
    path = _tile_path(d, t)
    if not path.exists():
        return None
    try:
        with np.load(path, allow_pickle=False) as z:
            res = {k: z[k] for k in ("steps", "codes", "dist")}
    except Exception:  # noqa: BLE001 - a damaged tile is recomputed
        return None
    return res if all(v.shape == (n,) for v in res.values()) else None


# -- the driver ---------------------------------------------------------------------------------


def make_spec(
    model: WalkerModel,
    slope: float,
    x_star: Any,
    *,
    plane: str | Sequence[str] | None = None,
    span: str | Sequence[float] = (0.01, 0.1),
    grid: str | Sequence[int] = (41, 41),
    steps: int = 50,
    gain: Any = None,
    u_star: Any = None,
    conv_tol: float = DEFAULT_CONV_TOL,
    rtol: float = DEFAULT_RTOL,
    atol: float | None = None,
    t_max: float = 5.0,
    tile_size: int = DEFAULT_TILE,
) -> BasinSpec:
    """Check a basin's inputs and build its :class:`BasinSpec`.

    Parameters
    ----------
    model : WalkerModel
    slope : float
        Ground slope, rad, in the model's range.
    x_star : array_like (n_x,)
        The gait's post-impact state, rad and rad/s.
    plane, span, grid, steps, gain, u_star, conv_tol, rtol, atol
        As in :func:`basin`.
    t_max : float
        Longest step before it counts as a fall, s (default 5).
    tile_size : int
        Points per tile (default 1024).

    Returns
    -------
    BasinSpec

    Raises
    ------
    ParameterError
        Any input outside its range, naming it.
    """
    slope = model.check_slope(slope)
    x_star = model.check_state(x_star, "x_star")
    ij = parse_plane(model, plane)
    ra, rb = parse_span(span)
    n1, n2 = parse_grid(grid)
    if int(steps) != steps or not 1 <= steps <= 100000:
        raise ParameterError("steps", steps, "an integer 1..100000")
    if gain is not None:
        if model.n_u == 0:
            raise ParameterError("gain", gain, f"no gain: the {model.name} walker has no input")
        g = np.asarray(gain, dtype=float).ravel()
        if g.size != model.n_u * model.n_x or not np.all(np.isfinite(g)):
            raise ParameterError(
                "gain",
                gain,
                f"{model.n_u * model.n_x} finite numbers "
                f"({', '.join('L' + str(k + 1) for k in range(model.n_x))})",
            )
        gain = tuple(float(v) for v in g)
    us = tuple(float(v) for v in model.check_input(0.0 if u_star is None else u_star))
    conv_tol = check_range("conv_tol", conv_tol, 0.0, low_open=True)
    rtol = check_range("rtol", rtol, 1e-14, 1e-3)
    atol = rtol if atol is None else check_range("atol", atol, 1e-14, 1e-3)
    t_max = check_range("t_max", t_max, 0.0, low_open=True, unit="s")
    if int(tile_size) != tile_size or tile_size < 1:
        raise ParameterError("tile_size", tile_size, "an integer >= 1")
    return BasinSpec(
        walker=model.spec.text,
        params=model.params.as_dict(),
        slope=float(slope),
        x_star=tuple(float(v) for v in x_star),
        plane=ij,
        range_a=ra,
        range_b=rb,
        grid=(n1, n2),
        steps=int(steps),
        gain=gain,
        u_star=us,
        conv_tol=float(conv_tol),
        rtol=float(rtol),
        atol=float(atol),
        t_max=float(t_max),
        tile_size=int(tile_size),
    )


def basin(
    model: WalkerModel,
    slope: float,
    x_star: Any,
    *,
    out: str | os.PathLike | None = None,
    scheduler: Any = None,
    on_tile: Callable[[int, int], None] | None = None,
    workers: int = 1,
    **spec_kw: Any,
) -> Basin:
    """The basin of attraction of the gait ``x_star`` on ``slope``.

    Parameters
    ----------
    model : WalkerModel
        The walker.
    slope : float
        Ground slope, rad.
    x_star : array (n_x,)
        The gait's post-impact state (the fixed point the feedback regulates to), rad and rad/s.
    plane : "a,b" or (a, b)
        The two state coordinates perturbed (names of ``model.state_names``; default: the spec's
        ``basin_plane``, ``"th3,dth3"`` for the torso walker).
    span : "a,b" / "a0,a1,b0,b1" or a sequence
        Perturbation ranges (half-widths, or explicit ranges), in the coordinates' units
        (default ``(0.01, 0.1)``).
    grid : "NxM" or (N, M)
        Points along the two coordinates (default 41 x 41).
    steps : int
        Steps walked from each point (default 50).
    gain : array (n_x,) or (n_u, n_x), optional
        Feedback ``L`` in N m/rad and N m s/rad: ``u_k = u* - L (x_k - x*)``. None: the passive
        walker.
    u_star : float or array (n_u,), optional
        Input on the gait, N m (default 0).
    conv_tol : float
        A point converged when it walked all steps and ``max |x_N - x*| < conv_tol`` (default
        1e-6).
    rtol, atol : float
        Integration tolerances (default 1e-9).
    out : path, optional
        Keep finished tiles next to it (resume after an interrupt) and save the result there.
    scheduler : None, "threads", "processes", "synchronous", "tcp://HOST:PORT" or a Client
        Where tiles run (see :mod:`bipedlab.passive.analysis.distributed`).
    on_tile : callable(done, total), optional
        Called after each finished (or resumed) tile, for progress bars.
    workers : int
        Without a scheduler: processes on this machine (default 1: this process; a script that asks
        for more needs the ``if __name__ == "__main__":`` guard, as any use of multiprocessing).

    Returns
    -------
    Basin
        Arrays indexed ``[i_a, i_b]``; saved to ``out`` when given.

    Raises
    ------
    ParameterError
        Any input out of range (see :func:`make_spec`), or an ``out`` that is not a basin of the
        same specification (:func:`check_out`).
    """
    spec = make_spec(model, slope, x_star, **spec_kw)
    sched = distributed.parse_scheduler(scheduler)
    workers = distributed.check_workers(workers)
    n_a, n_b = spec.grid
    N = spec.n_points
    steps = np.zeros(N, dtype=np.int32)
    codes = np.zeros(N, dtype=np.int8)
    dist = np.zeros(N)
    if out is not None:
        check_out(out, spec)
    d = tile_dir(out, spec) if out is not None else None
    todo = []
    resumed = 0
    for t in range(spec.n_tiles):
        a, b = spec.tile_range(t)
        got = _load_tile(d, t, b - a) if d is not None else None
        if got is None:
            todo.append(t)
        else:
            steps[a:b], codes[a:b], dist[a:b] = got["steps"], got["codes"], got["dist"]
            resumed += 1
    done = resumed
    if on_tile is not None:
        on_tile(done, spec.n_tiles)
    work = 0

    def finished(t: int, res: dict[str, np.ndarray]) -> None:
        nonlocal done, work
        a, b = spec.tile_range(t)
        steps[a:b], codes[a:b], dist[a:b] = res["steps"], res["codes"], res["dist"]
        work += int(res["steps"].sum()) + int((res["codes"] != 0).sum())
        if d is not None:
            _save_tile(d, t, res)
        done += 1
        if on_tile is not None:
            on_tile(done, spec.n_tiles)

    t0 = time.perf_counter()
    if sched is None and (workers == 1 or len(todo) < 2):
        for t in todo:
            finished(t, compute_tile(spec, t, model))
    else:
        distributed.run_tasks(
            _tile_task,
            [(spec, t) for t in todo],
            scheduler=sched,
            workers=workers,
            on_result=lambda i, r: finished(r[0], r[1]),
        )
    elapsed = time.perf_counter() - t0
    conv = (codes == 0) & (steps == spec.steps) & (dist < spec.conv_tol)
    va, vb = spec.offsets()
    names = model.state_names
    result = Basin(
        steps=steps.reshape(n_a, n_b),
        converged=conv.reshape(n_a, n_b),
        codes=codes.reshape(n_a, n_b),
        distance=dist.reshape(n_a, n_b),
        offsets_a=va,
        offsets_b=vb,
        plane=(names[spec.plane[0]], names[spec.plane[1]]),
        spec=spec,
        reasons=fall_reasons(model),
        model_name=model.name,
        elapsed=elapsed,
        steps_integrated=work,
        tiles_resumed=resumed,
    )
    if out is not None:
        result.save(out)
        shutil.rmtree(d, ignore_errors=True)
        try:
            d.parent.rmdir()  # only when no other run's tiles are left
        except OSError:
            pass
    return result


def check_out(out: str | os.PathLike, spec: BasinSpec | None = None) -> Path:
    """Check the basin file ``out`` before any work: never overwrite a file this did not write.

    Parameters
    ----------
    out : path
        The ``.npz`` to write.
    spec : BasinSpec, optional
        The run's specification: an existing ``out`` must be a basin of this same specification
        (a rerun, which rewrites it with the same result). Without it, an existing ``out`` must at
        least be a readable basin file.

    Returns
    -------
    Path

    Raises
    ------
    ParameterError
        Naming ``--out``: a folder, a missing parent folder, or an existing file that is not a basin
        (of the same specification).
    """
    p = Path(out)
    if p.is_dir():
        raise ParameterError("out", str(out), "a file path (e.g. basin.npz), not a folder")
    if p.suffix.lower() != ".npz":
        raise ParameterError("out", str(out), "a file name ending in .npz (the basin is an npz)")
    if not p.parent.exists():
        raise ParameterError(
            "out", str(out), f"a path in an existing folder ({p.parent} is missing)"
        )
    if p.exists():
        try:
            old = load_basin(p)
        except Exception:  # noqa: BLE001 - any unreadable file is "not a basin"
            raise ParameterError(
                "out",
                str(out),
                "a new file or a basin file of the same run",
                "the file exists and is not a basin: choose another file",
            ) from None
        if spec is not None and old.spec.key() != spec.key():
            raise ParameterError(
                "out",
                str(out),
                "a new file or a basin file of the same run",
                "the file holds a basin of another specification: choose another file",
            ) from None
    return p


__all__ = [
    "Basin",
    "BasinSpec",
    "basin",
    "make_spec",
    "compute_tile",
    "initial_states",
    "load_basin",
    "check_out",
    "parse_plane",
    "parse_grid",
    "parse_span",
    "tile_dir",
]
