"""Gaits found by search: a robot's walking profile optimised in MuJoCo with optuna.

**A trial** is one walk on command in MuJoCo with a profile whose searched parameters
(:mod:`bipedlab.sim.tune_space`) take the trial's values, scored and checked against constraints
measured in the same walk (:mod:`bipedlab.sim.gait_trial`: the objectives forward, sideways, turn,
sequence; no fall, standing at the end, servo saturation, CoP margin, pushes).

**How optuna sees them.** With the CMA-ES sampler (the default; optuna's
:class:`~optuna.samplers.CmaEsSampler`, its mean starting at the middle of the ranges and its
step at a sixth of them, its categorical parameters left to TPE) the trial's value is the score
less a penalty, ``score - scale x sum of violations``, ``scale`` the objective's command (1 for
``sequence``): CMA-ES has no constraint handling of its own. With TPE
(:class:`~optuna.samplers.TPESampler`) the value is the score, and the violations, which every
trial records as optuna's constraints (``Trial.set_constraint``), steer it: optuna's own
constrained optimisation.

**A study** (:func:`tune`) lives in an optuna RDB storage (``sqlite:///FILE.db``, or a
PostgreSQL/MySQL URL): every trial is written there as it starts and ends, so a study is resumable
and parallel by construction. ``trials`` is the total: the same call again continues the study up
to it (a study of 10 trials asked for 20 runs 10 more), and ``workers`` processes (a process pool on
this machine, each loading the robot once), or any number of processes on other machines with the
same storage URL and study name (optuna's distributed mode), share it. Each running trial beats a
heartbeat into the storage (every ``heartbeat`` s); a trial whose heartbeat stopped for
:data:`GRACE_HEARTBEATS` beats (its process killed, its machine gone) is marked failed by the next
worker and retried with the same values (optuna's ``RetryHeartbeatStaleTrialCallback``, at most
:data:`MAX_RETRY` times); a trial interrupted by Ctrl-C is marked failed and queued for retry the
same way. A study's first trial is the profile itself. A study remembers what it searches (robot,
objective, limits, search space, the base profile): a call with other settings under the same study
name is refused.

**The result** (:class:`TuneResult`): every trial, the best (the feasible trial of the highest score;
without one the least infeasible), the best profile (a file ``bipedlab sim walk --profile`` reads),
the parameters' importance (optuna's PED-ANOVA evaluator, which needs no scikit-learn, on the
penalised value), the Pareto front of score against saturation (:meth:`TuneResult.pareto`).
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import socket
import time
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from bipedlab.errors import BipedlabError, OptionalDependencyError, ParameterError, check_range
from bipedlab.lipm.profile import PROFILE_MARKER, RobotProfile, robot_profile
from bipedlab.lipm.robots import Robot, get_robot
from bipedlab.sim.gait_trial import (
    MAX_SATURATION,
    OBJECTIVES,
    PUSH_IMPULSE,
    UNITS,
    VIOLATIONS,
    TrialOutcome,
    check_command,
    check_pushes,
    evaluate,
    score_scale,
    trial_commands,
)
from bipedlab.sim.tune_space import SearchParam, apply_values, profile_values, search_space

SAMPLERS = ("cmaes", "tpe")
"""optuna's CMA-ES (penalty) or TPE (constraints)."""

STORAGE_DIALECTS = ("sqlite", "postgresql", "mysql")
"""The RDB storages a study may live in."""

HEARTBEAT = 10
"""Seconds between a running trial's heartbeats."""

GRACE_HEARTBEATS = 3
"""A trial whose heartbeat is this many beats old is failed and retried."""

MAX_RETRY = 3
"""How often one trial's values are retried after it was cut."""

RETRY_WAIT = 2.0
"""Seconds a trial just failed by its heartbeat counts as running, its retry not yet queued."""

CREATION_WAIT = 50
"""Tenths of a second a process waits for the settings of a study another one has just made."""

STORAGE_ATTEMPTS = 5
"""How often a storage is opened before its error counts (processes racing to create it)."""

IMPORTANCE_TRIALS = 8
"""Completed trials needed before the importances are computed."""

TUNE_FORMAT = "bipedlab gait search v1"

__all__ = [
    "GRACE_HEARTBEATS",
    "HEARTBEAT",
    "MAX_RETRY",
    "RETRY_WAIT",
    "SAMPLERS",
    "STORAGE_DIALECTS",
    "TrialRecord",
    "TuneResult",
    "TuneSettings",
    "check_options",
    "check_storage",
    "tune",
]


