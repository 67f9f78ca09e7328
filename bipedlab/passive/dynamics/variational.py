"""Jacobians of the step map: variational equations, saltation matrix, impact derivative.

The step map is ``S(x0, u) = Delta(phi(tau(x0, u), x0, u))``: the swing-phase flow ``phi`` up to the
heel-strike time ``tau`` (where the last phase guard ``g`` vanishes), then the jump ``Delta`` (plastic
impact and relabelling). Its derivatives are

* ``Phi = d phi / d x0`` and ``Psi = d phi / d u`` at fixed time, integrated with the state by
  heyoka's variational equations (``var_ode_sys``, first order in ``x0`` and the input parameters);
* the saltation matrix at heel strike, ``P = I - f- g_x^T / (g_x . f-)`` (the derivative of
  ``x(tau(x0))``, with ``d tau / d x0 = -g_x^T Phi / (g_x . f-)``). At an earlier phase guard with a
  jump ``Delta_i`` or a change of field (the kneed walker's knee strike, its lock impact and the
  locked field after it) the backend applies ``D Delta_i + (f+ - D Delta_i f-) g_x^T / (g_x . f-)``
  to the derivatives it integrates, so ``Phi`` and ``Psi`` below hold them; where neither changes
  (mid-stance) that matrix is the identity;
* the jump's derivative ``D Delta`` at the pre-impact state and the guard gradient ``g_x``, compiled
  from heyoka's symbolic derivatives of the jump and the guard (exact). A model with its own Python
  ``impact`` gets ``D Delta`` from a 5-point stencil (step ``IMPACT_STEP``, error ~1e-12).

So ``A = dS/dx = D Delta P Phi`` and ``B = dS/du = D Delta P Psi``. On the scipy backend
:func:`step_jacobian` is the 5-point central difference of the scipy step map (the reference).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from bipedlab.errors import GaitNotFoundError, ParameterError
from bipedlab.passive.dynamics._backends import get_backend
from bipedlab.passive.dynamics._results import StepResult
from bipedlab.passive.models.base import WalkerModel


@dataclass(frozen=True)
class StepJacobian:
    """One step and its derivatives.

    Attributes
    ----------
    A : ndarray (n_x, n_x)
        ``dS/dx``.
    B : ndarray (n_x, n_u)
        ``dS/du``.
    result : StepResult
        The step itself.
    x_plus, x_minus : ndarray (n_x,)
        Post- and pre-impact states.
    time : float
        Step duration, s.
    dtime_dx : ndarray (n_x,) or None, dtime_du : ndarray (n_u,) or None
        Derivatives of the step duration, s per unit of state / input (heyoka backend).
    flow, flow_input, saltation, jump : ndarray or None
        ``Phi`` (n_x, n_x), ``Psi`` (n_x, n_u), ``P`` at heel strike and ``D Delta`` at ``x_minus``
        (heyoka backend; None from finite differences).
    guard_gradient : ndarray (n_x,) or None
        ``g_x`` of the heel-strike guard at ``x_minus``.
    """

    A: np.ndarray
    B: np.ndarray
    result: StepResult
    x_plus: np.ndarray
    x_minus: np.ndarray
    time: float
    dtime_dx: np.ndarray | None = None
    dtime_du: np.ndarray | None = None
    flow: np.ndarray | None = None
    flow_input: np.ndarray | None = None
    saltation: np.ndarray | None = None
    jump: np.ndarray | None = None
    guard_gradient: np.ndarray | None = None


def step_jacobian(
    model: WalkerModel,
    x: np.ndarray,
    slope: float,
    u: float | np.ndarray = 0.0,
    *,
    backend: str | None = None,
    rtol: float | None = None,
    atol: float | None = None,
    t_max: float | None = None,
) -> StepJacobian:
    """The step from ``x`` on ``slope`` with input ``u`` and its derivatives ``A``, ``B``.

    Parameters
    ----------
    model : WalkerModel
        The walker.
    x : array_like
        Post-impact state ``(n_x,)``, rad and rad/s.
    slope : float
        Slope angle, rad.
    u : float or array_like
        Inputs ``(n_u,)`` held during the step, N m.
    backend : {"heyoka", "scipy", None}
        Integrator (see :func:`~bipedlab.passive.dynamics.get_backend`): heyoka integrates the
        variational equations, scipy takes 5-point central differences.
    rtol, atol : float, optional
        Integration tolerances (default: the backend's).
    t_max : float, optional
        No heel strike within this (s) is a fall; default the model's ``time_limit``.

    Returns
    -------
    StepJacobian
        ``A = dS/dx``, ``B = dS/du`` and the step (plus its parts on heyoka).

    Raises
    ------
    GaitNotFoundError
        If the walker falls during the step (the step map, and so its Jacobian, is not defined
        there) or heel strike is tangential to its guard.
    ParameterError
        For an invalid state, slope, input or ``t_max``.
    """
    slope = model.check_slope(slope)
    x = model.check_state(x)
    u = model.check_input(u)
    if t_max is None:
        t_max = model.time_limit
    if not t_max > 0:
        raise ParameterError("t_max", t_max, "t_max > 0 s")
    b = get_backend(backend)
    rtol, atol = b.tolerances(rtol, atol)
    if b.name != "heyoka":
        A, B, r = b.jacobian(model, x, slope, u, t_max, rtol, atol)
        return StepJacobian(A=A, B=B, result=r, x_plus=r.x, x_minus=r.x_minus, time=r.time)
    Phi, Psi, fm, gx, Dd, r = b.jacobian(model, x, slope, u, t_max, rtol, atol)
    nx = model.n_x
    gf = float(gx @ fm)
    if not abs(gf) > 1e-12 * max(1.0, math.sqrt(float(gx @ gx) * float(fm @ fm))):
        raise GaitNotFoundError(
            "heel strike is tangential to the guard: the step map is not differentiable there"
        )
    P = np.eye(nx) - np.outer(fm, gx) / gf
    DP = Dd @ P
    return StepJacobian(
        A=DP @ Phi,
        B=DP @ Psi,
        result=r,
        x_plus=r.x,
        x_minus=r.x_minus,
        time=r.time,
        dtime_dx=-(gx @ Phi) / gf,
        dtime_du=-(gx @ Psi) / gf,
        flow=Phi,
        flow_input=Psi,
        saltation=P,
        jump=Dd,
        guard_gradient=gx,
    )


def floquet_multipliers(A: np.ndarray) -> np.ndarray:
    """Eigenvalues of ``A`` by decreasing modulus.

    The order of :attr:`bipedlab.passive.analysis.orbits.PeriodicOrbit.eigenvalues`; ties keep
    numpy's order.

    Parameters
    ----------
    A : numpy.ndarray
        A square matrix (a step map's Jacobian).

    Returns
    -------
    numpy.ndarray
        Complex eigenvalues, largest modulus first.
    """
    eig = np.linalg.eigvals(A)
    return eig[np.argsort(-np.abs(eig), kind="stable")]


__all__ = ["StepJacobian", "step_jacobian", "floquet_multipliers"]
