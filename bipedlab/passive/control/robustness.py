"""Robustness of the stabilized walker: how large a perturbation it survives.

For each perturbation direction (the six state directions, both signs, and a few seeded random unit
directions) and each controller (pole placement, LQR, each with and without a torque limit, beside
the passive walker), :func:`survival_margin` bisects on the magnitude ``m`` for the largest initial
perturbation ``x0 = x* + m d`` from which the walker survives ``n_steps`` steps. Bisection runs in log
space between ``min_magnitude`` and ``max_magnitude`` to a relative tolerance; a walk that has
converged (``|x - x*| < 1e-7``, deep inside the linear regime; only for a stable closed loop) counts as
survived without walking the rest.
Survival need not be monotone in ``m``: the margin is the edge of the connected surviving interval
that bisection finds.

Magnitudes are 2-norms in state coordinates (rad and rad/s mixed). A perturbation along ``th1`` or
``th2`` alone starts the walker off the section ``th1 + th2 = 2 gamma`` (swing foot off the ground).

The passive walker's gait is unstable (eigenvalue 68.9), so it survives 100 steps from no
perturbation above round-off: its margin is 0; the study records instead how many steps it walks
from each magnitude (``passive_steps``).

:func:`robustness_study` writes ``robustness.json`` in ``out`` after every margin (atomically: a
temporary file then ``os.replace``) and resumes from it;
:func:`bipedlab.viz.passive_analysis.plot_robustness` draws the figure.
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np

from bipedlab._io import write_json
from bipedlab.errors import ParameterError, check_range, check_seed
from bipedlab.passive.analysis.gaits import find_gait
from bipedlab.passive.analysis.orbits import PeriodicOrbit
from bipedlab.passive.control.closed_loop import closed_loop_walk
from bipedlab.passive.control.stabilizer import Stabilizer, stabilize
from bipedlab.passive.models.base import WalkerModel

RESULTS_FILE = "robustness.json"
FIGURE_FILE = "robustness.png"
#: a stabilized walk whose error falls below this has converged (deep in the linear regime, where
#: the torque is ~1e-5 N m): it survives without walking the remaining steps
CONVERGED = 1e-7
#: magnitudes at which the passive walker's steps-before-fall are recorded
PASSIVE_MAGNITUDES = tuple(10.0 ** np.arange(-9, 0))
#: torque limit of the limited runs, N m: binding for perturbations above ~1e-2 (gains are ~40 N m/rad)
DEFAULT_TORQUE_LIMIT = 0.3


@dataclass(frozen=True)
class Margin:
    """The largest surviving perturbation along one direction, for one controller.

    Attributes
    ----------
    controller : str
        ``"none"`` (passive), ``"pole"`` or ``"lqr"``.
    torque_limit : float | None
        N m, or None for no limit.
    direction : str
        ``"+th1"``, ``"-dth3"``, ``"random 0"``...
    vector : list[float]
        The unit direction ``d`` in state coordinates.
    margin : float
        Largest magnitude found to survive (0 if even ``min_magnitude`` falls).
    failed_at : float | None
        Smallest magnitude found to fall (None if ``max_magnitude`` survives).
    evaluations : int
        Walks simulated.
    """

    controller: str
    torque_limit: float | None
    direction: str
    vector: list[float]
    margin: float
    failed_at: float | None
    evaluations: int

    @property
    def key(self) -> str:
        """``controller|torque_limit|direction``: the margin's name in ``robustness.json``."""
        return margin_key(self.controller, self.torque_limit, self.direction)


