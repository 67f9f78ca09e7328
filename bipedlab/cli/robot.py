"""``bipedlab robot inspect | urdf``: what bipedlab reads from a robot's model file, and its URDF."""

from __future__ import annotations

from pathlib import Path

import typer

from bipedlab._io import check_in_file, check_out_file
from bipedlab.cli.common import JSON_OPTION, app, print_json, print_table
from bipedlab.errors import ModelNotFoundError, ParameterError

robot_app = typer.Typer(
    help="3D robots read from their model files (MJCF/URDF).", no_args_is_help=True
)
app.add_typer(robot_app, name="robot")

ROBOT_VALID = "af10, op3, t1 or an MJCF/URDF file MuJoCo can load"
"""What ``--robot`` (and ``robot inspect``'s argument) accepts."""


def resolve_robot(option: str, text: str):
    """The robot named or pointed at by ``text``; a path is checked before it is opened (too long
    a name, a folder, a missing file, not an MJCF/URDF file), and that, or a file that cannot be
    read, becomes a :class:`ParameterError` naming ``option`` (one line, exit code 2)."""
    from bipedlab.lipm.robots import MODEL_SUFFIXES, ROBOT_NAMES, get_robot

    if str(text).strip().lower() not in ROBOT_NAMES:
        text = str(check_in_file(option, str(text).strip(), MODEL_SUFFIXES, ROBOT_VALID))
    try:
        return get_robot(text)
    except ModelNotFoundError as exc:
        raise ParameterError(option, text, ROBOT_VALID, str(exc)) from None
    except ParameterError as exc:
        raise ParameterError(option, text, ROBOT_VALID) from exc


@robot_app.command("inspect")
def inspect_cmd(
    robot: str = typer.Argument(..., help="af10, op3, t1, or an MJCF/URDF file."),
    json: bool = typer.Option(False, "--json", help="One JSON object on stdout."),
) -> None:
    """Legs, joints (axes, limits, servos), lengths, sole, mass, CoM height and the derived gait."""
    info = resolve_robot("ROBOT", robot).describe()
    if json:
        print_json(info)
        return
    g = info["gait"]
    rows = [
        ("source", info["source"], ""),
        ("base body", info["base_body"], ""),
        ("mass", f"{info['mass']:.3f}", "kg"),
        ("IK", info["ik"], ""),
        ("joint order", ", ".join(info["joint_order"]), ""),
        (
            "thigh / shank / ankle",
            f"{info['thigh']:.4f} / {info['shank']:.4f} / {info['ankle_height']:.4f}",
            "m",
        ),
        ("hip width", f"{info['hip_width']:.4f}", "m"),
        ("sole", f"{info['sole']['length']:.3f} x {info['sole']['width']:.3f}", "m"),
        (
            "CoM height: straight legs / standing pose",
            f"{info['straight_leg_com_height']:.3f} / "
            + (f"{info['standing_com_height']:.3f}" if info["standing_com_height"] else "-"),
            "m",
        ),
        (
            "gait: z_c, step, width",
            f"{g['com_height']:.3f}, {g['step_length']:.3f}, {g['step_width']:.3f}",
            "m",
        ),
        (
            "gait: single / double support",
            f"{g['single_support']:.2f} / {g['double_support']:.2f}",
            "s",
        ),
    ]
    for leg in info["legs"]:
        for j in leg["joints"]:
            servo = j["servo"]
            rows.append(
                (
                    f"{leg['side']} {j['role']}",
                    f"{j['name']} axis {j['axis']} "
                    f"[{j['lower']:.2f}, {j['upper']:.2f}]"
                    + (f" {servo['kind']} kp {servo['kp']:g}" if servo else ""),
                    "rad",
                )
            )
    print_table(f"Robot {info['name']}", rows, ("quantity", "value", "unit"))


@robot_app.command("urdf")
def urdf_cmd(
    robot: str = typer.Argument(..., help="af10, op3, t1, or an MJCF/URDF file."),
    out: Path = typer.Option(..., "--out", help="The URDF file to write (.urdf)."),
    json: bool = JSON_OPTION,
) -> None:
    """The robot's trunk and legs as a URDF (kinematics, joint limits, soles) for RViz, Pinocchio
    and placo. An existing file is replaced only if bipedlab wrote it."""
    from bipedlab.lipm.urdf import GENERATOR

    bot = resolve_robot("ROBOT", robot)
    path = check_out_file("--out", out, (".urdf",))
    if path.exists():
        head = path.read_text(errors="replace")[:400]
        if GENERATOR not in head:
            raise ParameterError(
                "--out",
                str(out),
                "a new file or a URDF bipedlab wrote (this one it did not: not overwritten)",
            )
    text = bot.to_urdf(path)
    summary = {
        "robot": bot.name,
        "file": str(path),
        "joints": text.count("<joint "),
        "links": text.count("<link "),
    }
    if json:
        print_json(summary)
        return
    print_table(f"URDF of {bot.name}", [(k, str(v)) for k, v in summary.items()], ("", ""))
