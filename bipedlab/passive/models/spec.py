"""Walker specs: a planar passive walker written down in TOML, turned into a :class:`WalkerModel`.

A spec declares the walker (links, point masses, inputs, guards, impact, section, parameters); this
module parses it with the standard library's :mod:`tomllib`, checks it, builds the sympy
:class:`~bipedlab.passive.models.derivation.Definition` (point masses, and rigid links with inertia
as :class:`~bipedlab.passive.models.bodies.RigidBody`) and a model class with the same interface as
the built-in walkers, so the step map, gaits, continuation, basins and stabilizer run on it unchanged.
Every error names the file, the line and the key (:class:`SpecError`).

Conventions
-----------
* Planar, y up, the ground horizontal through the stance foot (the origin); the slope ``gamma``
  enters only through the guards, the section and the seeds (symbol ``slope``), as for every model.
* A link starts at a named point (``from``; ``stance_foot`` is the origin) and points along ``angle``,
  measured **from the vertical, clockwise positive**: its end is ``from + length (sin angle, cos
  angle)``, its centre of mass ``from + com (sin angle, cos angle)`` (on the link's axis).
  A leg hanging down from the hip at ``th2`` from the vertical has ``angle = "th2 + pi"``.
* A link's ``inertia`` is its moment of inertia about its centre of mass (kg m^2); with ``inertia``
  0 (the default) the link is a point mass at its centre of mass.
* The state is ``(q, q')``; the rate of coordinate ``th1`` is called ``dth1`` in expressions.
* An input of ``between = ["A", "B"]`` is a torque ``u`` (N m, clockwise positive) on link ``B``
  from link ``A`` (``"ground"`` for the world): by virtual work its generalized force is
  ``u d(angle_B - angle_A)/dq``. ``generalized = [...]`` gives the generalized force directly.
* Expressions are sympy syntax over the coordinates, their rates, the parameters, the
  ``[constants]``, ``slope`` and ``pi``, with ``sin cos tan asin acos atan atan2 sqrt exp log abs``.

The format (the shipped ``specs/compass.toml``, with every optional key shown)
-------------------------------------------------------------------------------
::

    [model]
    name = "compass"                 # identifier: model name, cache file names
    description = "compass gait of Goswami, Thuilot & Espiau (1998)"
    coordinates = ["th1", "th2"]     # generalized coordinates (rad); rates are dth1, dth2
    gravity = "g"                    # expression for g (default "g")
    slope_range = [0.0, 0.3]         # rad, open interval
    reference_slope = 0.0523599      # rad: where the gait scan finds the families
    time_limit = 5.0                 # no heel strike within this: a fall (time_unit)
    length_unit = "m"                # units of results (scaled models: "l", "sqrt(l/g)")
    time_unit = "s"
    # limit = "beta"                 # optional: a mass-ratio symbol taken to 0 (simplest walker)

    [parameters]                     # declared once; order = parameter vector order
    m   = { default = 5.0,  unit = "kg",    doc = "point mass of each leg", range = "(0, 1e4]" }
    m_h = { default = 10.0, unit = "kg",    doc = "hip point mass",         range = "[0, 1e4]" }
    a   = { default = 0.5,  unit = "m",     doc = "foot to leg mass",       range = "(0, 10]" }
    b   = { default = 0.5,  unit = "m",     doc = "leg mass to hip",        range = "(0, 10]" }
    g   = { default = 9.81, unit = "m/s^2", doc = "gravity",                range = "(0, 100]" }
    # integer = true makes a parameter an integer (e.g. the rimless wheel's spokes)

    [constants]                      # named abbreviations, substituted before deriving
    l = "a + b"

    [[links]]
    name = "stance_leg"
    from = "stance_foot"             # a named point: stance_foot or an earlier link's end
    end = "hip"                      # name of this link's end point
    angle = "th1"                    # from the vertical, clockwise positive (rad)
    length = "l"
    mass = "m"                       # kg (default 0)
    com = "a"                        # distance of the centre of mass from `from` (m)
    inertia = "0"                    # about the centre of mass, kg m^2 (default 0: a point)

    [[links]]
    name = "swing_leg"
    from = "hip"
    end = "swing_foot"
    angle = "th2 + pi"
    length = "l"
    mass = "m"
    com = "b"

    [[masses]]                       # point masses at named points
    name = "hip"
    at = "hip"
    mass = "m_h"

    # [[inputs]]                     # torques held constant over a step
    # name = "u"
    # between = ["stance_leg", "torso"]

    [contact]
    swing_foot = "swing_foot"        # the point whose impact ends the step (heel strike)

    [[phases]]                       # guards crossed in order; the last one is heel strike
    name = "mid_stance"
    guard = "th1 - th2"
    direction = "+"                  # "+" (rising through 0) or "-"
    [[phases]]
    name = "heel_strike"
    guard = "th1 + th2 - 2*slope"
    direction = "+"
    impact = "plastic"               # heel strike; an earlier phase may lock a joint (below)

    [[falls]]                        # crossings that are a fall
    name = "hip_on_ground"
    guard = "cos(th1 - slope)"
    direction = "-"

    [impact]
    relabel = { th1 = "th2", th2 = "th1" }   # post-impact coordinates from the pre-impact ones
                                             # (affine; the rates follow by differentiation)

    [section]
    equation = "th1 + th2 = 2*slope"          # Poincare section, linear in the state

    [gaits]
    seeds = { th1 = [-0.45, -0.05], th2 = [0.0, 0.0], dth1 = [0.3, 2.5], dth2 = [-3.0, 1.0] }
    upright = ["-th1 > 0", "dth1 > 0"]        # all must hold for a gait of interest
    swing_leg = "th2"                         # swing-leg angle, clockwise from the vertical

Seed bounds and the section's constant may be expressions in ``slope`` and the parameters; guard
expressions may use the parameters, whose values are compiled into the guard functions (a guard
sees only ``(x, slope)``).

The impact sequence: locks, phase constraints, per-phase falls
--------------------------------------------------------------
A step may hold more than one impact: a joint that locks inside the step (a knee strike), then heel
strike. The keys (all optional; a spec without them is the one-impact walker above):

* ``[[locks]]``: ``name`` and ``angle``, an expression linear in the coordinates with numeric
  coefficients (the locked joint angle). Its gradient is the constant constraint row ``J`` of the
  lock, ``J q' = 0`` (signed so that its first nonzero coefficient is positive).
* a phase's ``impact = { lock = "NAME" }`` (any phase but the last): crossing its guard is the
  plastic lock impact with the stance foot pinned, ``M (q'+ - q'-) = J^T Lambda``, ``J q'+ = 0``
  (:meth:`~bipedlab.passive.models.base.WalkerModel.lock_impact`), on the rows of every lock
  engaged so far; every later phase holds those rows (``Guard.constraint``: the constrained
  Lagrangian ``[[M, J^T], [J, 0]] [q'', -lambda] = [B u - N - G, 0]``), and heel strike (the last
  phase, ``impact = "plastic"``) keeps them in its impact: the floating-base impact with the swing
  foot's rows and the lock rows. Each lock is engaged by exactly one phase; the next step starts
  with every lock released (after the relabelling).
* a phase's ``falls = [{ name, guard, direction }, ...]``: fall guards armed only during the phase
  that ends at this guard (``Guard.falls``); several crossings may share one outcome's name.
* ``start_fall = "NAME"`` on the first phase's guard, its falls or a ``[[falls]]`` entry: the
  outcome of a step that starts on that guard (``|g| <= 1e-9``), decided before integrating
  (:meth:`~bipedlab.passive.models.base.WalkerModel.start_fall`). On the first phase's guard
  (which must use only the coordinates): the step starts at rest on it (``|g'| <= 1e-9``) and the
  first phase's dynamics accelerate it across, ``direction * g'' > 0`` (a knee at full extension
  driven further would never unlock). On a fall guard: the step starts moving across it,
  ``direction * g' > 1e-9``. Checked in the spec's order; ``g'`` and ``g''`` are exact (sympy)
  time derivatives along ``x' = (q', q'')``.
* a ``[gaits] seeds`` entry given as an expression, ``th3 = "th2"``, ties that state to the others:
  it is set after the seeds are sampled and put on the section (so it may not enter the section
  equation), and the seed box holds 0 for it.

The kneed walker (the shipped ``specs/kneed.toml``: the Python
:class:`~bipedlab.passive.models.kneed.KneedWalker` written as a spec; its links, masses and
parameters left out)::

    [[locks]]
    name = "knee"
    angle = "th3 - th2"              # the knee's flexion; locked: dth2 - dth3 = 0

    [[phases]]                       # knee free, to full extension
    name = "knee_strike"
    guard = "th3 - th2"
    direction = "-"
    impact = { lock = "knee" }       # the plastic knee strike
    start_fall = "knee_hyperextension"
    falls = [
        { name = "heel_strike_before_knee_strike", direction = "-",
          start_fall = "swing_foot_into_ground",
          guard = "(l_s + l_t)*cos(th1 - slope) - l_t*cos(th2 - slope) - l_s*cos(th3 - slope)" },
    ]

    [[phases]]                       # knee locked, to heel strike with the lock row
    name = "heel_strike"
    guard = "th1 + th2 - 2*slope"
    direction = "+"
    impact = "plastic"
    falls = [
        { name = "scuff_locked_knee", guard = "th1 - th2", direction = "+" },
        { name = "scuff_locked_knee", guard = "th1 + th2 - 2*slope", direction = "-" },
    ]

    [impact]
    relabel = { th1 = "th2", th2 = "th1", th3 = "th1" }   # the new swing leg starts straight

    [gaits]
    seeds = { th1 = [-0.30, -0.10], th2 = [0.0, 0.0], th3 = "th2",
              dth1 = [0.6, 1.6], dth2 = [-0.6, 0.4], dth3 = "dth2" }

(TOML writes each inline table on one line; they are wrapped here to fit.) A walker with a phase
constraint or per-phase falls runs on the scipy backend
(:func:`~bipedlab.passive.dynamics.get_backend`), as the Python kneed walker.
"""

