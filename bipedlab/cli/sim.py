"""``bipedlab sim walk | speed-study [--commanded] | tune``: MuJoCo physics validation of walks, and gait
search."""

from __future__ import annotations

import math
from pathlib import Path

import typer

from bipedlab._io import check_out_dir
from bipedlab.cli.common import (
    parse_floats,
    parse_range,
    print_json,
    print_table,
    refuse_options,
    sim_app,
)
from bipedlab.cli.robot import resolve_robot
from bipedlab.cli.robot_profile import PROFILE_OPTION, profile_for
from bipedlab.errors import ParameterError, check_range


def _gait_options(
    step_length,
    step_width,
    single_support,
    double_support,
    com_height,
    step_height,
    distance,
    turn_deg,
) -> dict:
    turn_deg = check_range("--turn", turn_deg, -720.0, 720.0, unit="deg")
    return dict(
        step_length=step_length,
        step_width=step_width,
        single_support=single_support,
        double_support=double_support,
        com_height=com_height,
        step_height=step_height,
        distance=distance,
        turn=math.radians(turn_deg),
    )


@sim_app.command("walk")
def walk_cmd(
    robot: str = typer.Option(
        "af10", "--robot", help="Robot: af10, op3, t1, or an MJCF scene file."
    ),
    generator: str = typer.Option(
        "lipm", "--generator", help="Pattern generator: lipm or preview."
    ),
    feedback: bool = typer.Option(
        False,
        "--feedback",
        help="Walk the plan's footsteps with the walking controller (DCM feedback, CoP in the "
        "sole, step adjustment) instead of its joint angles open loop.",
    ),
    distance: float = typer.Option(
        None, "--distance", help="Path length to walk, m (default 2.8)."
    ),
    turn: float = typer.Option(0.0, "--turn", help="Total heading change over the walk, deg."),
    push: str = typer.Option(
        None,
        "--push",
        help="Push NEWTON_SECONDS@TIME[:forward], e.g. 0.3@4: an impulse in N s at TIME s, toward "
        "the robot's left (lateral, the default) or, with :forward, its front.",
    ),
    video: Path = typer.Option(None, "--video", help="Write a video (.gif; .mp4 needs ffmpeg)."),
    step_length: float = typer.Option(None, "--step-length", help="Steady step length, m."),
    step_width: float = typer.Option(None, "--step-width", help="Step width, m."),
    single_support: float = typer.Option(None, "--single-support", help="Single support, s."),
    double_support: float = typer.Option(None, "--double-support", help="Double support, s."),
    com_height: float = typer.Option(None, "--com-height", help="CoM height z_c, m."),
    step_height: float = typer.Option(None, "--step-height", help="Swing-foot lift, m."),
    viewer: bool = typer.Option(False, "--viewer", help="Show the walk live in MuJoCo's viewer."),
    plots: Path = typer.Option(
        None,
        "--plots",
        help="Folder for the figures: measured vs planned, or (on command) the path, the speeds "
        "against the command and the CoP margin.",
    ),
    export: Path = typer.Option(None, "--export", help="Export the walk as measured to this path."),
    export_format: str = typer.Option(
        "ros2-bag", "--export-format", help="--export as ros2-bag (a folder) or joint-table (CSV)."
    ),
    period: float = typer.Option(0.008, "--period", help="Joint table: servo period, s."),
    units: str = typer.Option(
        "rad", "--units", help="Joint table: rad, deg or ticks (when the profile names a servo)."
    ),
    commands: Path = typer.Option(
        None, "--commands", help="Walk on command: CSV rows t, vx, vy, wz (s, m/s, rad/s)."
    ),
    vx: float = typer.Option(None, "--vx", help="Walk on command: forward speed, m/s."),
    vy: float = typer.Option(None, "--vy", help="Walk on command: leftward speed, m/s."),
    wz: float = typer.Option(None, "--wz", help="Walk on command: turn rate, rad/s."),
    duration: float = typer.Option(None, "--duration", help="Walk on command: for this long, s."),
    profile: Path = PROFILE_OPTION,
    json: bool = typer.Option(False, "--json", help="One JSON object on stdout."),
) -> None:
    """Plan a walk and play it on the robot in MuJoCo.

    With --commands or --vx/--vy/--wz/--duration the walking controller walks on command instead
    (bipedlab.sim.command_walk): footsteps replanned every tick from the measured DCM.

    Options not given take the robot's profile (bipedlab.lipm.profile: derived from its model file,
    its built-in profile, --profile). --viewer plays it live at real time (it needs a display);
    --plots writes CoM/capture point, CoP/ZMP, foot placement and joint tracking figures; --export
    writes what MuJoCo measured (bipedlab.export).
    """
    if commands is not None or any(v is not None for v in (vx, vy, wz, duration)):
        planned_only = {  # option: its value, when given
            "--distance": distance,
            "--turn": turn or None,
            "--generator": None if generator == "lipm" else generator,
            "--feedback": feedback or None,
            "--push": push,
            "--video": video,
            "--viewer": viewer or None,
            "--export": export,
            "--step-length": step_length,
            "--step-width": step_width,
            "--single-support": single_support,
            "--double-support": double_support,
            "--com-height": com_height,
            "--step-height": step_height,
        }
        refuse_options(
            planned_only,
            "nothing with --commands or --vx/--vy/--wz/--duration: it belongs to planned walks "
            "(walking on command replans its own steps and balances by itself)",
        )
        _command_walk(robot, commands, vx, vy, wz, duration, plots, profile, json)
        return
    from bipedlab.lipm.preview import plan_with
    from bipedlab.sim import TorsoPush, simulate_walk
    from bipedlab.sim.render import check_video_path

    params = _gait_options(
        step_length,
        step_width,
        single_support,
        double_support,
        com_height,
        step_height,
        distance,
        turn,
    )
    disturbance = TorsoPush.parse(push) if push is not None else None
    if video is not None:
        check_video_path(video)
    if viewer:
        from bipedlab.sim.viewer import check_display

        check_display()
    if plots is not None:
        check_out_dir("--plots", plots)
    model_robot = resolve_robot("--robot", robot)
    prof = profile_for(model_robot, profile)
    bot = prof.with_gait(model_robot)
    if export is not None:
        from bipedlab.export import check_export

        export_format = check_export(
            export,
            export_format,
            bot.name,
            period=period,
            units=units,
            servo=prof.export,
            options=("--export", "--export-format", "--period", "--units"),
        )
    sim = _load_sim_model(bot, robot)
    pattern = plan_with(generator, bot, **params)
    live = None
    if viewer:
        from bipedlab.sim.viewer import LiveViewer

        live = LiveViewer(sim.model)
    try:
        report = simulate_walk(
            pattern,
            bot,
            sim,
            feedback=feedback,
            push=disturbance,
            video=video,
            profile=prof,
            on_tick=live,
        )
    finally:
        if live is not None:
            live.close()
    summary = {
        "generator": generator,
        "profile": prof.source,
        **report.summary(),
        "video": str(video) if video else None,
    }
    if plots is not None:
        from bipedlab.viz.sim_plots import walk_figures

        summary["plots"] = [str(p) for p in walk_figures(report, pattern, plots, bot)]
    if export is not None:
        from bipedlab.export import export_walk, measured_series

        summary["export"] = export_walk(
            measured_series(report, pattern.joint_names),
            export,
            export_format,
            period=period,
            units=units,
            servo=prof.export,
            option="--export",
        )
    if json:
        print_json(summary)
        return
    rows = [
        ("robot", f"{report.robot} ({report.model_source})", ""),
        ("profile", prof.source, ""),
        ("generator / feedback", f"{generator} / {'on' if feedback else 'off'}", ""),
        ("push", report.push or "none", ""),
        (
            "fell",
            "no" if not report.fell else f"yes, at {report.fall_time:.2f} s ({report.fall_reason})",
            "",
        ),
        ("distance (planned)", f"{report.distance:.3f} ({report.planned_distance:.3f})", "m"),
        ("duration / speed", f"{report.duration:.2f} / {report.speed:.3f}", "s / m/s"),
        (
            "lateral drift / forward error",
            f"{report.lateral_drift:+.3f} / {report.forward_error:+.3f}",
            "m",
        ),
        ("heading error", f"{report.heading_error_deg:+.2f}", "deg"),
        ("max torso tilt", f"{report.max_tilt_deg:.2f}", "deg"),
        ("max foot slip", f"{report.max_foot_slip * 1000:.1f}", "mm"),
        (
            "CoP tracking RMS / max",
            f"{report.cop_tracking_rms * 1000:.1f} / {report.cop_tracking_max * 1000:.1f}",
            "mm",
        ),
        (
            "servo torque peak / saturated",
            f"{report.max_torque_ratio:.2f} / {report.saturated_fraction:.0%}",
            "of limit / of time",
        ),
        ("real-time factor", f"{report.real_time_factor:.1f}", "x"),
    ]
    if video is not None:
        rows.append(("video", str(video), ""))
    for path in summary.get("plots", ()):
        rows.append(("figure", path, ""))
    if export is not None:
        rows.append((f"export ({export_format})", str(export), ""))
    print_table("MuJoCo walk", rows, ("quantity", "value", "unit"))