@dataclass(frozen=True)
class RobustnessStudy:
    """Results of :func:`robustness_study`.

    Attributes
    ----------
    config : dict
        The study's settings (a rerun with other settings in the same folder is refused).
    margins : tuple of Margin
        One per controller configuration and direction.
    passive_magnitudes : tuple of float
        Perturbation magnitudes the passive walker was started from (2-norms, rad and rad/s mixed).
    passive_steps : dict of str to list of int
        ``passive_steps[direction][i]``: steps it walked from ``passive_magnitudes[i]`` along it.
    path : pathlib.Path or None
        The ``robustness.json`` written, if any.
    """

    config: dict[str, Any]
    margins: tuple[Margin, ...]
    passive_magnitudes: tuple[float, ...]
    passive_steps: dict[str, list[int]] = field(default_factory=dict)
    path: Path | None = None

    def to_dict(self) -> dict[str, Any]:
        """Plain-JSON form (what ``robustness.json`` holds).

        Returns
        -------
        dict
            ``config``, ``margins`` (each with its ``key``), ``passive_magnitudes``, ``passive_steps``
            and :meth:`summary`.
        """
        return {
            "config": self.config,
            "margins": [asdict(m) | {"key": m.key} for m in self.margins],
            "passive_magnitudes": list(self.passive_magnitudes),
            "passive_steps": self.passive_steps,
            "summary": self.summary(),
        }

    def summary(self) -> dict[str, dict[str, float]]:
        """Per controller configuration: smallest, median and largest margin over the directions.

        Returns
        -------
        dict of str to dict
            Keyed by :func:`config_label`; values ``{"min", "median", "max"}`` (rad and rad/s mixed).
        """
        out: dict[str, dict[str, float]] = {}
        for label in dict.fromkeys(
            config_label(m.controller, m.torque_limit) for m in self.margins
        ):
            vals = [
                m.margin
                for m in self.margins
                if config_label(m.controller, m.torque_limit) == label
            ]
            out[label] = {
                "min": float(np.min(vals)),
                "median": float(np.median(vals)),
                "max": float(np.max(vals)),
            }
        return out


def margin_key(controller: str, torque_limit: float | None, direction: str) -> str:
    """The name of one margin in ``robustness.json``.

    Parameters
    ----------
    controller : str
        ``"none"``, ``"pole"``, ``"lqr"`` or ``"deadbeat"``.
    torque_limit : float or None
        N m.
    direction : str
        As :func:`study_directions` names it.

    Returns
    -------
    str
        ``"controller|limit|direction"`` (``limit`` as ``repr`` or ``"none"``).
    """
    return (
        f"{controller}|{'none' if torque_limit is None else repr(float(torque_limit))}|{direction}"
    )


def config_label(controller: str, torque_limit: float | None) -> str:
    """A controller configuration in words.

    Parameters
    ----------
    controller : str
        ``"none"``, ``"pole"``, ``"lqr"`` or ``"deadbeat"``.
    torque_limit : float or None
        N m.

    Returns
    -------
    str
        ``"LQR, |u| <= 1 N m"`` and the like (``"passive"`` for ``"none"``).
    """
    name = {"none": "passive", "pole": "pole placement", "lqr": "LQR"}.get(controller, controller)
    return name if torque_limit is None else f"{name}, |u| <= {torque_limit:g} N m"


def study_directions(
    model: WalkerModel, n_random: int = 4, seed: int = 0
) -> list[tuple[str, np.ndarray]]:
    """The unit perturbation directions of the study.

    ``+e_i`` and ``-e_i`` for each state, then ``n_random`` seeded random ones
    (``default_rng(seed)``, one after the other, so the first ones do not depend on ``n_random``).

    Parameters
    ----------
    model : WalkerModel
    n_random : int
        Random directions (default 4).
    seed : int
        Their seed (default 0).

    Returns
    -------
    list of (str, ndarray (n_x,))
        Name (``"+th1"``, ``"-dth3"``, ``"random 0"``...) and unit vector in state coordinates.
    """
    out = []
    for i, name in enumerate(model.state_names):
        e = np.zeros(model.n_x)
        e[i] = 1.0
        out += [(f"+{name}", e), (f"-{name}", -e)]
    rng = np.random.default_rng(seed)
    for j in range(n_random):
        v = rng.normal(size=model.n_x)
        out.append((f"random {j}", v / np.linalg.norm(v)))
    return out


