"""Gait families tabulated over a grid of slopes, written row by row so a sweep survives being killed.

``sweep(model, slopes, gaits)`` follows each gait family (``"long"``, ``"short"``) from the model's
reference slope (where :func:`~bipedlab.passive.analysis.gaits.scan_gaits` finds it) over the slopes in
increasing order: every row is reached from the previous row's state by
:func:`~bipedlab.passive.analysis.continuation.follow` (pseudo-arclength steps that pass no fold), so a row
depends only on the previous row's stored state and the grid.

**Rows.** One per ``(gait, slope)``: ``gait, slope, exists, period, step_length, speed,
cost_of_transport, max_abs_eigenvalue, stable, retraction, retraction_angle, retraction_duration``,
the state (one column per state name, e.g. ``th1 ... dth3``) and ``note``.

**Absent gaits.** Where a family does not exist (it ended at a fold, fell, or its torso left the upright
range on the way), the row is still written, with ``exists = false``, empty values and the reason in
``note``: every requested pair gets exactly one row, so a finished file is complete and a resumed
sweep knows what is done. Above the reference slope, once a family is absent it stays absent (its
note is carried); below it, each slope is tried again from the reference gait.

**Resume.** With ``out`` the CSV is appended one row at a time (flush and ``fsync`` per row, header
once). Run again with the same file and the finished ``(gait, slope)`` pairs are read back and skipped,
and each family continues from its last finished row's state: because floats are written with
``repr`` (exact round trip) and each row depends only on the row before, the final file is identical
to that of an uninterrupted run. A trailing partial line (a kill during a write) is dropped.
"""

from __future__ import annotations

import csv
import io
import os
from pathlib import Path
from typing import Any, Callable, Iterable, Sequence

import numpy as np

from bipedlab._io import check_out_file
from bipedlab.errors import ConvergenceError, ParameterError
from bipedlab.passive.analysis.continuation import follow
from bipedlab.passive.analysis.gaits import scan_gaits
from bipedlab.passive.analysis.orbits import PeriodicOrbit
from bipedlab.passive.models.base import WalkerModel

GAITS = ("long", "short")
BASE_COLUMNS = (
    "gait",
    "slope",
    "exists",
    "period",
    "step_length",
    "speed",
    "cost_of_transport",
    "max_abs_eigenvalue",
    "stable",
    "retraction",
    "retraction_angle",
    "retraction_duration",
)
_FLOAT_COLUMNS = (
    "slope",
    "period",
    "step_length",
    "speed",
    "cost_of_transport",
    "max_abs_eigenvalue",
    "retraction_angle",
    "retraction_duration",
)
_BOOL_COLUMNS = ("exists", "stable", "retraction")


def columns(model: WalkerModel) -> tuple[str, ...]:
    """CSV header of a sweep of ``model``.

    Parameters
    ----------
    model : WalkerModel

    Returns
    -------
    tuple of str
        :data:`BASE_COLUMNS`, then the model's state names, then ``"note"``.
    """
    return BASE_COLUMNS + tuple(model.state_names) + ("note",)


def parse_gaits(gait: str | Sequence[str]) -> tuple[str, ...]:
    """The gait families a sweep asks for.

    Parameters
    ----------
    gait : str or sequence of str
        ``"long"``, ``"short"``, ``"both"``, or a sequence of the first two.

    Returns
    -------
    tuple of str
        Family names, without repeats, in the order given.

    Raises
    ------
    ParameterError
        Any other name (naming ``--gait``).
    """
    if isinstance(gait, str):
        if gait == "both":
            return GAITS
        gait = (gait,)
    out = tuple(dict.fromkeys(gait))
    if not out or any(g not in GAITS for g in out):
        raise ParameterError(
            "gait", gait if isinstance(gait, str) else ",".join(gait), "'long', 'short' or 'both'"
        )
    return out


def _row(
    gait: str, slope: float, p: PeriodicOrbit | None, note: str, names: Sequence[str]
) -> dict[str, Any]:
    if p is None:
        row: dict[str, Any] = {"gait": gait, "slope": float(slope), "exists": False}
        row.update({k: None for k in BASE_COLUMNS[3:]})
        row["state"] = None
    else:
        row = {
            "gait": gait,
            "slope": float(slope),
            "exists": True,
            "period": p.period,
            "step_length": p.step_length,
            "speed": p.speed,
            "cost_of_transport": p.cost_of_transport,
            "max_abs_eigenvalue": p.max_abs_eigenvalue,
            "stable": p.stable,
            "retraction": p.retraction.present,
            "retraction_angle": p.retraction.angle,
            "retraction_duration": p.retraction.duration,
            "state": [float(v) for v in p.state],
        }
    row["state_names"] = list(names)
    row["note"] = note
    return {k: row[k] for k in BASE_COLUMNS + ("state", "state_names", "note")}


