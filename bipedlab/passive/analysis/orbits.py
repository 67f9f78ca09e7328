"""Periodic orbits of the step map: the period-k solver and the one result type.

A period-``k`` gait is a state ``x_0`` on the Poincare section ``c . x = d(slope)`` with
``S^k(x_0) = x_0`` and ``S^d(x_0) != x_0`` for every proper divisor ``d`` of ``k``; a period-1 gait
(``k = 1``) is a fixed point ``x* = S(x*)``.

**Solver.** Newton on the section coordinates ``z`` (``x = from_section(z, slope)``, ``dx/dz = V``
the section basis, ``n_x - 1`` unknowns): ``F(z) = V^T (S^k(x) - x)``, ``F'(z) = V^T (M - I) V`` with
the monodromy ``M = A_{k-1} ... A_0``. Two phases:

1. quasi-Newton on plain steps of the step map (a variational step costs ~10-20 plain ones): for
   ``k = 1`` ``F'`` is a forward difference of ``F`` (step ``QN_STEP``); for ``k > 1`` the exact
   ``V^T (M - I) V`` (differences of ``S^k`` carry an error growing like ``|lambda|^k``). Far from the
   orbit (residual above ``QN_NEAR``) it is taken afresh at every iteration, so the iterates follow
   Newton's path; close to it Broyden rank-one updates replace it while the residual falls by
   ``QN_RATE`` or more per iteration;
2. exact Newton: ``M`` is the product of the exact one-step Jacobians ``A_i = dS/dx`` (variational
   equations). When phase 1 has converged its first evaluation confirms the residual and gives
   ``d S^k / dx`` at the solution; otherwise it goes on from there.

Both phases backtrack, halving the step while the residual grows. Without ``return_jacobian`` the
solution of phase 1 is returned (its residual is that of the plain step map).

**Stability.** The eigenvalues of ``M`` at ``x_0`` (for ``k = 1`` of ``A = dS/dx``); one of them is
exactly 0 because ``S`` lands on the section. The orbit is stable when all are inside the unit circle.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from bipedlab.errors import GaitNotFoundError, ParameterError
from bipedlab.passive.analysis.stepping import linearized_step, step
from bipedlab.passive.dynamics import StepResult
from bipedlab.passive.models.base import WalkerModel

#: backward swing-leg motion below this (rad, 1 degree) does not count as retraction
RETRACTION_THRESHOLD = 0.0174533
#: residual ``|S(x) - x|`` accepted for a period-1 gait
GAIT_TOL = 1e-10
#: residual ``|S^k(x) - x|`` accepted for ``k > 1`` (``S^k`` amplifies the integration error)
ORBIT_TOL = 1e-9
#: a period-k orbit whose ``|S^d(x) - x|`` (d a proper divisor of k) is below this has collapsed
MIN_SEPARATION = 1e-6
#: forward-difference step (section coordinates, rad and rad/s) of the quasi-Newton Jacobian
QN_STEP = 1e-6
#: the quasi-Newton phase stops at this fraction of the tolerance before the exact evaluation, so
#: that the variational step (a separate integration, agreeing to ~1e-12) confirms it at once
QN_MARGIN = 0.1
#: Broyden updates only below this residual (state units); farther out every iteration takes a
#: fresh difference Jacobian, so that Newton follows the path (and reaches the gait) exact Newton does
QN_NEAR = 1e-3
#: a Broyden update is kept while the residual falls at least this much per iteration
QN_RATE = 0.25
#: quantities an orbit has one value of per step (for the bifurcation diagram)
QUANTITIES = ("period", "step_length", "stance")


class CollapsedOrbitError(GaitNotFoundError):
    """The period-``k`` search converged to a gait of a lower period ``d``.

    Parameters
    ----------
    k : int
        The period asked for.
    d : int
        The period found, a proper divisor of ``k`` (kept as :attr:`period`).
    """

    def __init__(self, k: int, d: int):
        self.period = d
        super().__init__(f"the period-{k} search converged to a period-{d} gait")


def orbit_tol(k: int) -> float:
    """Default residual accepted for a period-``k`` orbit: :data:`GAIT_TOL` for ``k = 1``, else
    :data:`ORBIT_TOL`.

    Parameters
    ----------
    k : int
        Steps per period.

    Returns
    -------
    float
        Tolerance on ``|S^k(x) - x|`` (state units).
    """
    return GAIT_TOL if k == 1 else ORBIT_TOL


@dataclass(frozen=True)
class Retraction:
    """Swing-leg retraction before heel strike.

    ``present``: the swing leg moves backward (``dth2 > 0``) at heel strike and by more than
    ``RETRACTION_THRESHOLD`` (1 degree); ``angle``: how far it moved back from its most forward angle
    after mid-stance, rad; ``duration``: time from that most forward point to heel strike, s.
    """

    present: bool
    angle: float
    duration: float


@dataclass(frozen=True)
class PeriodicOrbit:
    """A period-``k`` gait on ``slope``: ``x_0 -> x_1 -> (...) -> x_{k-1} -> x_0``.

    ``k = 1`` is a period-1 gait.

    Attributes
    ----------
    slope : float
        Ground slope, rad.
    states : ndarray (k, n_x)
        The post-impact states, in walking order (rad, rad/s).
    times : ndarray (k,)
        Duration of each step from ``states[i]``, s (model time unit).
    step_lengths : ndarray (k,)
        Length of each step, m (model length unit).
    cost_of_transport : float
        Energy lost over the orbit over (total weight x distance walked); for a passive gait it equals
        the potential energy released, ``sin(slope)``.
    jacobian : ndarray (n_x, n_x)
        ``d S^k / dx`` at ``states[0]`` (for ``k = 1``: ``A = dS/dx``).
    eigenvalues : ndarray (n_x,), complex
        Eigenvalues of ``jacobian`` (the Floquet multipliers), by decreasing modulus.
    residual : float
        ``|S^k(x_0) - x_0|``.
    x_minus : ndarray (n_x,)
        Pre-impact state at the end of the first step.
    retraction : Retraction
        Of the first step.
    upright : bool
        Every state passes ``model.is_upright`` (False e.g. for a hanging torso).
    family : str
        ``"long"`` or ``"short"`` period-1 family when known, else ``""``.
    """

    slope: float
    states: np.ndarray
    times: np.ndarray
    step_lengths: np.ndarray
    cost_of_transport: float
    jacobian: np.ndarray = field(repr=False)
    eigenvalues: np.ndarray
    residual: float
    x_minus: np.ndarray = field(repr=False)
    retraction: Retraction
    upright: bool = True
    family: str = ""

    @property
    def k(self) -> int:
        """Steps per period."""
        return len(self.states)

    @property
    def state(self) -> np.ndarray:
        """``states[0]``, the orbit's first post-impact state."""
        return self.states[0]

    @property
    def period(self) -> float:
        """Duration of one period (``k`` steps), s."""
        return float(np.sum(self.times))

    @property
    def step_length(self) -> float:
        """Mean step length over the orbit, m."""
        return float(np.mean(self.step_lengths))

    @property
    def speed(self) -> float:
        """Distance over time along the slope, m/s."""
        return float(np.sum(self.step_lengths) / np.sum(self.times))

    @property
    def max_abs_eigenvalue(self) -> float:
        """Largest multiplier modulus."""
        return float(np.max(np.abs(self.eigenvalues)))

    @property
    def stable(self) -> bool:
        """Every multiplier inside the unit circle."""
        return self.max_abs_eigenvalue < 1.0

    @property
    def flip_test(self) -> float:
        """``det(I + d S^k / dx)``: changes sign where a real multiplier crosses -1."""
        return float(np.real(np.prod(1.0 + self.eigenvalues)))

    def values(self, quantity: str) -> np.ndarray:
        """The ``k`` values of ``quantity`` along the orbit.

        Parameters
        ----------
        quantity : {"period", "step_length", "stance"}
            Step duration (s), step length (m) or post-impact coordinate 0 (rad).

        Returns
        -------
        ndarray (k,)
        """
        if quantity == "period":
            return self.times
        if quantity == "step_length":
            return self.step_lengths
        if quantity == "stance":
            return self.states[:, 0]
        raise ParameterError("quantity", quantity, f"one of {', '.join(QUANTITIES)}")

    def to_dict(self) -> dict[str, Any]:
        """Plain-JSON summary (complex eigenvalues as ``[re, im]``).

        Returns
        -------
        dict
            Units as in the attributes.
        """
        out = {
            "slope": self.slope,
            "k": self.k,
            "family": self.family,
            "state": self.state.tolist(),
            "period": self.period,
            "step_length": self.step_length,
            "speed": self.speed,
            "cost_of_transport": self.cost_of_transport,
            "eigenvalues": [[float(e.real), float(e.imag)] for e in self.eigenvalues],
            "max_abs_eigenvalue": self.max_abs_eigenvalue,
            "stable": self.stable,
            "retraction": self.retraction.present,
            "retraction_angle": self.retraction.angle,
            "retraction_duration": self.retraction.duration,
            "residual": self.residual,
            "upright": self.upright,
        }
        if self.k > 1:
            out |= {
                "states": self.states.tolist(),
                "times": self.times.tolist(),
                "step_lengths": self.step_lengths.tolist(),
            }
        return out