def survival_margin(
    model: WalkerModel,
    stabilizer: Stabilizer,
    direction: np.ndarray,
    *,
    n_steps: int = 100,
    torque_limit: float | None = None,
    min_magnitude: float = 1e-6,
    max_magnitude: float = 0.5,
    rel_tol: float = 0.05,
    backend: str | None = None,
) -> tuple[float, float | None, int]:
    """Bisect (in log space) on ``m`` for the largest ``x* + m d`` that survives ``n_steps``.

    Parameters
    ----------
    model : WalkerModel
    stabilizer : Stabilizer
        The controller (``method="none"`` for the passive walker) and its gait ``x*``.
    direction : ndarray (n_x,)
        Perturbation direction ``d`` (normalized here).
    n_steps : int
        Steps that count as survival (default 100).
    torque_limit : float, optional
        Saturation of ``|u|``, N m.
    min_magnitude, max_magnitude : float
        Bisection bracket of ``m`` (2-norm, rad and rad/s mixed; default 1e-6 .. 0.5).
    rel_tol : float
        Stop when ``hi / lo <= 1 + rel_tol`` (default 0.05).
    backend : str, optional
        ``"heyoka"`` or ``"scipy"``.

    Returns
    -------
    (float, float or None, int)
        ``(margin, failed_at, evaluations)``; ``margin = 0`` if ``min_magnitude`` falls,
        ``failed_at = None`` if ``max_magnitude`` survives.
    """
    d = np.asarray(direction, dtype=float)
    d = d / np.linalg.norm(d)
    evaluations = 0
    stop_below = CONVERGED if stabilizer.spectral_radius < 1.0 else None

    def survives(m: float) -> bool:
        nonlocal evaluations
        evaluations += 1
        w = closed_loop_walk(
            model,
            stabilizer.slope,
            n_steps,
            controller=stabilizer,
            perturbation=m * d,
            torque_limit=torque_limit,
            stop_below=stop_below,
            backend=backend,
        )
        return not w.fell

    if survives(max_magnitude):
        return max_magnitude, None, evaluations
    if not survives(min_magnitude):
        return 0.0, min_magnitude, evaluations
    lo, hi = min_magnitude, max_magnitude
    while hi / lo > 1.0 + rel_tol:
        mid = math.sqrt(lo * hi)
        if survives(mid):
            lo = mid
        else:
            hi = mid
    return lo, hi, evaluations


def passive_steps_walked(
    model: WalkerModel,
    stabilizer: Stabilizer,
    direction: np.ndarray,
    magnitudes: Sequence[float],
    n_steps: int = 100,
    backend: str | None = None,
) -> list[int]:
    """Steps walked (until the fall, at most ``n_steps``) from ``x* + m d`` for each ``m``.

    Parameters
    ----------
    model : WalkerModel
    stabilizer : Stabilizer
        Its gait ``x*`` and controller (the study passes the passive one).
    direction : ndarray (n_x,)
        ``d``, normalized here.
    magnitudes : sequence of float
        ``m``, 2-norms (rad and rad/s mixed).
    n_steps : int
        Longest walk (default 100).
    backend : str, optional

    Returns
    -------
    list of int
        One per magnitude.
    """
    d = np.asarray(direction, dtype=float) / np.linalg.norm(direction)
    return [
        closed_loop_walk(
            model,
            stabilizer.slope,
            n_steps,
            controller=stabilizer,
            perturbation=m * d,
            backend=backend,
        ).steps_walked
        for m in magnitudes
    ]