def _command_walk(robot, commands, vx, vy, wz, duration, plots, profile, json) -> None:
    """``sim walk`` on command: a command table or one constant command."""
    from bipedlab.sim.command_walk import constant_command, parse_commands, simulate_command_walk

    if commands is not None:
        if any(v is not None for v in (vx, vy, wz, duration)):
            raise ParameterError(
                "--commands",
                str(commands),
                "either --commands or --vx/--vy/--wz/--duration, not both",
            )
        rows = parse_commands(commands)
    else:
        if duration is None:
            raise ParameterError("--duration", None, "a time > 0 s with --vx/--vy/--wz")
        rows = constant_command(vx or 0.0, vy or 0.0, wz or 0.0, duration)
    bot = resolve_robot("--robot", robot)
    figure = None
    if plots is not None:
        from bipedlab._io import check_out_figure

        check_out_dir("--plots", plots)
        figure = check_out_figure("--plots", plots / f"{bot.name}_command_walk.png", (".png",))
    prof = profile_for(bot, profile)
    report = simulate_command_walk(bot, rows, _load_sim_model(bot, robot), prof)
    summary = {"profile": prof.source, **report.summary()}
    if figure is not None:
        from bipedlab.viz.command_plots import plot_command_walk

        summary["plots"] = [str(plot_command_walk(report, figure, bot))]
    if json:
        print_json(summary)
        return
    rows_out = [
        ("robot", f"{report.robot} ({report.model_source})", ""),
        ("profile", prof.source, ""),
        (
            "fell",
            "no" if not report.fell else f"yes, at {report.fall_time:.2f} s ({report.fall_reason})",
            "",
        ),
        ("final pose", "{:+.3f} {:+.3f} {:+.1f}".format(*report.final_pose), "m m deg"),
        (
            "mean speed / turn rate",
            f"{report.mean_speed:.3f} / {report.turn_rate:+.3f}",
            "m/s / rad/s",
        ),
        ("steps (adjusted)", f"{report.steps} ({report.steps_adjusted})", ""),
        ("min CoP margin", f"{report.min_cop_margin * 1000:.1f}", "mm"),
        ("servo saturated", f"{report.saturated_fraction:.0%}", "of time"),
        ("real-time factor", f"{report.real_time_factor:.1f}", "x"),
        ("controller tick", f"{report.controller_tick * 1e3:.2f}", "ms"),
    ]
    for seg in report.segments:
        err = "-" if seg.tracking_error is None else f"{seg.tracking_error:.0%}"
        rows_out.append(
            (
                f"t = {seg.start:g} s: {seg.command}",
                "{:+.3f} {:+.3f} {:+.3f}".format(*seg.mean_velocity) + f", error {err}",
                "m/s m/s rad/s",
            )
        )
    print_table("MuJoCo walk on command", rows_out, ("quantity", "value", "unit"))
    if figure is not None:
        from bipedlab.cli.common import console

        console.print(f"figure: {summary['plots'][0]}")


