"""What a robot walks with: its :class:`RobotProfile`, derived by one rule set or read from a file.

A robot is its model file plus a profile. The profile holds everything bipedlab walks it with: the
planned gait, the walking controller's parameters and command limits (the controller also
stabilizes a planned walk, :meth:`bipedlab.lipm.walking_controller.WalkingController.follow`), how
the servos are driven, and the units its joint tables are exported in. Nothing in the library asks
which robot it is: every walking command takes the profile.

**The rules** (:func:`derive_profile`), from the robot's model (:class:`~bipedlab.lipm.robots.Robot`):

* the gait: the one derived from the model (:func:`bipedlab.lipm.robots.derive_gait`: CoM height
  from the leg, step length and timing from the leg and the hip servo's torque, width from the
  hips), changed as little as it takes for the pattern generator to plan it
  (:func:`feasible_gait`: a lower lift, a shorter step);
* the walking controller's balance gains as they are (:class:`~bipedlab.lipm.balance.BalanceGains`:
  they tilt the commanded pelvis and soles, and its DCM feedback, not the tilts, carries the
  robot's weight);
* the walking controller's step time, double-support share, width and CoM height: the gait's (the
  step time is single plus double support); its lift and longest step forward those of the
  model's gait before :func:`feasible_gait` shortened them (the controller's leg IK holds a joint
  at its limit where a planned pattern may not pass it: an ankle short of its dorsiflexion tilts
  the swing sole toes down), backward half of that step (within the robot's step limits); the
  leading foot's turn a step at most :data:`MAX_TURN` within the hip yaw's range; its servo lag
  from the servos
  (:func:`servo_lag`); its command limits scaled with the leg length (a leg of
  :data:`~bipedlab.lipm.balance.REFERENCE_LEG` gets :data:`REFERENCE_SPEEDS`);
* the servos driven at their full speed with the inverse-dynamics feedforward and the torque clip;
* joint tables in rad or deg (no servo units: ticks need a profile that names the servo).

**A profile file** (TOML; ``bipedlab robot profile ROBOT --out profile.toml`` writes the whole
profile of a robot) may hold any part of a profile: what it gives replaces the rule's value, what it
leaves out keeps it. Its tables are ``[gait]``, ``[walking]`` (with ``[walking.balance]``),
``[servos]`` and ``[export]``, their keys the fields of
:class:`~bipedlab.lipm.robots.GaitDefaults`,
:class:`~bipedlab.lipm.walking_controller.WalkingParams`, :class:`ServoSettings` and
:class:`ServoUnits`. The built-in robots' files (``bipedlab/lipm/profiles/``) hold what they need
beyond the rules, each found by the model file it belongs to.
"""

from __future__ import annotations

import functools
import math
import os
import tomllib
from dataclasses import dataclass, fields, is_dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from bipedlab._io import first_line_is, write_owned
from bipedlab.errors import ModelNotFoundError, ParameterError
from bipedlab.lipm.balance import REFERENCE_LEG, BalanceGains
from bipedlab.lipm.robots import GaitDefaults, Robot, get_robot
from bipedlab.lipm.walking_controller import WalkingParams
from bipedlab.params import param, validate

PROFILE_FORMAT = 1
"""The profile file format's version (``format`` at the top of a file)."""

PROFILE_MARKER = "# bipedlab robot profile"
"""The first line of every profile file bipedlab writes: the one it may replace."""

PROFILES_DIR = Path(__file__).with_name("profiles")
"""The built-in robots' profile files."""

REFERENCE_SPEEDS = (0.5, 0.25, 0.15, 1.5)
"""Command limits (forward, backward, sideways m/s, turn rad/s) of a leg of REFERENCE_LEG."""

MAX_TURN = 0.8
"""The most the leading foot turns in a step on command, rad (within the hip yaw's range): with
the planner's 0.3 the humanoids tried turned in place at 0.4-0.6 rad/s of a 1.2 command, with 0.8
at 0.6-1.1 (the T1's 0.7 s steps: 0.5 rad/s, the command sequence's turn)."""

