"""``bipedlab sim tune``: bad input is one line naming the option, exit code 2, before any trial."""

import sqlite3

import pytest
from cli_runner import run_in_process as run

pytest.importorskip("optuna", reason="the tune extra (optuna) is not installed")


def _one_line(code, err, needle):
    lines = err.strip().splitlines()
    assert code == 2 and len(lines) == 1, err
    assert lines[0].startswith("error:") and needle in lines[0], err


@pytest.mark.parametrize(
    "args,needle",
    [
        (("--objective", "backflip"), "--objective"),
        (("--trials", "0"), "--trials"),
        (("--storage", "redis://localhost/0"), "--storage"),
        (("--storage", "study.db"), "--storage"),
        (("--storage", "sqlite:///:memory:"), "--storage"),
        (("--workers", "0"), "--workers"),
        (("--workers", "100000"), "--workers"),
        (("--sampler", "grid"), "--sampler"),
        (("--max-saturation", "2"), "--max-saturation"),
        (("--duration", "0"), "--duration"),
        (("--objective", "sequence", "--command", "0.2"), "--command"),
        (("--command", "5"), "--command"),
        (("--plot", "fig.gif"), "--plot"),
        (("--out", "best.json"), "--out"),
    ],
)
def test_bad_options_are_one_line_errors_naming_the_option(capsys, tmp_path, args, needle):
    base = {"--robot": "af10", "--trials": "2", "--storage": f"sqlite:///{tmp_path / 's.db'}"}
    given = dict(zip(args[::2], args[1::2]))
    argv = [x for k, v in (base | given).items() for x in (k, v)]
    code, _, err = run(capsys, "sim", "tune", *argv)
    _one_line(code, err, needle)
    assert not (tmp_path / "s.db").exists() or needle != "--storage"


def test_files_bipedlab_did_not_write_are_refused_untouched(capsys, tmp_path):
    foreign = tmp_path / "mine.toml"
    foreign.write_text("my notes\n")
    store = f"sqlite:///{tmp_path / 's.db'}"
    code, _, err = run(capsys, "sim", "tune", "--robot", "af10", "--trials", "1",
                       "--storage", store, "--out", str(foreign))
    _one_line(code, err, "--out")
    assert foreign.read_text() == "my notes\n"
    picture = tmp_path / "fig.png"
    picture.write_bytes(b"\x89PNG\r\n\x1a\na holiday photo")
    code, _, err = run(capsys, "sim", "tune", "--robot", "af10", "--trials", "1",
                       "--storage", store, "--plot", str(picture))
    _one_line(code, err, "--plot")
    notes = tmp_path / "notes.db"
    notes.write_text("not a database")
    code, _, err = run(capsys, "sim", "tune", "--robot", "af10", "--trials", "1",
                       "--storage", f"sqlite:///{notes}")
    _one_line(code, err, "--storage")
    assert notes.read_text() == "not a database"
    folder = tmp_path / "a_file"
    folder.write_text("")
    code, _, err = run(capsys, "sim", "tune", "--robot", "af10", "--trials", "1",
                       "--storage", store, "--out", str(folder / "best.toml"))
    _one_line(code, err, "--out")


def test_robot_dependent_refusals_come_before_any_trial(capsys, tmp_path):
    db = tmp_path / "s.db"
    store = f"sqlite:///{db}"
    code, _, err = run(capsys, "sim", "tune", "--robot", "af10", "--trials", "1",
                       "--storage", store, "--duration", "2", "--pushes", "3")
    _one_line(code, err, "--pushes")
    code, _, err = run(capsys, "sim", "tune", "--robot", "af10", "--trials", "1",
                       "--storage", store, "--params", "walking.step_time,walking.warp_drive")
    _one_line(code, err, "--params")
    if db.exists():  # nothing was run
        with sqlite3.connect(db) as con:
            tables = {r[0] for r in con.execute("select name from sqlite_master")}
            assert "trials" not in tables or not con.execute("select * from trials").fetchall()


def test_json_on_stdout_and_a_progress_line_a_trial_on_stderr(capsys, tmp_path):
    import json

    store = f"sqlite:///{tmp_path / 's.db'}"
    code, out, err = run(capsys, "sim", "tune", "--robot", "af10", "--trials", "2",
                         "--storage", store, "--duration", "2", "--pushes", "0",
                         "--params", "walking.dcm_gain", "--json")
    assert code == 0, err
    summary = json.loads(out)
    assert summary["trials"] == {"COMPLETE": 2} and summary["ran"] == 2
    assert [line.split("]")[0] for line in err.splitlines() if line.startswith("[")][-1] == "[2/2"