from __future__ import annotations

import hashlib
import math
import re
import tomllib
from dataclasses import dataclass, field, make_dataclass, replace
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np
import sympy as sp

from bipedlab.errors import BipedlabError, ParameterError
from bipedlab.params import param, validate
from bipedlab.passive.models.base import Guard, WalkerModel, phase_constraint
from bipedlab.passive.models.bodies import RigidBody
from bipedlab.passive.models.derivation import Definition, PointMass

SPEC_DIR = Path(__file__).with_name("specs")
ORIGIN = "stance_foot"
GROUND = "ground"

_FUNCTIONS = {
    "sin": sp.sin,
    "cos": sp.cos,
    "tan": sp.tan,
    "asin": sp.asin,
    "acos": sp.acos,
    "atan": sp.atan,
    "atan2": sp.atan2,
    "sqrt": sp.sqrt,
    "exp": sp.exp,
    "log": sp.log,
    "abs": sp.Abs,
    "pi": sp.pi,
}
# sympy parses by eval: only arithmetic over names and numbers gets there
_SAFE = re.compile(r"[A-Za-z0-9_+\-*/().,\s]*")
_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_]*")
_INTERVAL = re.compile(r"\s*([\[(])\s*([^,]+?)\s*,\s*([^,]+?)\s*([\])])\s*")


class SpecError(BipedlabError, ValueError):
    """A walker spec is malformed: ``source:line: key: message``.

    Parameters
    ----------
    source : str
        The spec's file name (or ``"<spec>"`` for text).
    line : int or None
        1-based line of the offending key, when known.
    key : str
        The key (dotted path) at fault; empty for a file-level error.
    message : str
        What is wrong and what is expected.
    """

    def __init__(self, source: str, line: int | None, key: str, message: str):
        self.source, self.line, self.key = source, line, key
        where = f"{source}:{line}" if line else source
        super().__init__(f"{where}: {key}: {message}" if key else f"{where}: {message}")


# -- locating keys in the text (tomllib gives no positions) ------------------------------------


class _Locator:
    """Line numbers of keys: ``("links", 1, "angle")`` is the ``angle`` of the second ``[[links]]``."""

    _HEADER = re.compile(r"\s*(\[\[?)\s*([^\]]+?)\s*\]\]?")

    def __init__(self, text: str):
        self.lines = text.splitlines()
        self.sections: list[tuple[str, int, int]] = []  # (dotted name, occurrence, line index)
        counts: dict[str, int] = {}
        for k, raw in enumerate(self.lines):
            m = self._HEADER.match(raw)
            if m and not raw.lstrip().startswith("#"):
                name = re.sub(r"\s+", "", m.group(2))
                occ = counts.get(name, 0) if m.group(1) == "[[" else 0
                counts[name] = occ + 1
                self.sections.append((name, occ, k))

    def _span(self, name: str, occ: int) -> tuple[int, int] | None:
        for i, (n, o, k) in enumerate(self.sections):
            if n == name and o == occ:
                end = self.sections[i + 1][2] if i + 1 < len(self.sections) else len(self.lines)
                return k, end
        return None

    def line(self, path: tuple) -> int | None:
        """1-based line of the deepest part of ``path`` found (its table header at least)."""
        parts = [p for p in path if not isinstance(p, int)]
        best: int | None = None
        # the longest table prefix with a header, then the remaining keys inside it
        for cut in range(len(path), 0, -1):
            head = path[:cut]
            if head and isinstance(head[-1], int):
                name, occ = ".".join(str(p) for p in head[:-1]), head[-1]
            else:
                name, occ = ".".join(str(p) for p in head), 0
            span = self._span(name, occ)
            if span is None:
                continue
            best = span[0] + 1
            rest = list(path[cut:])
            lo = span[0] + 1
            for key in rest:
                if isinstance(key, int):  # the key-th inline table of the array found last
                    k = _nth_inline_table(self.lines, lo, span[1], key)
                    if k is None:
                        break
                    best, lo = k + 1, k
                    continue
                pat = re.compile(
                    rf"\s*(\"?){re.escape(str(key))}\1\s*=|.*[{{,]\s*{re.escape(str(key))}\s*="
                )
                for k in range(lo, span[1]):
                    if pat.match(self.lines[k]) and not self.lines[k].lstrip().startswith("#"):
                        best, lo = k + 1, k
                        break
                else:
                    break
            return best
        # a top-level key or a dotted key with no header of its own
        for k, raw in enumerate(self.lines):
            if parts and re.match(rf"\s*{re.escape(str(parts[0]))}\s*[=.]", raw):
                return k + 1
        return best


def _nth_inline_table(lines: list[str], lo: int, hi: int, index: int) -> int | None:
    """The line (0-based) of the ``index``-th inline table (``{``) of the array whose key is on
    line ``lo``, before line ``hi``; None if there is none."""
    seen = 0
    for k in range(lo, hi):
        text = lines[k].split("=", 1)[-1] if k == lo else lines[k]
        if text.lstrip().startswith("#"):
            continue
        seen += text.split("#", 1)[0].count("{")
        if seen > index:
            return k
    return None


# -- the parsed spec -----------------------------------------------------------------------------


@dataclass(frozen=True)
class ParamSpec:
    """One declared parameter of a spec (a ``[parameters]`` entry).

    Attributes
    ----------
    name : str
        Parameter name (a symbol in the expressions).
    default : float
        Default value, in ``unit``.
    unit, doc : str
        Unit text (e.g. ``"kg"``) and one-line description.
    low, high : float or None
        Range bounds (None: unbounded); ``low_open``/``high_open`` say whether each is excluded.
    integer : bool
        Whether the value must be an integer (e.g. the rimless wheel's spokes).
    """

    name: str
    default: float
    unit: str
    doc: str
    low: float | None
    high: float | None
    low_open: bool
    high_open: bool
    integer: bool