def _format(v: Any) -> str:
    if v is None:
        return ""
    if isinstance(v, (bool, np.bool_)):
        return "true" if v else "false"
    if isinstance(v, (float, np.floating)):
        return repr(float(v))
    return str(v)


def _csv_line(row: dict[str, Any], cols: Sequence[str]) -> str:
    names = row["state_names"]
    flat = dict(row)
    state = row.get("state")
    for i, n in enumerate(names):
        flat[n] = None if state is None else state[i]
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerow([_format(flat.get(c)) for c in cols])
    return buf.getvalue()


def _parse(rec: dict[str, str], names: Sequence[str]) -> dict[str, Any]:
    row: dict[str, Any] = {"gait": rec["gait"]}
    for c in _FLOAT_COLUMNS:
        row[c] = float(rec[c]) if rec[c] != "" else None
    for c in _BOOL_COLUMNS:
        row[c] = None if rec[c] == "" else rec[c] == "true"
    row["state"] = [float(rec[n]) for n in names] if row["exists"] else None
    row["state_names"] = list(names)
    row["note"] = rec["note"]
    return {k: row[k] for k in BASE_COLUMNS + ("state", "state_names", "note")}


def read_sweep(path: str | os.PathLike, model: WalkerModel) -> list[dict[str, Any]]:
    """Rows of a sweep CSV (a trailing partial line, left by an interrupted run, is ignored).

    Parameters
    ----------
    path : path-like
        The CSV written by :func:`sweep`.
    model : WalkerModel
        The walker it was written for (its header is checked).

    Returns
    -------
    list of dict
        One dict per row: ``gait``, ``slope`` (rad), ``exists``, the gait's numbers (period s, step
        length m, speed m/s, ...; None where it does not exist), ``state`` (rad, rad/s, or None),
        ``state_names`` and ``note``.

    Raises
    ------
    ParameterError
        Another header, or a row that cannot be parsed (naming ``--out``).
    """
    path = Path(path)
    text = path.read_text()
    if text and not text.endswith("\n"):
        text = text[: text.rfind("\n") + 1]
    if not text:
        return []
    cols = columns(model)
    reader = csv.DictReader(io.StringIO(text))
    if tuple(reader.fieldnames or ()) != cols:
        raise ParameterError(
            "out",
            str(path),
            f"a sweep CSV of the {model.name} walker with header {','.join(cols)}",
            "the file exists with another header: choose another file",
        )
    out = []
    for rec in reader:
        try:
            out.append(_parse(rec, model.state_names))
        except (KeyError, ValueError, TypeError):
            raise ParameterError(
                "out", str(path), "a readable sweep CSV", f"row {len(out) + 1} cannot be parsed"
            ) from None
    return out


def _open_for_append(path: Path, cols: Sequence[str]):
    """Open ``path`` for appending rows; drop a trailing partial line; write the header if new."""
    check_out_file("out", path)
    try:
        if path.exists():
            with open(path, "rb+") as fh:
                data = fh.read()
                if data and not data.endswith(b"\n"):
                    fh.truncate(data.rfind(b"\n") + 1)
        fh = open(path, "a", newline="")
    except OSError as exc:
        raise ParameterError(
            "out", str(path), "a writable file path", exc.strerror or str(exc)
        ) from None
    if fh.tell() == 0:
        fh.write(",".join(cols) + "\n")
        _sync(fh)
    return fh


def _sync(fh) -> None:
    fh.flush()
    os.fsync(fh.fileno())


def _matches(a: float, b: float) -> bool:
    return abs(a - b) <= 1e-9 * max(1.0, abs(a), abs(b))