def check_period(period: int) -> int:
    """``period`` as an int >= 1, else :class:`ParameterError`.

    Parameters
    ----------
    period : int
        Steps per period.

    Returns
    -------
    int
    """
    if int(period) != period or period < 1:
        raise ParameterError("period", period, "an integer >= 1")
    return int(period)


def newton_fixed_point(
    model: WalkerModel,
    guess: np.ndarray,
    slope: float,
    u: float | np.ndarray = 0.0,
    *,
    tol: float | None = None,
    max_iter: int = 30,
    backend: str | None = None,
    return_jacobian: bool = False,
    period: int = 1,
) -> np.ndarray | tuple[np.ndarray, np.ndarray]:
    """Solve ``S^period(x) = x`` on the section from ``guess`` (see the module docstring).

    Parameters
    ----------
    model : WalkerModel
    guess : ndarray (n_x,)
        Starting state (rad, rad/s); it is projected onto the section.
    slope : float
        Ground slope, rad.
    u : float or ndarray (n_u,)
        Input held during every step, N m.
    tol : float, optional
        Residual ``|V^T (S^k(x) - x)|`` to reach (default :func:`orbit_tol`).
    max_iter : int
        Newton iterations (of both phases together).
    backend : str, optional
        Integrator.
    return_jacobian : bool
        Also return ``d S^k / dx`` at the solution.
    period : int
        ``k``.

    Returns
    -------
    x : ndarray (n_x,)
        The solution; with ``return_jacobian`` the tuple ``(x, d S^k / dx)``.

    Raises
    ------
    GaitNotFoundError
        When Newton fails (with the residual history in ``residuals``).
    """
    k = check_period(period)
    tol = orbit_tol(k) if tol is None else tol
    V = model.section_basis()
    z = model.to_section(model.check_state(guess, "guess"), slope)
    residuals: list[float] = []
    eye = np.eye(model.n_x)
    n_z = V.shape[1]
    x0 = model.section_point(slope)  # x = x0 + V z (model.from_section, without its look-ups)

    def plain(zz):
        x = x0 + V @ zz
        y = x
        for _ in range(k):
            y = step(model, y, slope, u, backend=backend).x
        return V.T @ (y - x)

    def exact(zz):
        x = x0 + V @ zz
        y, M = x, eye
        for _ in range(k):
            y, A, _ = linearized_step(model, y, slope, u, backend=backend)
            M = A @ M
        return V.T @ (y - x), M

    def line_search(zz, dz, res, evaluate):
        """Backtracking: the first of ``dz, dz/2, ...`` that reduces the residual (and its value)."""
        lam = 1.0
        while True:
            try:
                out = evaluate(zz + lam * dz)
                Fn = out[0] if isinstance(out, tuple) else out
                if np.linalg.norm(Fn) < res or lam < 1e-3:
                    return lam, out
            except GaitNotFoundError:
                if lam < 1e-3:
                    raise
            lam *= 0.5

    def fd_jacobian(zz, F0):
        if k > 1:  # differences of S^k carry |lambda|^k times the step error: use the exact one
            return V.T @ (exact(zz)[1] - eye) @ V
        J = np.empty((n_z, n_z))
        for i in range(n_z):
            e = np.zeros(n_z)
            e[i] = QN_STEP
            J[:, i] = (plain(zz + e) - F0) / QN_STEP
        return J

    try:
        # 1. quasi-Newton on plain steps: a difference Jacobian, Broyden updates while the residual
        # falls fast, a fresh difference Jacobian when it does not
        it = 0
        F = plain(z)
        J = fd_jacobian(z, F)
        target = tol * QN_MARGIN if return_jacobian else tol
        rate = 1.0
        while it < max_iter:
            res = float(np.linalg.norm(F))
            residuals.append(res)
            if res < target:
                break
            it += 1
            try:
                dz = np.linalg.solve(J, -F)
            except np.linalg.LinAlgError:
                break  # leave it to exact Newton
            if return_jacobian and res * rate < target:
                # converging fast enough that this step lands below the target: the exact
                # evaluation at the new point checks that (and costs no extra plain step)
                z = z + dz
                break
            lam, Fn = line_search(z, dz, res, plain)
            s_z, z = lam * dz, z + lam * dz
            rate = float(np.linalg.norm(Fn)) / res
            if lam < 1.0 or rate > QN_RATE or res > QN_NEAR:
                J = fd_jacobian(z, Fn)
            else:
                J = J + np.outer(Fn - F - J @ s_z, s_z) / float(s_z @ s_z)
            F = Fn
        if not return_jacobian and residuals and residuals[-1] < tol:
            return model.from_section(z, slope)
        # 2. Newton with the exact Jacobian (variational equations): it confirms the residual and
        # gives dS^k/dx at the solution in one evaluation when the quasi-Newton phase converged
        Fz, M = exact(z)
        while True:
            res = float(np.linalg.norm(Fz))
            residuals.append(res)
            if res < tol:
                x = model.from_section(z, slope)
                return (x, M) if return_jacobian else x
            if it >= max_iter:
                break
            it += 1
            try:
                dz = np.linalg.solve(V.T @ (M - eye) @ V, -Fz)
            except np.linalg.LinAlgError:
                raise GaitNotFoundError("singular Newton Jacobian", residuals) from None
            lam, (Fz, M) = line_search(z, dz, res, exact)
            z = z + lam * dz
    except GaitNotFoundError as exc:  # a fall inside a step: its message carries no residuals
        raise GaitNotFoundError(str(exc), residuals) from None
    raise GaitNotFoundError(
        f"Newton did not reach |S^{k}(x) - x| < {tol:g} in {max_iter} iterations", residuals
    )


