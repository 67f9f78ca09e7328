"""Walker specs: a planar passive walker written down in TOML, the one definition of a walker.

A spec declares the walker (links, point masses, inputs, guards, impact, section, parameters, the
analyses' default slopes); this module parses it with the standard library's :mod:`tomllib`, checks
it and builds the sympy :class:`~bipedlab.passive.models.derivation.Definition` (point masses, and
rigid links with inertia as :class:`~bipedlab.passive.models.bodies.RigidBody`). A walker is a spec
with parameter values, :class:`~bipedlab.passive.models.base.WalkerModel`; the built-in walkers are
the shipped specs (``specs/*.toml``), so the step map, gaits, continuation, basins and stabilizer run
on a user's spec exactly as on them. Every error names the file, the line and the key
(:class:`SpecError`).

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
    description = "compass gait of Goswami, Thuilot & Espiau (1998)"   # one line, for listings
    coordinates = [                  # generalized coordinates (rad); rates are dth1, dth2
        { name = "th1", doc = "stance leg from the vertical, clockwise positive" },
        { name = "th2", doc = "swing leg from the vertical, clockwise positive" },
    ]                                # (or just names: coordinates = ["th1", "th2"])
    gravity = "g"                    # expression for g (default "g")
    slope_range = [0.0, 0.3]         # rad, open interval (default [0, 0.5])
    reference_slope = 0.0523599      # rad: where the gait scan finds the families (default 0.05)
    time_limit = 5.0                 # no heel strike within this: a fall (time_unit; default 5)
    length_unit = "m"                # units of results (scaled models: "l", "sqrt(l/g)")
    time_unit = "s"
    # limit = "beta"                 # optional: a mass-ratio symbol taken to 0 (simplest walker)
    # family_slopes = [0.005, 0.3]   # optional: a family's default slope range, rad (default
                                     # 0.005..0.3 inside slope_range, reaching reference_slope)
    cascade_slopes = [0.06, 0.095, 0.0002]  # optional: the default grid of a bifurcation
                                            # diagram, start, stop, step in rad
    # basin_plane = ["th1", "dth1"]  # optional: the two states a basin perturbs by default
                                     # (default: the first coordinate and its rate)

    [parameters]                     # declared once; order = parameter vector order
    m   = { default = 5.0,  unit = "kg",    doc = "point mass of each leg", range = "(0, 1e4]" }
    m_h = { default = 10.0, unit = "kg",    doc = "hip point mass",         range = "[0, 1e4]" }
    a   = { default = 0.5,  unit = "m",     doc = "foot to leg mass",       range = "(0, 10]" }
    b   = { default = 0.5,  unit = "m",     doc = "leg mass to hip",        range = "(0, 10]" }
    g   = { default = 9.81, unit = "m/s^2", doc = "gravity",                range = "(0, 100]" }
    # integer = true makes a parameter an integer (e.g. the rimless wheel's spokes)

    # [[checks]]                     # optional: conditions across parameters (the kneed walker's)
    # condition = "a1 + b1 > 0"      # >, >=, <, <= between expressions of the parameters
    # parameter = "b1"               # named in the error (default: the condition's last one)
    # doc = "a shank length a1 + b1 > 0 m"   # what the error says is expected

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
sees only ``(x, slope)``). Parameter names may not be those of the parameter vector's own methods
(:data:`bipedlab.params.RESERVED`: ``replace``, ``names``...). A ``[[checks]]`` condition must hold
at the defaults, and is checked, with the ranges, whenever parameter values are set.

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

The kneed walker (the shipped ``specs/kneed.toml``; its links, masses and parameters left
out)::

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
constraint or per-phase falls runs on either backend, as every walker
(:func:`~bipedlab.passive.dynamics.get_backend`).
"""

from __future__ import annotations

import hashlib
import importlib.metadata
import math
import pickle
import re
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, fields, replace
from functools import lru_cache
from pathlib import Path
from typing import Any

import sympy as sp

