"""``bipedlab reproduce``: every number the two papers print beside bipedlab's, as one HTML report.

The report is a list of sections; each section function computes its numbers with the public API and
returns a :class:`Section` (paper-vs-ours tables, figures, raw data). A section whose optional
dependency is missing is reported as skipped with the reason, never silently dropped. Everything is
written under ``out/``: ``report.html`` (self-contained, images embedded), one CSV per table and
``report.json`` with all raw values. Files are written atomically.
"""

from __future__ import annotations

import base64
import csv
import html
import io
import json
import os
import time
from dataclasses import dataclass, field
from decimal import Decimal
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np

from bipedlab._io import atomic_write, write_json
from bipedlab.errors import OptionalDependencyError, ParameterError


@dataclass(frozen=True)
class Row:
    """One compared number: a quantity as the paper prints it beside ours.

    Attributes
    ----------
    quantity : str
        What is compared, in words.
    printed : str or float or None
        The paper's text of the number (a ``str``, shown exactly as printed, and ``ours`` shown with
        as many decimals), or a target value that no paper prints (a float), or None.
    ours : float
        Our value, in ``unit``.
    unit : str
        The unit of both numbers (``""``: dimensionless).
    tolerance : float or None
        The agreement asked for, when there is one, in ``unit``.
    """

    quantity: str
    printed: str | float | None
    ours: float
    unit: str = ""
    tolerance: float | None = None

    @property
    def printed_value(self) -> float | None:
        """The printed number as a float (exact decimal to nearest float), or None."""
        if self.printed is None:
            return None
        return (
            float(Decimal(self.printed)) if isinstance(self.printed, str) else float(self.printed)
        )

    @property
    def difference(self) -> float | None:
        """``ours - printed``, or None."""
        p = self.printed_value
        return None if p is None else self.ours - p

    @property
    def ok(self) -> bool | None:
        """Within ``tolerance`` of the printed value (None when either is missing)."""
        p = self.printed_value
        if p is None or self.tolerance is None:
            return None
        return abs(self.ours - p) <= self.tolerance

    def cells(self) -> tuple[str, str]:
        """The ``(paper, ours)`` cells as shown.

        Returns
        -------
        (str, str)
            A printed text exactly, ours to as many decimals; otherwise both to 6 significant digits
            (``"—"`` for a missing value).
        """
        if isinstance(self.printed, str):
            d = len(self.printed.split(".")[1]) if "." in self.printed else 0
            return self.printed, f"{self.ours:.{d}f}"
        return _fmt(self.printed_value, 6), _fmt(self.ours, 6)


@dataclass(frozen=True)
class Table:
    """One table of the report: compared rows under a title.

    Attributes
    ----------
    name : str
        Identifier: the HTML ``id`` and the CSV file ``<name>.csv``.
    title : str
        The caption.
    rows : tuple of Row
    """

    name: str
    title: str
    rows: tuple[Row, ...]


@dataclass
class Section:
    """One section of the report, as a section function returns it.

    Attributes
    ----------
    title : str
    text : str
        A paragraph: what was computed and how.
    tables : list of Table
    figures : list of (str, pathlib.Path)
        Caption and image file (PNG, GIF, SVG or JPEG), embedded in the HTML.
    data : dict
        Raw values for ``report.json``.
    skipped : str
        Why the section was skipped (an optional dependency or model file missing), else ``""``.
    seconds, cpu_seconds : float
        The wall time it took and the CPU time of the process that ran it (set by
        :func:`reproduce`; not written into the report's data). On a machine that other work keeps
        busy the CPU time is what the section would take on a free core.
    """

    title: str
    text: str = ""
    tables: list[Table] = field(default_factory=list)
    figures: list[tuple[str, Path]] = field(default_factory=list)  # (caption, PNG or GIF path)
    data: dict[str, Any] = field(default_factory=dict)
    skipped: str = ""
    seconds: float = 0.0
    cpu_seconds: float = 0.0


# ------------------------------------------------------------------------------------------------
# Sections


