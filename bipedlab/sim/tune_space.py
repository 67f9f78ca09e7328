"""What a gait search may change in a robot's profile, over which range: one declared list.

A searched parameter (:class:`SearchParam`) is a value of the :class:`~bipedlab.lipm.profile.
RobotProfile` found by its path (``walking.step_time``; ``walking.step_box.front`` is the step
box's front limit), with its unit, its meaning, the rule of its range and the range that rule gives
for one robot and its profile. The candidates (:func:`candidates`) come from two places:

* **The robot-scaled rules** (:data:`SCALED_RULES`): the walking controller's parameters that the
  profile derives from the robot (they have no fixed declared range: a 3 kg OP3 and a 32 kg T1
  share none), each with a rule from the robot and its profile:

  ============================ ===== ========================================================
  name                         unit  range
  ============================ ===== ========================================================
  ``walking.step_time``        s     [0.6, 1.5] x the profile's
  ``walking.double_support``         [0, 0.4] (a share of the step)
  ``walking.step_width``       m     [0.85, 1.2] x the profile's, not below the soles touching
  ``walking.step_height``      m     [0.5, 1.5] x the profile's, at most 0.4 of the leg
  ``walking.com_height``       m     the lowest the legs allow to 0.03 of the leg below the
                                     straight-leg height
  ``walking.step_box.front``   m     [0.3, 0.8] x the leg length
  ``walking.step_box.outer``   m     [0.8, 1.25] x the profile's, at least 1.2 x the step width
  ``servos.speed_share``             [0.4, 1]
  ============================ ===== ========================================================

* **The declarations**: every field a section of the profile (``walking``, ``servos``, and the
  dataclasses inside them) declares with :func:`bipedlab.params.param` (its unit and valid range,
  :func:`bipedlab.params.declarations`) is a candidate, its range the profile's value ``v`` plus or
  minus ``max(|v|, DECLARED_SPAN x the declared range's width)``, within the declared range (a
  declaration bounded on one side only: ``v`` plus or minus ``|v|``; with ``v = 0`` it has no scale
  and is left out). A parameter the controller declares tomorrow is searchable tomorrow, with no
  change here; one of the rules above that gets a declaration keeps its rule, within the
  declaration.
* **Switches**: every ``bool`` field of those sections (``servos.feedforward``...), categorical
  (optuna's CMA-ES leaves them to its independent sampler, TPE).

Every range holds the profile's own value, so the profile is a point of the search (a study's first
trial). :data:`DEFAULT_PARAMS` is what a search changes unless told otherwise (the issue's list:
step timing, step limits, lift and swing, CoM height, torso lean, DCM and CoP gains, servo speed).
A trial's values become a profile by :func:`apply_values` (``dataclasses.replace`` along each
path, so the dataclasses check every value as they always do).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, fields, is_dataclass, replace
from typing import Any

from bipedlab.errors import ParameterError
from bipedlab.lipm.profile import RobotProfile
from bipedlab.lipm.robots import Robot
from bipedlab.params import declarations

SECTIONS = ("walking", "servos")
"""The profile's sections a search may change."""

DECLARED_SPAN = 0.1
"""A declared parameter's search half-width is at least this share of its declared range."""

STEP_BOX_INDEX = {"back": (0, 0), "inner": (0, 1), "front": (1, 0), "outer": (1, 1)}
"""Where each named limit of ``WalkingParams.step_box`` ((back, inner), (front, outer)) sits."""

DEFAULT_PARAMS = (
    "walking.step_time",
    "walking.double_support",
    "walking.step_box.front",
    "walking.step_box.outer",
    "walking.step_width",
    "walking.step_height",
    "walking.swing_apex",
    "walking.com_height",
    "walking.torso_lean",
    "walking.dcm_gain",
    "walking.dcm_anchor",
    "walking.cop_gain",
    "servos.speed_share",
)
"""The parameters a search changes by default."""

__all__ = [
    "DECLARED_SPAN",
    "DEFAULT_PARAMS",
    "SCALED_RULES",
    "SECTIONS",
    "ScaledRule",
    "SearchParam",
    "apply_values",
    "candidates",
    "profile_values",
    "search_space",
]


@dataclass(frozen=True)
class SearchParam:
    """One searched value of a profile and its range for one robot.

    Attributes
    ----------
    name : str
        Its name in the study (``walking.step_time``).
    path : tuple
        Where it sits in the :class:`~bipedlab.lipm.profile.RobotProfile`: field names, and tuple
        indices for a tuple's element (``("walking", "step_box", 1, 0)``).
    unit : str
        ``""`` for a share or a pure number.
    doc : str
        What it is, one line.
    rule : str
        How its range follows from the robot and the profile, in words.
    low, high : float
        The range (numeric parameters), in ``unit``.
    choices : tuple or None
        The values of a categorical parameter (``(False, True)``); ``None`` for a numeric one.
    """

    name: str
    path: tuple
    unit: str
    doc: str
    rule: str
    low: float = math.nan
    high: float = math.nan
    choices: tuple | None = None

    def describe(self, value=None) -> dict:
        """The parameter as plain JSON (with ``value`` when given)."""
        out = {"name": self.name, "unit": self.unit, "doc": self.doc, "rule": self.rule}
        if self.choices is None:
            out["range"] = [self.low, self.high]
        else:
            out["choices"] = list(self.choices)
        if value is not None:
            out["value"] = value
        return out


