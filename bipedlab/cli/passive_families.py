"""``bipedlab passive sweep``, ``families``, ``figures`` and ``animate``: gait families over the slope."""

from __future__ import annotations

import typer
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

from bipedlab._io import check_out_dir, check_out_file
from bipedlab.cli.common import (
    JSON_OPTION,
    PARAM_OPTION,
    SLOPE_OPTION,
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

FAMILY_SLOPES_HELP = (
    "Range START:STOP:STEP in rad, around the walker's reference slope; STEP is the largest "
    "slope step (default: the walker spec's family_slopes, else 0.005..0.3 inside its slope "
    "range)."
)


def _progress(disable: bool = False) -> Progress:
    return Progress(
        TextColumn("{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        console=err_console,
        transient=True,
        disable=disable or not show_progress(),
    )


def _family_slopes(m, slopes: str | None) -> dict:
    """``--slopes START:STOP:STEP`` as :func:`~bipedlab.passive.analysis.gaits.model_families`'
    keywords, checked before any work: the range, and STEP as the largest slope step of the
    continuation (none given: the library's defaults)."""
    from bipedlab.passive.analysis.gaits import family_slope_range

    if slopes is None:
        return {}
    parse_range("--slopes", slopes)
    lo, hi, step = (float(p) for p in slopes.split(":"))
    return {"slope_range": family_slope_range(m, (lo, hi)), "max_slope_step": step}


def _families(m, slopes: dict, gaits: tuple[str, ...], progress_bar: Progress, task) -> dict:
    from bipedlab.passive.analysis.gaits import model_families

    def cb(direction, s, n):
        progress_bar.update(
            task, description=f"continuing ({direction}) at slope {s:.4f} rad", advance=1
        )

    progress_bar.update(task, description=f"gait scan at {m.reference_slope:g} rad")
    return model_families(m, gaits=gaits, progress=cb, **slopes)


@passive_app.command("sweep")
def sweep_cmd(
    slopes: str = typer.Option(
        ..., "--slopes", help="Slopes START:STOP:STEP in rad, e.g. 0.01:0.15:0.01."
    ),
    gait: str = typer.Option("both", "--gait", help="long, short or both."),
    out: str = typer.Option(
        None, "--out", help="CSV written row by row; an existing one is resumed."
    ),
    model: str = model_option(),
    param: list[str] = PARAM_OPTION,
    json: bool = JSON_OPTION,
) -> None:
    """Tabulate the gait families over slopes (period, step, speed, COT, max |eigenvalue|, retraction).

    One row per (gait, slope); where a family does not exist the row says so (exists = false, reason in
    note). With --out, an interrupted sweep resumes where it stopped when run again.
    """
    from bipedlab.passive.analysis.sweeps import check_slopes, parse_gaits, sweep

    grid = parse_range("--slopes", slopes)
    gaits = parse_gaits(gait)
    m = load_model(model, param)
    check_slopes(m, grid)
    if out is not None:
        check_out_file("--out", out)
    with _progress() as bar:
        task = bar.add_task("sweep", total=len(gaits) * len(grid))

        def cb(row, done, total):
            bar.update(
                task, completed=done, description=f"{row['gait']} gait at {row['slope']:.4f} rad"
            )

        rows = sweep(m, grid, gaits, out=out, progress=cb)
    if json:
        print_json({"gaits": rows})
        return
    table = []
    for r in rows:
        if r["exists"]:
            table.append(
                (
                    r["gait"],
                    f"{r['slope']:.4f}",
                    f"{r['period']:.5f}",
                    f"{r['step_length']:.5f}",
                    f"{r['speed']:.5f}",
                    f"{r['cost_of_transport']:.5f}",
                    f"{r['max_abs_eigenvalue']:.4g}",
                    "yes" if r["retraction"] else "no",
                )
            )
        else:
            table.append((r["gait"], f"{r['slope']:.4f}", "absent", "", "", "", "", r["note"][:60]))
    print_table(
        f"gait families of the {m.name} walker",
        table,
        (
            "gait",
            "slope (rad)",
            "period (s)",
            "step (m)",
            "speed (m/s)",
            "COT",
            "max |lambda|",
            "retraction",
        ),
    )
    if out:
        err_console.print(f"rows in {out}", markup=False, highlight=False)


@passive_app.command("families")
def families_cmd(
    slopes: str = typer.Option(
        None,
        "--slopes",
        help=FAMILY_SLOPES_HELP,
    ),
    gait: str = typer.Option("both", "--gait", help="long, short or both."),
    model: str = model_option(),
    param: list[str] = PARAM_OPTION,
    json: bool = JSON_OPTION,
) -> None:
    """Continue the gait families over a slope range: bifurcations, ends, and the paper's claims."""
    from bipedlab.passive.analysis.continuation import summarize_families
    from bipedlab.passive.analysis.sweeps import parse_gaits

    gaits = parse_gaits(gait)
    m = load_model(model, param)
    rng = _family_slopes(m, slopes)
    with _progress() as bar:
        task = bar.add_task("families", total=None)
        fams = _families(m, rng, gaits, bar, task)
    summary = summarize_families(fams)
    if json:
        print_json(
            {"summary": summary.to_dict(), "families": {k: f.to_dict() for k, f in fams.items()}}
        )
        return
    print(summary.text)


@passive_app.command("figures")
def figures_cmd(
    out: str = typer.Option(..., "--out", help="Output folder for the PNG and SVG files."),
    slopes: str = typer.Option(None, "--slopes", help=FAMILY_SLOPES_HELP),
    model: str = model_option(),
    param: list[str] = PARAM_OPTION,
    json: bool = JSON_OPTION,
) -> None:
    """The paper's Figs. 2-7 plus eigenvalues and retraction vs slope, both gait families."""
    from bipedlab.viz.passive_plots import make_figures

    m = load_model(model, param)
    rng = _family_slopes(m, slopes)
    check_out_dir("--out", out)
    with _progress() as bar:
        task = bar.add_task("figures", total=None)
        fams = _families(m, rng, ("long", "short"), bar, task)
        paths = make_figures(
            m, out, fams, progress=lambda s: bar.update(task, description=f"drawing {s}")
        )
    if json:
        print_json({"files": [str(p) for p in paths]})
        return
    for p in paths:
        print(p)


@passive_app.command("animate")
def animate_cmd(
    slope: float = SLOPE_OPTION,
    gait: str = typer.Option("long", "--gait", help="long or short."),
    steps: int = typer.Option(6, "--steps", help="Number of steps (>= 1)."),
    out: str = typer.Option(
        "walk.gif", "--out", help="walk.gif (pillow) or walk.mp4 (needs ffmpeg)."
    ),
    fps: float = typer.Option(
        25.0, "--fps", help="Frames per second of simulated time (real-time pacing)."
    ),
    simulate: bool = typer.Option(
        False,
        "--simulate",
        help="Integrate step after step instead of repeating "
        "the periodic step (the passive gaits are unstable: the walk drifts).",
    ),
    model: str = model_option(),
    param: list[str] = PARAM_OPTION,
    json: bool = JSON_OPTION,
) -> None:
    """Animate a gait to scale in the world frame (feet advance down the slope), in real time."""
    from bipedlab.passive.analysis.gaits import find_gait
    from bipedlab.viz.passive_animation import animate_walk, check_output, frame_interval

    m = load_model(model, param)
    if gait not in ("long", "short"):
        raise ParameterError("--gait", gait, "'long' or 'short'")
    if steps < 1:
        raise ParameterError("--steps", steps, "an integer >= 1")
    slope = m.check_slope(slope)
    frame_interval(fps)
    check_output(out)
    with _progress() as bar:
        task = bar.add_task(f"finding the {gait} gait", total=None)
        p = find_gait(m, slope, gait=gait)
        bar.update(task, description="drawing frames")
        info = animate_walk(
            m,
            p.state,
            slope,
            steps,
            out,
            fps=fps,
            mode="simulate" if simulate else "periodic",
            title=f"{gait} gait of the {m.name} walker, slope {slope:g} rad, {steps} steps",
            progress=lambda i, n: bar.update(task, completed=i, total=n),
        )
    d = info.to_dict() | {
        "slope": slope,
        "gait": gait,
        "steps": steps,
        "period": p.period,
        "step_length": p.step_length,
    }
    if json:
        print_json(d)
        return
    print(
        f"{info.frames} frames every {info.dt:.2f} s ({info.duration:.2f} s) written to {info.path}"
    )
