"""``bipedlab passive basin``: the basin of attraction of a gait, passive or stabilized."""

from __future__ import annotations

import typer

from bipedlab._io import check_out_figure
from bipedlab.cli.common import (
    GAIN_OPTION,
    GAIT_OPTION,
    JSON_OPTION,
    PARAM_OPTION,
    POLES_OPTION,
    Q_OPTION,
    R_OPTION,
    SLOPE_OPTION,
    controller_design,
    controller_option,
    err_console,
    load_model,
    model_option,
    passive_app,
    print_json,
    print_table,
    show_progress,
)

FIGURE_SUFFIXES = (".png", ".pdf", ".svg")


@passive_app.command("basin")
def basin_cmd(
    slope: float = SLOPE_OPTION,
    gait: str = GAIT_OPTION,
    model: str = model_option(),
    param: list[str] = PARAM_OPTION,
    controller: str = controller_option(),
    poles: str = POLES_OPTION,
    gain: str = GAIN_OPTION,
    q: str = Q_OPTION,
    r: float = R_OPTION,
    plane: str = typer.Option(
        None,
        "--plane",
        help="The two state coordinates perturbed, "
        "e.g. th3,dth3 or th1,dth1 (th2 then keeps the start on the section). "
        "Default: the walker spec's basin_plane (th3,dth3 for the torso walker, else its first "
        "coordinate and rate).",
    ),
    span: str = typer.Option(
        "0.01,0.1",
        "--span",
        help="Perturbation half-widths a,b (grid over "
        "[-a, a] x [-b, b]) or ranges a0,a1,b0,b1, in the coordinates' units.",
    ),
    grid: str = typer.Option("41x41", "--grid", help="Grid points NxM along the two coordinates."),
    steps: int = typer.Option(50, "--steps", help="Steps walked from each grid point."),
    out: str = typer.Option(
        "basin.npz",
        "--out",
        help="Result (.npz); finished tiles are kept in "
        "OUT.tiles/ until it is written, so an interrupted run resumes.",
    ),
    plot: str = typer.Option(None, "--plot", help="Also draw the basin to this PNG."),
    scheduler: str = typer.Option(
        None,
        "--scheduler",
        help="tcp://HOST:PORT of a dask.distributed scheduler, or threads/processes (Dask local); "
        "default: this machine, --workers processes.",
    ),
    workers: int = typer.Option(
        None,
        "--workers",
        help="Processes on this machine, each walking whole tiles (default: one per core for a "
        "grid of more than one tile, else 1: this process).",
    ),
    conv_tol: float = typer.Option(
        1e-6, "--conv-tol", help="Converged: all steps walked and max |x_N - x*| below this."
    ),
    rtol: float = typer.Option(1e-9, "--rtol", help="Integration tolerance (rtol = atol)."),
    tile: int = typer.Option(
        1024, "--tile", help="Grid points per tile (the unit saved and scheduled)."
    ),
    json: bool = JSON_OPTION,
) -> None:
    """Basin of attraction: steps survived and convergence from a grid of perturbed gait states."""
    import bipedlab.passive.analysis.basins as B
    from bipedlab.passive.analysis.distributed import check_workers, cores, parse_scheduler
    from bipedlab.passive.control import stabilize
    from bipedlab.viz.passive_analysis import plot_basin

    m = load_model(model, param)
    design = controller_design(m, controller, poles, gain, q, r)
    # everything the user typed is checked before the (slow) gait search
    B.parse_plane(m, plane)
    B.parse_grid(grid)
    B.parse_span(span)
    parse_scheduler(scheduler)
    if workers is not None:
        check_workers(workers)
    spec = B.make_spec(
        m,
        slope,
        m.section_point(slope),
        plane=plane,
        span=span,
        grid=grid,
        steps=steps,
        conv_tol=conv_tol,
        rtol=rtol,
        tile_size=tile,
    )
    if workers is None:  # a pool's start-up (a second or two) is not worth it for one tile
        workers = cores() if spec.n_tiles > 1 else 1
    B.check_out(out)
    if plot is not None:
        check_out_figure("--plot", plot, FIGURE_SUFFIXES)

    st = stabilize(m, slope, gait=gait, **design)
    x_star, method = st.x_star, st.method
    L = None if method == "none" else st.L.ravel()
    u_star = st.u_star if m.n_u else None
    spec_kw = dict(
        plane=plane,
        span=span,
        grid=grid,
        steps=steps,
        gain=L,
        u_star=u_star,
        conv_tol=conv_tol,
        rtol=rtol,
        tile_size=tile,
    )
    res = _run(m, slope, x_star, out, scheduler, workers, spec_kw, quiet=json)
    summary = res.summary() | {
        "out": out,
        "controller": method,
        "gait": gait,
        "gain": None if L is None else [float(v) for v in L],
    }
    if plot is not None:
        plot_basin(
            res,
            plot,
            m,
            title=f"Basin of the {gait} gait of the {m.name} walker, slope {slope:g} rad",
        )
        summary["plot"] = plot
    if json:
        print_json(summary)
        return
    rows = [
        ("grid", f"{res.spec.grid[0]} x {res.spec.grid[1]} = {res.steps.size} points"),
        (
            "plane",
            f"{res.plane[0]} in [{res.spec.range_a[0]:g}, {res.spec.range_a[1]:g}], "
            f"{res.plane[1]} in [{res.spec.range_b[0]:g}, {res.spec.range_b[1]:g}]",
        ),
        ("controller", method),
        ("steps per point", str(steps)),
        ("converged", f"{summary['converged']} ({100 * summary['converged_fraction']:.1f} %)"),
        ("walked every step", str(summary["survived_all"])),
        ("mean steps survived", f"{summary['mean_steps_survived']:.2f}"),
    ]
    rows += [(f"fell: {r}", str(n)) for r, n in summary["falls"].items()]
    rows += [
        (
            "time",
            f"{res.elapsed:.2f} s ({res.steps_per_second:,.0f} steps/s)"
            + (f", {res.tiles_resumed} tiles resumed" if res.tiles_resumed else ""),
        ),
        ("saved", out + (f", {plot}" if plot else "")),
    ]
    print_table(
        f"Basin of the {gait} gait of the {m.name} walker on slope {slope:g} rad",
        rows,
        ("quantity", "value"),
    )


def _run(m, slope, x_star, out, scheduler, workers, spec_kw, quiet: bool):
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    from bipedlab.passive.analysis.basins import basin

    with Progress(
        TextColumn("basin tiles"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        TimeRemainingColumn(),
        console=err_console,
        transient=True,
        disable=quiet or not show_progress(),
    ) as progress:
        task = progress.add_task("tiles", total=None)

        def on_tile(done: int, total: int) -> None:
            progress.update(task, completed=done, total=total)

        return basin(
            m,
            slope,
            x_star,
            out=out,
            scheduler=scheduler,
            workers=workers,
            on_tile=on_tile,
            **spec_kw,
        )
