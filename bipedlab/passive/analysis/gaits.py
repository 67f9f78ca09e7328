"""Period-1 gaits: fixed points ``x* = S(x*)`` of the step map, and their stability.

The search runs on the Poincare section ``c . x = d(slope)`` (for the torso walker
``th1 + th2 = 2 gamma``, so 5 unknowns): Newton on ``F(z) = P S(x(z)) - z`` with a finite-difference
Jacobian and a backtracking line search, to a residual ``|S(x) - x| < 1e-10``. Stability comes from
the eigenvalues of the full ``n_x x n_x`` Jacobian ``A = dS/dx`` at ``x*``; one of them is exactly 0
because ``S`` lands on the section.

Without a guess, :func:`find_gait` finds the model's gaits by :func:`scan_gaits` (multi-start Newton
from a fixed, model-supplied set of seeds) and picks the family asked for by its period.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np

from bipedlab.errors import ConvergenceError, GaitNotFoundError, ParameterError
from bipedlab.passive.dynamics import StepResult, step_jacobian, step_map
from bipedlab.passive.models.base import WalkerModel

FD_STEP = 1e-6
#: backward swing-leg motion below this (rad, 1 degree) does not count as retraction
RETRACTION_THRESHOLD = 0.0174533


class EigenvalueStability:
    """``max_abs_eigenvalue`` and ``stable`` of anything with an ``eigenvalues`` array (gaits,
    continuation points, period-2 gaits): stable when every eigenvalue is inside the unit circle."""

    eigenvalues: np.ndarray

    @property
    def max_abs_eigenvalue(self) -> float:
        return float(np.max(np.abs(self.eigenvalues)))

    @property
    def stable(self) -> bool:
        return self.max_abs_eigenvalue < 1.0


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
class Gait(EigenvalueStability):
    """A period-1 gait and its stability.

    Attributes
    ----------
    slope : float, rad
    state : ndarray (n_x,)
        Post-impact state on the section.
    period : float, s
    step_length : float, m
    speed : float, m/s
        Step length over period (along the slope).
    cost_of_transport : float
        Energy lost per step over (total weight x step length); for a passive gait it equals the
        potential energy released, ``sin(slope)``.
    jacobian : ndarray (n_x, n_x)
        ``A = dS/dx`` at the fixed point.
    eigenvalues : ndarray (n_x,), complex
        Sorted by decreasing modulus.
    retraction : Retraction
    residual : float
        ``|S(x*) - x*|`` at the solution.
    family : str
        ``"long"`` or ``"short"`` period family when known, else ``""``.
    """

    slope: float
    state: np.ndarray
    period: float
    step_length: float
    speed: float
    cost_of_transport: float
    jacobian: np.ndarray
    eigenvalues: np.ndarray
    retraction: Retraction
    residual: float
    x_minus: np.ndarray
    family: str = ""

    def to_dict(self) -> dict[str, Any]:
        """Plain-JSON summary (complex eigenvalues as ``[re, im]``)."""
        return {
            "slope": self.slope, "family": self.family, "state": self.state.tolist(),
            "period": self.period, "step_length": self.step_length, "speed": self.speed,
            "cost_of_transport": self.cost_of_transport,
            "eigenvalues": [[float(e.real), float(e.imag)] for e in self.eigenvalues],
            "max_abs_eigenvalue": self.max_abs_eigenvalue, "stable": self.stable,
            "retraction": self.retraction.present, "retraction_angle": self.retraction.angle,
            "retraction_duration": self.retraction.duration, "residual": self.residual,
        }


def _step(model, x, slope, u, backend) -> StepResult:
    r = step_map(model, x, slope, u, backend=backend)
    if r.fell:
        raise GaitNotFoundError(f"the walker fell ({r.reason} at t = {r.time:.3f} s) during the search")
    return r


def jacobian(model: WalkerModel, x: np.ndarray, slope: float, u: float | np.ndarray = 0.0, *,
             h: float = FD_STEP, backend: str | None = None) -> tuple[np.ndarray, np.ndarray]:
    """``(A, B) = (dS/dx, dS/du)`` at ``(x, u)`` by central differences with step ``h``.

    ``B`` has shape ``(n_x, n_u)``.
    """
    x = np.asarray(x, dtype=float)
    u = model.check_input(u)
    A = np.empty((model.n_x, model.n_x))
    for j in range(model.n_x):
        e = np.zeros(model.n_x)
        e[j] = h
        A[:, j] = (_step(model, x + e, slope, u, backend).x - _step(model, x - e, slope, u, backend).x) / (2 * h)
    B = np.empty((model.n_x, model.n_u))
    for j in range(model.n_u):
        e = np.zeros(model.n_u)
        e[j] = h
        B[:, j] = (_step(model, x, slope, u + e, backend).x - _step(model, x, slope, u - e, backend).x) / (2 * h)
    return A, B


def newton_fixed_point(model: WalkerModel, guess: np.ndarray, slope: float, u: float | np.ndarray = 0.0,
                       *, tol: float = 1e-10, max_iter: int = 30, backend: str | None = None,
                       return_jacobian: bool = False,
                       period: int = 1) -> np.ndarray | tuple[np.ndarray, np.ndarray]:
    """Solve ``S^period(x) = x`` on the section from ``guess``; raise :class:`GaitNotFoundError` if
    it fails (with the residual history).

    Unknowns are the section coordinates ``z`` (``x = x0 + V z``), ``F(z) = V^T (S(x) - x)`` and
    ``F'(z) = V^T (A - I) V``, with ``A = dS/dx`` from the variational equations (compiled kernel,
    one variational step per evaluation) or, on the scipy reference path, by central differences;
    backtracking halves the step while the residual grows. For ``period > 1`` the map is ``S``
    composed ``period`` times and ``A`` the product of the one-step Jacobians along the orbit (far
    less noisy than differencing the composition). With ``return_jacobian`` also returns ``A`` at the
    solution (its eigenvalues are the gait's multipliers).
    """
    if int(period) != period or period < 1:
        raise ParameterError("period", period, "an integer >= 1")
    V = model.section_basis()
    z = model.to_section(model.check_state(guess, "guess"), slope)
    residuals: list[float] = []
    eye = np.eye(model.n_x)

    def evaluate(zz):
        x = model.from_section(zz, slope)
        y, A = x, eye
        for _ in range(int(period)):
            y, A_step = linearized_step(model, y, slope, u, backend=backend)
            A = A_step @ A
        return V.T @ (y - x), A

    try:
        Fz, A = evaluate(z)
        for _ in range(max_iter):
            res = float(np.linalg.norm(Fz))
            residuals.append(res)
            if res < tol:
                x = model.from_section(z, slope)
                return (x, A) if return_jacobian else x
            try:
                dz = np.linalg.solve(V.T @ (A - eye) @ V, -Fz)
            except np.linalg.LinAlgError:
                raise GaitNotFoundError("singular Newton Jacobian", residuals) from None
            lam = 1.0
            while True:  # backtracking: accept the first step that reduces the residual
                try:
                    Fn, An = evaluate(z + lam * dz)
                    if np.linalg.norm(Fn) < res or lam < 1e-3:
                        break
                except GaitNotFoundError:
                    if lam < 1e-3:
                        raise
                lam *= 0.5
            z, Fz, A = z + lam * dz, Fn, An
    except GaitNotFoundError as exc:
        raise GaitNotFoundError(str(exc).split(" (residual")[0], residuals) from None
    raise GaitNotFoundError(f"Newton did not reach |S(x) - x| < {tol:g} in {max_iter} iterations",
                            residuals)


def linearized_step(model: WalkerModel, x: np.ndarray, slope: float, u: float | np.ndarray = 0.0, *,
                    backend: str | None = None) -> tuple[np.ndarray, np.ndarray]:
    """``(S(x), dS/dx)``: one variational step on the kernel; a step and central differences on scipy."""
    j = step_jacobian(model, x, slope, u, backend=backend)
    return j.x_plus, j.A


def state_jacobian(model: WalkerModel, x: np.ndarray, slope: float, u: float | np.ndarray = 0.0, *,
                   backend: str | None = None) -> np.ndarray:
    """``A = dS/dx``: exact (variational equations) on the kernel, central differences on scipy."""
    return linearized_step(model, x, slope, u, backend=backend)[1]


def analyze_gait(model: WalkerModel, x: np.ndarray, slope: float, u: float | np.ndarray = 0.0, *,
                 family: str = "", backend: str | None = None) -> Gait:
    """Everything about the fixed point ``x``: period, step length, speed, COT, A, eigenvalues."""
    r = step_map(model, x, slope, u, dense=True, backend=backend)
    if r.fell:
        raise GaitNotFoundError(f"the walker fell ({r.reason}) from the given fixed point")
    A = state_jacobian(model, x, slope, u, backend=backend)
    eig = np.linalg.eigvals(A)
    eig = eig[np.argsort(-np.abs(eig), kind="stable")]
    weight = model.total_mass() * model.gravity()
    return Gait(slope=float(slope), state=np.asarray(x, dtype=float), period=r.time,
                step_length=r.step_length, speed=r.step_length / r.time,
                cost_of_transport=r.energy_loss / (weight * r.step_length), jacobian=A,
                eigenvalues=eig, retraction=measure_retraction(model, r),
                residual=float(np.linalg.norm(r.x - x)), x_minus=r.x_minus, family=family)


def measure_retraction(model: WalkerModel, r: StepResult) -> Retraction:
    """Swing-leg retraction from a dense step: backward motion of the swing leg before heel strike.

    The swing leg's angle (``model.swing_leg_angle``) decreases as it swings forward; after mid-stance
    its most forward angle is the minimum, and retraction is how far it comes back from there.
    """
    tr = r.trajectory
    assert tr is not None
    mid = dict(tr.events).get("mid_stance", 0.0)
    after = tr.t >= mid
    swing, t = np.array([model.swing_leg_angle(x) for x in tr.x[after]]), tr.t[after]
    i = int(np.argmin(swing))
    angle = float(model.swing_leg_angle(r.x_minus) - swing[i])
    present = bool(model.swing_leg_rate(r.x_minus) > 0.0 and angle > RETRACTION_THRESHOLD)
    return Retraction(present, angle, float(r.time - t[i]))


def find_gait(model: WalkerModel, slope: float, guess: np.ndarray | None = None, gait: str = "long", *,
              u: float | np.ndarray = 0.0, tol: float = 1e-10, backend: str | None = None) -> Gait:
    """The period-1 gait of ``model`` on ``slope`` (rad).

    Parameters
    ----------
    guess : array (n_x,), optional
        Start Newton here; without it the gaits are found by :func:`scan_gaits`.
    gait : {"long", "short"}
        Which family, by period, when there are two.
    """
    slope = model.check_slope(slope)
    if gait not in ("long", "short"):
        raise ParameterError("gait", gait, "'long' or 'short'")
    if guess is not None:
        x = newton_fixed_point(model, guess, slope, u, tol=tol, backend=backend)
        return analyze_gait(model, x, slope, u, family=gait, backend=backend)
    x = continue_from_reference(model, slope, gait, backend=backend)
    if np.any(model.check_input(u)):
        x = newton_fixed_point(model, x, slope, u, tol=tol, backend=backend)
    return analyze_gait(model, x, slope, u, family=gait, backend=backend)


def continue_from_reference(model: WalkerModel, slope: float, family: str = "long", *,
                            max_step: float = 0.0025, backend: str | None = None) -> np.ndarray:
    """The fixed point of ``family`` on ``slope``, without a guess.

    The gaits are found by :func:`scan_gaits` at the model's ``reference_slope``, then followed to
    ``slope`` by natural-parameter continuation (secant predictor, Newton corrector, steps of at most
    ``max_step`` rad, halved on failure). Pseudo-arclength continuation through folds is
    :mod:`bipedlab.passive.analysis.continuation`.
    """
    s0 = model.reference_slope
    gaits = scan_gaits(model, s0, backend=backend)
    if len(gaits) < (2 if family == "short" else 1):
        raise GaitNotFoundError(f"the gait scan found {len(gaits)} gait(s) of the {model.name} walker "
                                f"on the reference slope {s0:g} rad")
    x = (gaits[-1] if family == "long" else gaits[0]).state
    s, x_prev, s_prev = s0, None, None
    step = max_step
    while abs(slope - s) > 1e-15:
        s_next = s + float(np.clip(slope - s, -step, step))
        guess = x if x_prev is None else x + (x - x_prev) * (s_next - s) / (s - s_prev)
        try:
            x_next = newton_fixed_point(model, guess, s_next, tol=1e-10, max_iter=12, backend=backend)
        except ConvergenceError as exc:
            step /= 2
            if step < 1e-4:
                raise GaitNotFoundError(f"the {family} gait family could not be followed from slope "
                                        f"{s0:g} to {slope:g} rad (lost at {s:.4f} rad)",
                                        exc.residuals) from None
            continue
        if np.linalg.norm(x_next - guess) > 0.02 + 2.0 * np.linalg.norm(guess - x):
            step /= 2  # Newton jumped to another family: take a smaller step
            if step < 1e-4:
                raise GaitNotFoundError(f"the {family} gait family could not be followed from slope "
                                        f"{s0:g} to {slope:g} rad (lost at {s:.4f} rad)")
            continue
        x_prev, s_prev, x, s = x, s, x_next, s_next
        step = min(max_step, step * 1.5)
    return x


def scan_gaits(model: WalkerModel, slope: float, *, backend: str | None = None,
               max_gaits: int = 2) -> list[Gait]:
    """Distinct upright period-1 gaits from Newton started at the model's seeds, by increasing period.

    The scan stops after ``max_gaits`` distinct gaits (the returned ``Gait`` objects carry state,
    period and step length only; :func:`find_gait` analyses the one asked for).
    """
    return list(_scan_cached(model, float(model.check_slope(slope)), backend, max_gaits))


@lru_cache(maxsize=64)
def _scan_cached(model: WalkerModel, slope: float, backend: str | None,
                 max_gaits: int = 2) -> tuple[Gait, ...]:
    found: list[Gait] = []
    for seed in model.gait_seeds(slope):
        if len(found) >= max_gaits:  # the long and the short family: enough for find_gait
            break
        try:
            x = newton_fixed_point(model, seed, slope, tol=1e-10, max_iter=25, backend=backend)
        except ConvergenceError:
            continue
        if not model.is_upright(x) or any(np.linalg.norm(x - g.state) < 1e-6 for g in found):
            continue
        r = step_map(model, x, slope, backend=backend)
        found.append(Gait(slope, x, r.time, r.step_length, r.step_length / r.time, 0.0,
                          np.zeros((0, 0)), np.zeros(0), Retraction(False, 0.0, 0.0), 0.0, r.x_minus))
    found.sort(key=lambda g: g.period)
    return tuple(found)
