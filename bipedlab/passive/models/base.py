"""The walker model: a walker spec with parameter values, and everything computed from it.

A walker is data: its :class:`~bipedlab.passive.models.spec.WalkerSpec` (the shipped specs are the
built-in walkers, a user's TOML file is theirs) and the values of the parameters the spec declares
(a :class:`~bipedlab.params.ParamVector`, ``walker.params.m_h``). :class:`WalkerModel` is the one
walker class: everything downstream (the hybrid step map, gait search, Jacobians, continuation,
stabilizers, basins, plots) takes one and never asks which walker it is. It gives

* the equations of motion, energies and impact, generated from the spec's
  :class:`~bipedlab.passive.models.derivation.Definition` (sympy, cached on disk),
* the hybrid structure: the guards passed in order during a step (the last one is heel strike; an
  earlier one may lock a joint), what counts as a fall, the relabelling at impact, the Poincare
  section ``c . x = d(slope)``, the falls decided at the start of a step,
* the gait search's seeds and tests, and the settings (slope range, units, default slopes).

The state is ``x = (q, q')`` with ``q`` the spec's angles (rad) and ``q'`` their rates (rad/s).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from functools import cached_property, lru_cache
from types import ModuleType
from typing import Any, Callable

import numpy as np
import sympy as sp

from bipedlab.errors import ParameterError, check_range
from bipedlab.params import ParamVector
from bipedlab.passive.models.derivation import (
    Definition,
    compile_definition,
    import_generated,
    keyed_by_code,
    module_name,
)
from bipedlab.passive.models.spec import GuardSpec, WalkerSpec

GuardFn = Callable[[np.ndarray, float], float]

#: |guard| and |its rate| below which a step starts on a guard (``start_fall``), guard units
START_TOL = 1e-9


@dataclass(frozen=True)
class Guard:
    """A zero crossing of ``fun(x, slope)`` in ``direction`` (+1 up, -1 down) ends a phase or a walk.

    ``fun`` also accepts sympy symbols: :meth:`expression` turns it into the symbolic guard that the
    heyoka backend compiles into an event, and differentiates for the saltation matrix (a spec's
    guards are such functions, with the walker's parameter values in them).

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


class _FromSpec:
    """A walker attribute that is its spec's attribute of the same name, read from the spec once
    (then from the walker's ``__dict__``: the step map reads several of them every step)."""

    def __init__(self, doc: str):
        self.__doc__ = doc

    def __set_name__(self, owner: type, name: str) -> None:
        self.name = name

    def __get__(self, walker: Any, owner: type | None = None) -> Any:
        if walker is None:
            return self
        value = walker.__dict__[self.name] = getattr(walker.spec, self.name)
        return value


class WalkerModel:
    """A planar walker: a spec and its parameter values.

    Parameters
    ----------
    spec : WalkerSpec
        The walker's definition (:func:`~bipedlab.passive.models.spec.parse_spec`; a built-in one
        by name: :func:`~bipedlab.passive.models.registry.load_model`).
    params : ParamVector or mapping of str to float, optional
        Parameter values by name (numeric strings accepted); the others take the spec's defaults.
    **overrides : float
        More values by name, applied over ``params``.

    Raises
    ------
    ParameterError
        For an unknown parameter, a value outside its declared range or a failed ``[[checks]]``
        condition (naming the parameter).

    Notes
    -----
    The state is ``x = (q, q')``: the angles ``q`` (rad, the spec says what each is) and their
    rates (rad/s); positions are in :attr:`length_unit`, times in :attr:`time_unit`. Two walkers are
    equal when their specs' texts and their parameter values are; a walker pickles as its spec's
    text and its values.
    """

    def __init__(
        self,
        spec: WalkerSpec,
        params: ParamVector | Mapping[str, Any] | None = None,
        **overrides: Any,
    ):
        values = params.as_dict() if isinstance(params, ParamVector) else dict(params or {})
        self.spec = spec
        self.params = spec.parameters(values | overrides)
        self.p = self.params.as_array()

    def with_params(self, **values: Any) -> WalkerModel:
        """The same walker with some parameter values changed (checked as the constructor does).

        Parameters
        ----------
        **values : float or str
            New values by name.

        Returns
        -------
        WalkerModel
        """
        return type(self)(self.spec, self.params.as_dict() | values)

    # -- what the spec says -------------------------------------------------------------------
    name = _FromSpec('The spec\'s name (``"torso"``).')
    description = _FromSpec("The spec's one-line description.")
    coordinate_names = _FromSpec(
        'The generalized coordinates (angles, rad), e.g. ``("th1", "th2")``.'
    )
    input_names = _FromSpec(
        "The inputs (torques held over a step, N m); empty for a passive walker."
    )
    section_normal = _FromSpec(
        "Normal ``c`` of the Poincare section ``c . x = section_offset(slope)``."
    )
    slope_range = _FromSpec("Valid slopes, rad, an open interval.")
    reference_slope = _FromSpec(
        "Slope (rad) where :meth:`gait_seeds` finds every family; others are reached by continuation."
    )
    time_limit = _FromSpec("No heel strike within this time (:attr:`time_unit`) is a fall.")
    length_unit = _FromSpec('Unit of lengths in results (``"m"``; ``"l"`` in scaled walkers).')
    time_unit = _FromSpec('Unit of times in results (``"s"``; ``"sqrt(l/g)"`` in scaled walkers).')
    start_fall_names = _FromSpec("The outcomes :meth:`start_fall` can return.")

    @cached_property
    def compile_key(self) -> tuple:
        """What compiled code of this walker depends on: its spec (the hash of its text) and the
        values of the parameters its guards, section and relabelling hold as numbers; the
        equations of motion take every parameter at run time, so walkers that differ only there
        share one compiled integrator. A subclass (one that brings its own impact, say) is part
        of the key."""
        key = (self.spec.key,) + tuple(self.params[n] for n in self.spec.structural_params)
        return key if type(self) is WalkerModel else key + (type(self),)

    def definition(self) -> Definition:
        """The symbolic description the equations are derived from (the spec's).

        Returns
        -------
        Definition
            Coordinates, parameters, masses, bodies and swing foot, stance foot at the origin, y up.
        """
        return self.spec.definition()

    # -- derived once, shared by every walker of the spec ----------------------------------------
    @cached_property
    def compiled(self) -> ModuleType:
        """The generated numeric functions (see :mod:`bipedlab.passive.models.derivation`)."""
        name = keyed_by_code(self, "module", lambda: module_name(self.definition()))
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

        A spec with a mass ``limit`` taken to 0 (the simplest walker) has a singular KKT system
        there: its rates are the generated closed form of the limit. Otherwise this solves the
        floating-base impact ``[[D_e, -E^T], [E, 0]] [q_e'+, F] = [D_e q_e'-, 0]`` with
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
        if self.spec.limit is not None:
            out = np.empty(n)
            self.compiled.impact_velocity(x[:n], x[n:], self.p, out)
            return out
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

    # -- the hybrid structure and the gait search, from the spec's expressions -----------------
    @cached_property
    def _values(self) -> dict[sp.Symbol, sp.Float]:
        return {k: sp.Float(float(v)) for k, v in zip(self.spec.param_symbols, self.p)}

    @cached_property
    def _phase_guards(self) -> tuple[Guard, ...]:
        # a phase ``impact = { lock = L }`` jumps by the plastic lock impact onto the rows of every
        # lock engaged so far, and every later phase (heel strike too) holds those rows
        s = self.spec
        rows = {lk.name: lk.row for lk in s.locks}
        active: list[tuple[float, ...]] = []
        out = []
        for g in s.phases:
            constraint = tuple(active) if active else None
            jump = None
            if g.lock is not None:
                active.append(rows[g.lock])
                jump = _lock_jump(self, np.array(active))
            falls = tuple(self._guard(f) for f in g.falls)
            out.append(
                Guard(
                    g.name,
                    _guard_function(s, g, self._values),
                    g.direction,
                    jump=jump,
                    constraint=constraint,
                    falls=falls,
                )
            )
        return tuple(out)

    def _guard(self, g: GuardSpec) -> Guard:
        return Guard(g.name, _guard_function(self.spec, g, self._values), g.direction)

    def phase_guards(self) -> tuple[Guard, ...]:
        """The spec's ``[[phases]]`` guards, crossed in order during one step.

        Crossing the last one is heel strike (its jump is :meth:`impact`); an earlier one may carry
        its own ``jump`` (a lock impact), and each says the ``constraint`` and ``falls`` of the
        phase that ends at it.

        Returns
        -------
        tuple of Guard
            Guards whose functions accept numbers or sympy symbols.
        """
        return self._phase_guards

    @cached_property
    def _fall_guards(self) -> tuple[Guard, ...]:
        return tuple(self._guard(g) for g in self.spec.falls)

    def fall_guards(self) -> tuple[Guard, ...]:
        """The spec's ``[[falls]]``: crossings that end the walk, armed during the whole step.

        Returns
        -------
        tuple of Guard
        """
        return self._fall_guards

    @cached_property
    def _start_checks(self) -> tuple:
        # (name, at_rest, direction, g, g', g'') of each guard with a start_fall, in order: the
        # first phase's guard (at rest), its falls, the [[falls]]; g' and g'' are the time
        # derivatives along x' = (q', q''), functions of (x, q'', slope)
        s = self.spec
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
            e = g.expr.xreplace(self._values)
            e1 = deriv(e)
            # a phase guard with start_fall uses only q (the parser checks), so g'' needs no
            # third derivative
            e2 = deriv(e1) if at_rest else sp.Integer(0)
            funs = tuple(_numeric(f, args) for f in (e, e1, e2))
            out.append((g.start_fall, at_rest, g.direction, *funs))
        return tuple(out)

    def start_fall(self, x: np.ndarray, slope: float) -> str | None:
        """A fall decided by the initial state of a step alone, checked before integrating.

        The ``start_fall`` of the first guard, in the spec's order, that the step starts on
        (within :data:`START_TOL`): at rest on the first phase's guard and accelerated across it
        (a knee at full extension driven further would never unlock), or on a fall guard moving
        across it.

        Parameters
        ----------
        x : numpy.ndarray
            State at the start of the step ``(n_x,)``, rad and rad/s.
        slope : float
            Slope angle ``gamma``, rad.

        Returns
        -------
        str or None
            The outcome's name (one of :attr:`start_fall_names`); None: no such fall.
        """
        if not self._start_checks:
            return None
        n = self.n_q
        x = np.asarray(x, dtype=float)
        accel = None
        for name, at_rest, direction, g, g1, g2 in self._start_checks:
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

    @cached_property
    def _relabel(self) -> tuple[np.ndarray, np.ndarray]:
        # x+ = c + R x (the constant may hold parameters: their values here)
        s = self.spec
        x = s.state_symbols
        zero = dict.fromkeys(x, sp.Integer(0))
        c = np.array([float(e.xreplace(zero).xreplace(self._values)) for e in s.relabel])
        R = np.array([[float(sp.diff(e, v)) for v in x] for e in s.relabel])
        return c, R

    def relabel(self, x: np.ndarray) -> np.ndarray:
        """Swap stance and swing roles after impact: the spec's affine ``x+ = c + R x``.

        Parameters
        ----------
        x : numpy.ndarray
            State just after impact in the old labels, ``(n_x,)`` (rad, rad/s).

        Returns
        -------
        numpy.ndarray
            The same state in the new labels (the old swing leg is the new stance leg).
        """
        c, R = self._relabel
        return c + R @ np.asarray(x, dtype=float)

    @cached_property
    def _offset(self) -> Callable[[float], float]:
        return _numeric(self.spec.section_offset.xreplace(self._values), [self.spec.slope])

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
        return float(self._offset(slope))

    @cached_property
    def _seeds(self) -> Callable[[float], list]:
        s, pv = self.spec, self._values
        box = [[lo.xreplace(pv) for lo, _ in s.seeds], [hi.xreplace(pv) for _, hi in s.seeds]]
        return _numeric(box, [s.slope])

    def seed_box(self, slope: float) -> tuple[np.ndarray, np.ndarray]:
        """The spec's box of gait seeds, from which :meth:`gait_seeds` samples.

        Parameters
        ----------
        slope : float
            Slope angle ``gamma``, rad.

        Returns
        -------
        tuple of numpy.ndarray
            ``(low, high)``, each ``(n_x,)``, rad and rad/s (0 for a tied state).
        """
        lo, hi = self._seeds(slope)
        return np.array(lo, dtype=float), np.array(hi, dtype=float)

    @cached_property
    def _ties(self) -> tuple:
        s = self.spec
        args = list(s.state_symbols) + [s.slope]
        return tuple((i, _numeric(e.xreplace(self._values), args)) for i, e in s.seed_ties)

    def gait_seeds(self, slope: float, n: int = 64) -> np.ndarray:
        """Deterministic seeds for the gait search: fixed-seed uniform samples of
        :meth:`seed_box` projected onto the section, then the tied states (``[gaits] seeds``
        given as an expression) set from the others.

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
        seeds = np.array([self.from_section(self.to_section(x, slope), slope) for x in raw])
        for i, f in self._ties:
            seeds[:, i] = [f(*row, slope) for row in seeds]
        return seeds

    @cached_property
    def _upright(self) -> Callable | None:
        s = self.spec
        exprs = [e.xreplace(self._values) for e in s.upright]
        return _numeric(exprs, list(s.state_symbols)) if exprs else None

    def is_upright(self, x: np.ndarray) -> bool:
        """Whether a fixed point is a walking gait of interest: every ``upright`` expression of
        the spec positive (e.g. the torso above the hip); True when it has none.

        Parameters
        ----------
        x : numpy.ndarray
            State on the section ``(n_x,)``, rad and rad/s.

        Returns
        -------
        bool
        """
        return self._upright is None or bool(all(v > 0 for v in self._upright(*x)))

    @cached_property
    def _swing(self) -> Callable:
        s = self.spec
        angle = s.swing_leg.xreplace(self._values)
        rate = sum(sp.diff(angle, a) * r for a, r in zip(s.q, s.qd))
        return _numeric([angle, rate], list(s.state_symbols))

    def swing_leg_angle(self, x: np.ndarray) -> float:
        """The spec's ``swing_leg``: the swing leg's angle from the vertical, clockwise positive
        (it decreases as the leg swings forward).

        Parameters
        ----------
        x : numpy.ndarray
            State ``(n_x,)``, rad and rad/s.

        Returns
        -------
        float
            The angle, rad.
        """
        return float(self._swing(*x)[0])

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
        return float(self._swing(*x)[1])

    @cached_property
    def _total_mass(self) -> float:
        s = self.spec
        total = sum((m.mass for m in s.masses), sp.Integer(0))
        total += sum((b.mass for b in s.bodies), sp.Integer(0))
        at_limit = {s.limit: sp.Integer(0)} if s.limit is not None else {}
        return float(total.xreplace(at_limit).xreplace(self._values))

    def total_mass(self) -> float:
        """The sum of the spec's masses (at the mass limit, when it has one).

        Returns
        -------
        float
            Total mass, kg (or the spec's scaled mass unit).
        """
        return self._total_mass

    def gravity(self) -> float:
        """The spec's ``gravity`` at the parameter values.

        Returns
        -------
        float
            g, m/s^2 (1 in scaled walkers).
        """
        return float(self.spec.gravity.xreplace(self._values))

    def describe(self) -> dict[str, Any]:
        """The walker for listings and ``--json``.

        Returns
        -------
        dict
            ``{name, description, source, coordinates, state_names, params, slope_range,
            reference_slope, length_unit, time_unit}``: ``coordinates`` a list of ``{name, doc}``,
            ``params`` as :meth:`~bipedlab.params.ParamVector.describe`, slopes in rad.
        """
        s = self.spec
        return {
            "name": self.name,
            "description": self.description,
            "source": s.source,
            "coordinates": [
                {"name": n, "doc": d} for n, d in zip(self.coordinate_names, s.coordinate_docs)
            ],
            "state_names": list(self.state_names),
            "params": self.params.describe(),
            "slope_range": list(self.slope_range),
            "reference_slope": self.reference_slope,
            "length_unit": self.length_unit,
            "time_unit": self.time_unit,
        }

    def __reduce__(self):
        # plain data: the spec (pickled as its text) and the values
        return (type(self), (self.spec, self.params.as_dict()))

    def __eq__(self, other: object) -> bool:
        return (
            type(other) is type(self)
            and other.spec.key == self.spec.key
            and other.params == self.params
        )

    def __hash__(self) -> int:
        return hash((self.spec.key, self.params))

    def __repr__(self) -> str:
        vals = ", ".join(f"{k}={v:g}" for k, v in self.params.as_dict().items())
        return f"WalkerModel({self.name!r}{', ' if vals else ''}{vals})"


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


def _lock_jump(model: WalkerModel, J: np.ndarray):
    def jump(x: np.ndarray) -> np.ndarray:
        return model.lock_impact(x, J)

    return jump


def _guard_function(spec: WalkerSpec, g: GuardSpec, values: dict) -> GuardFn:
    """``fun(x, slope)`` of a guard with the parameter values substituted: over ``math`` for
    numbers, and the sympy expression itself for sympy arguments (the heyoka backend compiles that
    into an event, see :class:`Guard`)."""
    n = len(spec.q)
    slope_sym = spec.slope
    e = g.expr.xreplace(values)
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


def _numeric(exprs, args) -> Any:
    """``sympy.lambdify`` over ``math`` of ``exprs`` in ``args`` (symbols)."""
    return sp.lambdify(args, exprs, modules="math")


__all__ = ["Guard", "WalkerModel", "START_TOL", "phase_constraint", "phase_vector_fields"]