@dataclass(frozen=True)
class GuardSpec:
    """One guard of a spec: a zero crossing of ``expr`` in ``direction``.

    Attributes
    ----------
    name : str
        Guard name (a phase, or a fall outcome).
    expr : sympy.Expr
        Expression in the state symbols, ``slope`` (rad) and the parameters.
    direction : int
        +1: crossing upward, -1: downward.
    """

    name: str
    expr: sp.Expr
    direction: int
    #: phases only: the lock this guard engages (its impact ``{ lock = NAME }``), or None
    lock: str | None = None
    #: phases only: the fall guards armed during the phase that ends at this guard
    falls: tuple["GuardSpec", ...] = ()
    #: the outcome of a step that starts on this guard (``start_fall``, see the module docstring)
    start_fall: str | None = None


@dataclass(frozen=True)
class LockSpec:
    """A ``[[locks]]`` entry: the locked ``angle`` and its constant gradient ``row`` (the
    constraint ``row . q' = 0``, first nonzero coefficient positive)."""

    name: str
    angle: sp.Expr
    row: tuple[float, ...]


@dataclass
class WalkerSpec:
    """A checked spec, in sympy. Built by :func:`parse_spec`; :func:`model_class` makes the model.

    Expressions are in the coordinates ``q`` (angles from the vertical, clockwise positive, rad),
    their rates ``qd`` (rad/s), ``slope`` (rad) and the parameter symbols; positions in m with the
    stance foot at the origin, y up.

    Attributes
    ----------
    source, text, name, description : str
        File name, TOML text, model name and one-line description.
    q, qd, slope : sympy.Symbol
        Coordinates, rates (tuples) and the slope symbol.
    params, param_symbols : tuple
        The :class:`ParamSpec` entries and their symbols, in parameter-vector order.
    masses, bodies, points, swing_foot
        Point masses, rigid links, named points and the swing foot's position.
    phases, falls : tuple of GuardSpec
        Phase guards in order (the last is heel strike) and fall guards.
    relabel, section_normal, section_offset, seeds, upright, swing_leg
        The hybrid structure and the gait-search hooks of
        :class:`~bipedlab.passive.models.base.WalkerModel`.
    """

    source: str
    text: str
    name: str
    description: str
    q: tuple[sp.Symbol, ...]
    qd: tuple[sp.Symbol, ...]
    slope: sp.Symbol
    params: tuple[ParamSpec, ...]
    param_symbols: tuple[sp.Symbol, ...]
    gravity: sp.Expr
    limit: sp.Symbol | None
    masses: tuple[PointMass, ...]
    bodies: tuple[RigidBody, ...]
    points: dict[str, tuple[sp.Expr, sp.Expr]]
    swing_foot: tuple[sp.Expr, sp.Expr]
    input_names: tuple[str, ...]
    inputs: tuple[tuple[sp.Expr, ...], ...]
    phases: tuple[GuardSpec, ...]
    falls: tuple[GuardSpec, ...]
    relabel: tuple[sp.Expr, ...]
    section_normal: tuple[float, ...]
    section_offset: sp.Expr
    seeds: tuple[tuple[sp.Expr, sp.Expr], ...]
    upright: tuple[sp.Expr, ...]
    swing_leg: sp.Expr
    settings: dict[str, Any] = field(default_factory=dict)
    locks: tuple[LockSpec, ...] = ()
    #: ``(state index, expression)``: seeds set from the other states after sampling
    seed_ties: tuple[tuple[int, sp.Expr], ...] = ()

    @property
    def coordinate_names(self) -> tuple[str, ...]:
        """The coordinate names, e.g. ``("th1", "th2")``."""
        return tuple(s.name for s in self.q)

    @property
    def state_symbols(self) -> tuple[sp.Symbol, ...]:
        """The state symbols ``q + qd`` (angles, then their rates)."""
        return self.q + self.qd

    def definition(self) -> Definition:
        """The :class:`~bipedlab.passive.models.derivation.Definition` the equations are derived from.

        Returns
        -------
        Definition
            Point masses, rigid bodies, swing foot, inputs and drawing points (those that are not masses).
        """
        draw = tuple(
            (n, p) for n, p in self.points.items() if n not in {m.name for m in self.masses}
        )
        return Definition(
            name=self.name,
            q=self.q,
            params=self.param_symbols,
            gravity=self.gravity,
            masses=self.masses,
            swing_foot=self.swing_foot,
            inputs=self.inputs,
            draw_points=draw,
            limit=self.limit,
            bodies=self.bodies,
        )


