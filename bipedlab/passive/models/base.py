"""The walker-model interface: a definition plus a few functions, nothing else.

Everything downstream (the hybrid step map, gait search, Jacobians, continuation, stabilizers, basins,
plots) takes a :class:`WalkerModel` and never asks which one it is. A concrete model supplies

* ``Params``: a frozen parameter dataclass (see :mod:`bipedlab.params`),
* :meth:`definition`: the point masses and positions that :mod:`~bipedlab.passive.models.derivation` derives
  the equations from,
* the hybrid structure: the guards passed in order during a step (the last one is heel strike), what
  counts as a fall, the relabelling at impact, and the Poincare section ``c . x = d(slope)``.

The state is ``x = (q, q')`` with ``q`` the model's angles (rad) and ``q'`` their rates (rad/s).
"""

from __future__ import annotations

import math
from dataclasses import astuple, dataclass, fields, replace
from functools import cached_property, lru_cache
from types import ModuleType
from typing import Any, Callable, ClassVar

import numpy as np
import sympy as sp

from bipedlab.errors import ParameterError, check_range
from bipedlab.passive.models.derivation import (
    Definition,
    compile_definition,
    import_generated,
    keyed_by_code,
    module_name,
)

GuardFn = Callable[[np.ndarray, float], float]


@dataclass(frozen=True)
class Guard:
    """A zero crossing of ``fun(x, slope)`` in ``direction`` (+1 up, -1 down) ends a phase or a walk.

    ``fun`` must also accept sympy symbols (write trigonometry with :func:`cos`/:func:`sin` of this
    module, which dispatch on the argument): :meth:`expression` turns it into the symbolic guard that
    the heyoka backend compiles into an event, and differentiates for the saltation matrix.

    ``jump`` (phase guards only): a jump ``x -> x'`` applied when this guard is crossed (e.g. a knee
    strike before heel strike). None: no jump, except at the last phase guard (heel strike), whose jump
    is :meth:`WalkerModel.impact`.

    A phase guard also describes the phase that ends at it (the phase integrated toward it):

    * ``constraint``: rows ``J`` (each ``n_q`` numbers) of a constant linear velocity constraint
      ``J q' = 0`` holding during that phase (a locked joint). The phase's vector field is then the
      constrained Lagrangian ``[[M, J^T], [J, 0]] [q'', -lambda] = [B u - N - G, 0]`` (``J`` is
      constant, so ``J q`` stays what it was when the phase began), and at the last phase guard the
      rows join the heel-strike impact (:meth:`WalkerModel.impact_velocity`). None: unconstrained.
    * ``falls``: extra fall guards armed during that phase only (e.g. the swing foot touching the
      ground while the knee is still free).
    """

    name: str
    fun: GuardFn
    direction: int
    jump: Callable[[np.ndarray], np.ndarray] | None = None
    constraint: tuple[tuple[float, ...], ...] | None = None
    falls: tuple["Guard", ...] = ()

    def expression(self, n_x: int) -> tuple[sp.Expr, tuple[sp.Symbol, ...], sp.Symbol]:
        """``(g, x, slope)``: the guard as a sympy expression in symbols ``x`` (n_x,) and ``slope``."""
        x = sp.symbols(f"x0:{n_x}", real=True)
        slope = sp.Symbol("slope", real=True)
        return sp.sympify(self.fun(x, slope)), x, slope


def cos(a):
    """``cos`` of a number (``math``) or of a sympy expression (for guards, see :class:`Guard`)."""
    return math.cos(a) if isinstance(a, (float, int)) else sp.cos(a)


def sin(a):
    """``sin`` of a number (``math``) or of a sympy expression (for guards, see :class:`Guard`)."""
    return math.sin(a) if isinstance(a, (float, int)) else sp.sin(a)