def _optuna():
    try:
        import optuna
    except ImportError:
        raise OptionalDependencyError("optuna", "tune", "a gait search") from None
    return optuna


# ---------------------------------------------------------------------------------------------
# What a study searches


@dataclass(frozen=True)
class TuneSettings:
    """What a study searches, and what identifies it in its storage.

    Attributes
    ----------
    robot : str
        The robot's name.
    objective : str
        One of :data:`OBJECTIVES`.
    duration : float or None
        How long the command is held, s; ``None``: :data:`DEFAULT_DURATION` (``sequence``: the
        table as it is).
    command : float or None
        The constant command, m/s or rad/s; ``None``: the profile's limit on the axis.
    pushes : int
    push_impulse : float
        N s.
    max_saturation : float
    min_cop_margin : float
        m.
    sampler : str
        One of :data:`SAMPLERS`.
    space : tuple[SearchParam, ...]
    profile : RobotProfile
        The profile the trials change.
    """

    robot: str
    objective: str
    duration: float | None
    command: float | None
    pushes: int
    push_impulse: float
    max_saturation: float
    min_cop_margin: float
    sampler: str
    space: tuple[SearchParam, ...]
    profile: RobotProfile = field(repr=False)

    def to_json(self) -> dict:
        """The settings as plain JSON (the storage's record of them)."""
        return json.loads(
            json.dumps(
                {
                    "format": TUNE_FORMAT,
                    "robot": self.robot,
                    "objective": self.objective,
                    "duration": self.duration,
                    "command": self.command,
                    "pushes": self.pushes,
                    "push_impulse": self.push_impulse,
                    "max_saturation": self.max_saturation,
                    "min_cop_margin": self.min_cop_margin,
                    "sampler": self.sampler,
                    "space": [p.describe() for p in self.space],
                    "profile": self.profile.to_dict(),
                }
            )
        )


# ---------------------------------------------------------------------------------------------
# The result


@dataclass(frozen=True)
class TrialRecord:
    """One stored trial.

    Attributes
    ----------
    number : int
    state : str
        optuna's ``COMPLETE``, ``FAIL``, ``RUNNING`` or ``WAITING``.
    values : dict
        The searched parameters' values by name.
    outcome : TrialOutcome or None
        ``None`` until the trial completes.
    value : float or None
        What the sampler saw (CMA-ES: the penalised score; TPE: the score).
    retry_of : int or None
        The trial this one retries (cut mid-walk).
    seconds : float or None
        Wall-clock time of the trial.
    """

    number: int
    state: str
    values: dict
    outcome: TrialOutcome | None
    value: float | None
    retry_of: int | None
    seconds: float | None

    def to_json(self) -> dict:
        return {
            "number": self.number,
            "state": self.state,
            "values": dict(self.values),
            "value": self.value,
            "retry_of": self.retry_of,
            "seconds": self.seconds,
            **(
                {}
                if self.outcome is None
                else {**self.outcome.to_json(), "feasible": self.outcome.feasible}
            ),
        }


