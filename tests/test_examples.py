"""The scripts in examples/ run as a user runs them, and print the papers' numbers.

Each runs as ``__main__`` with its own ``sys.argv`` and working folder, in this interpreter
(``runpy``: no new interpreter to start and no bipedlab to import again); the first one also in a
subprocess, as ``python examples/find_gait.py``. Each example writes only into the folder given as
its argument (here a pytest temporary folder) or ``$BIPEDLAB_EXAMPLES_OUT``, else a new temporary
folder. The numbers are checked against the papers' printed values and, for the basin, against
independent closed-loop walks from the same grid points.
"""

from __future__ import annotations

import importlib.util
import os
import re
import runpy
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def run_example_process(name: str, *args: str, timeout: float = 240) -> str:
    """Run ``examples/<name>`` in a new interpreter with this checkout's bipedlab; its stdout."""
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), *filter(None, [env.get("PYTHONPATH")])])
    env["MPLBACKEND"] = "Agg"
    env.pop("BIPEDLAB_EXAMPLES_OUT", None)
    proc = subprocess.run(
        [sys.executable, str(EXAMPLES / name), *args],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=timeout,
        check=False,
    )
    assert proc.returncode == 0, f"{name} exited {proc.returncode}:\n{proc.stderr[-3000:]}"
    return proc.stdout


@pytest.fixture
def run_example(monkeypatch, capsys):
    """``run_example(name, *args, cwd=None, env_out=None)``: ``examples/<name>`` run as
    ``__main__`` in this interpreter (argv, working folder and ``$BIPEDLAB_EXAMPLES_OUT`` set as a
    shell would); its stdout."""

    def run(name: str, *args: str, cwd: Path | None = None, env_out: Path | None = None) -> str:
        script = EXAMPLES / name
        monkeypatch.setattr(sys, "argv", [str(script), *args])
        monkeypatch.chdir(cwd or ROOT)
        monkeypatch.setenv("MPLBACKEND", "Agg")
        monkeypatch.delenv("BIPEDLAB_EXAMPLES_OUT", raising=False)
        if env_out is not None:
            monkeypatch.setenv("BIPEDLAB_EXAMPLES_OUT", str(env_out))
        capsys.readouterr()
        try:
            runpy.run_path(str(script), run_name="__main__")
        except SystemExit as exc:
            assert exc.code in (None, 0), f"{name} exited {exc.code}:\n{capsys.readouterr().err}"
        return capsys.readouterr().out

    return run


def numbers(line: str) -> list[float]:
    return [float(v) for v in re.findall(r"[-+]?\d+\.\d+(?:e[-+]?\d+)?|[-+]?\d+", line)]


def line_with(out: str, start: str) -> str:
    return next(ln for ln in out.splitlines() if ln.strip().startswith(start))


@pytest.mark.parametrize("how", ["in-process", "subprocess"])
def test_find_gait_prints_paper_000_gait(run_example, how):
    out = (
        run_example("find_gait.py") if how == "in-process" else run_example_process("find_gait.py")
    )
    long_block, short_block = out.split("short gait")
    state = numbers(line_with(long_block, "state x*").split(":", 1)[1])
    paper_state = [-0.19697, 0.29697, -0.03792, 1.06195, 0.35413, -0.60450]  # paper 000, 5 digits
    assert np.allclose(state, paper_state, atol=1e-5)
    period, step, _speed = numbers(line_with(long_block, "period"))
    assert period == pytest.approx(0.718, abs=5e-4)  # printed: 0.718 s
    assert step == pytest.approx(0.489, abs=5e-4)  # printed: 0.489 m
    eig = numbers(line_with(long_block, "eigenvalues").split(":", 1)[1])
    # 68.89246, -0.05672 +/- 0.64713i, 0.14375, 0.00898, 0 (re, im pairs)
    assert eig[0] == pytest.approx(68.89246, abs=2e-5)
    assert eig[2:6] == pytest.approx([-0.05672, 0.64713, -0.05672, -0.64713], abs=2e-5)
    assert eig[6] == pytest.approx(0.14375, abs=2e-5) and eig[8] == pytest.approx(0.00898, abs=2e-5)
    assert abs(eig[10]) < 1e-5  # the section's eigenvalue
    assert "unstable" in line_with(long_block, "max |eigenvalue|")
    assert numbers(line_with(short_block, "period"))[0] < period  # the short-period family


def test_stabilize_walk_returns_to_the_gait(run_example):
    out = run_example("stabilize_walk.py")
    B = numbers(line_with(out, "B =").split("=", 1)[1])
    # paper 000's printed B (our B agrees to 6e-6 in the README's table)
    assert B == pytest.approx([0.01653, -0.01653, 0.82701, -0.83367, -0.96876, 5.66332], abs=2e-5)
    poles = sorted(numbers(line_with(out, "closed-loop eigenvalues").split(":", 1)[1]))
    assert poles == pytest.approx([0, 0.1, 0.2, 0.3, 0.4, 0.5], abs=1e-8)
    stab = line_with(out, "stabilized:")
    assert "walked all 50" in stab
    end_error = float(re.search(r"at end ([0-9.e+-]+)", stab).group(1))
    assert end_error < 1e-9  # 1e-3 shrinks by the slowest pole, 0.5 per step, and more
    passive = line_with(out, "passive:")
    assert "fell" in passive and int(re.search(r"steps walked (\d+)", passive).group(1)) < 50