class WalkerModel:
    """Base class of the planar walkers. Subclasses set the class attributes and the hooks below."""

    name: ClassVar[str]
    Params: ClassVar[type]
    coordinate_names: ClassVar[tuple[str, ...]]
    input_names: ClassVar[tuple[str, ...]] = ()
    #: valid slope range (rad), open at both ends
    slope_range: ClassVar[tuple[float, float]] = (0.0, 0.5)
    #: units of length and time in results (scaled models say so)
    length_unit: ClassVar[str] = "m"
    time_unit: ClassVar[str] = "s"
    #: no heel strike within this time (in ``time_unit``) is a fall
    time_limit: ClassVar[float] = 5.0
    #: slope (rad) where :meth:`gait_seeds` finds every family; other slopes are reached by continuation
    reference_slope: ClassVar[float] = 0.05
    #: the outcomes :meth:`start_fall` can return
    start_fall_names: ClassVar[tuple[str, ...]] = ()

    def __init__(self, params: Any | None = None, **overrides: float):
        if params is None:
            params = self.Params(**overrides)
        elif overrides:
            params = replace(params, **overrides)
        if not isinstance(params, self.Params):
            raise ParameterError("params", type(params).__name__, f"a {self.Params.__name__}")
        self.params = params
        self.p = np.array(astuple(params), dtype=float)

    # -- to be supplied by a model -------------------------------------------------------------
    @classmethod
    def definition(cls) -> Definition:
        """The symbolic description (point masses, positions) the equations are derived from."""
        raise NotImplementedError

    def phase_guards(self) -> tuple[Guard, ...]:
        """Guards crossed in order during one step; crossing the last one is heel strike (its jump is
        :meth:`impact`); an earlier guard may carry its own ``jump`` (an impact sequence)."""
        raise NotImplementedError

    def fall_guards(self) -> tuple[Guard, ...]:
        """Crossings that mean the walker has fallen (hip on the ground, torso past horizontal...)."""
        raise NotImplementedError

    def relabel(self, x: np.ndarray) -> np.ndarray:
        """Swap stance and swing roles after impact (applied to the post-impact state)."""
        raise NotImplementedError

    #: normal ``c`` of the Poincare section ``c . x = section_offset(slope)``
    section_normal: ClassVar[tuple[float, ...]]

    def section_offset(self, slope: float) -> float:
        raise NotImplementedError

    def total_mass(self) -> float:
        raise NotImplementedError

    def gravity(self) -> float:
        raise NotImplementedError

    # -- derived once, shared by every model ---------------------------------------------------
    @cached_property
    def compiled(self) -> ModuleType:
        """The generated numeric functions (see :mod:`bipedlab.passive.models.derivation`)."""
        cls = type(self)
        name = keyed_by_code(cls, "module", lambda: module_name(cls.definition()))
        module = import_generated(name)
        return compile_definition(self.definition()) if module is None else module

    @property
    def n_q(self) -> int:
        return len(self.coordinate_names)

    @property
    def n_x(self) -> int:
        return 2 * self.n_q

    @property
    def n_u(self) -> int:
        return len(self.input_names)

    @property
    def state_names(self) -> tuple[str, ...]:
        return self.coordinate_names + tuple("d" + c for c in self.coordinate_names)

    def check_slope(self, slope: float) -> float:
        lo, hi = self.slope_range
        return check_range("slope", slope, lo, hi, low_open=True, high_open=True, unit="rad")

    def check_state(self, x: Any, name: str = "state") -> np.ndarray:
        arr = np.asarray(x, dtype=float)
        if arr.shape != (self.n_x,) or not np.all(np.isfinite(arr)):
            raise ParameterError(
                name, x, f"{self.n_x} finite numbers ({', '.join(self.state_names)})"
            )
        return arr

    def check_input(self, u: Any) -> np.ndarray:
        arr = np.atleast_1d(np.asarray(u, dtype=float)).reshape(-1)
        if arr.size == 1 and self.n_u > 1:
            arr = np.repeat(arr, self.n_u)
        if self.n_u == 0:
            if np.any(arr != 0):
                raise ParameterError("u", u, f"0: model {self.name!r} has no inputs")
            return np.zeros(0)
        if arr.shape != (self.n_u,) or not np.all(np.isfinite(arr)):
            raise ParameterError(
                "u", u, f"{self.n_u} finite numbers ({', '.join(self.input_names)})"
            )
        return arr

    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        out = np.empty((self.n_q, self.n_q))
        self.compiled.mass_matrix(q, self.p, out)
        return out

    def bias(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """``N(q, q') + G(q)``."""
        out = np.empty(self.n_q)
        self.compiled.bias(q, qd, self.p, out)
        return out

    def input_matrix(self, q: np.ndarray) -> np.ndarray:
        out = np.empty((self.n_q, self.n_u))
        self.compiled.input_matrix(q, self.p, out)
        return out

    def acceleration(
        self, q: np.ndarray, qd: np.ndarray, u: np.ndarray | float = 0.0
    ) -> np.ndarray:
        """``q'' = M^-1 (B u - N - G)``, rad/s^2."""
        rhs = -self.bias(q, qd)
        if self.n_u:
            rhs += self.input_matrix(q) @ self.check_input(u)
        return np.linalg.solve(self.mass_matrix(q), rhs)

    def rhs(self, x: np.ndarray, u: np.ndarray | float = 0.0) -> np.ndarray:
        """Swing-phase vector field ``x' = f(x, u)``."""
        n = self.n_q
        return np.concatenate([x[n:], self.acceleration(x[:n], x[n:], u)])

    def energy(self, x: np.ndarray) -> tuple[float, float]:
        """Kinetic and potential energy ``(T, V)``, J, with the stance foot at height 0."""
        n = self.n_q
        return self.compiled.energy(x[:n], x[n:], self.p)

    def points(self, x: np.ndarray) -> dict[str, np.ndarray]:
        """Positions (m) of the masses and drawing points, stance foot at the origin, y up."""
        out = np.empty((len(self.compiled.POINT_NAMES), 2))
        self.compiled.points(x[: self.n_q], self.p, out)
        return dict(zip(self.compiled.POINT_NAMES, out))

    def swing_foot(self, x: np.ndarray) -> np.ndarray:
        out = np.empty(2)
        self.compiled.swing_foot(x[: self.n_q], self.p, out)
        return out

    def impact_velocity(self, x: np.ndarray) -> np.ndarray:
        """Rates just after a plastic heel strike, before relabelling (rad/s).

        Solves the floating-base impact ``[[D_e, -E^T], [E, 0]] [q_e'+, F] = [D_e q_e'-, 0]`` with
        the old stance foot at rest before impact (``q_e'- = (0, 0, q'-)``). When the heel-strike
        phase has a ``constraint`` (:class:`Guard`; e.g. a locked knee), its rows join ``E``: the
        lock holds through the impact too.
        """
        n = self.n_q
        De = np.empty((n + 2, n + 2))
        E = np.empty((2, n + 2))
        self.compiled.impact_matrices(x[:n], self.p, De, E)
        J = phase_constraint(self.phase_guards()[-1], n)
        if J is not None:
            E = np.vstack([E, np.hstack([np.zeros((len(J), 2)), J])])
        r = E.shape[0]
        kkt = np.zeros((n + 2 + r, n + 2 + r))
        kkt[: n + 2, : n + 2] = De
        kkt[: n + 2, n + 2 :] = -E.T
        kkt[n + 2 :, : n + 2] = E
        qe_minus = np.concatenate([[0.0, 0.0], x[n:]])
        rhs = np.concatenate([De @ qe_minus, np.zeros(r)])
        return np.linalg.solve(kkt, rhs)[2 : n + 2]

    def constrained_acceleration(
        self, q: np.ndarray, qd: np.ndarray, J: np.ndarray, tau: np.ndarray | None = None
    ) -> np.ndarray:
        """``q''`` (rad/s^2) of the swing phase under the constant constraint ``J q' = 0``.

        Solves ``[[M, J^T], [J, 0]] [q'', -lambda] = [tau - N - G, 0]`` (``tau``: generalized
        input forces, default none); ``lambda`` are the constraint's generalized forces.
        """
        return self.constrained_dynamics(q, qd, J, tau)[0]

    def constrained_dynamics(
        self, q: np.ndarray, qd: np.ndarray, J: np.ndarray, tau: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """``(q'', lambda)``: see :meth:`constrained_acceleration`; ``lambda`` (one per row of
        ``J``, N m for an angle constraint) is the force ``J^T lambda`` the constraint exerts."""
        n, r = self.n_q, len(J)
        kkt = np.zeros((n + r, n + r))
        kkt[:n, :n] = self.mass_matrix(q)
        kkt[:n, n:] = J.T
        kkt[n:, :n] = J
        rhs = np.zeros(n + r)
        rhs[:n] = -self.bias(q, qd) + (0.0 if tau is None else tau)
        sol = np.linalg.solve(kkt, rhs)
        return sol[:n], -sol[n:]

    def lock_impact(self, x: np.ndarray, J: np.ndarray) -> np.ndarray:
        """The plastic impact that starts the constraint ``J q' = 0`` with the stance foot pinned
        (e.g. a knee strike): ``M (q'+ - q'-) = J^T Lambda``, ``J q'+ = 0``. Returns the state
        after it (angles unchanged)."""
        n, r = self.n_q, len(J)
        q, qd = x[:n], x[n:]
        M = self.mass_matrix(q)
        kkt = np.zeros((n + r, n + r))
        kkt[:n, :n] = M
        kkt[:n, n:] = -J.T
        kkt[n:, :n] = J
        rhs = np.concatenate([M @ qd, np.zeros(r)])
        return np.concatenate([q, np.linalg.solve(kkt, rhs)[:n]])

    def start_fall(self, x: np.ndarray, slope: float) -> str | None:
        """A fall decided by the initial state of a step alone (the name of the outcome), checked
        before integrating: e.g. a knee that leaves heel strike driven into hyperextension. None
        (the default): no such fall."""
        return None

    def impact(self, x_minus: np.ndarray) -> np.ndarray:
        """The jump map: plastic impact, then relabelling. Returns the post-impact state."""
        n = self.n_q
        return self.relabel(np.concatenate([x_minus[:n], self.impact_velocity(x_minus)]))

    def step_length(self, x_minus: np.ndarray) -> float:
        """Distance between the feet at heel strike, m."""
        return float(np.hypot(*self.swing_foot(x_minus)))

    def on_section(self, x: np.ndarray, slope: float) -> float:
        """Residual ``c . x - d(slope)`` of the Poincare section (0 on it)."""
        return float(np.dot(self.section_normal, x) - self.section_offset(slope))

    def section_basis(self) -> np.ndarray:
        """Orthonormal basis ``(n_x, n_x - 1)`` of the section's tangent space."""
        return _section_basis(tuple(self.section_normal)).copy()

    def to_section(self, x: np.ndarray, slope: float) -> np.ndarray:
        """Section coordinates ``z`` of a state (its component along the section)."""
        return self.section_basis().T @ (x - self.section_point(slope))

    def from_section(self, z: np.ndarray, slope: float) -> np.ndarray:
        """The state on the section with section coordinates ``z``."""
        return self.section_point(slope) + self.section_basis() @ z

    def section_point(self, slope: float) -> np.ndarray:
        c = np.asarray(self.section_normal, dtype=float)
        return c * self.section_offset(slope) / float(c @ c)

    def seed_box(self, slope: float) -> tuple[np.ndarray, np.ndarray]:
        """Box ``(low, high)`` of states from which
        :func:`~bipedlab.passive.analysis.gaits.scan_gaits` seeds."""
        raise NotImplementedError

    def is_upright(self, x: np.ndarray) -> bool:
        """Whether a fixed point is a walking gait of interest (e.g. torso above the hip)."""
        return True

    def swing_leg_angle(self, x: np.ndarray) -> float:
        """The swing leg's angle from the vertical, rad, clockwise positive (it decreases as the leg
        swings forward, as the torso walker's ``th2``): coordinate 1 unless a model says otherwise."""
        return float(x[1])

    def swing_leg_rate(self, x: np.ndarray) -> float:
        """The rate of :meth:`swing_leg_angle` (positive: the swing leg moves backward)."""
        return float(x[self.n_q + 1])

    def gait_seeds(self, slope: float, n: int = 64) -> np.ndarray:
        """``n`` deterministic seeds (fixed-seed uniform samples of :meth:`seed_box`, on the section)."""
        lo, hi = self.seed_box(slope)
        rng = np.random.default_rng(20100601)
        raw = lo + (hi - lo) * rng.random((n, self.n_x))
        return np.array([self.from_section(self.to_section(x, slope), slope) for x in raw])

    def describe_params(self) -> list[dict[str, Any]]:
        from bipedlab.params import describe

        return describe(self.params)

    def __reduce__(self):
        # pickle by parameters (the compiled module and integrators are reloaded from the disk cache)
        return (type(self), (self.params,))

    def __eq__(self, other: object) -> bool:
        return type(other) is type(self) and other.params == self.params

    def __hash__(self) -> int:
        return hash((type(self), self.params))

    def __repr__(self) -> str:
        vals = ", ".join(f"{f.name}={getattr(self.params, f.name):g}" for f in fields(self.params))
        return f"{type(self).__name__}({vals})"


@lru_cache(maxsize=None)
def _section_basis(normal: tuple[float, ...]) -> np.ndarray:
    # one SVD per section normal: Newton asks for the basis at every evaluation
    _, _, vt = np.linalg.svd(np.asarray(normal, dtype=float)[None, :])
    return vt[1:].T


def phase_constraint(guard: Guard, n_q: int) -> np.ndarray | None:
    """The constraint rows ``J`` (r, n_q) of the phase ending at ``guard``, or None."""
    if guard.constraint is None:
        return None
    J = np.atleast_2d(np.asarray(guard.constraint, dtype=float))
    if J.shape[1] != n_q:
        raise ValueError(f"the constraint of guard {guard.name!r} needs {n_q} columns")
    return J


def phase_vector_fields(model: WalkerModel) -> bool:
    """Whether a phase of ``model`` has its own vector field or its own fall guards (a
    ``constraint`` or ``falls`` on a phase guard)."""
    return any(g.constraint is not None or g.falls for g in model.phase_guards())


def legs_crossing(x, slope):
    """``th1 - th2``: zero when the legs pass each other (mid-stance), for stance/swing angles from
    the vertical in coordinates 0 and 1."""
    return x[0] - x[1]


def feet_on_slope(x, slope):
    """``th1 + th2 - 2 gamma``: zero when both feet are on the slope (heel strike, or scuffing at
    mid-stance), same coordinates."""
    return x[0] + x[1] - 2.0 * slope


def hip_above_slope(x, slope):
    """``cos(th1 - gamma)``: the hip's height above the slope over the leg length."""
    return cos(x[0] - slope)


def standard_phase_guards() -> tuple[Guard, ...]:
    """Mid-stance, then heel strike: ``th1 + th2 = 2 gamma`` also holds when the legs cross
    (scuffing, ignored), so heel strike only counts after mid-stance."""
    return (Guard("mid_stance", legs_crossing, +1), Guard("heel_strike", feet_on_slope, +1))


def cos_guard(index: int) -> GuardFn:
    """Guard ``cos(x[index])``: crosses zero when that angle passes horizontal (|angle| = pi/2)."""

    def fun(x, slope):
        return cos(x[index])

    return fun
