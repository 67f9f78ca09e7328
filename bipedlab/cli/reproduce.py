"""``bipedlab reproduce``: the report of both papers (what ``make demo`` runs)."""

from __future__ import annotations

import typer
from rich.progress import Progress, SpinnerColumn, TextColumn, TimeElapsedColumn

from bipedlab._io import check_out_dir
from bipedlab.cli.common import app, console, print_json, show_progress


@app.command("reproduce")
def reproduce_cmd(
    out: str = typer.Option("out", help="Output folder (report.html, CSV, JSON, figures)."),
    quick: bool = typer.Option(False, help="Fewer slopes and steps: a fast smoke run."),
    json: bool = typer.Option(False, "--json", help="Print the paper-vs-bipedlab rows as JSON."),
) -> None:
    """Reproduce both papers: tables (printed vs ours), figures, animations, report.html."""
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
            out, quick=quick, progress=lambda s: bar.update(task, description=s)
        )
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