__all__ = [
    "PROFILE_FORMAT",
    "PROFILE_MARKER",
    "MAX_TURN",
    "REFERENCE_SPEEDS",
    "RobotProfile",
    "ServoSettings",
    "ServoUnits",
    "derive_profile",
    "feasible_gait",
    "plans",
    "load_profile",
    "named_profiles",
    "robot_profile",
    "servo_lag",
]


@dataclass(frozen=True)
class ServoSettings:
    """How the leg servos are driven.

    Attributes
    ----------
    speed_share : float
        The walking controller moves the joint targets at most at this share of the servos' speed
        (``torque limit / joint damping``), in (0, 1].
    feedforward : bool
        Add the inverse-dynamics torque of the planned motion to the targets.
    motion_share : float
        On command, how much of each servo's torque limit the legs' motion may add to the
        feedforward of the pose (the swing sole's planned velocity and acceleration through the
        legs' inertia, armature and damping), in [0, 1]; 0: the pose's feedforward only. A little
        of it keeps a soft servo's swing on its path; all of it asks a weak servo for torque the
        balance feedback then lacks.
    torque_clip : bool
        Keep each target within the torque limit of the measured angle (walking on command).
    control_period : float
        Controller period, s.
    """

    speed_share: float = param(
        1.0, "", "share of the servos' speed the controller may use", low=0.0, high=1.0,
        low_open=True,
    )  # fmt: skip
    feedforward: bool = True
    motion_share: float = param(
        0.1, "", "share of a torque limit the legs' motion may add to the feedforward",
        low=0.0, high=1.0,
    )  # fmt: skip
    torque_clip: bool = True
    control_period: float = param(0.004, "s", "controller period", low=0.0005, high=0.05)

    def __post_init__(self):
        validate(self, "servos")


@dataclass(frozen=True)
class ServoUnits:
    """A position servo's units: ``ticks = center + q * ticks_per_rev / (2 pi)`` in [lowest,
    highest].

    Attributes
    ----------
    model : str
        The servo, e.g. ``"Dynamixel XM430-W350"``.
    ticks_per_rev : int
        Position resolution, ticks per turn.
    center : int
        The ticks at q = 0.
    lowest, highest : int
        The range of goal positions.
    """

    model: str
    ticks_per_rev: int
    center: int
    lowest: int
    highest: int

    def to_ticks(self, q) -> np.ndarray:
        """Joint angles (rad, the robot's convention) to the nearest goal positions (int64).

        Raises
        ------
        ParameterError
            If a goal position falls outside ``[lowest, highest]``.
        """
        scale = self.ticks_per_rev / (2 * math.pi)
        ticks = np.rint(self.center + np.asarray(q, dtype=float) * scale)
        if ticks.size and (ticks.min() < self.lowest or ticks.max() > self.highest):
            raise ParameterError(
                "joint angle",
                f"{float(np.abs(np.asarray(q)).max()):.3f} rad",
                f"angles the {self.model} reaches ({self.lowest} .. {self.highest} ticks)",
            )
        return ticks.astype(np.int64)

    def to_radians(self, ticks) -> np.ndarray:
        """Goal positions to joint angles: ``(ticks - center) * 2 pi / ticks_per_rev``, rad."""
        return (np.asarray(ticks, dtype=float) - self.center) * (2 * math.pi / self.ticks_per_rev)