def _load_sim_model(bot, typed: str):
    """The robot's MuJoCo model; one that cannot be simulated (no floor, no position servos) names
    ``--robot``."""
    from bipedlab.errors import ModelNotFoundError
    from bipedlab.sim import load_sim_model

    try:
        return load_sim_model(bot)
    except ModelNotFoundError as exc:
        raise ParameterError(
            "--robot",
            typed,
            "a robot whose model MuJoCo can simulate (a scene "
            "with a floor and position servos on the leg joints)",
            str(exc),
        ) from None


@sim_app.command("speed-study")
def speed_study_cmd(
    robot: str = typer.Option(
        "op3", "--robot", help="Robot: af10, op3, t1, or an MJCF scene file."
    ),
    out: Path = typer.Option(..., "--out", help="Folder for the results (JSON) and the figure."),
    commanded: bool = typer.Option(
        False,
        "--commanded",
        help="Study walking on command: the fastest forward, sideways and turning speed each "
        "sustained for --duration, and what limits each (servo speed, torque, ZMP margin, leg "
        "length). Without it: planned walks over step length x single support.",
    ),
    generators: str = typer.Option(
        None, "--generators", help="Planned: comma-separated generators (default lipm,preview)."
    ),
    feedback: bool = typer.Option(
        False,
        "--feedback",
        help="Planned: walk every trial's footsteps with the walking controller's feedback.",
    ),
    step_lengths: str = typer.Option(
        None, "--step-lengths", help="Planned: START:STOP:STEP, m (default: the robot's range)."
    ),
    single_supports: str = typer.Option(
        None,
        "--single-supports",
        help="Planned: START:STOP:STEP, s (default: the robot's range).",
    ),
    distance: float = typer.Option(
        None, "--distance", help="Planned: walk length of each trial, m."
    ),
    axes: str = typer.Option(
        None,
        "--axes",
        help="Commanded: comma-separated forward, sideways, turning (default all three).",
    ),
    speeds: str = typer.Option(
        None,
        "--speeds",
        help="Commanded: speeds tried on every axis given, comma-separated (m/s or rad/s).",
    ),
    duration: float = typer.Option(
        None, "--duration", help="Commanded: how long each command lasts, s (default 10)."
    ),
    profile: Path = PROFILE_OPTION,
    json: bool = typer.Option(False, "--json", help="One JSON object on stdout."),
) -> None:
    """How fast a robot walks in MuJoCo, and what limits it.

    Planned walks (default): step length x single-support time, walked or fell. With --commanded:
    the walking controller on constant commands, per axis. Results are written after every trial
    (atomically); rerunning the same command resumes.
    """
    check_out_dir("--out", out)
    if commanded:
        refuse_options(
            {
                "--generators": generators,
                "--feedback": feedback or None,
                "--step-lengths": step_lengths,
                "--single-supports": single_supports,
                "--distance": distance,
            },
            "nothing with --commanded: it belongs to the planned study",
        )
        _commanded_study(robot, out, axes, speeds, duration, profile, json)
        return
    refuse_options(
        {"--axes": axes, "--speeds": speeds, "--duration": duration},
        "nothing without --commanded: it belongs to the study on command",
    )
    _planned_study(
        robot,
        out,
        generators or "lipm,preview",
        feedback,
        step_lengths,
        single_supports,
        distance,
        profile,
        json,
    )


