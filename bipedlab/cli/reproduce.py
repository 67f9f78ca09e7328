"""``bipedlab reproduce``: the report of both papers (what ``make demo`` runs)."""

from __future__ import annotations

import typer
from rich.progress import Progress, SpinnerColumn, TextColumn, TimeElapsedColumn

from bipedlab._io import check_out_dir
from bipedlab.cli.common import app, console, err_console, print_json, show_progress
from bipedlab.report import section_names


@app.command("reproduce")
def reproduce_cmd(
    out: str = typer.Option("out", help="Output folder (report.html, CSV, JSON, figures)."),
    quick: bool = typer.Option(
        False,
        help=f"The quick report: {', '.join(section_names(quick=True))} (the sections that take "
        "seconds), each in its short form (fewer slopes and steps, shorter walks, PNG figures "
        "only); the others are listed as skipped.",
    ),
    section: list[str] = typer.Option(
        None,
        "--section",
        metavar="NAME",
        help=f"Run only this section (repeatable; with --quick in its short form): "
        f"{', '.join(section_names())}.",
    ),
    jobs: int = typer.Option(
        None,
        "--jobs",
        metavar="N",
        help="Worker processes for the independent sections (1: all in this one; default: the "
        "free cores).",
    ),
    timings: bool = typer.Option(
        False, "--timings", help="Print each section's time (seconds) on stderr at the end."
    ),
    json: bool = typer.Option(False, "--json", help="Print the paper-vs-bipedlab rows as JSON."),
) -> None:
    """Reproduce both papers: tables (printed vs ours), figures, animations, report.html.

    Independent sections run in parallel processes (--jobs); the report is the same either way.
    """
    from bipedlab.report import reproduce

    check_out_dir("--out", out)
    with Progress(
        SpinnerColumn(),
        TextColumn("{task.description}"),
        TimeElapsedColumn(),
        console=console,
        transient=True,
        disable=json or not show_progress(console),
    ) as bar:
        task = bar.add_task("starting", total=None)
        path, sections = reproduce(
            out,
            quick=quick,
            progress=lambda s: bar.update(task, description=s),
            sections=section or None,
            jobs=jobs,
        )
    if timings:
        _print_timings(path.parent / "timings.json")
    if json:
        print_json(
            {
                sec.title: {
                    t.name: [[r.quantity, r.printed, r.ours, r.difference] for r in t.rows]
                    for t in sec.tables
                }
                for sec in sections
            }
        )
        return
    from rich.table import Table

    for sec in sections:
        if sec.skipped:
            console.print(f"[yellow]{sec.title}: skipped ({sec.skipped})[/yellow]")
            continue
        for t in sec.tables:
            table = Table(title=t.title)
            for h in ("quantity", "paper", "bipedlab", "difference", "unit", "ok"):
                table.add_column(h, justify="right" if h != "quantity" else "left")
            for r in t.rows:
                paper, ours = r.cells()  # a printed number as printed, ours to its decimals
                table.add_row(
                    r.quantity,
                    paper,
                    ours,
                    "—" if r.difference is None else f"{r.difference:+.2e}",
                    r.unit,
                    "" if r.ok is None else ("yes" if r.ok else "NO"),
                )
            console.print(table)
    console.print(f"report written to {path}")


def _print_timings(timings_file) -> None:
    """Each section's wall and CPU seconds (by its ``--section`` name), their sums and the wall
    time, from the run's ``timings.json``; on stderr, since stdout may be JSON."""
    import json as json_module

    from rich.table import Table

    run = json_module.loads(timings_file.read_text())
    seconds, cpu = run["sections"], run["cpu"]
    total = sum(seconds.values()) or 1.0
    table = Table(title=f"Section times ({run['jobs']} process{'es' if run['jobs'] > 1 else ''})")
    for h in ("section", "seconds", "share", "CPU seconds"):
        table.add_column(h, justify="left" if h == "section" else "right")
    for name, t in sorted(seconds.items(), key=lambda kv: -kv[1]):
        table.add_row(name, f"{t:.1f}", f"{t / total:.0%}", f"{cpu[name]:.1f}")
    table.add_row("sum of the sections", f"{total:.1f}", "", f"{sum(cpu.values()):.1f}")
    table.add_row("wall time", f"{run['total']:.1f}", "", "")
    err_console.print(table)
