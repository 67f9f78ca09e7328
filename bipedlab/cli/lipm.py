"""``bipedlab lipm plan | plot | animate | export``: the 3D-LIPM pattern generator (paper 002)."""

from __future__ import annotations

import math
from pathlib import Path

import typer

from bipedlab._io import check_out_dir, check_out_file
from bipedlab.cli.common import (
    JSON_OPTION,
    lipm_app,
    parse_floats,
    print_json,
    print_table,
)
from bipedlab.cli.robot_profile import PROFILE_OPTION, profile_for
from bipedlab.errors import ParameterError, check_range


@lipm_app.command("plan")
def plan_cmd(
    robot: str = typer.Option(
        "af10", "--robot", help="Robot: af10 (the paper's), op3, t1, or an MJCF/URDF file."
    ),
    step_length: float = typer.Option(None, "--step-length", help="Steady step length 2y, m."),
    step_width: float = typer.Option(None, "--step-width", help="Step width 2x, m."),
    single_support: float = typer.Option(None, "--single-support", help="Single support T_s, s."),
    double_support: float = typer.Option(
        None, "--double-support", help="Double support between steps, s (0: the paper)."
    ),
    com_height: float = typer.Option(None, "--com-height", help="CoM height z_c, m."),
    step_height: float = typer.Option(None, "--step-height", help="Swing-foot lift, m."),
    distance: float = typer.Option(
        None, "--distance", help="Path length to walk, m (default 2.8)."
    ),
    turn: float = typer.Option(0.0, "--turn", help="Total heading change over the walk, deg."),
    goal: str = typer.Option(None, "--goal", help="Walk to x,y,yaw (m, m, deg) instead."),
    rate: float = typer.Option(None, "--rate", help="Sampling rate, Hz."),
    generator: str = typer.Option(
        "lipm",
        "--generator",
        help="lipm (the paper's primitives) or preview (ZMP preview control).",
    ),
    out: Path = typer.Option(None, "--out", help="Write the pattern as CSV here."),
    profile: Path = PROFILE_OPTION,
    json: bool = JSON_OPTION,
) -> None:
    """Plan a walk from standing to standing; options not given take the robot's profile (its gait:
    derived from its model, its built-in profile, --profile)."""
    from bipedlab.cli.robot import resolve_robot
    from bipedlab.lipm.pattern import WalkPattern
    from bipedlab.lipm.preview import plan_with

    turn_deg = check_range("--turn", turn, -720.0, 720.0, unit="deg")
    goal_xyyaw = parse_floats("--goal", goal, 3)
    if goal_xyyaw is not None:
        if distance is not None or turn_deg != 0.0:  # the planner ignores them with a goal
            given = "--distance" if distance is not None else "--turn"
            raise ParameterError(
                f"--goal and {given}", goal, "either --goal or --distance/--turn, not both"
            )
        if math.hypot(goal_xyyaw[0], goal_xyyaw[1]) < 1e-9 and abs(goal_xyyaw[2]) < 1e-9:
            raise ParameterError(
                "--goal", goal, "x,y,yaw away from the start (a non-zero x, y or yaw)"
            )
        goal_xyyaw = [goal_xyyaw[0], goal_xyyaw[1], math.radians(goal_xyyaw[2])]
    if out is not None:
        WalkPattern.check_csv_target(check_out_file("--out", out), "--out")
    model_robot = resolve_robot("--robot", robot)
    bot = profile_for(model_robot, profile).with_gait(model_robot)
    pattern = plan_with(
        generator,
        bot,
        step_length=step_length,
        step_width=step_width,
        single_support=single_support,
        com_height=com_height,
        distance=distance,
        turn=math.radians(turn_deg),
        rate=rate,
        goal=goal_xyyaw,
        double_support=double_support,
        step_height=step_height,
    )
    if out is not None:
        pattern.to_csv(out)
    summary = {
        "robot": bot.name,
        "generator": generator,
        **pattern.summary(),
        "csv": str(out) if out is not None else None,
    }
    if json:
        print_json(summary)
        return
    final = summary["final_pose"]
    rows = [
        ("robot", bot.name, ""),
        ("steps", summary["steps"], ""),
        ("distance", f"{summary['distance']:.4f}", "m"),
        ("duration", f"{pattern.duration:.3f}", "s"),
        ("average speed", f"{summary['average_speed']:.4f}", "m/s"),
        (
            "steps: first / steady / last",
            f"{summary['first_step_length']:.4f} / "
            f"{summary['steady_step_length']:.4f} / {summary['last_step_length']:.4f}",
            "m",
        ),
        ("final pose", f"{final[0]:.4f}, {final[1]:.4f}, {final[2]:.2f}", "m, m, deg"),
        ("final CoM velocity", ", ".join(f"{v:.2e}" for v in pattern.final_com_velocity), "m/s"),
        ("max joint speed", f"{pattern.max_joint_speed:.3f}", "rad/s"),
        ("CoM height", f"{pattern.com_height}", "m"),
        ("samples", f"{pattern.n_samples} at {pattern.rate:g} Hz", ""),
    ]
    if out is not None:
        rows.append(("CSV", str(out), ""))
    print_table("3D-LIPM walk", rows, ("quantity", "value", "unit"))