@dataclass(frozen=True)
class ScaledRule:
    """A robot-scaled range (see the module docstring).

    Attributes
    ----------
    name : str
    path : tuple
    unit, doc, rule : str
    bounds : callable
        ``bounds(robot, profile, value) -> (low, high)``.
    """

    name: str
    path: tuple
    unit: str
    doc: str
    rule: str
    bounds: Callable[[Robot, RobotProfile, float], tuple[float, float]]


def _width(robot: Robot, profile: RobotProfile, v: float) -> tuple[float, float]:
    return max(0.85 * v, robot.limits.min_width), 1.2 * v


def _outer(robot: Robot, profile: RobotProfile, v: float) -> tuple[float, float]:
    width = profile.walking.step_width or robot.gait.step_width
    return min(v, max(0.8 * v, 1.2 * 1.2 * width)), 1.25 * v


def _com_height(robot: Robot, profile: RobotProfile, v: float) -> tuple[float, float]:
    return robot.min_com_height, robot.straight_leg_com_height - 0.03 * robot.leg_length


SCALED_RULES = (
    ScaledRule(
        "walking.step_time", ("walking", "step_time"), "s",
        "step duration: single plus double support", "[0.6, 1.5] x the profile's",
        lambda r, p, v: (max(0.6 * v, 0.1), min(1.5 * v, 2.0)),
    ),
    ScaledRule(
        "walking.double_support", ("walking", "double_support"), "",
        "share of the step in double support", "[0, 0.4]", lambda r, p, v: (0.0, 0.4),
    ),
    ScaledRule(
        "walking.step_width", ("walking", "step_width"), "m",
        "nominal lateral distance between the ankles",
        "[0.85, 1.2] x the profile's, not below the soles touching", _width,
    ),
    ScaledRule(
        "walking.step_height", ("walking", "step_height"), "m", "swing-foot lift",
        "[0.5, 1.5] x the profile's, at most 0.4 of the leg",
        lambda r, p, v: (0.5 * v, min(1.5 * v, 0.4 * r.leg_length)),
    ),
    ScaledRule(
        "walking.com_height", ("walking", "com_height"), "m", "CoM height z_c",
        "the lowest the legs allow to 0.03 of the leg below the straight-leg height", _com_height,
    ),
    ScaledRule(
        "walking.step_box.front", ("walking", "step_box", *STEP_BOX_INDEX["front"]), "m",
        "farthest forward landing from the stance ankle", "[0.3, 0.8] x the leg length",
        lambda r, p, v: (0.3 * r.leg_length, 0.8 * r.leg_length),
    ),
    ScaledRule(
        "walking.step_box.outer", ("walking", "step_box", *STEP_BOX_INDEX["outer"]), "m",
        "widest landing from the stance ankle",
        "[0.8, 1.25] x the profile's, at least 1.2 x the widest step width searched", _outer,
    ),
    ScaledRule(
        "servos.speed_share", ("servos", "speed_share"), "",
        "share of the servos' speed the controller may use", "[0.4, 1]",
        lambda r, p, v: (0.4, 1.0),
    ),
)
"""The robot-scaled ranges (the module docstring's table)."""


def _get(obj, path: tuple):
    for key in path:
        obj = obj[key] if isinstance(key, int) else getattr(obj, key)
    return obj


def _set(obj, path: tuple, value):
    """``obj`` with the value at ``path`` replaced (``dataclasses.replace`` on dataclasses, a new
    tuple for a tuple's element)."""
    if not path:
        return value
    key, rest = path[0], path[1:]
    if isinstance(key, int):
        items = list(obj)
        items[key] = _set(items[key], rest, value)
        return tuple(items)
    return replace(obj, **{key: _set(getattr(obj, key), rest, value)})


def _declared_range(p, v: float) -> tuple[float, float] | None:
    lo = -math.inf if p.low is None else float(p.low)
    hi = math.inf if p.high is None else float(p.high)
    if math.isfinite(lo) and math.isfinite(hi):
        w = max(abs(v), DECLARED_SPAN * (hi - lo))
    elif v != 0:
        w = abs(v)
    else:
        return None
    eps = 1e-9 * max(1.0, abs(lo) if math.isfinite(lo) else 0.0, abs(hi) if math.isfinite(hi) else 0.0)
    low = max(v - w, lo + (eps if p.low_open else 0.0))
    high = min(v + w, hi - (eps if p.high_open else 0.0))
    return low, high


