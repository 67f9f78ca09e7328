"""The gait search (bipedlab.sim.gait_search, gait_trial, tune_space): the search space from the
declarations and the robot, the constraints, and a study on the generated AF10 killed mid-walk and
resumed by two workers (every completed trial kept, the cut one failed and retried)."""

import contextlib
import io
import json
import math
import multiprocessing
import os
import random
import signal
import subprocess
import sys
import time
from dataclasses import dataclass, fields, replace
from pathlib import Path
from types import SimpleNamespace

import pytest

pytest.importorskip("optuna", reason="the tune extra (optuna) is not installed")
pytest.importorskip("cmaes", reason="the tune extra (cmaes) is not installed")

import optuna  # noqa: E402
from sim_marks import requires_op3, scene  # noqa: E402

import bipedlab.sim.gait_search as tn  # noqa: E402
import bipedlab.sim.gait_trial as gt  # noqa: E402
from bipedlab.errors import ParameterError  # noqa: E402
from bipedlab.lipm.profile import derive_profile, load_profile, robot_profile  # noqa: E402
from bipedlab.lipm.robots import get_robot  # noqa: E402
from bipedlab.lipm.walking_controller import WalkingParams  # noqa: E402
from bipedlab.params import declarations, param  # noqa: E402
from bipedlab.sim.command_walk import MAX_COMMAND, simulate_command_walk  # noqa: E402
from bipedlab.sim.tune_space import (  # noqa: E402
    DEFAULT_PARAMS,
    apply_values,
    candidates,
    profile_values,
    search_space,
)

ROOT = Path(__file__).resolve().parents[2]
ROBOTS = ["af10"] + [n for n in ("op3", "t1") if scene(n) is not None]

# ---------------------------------------------------------------------------------------------
# The search space


@pytest.mark.parametrize("name", ROBOTS)
def test_every_range_holds_the_profile_and_stays_within_its_declaration(name):
    robot = get_robot(name)
    profile = robot_profile(robot)
    space = candidates(robot, profile)
    own = profile_values(profile, space)
    declared = {f"walking.{p.name}": p for p in declarations(WalkingParams)}
    for p in space:
        if p.choices is not None:
            assert own[p.name] in p.choices
            continue
        assert p.low < p.high and p.low <= own[p.name] <= p.high, p
        d = declared.get(p.name)
        if d is not None:
            assert (d.low is None or p.low >= d.low) and (d.high is None or p.high <= d.high), p
    # the profile is a point of the search: its values give the profile back
    assert apply_values(profile, space, own) == profile
    assert [p.name for p in search_space(robot, profile)] == [
        n for n in (p.name for p in space) if n in DEFAULT_PARAMS
    ]
    assert set(DEFAULT_PARAMS) <= {p.name for p in space}
    # the CoM height between the lowest the legs allow and below the straight-leg height
    com = next(p for p in space if p.name == "walking.com_height")
    assert com.low == pytest.approx(robot.min_com_height)
    assert com.high < robot.straight_leg_com_height


def test_every_declared_parameter_is_a_candidate_by_the_declared_rule():
    robot = get_robot("af10")
    profile = derive_profile(robot)
    by_name = {p.name: p for p in candidates(robot, profile)}
    for d in declarations(WalkingParams):
        v = getattr(profile.walking, d.name)
        p = by_name.get(f"walking.{d.name}")
        if d.low is not None and d.high is not None:
            w = max(abs(v), 0.1 * (d.high - d.low))
            assert (p.low, p.high) == pytest.approx((max(v - w, d.low), min(v + w, d.high)))
    # a parameter declared tomorrow is searched tomorrow, with no change to the tuning code
    @dataclass(frozen=True)
    class Tomorrow(WalkingParams):
        new_gain: float = param(1.5, "1/s", "a gain declared later", low=0.0, high=5.0)

    later = replace(profile, walking=Tomorrow(**{f.name: getattr(profile.walking, f.name)
                                                  for f in fields(WalkingParams)}))
    new = {p.name: p for p in candidates(robot, later)}["walking.new_gain"]
    assert (new.low, new.high, new.unit) == (0.0, 3.0, "1/s")
    assert apply_values(later, [new], {"walking.new_gain": 2.25}).walking.new_gain == 2.25


