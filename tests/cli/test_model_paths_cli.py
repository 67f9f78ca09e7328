"""Every ``--model`` and ``--robot`` path is checked before it is opened: too long a name, a folder,
a missing file, a file of another kind and a malformed spec each end in one line naming the option,
exit code 2, no traceback."""

import pytest
from cli_runner import run_in_process as cli

LONG = "w" * 300


def _paths(tmp_path, suffix):
    (tmp_path / f"folder{suffix}").mkdir()
    (tmp_path / "notes.txt").write_text("not a model\n")
    (tmp_path / f"broken{suffix}").write_text("[model\nname = 1\n")
    return {
        "long name": LONG,
        "long name with the suffix": LONG + suffix,
        "folder": str(tmp_path / f"folder{suffix}"),
        "missing": str(tmp_path / f"missing{suffix}"),
        "another kind of file": str(tmp_path / "notes.txt"),
        "malformed": str(tmp_path / f"broken{suffix}"),
    }


CASES = ["long name", "long name with the suffix", "folder", "missing", "another kind of file"]


def _one_line(code, err, option):
    lines = [ln for ln in err.strip().splitlines() if ln.strip()]
    assert code == 2 and len(lines) == 1 and option in lines[0], (code, err)
    assert "Traceback" not in err and len(lines[0]) < 400


@pytest.mark.parametrize("case", CASES + ["malformed"])
@pytest.mark.parametrize(
    "command",
    [("passive", "models"), ("passive", "gait"), ("passive", "bifurcation", "--quiet")],
)
def test_a_bad_model_path_is_one_line_naming_model(case, command, capsys, tmp_path):
    path = _paths(tmp_path, ".toml")[case]
    extra = ("--out", str(tmp_path / "b.png")) if "bifurcation" in command else ()
    code, _, err = cli(capsys, *command, "--model", path, *extra)
    _one_line(code, err, "--model")
    if case == "malformed":  # the spec's own error, with its line
        assert "broken.toml:1" in err and "not valid TOML" in err


@pytest.mark.parametrize("case", CASES)
@pytest.mark.parametrize(
    "command,option",
    [(("robot", "inspect"), "ROBOT"), (("lipm", "plan", "--robot"), "--robot")],
)
def test_a_bad_robot_path_is_one_line_naming_robot(case, command, option, capsys, tmp_path):
    path = _paths(tmp_path, ".xml")[case]
    extra = ("--out", str(tmp_path / "walk.csv")) if "plan" in command else ()
    code, _, err = cli(capsys, *command, path, *extra)
    _one_line(code, err, option)
    assert not (tmp_path / "walk.csv").exists()