import bipedlab.params
from bipedlab._io import atomic_path
from bipedlab.errors import BipedlabError, ParameterError
from bipedlab.params import RESERVED, Param, ParamVector
from bipedlab.passive.models.bodies import RigidBody
from bipedlab.passive.models.derivation import Definition, PointMass, cache_dir

SPEC_DIR = Path(__file__).with_name("specs")
ORIGIN = "stance_foot"
GROUND = "ground"
#: ``[model]`` defaults: slope range (rad, open), reference slope (rad), time limit of a step
SLOPE_RANGE = (0.0, 0.5)
REFERENCE_SLOPE = 0.05
TIME_LIMIT = 5.0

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
class ParamCheck:
    """A ``[[checks]]`` entry: a condition on the parameters that their ranges cannot say.

    Attributes
    ----------
    condition : str
        As written, e.g. ``"a1 + b1 > 0"``.
    margin : sympy.Expr
        ``lhs - rhs`` (or ``rhs - lhs``), in the parameter symbols: positive (or, with ``strict``
        False, zero) where the condition holds.
    strict : bool
        ``>``/``<`` (True) or ``>=``/``<=``.
    name : str
        The parameter the error names.
    doc : str
        What the error says is expected.
    """

    condition: str
    margin: sp.Expr
    strict: bool
    name: str
    doc: str

    def holds(self, values: Mapping[sp.Symbol, float]) -> bool:
        """Whether the condition holds at the parameter values ``values`` (symbol to value)."""
        m = float(self.margin.xreplace(values))
        return m > 0.0 if self.strict else m >= 0.0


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