def test_values_land_where_their_paths_say_and_unknown_names_are_refused():
    robot = get_robot("af10")
    profile = derive_profile(robot)
    space = search_space(robot, profile, "all")
    changed = apply_values(
        profile, space,
        {"walking.step_box.front": 0.17, "servos.speed_share": 0.5, "servos.feedforward": False},
    )
    (back, inner), (front, outer) = changed.walking.step_box
    assert (front, outer) == (0.17, profile.walking.step_box[1][1])
    assert (back, inner) == profile.walking.step_box[0]
    assert changed.servos.speed_share == 0.5 and changed.servos.feedforward is False
    assert replace(changed, walking=profile.walking, servos=profile.servos) == profile
    with pytest.raises(ParameterError, match="walking.step_time"):
        search_space(robot, profile, ["walking.no_such_thing"])
    with pytest.raises(ParameterError):  # a value the dataclass refuses is refused, not stored
        apply_values(profile, space, {"servos.speed_share": 1.5})


# ---------------------------------------------------------------------------------------------
# Trials: commands, pushes, constraints, scores


def test_each_objective_commands_its_axis_at_the_profile_limit_within_max_command():
    profile = derive_profile(get_robot("af10"))
    fwd, _, side, turn = profile.walking.max_speed
    for objective, axis, limit in (("forward", "vx", fwd), ("sideways", "vy", side),
                                   ("turn", "wz", turn)):
        rows = gt.trial_commands(objective, profile, 3.0)
        assert [r.time for r in rows] == [0.0, 3.0] and rows[-1].is_stop
        assert getattr(rows[0], axis) == min(limit, MAX_COMMAND[axis])
        assert sum(abs(getattr(rows[0], a)) > 0 for a in ("vx", "vy", "wz")) == 1
    fast = replace(profile, walking=replace(profile.walking, max_speed=(1.164, 0.5, 0.3, 1.5)))
    assert gt.trial_commands("forward", fast)[0].vx == MAX_COMMAND["vx"]  # the T1's 1.164 m/s
    seq = gt.trial_commands("sequence", profile, 10.0)
    assert seq[-1].time == 10.0 and seq[-1].is_stop and len(seq) == 6
    with pytest.raises(ParameterError, match="objective"):
        gt.trial_commands("backflip", profile)


def test_pushes_alternate_sides_at_fixed_phases_and_must_fit_in_the_command():
    four = gt.trial_pushes(4, 0.5)
    assert [p.impulse for p in four] == [0.5, -0.5, 0.5, -0.5]
    assert [p.step for p in four] == [4, 8, 12, 16]
    assert [p.phase for p in four] == [0.25, 0.25, 0.75, 0.75]
    assert {p.direction for p in four} == {"lateral"}
    assert [p.phase for p in gt.trial_pushes(2)] == [0.5, 0.5]
    robot = get_robot("af10")
    profile = derive_profile(robot)
    space = search_space(robot, profile)
    slowest = next(p.high for p in space if p.name == "walking.step_time")  # 0.51 s
    rows = gt.trial_commands("forward", profile, 10.0)  # 19 steps: pushes at 4, 8, 12, 16
    gt.check_pushes(4, rows, space, profile)
    with pytest.raises(ParameterError, match="at most 4"):
        gt.check_pushes(5, rows, space, profile)
    assert int(10.0 / slowest) == 19


def _report(**kw):
    base = dict(fell=False, fall_time=None, standing_at_end=True, saturated_fraction=0.1,
                min_cop_margin=0.002, pushes_survived=2)
    return SimpleNamespace(**(base | kw))


def test_violations_are_zero_when_met_and_grow_with_the_breach():
    rows = gt.trial_commands("forward", derive_profile(get_robot("af10")), 10.0)
    v = gt.trial_violations(_report(), rows, 2, 0.2, 0.0)
    assert v == dict.fromkeys(gt.VIOLATIONS, 0.0)
    v = gt.trial_violations(_report(fell=True, fall_time=2.5, standing_at_end=False,
                                pushes_survived=0), rows, 2, 0.2, 0.0)
    assert v["fall"] == pytest.approx(1.75) and v["standing"] == 0.0 and v["pushes"] == 1.0
    v = gt.trial_violations(_report(saturated_fraction=0.35, min_cop_margin=-0.002,
                                standing_at_end=False, pushes_survived=1), rows, 2, 0.2, 0.0)
    assert v["saturation"] == pytest.approx(0.15) and v["cop_margin"] == pytest.approx(0.4)
    assert v["standing"] == 1.0 and v["pushes"] == 0.5 and v["fall"] == 0.0
    seg = lambda err: SimpleNamespace(tracking_error=err)  # noqa: E731
    sequence = SimpleNamespace(segments=[seg(0.1), seg(0.3), seg(float("nan")), seg(2.0), seg(None)])
    assert gt.trial_score("sequence", sequence) == pytest.approx(1 - (0.1 + 0.3 + 1 + 1) / 4)