def passive_gait_section(out: Path, quick: bool) -> Section:
    """Paper 000, section 2.1 and 3: the typical gait at slope 0.05 and its eigenvalues.

    Parameters
    ----------
    out : pathlib.Path
        The report's folder (for figures; this section writes none).
    quick : bool
        A fast smoke run (this section is the same either way).

    Returns
    -------
    Section
    """
    from bipedlab.passive import paper000 as P
    from bipedlab.passive.analysis import find_gait
    from bipedlab.passive.models import TorsoWalker

    model = TorsoWalker()
    g = find_gait(model, P.SLOPE, gait="long")
    s = find_gait(model, P.SLOPE, gait="short")
    rows = [
        Row(f"{n}*", p, float(v), "rad" if i < 3 else "rad/s", 2e-5)
        for i, (n, p, v) in enumerate(zip(model.state_names, P.STATE_TEXT, g.state))
    ]
    rows += [
        Row("period", P.PERIOD_TEXT, g.period, "s", 5e-4),
        Row("step length", P.STEP_LENGTH_TEXT, g.step_length, "m", 5e-4),
    ]
    ours = list(g.eigenvalues)
    for k, ((re_text, im_text), pe) in enumerate(zip(P.EIGENVALUES_TEXT, P.EIGENVALUES)):
        e = ours.pop(int(np.argmin([abs(e - pe) for e in ours])))
        if pe.imag:
            rows.append(Row(f"eigenvalue {k + 1} (re)", re_text, float(e.real), "", 1e-4))
            rows.append(Row(f"eigenvalue {k + 1} (im)", im_text, float(e.imag), "", 1e-4))
        else:
            rows.append(
                Row(f"eigenvalue {k + 1}", re_text, float(e.real), "", 1e-4 * max(1, abs(pe)))
            )
    short_rows = (
        Row("short gait: period", None, s.period, "s"),
        Row("short gait: step length", None, s.step_length, "m"),
        Row("short gait: max |eigenvalue|", None, s.max_abs_eigenvalue),
        Row("long gait: retraction angle", None, g.retraction.angle, "rad"),
        Row("short gait: retraction angle", None, s.retraction.angle, "rad"),
        Row("cost of transport (= sin 0.05)", None, g.cost_of_transport),
    )
    return Section(
        "Passive walking with a torso: the typical gait (paper 000, slope 0.05 rad)",
        text=(
            "Long-period gait found without a guess (seed scan at the reference slope, then Newton "
            "on the section th1 + th2 = 2 gamma to |S(x) - x| < 1e-10); eigenvalues of A = dS/dx from "
            "the variational equations (exact up to the integration tolerance). Each printed number "
            "is shown as the paper prints it, ours to the same decimals. Both gaits unstable, as the "
            "paper says."
        ),
        tables=[
            Table("passive_gait", "Typical gait: paper vs bipedlab", tuple(rows)),
            Table(
                "passive_short_gait",
                "The second (short-period) gait, not printed in the paper",
                short_rows,
            ),
        ],
        data={"long": g.to_dict(), "short": s.to_dict()},
    )


SectionFunction = Callable[[Path, bool], Section]


@dataclass(frozen=True)
class SectionSpec:
    """A registered section: its function and how the runner treats it.

    Attributes
    ----------
    function : callable(out, quick) -> Section
        Module-level (a worker process imports it by name).
    name : str
        Its short name (the function's name less ``_section``): what ``sections=`` and
        ``bipedlab reproduce --section`` select.
    in_quick : bool
        Part of the ``quick`` report (the sections that take seconds in their short form).
    cost : float
        Its rough time in seconds on a free core, for scheduling only (longest first) until a
        previous run in the same folder measured it.
    """

    function: SectionFunction
    name: str
    in_quick: bool = True
    cost: float = 1.0

    @property
    def title(self) -> str:
        """The first line of the function's docstring (shown while it runs)."""
        return (self.function.__doc__ or self.name).strip().splitlines()[0]


SECTIONS: list[SectionSpec] = [
    SectionSpec(passive_gait_section, "passive_gait", in_quick=True, cost=1.0)
]


