"""Exact Jacobians of the step map: variational equations, saltation matrix, impact derivative.

The step map is ``S(x0, u) = Delta(phi(tau(x0, u), x0, u))``: the swing-phase flow ``phi`` up to the
heel-strike time ``tau`` (where the last phase guard ``g`` vanishes), then the jump ``Delta`` (plastic
impact and relabelling). Its derivatives are

* ``Phi = d phi / d x0`` and ``Psi = d phi / d u`` at fixed time, integrated with the state by the
  variational equations ``Phi' = (df/dx) Phi``, ``Psi' = (df/dx) Psi + df/du`` (``df/dx`` from the
  generated ``mass_matrix_dq``, ``bias_jacobian`` and ``input_matrix_dq``: ``q''_q = M^-1 (B_q u - h_q -
  M_q q'')``, ``q''_q' = -M^-1 h_q'``, ``q''_u = M^-1 B``), in the compiled kernel
  (:mod:`bipedlab.passive.dynamics.kernel`, same DOP853 and event location as the step itself, error control
  on all components);
* the saltation matrix at each guard crossing, ``P = I + (f+ - f-) g_x^T / (g_x . f-)``. Between
  phase guards (mid-stance) the vector field does not change, so ``P = I`` there; at heel strike the
  map ends on the jump, so ``P = I - f- g_x^T / (g_x . f-)`` (the derivative of ``x(tau(x0))``, with
  ``d tau / d x0 = -g_x^T Phi / (g_x . f-)``) and the jump's own derivative follows;
* the jump's derivative ``D Delta`` at the pre-impact state: the KKT impact is linear in ``q'`` (its
  ``q'`` columns are exact differences), its ``q`` columns come from a 5-point central stencil of the
  impact map (step ``IMPACT_STEP``, error ~1e-12). For models with their own Python ``impact`` all
  columns come from the stencil.

So ``A = dS/dx = D Delta P Phi`` and ``B = dS/du = D Delta P Psi``.

:func:`exact_jacobian` has the signature and return of :func:`bipedlab.passive.analysis.gaits.jacobian`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from bipedlab.errors import GaitNotFoundError, ParameterError
from bipedlab.passive.dynamics.hybrid import DEFAULT_ATOL, DEFAULT_RTOL, DEFAULT_T_MAX
from bipedlab.passive.models.base import WalkerModel

#: step (rad) of the 5-point stencil of the impact map in q
IMPACT_STEP = 1e-3
#: step of the 5-point stencil of the heel-strike guard
GUARD_STEP = 1e-4


@dataclass(frozen=True)
class StepJacobian:
    """One step and its exact derivatives.

    Attributes
    ----------
    A : ndarray (n_x, n_x)
        ``dS/dx``.
    B : ndarray (n_x, n_u)
        ``dS/du``.
    x_plus, x_minus : ndarray (n_x,)
        Post- and pre-impact states.
    time : float
        Step duration, s.
    dtime_dx : ndarray (n_x,), dtime_du : ndarray (n_u,)
        Derivatives of the step duration, s per unit of state / input.
    flow : ndarray (n_x, n_x)
        ``Phi``, the flow's derivative at fixed time ``tau``.
    flow_input : ndarray (n_x, n_u)
        ``Psi``.
    saltation : ndarray (n_x, n_x)
        ``P`` at heel strike (identity at the intermediate phase guards).
    jump : ndarray (n_x, n_x)
        ``D Delta`` at ``x_minus``.
    guard_gradient : ndarray (n_x,)
        ``g_x`` of the heel-strike guard at ``x_minus``.
    """

    A: np.ndarray
    B: np.ndarray
    x_plus: np.ndarray
    x_minus: np.ndarray
    time: float
    dtime_dx: np.ndarray
    dtime_du: np.ndarray
    flow: np.ndarray
    flow_input: np.ndarray
    saltation: np.ndarray
    jump: np.ndarray
    guard_gradient: np.ndarray


def step_jacobian(model: WalkerModel, x: np.ndarray, slope: float, u: float | np.ndarray = 0.0, *,
                  rtol: float = DEFAULT_RTOL, atol: float = DEFAULT_ATOL,
                  t_max: float = DEFAULT_T_MAX) -> StepJacobian:
    """The step from ``x`` on ``slope`` with input ``u`` and its exact derivatives.

    Raises :class:`~bipedlab.errors.GaitNotFoundError` if the walker falls during the step (the step
    map, and so its Jacobian, is not defined there).
    """
    from bipedlab.passive.dynamics.kernel import _clean_tol, get_kernel

    slope = model.check_slope(slope)
    x = model.check_state(x)
    u = model.check_input(u)
    if not t_max > 0:
        raise ParameterError("t_max", t_max, "t_max > 0 s")
    rtol, atol = _clean_tol(rtol, atol)
    k = get_kernel(model)
    nx, nu = model.n_x, model.n_u
    y = np.zeros(nx + nx * nx + nx * nu)
    y[:nx] = x
    y[nx: nx + nx * nx] = np.eye(nx).ravel()
    info = np.zeros(2 + len(k.phase_names))
    fm = np.empty(nx)
    Dd = np.zeros((nx, nx))
    x_plus = np.empty(nx)
    uu = u if nu else np.zeros(1)
    code = k.module.variational_step(y, float(slope), uu, model.p, float(t_max), rtol, atol, k.R,
                                     k.c, k.impact_in_kernel, IMPACT_STEP, info, fm, Dd, x_plus)
    if code != 0:
        raise GaitNotFoundError(f"the walker fell ({k.reasons[code]} at t = {info[0]:.3f} s): "
                                "the step map has no Jacobian there")
    x_minus = y[:nx].copy()
    Phi = y[nx: nx + nx * nx].reshape(nx, nx).copy()
    Psi = y[nx + nx * nx:].reshape(nx, nu).copy()
    if not k.impact_in_kernel:
        x_plus = model.impact(x_minus)
        Dd = _stencil_jacobian(model.impact, x_minus, IMPACT_STEP)
    guard = model.phase_guards()[-1].fun
    gx = _stencil_jacobian(lambda z: np.array([guard(z, slope)]), x_minus, GUARD_STEP)[0]
    gf = float(gx @ fm)
    if not abs(gf) > 1e-12 * max(1.0, float(np.linalg.norm(gx) * np.linalg.norm(fm))):
        raise GaitNotFoundError("heel strike is tangential to the guard: the step map is not "
                                "differentiable there")
    P = np.eye(nx) - np.outer(fm, gx) / gf
    DP = Dd @ P
    return StepJacobian(A=DP @ Phi, B=DP @ Psi, x_plus=x_plus, x_minus=x_minus, time=float(info[0]),
                        dtime_dx=-(gx @ Phi) / gf, dtime_du=-(gx @ Psi) / gf, flow=Phi,
                        flow_input=Psi, saltation=P, jump=Dd, guard_gradient=gx)


def exact_jacobian(model: WalkerModel, x: np.ndarray, slope: float, u: float | np.ndarray = 0.0,
                   **kwargs) -> tuple[np.ndarray, np.ndarray]:
    """``(A, B) = (dS/dx, dS/du)`` at ``(x, u)``, exact to integration accuracy (~1e-10).

    Drop-in for :func:`bipedlab.passive.analysis.gaits.jacobian` (``B`` has shape ``(n_x, n_u)``); keyword
    arguments ``rtol``, ``atol``, ``t_max`` go to :func:`step_jacobian`, ``h`` and ``backend`` (the
    finite-difference options of ``gaits.jacobian``) are accepted and ignored.
    """
    kwargs.pop("h", None)
    kwargs.pop("backend", None)
    j = step_jacobian(model, x, slope, u, **kwargs)
    return j.A, j.B


def _stencil_jacobian(fun, x: np.ndarray, h: float) -> np.ndarray:
    """``d fun / dx`` by the 5-point central stencil (error ~h^4 f^(5) / 30 + eps |f| / h)."""
    f0 = np.asarray(fun(x), dtype=float)
    J = np.empty((f0.size, x.size))
    for j in range(x.size):
        cols = []
        for s in (-2.0, -1.0, 1.0, 2.0):
            z = x.copy()
            z[j] += s * h
            cols.append(np.asarray(fun(z), dtype=float))
        J[:, j] = (cols[0] - 8.0 * cols[1] + 8.0 * cols[2] - cols[3]) / (12.0 * h)
    return J


def floquet_multipliers(A: np.ndarray) -> np.ndarray:
    """Eigenvalues of ``A`` by decreasing modulus (as :class:`~bipedlab.passive.analysis.gaits.Gait` sorts)."""
    eig = np.linalg.eigvals(A)
    return eig[np.argsort(-np.abs(eig), kind="stable")]


__all__ = ["StepJacobian", "step_jacobian", "exact_jacobian", "floquet_multipliers",
           "IMPACT_STEP", "GUARD_STEP"]