class _Parser:
    def __init__(self, text: str, source: str):
        self.text, self.source = text, source
        self.loc = _Locator(text)
        try:
            self.data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as e:
            m = re.search(r"at line (\d+)", str(e))
            raise SpecError(
                source, int(m.group(1)) if m else None, "", f"not valid TOML: {e}"
            ) from None
        self.symbols: dict[str, sp.Expr] = {}

    # errors and typed access
    def error(self, path: tuple, message: str) -> SpecError:
        key = ".".join(f"[{p}]" if isinstance(p, int) else str(p) for p in path).replace(".[", "[")
        return SpecError(self.source, self.loc.line(path), key, message)

    def get(self, path: tuple, kind: type | tuple, default: Any = ..., node: Any = None) -> Any:
        node = self.data if node is None else node
        cur = node
        for p in path if node is self.data else path[-1:]:
            in_table = isinstance(cur, dict) and not isinstance(p, int) and p in cur
            if in_table or (isinstance(cur, list) and isinstance(p, int) and p < len(cur)):
                cur = cur[p]
            else:
                if default is ...:
                    raise self.error(path, "missing")
                return default
        if not isinstance(cur, kind) or (kind in (int, float) and isinstance(cur, bool)):
            names = (
                kind.__name__ if isinstance(kind, type) else " or ".join(k.__name__ for k in kind)
            )
            raise self.error(path, f"expected {_toml_kind(names)}, got {cur!r}")
        return cur

    def table(self, path: tuple, required: bool = True) -> dict:
        return self.get(path, dict, ... if required else {})

    def check_keys(self, path: tuple, node: dict, allowed: set[str]) -> None:
        for k in node:
            if k not in allowed:
                raise self.error(path + (k,), f"unknown key (known: {', '.join(sorted(allowed))})")

    def name(self, path: tuple, value: Any) -> str:
        if not isinstance(value, str) or not _NAME.fullmatch(value):
            raise self.error(path, f"expected a name (letters, digits, _), got {value!r}")
        if value in _FUNCTIONS or value in ("slope", GROUND):
            raise self.error(path, f"{value!r} is reserved")
        return value

    def expr(self, path: tuple, value: Any, allowed: set[sp.Symbol] | None = None) -> sp.Expr:
        """``value`` (number or expression text) as sympy, over the known names."""
        if isinstance(value, bool) or not isinstance(value, (int, float, str)):
            raise self.error(path, f"expected a number or an expression, got {value!r}")
        if not isinstance(value, str):
            return sp.Integer(value) if isinstance(value, int) else sp.Float(value)
        if not _SAFE.fullmatch(value) or "__" in value or not value.strip():
            raise self.error(path, f"{value!r} is not an expression (arithmetic, names, numbers)")
        for word in re.findall(r"[A-Za-z_][A-Za-z0-9_]*", value):
            if word not in self.symbols and word not in _FUNCTIONS:
                known = ", ".join(sorted(self.symbols))
                raise self.error(path, f"unknown name {word!r} in {value!r} (known: {known})")
        try:
            e = sp.parse_expr(
                value,
                local_dict=dict(self.symbols),
                global_dict={
                    "__builtins__": {},
                    **_FUNCTIONS,
                    "Integer": sp.Integer,
                    "Float": sp.Float,
                    "Rational": sp.Rational,
                    "Symbol": sp.Symbol,
                },
            )
        except Exception as exc:  # noqa: BLE001 - any parse failure is the spec's error
            raise self.error(path, f"cannot parse {value!r}: {type(exc).__name__}") from None
        e = sp.sympify(e)
        if allowed is not None:
            bad = e.free_symbols - allowed
            if bad:
                raise self.error(
                    path,
                    f"{', '.join(sorted(map(str, bad)))} not allowed here "
                    f"(only {', '.join(sorted(map(str, allowed))) or 'numbers'})",
                )
        return e

    # -- the sections ---------------------------------------------------------------------------
    def parse(self) -> WalkerSpec:
        d = self.data
        top = {
            "model",
            "parameters",
            "constants",
            "links",
            "masses",
            "inputs",
            "contact",
            "phases",
            "falls",
            "locks",
            "impact",
            "section",
            "gaits",
        }
        self.check_keys((), d, top)
        model = self.table(("model",))
        self.check_keys(
            ("model",),
            model,
            {
                "name",
                "description",
                "coordinates",
                "gravity",
                "slope_range",
                "reference_slope",
                "time_limit",
                "length_unit",
                "time_unit",
                "limit",
            },
        )
        name = self.name(("model", "name"), self.get(("model", "name"), str))
        coords = self.get(("model", "coordinates"), list)
        if not coords:
            raise self.error(("model", "coordinates"), "at least one coordinate")
        q = tuple(sp.Symbol(self.name(("model", "coordinates"), c), real=True) for c in coords)
        qd = tuple(sp.Symbol("d" + s.name, real=True) for s in q)
        if len(set(q)) != len(q):
            raise self.error(("model", "coordinates"), "names must differ")
        slope = sp.Symbol("slope", real=True)
        params = self.parameters()
        psyms = tuple(
            sp.Symbol(p.name, positive=True)
            if p.low is not None and p.low >= 0
            else sp.Symbol(p.name, real=True)
            for p in params
        )
        taken = {s.name for s in q + qd}
        for p in params:
            if p.name in taken:
                raise self.error(
                    ("parameters", p.name), "name already used by a coordinate or rate"
                )
        self.symbols = {s.name: s for s in q + psyms}
        limit = None
        if "limit" in model:
            lname = self.name(("model", "limit"), self.get(("model", "limit"), str))
            if lname in self.symbols or lname in taken:
                raise self.error(
                    ("model", "limit"), f"{lname!r} is already a coordinate or parameter"
                )
            limit = sp.Symbol(lname, positive=True)
            self.symbols[lname] = limit
        # constants: substituted in order, each may use the earlier ones
        for cname, value in self.table(("constants",), required=False).items():
            self.name(("constants", cname), cname)
            if cname in self.symbols or cname in taken:
                raise self.error(("constants", cname), "name already used")
            self.symbols[cname] = self.expr(("constants", cname), value)
        mechanical = set(q) | set(psyms) | ({limit} if limit is not None else set())
        gravity = self.expr(("model", "gravity"), model.get("gravity", "g"), set(psyms))
        points, masses, bodies, angles = self.links(mechanical)
        masses += self.point_masses(points, mechanical)
        names = [m.name for m in masses] + [b.name for b in bodies]
        if len(set(names)) != len(names):
            raise self.error(("masses",), f"mass and link names must differ: {names}")
        if not masses and not bodies:
            raise self.error(("links",), "the walker has no mass")
        contact = self.table(("contact",))
        self.check_keys(("contact",), contact, {"swing_foot"})
        foot_name = self.get(("contact", "swing_foot"), str)
        if foot_name not in points:
            raise self.error(
                ("contact", "swing_foot"),
                f"unknown point {foot_name!r} (points: {', '.join(points)})",
            )
        input_names, inputs = self.inputs(angles, q, set(q) | set(psyms))
        # guards, relabelling, section, seeds may use the rates and the slope too
        self.symbols.update({s.name: s for s in qd})
        self.symbols["slope"] = slope
        state_ok = set(q) | set(qd) | set(psyms) | {slope}
        self.rates = set(qd)
        locks = self.locks(q, set(q) | set(psyms))
        phases = self.guards("phases", state_ok, locks)
        if not phases:
            raise self.error(("phases",), "at least one phase guard (heel strike, the last)")
        falls = self.guards("falls", state_ok)
        self.check_locks(locks, phases)
        relabel = self.relabel(q, qd, set(q) | set(psyms))
        normal, offset = self.section(q + qd, slope, set(psyms))
        seeds, upright, swing_leg = self.gaits(q, qd, slope, set(psyms), state_ok)
        ties = self.seed_ties(q + qd, normal, state_ok)
        settings = self.settings(model)
        return WalkerSpec(
            source=self.source,
            text=self.text,
            name=name,
            description=self.get(("model", "description"), str, ""),
            q=q,
            qd=qd,
            slope=slope,
            params=params,
            param_symbols=psyms,
            gravity=gravity,
            limit=limit,
            masses=tuple(masses),
            bodies=tuple(bodies),
            points=points,
            swing_foot=points[foot_name],
            input_names=input_names,
            inputs=inputs,
            phases=phases,
            falls=falls,
            relabel=relabel,
            section_normal=normal,
            section_offset=offset,
            seeds=seeds,
            upright=upright,
            swing_leg=swing_leg,
            settings=settings,
            locks=locks,
            seed_ties=ties,
        )

    def parameters(self) -> tuple[ParamSpec, ...]:
        out = []
        for pname, node in self.table(("parameters",), required=False).items():
            path = ("parameters", pname)
            self.name(path, pname)
            if not isinstance(node, dict):
                raise self.error(path, "expected a table {default, unit, doc, range}")
            self.check_keys(path, node, {"default", "unit", "doc", "range", "integer"})
            default = self.get(path + ("default",), (int, float), node=node)
            unit = self.get(path + ("unit",), str, node=node)
            doc = self.get(path + ("doc",), str, "", node=node)
            integer = self.get(path + ("integer",), bool, False, node=node)
            rng = self.get(path + ("range",), str, "(-inf, inf)", node=node)
            m = _INTERVAL.fullmatch(rng)
            try:
                lo, hi = (float(m.group(2)), float(m.group(3))) if m else (None, None)
            except ValueError:
                lo = hi = None
            if lo is None or not lo < hi:
                raise self.error(
                    path + ("range",), f'expected an interval like "(0, 10]", got {rng!r}'
                )
            spec = ParamSpec(
                pname,
                float(default),
                unit,
                doc,
                None if lo == -math.inf else lo,
                None if hi == math.inf else hi,
                m.group(1) == "(",
                m.group(4) == ")",
                integer,
            )
            try:
                _check_param(spec, default)
            except ParameterError as e:
                raise self.error(path + ("default",), str(e)) from None
            out.append(spec)
        return tuple(out)

    def links(self, allowed):
        points: dict[str, tuple[sp.Expr, sp.Expr]] = {ORIGIN: (sp.Integer(0), sp.Integer(0))}
        masses: list[PointMass] = []
        bodies: list[RigidBody] = []
        angles: dict[str, sp.Expr] = {GROUND: sp.Integer(0)}
        for k, node in enumerate(self.get(("links",), list, [])):
            path = ("links", k)
            if not isinstance(node, dict):
                raise self.error(path, "expected a table")
            self.check_keys(
                path, node, {"name", "from", "end", "angle", "length", "mass", "com", "inertia"}
            )
            lname = self.name(path + ("name",), self.get(path + ("name",), str, node=node))
            if lname in angles:
                raise self.error(path + ("name",), f"link {lname!r} declared twice")
            start = self.get(path + ("from",), str, node=node)
            if start not in points:
                raise self.error(
                    path + ("from",),
                    f"unknown point {start!r} (points so far: {', '.join(points)})",
                )
            end = self.name(
                path + ("end",), self.get(path + ("end",), str, f"{lname}_end", node=node)
            )
            if end in points:
                raise self.error(path + ("end",), f"point {end!r} already defined")
            angle = self.expr(
                path + ("angle",),
                self.get(path + ("angle",), (str, int, float), node=node),
                allowed,
            )
            length = self.expr(
                path + ("length",),
                self.get(path + ("length",), (str, int, float), node=node),
                allowed,
            )
            mass = self.expr(path + ("mass",), node.get("mass", 0), allowed)
            inertia = self.expr(path + ("inertia",), node.get("inertia", 0), allowed)
            if mass != 0 and "com" not in node:
                raise self.error(
                    path,
                    "a link with mass needs com (distance of its centre of mass from `from`, m)",
                )
            com = self.expr(path + ("com",), node.get("com", 0), allowed)
            x0, y0 = points[start]
            u = (sp.sin(angle), sp.cos(angle))
            points[end] = (x0 + length * u[0], y0 + length * u[1])
            c = (x0 + com * u[0], y0 + com * u[1])
            angles[lname] = angle
            if inertia != 0:
                bodies.append(RigidBody(lname, mass, c, angle, inertia))
                points[lname] = c
            elif mass != 0:
                masses.append(PointMass(lname, mass, c))
                points.setdefault(lname, c)
        self.link_angles = angles
        return points, masses, bodies, angles

    def point_masses(self, points, allowed) -> list[PointMass]:
        out = []
        for k, node in enumerate(self.get(("masses",), list, [])):
            path = ("masses", k)
            if not isinstance(node, dict):
                raise self.error(path, "expected a table")
            self.check_keys(path, node, {"name", "at", "mass"})
            mname = self.name(path + ("name",), self.get(path + ("name",), str, node=node))
            at = self.get(path + ("at",), str, node=node)
            if at not in points:
                raise self.error(
                    path + ("at",), f"unknown point {at!r} (points: {', '.join(points)})"
                )
            mass = self.expr(
                path + ("mass",), self.get(path + ("mass",), (str, int, float), node=node), allowed
            )
            out.append(PointMass(mname, mass, points[at]))
        return out

    def inputs(self, angles, q, allowed):
        names, rows = [], []
        for k, node in enumerate(self.get(("inputs",), list, [])):
            path = ("inputs", k)
            if not isinstance(node, dict):
                raise self.error(path, "expected a table")
            self.check_keys(path, node, {"name", "between", "generalized"})
            iname = self.name(path + ("name",), self.get(path + ("name",), str, node=node))
            if ("between" in node) == ("generalized" in node):
                raise self.error(
                    path, "give exactly one of between = [A, B] or generalized = [...]"
                )
            if "between" in node:
                pair = self.get(path + ("between",), list, node=node)
                if len(pair) != 2 or any(p not in angles for p in pair):
                    raise self.error(path + ("between",), f"two of {', '.join(angles)}")
                rel = angles[pair[1]] - angles[pair[0]]
                row = tuple(sp.diff(rel, s) for s in q)
            else:
                vals = self.get(path + ("generalized",), list, node=node)
                if len(vals) != len(q):
                    raise self.error(
                        path + ("generalized",), f"{len(q)} entries, one per coordinate"
                    )
                row = tuple(self.expr(path + ("generalized",), v, allowed) for v in vals)
            names.append(iname)
            rows.append(row)
        if len(set(names)) != len(names):
            raise self.error(("inputs",), "input names must differ")
        return tuple(names), tuple(rows)

    def guards(self, key: str, allowed, locks=()) -> tuple[GuardSpec, ...]:
        nodes = self.get((key,), list, [])
        out = []
        for k, node in enumerate(nodes):
            path = (key, k)
            if key != "phases":
                out.append(self.guard(path, node, allowed, start=True))
                continue
            g = self.guard(path, node, allowed, start=k == 0, phase=True)
            lock = None
            if "impact" in node:
                lock = self.phase_impact(path + ("impact",), node["impact"], k == len(nodes) - 1)
                if lock is not None and lock not in {lk.name for lk in locks}:
                    known = ", ".join(lk.name for lk in locks) or "none declared"
                    raise self.error(
                        path + ("impact", "lock"), f"unknown lock {lock!r} ([[locks]]: {known})"
                    )
            falls = []
            for i, fnode in enumerate(self.get(path + ("falls",), list, [], node=node)):
                falls.append(self.guard(path + ("falls", i), fnode, allowed, start=k == 0))
            out.append(replace(g, lock=lock, falls=tuple(falls)))
        if len({g.name for g in out}) != len(out):
            raise self.error((key,), "guard names must differ")
        return tuple(out)

    def guard(self, path: tuple, node: Any, allowed, start: bool, phase: bool = False) -> GuardSpec:
        """One guard table ``{name, guard, direction[, start_fall]}`` (a phase's also ``impact``
        and ``falls``); ``start``: whether ``start_fall`` may be given here (the first phase's
        guard and falls, and the [[falls]])."""
        if not isinstance(node, dict):
            raise self.error(path, "expected a table")
        keys = {"name", "guard", "direction", "start_fall"}
        self.check_keys(path, node, keys | ({"impact", "falls"} if phase else set()))
        gname = self.name(path + ("name",), self.get(path + ("name",), str, node=node))
        expr = self.expr(
            path + ("guard",),
            self.get(path + ("guard",), (str, int, float), node=node),
            allowed,
        )
        dirn = node.get("direction")
        direction = (
            {"+": 1, "up": 1, 1: 1, "-": -1, "down": -1, -1: -1}.get(dirn)
            if not isinstance(dirn, bool)
            else None
        )
        if direction is None:
            raise self.error(path + ("direction",), f'"+" (rising through 0) or "-", got {dirn!r}')
        start_fall = None
        if "start_fall" in node:
            if not start:
                raise self.error(
                    path + ("start_fall",),
                    "only on the first phase's guard and falls, and on [[falls]] (a step starts "
                    "in the first phase)",
                )
            start_fall = self.name(
                path + ("start_fall",), self.get(path + ("start_fall",), str, node=node)
            )
            if phase and expr.free_symbols & self.rates:
                raise self.error(
                    path + ("start_fall",),
                    "a phase guard with start_fall may use only the coordinates "
                    "(its second time derivative is taken)",
                )
        return GuardSpec(gname, expr, direction, start_fall=start_fall)

    def phase_impact(self, path: tuple, imp: Any, last: bool) -> str | None:
        """A phase's ``impact``: ``"plastic"`` (the last phase: heel strike) or ``{ lock = NAME
        }`` (an earlier phase: a lock impact). Returns the lock's name, or None."""
        if last:
            if imp != "plastic":
                raise self.error(
                    path,
                    f'"plastic" (the last phase is heel strike: the swing foot\'s plastic '
                    f"impact, keeping the active locks), got {imp!r}",
                )
            return None
        if not isinstance(imp, dict):
            raise self.error(
                path,
                f'{{ lock = "NAME" }} (an impact before heel strike locks a joint), got {imp!r}',
            )
        self.check_keys(path, imp, {"lock"})
        return self.name(path + ("lock",), self.get(path + ("lock",), str, node=imp))

    def locks(self, q, allowed) -> tuple[LockSpec, ...]:
        """The ``[[locks]]``: each a ``name`` and an ``angle`` linear in the coordinates."""
        out = []
        for k, node in enumerate(self.get(("locks",), list, [])):
            path = ("locks", k)
            if not isinstance(node, dict):
                raise self.error(path, "expected a table")
            self.check_keys(path, node, {"name", "angle"})
            lname = self.name(path + ("name",), self.get(path + ("name",), str, node=node))
            if lname in {lk.name for lk in out}:
                raise self.error(path + ("name",), f"lock {lname!r} declared twice")
            angle = self.expr(
                path + ("angle",),
                self.get(path + ("angle",), (str, int, float), node=node),
                allowed,
            )
            grad = [sp.diff(angle, s) for s in q]
            if any(not c.is_number for c in grad) or all(c == 0 for c in grad):
                raise self.error(
                    path + ("angle",),
                    "must be linear in the coordinates with numeric coefficients "
                    "(its gradient is the constant constraint row)",
                )
            row = [float(c) for c in grad]
            sign = next(1.0 if c > 0 else -1.0 for c in row if c != 0)
            out.append(LockSpec(lname, angle, tuple(sign * c + 0.0 for c in row)))
        return tuple(out)

    def check_locks(self, locks, phases) -> None:
        """Each declared lock engaged by exactly one phase."""
        for k, lk in enumerate(locks):
            users = [g.name for g in phases if g.lock == lk.name]
            if len(users) != 1:
                raise self.error(
                    ("locks", k, "name"),
                    f"lock {lk.name!r} must be engaged by one phase (impact = "
                    f'{{ lock = "{lk.name}" }}), found {len(users)}',
                )

    def seed_ties(self, x, normal, allowed) -> tuple[tuple[int, sp.Expr], ...]:
        """Seeds given as an expression (``th3 = "th2"``): set from the others after sampling."""
        out = []
        for i, s in enumerate(x):
            path = ("gaits", "seeds", s.name)
            value = self.data["gaits"]["seeds"][s.name]
            if not isinstance(value, str):
                continue
            if normal[i] != 0:
                raise self.error(
                    path, "a tied seed must not enter the section equation (it is set after it)"
                )
            out.append((i, self.expr(path, value, allowed)))
        return tuple(out)

    def relabel(self, q, qd, allowed) -> tuple[sp.Expr, ...]:
        node = self.table(("impact",))
        self.check_keys(("impact",), node, {"relabel"})
        rel = self.get(("impact", "relabel"), dict)
        names = [s.name for s in q]
        for k in rel:
            if k not in names:
                raise self.error(("impact", "relabel", k), f"not a coordinate ({', '.join(names)})")
        out_q = []
        for s in q:
            if s.name not in rel:
                raise self.error(("impact", "relabel"), f"missing coordinate {s.name}")
            e = self.expr(("impact", "relabel", s.name), rel[s.name], allowed)
            if any(sp.diff(e, a, b) != 0 for a in q for b in q) or any(
                not sp.diff(e, a).is_number for a in q
            ):
                raise self.error(
                    ("impact", "relabel", s.name),
                    "must be affine in the coordinates with numeric coefficients",
                )
            out_q.append(e)
        rates = [sum(sp.diff(e, a) * r for a, r in zip(q, qd)) for e in out_q]
        return tuple(out_q) + tuple(rates)

    def section(self, x, slope, psyms):
        self.check_keys(("section",), self.table(("section",)), {"equation"})
        text = self.get(("section", "equation"), str)
        if text.count("=") != 1:
            raise self.error(("section", "equation"), 'one equation "lhs = rhs"')
        lhs, rhs = text.split("=")
        e = sp.expand(
            self.expr(("section", "equation"), lhs) - self.expr(("section", "equation"), rhs)
        )
        normal = [sp.diff(e, s) for s in x]
        if any(not c.is_number for c in normal) or all(c == 0 for c in normal):
            raise self.error(
                ("section", "equation"), "must be linear in the state with numeric coefficients"
            )
        offset = sp.expand(-(e - sum(c * s for c, s in zip(normal, x))))
        if offset.free_symbols - ({slope} | psyms):
            raise self.error(
                ("section", "equation"), "its constant may use only slope and parameters"
            )
        return tuple(float(c) for c in normal), offset

    def gaits(self, q, qd, slope, psyms, state_ok):
        node = self.table(("gaits",))
        self.check_keys(("gaits",), node, {"seeds", "upright", "swing_leg"})
        seeds_node = self.get(("gaits", "seeds"), dict)
        seeds = []
        for s in q + qd:
            if s.name not in seeds_node:
                raise self.error(
                    ("gaits", "seeds"),
                    f"missing {s.name} (give [low, high] for each "
                    f"state: {', '.join(v.name for v in q + qd)})",
                )
            pair = seeds_node[s.name]
            path = ("gaits", "seeds", s.name)
            if isinstance(pair, str):  # tied to the others (see seed_ties): 0 in the box
                seeds.append((sp.Integer(0), sp.Integer(0)))
                continue
            if not isinstance(pair, list) or len(pair) != 2:
                raise self.error(path, f'[low, high] or a tie "expression", got {pair!r}')
            seeds.append(tuple(self.expr(path, v, {slope} | psyms) for v in pair))
        for k in seeds_node:
            if k not in [s.name for s in q + qd]:
                raise self.error(("gaits", "seeds", k), "not a state name")
        upright = []
        for text in self.get(("gaits", "upright"), list, []):
            path = ("gaits", "upright")
            m = re.fullmatch(r"(.+?)(<|>)(.+)", str(text))
            if not m:
                raise self.error(path, f'"lhs > rhs" or "lhs < rhs", got {text!r}')
            a, b = self.expr(path, m.group(1), state_ok), self.expr(path, m.group(3), state_ok)
            upright.append(a - b if m.group(2) == ">" else b - a)  # each > 0
        swing = self.expr(
            ("gaits", "swing_leg"),
            node.get("swing_leg", q[1].name if len(q) > 1 else q[0].name),
            set(q) | psyms,
        )
        return tuple(seeds), tuple(upright), swing

    def settings(self, model: dict) -> dict[str, Any]:
        out: dict[str, Any] = {}
        if "slope_range" in model:
            r = self.get(("model", "slope_range"), list)
            if len(r) != 2 or not all(isinstance(v, (int, float)) for v in r) or not r[0] < r[1]:
                raise self.error(
                    ("model", "slope_range"), f"[low, high] with low < high, got {r!r}"
                )
            out["slope_range"] = (float(r[0]), float(r[1]))
        for key in ("reference_slope", "time_limit"):
            if key in model:
                v = float(self.get(("model", key), (int, float)))
                if key == "time_limit" and not v > 0:
                    raise self.error(("model", key), "a positive number")
                out[key] = v
        lo, hi = out.get("slope_range", WalkerModel.slope_range)
        ref = out.get("reference_slope", WalkerModel.reference_slope)
        if not lo < ref < hi:
            raise self.error(("model", "reference_slope"), f"inside slope_range ({lo}, {hi})")
        for key in ("length_unit", "time_unit"):
            if key in model:
                out[key] = self.get(("model", key), str)
        return out


