"""``bipedlab passive gait`` and ``simulate`` as a user runs them: in-process (``bipedlab_cli``, see
``cli_runner.py``), and the first test through the real entry point in a subprocess."""

import json
import subprocess
import sys

import pytest


def test_gait_json_has_the_documented_keys_and_the_paper_values():
    """The console entry point in a real process: exit code 0 and nothing but JSON on stdout."""
    r = subprocess.run(
        [sys.executable, "-m", "bipedlab", *"passive gait --slope 0.05 --gait long --json".split()],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    for key in (
        "state",
        "period",
        "step_length",
        "speed",
        "cost_of_transport",
        "eigenvalues",
        "max_abs_eigenvalue",
        "stable",
        "retraction",
    ):
        assert key in d
    assert len(d["state"]) == 6 and abs(d["state"][0] + 0.19697) < 2e-5
    assert round(d["period"], 3) == 0.718
    assert d["stable"] is False and d["retraction"] is True
    assert all(len(e) == 2 for e in d["eigenvalues"])


def test_gait_table_for_people(bipedlab_cli):
    r = bipedlab_cli("passive", "gait", "--slope", "0.05")
    assert r.returncode == 0
    assert "period" in r.stdout and "0.71753" in r.stdout


def test_simulate_reports_the_fall_of_a_perturbed_walker(bipedlab_cli):
    r = bipedlab_cli(
        "passive",
        "simulate",
        "--slope",
        "0.05",
        "--steps",
        "40",
        "--perturb",
        "0,0,0,0.001,0,0",
        "--json",
    )
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["fell"] is True and d["fall_reason"]
    assert d["steps_walked"] < 40 and len(d["states"]) == d["steps_walked"] + 1


@pytest.mark.parametrize(
    "args,name",
    [
        (("passive", "gait", "--slope", "0.9"), "slope"),
        (("passive", "gait", "--gait", "fast"), "gait"),
        (("passive", "simulate", "--state", "1,2,3"), "--state"),
        (("passive", "simulate", "--steps", "-3"), "--steps"),
        (("passive", "gait", "--model", "hexapod"), "model"),
    ],
)
def test_bad_input_is_one_line_with_exit_code_2(args, name, bipedlab_cli):
    r = bipedlab_cli(*args)
    assert r.returncode == 2
    lines = [ln for ln in r.stderr.strip().splitlines() if ln.strip()]
    assert len(lines) == 1 and name in lines[0], r.stderr
    assert "Traceback" not in r.stderr


def _one_error_line(r):
    lines = [ln for ln in r.stderr.strip().splitlines() if ln.strip()]
    assert r.returncode == 2 and len(lines) == 1 and lines[0].startswith("error:"), r.stderr
    assert "Traceback" not in r.stderr
    return lines[0]


@pytest.mark.parametrize(
    "args,needle",
    [
        (
            ("passive", "gait", "--slope", "abc"),
            "--slope",
        ),  # a click usage error: typer vendors click
        (("passive", "gait", "--bogus"), "--bogus"),
        (("passive", "simulate", "--steps", "1.5"), "--steps"),
        (("passive", "nosuch"), "nosuch"),
        (("passive", "sweep"), "--slopes"),  # a missing required option
    ],
)
def test_usage_errors_are_one_line_not_a_traceback(args, needle, bipedlab_cli):
    assert needle in _one_error_line(bipedlab_cli(*args))


@pytest.mark.parametrize(
    "args,option",
    [
        (("passive", "gait", "--slope", "0.9"), "invalid --slope = 0.9"),
        (("passive", "gait", "--gait", "fast"), "invalid --gait = 'fast'"),
        (
            ("passive", "simulate", "--torque-limit", "-1", "--steps", "1"),
            "invalid --torque-limit = -1.0",
        ),
    ],
)
def test_library_errors_name_the_option_the_user_typed(args, option, bipedlab_cli):
    assert option in _one_error_line(bipedlab_cli(*args))


@pytest.mark.parametrize("extra", [(), ("--controller", "pole")])
def test_simulate_zero_steps_is_the_start_state_not_a_crash(extra, bipedlab_cli):
    r = bipedlab_cli("passive", "simulate", "--steps", "0", "--json", *extra)
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["steps_walked"] == 0 and d["fell"] is False and len(d["states"]) == 1


def test_gait_newton_failure_from_a_guess_names_state(bipedlab_cli):
    line = _one_error_line(bipedlab_cli("passive", "gait", "--state", "0,0,0,0,0,0", "--json"))
    assert "--state" in line and "Newton" in line


def test_simulate_gain_with_a_designed_controller_is_refused(bipedlab_cli):
    line = _one_error_line(
        bipedlab_cli("passive", "simulate", "--gain", "1,1,1,1,1,1", "--controller", "lqr")
    )
    assert "--gain" in line and "lqr" in line


def test_simulate_refuses_more_steps_than_it_can_hold(bipedlab_cli):
    r = bipedlab_cli("passive", "simulate", "--steps", "100000000")
    assert r.returncode == 2 and "--steps" in r.stderr and "1,000,000" in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1