def measure_retraction(model: WalkerModel, r: StepResult) -> Retraction:
    """Swing-leg retraction from a dense step: backward motion of the swing leg before heel strike.

    The swing leg's angle (``model.swing_leg_angle``) decreases as it swings forward; after mid-stance
    its most forward angle is the minimum, and retraction is how far it comes back from there.

    Parameters
    ----------
    model : WalkerModel
    r : StepResult
        A step taken with ``dense=True``.

    Returns
    -------
    Retraction
        Angle in rad, duration in s.
    """
    tr = r.trajectory
    if tr is None:
        raise ParameterError("r", "a step without its trajectory", "a step taken with dense=True")
    mid = dict(tr.events).get("mid_stance", 0.0)
    after = tr.t >= mid
    swing, t = np.array([model.swing_leg_angle(x) for x in tr.x[after]]), tr.t[after]
    i = int(np.argmin(swing))
    angle = float(model.swing_leg_angle(r.x_minus) - swing[i])
    present = bool(model.swing_leg_rate(r.x_minus) > 0.0 and angle > RETRACTION_THRESHOLD)
    return Retraction(present, angle, float(r.time - t[i]))


def sorted_eigenvalues(M: np.ndarray) -> np.ndarray:
    """Eigenvalues of ``M`` by decreasing modulus.

    Parameters
    ----------
    M : ndarray (n, n)

    Returns
    -------
    ndarray (n,), complex
    """
    eig = np.linalg.eigvals(M)
    return eig[np.argsort(-np.abs(eig), kind="stable")]