def test_basin_files_and_independent_walks(tmp_path, run_example):
    from bipedlab.passive.analysis import load_basin
    from bipedlab.passive.control import closed_loop_walk, stabilize
    from bipedlab.passive.models import TorsoWalker

    out = run_example("basin.py", str(tmp_path))
    assert (tmp_path / "basin.png").read_bytes()[:8] == PNG_MAGIC
    result = load_basin(tmp_path / "basin.npz")
    assert result.steps.shape == (20, 20)
    n_points, n_conv = numbers(line_with(out, "points"))[:2]
    assert (n_points, n_conv) == (400, result.converged.sum())
    assert 0 < n_conv < 400 and result.converged[10, 10]  # the gait itself is inside
    # Re-walk two interior points of the grid with the closed loop (one point at a time, its own
    # loop), far from the basin's edge so the tolerance of either integration cannot flip them.
    model = TorsoWalker()
    stab = stabilize(model, 0.05, "pole", poles=(0, 0.1, 0.2, 0.3, 0.4, 0.5))

    def interior(mask):
        """The first grid point whose four neighbours share its class."""
        m = mask
        core = m[1:-1, 1:-1] & m[:-2, 1:-1] & m[2:, 1:-1] & m[1:-1, :-2] & m[1:-1, 2:]
        i, j = np.argwhere(core)[0] + 1
        return i, j

    for mask, converges in ((result.converged, True), (result.steps < 10, False)):
        i, j = interior(mask)
        d = np.zeros(6)
        d[2], d[5] = result.offsets_a[i], result.offsets_b[j]  # (th3, dth3)
        walk = closed_loop_walk(model, 0.05, 30, controller=stab, perturbation=d)
        if converges:
            assert not walk.fell and walk.errors[-1] < 1e-6
        else:
            assert walk.fell and walk.steps_walked == result.steps[i, j]


def test_plan_walk_paper_002_demo(tmp_path, run_example):
    from bipedlab.lipm import WalkPattern

    out = run_example("plan_walk.py", env_out=tmp_path)  # the folder from the environment
    n_steps, duration, _walking, distance = numbers(line_with(out, "steps"))
    assert (n_steps, duration, distance) == (15, pytest.approx(6.6, abs=0.005), 2.8)  # README
    final_v = numbers(line_with(out, "final |v|"))[0]
    assert 0 < final_v < 2e-3  # README: ends with |v| = 1.3e-3 m/s
    assert numbers(line_with(out, "CSV round trip"))[0] == 0.0
    for name in ("top_view.png", "com_zmp.png", "joint_angles.png"):
        assert (tmp_path / name).read_bytes()[:8] == PNG_MAGIC
    pattern = WalkPattern.from_csv(tmp_path / "walk.csv")
    assert pattern.n_steps == 15 and pattern.time[-1] == pytest.approx(duration, abs=0.011)
    assert np.allclose(pattern.com[:, 2], 0.3)  # z_c of the paper's demo
    # single support obeys the pendulum: x'' = (g / z_c) (x - zmp), by finite differences
    t, c, z = pattern.time, pattern.com[:, 0], pattern.zmp[:, 0]
    ss = np.flatnonzero(pattern.support[1:-1] != 0) + 1
    s = pattern.support
    ss = ss[(s[ss - 1] == s[ss]) & (s[ss + 1] == s[ss])]  # not across a support exchange
    acc = (c[ss + 1] - 2 * c[ss] + c[ss - 1]) / np.diff(t)[0] ** 2
    assert len(ss) > 100  # residual 1e-3 m/s^2 (FD error); a 0.35 m z_c would give 0.6
    assert np.allclose(acc, 9.81 / 0.3 * (c[ss] - z[ss]), atol=0.01)


def test_examples_default_to_a_temporary_folder(tmp_path, run_example):
    cwd = tmp_path / "cwd"
    cwd.mkdir()
    out = run_example("plan_walk.py", cwd=cwd)
    written = Path(line_with(out, "wrote").split()[1]).parent
    try:
        assert list(cwd.iterdir()) == []  # nothing in the working folder
        assert written.resolve().is_relative_to(Path(tempfile.gettempdir()).resolve())
        assert (written / "walk.csv").is_file()
    finally:
        for f in written.iterdir():
            f.unlink()
        written.rmdir()


def _op3_available() -> str | None:
    """Why the OP3 example cannot run here, or None."""
    if importlib.util.find_spec("mujoco") is None:
        return "the sim extra (mujoco) is not installed"
    from bipedlab.lipm.robot_model import find_model_file

    try:
        found = find_model_file("op3")
    except Exception:  # noqa: BLE001 - a bad $BIPEDLAB_OP3_XML: skip like an absent model
        found = None
    if found is None:  # not from mujoco-menagerie either: that would download
        return (
            "the ROBOTIS OP3 model is absent: put it at ../shared/models/robotis_op3/scene.xml "
            "(relative to the repository root) or set $BIPEDLAB_OP3_XML"
        )
    return None


@pytest.mark.skipif(_op3_available() is not None, reason=str(_op3_available()))
def test_op3_mujoco_walk(tmp_path, run_example):
    import json

    out = run_example("op3_mujoco_walk.py", str(tmp_path))
    assert line_with(out, "fell:").startswith("fell: False")
    report = json.loads((tmp_path / "op3_walk.json").read_text())
    assert report["fell"] is False and report["standing_at_end"] is True
    assert report["planned_distance"] == pytest.approx(0.5)
    assert abs(report["distance"] - 0.5) < 0.1  # walked most of the plan
    assert abs(report["lateral_drift"]) < 0.05 and report["max_tilt_deg"] < 15
    assert f"{report['distance']:.3f}" in line_with(out, "fell:")
