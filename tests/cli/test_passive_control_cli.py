"""``bipedlab passive stabilize``, ``control-sim`` and ``robustness`` as a user runs them.

Most tests run the CLI in-process (``bipedlab.cli.main``) so that the gait scan is cached between
them; one runs the real entry point in a subprocess.
"""

import json
import subprocess
import sys

import pytest
from cli_runner import run_in_process as cli

PAPER_B = (0.01653, -0.01653, 0.82701, -0.83367, -0.96876, 5.66332)
PERTURB = "-0.000408,0.000408,0.000408,0.000408,0.000408,0.000408"  # |d| = 1e-3, on the section


def test_stabilize_json_has_the_documented_keys_and_the_paper_values(capsys):
    code, out, err = cli(capsys, "passive", "stabilize", "--slope", "0.05", "--json")
    assert code == 0, err
    d = json.loads(out)
    for key in (
        "B",
        "L",
        "closed_loop_eigenvalues",
        "nonlinear_closed_loop_eigenvalues",
        "gait_state",
    ):
        assert key in d
    assert len(d["B"]) == 6 and len(d["L"]) == 6 and len(d["gait_state"]) == 6
    assert max(abs(b - p) for b, p in zip(d["B"], PAPER_B)) < 2e-5
    eig = sorted(re for re, im in d["closed_loop_eigenvalues"])
    assert max(abs(e - p) for e, p in zip(eig, (0, 0.1, 0.2, 0.3, 0.4, 0.5))) < 1e-6
    nonlinear = sorted(re for re, im in d["nonlinear_closed_loop_eigenvalues"])
    assert max(abs(e - p) for e, p in zip(nonlinear, (0, 0.1, 0.2, 0.3, 0.4, 0.5))) < 2e-4
    assert d["method"] == "pole_placement"


def test_stabilize_lqr_and_the_table_for_people(capsys):
    code, out, err = cli(
        capsys,
        "passive",
        "stabilize",
        "--controller",
        "lqr",
        "--q",
        "1,1,1,0.1,0.1,0.1",
        "--r",
        "0.1",
    )
    assert code == 0, err
    assert (
        "lqr stabilizer" in out
        and "gain L" in out
        and "nonlinear" in out
        and "uncontrollable" in out
    )


def test_control_sim_converges_with_the_stabilizer_and_falls_without(capsys):
    code, out, err = cli(
        capsys,
        "passive",
        "control-sim",
        "--steps",
        "30",
        "--controller",
        "pole",
        "--perturb",
        PERTURB,
        "--json",
    )
    assert code == 0, err
    d = json.loads(out)
    for key in (
        "fell",
        "fall_reason",
        "steps_walked",
        "final_error_norm",
        "max_abs_torque",
        "states",
        "torques",
    ):
        assert key in d
    assert d["fell"] is False and d["steps_walked"] == 30 and d["final_error_norm"] < 1e-6
    assert len(d["states"]) == 31 and len(d["torques"]) == 30
    code, out, err = cli(
        capsys,
        "passive",
        "control-sim",
        "--steps",
        "30",
        "--controller",
        "none",
        "--perturb",
        PERTURB,
        "--json",
    )
    d = json.loads(out)
    assert code == 0 and d["fell"] is True and d["fall_reason"] and d["steps_walked"] < 30


def test_control_sim_with_a_gain_a_torque_limit_a_push_and_noise(capsys):
    gain = "-45.03174,5.17955,35.86010,-6.32360,0.67410,6.00108"  # the paper's
    code, out, err = cli(
        capsys,
        "passive",
        "control-sim",
        "--steps",
        "6",
        "--controller",
        "gain",
        "--gain",
        gain,
        "--perturb",
        PERTURB,
        "--torque-limit",
        "0.01",
        "--json",
    )
    assert code == 0, err
    d = json.loads(out)
    assert d["controller"] == "gain" and d["saturated_steps"] >= 1 and d["max_abs_torque"] <= 0.01
    code, out, err = cli(
        capsys,
        "passive",
        "control-sim",
        "--steps",
        "5",
        "--push",
        "1:0,0,0.01",
        "--noise",
        "1e-7",
        "--seed",
        "3",
    )
    assert code == 0, err
    assert "push" in out and "walked 5 steps" in out


def test_robustness_short_form_writes_results_and_a_figure(capsys, tmp_path):
    args = (
        "passive",
        "robustness",
        "--steps",
        "5",
        "--controllers",
        "none,pole",
        "--directions",
        "+th3",
        "--random",
        "0",
        "--rel-tol",
        "1",
        "--out",
        str(tmp_path),
        "--quiet",
    )
    code, out, err = cli(capsys, *args, "--json")
    assert code == 0, err
    d = json.loads(out)
    assert (tmp_path / "robustness.json").exists() and (tmp_path / "robustness.png").exists()
    margins = {m["key"]: m["margin"] for m in d["margins"]}
    assert margins["none|none|+th3"] == 0.0 and margins["pole|none|+th3"] > 1e-3
    assert margins["pole|0.3|+th3"] > 0
    code, out, err = cli(capsys, *args)  # resumed: the table straight from the file
    assert code == 0 and "+th3" in out and "figure" in out


