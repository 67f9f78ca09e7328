"""``bipedlab passive bifurcation`` as a user runs it, in-process (``bipedlab_cli``, see
``cli_runner.py``; the passive group's real entry point is run by ``test_passive_cli.py``)."""

import json

import pytest


def test_json_reports_the_flips_and_writes_the_figure(tmp_path, bipedlab_cli):
    out = tmp_path / "bif.png"
    r = bipedlab_cli(
        "passive",
        "bifurcation",
        "--model",
        "simplest",
        "--slopes",
        "0.0145:0.0185:0.0005",
        "--out",
        str(out),
        "--transient",
        "150",
        "--keep",
        "16",
        "--max-period",
        "2",
        "--json",
        "--quiet",
    )
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    for key in ("model", "out", "checkpoint", "flips", "branches", "attractor", "slopes"):
        assert key in d
    assert d["model"] == "simplest" and d["slopes"]["n"] == 9
    assert [f["period"] for f in d["flips"]] == [1, 2]
    assert abs(d["flips"][0]["slope"] - 0.01508844) < 1e-6
    assert d["flips"][0]["bracket"][1] - d["flips"][0]["bracket"][0] <= 1e-7
    assert [b["period"] for b in d["branches"]] == [1, 2]
    assert len(d["attractor"]["distinct_periods"]) == 9
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert (tmp_path / "bif.png.walks.npz").exists()


def test_table_for_people(tmp_path, bipedlab_cli):
    r = bipedlab_cli(
        "passive",
        "bifurcation",
        "--model",
        "compass",
        "--slopes",
        "0.074:0.079:0.0025",
        "--out",
        str(tmp_path / "c.svg"),
        "--transient",
        "20",
        "--keep",
        "4",
        "--max-period",
        "1",
        "--quiet",
    )
    assert r.returncode == 0, r.stderr
    assert "flip 1 -> 2" in r.stdout and "0.07663" in r.stdout
    assert (tmp_path / "c.svg").exists()


@pytest.mark.parametrize(
    "args,name",
    [
        (("--model", "hexapod"), "model"),
        (("--slopes", "0.02:0.01:0.001"), "--slopes"),
        (("--slopes", "0.05:0.4:0.01", "--model", "compass"), "--slopes"),
        (("--out", "bif.txt"), "--out"),
        (("--quantity", "speed"), "--quantity"),
        (("--keep", "0"), "--keep"),
        (("--max-period", "3"), "--max-period"),
        (("--model", "torso"), "--slopes"),
    ],
)
def test_bad_input_is_one_line_with_exit_code_2(args, name, tmp_path, capsys):
    """In-process (the same entry point as the console script), before any walking starts."""
    from bipedlab.cli import main

    extra = () if "--out" in args else ("--out", str(tmp_path / "b.png"))
    with pytest.raises(SystemExit) as exc:
        main(["passive", "bifurcation", *args, *extra, "--quiet"])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    lines = [ln for ln in err.strip().splitlines() if ln.strip()]
    assert len(lines) == 1 and name in lines[0], err
    assert "Traceback" not in err


def test_bad_input_from_the_command_line_too(tmp_path, bipedlab_cli):
    r = bipedlab_cli(
        "passive", "bifurcation", "--model", "hexapod", "--out", str(tmp_path / "b.png")
    )
    assert r.returncode == 2
    lines = [ln for ln in r.stderr.strip().splitlines() if ln.strip()]
    assert len(lines) == 1 and "model" in lines[0] and "Traceback" not in r.stderr


@pytest.mark.parametrize("checkpoint", ["notes.csv", "folder", "a_file/ck.npz"])
def test_bad_checkpoint_is_refused_before_walking_and_not_overwritten(checkpoint, tmp_path, capsys):
    from bipedlab.cli import main

    (tmp_path / "notes.csv").write_text("my notes\n")
    (tmp_path / "folder.npz").mkdir()
    (tmp_path / "a_file").write_text("x")
    path = tmp_path / ("folder.npz" if checkpoint == "folder" else checkpoint)
    with pytest.raises(SystemExit) as exc:
        main(
            [
                "passive",
                "bifurcation",
                "--slopes",
                "0.06:0.07:0.005",
                "--transient",
                "2",
                "--keep",
                "2",
                "--out",
                str(tmp_path / "b.png"),
                "--checkpoint",
                str(path),
                "--quiet",
            ]
        )
    err = capsys.readouterr().err
    assert exc.value.code == 2 and err.count("\n") == 1 and "--checkpoint" in err, err
    assert (tmp_path / "notes.csv").read_text() == "my notes\n"


def test_step_defaults_are_the_librarys():
    """The help texts state the library's defaults (the CLI passes none of its own)."""
    import typer

    from bipedlab.cli import app
    from bipedlab.passive.analysis.bifurcation import DEFAULT_KEEP, DEFAULT_TRANSIENT

    cmd = typer.main.get_command(app).commands["passive"].commands["bifurcation"]
    helps = {o: p for p in cmd.params for o in p.opts}
    assert helps["--transient"].default is None and helps["--keep"].default is None
    assert f"default {DEFAULT_TRANSIENT})" in helps["--transient"].help
    assert f"default {DEFAULT_KEEP})" in helps["--keep"].help