def sweep(
    model: WalkerModel,
    slopes: Iterable[float],
    gaits: str | Sequence[str] = GAITS,
    out: str | os.PathLike | None = None,
    progress: Callable[[dict[str, Any], int, int], None] | None = None,
    *,
    starts: dict[str, np.ndarray] | None = None,
    backend: str | None = None,
    max_slope_step: float = 0.005,
) -> list[dict[str, Any]]:
    """Tabulate the gait families of ``model`` over ``slopes`` (rad).

    Parameters
    ----------
    slopes : iterable of float
        Slopes (rad), each inside the model's slope range; sorted and de-duplicated.
    gaits : "long", "short", "both" or a sequence of family names
    out : path, optional
        CSV written row by row; an existing file is resumed (see the module docstring).
    progress : callable(row, done, total), optional
        Called after every row (also for rows read back from ``out``).
    starts : dict family -> state, optional
        Fixed points at ``model.reference_slope`` to start from, skipping the gait scan.

    Returns
    -------
    list of dict
        One row per ``(gait, slope)``, gait-major, slopes increasing; absent gaits have
        ``exists = False``, ``None`` values and a ``note``.
    """
    gaits = parse_gaits(gaits)
    grid = check_slopes(model, slopes)
    names = model.state_names
    cols = columns(model)
    path = check_out_file("out", out) if out is not None else None
    done: dict[tuple[str, float], dict[str, Any]] = {}
    if path is not None and path.exists():
        for r in read_sweep(path, model):
            for s in grid:
                if _matches(r["slope"], s):
                    done[(r["gait"], s)] = r
    fh = _open_for_append(path, cols) if path is not None else None
    total = len(gaits) * len(grid)
    rows: list[dict[str, Any]] = []
    s_ref = float(model.reference_slope)
    ref_states: dict[str, np.ndarray | None] = {}

    def reference(g: str) -> np.ndarray | None:
        if g not in ref_states:
            if starts and g in starts:
                ref_states[g] = np.asarray(starts[g], dtype=float)
            else:
                scan = scan_gaits(model, s_ref, backend=backend)
                ref_states["long"] = scan[-1].state if scan else None
                ref_states["short"] = scan[0].state if len(scan) >= 2 else None
        return ref_states[g]

    try:
        for g in gaits:
            last: dict[str, Any] | None = None
            for s in grid:
                row = done.get((g, s))
                if row is None:
                    row = _compute(
                        model, g, s, last, reference, s_ref, names, backend, max_slope_step
                    )
                    if fh is not None:
                        fh.write(_csv_line(row, cols))
                        _sync(fh)
                rows.append(row)
                last = row
                if progress is not None:
                    progress(row, len(rows), total)
    finally:
        if fh is not None:
            fh.close()
    return rows


def check_slopes(model: WalkerModel, slopes: Iterable[float]) -> list[float]:
    """Sorted distinct slopes, each inside the model's slope range.

    Values are rounded to 12 decimals, so ``0.05 + 2 * 0.005`` is the row ``0.06``.

    Parameters
    ----------
    model : WalkerModel
    slopes : iterable of float
        rad.

    Returns
    -------
    list of float

    Raises
    ------
    ParameterError
        No slope, or one outside ``model.slope_range`` (naming ``--slopes``).
    """
    vals = [round(float(s), 12) for s in slopes]
    lo, hi = model.slope_range
    bad = [s for s in vals if not lo < s < hi]
    if not vals or bad:
        raise ParameterError(
            "slopes",
            vals[:3] + (["..."] if len(vals) > 3 else []),
            f"at least one slope, each with {lo} < slope < {hi} rad"
            + (f" (got {bad[0]:g})" if bad else ""),
        )
    return sorted(set(vals))


def _compute(model, g, s, last, reference, s_ref, names, backend, max_slope_step) -> dict[str, Any]:
    if last is not None and last["exists"]:
        x_from, s_from = np.array(last["state"]), float(last["slope"])
    elif last is not None and last["slope"] >= s_ref:
        return _row(g, s, None, last["note"], names)  # ended going up: stays absent
    else:
        x_from = reference(g)
        if x_from is None:
            return _row(
                g,
                s,
                None,
                f"the gait scan found no {g} gait at the reference slope {s_ref:g} rad",
                names,
            )
        s_from = s_ref
    try:
        p = follow(model, x_from, s_from, s, backend=backend, max_slope_step=max_slope_step)
    except ConvergenceError as exc:
        return _row(g, s, None, _one_line(str(exc)), names)
    if not p.upright:
        return _row(g, s, None, "the fixed point's torso is not upright", names)
    return _row(g, s, p, "", names)


def _one_line(text: str) -> str:
    return " ".join(text.split())


def rows_to_arrays(rows: Sequence[dict[str, Any]], gait: str) -> dict[str, np.ndarray]:
    """The existing rows of one gait as arrays, for plotting.

    Parameters
    ----------
    rows : sequence of dict
        From :func:`sweep` or :func:`read_sweep`.
    gait : str
        ``"long"`` or ``"short"``.

    Returns
    -------
    dict of str to ndarray
        ``slope`` (rad), ``period`` (s), ``step_length`` (m), ``speed`` (m/s),
        ``cost_of_transport``, ``max_abs_eigenvalue``, ``retraction_angle`` (rad),
        ``retraction_duration`` (s), ``state`` (n, n_x) and ``retraction`` (bool), over the rows
        where the gait exists.
    """
    sel = [r for r in rows if r["gait"] == gait and r["exists"]]
    out = {k: np.array([r[k] for r in sel], dtype=float) for k in _FLOAT_COLUMNS}
    n_x = len(sel[0]["state"]) if sel else 0
    out["state"] = np.array([r["state"] for r in sel], dtype=float).reshape(len(sel), n_x)
    out["retraction"] = np.array([r["retraction"] for r in sel], dtype=bool)
    return out


__all__ = [
    "sweep",
    "read_sweep",
    "check_slopes",
    "columns",
    "parse_gaits",
    "rows_to_arrays",
    "GAITS",
    "BASE_COLUMNS",
]