def _toml_kind(names: str) -> str:
    return (
        names.replace("dict", "a table")
        .replace("list", "an array")
        .replace("str", "a string")
        .replace("float", "a number")
        .replace("int", "a number")
        .replace("bool", "true or false")
    )


def _check_param(p: ParamSpec, value: Any) -> float:
    from bipedlab.errors import check_range

    v = check_range(
        p.name, value, p.low, p.high, low_open=p.low_open, high_open=p.high_open, unit=p.unit
    )
    if p.integer and v != int(v):
        raise ParameterError(p.name, value, f"an integer in {_interval(p)} {p.unit}".rstrip())
    return v


def _interval(p: ParamSpec) -> str:
    lo = "-inf" if p.low is None else f"{p.low:g}"
    hi = "inf" if p.high is None else f"{p.high:g}"
    return f"{'(' if p.low_open else '['}{lo}, {hi}{')' if p.high_open else ']'}"


def parse_spec(text: str, source: str = "<spec>") -> WalkerSpec:
    """Parse and check a walker spec.

    Parameters
    ----------
    text : str
        The spec, TOML text (format in the module docstring).
    source : str
        Name used in error messages (the file name).

    Returns
    -------
    WalkerSpec
        The checked spec, in sympy.

    Raises
    ------
    SpecError
        For any malformed or inconsistent entry, naming the line and the key.
    """
    return _Parser(text, source).parse()