def analyze_orbit(
    model: WalkerModel,
    x: np.ndarray,
    slope: float,
    period: int = 1,
    u: float | np.ndarray = 0.0,
    *,
    family: str = "",
    backend: str | None = None,
    check_minimal: bool = True,
    monodromy: np.ndarray | None = None,
) -> PeriodicOrbit:
    """Everything about the orbit through the fixed point ``x`` of ``S^period``.

    Parameters
    ----------
    model : WalkerModel
    x : ndarray (n_x,)
        A fixed point of ``S^period`` (rad, rad/s).
    slope : float
        Ground slope, rad.
    period : int
        ``k``.
    u : float or ndarray (n_u,)
        Input held during every step, N m.
    family : str
        Family label to record.
    backend : str, optional
    check_minimal : bool
        Raise :class:`CollapsedOrbitError` when ``x`` is a fixed point of ``S^d``, ``d | k``, ``d < k``.
    monodromy : ndarray (n_x, n_x), optional
        ``d S^k / dx`` at ``x`` when already known (else computed along the orbit).

    Returns
    -------
    PeriodicOrbit

    Raises
    ------
    GaitNotFoundError
        When the walker falls from ``x`` (or the orbit has collapsed, see ``check_minimal``).
    """
    k = check_period(period)
    x = np.asarray(x, dtype=float)
    first = step(model, x, slope, u, dense=True, backend=backend)
    rs = [first]
    for _ in range(k - 1):
        rs.append(step(model, rs[-1].x, slope, u, backend=backend))
    states = np.array([x] + [r.x for r in rs[:-1]])
    if check_minimal:
        for d in range(1, k):
            if k % d == 0 and np.linalg.norm(states[d] - states[0]) < MIN_SEPARATION:
                raise CollapsedOrbitError(k, d)
    if monodromy is None:
        monodromy = np.eye(model.n_x)
        for s in states:
            monodromy = linearized_step(model, s, slope, u, backend=backend)[1] @ monodromy
    lengths = np.array([r.step_length for r in rs])
    weight = model.total_mass() * model.gravity()
    return PeriodicOrbit(
        slope=float(slope),
        states=states,
        times=np.array([r.time for r in rs]),
        step_lengths=lengths,
        cost_of_transport=float(sum(r.energy_loss for r in rs) / (weight * np.sum(lengths))),
        jacobian=monodromy,
        eigenvalues=sorted_eigenvalues(monodromy),
        residual=float(np.linalg.norm(rs[-1].x - x)),
        x_minus=first.x_minus,
        retraction=measure_retraction(model, first),
        upright=all(bool(model.is_upright(s)) for s in states),
        family=family,
    )


