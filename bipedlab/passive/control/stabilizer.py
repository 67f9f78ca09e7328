"""The stabilizer of paper 000, section 4: linear state feedback on the step-to-step map.

The torque ``u`` between torso and stance leg is held constant during a step and recomputed at each
heel strike from the post-impact state: ``u_k = u* - L (x_k - x*)``. Linearizing the actuated step map
``x_{k+1} = S(x_k, u_k)`` at the gait gives ``dx_{k+1} = A dx_k + B du_k`` with ``A = dS/dx`` and
``B = dS/du``; the designs below choose ``L`` so that ``A - B L`` (the python-control convention) has
the requested eigenvalues (:func:`design_pole_placement`, :func:`design_deadbeat`) or minimizes a
quadratic cost (:func:`design_lqr`).

**The uncontrollable mode.** Every post-impact state lies on the Poincare section ``c . x = d``
(for the torso walker ``th1 + th2 = 2 gamma``), so ``c^T A = 0`` and ``c^T B = 0``: the columns of
``A`` and ``B`` lie in the section's tangent space. In the basis (section tangent ``V``, normal ``n``)
``A - B L`` is block triangular with a zero bottom row, so one eigenvalue is exactly 0, whatever
``L``: that mode is uncontrollable (and already deadbeat). Its gain component ``L n`` does not move
any eigenvalue. The designs therefore work on the ``n_x - 1`` section coordinates
``(V^T A V, V^T B)`` and lift the gain back to the full state; the normal component is chosen to
minimize the next-step error caused by a start off the section (least squares for pole placement,
the cost-to-go for LQR). The Jacobians from the variational equations are exact only up to the
integration tolerance, so they carry ~1e-10 noise in the normal direction, which through the
ill-conditioned zero mode would move the closed-loop eigenvalues by ~1e-5; :func:`linearize` removes
it by projecting ``A`` and ``B`` onto the section.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from bipedlab.errors import ConvergenceError, ParameterError
from bipedlab.passive import paper000
from bipedlab.passive.analysis.gaits import find_gait
from bipedlab.passive.analysis.orbits import PeriodicOrbit, newton_fixed_point
from bipedlab.passive.analysis.stepping import FD_STEP, linearized_step, step
from bipedlab.passive.models.base import WalkerModel

#: controller names accepted by :func:`stabilize` (and the CLI), and the method each one records
CONTROLLERS = {
    "none": "none",
    "pole": "pole_placement",
    "lqr": "lqr",
    "deadbeat": "deadbeat",
    "gain": "gain",
}
#: residual the gait is polished to before linearizing (the closed loop converges to within ~2x this)
POLISH_TOL = 1e-13


@dataclass(frozen=True, eq=False)
class Stabilizer:
    """A linear step-to-step stabilizer ``u(x) = u* - L (x - x*)`` at a gait.

    Attributes
    ----------
    x_star : ndarray (n_x,)
        The gait's post-impact state (fixed point of the step map with ``u = u*``).
    u_star : ndarray (n_u,)
        Input held during a step on the gait (0 for a passive gait), N m.
    A, B : ndarray (n_x, n_x), (n_x, n_u)
        ``dS/dx`` and ``dS/du`` at ``(x*, u*)``, projected onto the section.
    L : ndarray (n_u, n_x)
        Feedback gain (python-control convention: closed loop ``A - B L``).
    method : str
        ``"pole_placement"``, ``"lqr"``, ``"deadbeat"``, ``"gain"`` (given) or ``"none"`` (``L = 0``).
    closed_loop_eigenvalues : ndarray (n_x,), complex
        Eigenvalues of ``A - B L``, by decreasing modulus.
    slope : float
        Slope of the gait, rad.
    """

    x_star: np.ndarray
    u_star: np.ndarray
    A: np.ndarray
    B: np.ndarray
    L: np.ndarray
    method: str
    closed_loop_eigenvalues: np.ndarray
    slope: float

    def u(self, x: np.ndarray) -> np.ndarray:
        """The input for a step starting from ``x``: ``u* - L (x - x*)``.

        Parameters
        ----------
        x : array_like (n_x,)
            Post-impact state, rad and rad/s.

        Returns
        -------
        ndarray (n_u,)
            Torque between the torso and the stance leg, N m (held over the step).
        """
        return self.u_star - self.L @ (np.asarray(x, dtype=float) - self.x_star)

    @property
    def spectral_radius(self) -> float:
        """Largest closed-loop eigenvalue modulus (< 1: the linearized closed loop is stable)."""
        return float(np.max(np.abs(self.closed_loop_eigenvalues)))

    def to_dict(self) -> dict[str, Any]:
        """Plain-JSON summary (``B`` and ``L`` flattened for a single input).

        Returns
        -------
        dict
            ``method``, ``slope`` (rad), ``gait_state``, ``u_star`` (N m), ``A``, ``B``, ``L``
            (N m/rad, N m s/rad), ``closed_loop_eigenvalues`` (``[re, im]`` pairs) and
            ``spectral_radius``.
        """
        return {
            "method": self.method,
            "slope": self.slope,
            "gait_state": self.x_star.tolist(),
            "u_star": self.u_star.tolist(),
            "A": self.A.tolist(),
            "B": _flat(self.B),
            "L": _flat(self.L),
            "closed_loop_eigenvalues": _pairs(self.closed_loop_eigenvalues),
            "spectral_radius": self.spectral_radius,
        }


def linearize(
    model: WalkerModel,
    x: np.ndarray,
    slope: float,
    u: float | np.ndarray = 0.0,
    *,
    backend: str | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """The actuated step map's Jacobians ``(A, B) = (dS/dx, dS/du)`` at ``(x, u)``, on the section.

    From the variational equations (:func:`bipedlab.passive.analysis.stepping.linearized_step`),
    projected onto the section's tangent space (where the step map lands by construction; see the
    module docstring).

    Parameters
    ----------
    model : WalkerModel
    x : ndarray (n_x,)
        State, rad and rad/s.
    slope : float
        Ground slope, rad.
    u : float or ndarray (n_u,)
        Input, N m.
    backend : str, optional

    Returns
    -------
    A : ndarray (n_x, n_x)
        ``dS/dx`` (1).
    B : ndarray (n_x, n_u)
        ``dS/du``, state units per N m.
    """
    _, A, B = linearized_step(model, x, slope, u, backend=backend)
    P = section_projector(model)
    return P @ A, P @ B


def section_projector(model: WalkerModel) -> np.ndarray:
    """Orthogonal projector ``V V^T`` onto the tangent space of the model's Poincare section.

    Parameters
    ----------
    model : WalkerModel

    Returns
    -------
    ndarray (n_x, n_x)
        Symmetric, idempotent, of rank ``n_x - 1``; ``P c = 0`` for the section normal ``c``.
    """
    V = model.section_basis()
    return V @ V.T


# -- designs ---------------------------------------------------------------------------------------


def design_pole_placement(
    A: np.ndarray, B: np.ndarray, poles: Sequence[complex], basis: np.ndarray | None = None
) -> np.ndarray:
    """Gain ``L`` placing the eigenvalues of ``A - B L`` at ``poles`` (``control.place``).

    Parameters
    ----------
    A, B : ndarray (n, n), (n, m)
    poles : sequence of complex
        Inside the unit circle, complex ones in conjugate pairs, none repeated more than ``m``
        times. Without ``basis``: ``n`` poles. With ``basis``: the ``k`` poles of the controllable
        modes, or ``n`` poles of which the ``n - k`` fixed (uncontrollable) ones are 0.
    basis : ndarray (n, k), optional
        Orthonormal basis of an invariant subspace holding the columns of ``A`` and ``B`` (the
        section tangent, :meth:`WalkerModel.section_basis`): the design runs on ``(V^T A V, V^T B)``
        and the gain is lifted back; its component normal to ``basis`` is the least-squares one,
        ``B^+ A N``, which minimizes the next-step error from a start off the section.

    Returns
    -------
    L : ndarray (m, n)
    """
    A, B = _check_system(A, B)
    placed = _check_poles(poles, A.shape[0], basis)
    if basis is None:
        return _place(A, B, placed)
    V, N = _split(basis, A.shape[0])
    Lz = _place(V.T @ A @ V, V.T @ B, placed)
    return Lz @ V.T + np.linalg.lstsq(B, A @ N, rcond=None)[0] @ N.T


def design_deadbeat(A: np.ndarray, B: np.ndarray, basis: np.ndarray | None = None) -> np.ndarray:
    """Gain ``L`` with every eigenvalue of ``A - B L`` at 0 (``(A - B L)^n = 0``), single input only.

    ``control.place`` cannot repeat a pole more often than there are inputs, so this uses
    ``control.acker`` (Ackermann's formula), applied in the real Schur coordinates of ``A`` (much
    better conditioned than the raw coordinates when the eigenvalues are spread, as here: 69 to
    0.009). A nilpotent closed loop is intrinsically sensitive: an error ``e`` in ``A`` moves its
    eigenvalues by ~``e^(1/n)``, so the computed eigenvalues are ~1e-3 to 1e-2, not 0; the measure
    of success is ``|(A - B L)^n|``.

    Parameters
    ----------
    A, B : ndarray (n, n), (n, 1)
        ``dS/dx`` and ``dS/du``.
    basis : ndarray (n, k), optional
        As in :func:`design_pole_placement`.

    Returns
    -------
    L : ndarray (1, n)
        Such that ``A - B L`` is nilpotent (N m/rad, N m s/rad for the walkers).

    Raises
    ------
    ParameterError
        ``B`` with more than one column, or non-finite or mis-shaped matrices.
    """
    A, B = _check_system(A, B)
    if B.shape[1] != 1:
        raise ParameterError("B", B.shape, "a single input (n x 1) for the deadbeat design")
    if basis is None:
        return _acker_zero(A, B)
    V, N = _split(basis, A.shape[0])
    Lz = _acker_zero(V.T @ A @ V, V.T @ B)
    return Lz @ V.T + np.linalg.lstsq(B, A @ N, rcond=None)[0] @ N.T


def design_lqr(
    A: np.ndarray,
    B: np.ndarray,
    Q: np.ndarray,
    R: np.ndarray | float,
    basis: np.ndarray | None = None,
) -> np.ndarray:
    """Discrete LQR gain (``control.dlqr``): minimizes ``sum dx' Q dx + du' R du``, ``du = -L dx``.

    Parameters
    ----------
    Q : ndarray (n, n)
        State weight, symmetric positive semidefinite.
    R : ndarray (m, m) or float
        Input weight, symmetric positive definite.
    basis : ndarray (n, k), optional
        Design on ``(V^T A V, V^T B)`` with ``V^T Q V``; the lifted gain is
        ``(R + B^T P B)^-1 B^T P A`` with ``P = V P_z V^T`` the lifted cost-to-go, which equals the
        section gain on the section and is the optimal one-step response to a start off it.

    Returns
    -------
    L : ndarray (m, n)
    """
    A, B = _check_system(A, B)
    n, m = B.shape
    Q = _check_weight("Q", Q, n, definite=False)
    R = _check_weight("R", np.atleast_2d(np.asarray(R, dtype=float)), m, definite=True)
    if basis is None:
        return np.atleast_2d(_dlqr(A, B, Q, R)[0])
    V, _ = _split(basis, n)
    _, Pz = _dlqr(V.T @ A @ V, V.T @ B, V.T @ Q @ V, R)
    P = V @ Pz @ V.T
    return np.linalg.solve(R + B.T @ P @ B, B.T @ P @ A)


def closed_loop_eigenvalues(A: np.ndarray, B: np.ndarray, L: np.ndarray) -> np.ndarray:
    """Eigenvalues of ``A - B L``, by decreasing modulus.

    Parameters
    ----------
    A, B : ndarray (n, n), (n, m)
    L : ndarray (m, n) or (n,)
        The gain of ``u = -L x``.

    Returns
    -------
    ndarray (n,) complex
    """
    return _sorted(np.linalg.eigvals(A - B @ np.atleast_2d(L)))


# -- a stabilizer at a gait ------------------------------------------------------------------------


def stabilize(
    model: WalkerModel,
    slope: float,
    controller: str | None = None,
    *,
    poles: Sequence[complex] | None = None,
    Q: np.ndarray | None = None,
    R: np.ndarray | float | None = None,
    gain: Sequence[float] | None = None,
    gait: str | PeriodicOrbit = "long",
    backend: str | None = None,
) -> Stabilizer:
    """Find the gait on ``slope``, linearize the actuated step map there and design a gain.

    The law is ``u_k = u* - L (x_k - x*)``; ``L`` is chosen such that ``A - B L`` (the python-control
    convention, ``A = dS/dx``, ``B = dS/du`` at the gait) has the requested eigenvalues, or minimizes
    the LQR cost. The design runs on the section coordinates (one mode is uncontrollable; see the
    module docstring).

    Parameters
    ----------
    model : WalkerModel
        A walker with an input (the torso walker) unless ``controller="none"``.
    slope : float
        Ground slope, rad.
    controller : {"pole", "lqr", "deadbeat", "gain", "none"}, optional
        Pole placement at ``poles`` (default the paper's), LQR with ``Q`` (default identity) and
        ``R`` (default 1), deadbeat, the given ``gain``, or no feedback (``L = 0``, the passive
        walker). Default: ``"gain"`` when ``gain`` is given, else ``"pole"``. Each design takes only
        its own keywords.
    poles : sequence of complex, optional
        Closed-loop eigenvalues, inside the unit circle (:func:`design_pole_placement`).
    Q : ndarray (n_x, n_x), optional
        LQR state weight (per rad^2, (rad/s)^2).
    R : ndarray (n_u, n_u) or float, optional
        LQR input weight (per (N m)^2).
    gain : sequence of n_x floats, optional
        The gain ``L`` of ``controller="gain"`` (``method = "gain"``), N m/rad and N m s/rad.
    gait : {"long", "short"} or PeriodicOrbit
        The gait family, or a gait already found (its state is polished to a residual of 1e-13).
    backend : str, optional
        ``"heyoka"`` or ``"scipy"`` (default: the best installed).

    Returns
    -------
    Stabilizer

    Raises
    ------
    ParameterError
        An unknown controller, a keyword of another design, poles outside the unit circle, weights
        that are not (semi)definite, a gait on another slope, or a passive walker with a design.
    GaitNotFoundError
        No gait of the family on ``slope``.
    """
    if controller is None:
        controller = "gain" if gain is not None else "pole"
    if controller not in CONTROLLERS:
        raise ParameterError("controller", controller, f"one of {', '.join(CONTROLLERS)}")
    for key, value, owner in (
        ("gain", gain, "gain"),
        ("poles", poles, "pole"),
        ("Q", Q, "lqr"),
        ("R", R, "lqr"),
    ):
        if value is not None and controller != owner:
            raise ParameterError(
                key, value, f"no {key} unless controller is {owner!r} (it is {controller!r})"
            )
    if controller == "gain" and gain is None:
        raise ParameterError("gain", None, "a gain L of n_x numbers with controller 'gain'")
    poles = paper000.DESIRED_POLES if poles is None else poles
    R = 1.0 if R is None else R
    if model.n_u == 0 and controller != "none":
        raise ParameterError(
            "model",
            model.name,
            f"a walker with an input (the torso walker) for controller {controller!r}",
        )
    basis = model.section_basis()
    # check the design inputs before the (slow) gait search
    if gain is not None:
        L_given = check_gain(gain, model.n_x)
    elif controller == "pole":
        _check_poles(poles, model.n_x, basis)
    elif controller == "lqr":
        Q = np.eye(model.n_x) if Q is None else _check_weight("Q", Q, model.n_x, definite=False)
        _check_weight("R", np.atleast_2d(np.asarray(R, dtype=float)), model.n_u, definite=True)
    slope = model.check_slope(slope)
    found = (
        gait
        if isinstance(gait, PeriodicOrbit)
        else find_gait(model, slope, gait=gait, backend=backend)
    )
    if abs(found.slope - slope) > 1e-12:
        raise ParameterError(
            "gait", f"a gait on slope {found.slope:g}", f"a gait on slope {slope:g}"
        )
    x_star = polish_gait(model, found.state, slope, backend=backend)
    u_star = np.zeros(model.n_u)
    A, B = linearize(model, x_star, slope, u_star, backend=backend)
    if gain is not None:
        L, method = L_given, "gain"
    elif controller == "none":
        L, method = np.zeros((model.n_u, model.n_x)), "none"
    elif controller == "pole":
        L, method = design_pole_placement(A, B, poles, basis), "pole_placement"
    elif controller == "deadbeat":
        L, method = design_deadbeat(A, B, basis), "deadbeat"
    else:
        L, method = design_lqr(A, B, Q, R, basis), "lqr"
    return Stabilizer(
        x_star=x_star,
        u_star=u_star,
        A=A,
        B=B,
        L=np.atleast_2d(L),
        method=method,
        closed_loop_eigenvalues=closed_loop_eigenvalues(A, B, L),
        slope=slope,
    )


def polish_gait(
    model: WalkerModel, x: np.ndarray, slope: float, *, backend: str | None = None
) -> np.ndarray:
    """The fixed point refined to ``|S(x) - x| < 1e-13``.

    The closed loop converges to it, so its residual is the floor of the closed-loop error.

    Parameters
    ----------
    model : WalkerModel
    x : ndarray (n_x,)
        A gait's state, rad and rad/s.
    slope : float
        rad.
    backend : str, optional

    Returns
    -------
    ndarray (n_x,)
        The refined state; ``x`` unchanged if Newton cannot get there in 4 iterations.
    """
    try:
        return newton_fixed_point(model, x, slope, tol=POLISH_TOL, max_iter=4, backend=backend)
    except ConvergenceError:
        return np.asarray(x, dtype=float)


def closed_loop_jacobian(
    model: WalkerModel, stabilizer: Stabilizer, *, h: float = FD_STEP, backend: str | None = None
) -> np.ndarray:
    """Jacobian of the nonlinear closed-loop step map ``x -> S(x, u(x))`` at ``x*``.

    By central differences with step ``h`` (no projection: this is the independent check of the
    linear design, whose eigenvalues it should reproduce).

    Parameters
    ----------
    model : WalkerModel
    stabilizer : Stabilizer
    h : float
        Difference step in every state coordinate (rad, rad/s; default ``FD_STEP``).
    backend : str, optional

    Returns
    -------
    ndarray (n_x, n_x)
    """
    n = model.n_x
    J = np.empty((n, n))
    for j in range(n):
        e = np.zeros(n)
        e[j] = h
        plus, minus = (
            _closed_loop_step(model, stabilizer, stabilizer.x_star + s * e, backend)
            for s in (1.0, -1.0)
        )
        J[:, j] = (plus - minus) / (2 * h)
    return J


def nonlinear_closed_loop_eigenvalues(
    model: WalkerModel, stabilizer: Stabilizer, *, h: float = FD_STEP, backend: str | None = None
) -> np.ndarray:
    """Eigenvalues of :func:`closed_loop_jacobian`, by decreasing modulus.

    Parameters
    ----------
    model : WalkerModel
    stabilizer : Stabilizer
    h : float
        Difference step.
    backend : str, optional

    Returns
    -------
    ndarray (n_x,) complex
    """
    return _sorted(np.linalg.eigvals(closed_loop_jacobian(model, stabilizer, h=h, backend=backend)))


def check_gain(gain: Sequence[float] | np.ndarray, n_x: int) -> np.ndarray:
    """A user-given gain as a ``(1, n_x)`` array.

    Parameters
    ----------
    gain : sequence of float or ndarray
        ``n_x`` finite numbers ``L1 .. Ln`` (N m/rad for angles, N m s/rad for rates).
    n_x : int
        The model's state size.

    Returns
    -------
    ndarray (1, n_x)

    Raises
    ------
    ParameterError
        Another count, or a non-finite entry.
    """
    arr = np.asarray(gain, dtype=float)
    if arr.size != n_x or not np.all(np.isfinite(arr)):
        raise ParameterError("gain", gain, f"{n_x} finite numbers L1..L{n_x} (N m per rad, rad/s)")
    return arr.reshape(1, n_x)


# -- helpers ---------------------------------------------------------------------------------------


def _closed_loop_step(model, stabilizer, x, backend) -> np.ndarray:
    return step(model, x, stabilizer.slope, stabilizer.u(x), backend=backend).x


def _check_system(A, B) -> tuple[np.ndarray, np.ndarray]:
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float)
    if B.ndim == 1:
        B = B[:, None]
    if A.ndim != 2 or A.shape[0] != A.shape[1] or B.ndim != 2 or B.shape[0] != A.shape[0]:
        raise ParameterError("A, B", (A.shape, B.shape), "A (n, n) and B (n, m)")
    if not (np.all(np.isfinite(A)) and np.all(np.isfinite(B))):
        raise ParameterError("A, B", "non-finite entries", "finite matrices")
    return A, B


def _check_poles(poles, n: int, basis) -> np.ndarray:
    try:
        p = np.atleast_1d(np.asarray(poles, dtype=complex)).ravel()
    except (TypeError, ValueError):
        raise ParameterError("poles", poles, "numbers") from None
    k = n if basis is None else np.asarray(basis).shape[1]
    counts = (
        f"{n} poles" if k == n else f"{k} poles, or {n} with {n - k} of them 0 (the fixed mode)"
    )
    if not np.all(np.isfinite(p)):
        raise ParameterError("poles", poles, "finite numbers")
    if np.any(np.abs(p) >= 1.0):
        raise ParameterError("poles", _show(p), "every |pole| < 1 (inside the unit circle)")
    if p.size == k:
        return p
    if p.size == n and k < n:
        fixed = np.argsort(np.abs(p), kind="stable")[: n - k]
        if np.all(np.abs(p[fixed]) < 1e-12):
            return np.delete(p, fixed)
        raise ParameterError(
            "poles", _show(p), counts, "the uncontrollable mode along the section normal sits at 0"
        )
    raise ParameterError("poles", _show(p), counts)


def _python_control():
    # imported where a gain is designed: python-control loads scipy.signal and matplotlib (~3 s
    # on this machine), scipy.linalg ~0.2 s, which "import bipedlab.passive" and every walker
    # command would pay
    import control

    return control


def _place(A, B, poles) -> np.ndarray:
    control = _python_control()
    p = poles.real if np.all(poles.imag == 0) else poles
    try:
        return np.atleast_2d(control.place(A, B, p))
    except ValueError as exc:  # conjugate pairs, multiplicity > rank(B), uncontrollable system
        raise ParameterError(
            "poles",
            _show(poles),
            "distinct poles (at most rank B repeats), complex ones in conjugate pairs",
            str(exc).rstrip("."),
        ) from None


def _acker_zero(A, B) -> np.ndarray:
    import scipy.linalg  # where it is used (see _python_control)

    control = _python_control()
    T, Z = scipy.linalg.schur(A, output="real")
    Lt = np.atleast_2d(control.acker(T, Z.T @ B, np.zeros(A.shape[0])))
    L = Lt @ Z.T
    if not np.all(np.isfinite(L)):
        raise ParameterError("A, B", "an uncontrollable pair", "a controllable (A, B) for deadbeat")
    return L


def _dlqr(A, B, Q, R) -> tuple[np.ndarray, np.ndarray]:
    control = _python_control()
    try:
        K, P, _ = control.dlqr(A, B, Q, R)
    except (ValueError, np.linalg.LinAlgError, control.ControlArgument) as exc:
        raise ParameterError(
            "Q, R",
            "weights",
            "Q >= 0 and R > 0 with a stabilizable, detectable system",
            str(exc).rstrip("."),
        ) from None
    return np.atleast_2d(K), P


def _split(basis, n: int) -> tuple[np.ndarray, np.ndarray]:
    V = np.asarray(basis, dtype=float)
    if (
        V.ndim != 2
        or V.shape[0] != n
        or V.shape[1] > n
        or not np.allclose(V.T @ V, np.eye(V.shape[1]), atol=1e-10)
    ):
        raise ParameterError("basis", getattr(V, "shape", V), f"an orthonormal ({n}, k) basis")
    import scipy.linalg  # where it is used (see _python_control)

    return V, scipy.linalg.null_space(V.T)


def _check_weight(name, W, n: int, *, definite: bool) -> np.ndarray:
    W = np.asarray(W, dtype=float)
    valid = f"a symmetric {'positive definite' if definite else 'positive semidefinite'} ({n}, {n}) matrix"
    if W.shape != (n, n) or not np.all(np.isfinite(W)) or not np.allclose(W, W.T):
        raise ParameterError(name, getattr(W, "shape", W), valid)
    lo = float(np.min(np.linalg.eigvalsh(W)))
    if lo <= 0 if definite else lo < -1e-12:
        if (
            np.count_nonzero(W - np.diag(np.diag(W))) == 0
        ):  # diagonal (a scalar R, --q): its entries
            bound = "> 0" if definite else ">= 0"
            d = np.diag(W).tolist()
            if n == 1:
                raise ParameterError(name, d[0], f"a number {bound}")
            raise ParameterError(name, d, f"diagonal entries {bound}")
        raise ParameterError(name, f"smallest eigenvalue {lo:g}", valid)
    return W


def _sorted(e: np.ndarray) -> np.ndarray:
    return e[np.argsort(-np.abs(e), kind="stable")]


def _pairs(e: np.ndarray) -> list[list[float]]:
    return [[float(v.real), float(v.imag)] for v in np.asarray(e, dtype=complex)]


def _flat(M: np.ndarray) -> list:
    return M.ravel().tolist() if 1 in M.shape else M.tolist()


def _show(p: np.ndarray) -> list:
    return [float(v.real) if v.imag == 0 else complex(v) for v in p]