# -- numeric functions of the spec's expressions -------------------------------------------------


def _guard_function(spec: WalkerSpec, g: GuardSpec, pvals: np.ndarray):
    """``fun(x, slope)`` of a guard with the parameter values substituted: over ``math`` for
    numbers, and the sympy expression itself for sympy arguments (the heyoka backend compiles that
    into an event, see :class:`~bipedlab.passive.models.base.Guard`)."""
    n = len(spec.q)
    slope_sym = spec.slope
    e = g.expr.xreplace({s: sp.Float(float(v)) for s, v in zip(spec.param_symbols, pvals)})
    numeric = sp.lambdify([list(spec.state_symbols[: 2 * n]), slope_sym], e, modules="math")

    def fun(x, slope):
        if isinstance(x, np.ndarray) and x.dtype.kind == "f":  # the integrators' call: numbers
            return float(numeric(list(x), slope))
        if isinstance(slope, sp.Basic) or any(isinstance(v, sp.Basic) for v in x):
            return e.xreplace(dict(zip(spec.state_symbols, x)) | {slope_sym: slope})
        return float(numeric(list(x), slope))

    fun.__name__ = g.name
    fun.__doc__ = f"{g.name}: {g.expr} (from {spec.source})"
    return fun


def _numeric(spec: WalkerSpec, exprs, args) -> Any:
    """``sympy.lambdify`` over ``math`` of ``exprs`` in ``args`` (symbols)."""
    return sp.lambdify(args, exprs, modules="math")