def _planned_study(
    robot, out, generators, feedback, step_lengths, single_supports, distance, profile, json
):
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeRemainingColumn,
    )

    from bipedlab.cli.common import console, show_progress
    from bipedlab.sim.study import speed_limits

    bot = resolve_robot("--robot", robot)
    prof = profile_for(bot, profile)
    model = _load_sim_model(bot, robot)
    lengths = None if step_lengths is None else parse_range("--step-lengths", step_lengths)
    supports = (
        None if single_supports is None else parse_range("--single-supports", single_supports)
    )
    names = tuple(g.strip() for g in generators.split(",") if g.strip())
    with Progress(
        TextColumn("{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeRemainingColumn(),
        console=console,
        transient=True,
        disable=json or not show_progress(console),
    ) as bar:
        task = bar.add_task("speed study", total=None)

        def progress(done: int, total: int, label: str) -> None:
            bar.update(task, completed=done, total=total, description=label)

        study = speed_limits(
            bot,
            out,
            generators=names,
            feedback=feedback,
            model=model,
            profile=prof,
            step_lengths=lengths,
            single_supports=supports,
            distance=distance,
            progress=progress,
        )
    if json:
        print_json(study.summary())
        return
    rows = [
        (
            g,
            f"{b.speed:.3f}" if b else "-",
            f"{b.step_length:.3f}" if b else "-",
            f"{b.single_support:.2f}" if b else "-",
            study.limit_counts(g),
        )
        for g, b in ((g, study.fastest(g)) for g in study.generators)
    ]
    print_table(
        f"Speed limits of {study.robot}",
        rows,
        (
            "generator",
            "fastest walk, m/s",
            "step length, m",
            "single support, s",
            "failures by cause",
        ),
    )
    console.print(f"results: {study.results_path}\nfigure: {study.figure_path}")


def _commanded_study(robot, out, axes, speeds, duration, profile, json):
    from bipedlab.cli.common import console
    from bipedlab.sim.study import AXES, UNITS, command_limits

    names = AXES if axes is None else tuple(a.strip() for a in axes.split(",") if a.strip())
    for a in names:
        if a not in AXES:
            raise ParameterError("--axes", a, "forward, sideways or turning")
    ladders = None
    if speeds is not None:
        values = tuple(parse_floats("--speeds", speeds))
        for v in values:
            check_range("--speeds", v, -3.0, 3.0)
        ladders = {a: values for a in names}
    duration = 10.0 if duration is None else duration
    check_range("--duration", duration, 1.0, 600.0, unit="s")
    bot = resolve_robot("--robot", robot)
    prof = profile_for(bot, profile)
    model = _load_sim_model(bot, robot)

    def progress(done: int, total: int, label: str) -> None:
        if not json:
            console.print(f"[{done}/{total}] {label}")

    study = command_limits(
        bot,
        out,
        axes=names,
        ladders=ladders,
        duration=duration,
        model=model,
        profile=prof,
        progress=progress,
    )
    summary = study.summary()
    if json:
        print_json(summary)
        return
    rows = []
    for a, s in summary["axes"].items():
        fastest = "-" if s["fastest_sustained"] is None else f"{s['fastest_sustained']:.3f}"
        fail = "-" if s["first_failure_command"] is None else f"{s['first_failure_command']:g}"
        off = "-" if s["levels_off"] is None else f"{s['levels_off'][0]} ({s['levels_off'][1]:.0%})"
        rows.append((a, fastest, fail, s["limit"] or "-", off, UNITS[a]))
    print_table(
        f"Walking on command: limits of {study.robot}",
        rows,
        ("axis", "fastest sustained", "first failure at", "limit", "levels off by", "unit"),
    )
    console.print(f"results: {study.results_path}\nfigure: {study.figure_path}")


@sim_app.command("tune")
def tune_cmd(
    robot: str = typer.Option(
        "op3", "--robot", help="Robot: af10, op3, t1, or an MJCF scene file."
    ),
    objective: str = typer.Option(
        "forward",
        "--objective",
        help="What is maximised: forward, sideways or turn (the speed achieved on a constant "
        "command at the profile's limit) or sequence (tracking of the command sequence).",
    ),
    trials: int = typer.Option(
        ..., "--trials", help="Completed trials the study should hold (a rerun continues to it)."
    ),
    storage: str = typer.Option(
        ...,
        "--storage",
        help="optuna RDB storage: sqlite:///FILE.db, or postgresql://... / mysql://... to share "
        "one study between machines.",
    ),
    study: str = typer.Option(
        None, "--study", help="Study name in the storage (default ROBOT-OBJECTIVE)."
    ),
    workers: int = typer.Option(1, "--workers", help="Processes on this machine."),
    duration: float = typer.Option(
        None, "--duration", help="How long each trial holds its command, s (default 10)."
    ),
    command: float = typer.Option(
        None,
        "--command",
        help="forward/sideways/turn: the command held, m/s or rad/s (default: the profile's limit "
        "on the axis).",
    ),
    pushes: int = typer.Option(
        2, "--pushes", help="Lateral pushes survived in each trial (left and right in turn)."
    ),
    push_impulse: float = typer.Option(0.5, "--push-impulse", help="Each push, N s."),
    max_saturation: float = typer.Option(
        0.2, "--max-saturation", help="Largest share of commanded ticks with a servo saturated."
    ),
    min_cop_margin: float = typer.Option(
        0.0, "--min-cop-margin", help="Smallest CoP margin in single support, m."
    ),
    sampler: str = typer.Option(
        "cmaes", "--sampler", help="cmaes (constraints as a penalty) or tpe (optuna constraints)."
    ),
    params: str = typer.Option(
        None,
        "--params",
        help="Comma-separated parameters to search (e.g. walking.step_time,walking.dcm_gain), or "
        "all (default: the step timing and limits, lift, swing, CoM height, lean, DCM and CoP "
        "gains, servo speed).",
    ),
    seed: int = typer.Option(0, "--seed", help="The sampler's seed."),
    heartbeat: int = typer.Option(
        10,
        "--heartbeat",
        help="Seconds between a running trial's heartbeats; a trial silent for 3 of them (its "
        "process killed) is marked failed and retried.",
    ),
    out: Path = typer.Option(
        None, "--out", help="Write the best profile to this .toml file (sim walk --profile)."
    ),
    plot: Path = typer.Option(
        None, "--plot", help="Write the study's figure (.png, .svg, .pdf)."
    ),
    profile: Path = PROFILE_OPTION,
    json: bool = typer.Option(False, "--json", help="One JSON object on stdout."),
) -> None:
    """Search the robot's walking parameters in MuJoCo (optuna: CMA-ES, or TPE).

    Each trial walks the objective's command for --duration with the trial's profile, then stops;
    its score is the speed achieved (or the sequence's tracking), subject to no fall, standing at
    the end, servo saturation, CoP margin and the pushes. The study lives in --storage: rerun the
    same command to continue it (an interrupted trial is retried), run it in several shells or
    machines to share it. bipedlab.sim.gait_search documents it all.
    """
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    from bipedlab.cli.common import console, err_console, show_progress
    from bipedlab.sim.gait_search import check_options, tune
    from bipedlab.sim.gait_trial import UNITS

    check_options(
        objective=objective, trials=trials, storage=storage, workers=workers, sampler=sampler,
        pushes=pushes, push_impulse=push_impulse, max_saturation=max_saturation,
        min_cop_margin=min_cop_margin, seed=seed, heartbeat=heartbeat, duration=duration,
        command=command, out=out, plot=plot,
    )
    names = None
    if params is not None:
        names = "all" if params.strip() == "all" else [
            p.strip() for p in params.split(",") if p.strip()
        ]
    bot = resolve_robot("--robot", robot)
    prof = profile_for(bot, profile)
    model = _load_sim_model(bot, robot)
    bar_on = not json and show_progress(console)
    with Progress(
        TextColumn("{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        console=console,
        transient=True,
        disable=not bar_on,
    ) as bar:
        task = bar.add_task("gait search", total=trials)

        def progress(done: int, total: int, text: str) -> None:
            if bar_on:
                bar.update(task, completed=done, total=total, description=text)
            else:  # a line a trial; on stderr with --json (stdout holds the JSON)
                (err_console if json else console).print(f"[{done}/{total}] {text}", highlight=False)

        result = tune(
            bot,
            storage,
            objective,
            trials,
            study,
            workers,
            profile=prof,
            model=model,
            duration=duration,
            command=command,
            pushes=pushes,
            push_impulse=push_impulse,
            max_saturation=max_saturation,
            min_cop_margin=min_cop_margin,
            sampler=sampler,
            params=names,
            seed=seed,
            heartbeat=heartbeat,
            out=out,
            plot=plot,
            progress=progress,
        )
    summary = result.summary()
    if json:
        summary.pop("all_trials")
        print_json(summary)
        return
    unit = UNITS[objective]
    best, base = result.best, result.baseline
    rows = [
        ("study", f"{result.study} ({result.storage})", ""),
        ("trials", ", ".join(f"{n} {k.lower()}" for k, n in summary["trials"].items()), ""),
        ("this run", f"{result.ran} trials in {result.elapsed:.0f} s", ""),
    ]
    for label, t in (("the profile", base), ("best", best)):
        if t is None:
            continue
        o = t.outcome
        broken = [k for k, v in o.violations.items() if v > 0]
        rows.append(
            (
                f"{label}: trial {t.number}",
                f"{o.score:+.4f}" + (", feasible" if not broken else ", violates "
                                     + ", ".join(broken)),
                unit,
            )
        )
        rows.append(
            (
                "  saturated / min CoP margin / pushes",
                f"{o.saturated_fraction:.0%} / {o.min_cop_margin * 1000:.1f} mm / "
                f"{o.pushes_survived} of {o.pushes}",
                "",
            )
        )
    if best is not None:
        for p in result.settings.space:
            rows.append((f"  {p.name}", f"{best.values[p.name]:.4g}", p.unit))
    if result.importance:
        top = list(result.importance.items())[:3]
        rows.append(("most important", ", ".join(f"{k} {v:.2f}" for k, v in top), ""))
    print_table(f"Gait search: {bot.name}, {objective}", rows, ("quantity", "value", "unit"))
    if result.out is not None:
        console.print(f"best profile: {result.out}")
    if result.plot is not None:
        console.print(f"figure: {result.plot}")
