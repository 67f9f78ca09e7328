"""``bipedlab robot profile``: what a robot walks with, as a file; and ``--profile`` for every walk."""

from __future__ import annotations

from pathlib import Path

import typer

from bipedlab.cli.common import JSON_OPTION, print_json, print_table
from bipedlab.cli.robot import resolve_robot, robot_app

PROFILE_OPTION = typer.Option(
    None,
    "--profile",
    help="A robot profile file (TOML; `bipedlab robot profile ROBOT --out F` writes one), or the "
    "name of one shipped with bipedlab (op3-forward, op3-turn, op3-side): what the robot walks "
    "with, over the rules and its built-in profile.",
)


def profile_for(bot, path):
    """The robot's profile with ``--profile`` read over it (errors name ``--profile``)."""
    from bipedlab.lipm.profile import robot_profile

    return robot_profile(bot, path)


@robot_app.command("profile")
def profile_cmd(
    robot: str = typer.Argument(..., help="af10, op3, t1, or an MJCF/URDF file."),
    out: Path = typer.Option(
        None, "--out", help="Write the profile to this .toml file (default: print it)."
    ),
    profile: Path = PROFILE_OPTION,
    json: bool = JSON_OPTION,
) -> None:
    """Everything the robot walks with: the planned gait, the walking controller's parameters and
    command limits, the servo settings and the export units, from bipedlab's rules over its model
    (and its built-in profile, and --profile). Edit the file and pass it back with --profile to
    any command that walks."""
    bot = resolve_robot("ROBOT", robot)
    prof = profile_for(bot, profile)
    text = prof.to_toml(out, "--out")
    if json:
        print_json({"robot": bot.name, "source": prof.source, "file": out, **prof.to_dict()})
        return
    if out is None:
        typer.echo(text, nl=False)
        return
    w, g = prof.walking, prof.gait
    rows = [
        ("robot", f"{bot.name} ({bot.source})", ""),
        ("profile", prof.source, ""),
        ("gait: step, width, z_c", f"{g.step_length}, {g.step_width}, {g.com_height}", "m"),
        ("gait: single / double support", f"{g.single_support} / {g.double_support}", "s"),
        ("walking: step time", f"{w.step_time}", "s"),
        ("walking: max forward, backward, sideways", ", ".join(map(str, w.max_speed[:3])), "m/s"),
        ("walking: max turn", f"{w.max_speed[3]}", "rad/s"),
        (
            "servos: speed share, feedforward, clip",
            f"{prof.servos.speed_share}, {prof.servos.feedforward}, {prof.servos.torque_clip}",
            "",
        ),
        ("export", prof.export.model if prof.export else "rad, deg", ""),
        ("file", str(out), ""),
    ]
    print_table(f"Profile of {bot.name}", rows, ("quantity", "value", "unit"))