def periodic_orbit(
    model: WalkerModel,
    guess: np.ndarray,
    slope: float,
    period: int = 1,
    u: float | np.ndarray = 0.0,
    *,
    tol: float | None = None,
    max_iter: int = 25,
    family: str = "",
    backend: str | None = None,
) -> PeriodicOrbit:
    """The period-``period`` gait near ``guess``: :func:`newton_fixed_point`, then :func:`analyze_orbit`.

    Parameters
    ----------
    model : WalkerModel
    guess : ndarray (n_x,)
        Starting state, rad and rad/s.
    slope : float
        Ground slope, rad.
    period : int
        ``k`` (1: a period-1 gait).
    u : float or ndarray (n_u,)
        Input held during every step, N m.
    tol : float, optional
        Residual (default :func:`orbit_tol`).
    max_iter : int
    family : str
        Label recorded on the result.
    backend : str, optional

    Returns
    -------
    PeriodicOrbit

    Raises
    ------
    GaitNotFoundError
        When Newton fails; :class:`CollapsedOrbitError` when it lands on a lower period.
    """
    slope = model.check_slope(slope)
    x, M = newton_fixed_point(
        model,
        guess,
        slope,
        u,
        tol=tol,
        max_iter=max_iter,
        backend=backend,
        return_jacobian=True,
        period=period,
    )
    return analyze_orbit(model, x, slope, period, u, family=family, backend=backend, monodromy=M)


__all__ = [
    "PeriodicOrbit",
    "Retraction",
    "CollapsedOrbitError",
    "newton_fixed_point",
    "periodic_orbit",
    "analyze_orbit",
    "measure_retraction",
    "sorted_eigenvalues",
    "orbit_tol",
    "check_period",
    "RETRACTION_THRESHOLD",
    "GAIT_TOL",
    "ORBIT_TOL",
    "MIN_SEPARATION",
    "QN_STEP",
    "QN_MARGIN",
    "QN_NEAR",
    "QN_RATE",
    "QUANTITIES",
]