@dataclass(eq=False)
class WalkerSpec:
    """A checked spec, in sympy. Built by :func:`parse_spec`; a walker is a spec with parameter
    values (:class:`~bipedlab.passive.models.base.WalkerModel`).

    Expressions are in the coordinates ``q`` (angles from the vertical, clockwise positive, rad),
    their rates ``qd`` (rad/s), ``slope`` (rad) and the parameter symbols; positions in m with the
    stance foot at the origin, y up.

    Attributes
    ----------
    source, text, name, description : str
        File name, TOML text, model name and one-line description.
    key : str
        A hash of the text (24 hex digits): equal texts, equal walkers.
    q, qd, slope : sympy.Symbol
        Coordinates, rates (tuples) and the slope symbol.
    coordinate_docs : tuple of str
        What each coordinate is (``""`` where the spec does not say).
    params, param_symbols : tuple
        The :class:`~bipedlab.params.Param` declarations and their symbols, in parameter-vector
        order.
    checks : tuple of ParamCheck
        Conditions across parameters (``[[checks]]``).
    masses, bodies, points, swing_foot
        Point masses, rigid links, named points and the swing foot's position.
    phases, falls : tuple of GuardSpec
        Phase guards in order (the last is heel strike) and fall guards.
    relabel, section_normal, section_offset, seeds, upright, swing_leg
        The hybrid structure and the gait-search hooks of
        :class:`~bipedlab.passive.models.base.WalkerModel`.
    slope_range, reference_slope, time_limit, length_unit, time_unit
        The ``[model]`` settings (rad, rad, ``time_unit``).
    family_slopes, cascade_slopes : tuple or None
        The analyses' default slopes: a family's range ``(low, high)`` and a bifurcation
        diagram's grid ``(start, stop, step)``, rad (None: the library's defaults).
    basin_plane : (str, str)
        The two states a basin perturbs by default.
    structural_params : tuple of str
        The parameters that enter the guards, the section or the relabelling (what compiled code
        holds as numbers; the equations of motion take every parameter at run time).
    """

    source: str
    text: str
    key: str
    name: str
    description: str
    q: tuple[sp.Symbol, ...]
    qd: tuple[sp.Symbol, ...]
    coordinate_docs: tuple[str, ...]
    slope: sp.Symbol
    params: tuple[Param, ...]
    param_symbols: tuple[sp.Symbol, ...]
    checks: tuple[ParamCheck, ...]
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
    slope_range: tuple[float, float] = SLOPE_RANGE
    reference_slope: float = REFERENCE_SLOPE
    time_limit: float = TIME_LIMIT
    length_unit: str = "m"
    time_unit: str = "s"
    family_slopes: tuple[float, float] | None = None
    cascade_slopes: tuple[float, float, float] | None = None
    basin_plane: tuple[str, str] = ("", "")
    locks: tuple[LockSpec, ...] = ()
    #: ``(state index, expression)``: seeds set from the other states after sampling
    seed_ties: tuple[tuple[int, sp.Expr], ...] = ()
    structural_params: tuple[str, ...] = ()

    @property
    def coordinate_names(self) -> tuple[str, ...]:
        """The coordinate names, e.g. ``("th1", "th2")``."""
        return tuple(s.name for s in self.q)

    @property
    def state_symbols(self) -> tuple[sp.Symbol, ...]:
        """The state symbols ``q + qd`` (angles, then their rates)."""
        return self.q + self.qd

    @property
    def start_fall_names(self) -> tuple[str, ...]:
        """The outcomes a step may have before it is integrated (``start_fall``), in order."""
        guards = (self.phases[0],) + self.phases[0].falls + self.falls
        return tuple(dict.fromkeys(g.start_fall for g in guards if g.start_fall is not None))

    def parameters(self, values: Mapping[str, Any] | None = None) -> ParamVector:
        """Parameter values checked against the declared ranges and the ``[[checks]]``.

        Parameters
        ----------
        values : mapping of str to float or str, optional
            Values by name (numeric strings accepted); the others take their defaults.

        Returns
        -------
        ParamVector

        Raises
        ------
        ParameterError
            For an unknown name, a value outside its range, or a failed check (naming its
            parameter).
        """
        vec = ParamVector(self.params, values, owner=f"the {self.name} model")
        if self.checks:
            at = dict(zip(self.param_symbols, vec.as_array().tolist()))
            for c in self.checks:
                if not c.holds(at):
                    raise ParameterError(c.name, vec[c.name], c.doc)
        return vec

    def __reduce__(self):
        # a spec is its text: parsed again (once per process) where it is unpickled
        return (parse_spec, (self.text, self.source))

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
            "checks",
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
                "family_slopes",
                "cascade_slopes",
                "basin_plane",
            },
        )
        name = self.name(("model", "name"), self.get(("model", "name"), str))
        coords, coord_docs = self.coordinates()
        q = tuple(sp.Symbol(c, real=True) for c in coords)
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
        settings["basin_plane"] = self.basin_plane(model, q + qd)
        checks = self.checks(params, psyms)
        guards = phases + falls + tuple(f for g in phases for f in g.falls)
        used = set().union(*(g.expr.free_symbols for g in guards), offset.free_symbols)
        used |= set().union(*(e.free_symbols for e in relabel))
        return WalkerSpec(
            source=self.source,
            text=self.text,
            key=spec_key(self.text),
            name=name,
            description=self.get(("model", "description"), str, ""),
            q=q,
            qd=qd,
            coordinate_docs=coord_docs,
            slope=slope,
            params=params,
            param_symbols=psyms,
            checks=checks,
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
            locks=locks,
            seed_ties=ties,
            structural_params=tuple(p.name for p, s in zip(params, psyms) if s in used),
            **settings,
        )

    def basin_plane(self, model: dict, x) -> tuple[str, str]:
        """``[model] basin_plane``: two different state names (default: the first coordinate
        and its rate)."""
        names = [s.name for s in x]
        if "basin_plane" not in model:
            return names[0], "d" + names[0]
        pair = self.get(("model", "basin_plane"), list)
        if len(pair) != 2 or pair[0] == pair[1] or any(p not in names for p in pair):
            raise self.error(
                ("model", "basin_plane"),
                f"two different state names ({', '.join(names)}), got {pair!r}",
            )
        return pair[0], pair[1]

    def coordinates(self) -> tuple[tuple[str, ...], tuple[str, ...]]:
        """``[model] coordinates``: names, or ``{ name, doc }`` tables; the names and the docs."""
        path = ("model", "coordinates")
        entries = self.get(path, list)
        if not entries:
            raise self.error(path, "at least one coordinate")
        names, docs = [], []
        for k, entry in enumerate(entries):
            if isinstance(entry, dict):
                self.check_keys(path + (k,), entry, {"name", "doc"})
                names.append(
                    self.name(path + (k, "name"), self.get(path + (k, "name"), str, node=entry))
                )
                docs.append(self.get(path + (k, "doc"), str, "", node=entry))
            else:
                names.append(self.name(path, entry))
                docs.append("")
        if len(set(names)) != len(names):
            raise self.error(path, "names must differ")
        return tuple(names), tuple(docs)

    def checks(self, params, psyms) -> tuple[ParamCheck, ...]:
        """``[[checks]]``: ``condition`` over the parameters, the ``parameter`` its error names
        (default: the last declared one in the condition) and ``doc`` (default: the condition)."""
        out = []
        for k, node in enumerate(self.get(("checks",), list, [])):
            path = ("checks", k)
            if not isinstance(node, dict):
                raise self.error(path, "expected a table {condition, parameter, doc}")
            self.check_keys(path, node, {"condition", "parameter", "doc"})
            text = self.get(path + ("condition",), str, node=node)
            m = re.fullmatch(r"(.+?)(>=|<=|>|<)(.+)", text)
            if not m:
                raise self.error(path + ("condition",), f'"lhs > rhs" (or >=, <, <=), got {text!r}')
            lhs, op, rhs = m.groups()
            a = self.expr(path + ("condition",), lhs, set(psyms))
            b = self.expr(path + ("condition",), rhs, set(psyms))
            margin = a - b if op.startswith(">") else b - a
            used = [p.name for p, s in zip(params, psyms) if s in margin.free_symbols]
            if not used:
                raise self.error(path + ("condition",), "must use a parameter")
            name = self.get(path + ("parameter",), str, used[-1], node=node)
            if name not in used:
                raise self.error(
                    path + ("parameter",), f"one of the condition's parameters ({', '.join(used)})"
                )
            doc = self.get(path + ("doc",), str, text.strip(), node=node)
            check = ParamCheck(text.strip(), margin, len(op) == 1, name, doc)
            if not check.holds({s: p.default for p, s in zip(params, psyms)}):
                raise self.error(path + ("condition",), "the defaults do not satisfy it")
            out.append(check)
        return tuple(out)

    def parameters(self) -> tuple[Param, ...]:
        out = []
        for pname, node in self.table(("parameters",), required=False).items():
            path = ("parameters", pname)
            self.name(path, pname)
            if pname in RESERVED:
                raise self.error(path, f"{pname!r} is reserved (a method of the parameter vector)")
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
            decl = Param(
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
                decl.check(default)
            except ParameterError as e:
                raise self.error(path + ("default",), str(e)) from None
            out.append(decl)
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
        """The ``[model]`` settings, as :class:`WalkerSpec` fields."""
        out: dict[str, Any] = {}
        if "slope_range" in model:
            r = self.get(("model", "slope_range"), list)
            if len(r) != 2 or not all(_is_number(v) for v in r) or not r[0] < r[1]:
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
        lo, hi = out.get("slope_range", SLOPE_RANGE)
        ref = out.get("reference_slope", REFERENCE_SLOPE)
        if not lo < ref < hi:
            raise self.error(("model", "reference_slope"), f"inside slope_range ({lo}, {hi})")
        for key in ("length_unit", "time_unit"):
            if key in model:
                out[key] = self.get(("model", key), str)
        if "family_slopes" in model:
            r = self.get(("model", "family_slopes"), list)
            if (
                len(r) != 2
                or not all(_is_number(v) for v in r)
                or not lo < r[0] <= ref <= r[1] < hi
            ):
                raise self.error(
                    ("model", "family_slopes"),
                    f"[low, high] with {lo} < low <= reference_slope ({ref}) <= high < {hi}, "
                    f"got {r!r}",
                )
            out["family_slopes"] = (float(r[0]), float(r[1]))
        if "cascade_slopes" in model:
            r = self.get(("model", "cascade_slopes"), list)
            if (
                len(r) != 3
                or not all(_is_number(v) for v in r)
                or not (lo < r[0] < r[1] < hi and 0 < r[2] <= r[1] - r[0])
            ):
                raise self.error(
                    ("model", "cascade_slopes"),
                    f"[start, stop, step] with {lo} < start < stop < {hi} and "
                    f"0 < step <= stop - start, got {r!r}",
                )
            out["cascade_slopes"] = (float(r[0]), float(r[1]), float(r[2]))
        return out


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _toml_kind(names: str) -> str:
    return (
        names.replace("dict", "a table")
        .replace("list", "an array")
        .replace("str", "a string")
        .replace("float", "a number")
        .replace("int", "a number")
        .replace("bool", "true or false")
    )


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

    Notes
    -----
    Parsed once per distinct text in a process: the same text gives the same :class:`WalkerSpec`
    (whose ``source`` is the first one's); a text parsed before by this code is read back from
    the disk cache (:func:`~bipedlab.passive.models.derivation.cache_dir`).
    """
    key = spec_key(text)
    spec = _PARSED.get(key)
    if spec is None:
        spec = _PARSED[key] = _parse_cached(text, source)
    return spec


_PARSED: dict[str, WalkerSpec] = {}


def _parse_cached(text: str, source: str) -> WalkerSpec:
    # sympy's parsing is most of a warm start's model set-up (~0.2 s of a warm `passive gait`);
    # the parsed fields unpickle in ~2 ms. Keyed by the text and the code that parses it.
    path = cache_dir() / f"spec_{spec_key(text)}_{_parser_key()}.pkl"
    try:
        with open(path, "rb") as fh:
            spec = WalkerSpec(**pickle.load(fh))
        if spec.text == text:
            return replace(spec, source=source)
    except Exception:  # noqa: BLE001 - missing, truncated, or of another version: parse again
        pass
    spec = _Parser(text, source).parse()
    try:
        with atomic_path(path) as tmp, open(tmp, "wb") as fh:
            pickle.dump({f.name: getattr(spec, f.name) for f in fields(spec)}, fh)
    except (OSError, pickle.PicklingError, TypeError, AttributeError):
        pass  # a read-only cache: parsed again next time
    return spec


@lru_cache(maxsize=None)
def _parser_key() -> str:
    here = Path(__file__)
    h = hashlib.sha256(importlib.metadata.version("sympy").encode())
    for name in ("spec.py", "bodies.py", "derivation.py"):
        h.update(here.with_name(name).read_bytes())
    h.update(Path(bipedlab.params.__file__).read_bytes())
    return h.hexdigest()[:16]


def spec_key(text: str) -> str:
    """The hash of a spec's text that names it (24 hex digits of its SHA-256).

    Parameters
    ----------
    text : str
        TOML text.

    Returns
    -------
    str
    """
    return hashlib.sha256(text.encode()).hexdigest()[:24]


def load_spec(path: str | Path) -> WalkerSpec:
    """The walker spec in the file ``path`` (TOML; the path is not checked first, see
    :func:`~bipedlab.passive.models.registry.walker_spec`).

    Parameters
    ----------
    path : str or pathlib.Path
        The spec file.

    Returns
    -------
    WalkerSpec

    Raises
    ------
    SpecError
        For a bad spec (naming the file, the line and the key).
    ParameterError
        Naming ``model`` for a file that cannot be read.
    """
    try:
        text = Path(path).read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as e:
        reason = getattr(e, "strerror", None) or str(e)
        raise ParameterError(
            "model", str(path), f"a readable walker spec file ({reason})"
        ) from None
    return parse_spec(text, str(path))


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


__all__ = [
    "SPEC_DIR",
    "ParamCheck",
    "SpecError",
    "WalkerSpec",
    "load_spec",
    "parse_spec",
    "shipped_spec",
    "spec_key",
]