def register_section(
    fn: SectionFunction | None = None, *, in_quick: bool = True, cost: float = 1.0
) -> Any:
    """Add a section to the report (used by the modules that own each part).

    Used bare (``@register_section``) or with options (``@register_section(in_quick=False)``).

    Parameters
    ----------
    fn : callable(out, quick) -> Section
        A module-level function, registered once, in import order (the report's order).
    in_quick : bool
        Part of the ``quick`` report (keep it to sections that take seconds in their short form).
    cost : float
        Rough seconds it takes on a free core (scheduling only; see :class:`SectionSpec`).

    Returns
    -------
    callable
        ``fn`` itself (a decorator), or a decorator when ``fn`` is omitted.
    """

    def add(f: SectionFunction) -> SectionFunction:
        if all(spec.function is not f for spec in SECTIONS):
            name = f.__name__.removesuffix("_section")
            SECTIONS.append(SectionSpec(f, name, in_quick, cost))
        return f

    return add if fn is None else add(fn)


def section_names(quick: bool = False) -> list[str]:
    """The registered sections' names, in the report's order (``quick``: those of the quick report)."""
    _load_sections()
    return [s.name for s in SECTIONS if s.in_quick or not quick]


# ------------------------------------------------------------------------------------------------
# Output


def _fmt(v: float | None, digits: int = 6) -> str:
    """``digits`` significant digits; differences (digits < 4) in scientific notation."""
    if v is None:
        return "—"
    return f"{v:.{digits - 1}e}" if digits < 4 else f"{v:.{digits}g}"


def _table_html(t: Table) -> str:
    head = (
        "<tr>"
        + "".join(
            f"<th>{h}</th>"
            for h in ("quantity", "paper", "bipedlab", "difference", "unit", "agrees")
        )
        + "</tr>"
    )
    body = []
    for r in t.rows:
        ok = "" if r.ok is None else ("✔" if r.ok else "✘")
        cls = "" if r.ok is None else (' class="ok"' if r.ok else ' class="bad"')
        paper, ours = r.cells()
        body.append(
            f"<tr{cls}><td>{html.escape(r.quantity)}</td><td>{html.escape(paper)}</td>"
            f"<td>{html.escape(ours)}</td><td>{_fmt(r.difference, 3)}</td><td>{html.escape(r.unit)}</td>"
            f"<td>{ok}</td></tr>"
        )
    return (
        f'<table id="{html.escape(t.name)}" class="paper-table"><caption>{html.escape(t.title)}</caption>'
        f"{head}{''.join(body)}</table>"
    )


def _image_html(caption: str, path: Path) -> str:
    mime = {"png": "image/png", "gif": "image/gif", "svg": "image/svg+xml", "jpg": "image/jpeg"}[
        path.suffix.lstrip(".").lower()
    ]
    data = base64.b64encode(path.read_bytes()).decode()
    return (
        f'<figure><img alt="{html.escape(caption)}" src="data:{mime};base64,{data}">'
        f"<figcaption>{html.escape(caption)}</figcaption></figure>"
    )


CSS = """body{font-family:system-ui,sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;color:#222}
table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #ccc;padding:3px 8px;text-align:right}
td:first-child,th:first-child{text-align:left}caption{font-weight:bold;text-align:left;padding:4px 0}
tr.ok td:last-child{color:#080}tr.bad td:last-child{color:#b00;font-weight:bold}
img{max-width:min(100%,820px);border:1px solid #eee}figure{margin:1em 0}.skipped{color:#a60}"""