@dataclass(frozen=True)
class TuneResult:
    """A study as its storage holds it, and what it found.

    Attributes
    ----------
    study : str
    storage : str
        The storage URL.
    settings : TuneSettings
    trials : tuple[TrialRecord, ...]
        Every trial, by number.
    best : TrialRecord or None
        The best completed trial (the module docstring).
    best_profile : RobotProfile or None
        The base profile with the best trial's values.
    importance : dict[str, float]
        Each searched parameter's importance (PED-ANOVA, summing to 1); empty below
        :data:`IMPORTANCE_TRIALS` completed trials.
    elapsed : float
        Wall-clock time of this call, s.
    ran : int
        Trials this call completed.
    out, plot : Path or None
        The files written.
    """

    study: str
    storage: str
    settings: TuneSettings
    trials: tuple[TrialRecord, ...]
    best: TrialRecord | None
    best_profile: RobotProfile | None
    importance: dict
    elapsed: float
    ran: int
    out: Path | None = None
    plot: Path | None = None

    @property
    def unit(self) -> str:
        """The score's unit (``""`` for the sequence's tracking)."""
        return UNITS[self.settings.objective]

    @property
    def constraints(self) -> tuple[str, ...]:
        """The constraints' names (:data:`VIOLATIONS`)."""
        return VIOLATIONS

    @property
    def completed(self) -> tuple[TrialRecord, ...]:
        """The completed trials."""
        return tuple(t for t in self.trials if t.state == "COMPLETE" and t.outcome is not None)

    @property
    def baseline(self) -> TrialRecord | None:
        """The completed trial of the profile's own values (the study's first), or None."""
        own = profile_values(self.settings.profile, self.settings.space)
        return next((t for t in self.completed if t.values == own), None)

    def pareto(self) -> tuple[TrialRecord, ...]:
        """The completed trials that meet every constraint but saturation and that no other such
        trial beats in both score (higher) and saturated fraction (lower), by saturation.

        Written out (a sort and a scan) rather than taken from optuna: the study has one objective,
        and this view is of two measured quantities."""
        ok = [
            t for t in self.completed
            if all(v == 0 for k, v in t.outcome.violations.items() if k != "saturation")
            and math.isfinite(t.outcome.saturated_fraction)
        ]
        ok.sort(key=lambda t: (t.outcome.saturated_fraction, -t.outcome.score))
        front, best = [], -math.inf
        for t in ok:
            if t.outcome.score > best:
                front.append(t)
                best = t.outcome.score
        return tuple(front)

    def summary(self) -> dict:
        """Plain JSON: the study, the counts of trials by state, the best trial (its values and
        constraint figures), the baseline, the importances, the Pareto front and every trial."""
        states: dict[str, int] = {}
        for t in self.trials:
            states[t.state] = states.get(t.state, 0) + 1
        s = self.settings
        return {
            "study": self.study,
            "storage": self.storage,
            "robot": s.robot,
            "objective": s.objective,
            "unit": UNITS[s.objective],
            "sampler": s.sampler,
            "duration": s.duration,
            "pushes": s.pushes,
            "max_saturation": s.max_saturation,
            "min_cop_margin": s.min_cop_margin,
            "trials": states,
            "ran": self.ran,
            "elapsed": self.elapsed,
            "best": None if self.best is None else self.best.to_json(),
            "baseline": None if self.baseline is None else self.baseline.to_json(),
            "space": [p.describe() for p in s.space],
            "importance": dict(self.importance),
            "pareto": [t.number for t in self.pareto()],
            "out": None if self.out is None else str(self.out),
            "plot": None if self.plot is None else str(self.plot),
            "all_trials": [t.to_json() for t in self.trials],
        }


def _outcome(attrs: dict) -> TrialOutcome | None:
    data = attrs.get("outcome")
    if data is None:
        return None
    nan = {"saturated_fraction", "min_cop_margin"}
    return TrialOutcome(**{k: (math.nan if v is None and k in nan else v) for k, v in data.items()
                           if k in TrialOutcome.__dataclass_fields__})


def _record(t) -> TrialRecord:
    seconds = None
    if t.datetime_start is not None and t.datetime_complete is not None:
        seconds = (t.datetime_complete - t.datetime_start).total_seconds()
    return TrialRecord(
        t.number, t.state.name, dict(t.params), _outcome(t.user_attrs),
        t.value if t.state.name == "COMPLETE" else None, t.system_attrs.get("failed_trial"),
        seconds,
    )


def _best(records: Sequence[TrialRecord]) -> TrialRecord | None:
    done = [t for t in records if t.state == "COMPLETE" and t.outcome is not None]
    if not done:
        return None
    feasible = [t for t in done if t.outcome.feasible]
    if feasible:
        return max(feasible, key=lambda t: (t.outcome.score, -t.number))
    return min(done, key=lambda t: (t.outcome.violation, -t.outcome.score, t.number))


def _importance(study) -> dict:
    optuna = _optuna()
    done = study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.COMPLETE,))
    done = [t for t in done if "penalised" in t.user_attrs]
    if len(done) < IMPORTANCE_TRIALS:
        return {}
    evaluator = optuna.importance.PedAnovaImportanceEvaluator(
        target_quantile=max(0.1, min(0.5, 5.0 / len(done)))
    )
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        imp = optuna.importance.get_param_importances(
            study, evaluator=evaluator, target=lambda t: -t.user_attrs["penalised"],
            normalize=True,
        )
    return {k: float(v) for k, v in imp.items()}


# ---------------------------------------------------------------------------------------------
# The study