@pytest.mark.parametrize(
    "args,name",
    [
        (("stabilize", "--poles", "0,0.1,0.2,0.3,0.4,1.5"), "--poles"),
        (("stabilize", "--poles", "0.1,0.2"), "--poles"),
        (("stabilize", "--poles", "0,0.1,0.2,0.3,0.4,x"), "--poles"),
        (("stabilize", "--poles", "0,0.1,0.2,0.3,0.4,0.5", "--controller", "lqr"), "--poles"),
        (("stabilize", "--controller", "lqr", "--r", "0"), "--r"),
        (("stabilize", "--controller", "gain"), "--gain"),
        (("simulate", "--controller", "deadbeat", "--q", "1,1,1,1,1,1"), "--q"),
        (("stabilize", "--slope", "0.9"), "--slope"),
        (("control-sim", "--controller", "pid"), "--controller"),
        (("control-sim", "--controller", "gain", "--gain", "1,2,3"), "--gain"),
        (("control-sim", "--gain", "1,2,3,4,5,6"), "--gain"),  # a gain belongs to --controller gain
        (("control-sim", "--controller", "none", "--gain", "1,2,3,4,5,6"), "--gain"),
        (("control-sim", "--torque-limit", "-1"), "--torque-limit"),
        (("control-sim", "--noise", "-0.1"), "--noise"),
        (("control-sim", "--push", "3"), "--push"),
        (("control-sim", "--push", "2:0.1,0"), "--push"),
        (("control-sim", "--steps", "5", "--push", "7:0,0,0.1"), "--push step"),
        (("control-sim", "--slope-change", "2:0.9"), "--slope-change slope"),
        (("control-sim", "--perturb", "0.001"), "--perturb"),
        (("robustness", "--controllers", "pid"), "--controllers"),
        (("robustness", "--torque-limit", "0"), "--torque-limit"),
    ],
)
def test_bad_input_is_one_line_with_exit_code_2(capsys, args, name):
    code, out, err = cli(capsys, "passive", *args)
    assert code == 2
    lines = [ln for ln in err.strip().splitlines() if ln.strip()]
    assert len(lines) == 1 and name in lines[0], err
    assert "Traceback" not in err


def test_the_real_entry_point_exits_2_with_one_line():
    r = subprocess.run(
        [sys.executable, "-m", "bipedlab", "passive", "control-sim", "--controller", "mpc"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert r.returncode == 2
    assert r.stderr.strip().count("\n") == 0 and "--controller" in r.stderr and "pole" in r.stderr


@pytest.mark.parametrize(
    "args,name",
    [
        (("control-sim", "--seed", "-1", "--noise", "0.001"), "--seed"),  # was a numpy traceback
        (("robustness", "--seed", "-1"), "--seed"),
        (
            ("control-sim", "--r", "5"),
            "--r",
        ),  # R means nothing to pole placement: not silently ignored
        (("stabilize", "--r", "5"), "--r"),
        (("stabilize", "--controller", "lqr", "--r", "inf"), "--r"),
        (("control-sim", "--controller", "lqr", "--gain", "1,1,1,1,1,1"), "--gain"),
        (("robustness", "--controllers", ","), "--controllers"),  # was an empty study, exit 0
        (("robustness", "--directions", ","), "--directions"),
        (("robustness", "--random", "-1"), "--random"),
        (("robustness", "--rel-tol", "nan"), "--rel-tol"),
    ],
)
def test_more_bad_input_is_one_line_with_exit_code_2(capsys, args, name):
    code, out, err = cli(capsys, "passive", *args)
    lines = [ln for ln in err.strip().splitlines() if ln.strip()]
    assert code == 2 and len(lines) == 1 and name in lines[0], err
    assert "Traceback" not in err and out == ""


def test_robustness_unwritable_out_fails_before_the_study(capsys, tmp_path):
    blocker = tmp_path / "a_file"
    blocker.write_text("x")
    for out in (blocker, blocker / "sub"):
        code, stdout, err = cli(
            capsys,
            "passive",
            "robustness",
            "--steps",
            "2",
            "--directions",
            "+th3",
            "--random",
            "0",
            "--out",
            str(out),
        )
        assert code == 2 and err.count("\n") == 1 and "--out" in err, err


def test_control_sim_zero_steps_and_robustness_json_keeps_stderr_quiet(capsys):
    code, out, err = cli(capsys, "passive", "control-sim", "--steps", "0", "--json")
    assert code == 0, err
    d = json.loads(out)
    assert d["steps_walked"] == 0 and d["torques"] == []
    code, out, err = cli(
        capsys,
        "passive",
        "robustness",
        "--steps",
        "3",
        "--controllers",
        "pole",
        "--directions",
        "+th3",
        "--random",
        "0",
        "--no-limit",
        "--json",
    )
    assert code == 0 and err == "" and json.loads(out)["margins"]