def _section_candidates(obj, prefix: tuple, scaled: dict) -> list[SearchParam]:
    out = []
    declared = {p.name: p for p in declarations(obj)}
    for f in fields(obj):
        value = getattr(obj, f.name)
        path = (*prefix, f.name)
        name = ".".join(path)
        if name in scaled:
            continue
        if f.name in declared:
            p = declared[f.name]
            span = _declared_range(p, float(value))
            if span is not None and span[1] > span[0]:
                rule = (
                    f"the profile's value +- max(|value|, {DECLARED_SPAN:g} x the declared "
                    f"range's width), within {p.interval}"
                )
                out.append(SearchParam(name, path, p.unit, p.doc, rule, *span))
        elif isinstance(value, bool):
            out.append(SearchParam(name, path, "", f"{f.name} on or off", "off or on",
                                   choices=(False, True)))
        elif is_dataclass(value):
            out.extend(_section_candidates(value, path, scaled))
    return out


def candidates(robot: Robot, profile: RobotProfile) -> tuple[SearchParam, ...]:
    """Every parameter a search may change for ``robot`` and ``profile``, its range resolved (the
    module docstring): the robot-scaled rules, then the declarations and switches of the profile's
    sections in field order.

    Parameters
    ----------
    robot : Robot
    profile : RobotProfile

    Returns
    -------
    tuple[SearchParam, ...]
        Each range holds the profile's value.
    """
    out = []
    for rule in SCALED_RULES:
        try:
            value = _get(profile, rule.path)
        except (AttributeError, IndexError, TypeError):  # a step box of None: nothing to scale
            continue
        if value is None:
            continue
        v = float(value)
        lo, hi = rule.bounds(robot, profile, v)
        if len(rule.path) == 2:  # a field the section may declare one day: it bounds the rule
            declared = {d.name: d for d in declarations(getattr(profile, rule.path[0]))}
            decl = declared.get(rule.path[1])
            if decl is not None and decl.low is not None:
                lo = max(lo, float(decl.low))
            if decl is not None and decl.high is not None:
                hi = min(hi, float(decl.high))
        lo, hi = min(lo, v), max(hi, v)
        out.append(SearchParam(rule.name, rule.path, rule.unit, rule.doc, rule.rule, lo, hi))
    scaled = {rule.name for rule in SCALED_RULES}
    for section in SECTIONS:
        out.extend(_section_candidates(getattr(profile, section), (section,), scaled))
    return tuple(out)


def search_space(
    robot: Robot, profile: RobotProfile, params: Sequence[str] | str | None = None
) -> tuple[SearchParam, ...]:
    """The parameters a search changes.

    Parameters
    ----------
    robot : Robot
    profile : RobotProfile
    params : sequence of str, or ``"all"``, optional
        Names among :func:`candidates`; ``"all"``: every candidate; default
        :data:`DEFAULT_PARAMS` (those of them this profile has).

    Returns
    -------
    tuple[SearchParam, ...]
        In the order of :func:`candidates`.

    Raises
    ------
    ParameterError
        (keyword ``params``) for an unknown name or an empty selection.
    """
    every = candidates(robot, profile)
    by_name = {p.name: p for p in every}
    if params == "all":
        return every
    if params is None:
        chosen = [n for n in DEFAULT_PARAMS if n in by_name]
    else:
        chosen = [params] if isinstance(params, str) else list(params)
        for name in chosen:
            if name not in by_name:
                raise ParameterError(
                    "params", name, "names of searchable parameters: " + ", ".join(by_name)
                )
    if not chosen:
        raise ParameterError("params", list(chosen), "at least one searchable parameter")
    return tuple(p for p in every if p.name in chosen)


def profile_values(profile: RobotProfile, space: Sequence[SearchParam]) -> dict[str, Any]:
    """The profile's own values of the searched parameters (a study's first trial)."""
    out = {}
    for p in space:
        value = _get(profile, p.path)
        out[p.name] = bool(value) if p.choices is not None else float(value)
    return out


def apply_values(
    profile: RobotProfile, space: Sequence[SearchParam], values: dict[str, Any], source: str = ""
) -> RobotProfile:
    """``profile`` with the searched parameters set to ``values``.

    Parameters
    ----------
    profile : RobotProfile
    space : sequence of SearchParam
    values : dict
        By parameter name; a parameter not given keeps the profile's value.
    source : str, optional
        The new profile's :attr:`~bipedlab.lipm.profile.RobotProfile.source` (default: kept).

    Returns
    -------
    RobotProfile

    Raises
    ------
    ParameterError
        For a value the profile's dataclasses refuse.
    """
    for p in space:
        if p.name in values:
            v = values[p.name]
            profile = _set(profile, p.path, bool(v) if p.choices is not None else float(v))
    return replace(profile, source=source) if source else profile
