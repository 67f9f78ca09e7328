"""Regressions from a newcomer's review of the command line: help texts and bad input."""

import typer
from cli_runner import run_in_process as run

from bipedlab.cli import app


def _option_help(path, option):
    cmd = typer.main.get_command(app)
    for name in path:
        cmd = cmd.commands[name]
    return next(p.help for p in cmd.params if option in p.opts)


def test_model_help_names_every_built_in_walker():
    from bipedlab.passive.models import MODELS

    for path in (("passive", "gait"), ("passive", "bifurcation"), ("passive", "basin")):
        text = _option_help(path, "--model")
        assert all(name in text for name in MODELS), (path, text)


def _one_error_line(code, err, *needles):
    lines = err.strip().splitlines()
    assert code == 2 and len(lines) == 1 and lines[0].startswith("error: "), (code, err)
    assert all(n in lines[0] for n in needles), lines[0]


def test_lipm_plan_never_overwrites_a_file_it_did_not_write(capsys, tmp_path):
    foreign = tmp_path / "notes.csv"
    foreign.write_text("my notes\n")
    code, _, err = run(capsys, "lipm", "plan", "--distance", "0.3", "--out", str(foreign))
    _one_error_line(code, err, "--out", "did not write")
    assert foreign.read_text() == "my notes\n"
    ours = tmp_path / "walk.csv"
    for _ in range(2):  # a pattern CSV it wrote is replaced
        code, _, err = run(capsys, "lipm", "plan", "--distance", "0.3", "--out", str(ours))
        assert code == 0, err
    assert ours.read_text().startswith("# bipedlab WalkPattern")


def test_lqr_weights_out_of_range_are_named_by_their_values(capsys):
    code, _, err = run(capsys, "passive", "stabilize", "--controller", "lqr", "--r", "-1")
    _one_error_line(code, err, "--r = -1.0", "> 0")
    code, _, err = run(capsys, "passive", "stabilize", "--controller", "lqr", "--q=-1,1,1,1,1,1")
    _one_error_line(code, err, "--q = [-1.0, 1.0", ">= 0")


def test_robot_file_errors_name_the_option_everywhere(capsys, tmp_path):
    missing = str(tmp_path / "missing.xml")
    code, out, err = run(
        capsys, "lipm", "plan", "--distance", "0.3", "--out", str(tmp_path / "p.csv")
    )
    assert code == 0, err
    code, _, err = run(
        capsys, "lipm", "export", str(tmp_path / "p.csv"), "--format", "joint-table",
        "--out", str(tmp_path / "t.csv"), "--robot", missing,
    )  # fmt: skip
    _one_error_line(code, err, "--robot", "No such file")
    code, _, err = run(capsys, "robot", "urdf", missing, "--out", str(tmp_path / "r.urdf"))
    _one_error_line(code, err, "ROBOT", "No such file")


def test_figure_outputs_never_overwrite_a_file_bipedlab_did_not_write(capsys, tmp_path):
    foreign = tmp_path / "holiday.png"
    foreign.write_bytes(b"\\x89PNG not a bipedlab figure")
    code, _, err = run(
        capsys, "passive", "bifurcation", "--out", str(foreign), "--slopes", "0.07:0.07:0.01",
        "--transient", "1", "--keep", "1", "--no-branches",
    )  # fmt: skip
    _one_error_line(code, err, "--out", "did not write")
    code, _, err = run(
        capsys, "passive", "basin", "--grid", "2x2", "--steps", "1",
        "--out", str(tmp_path / "b.npz"), "--plot", str(foreign),
    )  # fmt: skip
    _one_error_line(code, err, "--plot", "did not write")
    assert foreign.read_bytes() == b"\\x89PNG not a bipedlab figure"
    ours = tmp_path / "bif.png"
    for _ in range(2):  # a figure it wrote is replaced
        code, _, err = run(
            capsys, "passive", "bifurcation", "--out", str(ours), "--slopes", "0.07:0.07:0.01",
            "--transient", "1", "--keep", "1", "--no-branches", "--quiet",
        )  # fmt: skip
        assert code == 0, err


def test_sim_push_help_gives_the_form_the_parser_takes():
    text = _option_help(("sim", "walk"), "--push")
    assert "NEWTON_SECONDS@TIME[:forward]" in text and "N s" in text