def robustness_study(
    model: WalkerModel,
    slope: float = 0.05,
    *,
    n_steps: int = 100,
    controllers: Sequence[str] = ("none", "pole", "lqr"),
    torque_limit: float | None = DEFAULT_TORQUE_LIMIT,
    n_random: int = 4,
    seed: int = 0,
    directions: Sequence[str] | None = None,
    min_magnitude: float = 1e-6,
    max_magnitude: float = 0.5,
    rel_tol: float = 0.05,
    gait: str | PeriodicOrbit = "long",
    out: str | Path | None = None,
    progress: bool = False,
    backend: str | None = None,
) -> RobustnessStudy:
    """Survival margins of each controller along each direction (see the module docstring).

    Parameters
    ----------
    model : WalkerModel
    slope : float
        Ground slope, rad (default 0.05).
    n_steps : int
        Steps that count as survival (default 100).
    controllers : sequence of {"none", "pole", "lqr", "deadbeat"}
        Each stabilized one runs without and, if ``torque_limit`` is given, with the limit.
        The stabilizers use the default designs of
        :func:`~bipedlab.passive.control.stabilizer.stabilize`.
    torque_limit : float or None
        N m (default :data:`DEFAULT_TORQUE_LIMIT`); None: unlimited runs only.
    n_random, seed : int
        Random directions and their seed (:func:`study_directions`).
    directions : sequence of str, optional
        Only these of :func:`study_directions` (by name, e.g. ``["+th3", "random 0"]``).
    min_magnitude, max_magnitude, rel_tol : float
        The bisection's bracket and tolerance (:func:`survival_margin`).
    gait : {"long", "short"} or PeriodicOrbit
        The gait family, or a gait already found on ``slope``.
    out : path, optional
        Folder for ``robustness.json`` (written after every margin; a rerun resumes from it) and
        the figure. Results of a study with other settings there raise :class:`ParameterError`.
    progress : bool
        Show a rich progress bar (on stderr).
    backend : str, optional
        ``"heyoka"`` or ``"scipy"``.

    Returns
    -------
    RobustnessStudy

    Raises
    ------
    ParameterError
        Any setting out of range, an unknown controller or direction, or an ``out`` holding a study
        of other settings.
    """
    slope = model.check_slope(slope)
    if int(n_steps) != n_steps or n_steps < 1:
        raise ParameterError("steps", n_steps, "an integer >= 1")
    n_steps = int(n_steps)
    if torque_limit is not None:
        torque_limit = check_range(
            "torque_limit", torque_limit, 0.0, None, low_open=True, unit="N m"
        )
    check_range("min_magnitude", min_magnitude, 0.0, None, low_open=True)
    check_range("max_magnitude", max_magnitude, min_magnitude, None, low_open=True)
    check_range("rel_tol", rel_tol, 0.0, 1.0, low_open=True)
    if int(n_random) != n_random or n_random < 0:
        raise ParameterError("n_random", n_random, "an integer >= 0")
    seed = check_seed(seed)
    if not controllers:
        raise ParameterError(
            "controllers", list(controllers), "at least one of 'none', 'pole', 'lqr', 'deadbeat'"
        )
    for c in controllers:
        if c not in ("none", "pole", "lqr", "deadbeat"):
            raise ParameterError("controllers", c, "'none', 'pole', 'lqr' or 'deadbeat'")
    if directions is not None and not directions:
        raise ParameterError("directions", list(directions), "at least one direction name")
    dirs = study_directions(model, int(n_random), seed)
    if directions is not None:
        names = [n for n, _ in dirs]
        unknown = [d for d in directions if d not in names]
        if unknown:
            raise ParameterError("directions", unknown, f"names among {names}")
        dirs = [(n, v) for n, v in dirs if n in directions]
    family = gait if isinstance(gait, str) else gait.family
    config = {
        "model": repr(model),
        "slope": slope,
        "n_steps": n_steps,
        "gait": family,
        "seed": seed,
        "min_magnitude": min_magnitude,
        "max_magnitude": max_magnitude,
        "rel_tol": rel_tol,
    }
    path = Path(out) / RESULTS_FILE if out is not None else None
    done = _load(path, config)
    runs = [
        (c, lim)
        for c in controllers
        for lim in ((None,) if c == "none" or torque_limit is None else (None, torque_limit))
    ]
    todo = [
        (c, lim, name, v)
        for c, lim in runs
        for name, v in dirs
        if margin_key(c, lim, name) not in done["margins"]
    ]
    passive_todo = [
        (name, v) for name, v in dirs if "none" in controllers and name not in done["passive_steps"]
    ]
    cache: dict[str, Stabilizer] = {}
    gait_cache: list = []

    def stabilizer_for(c: str) -> Stabilizer:
        if c not in cache:
            if not gait_cache:
                gait_cache.append(
                    gait
                    if isinstance(gait, PeriodicOrbit)
                    else find_gait(model, slope, gait=gait, backend=backend)
                )
            cache[c] = stabilize(model, slope, c, gait=gait_cache[0], backend=backend)
        return cache[c]

    with _Progress(progress, len(todo) + len(passive_todo)) as advance:
        for c, lim, name, v in todo:
            advance(f"{config_label(c, lim)}: {name}")
            margin, failed_at, n_eval = survival_margin(
                model,
                stabilizer_for(c),
                v,
                n_steps=n_steps,
                torque_limit=lim,
                min_magnitude=min_magnitude,
                max_magnitude=max_magnitude,
                rel_tol=rel_tol,
                backend=backend,
            )
            m = Margin(c, lim, name, v.tolist(), margin, failed_at, n_eval)
            done["margins"][m.key] = asdict(m)
            _save(path, done)
        for name, v in passive_todo:
            advance(f"passive steps walked: {name}")
            done["passive_steps"][name] = passive_steps_walked(
                model, stabilizer_for("none"), v, PASSIVE_MAGNITUDES, n_steps, backend
            )
            _save(path, done)
    wanted = {margin_key(c, lim, name) for c, lim in runs for name, _ in dirs}
    margins = tuple(Margin(**m) for k, m in done["margins"].items() if k in wanted)
    order = {
        margin_key(c, lim, name): i
        for i, (c, lim, name) in enumerate((c, lim, name) for c, lim in runs for name, _ in dirs)
    }
    margins = tuple(sorted(margins, key=lambda m: order[m.key]))
    passive = {
        name: done["passive_steps"][name] for name, _ in dirs if name in done["passive_steps"]
    }
    return RobustnessStudy(
        config=config,
        margins=margins,
        passive_magnitudes=PASSIVE_MAGNITUDES,
        passive_steps=passive,
        path=path,
    )


