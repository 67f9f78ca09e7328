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
        """The guard as a sympy expression, for the heyoka event and the saltation matrix.

        Parameters
        ----------
        n_x : int
            State dimension; the state symbols are ``x0 .. x{n_x-1}`` (rad, rad/s).

        Returns
        -------
        tuple
            ``(g, x, slope)``: the expression ``fun(x, slope)``, the tuple of state symbols and the slope
            symbol (rad).
        """
        x = sp.symbols(f"x0:{n_x}", real=True)
        slope = sp.Symbol("slope", real=True)
        return sp.sympify(self.fun(x, slope)), x, slope


def cos(a):
    """``cos`` of a number (``math``) or of a sympy expression (for guards, see :class:`Guard`).

    Parameters
    ----------
    a : float or sympy.Expr
        Angle, rad.

    Returns
    -------
    float or sympy.Expr
        ``math.cos(a)`` for a number, ``sympy.cos(a)`` otherwise.
    """
    return math.cos(a) if isinstance(a, (float, int)) else sp.cos(a)


def sin(a):
    """``sin`` of a number (``math``) or of a sympy expression (for guards, see :class:`Guard`).

    Parameters
    ----------
    a : float or sympy.Expr
        Angle, rad.

    Returns
    -------
    float or sympy.Expr
        ``math.sin(a)`` for a number, ``sympy.sin(a)`` otherwise.
    """
    return math.sin(a) if isinstance(a, (float, int)) else sp.sin(a)


