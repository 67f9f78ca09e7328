"""``bipedlab reproduce`` as a user runs it (bad input only: the full run is ``make demo``)."""

import json

import pytest

from bipedlab.cli import main


@pytest.mark.parametrize("out", ["a_file", "a_file/sub"])
def test_unwritable_out_is_one_line_before_any_work(capsys, tmp_path, out):
    (tmp_path / "a_file").write_text("x")
    with pytest.raises(SystemExit) as exc:
        main(["reproduce", "--quick", "--out", str(tmp_path / out)])
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert exc.value.code == 2 and len(lines) == 1 and "--out" in lines[0], err
    assert "Traceback" not in err


@pytest.mark.parametrize(
    "args,needle",
    [
        (("--section", "kneed"), "--section"),  # the name is kneed_walker
        (("--jobs", "0"), "--jobs"),
    ],
)
def test_bad_section_or_jobs_is_one_line_naming_the_option(capsys, tmp_path, args, needle):
    with pytest.raises(SystemExit) as exc:
        main(["reproduce", "--out", str(tmp_path / "out"), *args])
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert exc.value.code == 2 and len(lines) == 1 and needle in lines[0], err
    assert "kneed_walker" in lines[0] or needle == "--jobs"
    assert not list(tmp_path.glob("out/*"))  # refused before any work


def test_timings_table_names_each_section_run_with_its_seconds(capsys, tmp_path):
    main(["reproduce", "--out", str(tmp_path), "--section", "lipm", "--jobs", "1", "--timings"])
    out, err = capsys.readouterr()
    assert "lipm_demo" not in err and "Section times (1 process)" in err
    row = next(ln for ln in err.splitlines() if " lipm " in ln)
    seconds = float(row.split("│")[2])
    run = json.loads((tmp_path / "timings.json").read_text())
    assert list(run["sections"]) == list(run["cpu"]) == ["lipm"] and run["cpu"]["lipm"] > 0
    assert seconds == pytest.approx(run["sections"]["lipm"], abs=0.05)
    assert "not selected (--section)" in out and "report written to" in out


def test_ctrl_c_is_exit_code_130_with_one_line(capsys, tmp_path, monkeypatch):
    """typer returns Ctrl-C as an exit code outside standalone mode; the CLI must still exit 130."""
    import bipedlab.report

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(bipedlab.report, "reproduce", interrupted)
    with pytest.raises(SystemExit) as exc:
        main(["reproduce", "--out", str(tmp_path)])
    err = capsys.readouterr().err
    assert exc.value.code == 130 and err.startswith("interrupted:") and err.count("\n") == 1, err