def check_storage(url: str) -> str:
    """``url`` if it is a storage a study may live in: ``sqlite:///FILE`` (a file, its folder
    writable, an existing file an SQLite database) or a ``postgresql``/``mysql`` URL (with any
    SQLAlchemy driver, ``postgresql+psycopg2://``).

    Raises
    ------
    ParameterError
        (keyword ``storage``) otherwise.
    """
    valid = "an RDB URL: sqlite:///FILE.db, postgresql://USER@HOST/DB or mysql://USER@HOST/DB"
    if not isinstance(url, str) or "://" not in url:
        raise ParameterError("storage", url, valid)
    scheme, rest = url.split("://", 1)
    if scheme.split("+", 1)[0].lower() not in STORAGE_DIALECTS:
        raise ParameterError("storage", url, valid)
    if scheme.lower().startswith("sqlite"):
        file = rest[1:] if rest.startswith("/") else ""
        if not file or file.startswith(":memory:") or "?" in file:
            raise ParameterError(
                "storage", url, "sqlite:///FILE.db (a file: a study in memory is neither "
                "resumable nor shared)",
            )
        from bipedlab._io import check_out_file

        path = check_out_file("storage", file)
        if path.exists() and path.stat().st_size > 0:
            with path.open("rb") as fh:
                if fh.read(16) != b"SQLite format 3\x00":
                    raise ParameterError(
                        "storage", url, "a new file or an SQLite database",
                        "it exists and is not one: not touched",
                    )
    return url


def _cpus() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return os.cpu_count() or 1