class WalkerModel:
    """Base class of the planar walkers. Subclasses set the class attributes and the hooks below.

    Parameters
    ----------
    params : Params, optional
        The model's frozen parameter dataclass; default ``Params()`` (its nominal values).
    **overrides : float
        Parameter values by field name (in the field's unit), applied over ``params``.

    Raises
    ------
    ParameterError
        If ``params`` is not an instance of the model's ``Params``, or an override is out of range.

    Notes
    -----
    The state is ``x = (q, q')``: the angles ``q`` (rad, each model states its reference and sign)
    and their rates (rad/s); positions are in ``length_unit``, times in ``time_unit``.
    """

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
        """The symbolic description (point masses, positions) the equations are derived from.

        Returns
        -------
        Definition
            Coordinates, parameters, masses and swing foot, stance foot at the origin, y up.
        """
        raise NotImplementedError

    def phase_guards(self) -> tuple[Guard, ...]:
        """Guards crossed in order during one step.

        Crossing the last one is heel strike (its jump is :meth:`impact`); an earlier guard may carry
        its own ``jump`` (an impact sequence).

        Returns
        -------
        tuple of Guard
            The phase guards, in the order they are crossed.
        """
        raise NotImplementedError

    def fall_guards(self) -> tuple[Guard, ...]:
        """Crossings that mean the walker has fallen (hip on the ground, torso past horizontal...).

        Returns
        -------
        tuple of Guard
            Guards armed during the whole step; crossing any of them ends the walk.
        """
        raise NotImplementedError

    def relabel(self, x: np.ndarray) -> np.ndarray:
        """Swap stance and swing roles after impact (applied to the post-impact state).

        Parameters
        ----------
        x : numpy.ndarray
            State just after impact in the old labels, ``(n_x,)`` (rad, rad/s).

        Returns
        -------
        numpy.ndarray
            The same state in the new labels (the old swing leg is the new stance leg).
        """
        raise NotImplementedError

    #: normal ``c`` of the Poincare section ``c . x = section_offset(slope)``
    section_normal: ClassVar[tuple[float, ...]]

    def section_offset(self, slope: float) -> float:
        """The offset ``d`` of the Poincare section ``c . x = d(slope)``.

        Parameters
        ----------
        slope : float
            Slope angle ``gamma``, rad.

        Returns
        -------
        float
            ``d``, rad (e.g. ``2 gamma`` for ``th1 + th2 = 2 gamma``).
        """
        raise NotImplementedError

    def total_mass(self) -> float:
        """The walker's total mass, kg (or the model's scaled mass unit).

        Returns
        -------
        float
            Sum of all masses.
        """
        raise NotImplementedError

    def gravity(self) -> float:
        """The gravitational acceleration of the model's parameters.

        Returns
        -------
        float
            g, m/s^2 (1 in scaled models).
        """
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
        """Number of generalized coordinates (angles)."""
        return len(self.coordinate_names)

    @property
    def n_x(self) -> int:
        """State dimension ``2 n_q`` (angles and their rates)."""
        return 2 * self.n_q

    @property
    def n_u(self) -> int:
        """Number of inputs (0 for the unactuated models)."""
        return len(self.input_names)

    @property
    def state_names(self) -> tuple[str, ...]:
        """The state's names: the coordinates, then ``d`` + each (their rates)."""
        return self.coordinate_names + tuple("d" + c for c in self.coordinate_names)

    def check_slope(self, slope: float) -> float:
        """Validate a slope.

        Parameters
        ----------
        slope : float
            Slope angle ``gamma``, rad, inside the open interval :attr:`slope_range`.

        Returns
        -------
        float
            ``slope`` as a float.

        Raises
        ------
        ParameterError
            If ``slope`` is not a number inside :attr:`slope_range`.
        """
        lo, hi = self.slope_range
        return check_range("slope", slope, lo, hi, low_open=True, high_open=True, unit="rad")

    def check_state(self, x: Any, name: str = "state") -> np.ndarray:
        """Validate a state.

        Parameters
        ----------
        x : array_like
            ``n_x`` finite numbers, ``(q, q')`` in rad, rad/s.
        name : str
            The keyword named in the error.

        Returns
        -------
        numpy.ndarray
            ``x`` as a float array ``(n_x,)``.

        Raises
        ------
        ParameterError
            If ``x`` does not have ``n_x`` finite entries.
        """
        arr = np.asarray(x, dtype=float)
        if arr.shape != (self.n_x,) or not np.all(np.isfinite(arr)):
            raise ParameterError(
                name, x, f"{self.n_x} finite numbers ({', '.join(self.state_names)})"
            )
        return arr

    def check_input(self, u: Any) -> np.ndarray:
        """Validate an input vector.

        Parameters
        ----------
        u : array_like
            ``n_u`` finite numbers (N m for a joint torque); a scalar is repeated to ``n_u`` entries.
            A model without inputs accepts only zeros.

        Returns
        -------
        numpy.ndarray
            ``u`` as a float array ``(n_u,)`` (empty for a model without inputs).

        Raises
        ------
        ParameterError
            If ``u`` has the wrong size or a non-finite entry, or is nonzero for a model without inputs.
        """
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
        """The swing-phase mass matrix ``M(q)``.

        Parameters
        ----------
        q : numpy.ndarray
            Angles ``(n_q,)``, rad.

        Returns
        -------
        numpy.ndarray
            ``M``, ``(n_q, n_q)``, kg m^2.
        """
        out = np.empty((self.n_q, self.n_q))
        self.compiled.mass_matrix(q, self.p, out)
        return out

    def bias(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """The Coriolis, centrifugal and gravity terms ``N(q, q') + G(q)``.

        Parameters
        ----------
        q : numpy.ndarray
            Angles ``(n_q,)``, rad.
        qd : numpy.ndarray
            Rates ``(n_q,)``, rad/s.

        Returns
        -------
        numpy.ndarray
            ``N + G``, ``(n_q,)``, N m.
        """
        out = np.empty(self.n_q)
        self.compiled.bias(q, qd, self.p, out)
        return out

    def input_matrix(self, q: np.ndarray) -> np.ndarray:
        """The input matrix ``B(q)``: generalized forces of unit inputs.

        Parameters
        ----------
        q : numpy.ndarray
            Angles ``(n_q,)``, rad.

        Returns
        -------
        numpy.ndarray
            ``B``, ``(n_q, n_u)`` (dimensionless for joint torques).
        """
        out = np.empty((self.n_q, self.n_u))
        self.compiled.input_matrix(q, self.p, out)
        return out

    def acceleration(
        self, q: np.ndarray, qd: np.ndarray, u: np.ndarray | float = 0.0
    ) -> np.ndarray:
        """The swing-phase accelerations ``q'' = M^-1 (B u - N - G)``.

        Parameters
        ----------
        q : numpy.ndarray
            Angles ``(n_q,)``, rad.
        qd : numpy.ndarray
            Rates ``(n_q,)``, rad/s.
        u : array_like or float
            Inputs ``(n_u,)`` (N m), see :meth:`check_input`; ignored for models without inputs.

        Returns
        -------
        numpy.ndarray
            ``q''``, ``(n_q,)``, rad/s^2.
        """
        rhs = -self.bias(q, qd)
        if self.n_u:
            rhs += self.input_matrix(q) @ self.check_input(u)
        return np.linalg.solve(self.mass_matrix(q), rhs)

    def rhs(self, x: np.ndarray, u: np.ndarray | float = 0.0) -> np.ndarray:
        """Swing-phase vector field ``x' = f(x, u)``.

        Parameters
        ----------
        x : numpy.ndarray
            State ``(n_x,)``, rad and rad/s.
        u : array_like or float
            Inputs (N m), see :meth:`check_input`.

        Returns
        -------
        numpy.ndarray
            ``(q', q'')``, ``(n_x,)``, rad/s and rad/s^2.
        """
        n = self.n_q
        return np.concatenate([x[n:], self.acceleration(x[:n], x[n:], u)])

    def energy(self, x: np.ndarray) -> tuple[float, float]:
        """Kinetic and potential energy, with the stance foot at height 0 (horizontal ground).

        Parameters
        ----------
        x : numpy.ndarray
            State ``(n_x,)``, rad and rad/s.

        Returns
        -------
        tuple of float
            ``(T, V)``, J.
        """
        n = self.n_q
        return self.compiled.energy(x[:n], x[n:], self.p)

    def points(self, x: np.ndarray) -> dict[str, np.ndarray]:
        """Positions of the masses and drawing points, stance foot at the origin, x forward, y up.

        Parameters
        ----------
        x : numpy.ndarray
            State (only the angles are used), rad.

        Returns
        -------
        dict of str to numpy.ndarray
            Point name to ``(x, y)``, m (horizontal ground frame).
        """
        out = np.empty((len(self.compiled.POINT_NAMES), 2))
        self.compiled.points(x[: self.n_q], self.p, out)
        return dict(zip(self.compiled.POINT_NAMES, out))

    def swing_foot(self, x: np.ndarray) -> np.ndarray:
        """The swing foot's position, stance foot at the origin, x forward, y up (horizontal ground).

        Parameters
        ----------
        x : numpy.ndarray
            State (only the angles are used), rad.

        Returns
        -------
        numpy.ndarray
            ``(x, y)``, m.
        """
        out = np.empty(2)
        self.compiled.swing_foot(x[: self.n_q], self.p, out)
        return out

    def impact_velocity(self, x: np.ndarray) -> np.ndarray:
        """Rates just after a plastic heel strike, before relabelling.

        Solves the floating-base impact ``[[D_e, -E^T], [E, 0]] [q_e'+, F] = [D_e q_e'-, 0]`` with
        the old stance foot at rest before impact (``q_e'- = (0, 0, q'-)``). When the heel-strike
        phase has a ``constraint`` (:class:`Guard`; e.g. a locked knee), its rows join ``E``: the
        lock holds through the impact too.

        Parameters
        ----------
        x : numpy.ndarray
            Pre-impact state ``(n_x,)``, rad and rad/s.

        Returns
        -------
        numpy.ndarray
            Post-impact rates ``q'+`` ``(n_q,)``, rad/s, in the pre-impact labels.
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
        """``q''`` of the swing phase under the constant constraint ``J q' = 0``.

        Solves ``[[M, J^T], [J, 0]] [q'', -lambda] = [tau - N - G, 0]``; ``lambda`` are the
        constraint's generalized forces.

        Parameters
        ----------
        q, qd : numpy.ndarray
            Angles (rad) and rates (rad/s), ``(n_q,)`` each.
        J : numpy.ndarray
            Constraint rows ``(r, n_q)``.
        tau : numpy.ndarray, optional
            Generalized input forces ``(n_q,)``, N m; default none.

        Returns
        -------
        numpy.ndarray
            ``q''``, ``(n_q,)``, rad/s^2.
        """
        return self.constrained_dynamics(q, qd, J, tau)[0]

    def constrained_dynamics(
        self, q: np.ndarray, qd: np.ndarray, J: np.ndarray, tau: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Accelerations and constraint forces under ``J q' = 0`` (see :meth:`constrained_acceleration`).

        Parameters
        ----------
        q, qd : numpy.ndarray
            Angles (rad) and rates (rad/s), ``(n_q,)`` each.
        J : numpy.ndarray
            Constraint rows ``(r, n_q)``.
        tau : numpy.ndarray, optional
            Generalized input forces ``(n_q,)``, N m; default none.

        Returns
        -------
        tuple of numpy.ndarray
            ``(q'', lambda)``: rad/s^2 ``(n_q,)``, and one force per row of ``J`` (N m for an angle
            constraint); the constraint exerts ``J^T lambda``.
        """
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
        """The plastic impact that starts the constraint ``J q' = 0`` with the stance foot pinned.

        E.g. a knee strike: ``M (q'+ - q'-) = J^T Lambda``, ``J q'+ = 0``.

        Parameters
        ----------
        x : numpy.ndarray
            State just before the impact ``(n_x,)``, rad and rad/s.
        J : numpy.ndarray
            Constraint rows ``(r, n_q)``.

        Returns
        -------
        numpy.ndarray
            The state just after it (angles unchanged, rates in rad/s).
        """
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
        """A fall decided by the initial state of a step alone, checked before integrating.

        E.g. a knee that leaves heel strike driven into hyperextension.

        Parameters
        ----------
        x : numpy.ndarray
            State at the start of the step ``(n_x,)``, rad and rad/s.
        slope : float
            Slope angle ``gamma``, rad.

        Returns
        -------
        str or None
            The outcome's name (one of :attr:`start_fall_names`); None (the default): no such fall.
        """
        return None

    def impact(self, x_minus: np.ndarray) -> np.ndarray:
        """The jump map: plastic impact, then relabelling.

        Parameters
        ----------
        x_minus : numpy.ndarray
            Pre-impact state ``(n_x,)``, rad and rad/s.

        Returns
        -------
        numpy.ndarray
            The post-impact state in the new labels.
        """
        n = self.n_q
        return self.relabel(np.concatenate([x_minus[:n], self.impact_velocity(x_minus)]))

    def step_length(self, x_minus: np.ndarray) -> float:
        """Distance between the feet at heel strike.

        Parameters
        ----------
        x_minus : numpy.ndarray
            Pre-impact state (only the angles are used), rad.

        Returns
        -------
        float
            Step length, m (``length_unit``).
        """
        return float(np.hypot(*self.swing_foot(x_minus)))

    def on_section(self, x: np.ndarray, slope: float) -> float:
        """Residual ``c . x - d(slope)`` of the Poincare section (0 on it).

        Parameters
        ----------
        x : numpy.ndarray
            State ``(n_x,)``, rad and rad/s.
        slope : float
            Slope angle ``gamma``, rad.

        Returns
        -------
        float
            The residual, rad.
        """
        return float(np.dot(self.section_normal, x) - self.section_offset(slope))

    def section_basis(self) -> np.ndarray:
        """Orthonormal basis of the section's tangent space (computed once per section normal).

        Returns
        -------
        numpy.ndarray
            ``(n_x, n_x - 1)``, columns orthogonal to ``section_normal``.
        """
        return _section_basis(tuple(self.section_normal)).copy()

    def to_section(self, x: np.ndarray, slope: float) -> np.ndarray:
        """Section coordinates ``z`` of a state (its component along the section).

        Parameters
        ----------
        x : numpy.ndarray
            State ``(n_x,)``, rad and rad/s.
        slope : float
            Slope angle ``gamma``, rad.

        Returns
        -------
        numpy.ndarray
            ``z``, ``(n_x - 1,)``, in :meth:`section_basis` coordinates.
        """
        return self.section_basis().T @ (x - self.section_point(slope))

    def from_section(self, z: np.ndarray, slope: float) -> np.ndarray:
        """The state on the section with section coordinates ``z``.

        Parameters
        ----------
        z : numpy.ndarray
            Section coordinates ``(n_x - 1,)`` (see :meth:`to_section`).
        slope : float
            Slope angle ``gamma``, rad.

        Returns
        -------
        numpy.ndarray
            State ``(n_x,)`` with ``on_section(x, slope) == 0``.
        """
        return self.section_point(slope) + self.section_basis() @ z

    def section_point(self, slope: float) -> np.ndarray:
        """The point of the section closest to the origin, ``c d / |c|^2``.

        Parameters
        ----------
        slope : float
            Slope angle ``gamma``, rad.

        Returns
        -------
        numpy.ndarray
            State ``(n_x,)`` on the section.
        """
        c = np.asarray(self.section_normal, dtype=float)
        return c * self.section_offset(slope) / float(c @ c)

    def seed_box(self, slope: float) -> tuple[np.ndarray, np.ndarray]:
        """Box of states from which :func:`~bipedlab.passive.analysis.gaits.scan_gaits` seeds.

        Parameters
        ----------
        slope : float
            Slope angle ``gamma``, rad.

        Returns
        -------
        tuple of numpy.ndarray
            ``(low, high)``, each ``(n_x,)``, rad and rad/s.
        """
        raise NotImplementedError

    def is_upright(self, x: np.ndarray) -> bool:
        """Whether a fixed point is a walking gait of interest (e.g. torso above the hip).

        Parameters
        ----------
        x : numpy.ndarray
            State on the section ``(n_x,)``, rad and rad/s.

        Returns
        -------
        bool
            True by default.
        """
        return True

    def swing_leg_angle(self, x: np.ndarray) -> float:
        """The swing leg's angle from the vertical, clockwise positive.

        It decreases as the leg swings forward, as the torso walker's ``th2``: coordinate 1 unless a
        model says otherwise.

        Parameters
        ----------
        x : numpy.ndarray
            State ``(n_x,)``, rad and rad/s.

        Returns
        -------
        float
            The angle, rad.
        """
        return float(x[1])

    def swing_leg_rate(self, x: np.ndarray) -> float:
        """The rate of :meth:`swing_leg_angle` (positive: the swing leg moves backward).

        Parameters
        ----------
        x : numpy.ndarray
            State ``(n_x,)``, rad and rad/s.

        Returns
        -------
        float
            The rate, rad/s.
        """
        return float(x[self.n_q + 1])

    def gait_seeds(self, slope: float, n: int = 64) -> np.ndarray:
        """Deterministic seeds for the gait search: fixed-seed uniform samples of :meth:`seed_box`,
        projected onto the section.

        Parameters
        ----------
        slope : float
            Slope angle ``gamma``, rad.
        n : int
            Number of seeds.

        Returns
        -------
        numpy.ndarray
            ``(n, n_x)`` states on the section, rad and rad/s.
        """
        lo, hi = self.seed_box(slope)
        rng = np.random.default_rng(20100601)
        raw = lo + (hi - lo) * rng.random((n, self.n_x))
        return np.array([self.from_section(self.to_section(x, slope), slope) for x in raw])

    def describe_params(self) -> list[dict[str, Any]]:
        """The model's parameters with their values, units, descriptions and ranges.

        Returns
        -------
        list of dict
            One entry per parameter, as :func:`bipedlab.params.describe`.
        """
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
    """The constraint rows of the phase ending at ``guard``.

    Parameters
    ----------
    guard : Guard
        A phase guard.
    n_q : int
        Number of coordinates.

    Returns
    -------
    numpy.ndarray or None
        ``J``, ``(r, n_q)``, or None for an unconstrained phase.

    Raises
    ------
    ValueError
        If the guard's constraint rows do not have ``n_q`` columns.
    """
    if guard.constraint is None:
        return None
    J = np.atleast_2d(np.asarray(guard.constraint, dtype=float))
    if J.shape[1] != n_q:
        raise ValueError(f"the constraint of guard {guard.name!r} needs {n_q} columns")
    return J


def phase_vector_fields(model: WalkerModel) -> bool:
    """Whether a phase of ``model`` has its own vector field or its own fall guards.

    Parameters
    ----------
    model : WalkerModel
        The walker.

    Returns
    -------
    bool
        True when a phase guard has a ``constraint`` or ``falls``.
    """
    return any(g.constraint is not None or g.falls for g in model.phase_guards())


def legs_crossing(x, slope):
    """``th1 - th2``: zero when the legs pass each other (mid-stance).

    Parameters
    ----------
    x : array_like
        State with the stance and swing leg angles from the vertical (clockwise positive, rad) in
        coordinates 0 and 1.
    slope : float
        Slope angle, rad (unused).

    Returns
    -------
    float or sympy.Expr
        ``th1 - th2``, rad.
    """
    return x[0] - x[1]


def feet_on_slope(x, slope):
    """``th1 + th2 - 2 gamma``: zero when both feet are on the slope (heel strike, or scuffing at
    mid-stance).

    Parameters
    ----------
    x : array_like
        State, leg angles as for :func:`legs_crossing`, rad.
    slope : float
        Slope angle ``gamma``, rad.

    Returns
    -------
    float or sympy.Expr
        The residual, rad.
    """
    return x[0] + x[1] - 2.0 * slope


def hip_above_slope(x, slope):
    """``cos(th1 - gamma)``: the hip's height above the slope over the leg length.

    Parameters
    ----------
    x : array_like
        State, stance leg angle from the vertical (clockwise positive, rad) in coordinate 0.
    slope : float
        Slope angle ``gamma``, rad.

    Returns
    -------
    float or sympy.Expr
        Dimensionless height; crossing 0 downward is the hip reaching the slope.
    """
    return cos(x[0] - slope)


def standard_phase_guards() -> tuple[Guard, ...]:
    """Mid-stance, then heel strike.

    ``th1 + th2 = 2 gamma`` also holds when the legs cross (scuffing, ignored), so heel strike only
    counts after mid-stance.

    Returns
    -------
    tuple of Guard
        ``(mid_stance, heel_strike)``, both crossed upward.
    """
    return (Guard("mid_stance", legs_crossing, +1), Guard("heel_strike", feet_on_slope, +1))


def cos_guard(index: int) -> GuardFn:
    """Guard function ``cos(x[index])``: crosses zero when that angle passes horizontal.

    Parameters
    ----------
    index : int
        The state coordinate (an angle from the vertical, rad).

    Returns
    -------
    callable
        ``fun(x, slope)`` for :class:`Guard` (zero at ``|x[index]| = pi/2``).
    """

    def fun(x, slope):
        return cos(x[index])

    return fun
