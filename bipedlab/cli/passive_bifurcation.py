"""``bipedlab passive bifurcation``: the period-doubling route to chaos of a walker, as a figure."""

from __future__ import annotations

import math
from pathlib import Path

import typer
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

from bipedlab._io import check_out_figure, check_out_file
from bipedlab.cli.common import (
    JSON_OPTION,
    PARAM_OPTION,
    err_console,
    load_model,
    model_option,
    parse_range,
    passive_app,
    print_json,
    print_table,
    show_progress,
)
from bipedlab.errors import ParameterError

FIGURE_SUFFIXES = (".png", ".pdf", ".svg")


def _check_out(out: str) -> Path:
    if Path(out).suffix.lower() not in FIGURE_SUFFIXES:
        raise ParameterError("--out", out, f"a figure file ending in {', '.join(FIGURE_SUFFIXES)}")
    return check_out_figure("--out", out, FIGURE_SUFFIXES)


@passive_app.command("bifurcation")
def bifurcation_cmd(
    model: str = model_option("compass"),
    param: list[str] = PARAM_OPTION,
    slopes: str = typer.Option(
        None,
        "--slopes",
        help="START:STOP:STEP slope grid, rad (default: the walker spec's cascade_slopes).",
    ),
    out: str = typer.Option("bifurcation.png", "--out", help="Figure file (.png, .pdf or .svg)."),
    quantity: str = typer.Option(
        "period", "--quantity", help="Plotted: period, step_length or stance."
    ),
    transient: int = typer.Option(
        None, "--transient", help="Steps discarded at each slope (>= 0; default 300)."
    ),
    keep: int = typer.Option(
        None, "--keep", help="Steps kept and plotted at each slope (>= 1; default 64)."
    ),
    max_period: int = typer.Option(
        4, "--max-period", help="Continue the branches of period 1, 2, ... up to this one."
    ),
    branches: bool = typer.Option(
        True,
        "--branches/--no-branches",
        help="Continue the periodic branches and locate the flips.",
    ),
    checkpoint: str = typer.Option(
        None, "--checkpoint", help="Resume file for the long walks (default: OUT.walks.npz)."
    ),
    degrees: bool = typer.Option(False, "--degrees", help="Slope axis of the figure in degrees."),
    json: bool = JSON_OPTION,
    quiet: bool = typer.Option(False, "--quiet", help="No progress bar."),
) -> None:
    """Bifurcation diagram over slope: long walks (transients discarded) with the period-1, 2, 4...
    branches continued over them and their flips located to 1e-7 rad."""
    from bipedlab.passive.analysis import bifurcation as bif
    from bipedlab.viz.passive_analysis import plot_bifurcation

    m = load_model(model, param)
    grid = None if slopes is None else parse_range("--slopes", slopes)
    if quantity not in bif.QUANTITIES:
        raise ParameterError("--quantity", quantity, f"one of {', '.join(bif.QUANTITIES)}")
    path = _check_out(out)
    ck = (
        check_out_file("--checkpoint", checkpoint, (".npz",))
        if checkpoint
        else path.with_name(path.name + ".walks.npz")
    )
    steps = {"n_transient": transient, "n_keep": keep}
    bar = Progress(
        TextColumn("{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        console=err_console,
        transient=True,
        disable=quiet or not show_progress(),
    )
    with bar:
        task = bar.add_task("period-1 gait", total=None)
        cascade, diagram = bif.bifurcation_diagram(
            m,
            grid,
            max_period=max_period,
            branches=branches,
            checkpoint=ck,
            progress=lambda msg, done, total: bar.update(
                task, description=msg, completed=done or 0, total=total
            ),
            **{k: v for k, v in steps.items() if v is not None},
        )
        bar.update(task, description="drawing")
        plot_bifurcation(
            diagram, cascade, path, quantity=quantity, slope_unit="deg" if degrees else "rad"
        )

    distinct = diagram.distinct_values("period")
    fallen = diagram.slopes[diagram.fell]
    result = {
        "model": m.name,
        "out": str(path),
        "checkpoint": str(ck),
        "quantity": quantity,
        "slopes": {
            "start": float(diagram.slopes[0]),
            "stop": float(diagram.slopes[-1]),
            "n": int(diagram.slopes.size),
        },
        "n_transient": diagram.n_transient,
        "n_keep": diagram.n_keep,
        "flips": [f.to_dict() for f in cascade.flips] if cascade else [],
        "branches": [b.to_dict() for b in cascade.branches] if cascade else [],
        "attractor": {
            "distinct_periods": distinct.tolist(),
            "fallen_slopes": fallen.tolist(),
            "first_fall": float(fallen[0]) if fallen.size else None,
        },
    }
    if json:
        print_json(result)
        return
    rows = [
        (
            f"flip {f['period']} -> {2 * f['period']}",
            f"{f['slope']:.8f} rad",
            f"{f['slope_deg']:.5f} deg",
        )
        for f in result["flips"]
    ]
    for b in result["branches"]:
        st = b["stable_slopes"]
        rows.append(
            (
                f"period-{b['period']} branch",
                f"{b['slope_range'][0]:.5f} .. {b['slope_range'][1]:.5f} rad ({b['end']})",
                "stable " + (f"{st[0]:.5f} .. {st[1]:.5f}" if st else "nowhere"),
            )
        )
    rows.append(
        (
            "walks fall from",
            "-" if not fallen.size else f"{fallen[0]:.5f} rad",
            "-" if not fallen.size else f"{math.degrees(fallen[0]):.4f} deg",
        )
    )
    rows.append(("figure", str(path), ""))
    print_table(f"Bifurcation diagram of the {m.name} walker", rows, ("", "slope", ""))