class SpecWalker(WalkerModel):
    """A walker built from a :class:`WalkerSpec` (subclassed per spec by :func:`model_class`).

    The hooks of :class:`~bipedlab.passive.models.base.WalkerModel` evaluate the spec's expressions
    with the instance's parameter values substituted. Conventions as in the module docstring: angles
    from the vertical, clockwise positive, rad; y up, stance foot at the origin.
    """

    spec: WalkerSpec

    @classmethod
    def definition(cls) -> Definition:
        """The spec's :class:`~bipedlab.passive.models.derivation.Definition` (:meth:`WalkerSpec.definition`).

        Returns
        -------
        Definition
            The symbolic description.
        """
        return cls.spec.definition()

    @cached_property
    def _functions(self) -> dict[str, Any]:
        s = self.spec
        pv = {k: sp.Float(float(v)) for k, v in zip(s.param_symbols, self.p)}
        at_limit = {s.limit: sp.Integer(0)} if s.limit is not None else {}
        state = list(s.state_symbols)
        total = sum((m.mass for m in s.masses), sp.Integer(0)) + sum(
            (b.mass for b in s.bodies), sp.Integer(0)
        )
        swing_rate = sum(sp.diff(s.swing_leg, a) * r for a, r in zip(s.q, s.qd))
        return {
            "phases": _phase_guards(self, pv),
            "start": _start_checks(self, pv),
            "ties": tuple(
                (i, _numeric(s, e.xreplace(pv), state + [s.slope])) for i, e in s.seed_ties
            ),
            "falls": tuple(
                Guard(g.name, _guard_function(s, g, self.p), g.direction) for g in s.falls
            ),
            "offset": _numeric(s, s.section_offset.xreplace(pv), [s.slope]),
            "seeds": _numeric(
                s,
                [[lo.xreplace(pv) for lo, _ in s.seeds], [hi.xreplace(pv) for _, hi in s.seeds]],
                [s.slope],
            ),
            "upright": _numeric(s, [e.xreplace(pv) for e in s.upright], state),
            "swing": _numeric(s, [s.swing_leg.xreplace(pv), swing_rate.xreplace(pv)], state),
            "total_mass": float(total.xreplace(at_limit).xreplace(pv)),
            "gravity": float(s.gravity.xreplace(pv)),
            "relabel": _affine(s, pv),
        }

    def phase_guards(self) -> tuple[Guard, ...]:
        """The spec's ``[[phases]]`` guards, in order (the last is heel strike).

        Returns
        -------
        tuple of Guard
            Guards whose functions accept numbers or sympy symbols.
        """
        return self._functions["phases"]

    def start_fall(self, x: np.ndarray, slope: float) -> str | None:
        """The ``start_fall`` outcome of the first guard the step starts on, in the spec's order.

        See the module docstring: at rest on the first phase's guard and accelerated across it, or
        on a fall guard moving across it (both within ``START_TOL``).

        Parameters
        ----------
        x : numpy.ndarray (n_x,)
            Post-impact state, rad and rad/s.
        slope : float
            Slope angle, rad.

        Returns
        -------
        str or None
            The outcome's name, or None when the step starts on no such guard.
        """
        n = self.n_q
        x = np.asarray(x, dtype=float)
        accel = None
        for name, at_rest, direction, g, g1, g2 in self._functions["start"]:
            if abs(g(*x, *np.zeros(n), slope)) > START_TOL:  # g uses no accelerations
                continue
            if accel is None:  # the first phase's (free or constrained) accelerations
                J = phase_constraint(self.phase_guards()[0], n)
                qq, qd = x[:n], x[n:]
                accel = (
                    self.acceleration(qq, qd)
                    if J is None
                    else self.constrained_acceleration(qq, qd, J)
                )
            rate = g1(*x, *accel, slope)
            if at_rest:
                if abs(rate) <= START_TOL and direction * g2(*x, *accel, slope) > 0.0:
                    return name
            elif direction * rate > START_TOL:
                return name
        return None

    def gait_seeds(self, slope: float, n: int = 64) -> np.ndarray:
        """The seeds of :meth:`WalkerModel.gait_seeds`, then the tied states (``[gaits] seeds``
        given as an expression) set from the others.

        Parameters
        ----------
        slope : float
            Slope angle, rad.
        n : int
            Number of seeds.

        Returns
        -------
        numpy.ndarray (n, n_x)
            Post-impact states on the section, rad and rad/s.
        """
        seeds = super().gait_seeds(slope, n)
        for i, f in self._functions["ties"]:
            seeds[:, i] = [f(*row, slope) for row in seeds]
        return seeds

    def fall_guards(self) -> tuple[Guard, ...]:
        """The spec's fall guards.

        Returns
        -------
        tuple of Guard
            One per fall entry.
        """
        return self._functions["falls"]

    def relabel(self, x: np.ndarray) -> np.ndarray:
        """The spec's relabelling as the affine map ``x+ = c + R x``.

        Parameters
        ----------
        x : numpy.ndarray
            Post-impact state in the old labels, rad and rad/s.

        Returns
        -------
        numpy.ndarray
            The state in the new labels.
        """
        c, R = self._functions["relabel"]
        return c + R @ np.asarray(x, dtype=float)

    def section_offset(self, slope: float) -> float:
        """The spec's section offset ``d(slope)``.

        Parameters
        ----------
        slope : float
            Slope angle ``gamma``, rad.

        Returns
        -------
        float
            ``d``, rad.
        """
        return float(self._functions["offset"](slope))

    def seed_box(self, slope: float) -> tuple[np.ndarray, np.ndarray]:
        """The spec's seed box.

        Parameters
        ----------
        slope : float
            Slope angle ``gamma``, rad.

        Returns
        -------
        tuple of numpy.ndarray
            ``(low, high)``, each ``(n_x,)``, rad and rad/s.
        """
        lo, hi = self._functions["seeds"](slope)
        return np.array(lo, dtype=float), np.array(hi, dtype=float)

    def is_upright(self, x: np.ndarray) -> bool:
        """Whether every ``upright`` expression of the spec is positive (True when it has none).

        Parameters
        ----------
        x : numpy.ndarray
            State on the section, rad and rad/s.

        Returns
        -------
        bool
            Whether the fixed point counts as a walking gait.
        """
        return (
            bool(all(v > 0 for v in self._functions["upright"](*x))) if self.spec.upright else True
        )

    def swing_leg_angle(self, x: np.ndarray) -> float:
        """The spec's ``swing_leg`` expression: the swing leg from the vertical, clockwise positive.

        Parameters
        ----------
        x : numpy.ndarray
            State, rad and rad/s.

        Returns
        -------
        float
            The angle, rad.
        """
        return float(self._functions["swing"](*x)[0])

    def swing_leg_rate(self, x: np.ndarray) -> float:
        """The time derivative of :meth:`swing_leg_angle` along the state's rates.

        Parameters
        ----------
        x : numpy.ndarray
            State, rad and rad/s.

        Returns
        -------
        float
            The rate, rad/s.
        """
        return float(self._functions["swing"](*x)[1])

    def total_mass(self) -> float:
        """The sum of the spec's masses (at the limit, when it has one).

        Returns
        -------
        float
            Total mass, kg (or the spec's mass unit).
        """
        return self._functions["total_mass"]

    def gravity(self) -> float:
        """The spec's ``gravity`` expression at the parameter values.

        Returns
        -------
        float
            g, m/s^2 (or the spec's scaled unit).
        """
        return self._functions["gravity"]

    def __reduce__(self):
        # a spec class is made at run time: pickle by its text and the parameter values
        return (_rebuild, (self.spec.text, self.spec.source, self.params_dict()))

    def params_dict(self) -> dict[str, float]:
        """The parameter values by name.

        Returns
        -------
        dict of str to float
            Name to value, in each parameter's unit.
        """
        return {p.name: getattr(self.params, p.name) for p in self.spec.params}