def _record(n, score, sat, feasible=True, fell=False):
    violations = dict.fromkeys(gt.VIOLATIONS, 0.0)
    if fell:
        violations["fall"] = 1.0
    if not feasible and not fell:
        violations["saturation"] = 0.1
    out = gt.TrialOutcome(score, violations, fell, None, not fell, sat, 0.001, 0, 0, 0, 10)
    return tn.TrialRecord(n, "COMPLETE", {}, out, score, None, 1.0)


def test_the_best_is_the_fastest_feasible_and_the_pareto_front_is_non_dominated():
    rng = random.Random(3)
    recs = [_record(i, rng.uniform(0, 0.5), rng.uniform(0, 0.6), feasible=rng.random() < 0.6,
                    fell=rng.random() < 0.2) for i in range(40)]
    best = tn._best(recs)
    ok = [r for r in recs if r.outcome.feasible]
    assert best.outcome.score == max(r.outcome.score for r in ok)
    assert tn._best([r for r in recs if not r.outcome.feasible]).outcome.violation == min(
        r.outcome.violation for r in recs if not r.outcome.feasible
    )
    settings = SimpleNamespace(profile=None, space=())
    result = tn.TuneResult("s", "sqlite:///x.db", settings, tuple(recs), best, None, {}, 0.0, 0)
    front = {r.number for r in result.pareto()}
    walk = [r for r in recs if not r.outcome.fell]  # every constraint but saturation met
    for r in walk:  # brute force: on the front iff no other such trial dominates it
        dominated = any(
            o.outcome.score >= r.outcome.score
            and o.outcome.saturated_fraction <= r.outcome.saturated_fraction
            and (o.outcome.score, o.outcome.saturated_fraction)
            != (r.outcome.score, r.outcome.saturated_fraction)
            for o in walk
        )
        assert (r.number in front) == (not dominated)
    assert not front & {r.number for r in recs if r.outcome.fell}


# ---------------------------------------------------------------------------------------------
# Options


@pytest.mark.parametrize(
    "kw,needle",
    [
        ({"objective": "up"}, "objective"),
        ({"trials": 0}, "trials"),
        ({"trials": 2.5}, "trials"),
        ({"storage": "redis://localhost/0"}, "storage"),
        ({"storage": "sqlite:///:memory:"}, "storage"),
        ({"storage": "tune.db"}, "storage"),
        ({"workers": 0}, "workers"),
        ({"workers": 10_000}, "workers"),
        ({"sampler": "grid"}, "sampler"),
        ({"max_saturation": 1.5}, "max_saturation"),
    ],
)
def test_bad_options_are_refused_by_name(kw, needle):
    with pytest.raises(ParameterError) as err:
        tn.check_options(**({"storage": "sqlite:///t.db"} | kw))
    assert err.value.name == needle


def test_storage_urls_of_every_dialect_pass_and_a_foreign_file_is_left_alone(tmp_path):
    for url in ("postgresql://u@h/db", "postgresql+psycopg2://u:p@h:5432/db", "mysql://u@h/db"):
        assert tn.check_storage(url) == url
    db = tmp_path / "sub" / "study.db"
    assert tn.check_storage(f"sqlite:///{db}") and db.parent.is_dir()
    foreign = tmp_path / "notes.db"
    foreign.write_text("my notes")
    with pytest.raises(ParameterError, match="not touched"):
        tn.check_storage(f"sqlite:///{foreign}")
    assert foreign.read_text() == "my notes"


# ---------------------------------------------------------------------------------------------
# A study killed mid-walk, then resumed by two workers


def _cli_quietly(args):
    from bipedlab.cli import main

    with open(os.devnull, "w") as null, contextlib.redirect_stdout(null):
        main(args)


TINY = ("--robot", "af10", "--trials", "3", "--duration", "0.5", "--pushes", "0", "--heartbeat", "1")


def _trials(url, name="af10-forward"):
    return optuna.load_study(study_name=name, storage=url).get_trials()