def _check_int(name: str, value, low: int, high: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or value != int(value):
        raise ParameterError(name, value, f"a whole number in [{low}, {high}]")
    check_range(name, value, low, high)
    return int(value)


def _storage(url: str, heartbeat: int):
    optuna = _optuna()
    kwargs = {"connect_args": {"timeout": 120}} if url.lower().startswith("sqlite") else {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
        retry = optuna.storages.RetryHeartbeatStaleTrialCallback(max_retry=MAX_RETRY)
        for attempt in range(STORAGE_ATTEMPTS):
            try:
                storage = optuna.storages.RDBStorage(
                    url,
                    engine_kwargs=kwargs,
                    heartbeat_interval=heartbeat,
                    grace_period=GRACE_HEARTBEATS * heartbeat,
                    heartbeat_stale_trial_callback=retry,
                )
                break
            except Exception as exc:  # noqa: BLE001 - below: SQLAlchemy's errors only
                # processes opening a new storage at once race to create its tables: the loser
                # finds them made by the winner on its next try (SQLAlchemy's error, or optuna's
                # wrapping of it)
                racing = type(exc).__module__.startswith(("sqlalchemy", "optuna"))
                if not racing or attempt == STORAGE_ATTEMPTS - 1:
                    raise
                time.sleep(0.2 * (attempt + 1))
    if url.lower().startswith("sqlite"):
        _immediate_transactions(storage.engine)
    return storage


def _immediate_transactions(engine) -> None:
    """Make every SQLite transaction take the write lock when it begins (SQLAlchemy's recipe for
    pysqlite): SQLite ignores the ``SELECT ... FOR UPDATE`` with which optuna claims a queued
    trial, so two processes could otherwise both claim it and walk the same trial twice.

    And the file in write-ahead-log mode, synced at checkpoints (``synchronous=NORMAL``): a trial
    writes some 30 small transactions (each parameter, attribute and constraint), and in the
    default mode each one waited for the disk, one worker at a time. A killed process loses
    nothing (the log is in the operating system's cache); a power cut may lose the last
    transactions, never the file's consistency. WAL needs the file on a local disk (not NFS)."""
    from sqlalchemy import event

    @event.listens_for(engine, "connect")
    def _no_implicit_begin(dbapi_connection, record):
        import sqlite3

        dbapi_connection.isolation_level = None
        try:  # the switch needs the file to itself: another process's connection switches it
            dbapi_connection.execute("PRAGMA journal_mode=WAL")
        except sqlite3.OperationalError:
            pass
        dbapi_connection.execute("PRAGMA synchronous=NORMAL")

    @event.listens_for(engine, "begin")
    def _begin_immediate(connection):
        connection.exec_driver_sql("BEGIN IMMEDIATE")

    engine.dispose()  # the connections opened so far lack the first listener


def _sampler(settings: TuneSettings, seed: int):
    optuna = _optuna()
    numeric = [p for p in settings.space if p.choices is None]
    if settings.sampler == "cmaes" and numeric:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
            return optuna.samplers.CmaEsSampler(
                seed=seed,
                n_startup_trials=1,
                independent_sampler=optuna.samplers.TPESampler(seed=seed),
                warn_independent_sampling=False,
            )
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
        return optuna.samplers.TPESampler(seed=seed)


def _open_study(url: str, name: str, settings: TuneSettings, heartbeat: int):
    """The study ``name`` in the storage: created (its settings recorded, the profile's values
    queued as its first trial) or, when it exists, checked to be of the same settings."""
    optuna = _optuna()
    try:
        storage = _storage(url, heartbeat)
        try:
            study = optuna.create_study(storage=storage, study_name=name, direction="maximize")
            created = True
        except optuna.exceptions.DuplicatedStudyError:
            study = optuna.load_study(study_name=name, storage=storage)
            created = False
    except (ImportError, OSError) as exc:
        raise ParameterError("storage", url, "a storage that can be opened", str(exc)) from None
    except Exception as exc:  # noqa: BLE001 - SQLAlchemy's errors (a server down, bad credentials)
        if type(exc).__module__.startswith(("sqlalchemy", "optuna")):
            hint = " ".join(str(exc).split())[:200]
            raise ParameterError("storage", url, "a storage that can be opened", hint) from None
        raise
    mine = settings.to_json()
    held = study.user_attrs.get("bipedlab")
    # a process that made the study a moment ago records its settings next: wait for them, so
    # that two commands started together queue the profile's trial once
    waited = 0
    while held is None and not created and not study.trials and waited < CREATION_WAIT:
        time.sleep(0.1)
        waited += 1
        held = study.user_attrs.get("bipedlab")
    if held is None:
        if study.trials:
            raise ParameterError(
                "study", name, "a study bipedlab made, or a new name",
                "it holds trials that are not a gait search: not touched",
            )
        study.set_user_attr("bipedlab", mine)
        study.enqueue_trial(profile_values(settings.profile, settings.space), skip_if_exists=True)
    elif held != mine:
        differ = sorted(k for k in set(held) | set(mine) if held.get(k) != mine.get(k))
        raise ParameterError(
            "study", name, "the settings it was made with, or another study name",
            "it searches with other " + ", ".join(differ) + ": not changed",
        )
    return study


@dataclass(frozen=True)
class _Job:
    """What a worker process needs (pickled to it)."""

    storage: str
    study: str
    robot: Robot
    model: Any
    settings: TuneSettings
    trials: int
    seed: int
    heartbeat: int


def _work(job: _Job, on_trial: Callable | None = None) -> int:
    """Run trials of the study until it holds ``job.trials`` completed ones; the number this call
    completed."""
    optuna = _optuna()
    from bipedlab.sim.models import SimModel, load_sim_model

    states = optuna.trial.TrialState
    s = job.settings
    storage = _storage(job.storage, job.heartbeat)
    study = optuna.load_study(study_name=job.study, storage=storage)
    # a sampler seeded apart from every other worker's and from the trials already drawn: TPE's
    # random start would otherwise draw the same values again after a resume
    study.sampler = _sampler(s, job.seed + len(study.trials))
    sim = job.model if isinstance(job.model, SimModel) else load_sim_model(job.robot, job.model)
    scale = score_scale(s.objective, s.profile, s.command)
    current: list[int] = []

    def objective(trial) -> float:
        current[:] = [trial.number]
        values = {}
        for p in s.space:
            if p.choices is not None:
                values[p.name] = trial.suggest_categorical(p.name, list(p.choices))
            else:
                values[p.name] = trial.suggest_float(p.name, p.low, p.high)
        profile = apply_values(s.profile, s.space, values)
        cpu = time.process_time()
        out = evaluate(
            job.robot, profile, s.objective, duration=s.duration, command=s.command,
            pushes=s.pushes,
            push_impulse=s.push_impulse, max_saturation=s.max_saturation,
            min_cop_margin=s.min_cop_margin, model=sim,
        )
        trial.set_user_attr("outcome", out.to_json())
        trial.set_user_attr("worker", f"{socket.gethostname()}:{os.getpid()}")
        trial.set_user_attr("cpu_seconds", time.process_time() - cpu)
        trial.set_user_attr("penalised", out.penalised(scale))
        for name in VIOLATIONS:  # optuna's constraints (TPE's constrained optimisation)
            trial.set_constraint(name, out.violations[name])
        return out.penalised(scale) if s.sampler == "cmaes" else out.score

    callbacks = [] if on_trial is None else [lambda st, ft: on_trial(ft)]
    ran = 0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
        # recorded for TPE and for a dashboard's view of feasibility; CMA-ES sees the penalty
        warnings.filterwarnings("ignore", "Constraints have been set, but CmaEsSampler")
        while True:
            optuna.storages.fail_stale_trials(study)
            trials = study.get_trials(deepcopy=False)
            done = sum(t.state == states.COMPLETE for t in trials)
            running = sum(t.state == states.RUNNING for t in trials) + _retry_pending(trials)
            if done >= job.trials:
                return ran
            if done + running >= job.trials:  # the rest is running here or elsewhere, or stale
                time.sleep(min(1.0, job.heartbeat / 2))
                continue
            try:
                study.optimize(objective, n_trials=1, callbacks=callbacks)
            except KeyboardInterrupt:  # queued again as a trial cut by a kill would be
                cut = [t for t in study.get_trials(deepcopy=False) if t.number in current]
                if cut and cut[0].state == states.FAIL:
                    storage.get_heartbeat_stale_trial_callback()(study, cut[0])
                raise
            ran += 1


def _retry_pending(trials) -> int:
    """Trials failed by their heartbeat a moment ago whose retry is not queued yet: optuna fails a
    stale trial and queues its retry in two transactions, and a worker that looked between them
    would start a fresh trial in the retry's place (the retry then never ran)."""
    import datetime

    from optuna.trial import TrialState

    retried = {t.system_attrs.get("failed_trial") for t in trials}
    now = datetime.datetime.now()
    return sum(
        1
        for t in trials
        if t.state == TrialState.FAIL
        and t.number not in retried
        and t.datetime_complete is not None
        and (now - t.datetime_complete).total_seconds() < RETRY_WAIT
    )


def _work_in_process(job: _Job) -> tuple[int, str]:
    """A pool worker: ``(trials completed, "")``, or ``(0, error)`` for a bipedlab error (whose
    exception would not survive the way back)."""
    _optuna().logging.set_verbosity(_optuna().logging.ERROR)
    try:
        return _work(job), ""
    except BipedlabError as exc:
        return 0, str(exc)


def _result(study, url: str, settings: TuneSettings, elapsed: float, ran: int) -> TuneResult:
    records = tuple(_record(t) for t in sorted(study.get_trials(deepcopy=False),
                                                key=lambda t: t.number))
    best = _best(records)
    best_profile = None
    if best is not None:
        best_profile = apply_values(
            settings.profile, settings.space, best.values,
            f"tuned: study {study.study_name}, trial {best.number} ({settings.objective} "
            f"{best.outcome.score:.4g} {UNITS[settings.objective]}".rstrip() + ")",
        )
    return TuneResult(
        study.study_name, url, settings, records, best, best_profile, _importance(study),
        elapsed, ran,
    )


def check_options(
    *,
    objective: str = "forward",
    trials: int = 20,
    storage: str | None = None,
    workers: int = 1,
    sampler: str = "cmaes",
    pushes: int = 2,
    push_impulse: float = PUSH_IMPULSE,
    max_saturation: float = MAX_SATURATION,
    min_cop_margin: float = 0.0,
    heartbeat: int = HEARTBEAT,
    seed: int = 0,
    duration: float | None = None,
    command: float | None = None,
    out: str | os.PathLike | None = None,
    plot: str | os.PathLike | None = None,
) -> dict:
    """Check what :func:`tune` takes besides the robot, before any work (the CLI calls it before
    it loads the robot).

    Returns
    -------
    dict
        The values by keyword, whole numbers as ``int``, ``out`` and ``plot`` as paths.

    Raises
    ------
    ParameterError
        Naming the keyword (see :func:`tune`).
    """
    from bipedlab._io import check_out_figure, check_owned, first_line_is

    if objective not in OBJECTIVES:
        raise ParameterError("objective", objective, " or ".join(OBJECTIVES))
    if sampler not in SAMPLERS:
        raise ParameterError("sampler", sampler, " or ".join(SAMPLERS))
    out_values = {
        "objective": objective,
        "sampler": sampler,
        "trials": _check_int("trials", trials, 1, 100000),
        "storage": None if storage is None else check_storage(storage),
        "workers": _check_int("workers", workers, 1, _cpus()),
        "pushes": _check_int("pushes", pushes, 0, 50),
        "push_impulse": check_range(
            "push_impulse", push_impulse, 0.0, 100.0, low_open=True, unit="N s"
        ),
        "max_saturation": check_range("max_saturation", max_saturation, 0.0, 1.0),
        "min_cop_margin": check_range("min_cop_margin", min_cop_margin, -0.1, 0.1, unit="m"),
        "heartbeat": _check_int("heartbeat", heartbeat, 1, 3600),
        "seed": _check_int("seed", seed, 0, 2**31 - 1),
        "duration": None if duration is None else check_range(
            "duration", duration, 0.0, 600.0, low_open=True, unit="s"
        ),
    }
    out_values["command"] = check_command(objective, command)
    out_values["out"] = None if out is None else check_owned(
        "out", out, first_line_is(PROFILE_MARKER), (".toml",)
    )
    out_values["plot"] = None if plot is None else check_out_figure(
        "plot", plot, (".png", ".svg", ".pdf")
    )
    return out_values


def tune(
    robot: Robot | str,
    storage: str,
    objective: str = "forward",
    trials: int = 20,
    study: str | None = None,
    workers: int = 1,
    *,
    profile: RobotProfile | None = None,
    model=None,
    duration: float | None = None,
    command: float | None = None,
    pushes: int = 2,
    push_impulse: float = PUSH_IMPULSE,
    max_saturation: float = MAX_SATURATION,
    min_cop_margin: float = 0.0,
    sampler: str = "cmaes",
    params: Sequence[str] | str | None = None,
    seed: int = 0,
    heartbeat: int = HEARTBEAT,
    out: str | os.PathLike | None = None,
    plot: str | os.PathLike | None = None,
    progress: Callable[[int, int, str], None] | None = None,
) -> TuneResult:
    """Search the robot's walking parameters in MuJoCo, or continue the search (the module
    docstring).

    Parameters
    ----------
    robot : Robot or str
    storage : str
        An RDB URL (:func:`check_storage`): ``sqlite:///tune.db``, ``postgresql://...``.
    objective : str
        One of :data:`OBJECTIVES`.
    trials : int
        Completed trials the study should hold (the total, not this call's share).
    study : str, optional
        The study's name; default ``"<robot>-<objective>"``.
    workers : int
        Processes on this machine (1: this one), at most its CPU count.
    profile : RobotProfile, optional
        The profile the search starts from (default :func:`bipedlab.lipm.profile.robot_profile`).
    model : SimModel or path-like, optional
        The robot's MuJoCo model (worker processes load it again).
    duration, command, pushes, push_impulse, max_saturation, min_cop_margin
        Each trial's command length (s), command (m/s or rad/s; default the profile's limit on
        the axis), pushes (count, N s) and limits (share, m): see :func:`evaluate`.
    sampler : str
        One of :data:`SAMPLERS`.
    params : sequence of str or ``"all"``, optional
        What is searched (:func:`bipedlab.sim.tune_space.search_space`).
    seed : int
        The sampler's seed.
    heartbeat : int
        Seconds between a running trial's heartbeats (a trial silent for
        :data:`GRACE_HEARTBEATS` of them is retried).
    out : path-like, optional
        Write the best profile there (TOML; only over a profile file bipedlab wrote).
    plot : path-like, optional
        Write the study's figure there (:func:`bipedlab.viz.tune_plots.plot_tuning`).
    progress : callable, optional
        ``progress(done, total, text)`` after every finished trial.

    Returns
    -------
    TuneResult

    Notes
    -----
    With ``workers > 1`` the worker processes are spawned (a forked SQLAlchemy pool or MuJoCo
    state is not safe to share), and a spawned process imports the script that started it: a
    script calls :func:`tune` under ``if __name__ == "__main__":``, as every script using
    :mod:`multiprocessing` must. The SQLite transactions take the database's write lock when they
    begin (SQLite ignores the ``SELECT ... FOR UPDATE`` with which optuna claims a queued trial).

    Raises
    ------
    ParameterError
        Naming the argument: an unknown objective or sampler, trials < 1, a storage that is not an
        RDB URL or cannot be opened, workers outside [1, CPU count], a study of other settings, an
        unwritable ``out`` or ``plot``, pushes that do not fit in the command.
    """
    checked = check_options(
        objective=objective, trials=trials, storage=storage, workers=workers, sampler=sampler,
        pushes=pushes, push_impulse=push_impulse, max_saturation=max_saturation,
        min_cop_margin=min_cop_margin, heartbeat=heartbeat, seed=seed, duration=duration,
        command=command, out=out, plot=plot,
    )
    trials, workers, pushes, heartbeat, seed = (
        checked[k] for k in ("trials", "workers", "pushes", "heartbeat", "seed")
    )
    duration, out_path, plot_path = checked["duration"], checked["out"], checked["plot"]
    _optuna()
    robot = get_robot(robot)
    profile = profile if profile is not None else robot_profile(robot)
    space = search_space(robot, profile, params)
    check_pushes(pushes, trial_commands(objective, profile, duration, command), space, profile)
    name = study or f"{robot.name}-{objective}"
    if not isinstance(name, str) or not name.strip() or len(name) > 200:
        raise ParameterError("study", name, "a name of 1 to 200 characters")
    settings = TuneSettings(
        robot.name, objective, duration, None if command is None else float(command), pushes,
        float(push_impulse), float(max_saturation),
        float(min_cop_margin), sampler, space, profile,
    )
    with _quiet_optuna():
        return _run(storage, name, settings, robot, model, trials, workers, seed, heartbeat,
                    out_path, plot_path, progress)


@contextlib.contextmanager
def _quiet_optuna():
    """optuna's log lines (a study created, a trial finished or failed, with a traceback for
    Ctrl-C) off: ``progress`` says it here, and an error that stops the study is raised."""
    logging = _optuna().logging
    verbosity = logging.get_verbosity()
    logging.set_verbosity(logging.ERROR)
    try:
        yield
    finally:
        logging.set_verbosity(verbosity)


def _run(storage, name, settings, robot, model, trials, workers, seed, heartbeat, out_path,
         plot_path, progress) -> TuneResult:
    held = _open_study(storage, name, settings, heartbeat)
    job = _Job(storage, name, robot, model, settings, trials, seed, heartbeat)
    start = time.perf_counter()
    seen: set[int] = set()

    def report(ft) -> None:
        if progress is None or ft.number in seen or ft.state.name not in ("COMPLETE", "FAIL"):
            return
        seen.add(ft.number)
        done = sum(t.state.name == "COMPLETE" for t in held.get_trials(deepcopy=False))
        progress(min(done, trials), trials, _describe(ft, settings))

    if progress is not None:
        for t in held.get_trials(deepcopy=False):
            if t.state.name in ("COMPLETE", "FAIL"):
                seen.add(t.number)
        done = sum(t.state.name == "COMPLETE" for t in held.get_trials(deepcopy=False))
        progress(min(done, trials), trials, f"study {name}: {done} of {trials} trials done")
    if workers == 1:
        ran = _work(job, report)
    else:
        ran = _pool(job, workers, held, report)
    result = _result(held, storage, settings, time.perf_counter() - start, ran)
    if out_path is not None and result.best_profile is not None:
        result.best_profile.to_toml(out_path, "out")
        result = replace(result, out=out_path)
    if plot_path is not None:
        from bipedlab.viz.tune_plots import plot_tuning

        result = replace(result, plot=plot_tuning(result, plot_path))
    return result


def _pool(job: _Job, workers: int, study, report) -> int:
    """``workers`` processes on the study (spawned: a forked SQLAlchemy pool or MuJoCo state is not
    safe to share), the progress read from the storage meanwhile."""
    import multiprocessing
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait

    jobs = [
        _Job(job.storage, job.study, job.robot,
             job.model if isinstance(job.model, (str, os.PathLike)) else None,
             job.settings, job.trials, job.seed + 1000 * i, job.heartbeat)
        for i in range(workers)
    ]
    ran = 0
    with ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn")) as pool:
        pending = {pool.submit(_work_in_process, j) for j in jobs}
        try:
            while pending:
                finished, pending = wait(pending, timeout=1.0, return_when=FIRST_COMPLETED)
                for t in study.get_trials(deepcopy=False):
                    report(t)
                for f in finished:
                    n, error = f.result()
                    if error:
                        raise BipedlabError(error)
                    ran += n
        except BaseException:
            for f in pending:
                f.cancel()
            raise
    return ran


def _describe(ft, settings: TuneSettings) -> str:
    """One finished trial in words."""
    if ft.state.name != "COMPLETE":
        return f"trial {ft.number}: {ft.state.name.lower()}"
    out = _outcome(ft.user_attrs)
    unit = UNITS[settings.objective]
    text = f"trial {ft.number}: score {out.score:+.3f} {unit}".rstrip()
    if out.feasible:
        return text + ", feasible"
    broken = ", ".join(k for k in VIOLATIONS if out.violations[k] > 0)
    return text + f", violates {broken}"