def write_report(sections: list[Section], out: Path, elapsed: float) -> Path:
    """Write ``report.html`` (self-contained), one CSV per table and ``report.json``, atomically.

    Parameters
    ----------
    sections : list of Section
    out : pathlib.Path
        The folder.
    elapsed : float
        Seconds the sections took (shown in the report).

    Returns
    -------
    pathlib.Path
        ``out / "report.html"``.
    """
    parts = [
        f"<!doctype html><html><head><meta charset='utf-8'><title>bipedlab: the papers reproduced"
        f"</title><style>{CSS}</style></head><body><h1>bipedlab: the two papers reproduced</h1>"
        f"<p>Generated in {elapsed:.1f} s. Each table puts the value printed in the paper beside "
        f"bipedlab's; 'agrees' checks the tolerance the project promises.</p>"
    ]
    raw: dict[str, Any] = {}
    for sec in sections:
        parts.append(f"<section><h2>{html.escape(sec.title)}</h2>")
        if sec.skipped:
            parts.append(f'<p class="skipped">Skipped: {html.escape(sec.skipped)}</p></section>')
            raw[sec.title] = {"skipped": sec.skipped}
            continue
        if sec.text:
            parts.append(f"<p>{html.escape(sec.text)}</p>")
        for t in sec.tables:
            parts.append(_table_html(t))
            buf = io.StringIO()
            w = csv.writer(buf)
            w.writerow(["quantity", "paper", "bipedlab", "difference", "unit", "agrees"])
            for r in t.rows:
                w.writerow([r.quantity, r.printed, repr(r.ours), r.difference, r.unit, r.ok])
            atomic_write(out / f"{t.name}.csv", buf.getvalue())
        for caption, path in sec.figures:
            parts.append(_image_html(caption, path))
        parts.append("</section>")
        raw[sec.title] = {
            "tables": {
                t.name: [r.__dict__ | {"difference": r.difference, "ok": r.ok} for r in t.rows]
                for t in sec.tables
            },
            "data": sec.data,
        }
    # lets a headless browser check that every image decoded (tests/test_report.py reads it)
    parts.append(
        "<script>window.addEventListener('load',function(){var im=document.images,n=0;"
        "for(var i=0;i<im.length;i++){if(im[i].complete&&im[i].naturalWidth>0)n++;}"
        "document.body.setAttribute('data-images-loaded',n+'/'+im.length);});</script>"
    )
    parts.append("</body></html>")

    write_json(out / "report.json", raw)
    path = out / "report.html"
    atomic_write(path, "".join(parts))
    return path


def reproduce(
    out: str | Path = "out",
    quick: bool = False,
    progress: Callable[[str], None] | None = None,
    *,
    sections: Sequence[str] | None = None,
    jobs: int | None = None,
) -> tuple[Path, list[Section]]:
    """Run the sections and write the report.

    Independent sections run in parallel worker processes (``jobs``), longest first; the report is
    assembled in the registered order, so it is the same whatever ``jobs`` is.

    Parameters
    ----------
    out : path-like
        Output folder (created): ``report.html``, CSV tables, ``report.json``, ``figures/``, and
        ``timings.json`` (each section's wall and CPU seconds; the next run reads them to start the
        longest first).
    quick : bool
        The short form of each section (fewer slopes, steps and shorter walks, PNG figures only) and,
        unless ``sections`` is given, only the sections registered ``in_quick``
        (:func:`section_names` ``(quick=True)``); the others are listed as skipped. What the tests
        run.
    progress : callable(str), optional
        Called with what is running whenever that changes.
    sections : sequence of str, optional
        Run these sections (by name, :func:`section_names`), whether ``quick`` or not; the others
        are listed as skipped.
    jobs : int, optional
        Worker processes (1: every section in this process). Default: the free cores
        (:func:`free_cores`), at most one per section.

    Returns
    -------
    (pathlib.Path, list of Section)
        The report's path and the sections in the report's order, each with its ``seconds``; a
        section whose optional dependency is missing, or that was not selected, is returned as
        skipped, with the reason.

    Raises
    ------
    ParameterError
        For an unknown section name or ``jobs`` below 1.
    """
    out = Path(out)
    t0 = time.perf_counter()
    _load_sections()
    known = [spec.name for spec in SECTIONS]
    for name in sections or ():
        if name not in known:
            raise ParameterError("sections", name, "one of " + ", ".join(known))
    if jobs is not None and (isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1):
        raise ParameterError("jobs", jobs, "an integer >= 1")
    out.mkdir(parents=True, exist_ok=True)
    chosen = [
        spec
        for spec in SECTIONS
        if (spec.name in sections if sections is not None else spec.in_quick or not quick)
    ]
    costs = _previous_timings(out)
    order = sorted(chosen, key=lambda spec: -costs.get(spec.name, spec.cost))
    n_jobs = min(jobs or free_cores(), len(order)) or 1
    done: dict[str, Section] = {}
    if n_jobs == 1:
        for i, spec in enumerate(chosen):
            if progress:
                progress(f"[{i + 1}/{len(chosen)}] {spec.title}")
            done[spec.name] = _run_section(spec.function, out, quick)
    else:
        _run_parallel(order, out, quick, n_jobs, progress, done)
    result = []
    for spec in SECTIONS:
        if spec.name in done:
            result.append(done[spec.name])
        else:
            why = "not in the quick report (run without --quick)"
            if sections is not None:
                why = "not selected (--section)"
            result.append(Section(spec.title, skipped=why))
    elapsed = time.perf_counter() - t0
    write_json(
        out / "timings.json",
        {
            "total": elapsed,
            "jobs": n_jobs,
            "sections": {spec.name: done[spec.name].seconds for spec in chosen},
            "cpu": {spec.name: done[spec.name].cpu_seconds for spec in chosen},
        },
    )
    return write_report(result, out, elapsed), result