@pytest.fixture(scope="module")
def killed_and_resumed(tmp_path_factory):
    """A 3-trial study on the AF10 (0.5 s walks): its process SIGKILLed a random moment into the
    walk of trial 1, then the same command with two workers (two processes on the SQLite file).
    Returns the trials before the kill, the rerun's JSON, the trials after, the paths."""
    folder = tmp_path_factory.mktemp("tune")
    url = f"sqlite:///{folder / 'study.db'}"
    n_params = len(search_space(get_robot("af10"), robot_profile("af10")))
    # the command in a child forked from this process (what a shell runs, without its start-up)
    proc = multiprocessing.get_context("fork").Process(
        target=_cli_quietly, args=(["sim", "tune", *TINY, "--storage", url],)
    )
    proc.start()
    delay = random.Random().uniform(0.02, 0.12)  # a walk lasts 0.2-1 s here (one that falls: less)
    deadline = time.monotonic() + 120
    try:
        while time.monotonic() < deadline and proc.is_alive():
            time.sleep(0.05)
            if not (folder / "study.db").exists():
                continue
            try:
                trials = _trials(url)
            except Exception:  # noqa: BLE001 - the study not created yet
                continue
            # walking: its values drawn and stored (the sampler's work done), the walk begun
            if any(t.state.name == "RUNNING" and t.number == 1 and len(t.params) == n_params
                   for t in trials):
                time.sleep(delay)
                os.kill(proc.pid, signal.SIGKILL)
                break
        proc.join(30)
    finally:
        if proc.is_alive():
            proc.kill()
    assert proc.exitcode == -signal.SIGKILL
    before = {t.number: t for t in _trials(url)}
    out, plot = folder / "best.toml", folder / "study.png"
    args = ["sim", "tune", *TINY, "--storage", url, "--workers", str(min(2, tn._cpus())),
            "--out", str(out), "--plot", str(plot), "--json"]
    from bipedlab.cli import main

    printed = io.StringIO()
    with contextlib.redirect_stdout(printed):
        try:
            main(args)
        except SystemExit as exc:
            assert not exc.code
    return SimpleNamespace(url=url, before=before, after={t.number: t for t in _trials(url)},
                           out=out, plot=plot, delay=delay, summary=json.loads(printed.getvalue()))


def test_a_killed_study_keeps_its_trials_and_retries_the_cut_one(killed_and_resumed):
    r = killed_and_resumed
    summary = r.summary
    assert r.before[0].state.name == "COMPLETE" and r.before[1].state.name == "RUNNING"
    assert "outcome" not in r.before[1].user_attrs  # cut mid-walk: no outcome yet
    after = r.after
    # every completed trial kept, as it was
    for n, t in r.before.items():
        if t.state.name == "COMPLETE":
            assert after[n].state.name == "COMPLETE"
            assert (after[n].params, after[n].value) == (t.params, t.value)
    # the cut one failed, and retried with its values
    assert after[1].state.name == "FAIL"
    retries = [t for t in after.values() if t.system_attrs.get("failed_trial") == 1]
    assert len(retries) == 1 and retries[0].state.name == "COMPLETE"
    assert retries[0].params == r.before[1].params
    # the total asked for, none redone; the rerun's two trials by its two worker processes
    done = [t for t in after.values() if t.state.name == "COMPLETE"]
    assert len(done) == 3
    assert len({json.dumps(t.params, sort_keys=True) for t in done}) == 3
    assert summary["trials"] == {"COMPLETE": 3, "FAIL": 1} and summary["ran"] == 2
    for t in done:  # the violations are optuna's constraints too (what TPE and dashboards read)
        assert t.constraints == t.user_attrs["outcome"]["violations"]
    rerun = {t.user_attrs["worker"] for t in done if t.number > 1}
    assert before_worker(r) not in rerun and all(":" in w for w in rerun)


def before_worker(r):
    return r.before[0].user_attrs["worker"]


def test_the_first_trial_is_the_profile_and_walks_the_same_again(killed_and_resumed):
    robot = get_robot("af10")
    profile = robot_profile(robot)
    first = killed_and_resumed.after[0]
    space = search_space(robot, profile)
    assert first.params == profile_values(profile, space)
    stored = first.user_attrs["outcome"]
    again = simulate_command_walk(robot, gt.trial_commands("forward", profile, 0.5),
                                  profile=profile)
    assert stored["score"] == pytest.approx(gt.trial_score("forward", again), abs=0.0)
    assert stored["saturated_fraction"] == again.saturated_fraction
    assert stored["fell"] == again.fell and stored["steps"] == again.steps


def test_the_best_profile_is_a_profile_file_and_the_figure_is_written(killed_and_resumed):
    r = killed_and_resumed
    robot = get_robot("af10")
    trials = [t for t in r.after.values() if t.state.name == "COMPLETE"]
    read = load_profile(r.out, robot)
    best = tn._best([tn._record(t) for t in trials])
    assert read.walking == apply_values(robot_profile(robot), search_space(
        robot, robot_profile(robot)), best.values).walking
    assert read.walking.step_time == best.values["walking.step_time"]
    assert r.plot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_a_rerun_with_other_settings_is_refused_and_the_study_kept(killed_and_resumed, capsys):
    from bipedlab.cli import main

    before = len(_trials(killed_and_resumed.url))
    with pytest.raises(SystemExit) as exit_:
        main(["sim", "tune", *TINY, "--storage", killed_and_resumed.url, "--max-saturation", "0.3"])
    code, err = exit_.value.code, capsys.readouterr().err
    lines = err.strip().splitlines()
    assert code == 2 and len(lines) == 1 and "--study" in lines[0], err
    assert len(_trials(killed_and_resumed.url)) == before