#: |guard| and |its rate| below which a step starts on a guard (``start_fall``), guard units
START_TOL = 1e-9


def _phase_guards(model: SpecWalker, pv: dict) -> tuple[Guard, ...]:
    """The phase guards with their impact sequence: a phase ``impact = { lock = L }`` jumps by the
    plastic lock impact (:meth:`WalkerModel.lock_impact`) onto the rows of every lock engaged so
    far, and every later phase (heel strike included) holds those rows as its ``constraint``."""
    s = model.spec
    rows = {lk.name: lk.row for lk in s.locks}
    active: list[tuple[float, ...]] = []
    out = []
    for g in s.phases:
        constraint = tuple(active) if active else None
        jump = None
        if g.lock is not None:
            active.append(rows[g.lock])
            jump = _lock_jump(model, np.array(active))
        falls = tuple(Guard(f.name, _guard_function(s, f, model.p), f.direction) for f in g.falls)
        out.append(
            Guard(
                g.name,
                _guard_function(s, g, model.p),
                g.direction,
                jump=jump,
                constraint=constraint,
                falls=falls,
            )
        )
    return tuple(out)


def _lock_jump(model: SpecWalker, J: np.ndarray):
    def jump(x: np.ndarray) -> np.ndarray:
        return model.lock_impact(x, J)

    return jump


def _start_checks(model: SpecWalker, pv: dict) -> tuple:
    """``(name, at_rest, direction, g, g', g'')`` of each guard with a ``start_fall``, in order:
    the first phase's guard (``at_rest``), its falls, the [[falls]]. ``g'`` and ``g''`` are the
    time derivatives along ``x' = (q', q'')``, functions of ``(x, q'', slope)``."""
    s = model.spec
    qdd = [sp.Symbol("dd" + c.name, real=True) for c in s.q]
    rate = list(s.qd) + qdd
    args = list(s.state_symbols) + qdd + [s.slope]

    def deriv(e):
        return sum(sp.diff(e, v) * r for v, r in zip(s.state_symbols, rate))

    first = s.phases[0]
    todo = [(first, True)] + [(f, False) for f in first.falls] + [(f, False) for f in s.falls]
    out = []
    for g, at_rest in todo:
        if g.start_fall is None:
            continue
        e = g.expr.xreplace(pv)
        e1 = deriv(e)
        # a phase guard with start_fall uses only q (checked), so g'' needs no third derivative
        e2 = deriv(e1) if at_rest else sp.Integer(0)
        out.append(
            (
                g.start_fall,
                at_rest,
                g.direction,
                _numeric(s, e, args),
                _numeric(s, e1, args),
                _numeric(s, e2, args),
            )
        )
    return tuple(out)


def _explicit_impact_velocity(self, x: np.ndarray) -> np.ndarray:
    """Rates just after heel strike, before relabelling: the generated ``limit -> 0`` impact."""
    out = np.empty(self.n_q)
    self.compiled.impact_velocity(x[: self.n_q], x[self.n_q :], self.p, out)
    return out


def _affine(s: WalkerSpec, pv: dict) -> tuple[np.ndarray, np.ndarray]:
    """The relabelling as ``x+ = c + R x`` (its constant may hold parameters: their values here)."""
    x = s.state_symbols
    zero = dict.fromkeys(x, sp.Integer(0))
    c = np.array([float(e.xreplace(zero).xreplace(pv)) for e in s.relabel])
    R = np.array([[float(sp.diff(e, v)) for v in x] for e in s.relabel])
    return c, R


_CLASSES: dict[str, type[SpecWalker]] = {}


def model_class(
    text: str, source: str = "<spec>", *, module: str | None = None, qualname: str | None = None
) -> type[SpecWalker]:
    """The model class of a spec (TOML text), made once per distinct text.

    Parameters
    ----------
    text : str
        The spec, TOML text.
    source : str
        Name used in error messages and docstrings.
    module, qualname : str, optional
        Where ``importlib`` finds the class again (the shipped specs and spec files, so a basin's
        workers can rebuild the model from ``module:qualname``).

    Returns
    -------
    type
        A :class:`SpecWalker` subclass with its own ``Params`` dataclass.

    Raises
    ------
    SpecError
        For a malformed spec.
    """
    key = hashlib.sha256(text.encode()).hexdigest()
    cls = _CLASSES.get(key)
    if cls is not None:
        return cls
    spec = parse_spec(text, source)
    fields_ = [
        (
            p.name,
            float,
            param(
                p.default,
                p.unit,
                p.doc,
                low=p.low,
                high=p.high,
                low_open=p.low_open,
                high_open=p.high_open,
            ),
        )
        for p in spec.params
    ]

    def post_init(obj) -> None:
        validate(obj)
        for p in spec.params:
            if p.integer:
                _check_param(p, getattr(obj, p.name))

    title = "".join(w.capitalize() for w in spec.name.split("_"))
    params_cls = make_dataclass(
        f"{title}Params",
        fields_,
        frozen=True,
        namespace={
            "__post_init__": post_init,
            "__doc__": f"Parameters of the {spec.name} walker (from {source}).",
        },
    )
    ns: dict[str, Any] = {
        "spec": spec,
        "name": spec.name,
        "Params": params_cls,
        "coordinate_names": spec.coordinate_names,
        "input_names": spec.input_names,
        "section_normal": spec.section_normal,
        "start_fall_names": _start_fall_names(spec),
        "__doc__": spec.description or f"Walker {spec.name}.",
        **spec.settings,
    }
    if spec.limit is not None:  # the KKT system is singular at the limit: the closed form jumps
        ns["impact_velocity"] = _explicit_impact_velocity
    cls = type(title or "Walker", (SpecWalker,), ns)
    cls.__module__ = module or __name__
    cls.__qualname__ = qualname or f"spec_{key[:16]}"
    params_cls.__module__ = cls.__module__
    params_cls.__qualname__ = f"{cls.__qualname__}.Params"
    _CLASSES[key] = cls
    return cls


def _start_fall_names(spec: WalkerSpec) -> tuple[str, ...]:
    guards = (spec.phases[0],) + spec.phases[0].falls + spec.falls
    return tuple(dict.fromkeys(g.start_fall for g in guards if g.start_fall is not None))


def load_spec(path: str | Path) -> type[SpecWalker]:
    """The model class of the spec file ``path`` (TOML).

    Parameters
    ----------
    path : str or pathlib.Path
        The spec file.

    Returns
    -------
    type
        A :class:`SpecWalker` subclass (see :func:`model_class`).

    Raises
    ------
    SpecError
        For a bad spec.
    ParameterError
        Naming ``model`` for a file that cannot be read.
    """
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as e:
        raise ParameterError(
            "model", str(path), f"a readable walker spec file ({e.strerror or e})"
        ) from None
    shipped = p.resolve().parent == SPEC_DIR.resolve()
    qual = f"shipped_{p.stem}" if shipped else "file_" + str(p.resolve()).encode().hex()
    return model_class(text, str(path), qualname=qual)


def shipped_spec(name: str) -> Path:
    """Path of the shipped spec ``specs/<name>.toml``.

    Parameters
    ----------
    name : str
        Spec name, e.g. ``"rimless"``.

    Returns
    -------
    pathlib.Path
        The file's path (not checked to exist).
    """
    return SPEC_DIR / f"{name}.toml"


def __getattr__(name: str) -> Any:
    # ``module:qualname`` of spec classes (see load_spec): rebuilt on import in another process
    if name.startswith("shipped_"):
        return load_spec(shipped_spec(name[len("shipped_") :]))
    if name.startswith("file_"):
        try:
            path = bytes.fromhex(name[len("file_") :]).decode()
        except ValueError:
            raise AttributeError(name) from None
        return load_spec(path)
    raise AttributeError(name)


def _rebuild(text: str, source: str, params: dict[str, float]) -> SpecWalker:
    return model_class(text, source)(**params)


__all__ = [
    "SPEC_DIR",
    "SpecError",
    "SpecWalker",
    "WalkerSpec",
    "load_spec",
    "model_class",
    "parse_spec",
    "shipped_spec",
]