def free_cores() -> int:
    """The cores this process may use less those other processes keep busy right now (at least 1).

    Busy: the runnable tasks in ``/proc/loadavg`` other than this one, the least of a few samples
    over 40 ms (a momentary one does not count). Where ``/proc/loadavg`` is absent, every usable core.

    Returns
    -------
    int
    """
    try:
        usable = len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        usable = os.cpu_count() or 1
    try:
        busy = []
        for _ in range(5):
            with open("/proc/loadavg") as f:
                busy.append(int(f.read().split()[3].split("/")[0]) - 1)
            time.sleep(0.01)
    except OSError:
        return usable
    return max(1, usable - min(busy))


def _run_section(fn: SectionFunction, out: Path, quick: bool) -> Section:
    """Run one section (in this process or a worker), timed; a missing optional package skips it."""
    t, cpu = time.perf_counter(), time.process_time()
    try:
        sec = fn(out, quick)
    except ImportError as exc:
        # Only a missing optional package skips a section; a broken import inside bipedlab is a
        # bug and must fail the report, not hide as "optional dependency missing".
        missing = getattr(exc, "name", None) or ""
        optional = isinstance(exc, OptionalDependencyError) or (
            isinstance(exc, ModuleNotFoundError) and not missing.startswith("bipedlab")
        )
        if not optional:
            raise
        title = (fn.__doc__ or fn.__name__).strip().splitlines()[0]
        sec = Section(title, skipped=f"optional dependency missing: {exc}")
    sec.seconds, sec.cpu_seconds = time.perf_counter() - t, time.process_time() - cpu
    return sec


def _run_parallel(
    order: list[SectionSpec],
    out: Path,
    quick: bool,
    n_jobs: int,
    progress: Callable[[str], None] | None,
    done: dict[str, Section],
) -> None:
    """Run ``order`` (longest first) on ``n_jobs`` worker processes, filling ``done`` by name.

    The workers are fresh interpreters (spawn), not forks of this one: a fork of a process whose
    threads (heyoka's, BLAS's, a GUI's) hold a lock can hang. On an error or an interruption the
    workers still running are terminated (their files are written atomically: none is left half
    written), and the exception goes on.
    """
    import multiprocessing
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait

    before = set(multiprocessing.active_children())
    pool = ProcessPoolExecutor(n_jobs, mp_context=multiprocessing.get_context("spawn"))
    try:
        running = {pool.submit(_run_section, spec.function, out, quick): spec for spec in order}
        while running:
            if progress:
                left = ", ".join(spec.name for spec in order if spec.name not in done)
                progress(f"[{len(done)}/{len(order)} done on {n_jobs} processes] left: {left}")
            finished, _ = wait(running, return_when=FIRST_COMPLETED)
            for future in finished:
                done[running.pop(future).name] = future.result()
    except BaseException:
        pool.shutdown(wait=False, cancel_futures=True)
        for worker in set(multiprocessing.active_children()) - before:
            worker.terminate()
        raise
    pool.shutdown()


def _previous_timings(out: Path) -> dict[str, float]:
    """Each section's CPU seconds in the last run into ``out`` (``timings.json``), or nothing."""
    try:
        with open(out / "timings.json") as f:
            got = json.load(f)["cpu"]
        return {str(k): float(v) for k, v in got.items()}
    except (OSError, ValueError, KeyError, TypeError, AttributeError):
        return {}


def _load_sections() -> None:
    """Import the modules that register report sections (those present in this install)."""
    import importlib

    for name in ("bipedlab.report_sections",):
        try:
            importlib.import_module(name)
        except ModuleNotFoundError as exc:
            if exc.name != name:
                raise