# ---------------------------------------------------------------------------------------------
# Long form


@pytest.mark.slow
@requires_op3
def test_op3_study_killed_then_shared_by_two_commands_at_once(tmp_path):
    """The OP3 with a push and 4 s walks (BIPEDLAB_FULL=1): killed mid-walk, then continued by two
    commands at once, as from two shells (one with two workers); and TPE's constraints."""
    url = f"sqlite:///{tmp_path / 'op3.db'}"
    args = ["sim", "tune", "--robot", "op3", "--trials", "6", "--duration", "4", "--pushes", "1",
            "--heartbeat", "1", "--storage", url]
    from bipedlab.lipm import get_robot, robot_profile
    from bipedlab.sim.tune_space import search_space

    n_params = len(search_space(get_robot("op3"), robot_profile("op3")))  # all sampled: walking
    proc = multiprocessing.get_context("fork").Process(target=_cli_quietly, args=(args,))
    proc.start()
    while proc.is_alive():
        time.sleep(0.1)
        if not (tmp_path / "op3.db").exists():  # the command makes it (this poll would race it)
            continue
        try:
            trials = _trials(url, "op3-forward")
        except Exception:  # noqa: BLE001 - not created yet
            continue
        if any(t.state.name == "RUNNING" and t.number == 2 and len(t.params) == n_params
               for t in trials):
            time.sleep(random.uniform(0.0, 0.1))  # a walk that falls early lasts ~0.3 s here
            os.kill(proc.pid, signal.SIGKILL)
            break
    proc.join(30)
    assert proc.exitcode == -signal.SIGKILL
    before = {t.number: t for t in _trials(url, "op3-forward")}
    assert before[2].state.name == "RUNNING"  # cut before it completed (mid-walk, or as it ended)
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])}
    other = subprocess.Popen([sys.executable, "-m", "bipedlab", *args], env=env,
                             stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    result = tn.tune("op3", url, "forward", 6, duration=4.0, pushes=1, heartbeat=1, workers=2)
    assert other.wait(300) == 0, other.stderr.read().decode()
    after = {t.number: t for t in _trials(url, "op3-forward")}
    for n, t in before.items():
        if t.state.name == "COMPLETE":
            assert (after[n].params, after[n].value) == (t.params, t.value)
    assert after[2].state.name == "FAIL"
    assert [t.params for t in after.values() if t.system_attrs.get("failed_trial") == 2] == [
        before[2].params
    ]
    done = [t for t in after.values() if t.state.name == "COMPLETE"]
    assert len(done) == 6 == len(result.completed)
    assert len({json.dumps(t.params, sort_keys=True) for t in done}) == 6
    assert len({t.user_attrs["worker"] for t in done if t.number > 2}) >= 2
    tpe = tn.tune("op3", url, "forward", 3, study="tpe", sampler="tpe", duration=4.0, pushes=1)
    assert len(tpe.completed) == 3
    for t in optuna.load_study(study_name="tpe", storage=url).get_trials():
        assert t.constraints == t.user_attrs["outcome"]["violations"]
    assert all(math.isfinite(t.outcome.score) for t in tpe.completed)


def test_a_trial_just_failed_by_its_heartbeat_holds_its_place_until_its_retry_is_queued():
    """optuna fails a stale trial and queues its retry in two transactions: between them the
    failed trial counts as running (for at most RETRY_WAIT), so no fresh trial takes its place."""
    import datetime

    from optuna.trial import TrialState

    now = datetime.datetime.now()

    def trial(number, state, ago=0.0, retry_of=None):
        attrs = {} if retry_of is None else {"failed_trial": retry_of}
        done = now - datetime.timedelta(seconds=ago) if state == TrialState.FAIL else None
        return SimpleNamespace(number=number, state=state, datetime_complete=done,
                               system_attrs=attrs)

    cut = trial(1, TrialState.FAIL)
    assert tn._retry_pending([trial(0, TrialState.COMPLETE), cut]) == 1
    assert tn._retry_pending([cut, trial(2, TrialState.WAITING, retry_of=1)]) == 0
    assert tn._retry_pending([trial(1, TrialState.FAIL, ago=tn.RETRY_WAIT + 1)]) == 0