@dataclass(frozen=True)
class RobotProfile:
    """Everything a robot walks with (see the module docstring).

    Attributes
    ----------
    robot : str
        The robot's name.
    source : str
        ``"derived"``, or the profile files read over the rules (``;``-separated).
    gait : GaitDefaults
        The planned walk's gait.
    walking : WalkingParams
        The walking controller's parameters (command limits and balance gains included).
    servos : ServoSettings
    export : ServoUnits or None
        The servo's units for joint tables in ticks; ``None``: rad and deg only.
    """

    robot: str
    source: str
    gait: GaitDefaults
    walking: WalkingParams
    servos: ServoSettings
    export: ServoUnits | None = None

    def with_gait(self, robot: Robot) -> Robot:
        """``robot`` with this profile's planned gait as its default gait: what
        :func:`bipedlab.lipm.pattern.plan_walk` plans with."""
        return replace(robot, gait=self.gait)

    def to_dict(self) -> dict:
        """The profile as TOML-ready tables (``None`` values left out)."""
        out: dict[str, Any] = {"format": PROFILE_FORMAT, "robot": self.robot}
        for f in fields(self):
            if f.name in ("robot", "source"):
                continue
            value = getattr(self, f.name)
            if value is not None:
                out[f.name] = _table(value)
        return out

    def to_toml(self, path: str | os.PathLike | None = None, option: str = "path") -> str:
        """The profile as a TOML file's text; with ``path``, also written there (atomically, and
        only over a profile file bipedlab wrote).

        Parameters
        ----------
        path : path-like, optional
        option : str
            The keyword (or option) named in an error about ``path``.

        Returns
        -------
        str

        Raises
        ------
        ParameterError
            ``path`` exists and bipedlab did not write it.
        """
        import tomli_w

        text = (
            f"{PROFILE_MARKER} of {self.robot} ({self.source})\n"
            "# Every key may be left out: the rules of bipedlab.lipm.profile fill it in.\n"
            + tomli_w.dumps(self.to_dict())
        )
        if path is not None:
            write_owned(
                path,
                lambda tmp: tmp.write_text(text, encoding="utf-8"),
                first_line_is(PROFILE_MARKER),
                option,
            )
        return text


def _table(value) -> Any:
    if is_dataclass(value):
        return {
            f.name: _table(getattr(value, f.name))
            for f in fields(value)
            if getattr(value, f.name) is not None
        }
    if isinstance(value, (tuple, list)):
        return [_table(v) for v in value]
    if isinstance(value, (np.floating, np.integer)):
        return value.item()
    return value


SHRINK = (0.8, 0.64, 0.5, 0.4)
"""The factors :func:`feasible_gait` tries on the lift, then on the step length."""


def plans(robot: Robot, gait: GaitDefaults) -> bool:
    """Whether the pattern generator plans a walk of ``gait`` (start, three steady steps, stop):
    every pose of it within the legs' reach and joint limits."""
    from bipedlab.errors import PlanError, UnreachableError
    from bipedlab.lipm.footsteps import straight_plan
    from bipedlab.lipm.pattern import generate_pattern

    walker = replace(robot, gait=gait)
    try:
        plan = straight_plan(walker, gait, 4 * max(gait.step_length, 1e-3))
        generate_pattern(walker, gait, plan)
    except (ParameterError, PlanError, UnreachableError):
        return False
    return True


def feasible_gait(robot: Robot, gait: GaitDefaults) -> GaitDefaults:
    """``gait``, or the least change of it that the pattern generator plans (:func:`plans`): the
    lift lowered (by the factors of :data:`SHRINK`: a level sole lifted high is what most robots'
    ankle dorsiflexion cannot follow), then the step shortened (with each lift again); the gait
    unchanged when it plans already or nothing does."""
    if plans(robot, gait):
        return gait
    for fl in (1.0, *SHRINK):
        for fh in (1.0, *SHRINK):
            g = gait.with_(
                step_length=round(fl * gait.step_length, 4),
                step_height=round(fh * gait.step_height, 4),
            )
            if (fl, fh) != (1.0, 1.0) and plans(robot, g):
                return g
    return gait


def servo_lag(robot: Robot) -> float:
    """The leg servos' first-order lag, s: the median over the leg joints of ``(k_v + b) / k_p``
    (a position servo ``k_p (u - q) - (k_v + b) q'`` against a slow load follows its target with
    that time constant); 0 for a robot without servo data."""
    lags = [(s.kv + s.damping) / s.kp for s in robot.servos if s.kp > 0]
    return float(np.median(lags)) if lags else 0.0


def derive_profile(robot: Robot | str) -> RobotProfile:
    """The profile of ``robot`` by the rules of the module docstring.

    Parameters
    ----------
    robot : Robot or str

    Returns
    -------
    RobotProfile
        ``source = "derived"``.
    """
    return _derived(get_robot(robot))