# -- persistence -----------------------------------------------------------------------------------


def _load(path: Path | None, config: dict[str, Any]) -> dict[str, Any]:
    fresh = {"config": config, "margins": {}, "passive_steps": {}}
    if path is None or not path.exists():
        return fresh
    try:
        data = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError):
        raise ParameterError(
            "out",
            str(path.parent),
            f"a folder whose {RESULTS_FILE} is readable JSON "
            "(delete the damaged file to start over)",
        ) from None
    if data.get("config") != json.loads(json.dumps(config)):
        raise ParameterError(
            "out",
            str(path.parent),
            "a folder without results of a study with other "
            f"settings ({path} has {data.get('config')}); use another --out",
        )
    data.setdefault("margins", {})
    data.setdefault("passive_steps", {})
    return data


def _save(path: Path | None, data: dict[str, Any]) -> None:
    if path is None:
        return
    path.parent.mkdir(parents=True, exist_ok=True)
    write_json(path, data)


class _Progress:
    """``with _Progress(show, total) as advance: advance("what")`` (a rich bar, or nothing)."""

    def __init__(self, show: bool, total: int):
        self.show, self.total = show and total > 0, total
        self._bar = None
        self._task = None
        self._started = False

    def __enter__(self) -> Callable[[str], None]:
        if self.show:
            from rich.console import Console
            from rich.progress import (
                BarColumn,
                MofNCompleteColumn,
                Progress,
                TextColumn,
                TimeElapsedColumn,
            )

            self._bar = Progress(
                TextColumn("{task.description}"),
                BarColumn(),
                MofNCompleteColumn(),
                TimeElapsedColumn(),
                console=Console(stderr=True),
                transient=False,
            )
            self._bar.__enter__()
            self._task = self._bar.add_task("robustness", total=self.total)
        return self.advance

    def advance(self, what: str) -> None:
        if self._bar is None:
            return
        if self._started:
            self._bar.advance(self._task)
        self._started = True
        self._bar.update(self._task, description=what)

    def __exit__(self, *exc) -> None:
        if self._bar is not None:
            if self._started and exc[0] is None:
                self._bar.advance(self._task)
            self._bar.__exit__(*exc)