PATTERN_ROBOT_HELP = (
    "The pattern's robot, a built-in name or its MJCF/URDF file (default: the "
    "robot the CSV names, when that is a built-in one)."
)


def _pattern_robot(pattern, robot: str | None):
    """The robot of ``pattern``: ``--robot`` if given (it must be the CSV's), else the CSV's name."""
    from bipedlab.cli.robot import resolve_robot

    if robot is None:
        try:
            return resolve_robot("--robot", pattern.robot)
        except ParameterError:
            raise ParameterError(
                "--robot",
                None,
                f"the model file of the CSV's robot {pattern.robot!r} (not built in)",
            ) from None
    bot = resolve_robot("--robot", robot)
    if bot.name != pattern.robot:
        raise ParameterError(
            "--robot", robot, f"the CSV's robot, {pattern.robot!r} (not {bot.name!r})"
        )
    return bot


def _load(csv: Path):
    from bipedlab.lipm.pattern import WalkPattern

    try:
        return WalkPattern.from_csv(csv)
    except ParameterError as exc:
        raise ParameterError("CSV", str(csv), exc.valid) from None


@lipm_app.command("plot")
def plot_cmd(
    csv: Path = typer.Argument(..., help="Pattern CSV written by 'lipm plan --out'."),
    out: Path = typer.Option(Path("."), "--out", help="Directory for the PNG files."),
    robot: str = typer.Option(None, "--robot", help=PATTERN_ROBOT_HELP),
    json: bool = JSON_OPTION,
) -> None:
    """Top view (footprints, CoM, ZMP), CoM/ZMP against time and joint angles against time (PNG)."""
    pattern = _load(csv)
    bot = _pattern_robot(pattern, robot)
    check_out_dir("--out", out)
    from bipedlab.viz.lipm_plots import (
        plot_pattern,  # matplotlib only once there is a pattern
    )

    paths = plot_pattern(pattern, out, bot)
    if json:
        print_json({"files": [str(p) for p in paths]})
        return
    print_table("LIPM walk figures", [(p.name, str(p)) for p in paths], ("figure", "file"))


@lipm_app.command("animate")
def animate_cmd(
    csv: Path = typer.Argument(..., help="Pattern CSV written by 'lipm plan --out'."),
    out: Path = typer.Option(Path("walk.gif"), "--out", help="GIF file to write."),
    fps: float = typer.Option(20.0, "--fps", help="Frames per second of walk time (real time)."),
    robot: str = typer.Option(None, "--robot", help=PATTERN_ROBOT_HELP),
    json: bool = JSON_OPTION,
) -> None:
    """A 3D stick figure with feet walking the pattern, as a GIF in real time."""
    fps = check_range("--fps", fps, 1.0, 60.0, unit="frames/s")
    pattern = _load(csv)
    check_out_file("--out", out, (".gif",))
    from bipedlab.viz.lipm_plots import animate_pattern  # matplotlib only once there is a pattern

    path, n_frames = animate_pattern(pattern, out, _pattern_robot(pattern, robot), fps=fps)
    if json:
        print_json({"file": str(path), "frames": n_frames, "fps": fps})
        return
    print_table(
        "LIPM walk animation",
        [("file", str(path)), ("frames", n_frames), ("fps", fps)],
        ("quantity", "value"),
    )


@lipm_app.command("export")
def export_cmd(
    csv: Path = typer.Argument(..., help="Pattern CSV written by 'lipm plan --out'."),
    fmt: str = typer.Option(..., "--format", help="ros2-bag (a bag folder) or joint-table (CSV)."),
    out: Path = typer.Option(..., "--out", help="Bag folder or CSV file to write."),
    robot: str = typer.Option(None, "--robot", help=PATTERN_ROBOT_HELP),
    period: float = typer.Option(0.008, "--period", help="Joint table: servo period, s."),
    units: str = typer.Option(
        "rad", "--units", help="Joint table: rad, deg or ticks (when the profile names a servo)."
    ),
    profile: Path = PROFILE_OPTION,
    json: bool = JSON_OPTION,
) -> None:
    """Export a planned walk for a robot's stack: a ROS 2 bag or a servo-rate joint table.

    The bag holds trajectory_msgs/JointTrajectory, sensor_msgs/JointState and the CoM, ZMP and feet
    as geometry_msgs (layout: bipedlab.export.ros2_bag); the table the joint angles every --period
    seconds with the robot's own joint names and signs (bipedlab.export.joint_table). An existing
    --out is replaced only if bipedlab wrote it.
    """
    pattern = _load(csv)
    servo = None
    if robot is not None or profile is not None or units.strip().lower() == "ticks":
        # ticks need the servo's units, from the robot's profile
        servo = profile_for(_pattern_robot(pattern, robot), profile).export
    from bipedlab.export import check_export, export_walk, planned_series

    fmt = check_export(
        out,
        fmt,
        pattern.robot,
        period=period,
        units=units,
        servo=servo,
        options=("--out", "--format", "--period", "--units"),
    )
    info = export_walk(
        planned_series(pattern),
        out,
        fmt,
        period=period,
        units=units,
        servo=servo,
        option="--out",
    )
    if json:
        print_json(info)
        return
    print_table("Walk export", [(k, v) for k, v in info.items()], ("quantity", "value"))