@functools.lru_cache(maxsize=32)
def _derived(robot: Robot) -> RobotProfile:
    gait = feasible_gait(robot, robot.gait) if robot.legs is not None else robot.gait
    walk_gait = robot.gait
    scale = robot.leg_length / REFERENCE_LEG
    fwd, back, side, turn = REFERENCE_SPEEDS
    step = gait.single_support + gait.double_support
    lim = robot.limits
    box = (
        (-min(lim.max_backward, 0.5 * walk_gait.step_length), lim.min_width),
        (min(lim.max_length, walk_gait.step_length), lim.max_width),
    )
    walking = WalkingParams(
        step_box=box,
        step_time=round(step, 6),
        double_support=round(gait.double_support / step, 6),
        servo_lag=round(servo_lag(robot), 6),
        step_width=gait.step_width,
        com_height=gait.com_height,
        step_height=walk_gait.step_height,
        max_speed=(round(fwd * scale, 3), round(back * scale, 3), round(side * scale, 3), turn),
        max_turn=round(min(MAX_TURN, _hip_yaw_reach(robot)), 6),
        balance=BalanceGains(),
    )
    return RobotProfile(
        robot=robot.name,
        source="derived",
        gait=gait,
        walking=walking,
        servos=ServoSettings(),
    )


def _hip_yaw_reach(robot: Robot) -> float:
    """The smallest hip yaw angle either way that either leg's limits allow, rad."""
    k = robot.role_index("hip_yaw")
    return min(
        min(abs(robot.joint_lower[i]), abs(robot.joint_upper[i])) for i in (k, 6 + k)
    )


def _merge(obj, table: dict, where: str, file: str):
    """``obj`` (a dataclass) with the values of ``table``; nested dataclasses merge recursively.
    Errors name the file and the key (``op3.toml: walking.step_time = ...``)."""

    def bad(key, value, valid):
        return ParameterError("profile", f"{file}: {where}.{key} = {value!r}", valid)

    if not isinstance(table, dict):
        raise ParameterError("profile", f"{file}: {where} = {table!r}", "a table of keys")
    names = {f.name for f in fields(obj)}
    changes = {}
    for key, value in table.items():
        if key not in names:
            raise bad(key, value, "a key of [" + where + "]: " + ", ".join(sorted(names)))
        current = getattr(obj, key)
        if is_dataclass(current):
            changes[key] = _merge(current, value, f"{where}.{key}", file)
        elif isinstance(current, tuple) or (isinstance(value, list) and current is None):
            if not isinstance(value, list):
                raise bad(key, value, "a list of numbers")
            changes[key] = _tuple(value, lambda v: bad(key, v, "a list of finite numbers"))
        elif isinstance(current, bool):
            if not isinstance(value, bool):
                raise bad(key, value, "true or false")
            changes[key] = value
        elif isinstance(current, (int, float)) or current is None:
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise bad(key, value, "a number")
            if not math.isfinite(value):
                raise bad(key, value, "a finite number")
            changes[key] = int(value) if isinstance(current, int) else float(value)
        elif isinstance(current, str):
            if not isinstance(value, str):
                raise bad(key, value, "a string")
            changes[key] = value
        else:
            raise bad(key, value, "a value of the field's type")
    try:
        return replace(obj, **changes)
    except ParameterError as exc:
        raise ParameterError("profile", f"{file}: [{where}] {exc}", "values in range") from None


def _tuple(value, error):
    out = []
    for v in value:
        if isinstance(v, list):
            out.append(_tuple(v, error))
        elif isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise error(v)
        else:
            out.append(float(v))
    return tuple(out)


def named_profiles() -> list[str]:
    """The names of the profiles shipped with bipedlab beyond each robot's own (``--profile
    NAME``): a search's result kept for a purpose, e.g. ``op3-forward``."""
    from bipedlab.lipm.robot_model import BUILTIN_MODELS

    return sorted(p.stem for p in PROFILES_DIR.glob("*.toml") if p.stem not in BUILTIN_MODELS)


