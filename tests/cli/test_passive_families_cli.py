"""``bipedlab passive sweep | families | figures | animate`` as a user runs them: in-process
(``bipedlab_cli``, see ``cli_runner.py``), but for the sweep killed with SIGKILL, which needs a real
process."""

import json
import os
import signal
import subprocess
import sys
import time

import pytest

FULL = os.environ.get("BIPEDLAB_FULL") == "1"


def cmd(*args):
    return [sys.executable, "-m", "bipedlab", "passive", *args]


def _has_compiled_backend() -> bool:
    from bipedlab.passive.dynamics import heyoka_available

    return heyoka_available()


def test_sweep_resumes_after_sigkill_with_identical_rows(tmp_path, bipedlab_cli):
    from bipedlab.cli.common import parse_range
    from bipedlab.passive.analysis.sweeps import sweep
    from bipedlab.passive.models import TorsoWalker

    # enough rows that the kill lands mid-run (heyoka: ~0.1 s a row; scipy: ~3 s)
    slopes = "0.05:0.1:0.0025" if _has_compiled_backend() else "0.05:0.06:0.005"
    n_rows = len(parse_range("--slopes", slopes))
    out = tmp_path / "sweep.csv"
    args = ("sweep", "--slopes", slopes, "--gait", "long", "--out", str(out))
    proc = subprocess.Popen(cmd(*args), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.time() + 300
        while time.time() < deadline and proc.poll() is None:
            if out.exists() and out.read_text().count("\n") >= 2:  # header and a finished row
                break
            time.sleep(0.01)
        assert proc.poll() is None, "the sweep ended before it could be killed"
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    rows_before = out.read_text().count("\n") - 1
    assert 1 <= rows_before < n_rows
    r = bipedlab_cli("passive", *args, "--json")
    assert r.returncode == 0, r.stderr
    # an uninterrupted run gives the same file, byte for byte
    ref = tmp_path / "ref.csv"
    rows = sweep(TorsoWalker(), parse_range("--slopes", slopes), "long", out=ref)
    assert out.read_text() == ref.read_text()
    got = json.loads(r.stdout)["gaits"]
    assert len(got) == n_rows and got == json.loads(json.dumps(rows))
    assert [g["slope"] for g in got[:3]] == (
        [0.05, 0.0525, 0.055] if _has_compiled_backend() else [0.05, 0.055, 0.06]
    )
    for g in got:
        assert g["gait"] == "long" and g["exists"] is True
        for key in (
            "period",
            "step_length",
            "speed",
            "cost_of_transport",
            "max_abs_eigenvalue",
            "retraction",
            "state",
        ):
            assert g[key] is not None
    assert got[0]["period"] == pytest.approx(0.71753, abs=1e-5)


def test_animate_writes_a_gif_with_the_expected_frames(tmp_path, bipedlab_cli):
    from PIL import Image

    out = tmp_path / "walk.gif"
    r = bipedlab_cli(
        "passive",
        "animate",
        "--slope",
        "0.05",
        "--gait",
        "short",
        "--steps",
        "1",
        "--fps",
        "10",
        "--out",
        str(out),
        "--json",
    )
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["frames"] == int(d["period"] / 0.1 + 1e-9) + 1 and d["dt"] == 0.1
    assert Image.open(out).n_frames == d["frames"]


@pytest.mark.parametrize(
    "args,name",
    [
        (("sweep", "--slopes", "0.01-0.15"), "--slopes"),
        (("sweep", "--slopes", "0.1:0.05:0.01"), "--slopes"),
        (("sweep", "--slopes", "0.4:0.6:0.1"), "--slopes"),
        (("sweep", "--slopes", "0.05:0.06:0.01", "--gait", "fast"), "--gait"),
        (("sweep", "--slopes", "0.05:0.06:0.01", "--out", "/dev/null/sweep.csv"), "--out"),
        (("families", "--slopes", "0.06:0.1:0.01"), "--slopes"),
        (("families", "--gait", "medium"), "--gait"),
        (("figures", "--out", "/dev/null/figs"), "--out"),
        (("figures", "--out", "figs", "--slopes", "a:b:c"), "--slopes"),
        (("figures", "--out", "figs", "--slopes", "0.06:0.1:0.01"), "--slopes"),
        (("animate", "--gait", "fast"), "--gait"),
        (("animate", "--out", "walk.avi"), "--out"),
        (("animate", "--out", "/dev/null/walk.gif"), "--out"),
        (("animate", "--steps", "0"), "--steps"),
    ],
)
def test_bad_input_is_one_line_with_exit_code_2(args, name, tmp_path, monkeypatch, capsys):
    from bipedlab.cli import app
    from bipedlab.cli.common import run_app

    monkeypatch.chdir(tmp_path)
    with pytest.raises(SystemExit) as exc:
        run_app(app, ["passive", *args])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    lines = [ln for ln in err.strip().splitlines() if ln.strip()]
    assert len(lines) == 1 and name in lines[0], err
    assert "Traceback" not in err
    assert list(tmp_path.iterdir()) == []  # nothing written


def test_bad_input_from_the_command_line(tmp_path, monkeypatch, bipedlab_cli):
    monkeypatch.chdir(tmp_path)
    r = bipedlab_cli("passive", "sweep", "--slopes", "0.05:0.06:0.01", "--gait", "fast")
    assert r.returncode == 2 and r.stderr.strip().count("\n") == 0 and "--gait" in r.stderr


def test_mp4_without_ffmpeg_names_the_option(tmp_path, monkeypatch, bipedlab_cli):
    import shutil

    if shutil.which("ffmpeg"):
        pytest.skip("ffmpeg is installed")
    monkeypatch.chdir(tmp_path)
    r = bipedlab_cli("passive", "animate", "--out", "walk.mp4")
    assert r.returncode == 2 and "--out" in r.stderr and "ffmpeg" in r.stderr and "gif" in r.stderr


@pytest.mark.slow
@pytest.mark.skipif(not FULL, reason="slow: runs with BIPEDLAB_FULL=1")
def test_figures_and_families_commands(tmp_path, bipedlab_cli):
    r = bipedlab_cli(
        "passive",
        "figures",
        "--out",
        str(tmp_path / "figs"),
        "--slopes",
        "0.01:0.15:0.005",
        "--json",
    )
    assert r.returncode == 0, r.stderr
    files = json.loads(r.stdout)["files"]
    assert len(files) == 16 and all(os.path.getsize(f) > 1000 for f in files)
    r = bipedlab_cli("passive", "families", "--slopes", "0.005:0.3:0.005", "--json")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["summary"]["claims"]["two_unstable_families"]["holds"] is True
    assert [b["kind"] for b in d["families"]["long"]["bifurcations"]] == ["flip"]


@pytest.mark.parametrize("slopes", ["nan:0.05:0.01", "0.01:inf:0.01"])
def test_sweep_non_finite_range_says_finite(slopes, bipedlab_cli):
    r = bipedlab_cli("passive", "sweep", "--slopes", slopes)
    lines = [ln for ln in r.stderr.strip().splitlines() if ln.strip()]
    assert r.returncode == 2 and len(lines) == 1 and "--slopes" in lines[0] and "finite" in lines[0]
