"""``bipedlab passive mujoco``: the passive gait walked in MuJoCo, the stabilizer in the loop."""

from __future__ import annotations

from pathlib import Path

import typer
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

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
    passive_app,
    print_json,
    print_table,
    show_progress,
)
from bipedlab.errors import ParameterError

FIGURE_SUFFIXES = (".png", ".svg", ".pdf")


@passive_app.command("mujoco")
def mujoco_cmd(
    model: str = typer.Option(
        "torso",
        "--model",
        help="Passive walker with a MuJoCo model: torso or compass (any --param values).",
    ),
    param: list[str] = PARAM_OPTION,
    slope: float = SLOPE_OPTION,
    steps: int = typer.Option(
        100, "--steps", help="Heel strikes to walk, 1 to 1000 (100 take ~40 s)."
    ),
    controller: str = controller_option(),
    poles: str = POLES_OPTION,
    gain: str = GAIN_OPTION,
    q: str = Q_OPTION,
    r: float = R_OPTION,
    gait: str = GAIT_OPTION,
    video: Path = typer.Option(
        None, "--video", help="Write a video of the walk (.gif; .mp4 needs ffmpeg)."
    ),
    out: Path = typer.Option(
        None,
        "--out",
        help="Write the figure of MuJoCo against the hybrid model (.png, .svg or .pdf).",
    ),
    quiet: bool = typer.Option(False, "--quiet", help="No progress bar."),
    json: bool = JSON_OPTION,
) -> None:
    """Walk the passive gait in MuJoCo (torso walker, compass gait): its own contact instead of the
    hybrid model's plastic impact and pinned foot, started on the gait, the step-to-step stabilizer
    fed the state MuJoCo measures at each heel strike. Reports the period and step length against the
    hybrid model's, how plastic MuJoCo's impact was and how far the stance foot slipped, or the fall.
    """
    from bipedlab.sim.passive_mjcf import planar_biped
    from bipedlab.sim.passive_walker import walk_in_mujoco

    m = load_model(model, param)
    try:  # a walker without a MuJoCo model, or parameters it cannot take, before anything else
        planar_biped(m)
    except ParameterError as exc:
        if exc.name == "model":
            raise
        raise ParameterError(f"--param {exc.name}", exc.value, exc.valid) from None
    if out is not None:
        check_out_figure("--out", out, FIGURE_SUFFIXES)
    design = controller_design(m, controller, poles, gain, q, r)
    bar = Progress(
        TextColumn("{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        console=err_console,
        transient=True,
        disable=quiet or json or not show_progress(),
    )
    with bar:
        task = bar.add_task("steps in MuJoCo", total=steps)
        walk = walk_in_mujoco(
            m,
            slope,
            steps,
            gait=gait,
            video=video,
            progress=lambda i, n: bar.update(task, completed=i, total=n),
            **design,
        )
    figure = None
    if out is not None:
        from bipedlab.viz.passive_mujoco_plots import plot_mujoco_walk

        figure = str(plot_mujoco_walk(walk, out))
    if json:
        print_json(walk.to_dict() | {"figure": figure})
        return
    s = walk.summary()
    lu, tu = m.length_unit, m.time_unit
    rows = [
        ("steps walked", f"{s['steps_walked']} of {s['steps_requested']}", ""),
        ("period", f"{s['period']:.5f} {tu}", f"{s['gait_period']:.5f} {tu}"),
        (
            "period error (mean; largest step)",
            f"{100 * s['period_error']:+.3f} %; {100 * s['max_step_time_error']:.3f} %",
            "",
        ),
        ("step length", f"{s['step_length']:.5f} {lu}", f"{s['gait_step_length']:.5f} {lu}"),
        (
            "step length error (mean; largest step)",
            f"{100 * s['step_length_error']:+.3f} %; {100 * s['max_step_length_error']:.3f} %",
            "",
        ),
        ("largest |torque|", f"{s['max_torque']:.4f} N m", "0 on the gait"),
        ("last state - gait (largest entry)", f"{s['final_state_error']:.2e}", ""),
        ("impact vs plastic map (largest rate error)", f"{s['max_impact_error']:.2e} rad/s", ""),
        ("impact duration (largest)", f"{1e6 * s['max_impact_duration']:.1f} us", "0"),
        ("stance foot slip (largest)", f"{1e6 * s['max_slip']:.2f} um", "0"),
        ("real-time factor", f"{s['real_time_factor']:.2f}", ""),
    ]
    print_table(
        f"{m.name} walker in MuJoCo on slope {walk.slope:g} rad ({walk.controller})",
        rows,
        ("quantity", "MuJoCo", "hybrid model"),
    )
    if walk.fell:
        print(
            f"fell after {walk.steps_walked} steps: {walk.fall_reason} at t = "
            f"{walk.fall_time:.3f} {tu} into the step"
        )
    c = s["contact"]
    print(
        f"MuJoCo: {c['integrator']} at {c['timestep']:.3g} s, contact a pure damper "
        f"(solref {c['solref'][0]:g} {c['solref'][1]:.4g}, solimp {' '.join(map(str, c['solimp']))}),"
        f" friction {c['friction']:g} ({c['cone']}, impratio {c['impratio']:g}), foot radius "
        f"{c['foot_radius']:.1e} m; heel strikes in steps of {c['impact_timestep']:.1e} s"
    )
    if figure:
        print(f"figure: {figure}")
    if walk.video:
        print(f"video: {walk.video}")
    elif video is not None:
        print(f"no video: {walk.video_skipped}")