def _read(path: str | os.PathLike) -> dict:
    p = Path(path).expanduser()
    if str(path) in named_profiles() and not p.exists():
        p = PROFILES_DIR / f"{path}.toml"
    if len(str(p)) > 4096 or not p.is_file():
        names = ", ".join(named_profiles())
        raise ParameterError(
            "profile",
            str(path)[:200],
            "a profile file (TOML) that exists" + (f", or one of {names}" if names else ""),
        )
    try:
        data = tomllib.loads(p.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise ParameterError("profile", str(path), "a TOML profile file", str(exc)) from None
    fmt = data.pop("format", PROFILE_FORMAT)
    if fmt != PROFILE_FORMAT:
        raise ParameterError("profile", f"{p.name}: format = {fmt}", f"format = {PROFILE_FORMAT}")
    return data


def load_profile(path: str | os.PathLike, robot: Robot | str, base: RobotProfile | None = None):
    """``base`` (default: the robot's :func:`robot_profile`) with a profile file read over it.

    Parameters
    ----------
    path : path-like
        The TOML file (see the module docstring).
    robot : Robot or str
    base : RobotProfile, optional

    Returns
    -------
    RobotProfile

    Raises
    ------
    ParameterError
        For a missing or malformed file, an unknown table or key (named ``table.key``), or a value
        of the wrong type.
    """
    robot = get_robot(robot)
    base = base or robot_profile(robot)
    data = _read(path)
    changes = {}
    file = Path(path).name
    made_for = data.pop("robot", robot.name)
    if made_for != robot.name:
        raise ParameterError(
            "profile", f"{file}: robot = {made_for!r}", f"a profile of {robot.name!r}"
        )
    names = {f.name for f in fields(RobotProfile)} - {"robot", "source"}
    for key, table in data.items():
        if key not in names:
            raise ParameterError(
                "profile",
                f"{file}: [{key}]",
                "tables " + ", ".join(f"[{n}]" for n in sorted(names)),
            )
        if key == "export":
            missing = {f.name for f in fields(ServoUnits)} - set(table)
            if base.export is None and missing:
                raise ParameterError(
                    "profile", f"{file}: [export]", "all of " + ", ".join(sorted(missing))
                )
            changes[key] = _merge(base.export or ServoUnits("", 1, 0, 0, 0), table, key, file)
        else:
            changes[key] = _merge(getattr(base, key), table, key, file)
    source = str(path) if base.source == "derived" else f"{base.source};{path}"
    profile = replace(base, source=source, **changes)
    try:
        robot.check_gait(profile.gait)
    except ParameterError as exc:
        raise ParameterError(
            "profile", f"{file}: [gait] {exc}", "a gait the robot can walk"
        ) from None
    return profile


def shipped_profile(robot: Robot) -> Path | None:
    """The built-in profile file of ``robot``: the one of the built-in whose model file it was read
    from (``bipedlab/lipm/profiles/<name>.toml``), or ``None``."""
    from bipedlab.lipm.robot_model import BUILTIN_MODELS, find_model_file

    for name in BUILTIN_MODELS:
        try:
            found = find_model_file(name)
        except ModelNotFoundError:
            found = None
        same = (found is not None and str(found) == robot.source) or (
            robot.source == "mujoco-menagerie" and robot.name == name
        )
        path = PROFILES_DIR / f"{name}.toml"
        if same and path.is_file():
            return path
    return None


def robot_profile(robot: Robot | str, path: str | os.PathLike | None = None) -> RobotProfile:
    """What ``robot`` walks with: the rules, its built-in profile file if it has one, then ``path``.

    Parameters
    ----------
    robot : Robot or str
    path : path-like, optional
        A profile file (``--profile``).

    Returns
    -------
    RobotProfile
    """
    robot = get_robot(robot)
    profile = derive_profile(robot)
    shipped = shipped_profile(robot)
    if shipped is not None:
        profile = load_profile(shipped, robot, profile)
    if path is not None:
        profile = load_profile(path, robot, profile)
    return profile
