"""Gait families over the slope: pseudo-arclength continuation, bifurcations, period-2 gaits.

A period-1 gait is a zero of ``G(z, gamma) = P^T (S(x) - x)`` with ``x = from_section(z, gamma)`` (``P``
the section basis, ``n_x - 1`` unknowns ``z``) at slope ``gamma``. :func:`continue_family` follows the
curve ``G = 0`` in ``y = (z, gamma)`` by pseudo-arclength continuation (tangent predictor, Newton
corrector on ``G = 0`` plus the hyperplane ``t . (y - y_pred) = 0``), so it passes folds where the
slope turns back. Every accepted point carries its period, step length, speed, cost of transport,
eigenvalues and swing-leg retraction.

The eigenvalues come for free from the continuation Jacobian: the step map lands on the section, so
in the basis ``(P, c)`` the full ``A = dS/dx`` is block triangular with blocks ``P^T A P = I + dG/dz``
and ``0``; its eigenvalues are those of ``I + dG/dz`` plus the exact 0 of the section.

Test functions, evaluated at every point, detect the codimension-one bifurcations:

* fold (turning point, a real eigenvalue through +1): the slope component of the tangent changes sign;
* branch point (an eigenvalue through +1 without a fold): ``det [dG; t^T]`` changes sign;
* flip (period doubling, a real eigenvalue through -1): ``det(A_red + I)`` changes sign;
* Neimark-Sacker (a complex pair through the unit circle): ``prod (|lambda|^2 - 1)`` over the complex
  pairs changes sign while the number of complex pairs stays the same.

Each is located by the Illinois (secant) method on the arclength and inserted into the family; near
every flip, :func:`find_period2` searches for period-2 gaits (fixed points of ``S o S``).

Only the model interface is used (section basis, step map, ``is_upright``), so any
:class:`~bipedlab.passive.models.base.WalkerModel` works unchanged. Fixed points whose torso hangs below
the hip (``model.is_upright`` false) are labelled and never mixed into an upright family: an upright
family that reaches one ends there (reason ``"not_upright"``), and a family started from one is a
``kind = "hanging"`` family.

:func:`summarize_families` turns families into the statements of paper 000 (two unstable families, no
stable gait, no multi-period gait), with where each family ends and why.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable, Sequence

import numpy as np

from bipedlab.errors import GaitNotFoundError, ParameterError
from bipedlab.passive.analysis.gaits import FD_STEP, EigenvalueStability, Gait, measure_retraction
from bipedlab.passive.dynamics.hybrid import StepResult, step_map
from bipedlab.passive.models.base import WalkerModel

#: default slope range of a family, rad (from a near-level slope to a steep one), clipped to the
#: model's own range by :func:`default_slope_range`
DEFAULT_SLOPE_RANGE = (0.005, 0.3)


def default_slope_range(model: WalkerModel) -> tuple[float, float]:
    """:data:`DEFAULT_SLOPE_RANGE` inside the model's open slope range (1e-4 rad clear of its ends,
    so the finite differences in slope stay inside)."""
    mlo, mhi = model.slope_range
    return max(DEFAULT_SLOPE_RANGE[0], mlo + 1e-4), min(DEFAULT_SLOPE_RANGE[1], mhi - 1e-4)
#: tolerance on ``|G|`` (= ``|S(x) - x|`` on the section) at every accepted point
DEFAULT_TOL = 1e-10
#: tolerance on ``|S(S(x)) - x|`` of a period-2 gait: ``S o S`` amplifies the integration error by
#: ``|lambda|^2`` (about 6e3 near the long family's flip), so 1e-10 is below its noise
PERIOD2_TOL = 1e-8

_FOLD, _BRANCH, _FLIP, _NS = "fold", "branch_point", "flip", "neimark_sacker"


# ------------------------------------------------------------------------------------------------
# results
# ------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Period2Gait(EigenvalueStability):
    """A period-2 gait: ``x0 -> x1 -> x0`` with ``x1 = S(x0) != x0``.

    ``eigenvalues``: of ``d(S o S)/dx`` reduced to the section (the section's exact 0 appended),
    sorted by decreasing modulus.
    """

    slope: float
    states: np.ndarray  # (2, n_x)
    periods: tuple[float, float]
    step_lengths: tuple[float, float]
    eigenvalues: np.ndarray
    residual: float

    def to_dict(self) -> dict[str, Any]:
        return {"slope": self.slope, "states": self.states.tolist(), "periods": list(self.periods),
                "step_lengths": list(self.step_lengths),
                "eigenvalues": [[float(e.real), float(e.imag)] for e in self.eigenvalues],
                "max_abs_eigenvalue": self.max_abs_eigenvalue, "stable": self.stable,
                "residual": self.residual}


@dataclass(frozen=True)
class Bifurcation:
    """A located bifurcation on a family.

    Attributes
    ----------
    kind : {"fold", "branch_point", "flip", "neimark_sacker"}
    slope : float, rad
    state : ndarray (n_x,)
    arclength : float
        Arclength coordinate along the family (same units as :attr:`Family.arclength`).
    index : int
        Index of the point in the family's arrays.
    critical : complex
        The eigenvalue that crosses (closest to +1, -1 or the unit circle).
    eigenvalues : ndarray (n_x,), complex
    located : bool
        Whether the secant search converged (else the point is the best bracket end).
    period2 : tuple of Period2Gait
        Period-2 gaits found near a flip (empty for other kinds, or when none was found).
    note : str
    """

    kind: str
    slope: float
    state: np.ndarray
    arclength: float
    index: int
    critical: complex
    eigenvalues: np.ndarray
    located: bool
    period2: tuple[Period2Gait, ...] = ()
    note: str = ""

    def to_dict(self) -> dict[str, Any]:
        return {"kind": self.kind, "slope": self.slope, "state": self.state.tolist(),
                "arclength": self.arclength, "index": self.index,
                "critical": [float(self.critical.real), float(self.critical.imag)],
                "eigenvalues": [[float(e.real), float(e.imag)] for e in self.eigenvalues],
                "located": self.located, "period2": [p.to_dict() for p in self.period2],
                "note": self.note}


@dataclass(frozen=True)
class FamilyEnd:
    """Where a continuation direction stopped, and why.

    ``direction``: ``"down"`` or ``"up"`` (the initial sense in slope from the start point);
    ``slope``: slope of the last point, rad; ``reason``: one of ``"slope_range"`` (reached the end of
    the requested range), ``"fall"`` (the step map falls just beyond: the gait stops existing; the
    guard is in ``detail``), ``"not_upright"``, ``"corrector_failed"``, ``"closed_loop"``,
    ``"max_points"``; ``folds``: folds passed on the way (the family turned back in slope).
    """

    direction: str
    slope: float
    reason: str
    detail: str
    folds: int = 0

    def to_dict(self) -> dict[str, Any]:
        return {"direction": self.direction, "slope": self.slope, "reason": self.reason,
                "detail": self.detail, "folds": self.folds}


_ARRAYS = ("slope", "arclength", "state", "period", "step_length", "speed", "cost_of_transport",
           "eigenvalues", "max_abs_eigenvalue", "stable", "retraction", "retraction_angle",
           "retraction_duration", "upright", "branch", "labels", "residual")


@dataclass(frozen=True)
class Family:
    """A gait family followed over the slope (immutable: every array is read-only).

    Points are ordered along the arclength (increasing slope at the start point's side). Arrays
    (length ``n``): ``slope`` (rad), ``arclength``, ``state`` (n, n_x), ``period`` (s),
    ``step_length`` (m), ``speed`` (m/s), ``cost_of_transport`` (1), ``eigenvalues`` (n, n_x) complex
    sorted by decreasing modulus, ``max_abs_eigenvalue``, ``stable``, ``retraction`` (bool),
    ``retraction_angle`` (rad), ``retraction_duration`` (s), ``upright``, ``branch`` (0 for the
    segment holding the start point, -1, -2... past folds on the way down, +1, +2... on the way up),
    ``labels`` (``""``, ``"start"``, ``"end"``, or a bifurcation kind), ``residual``.
    """

    model: str
    name: str
    kind: str  # "upright" or "hanging"
    slope_range: tuple[float, float]
    slope: np.ndarray
    arclength: np.ndarray
    state: np.ndarray
    period: np.ndarray
    step_length: np.ndarray
    speed: np.ndarray
    cost_of_transport: np.ndarray
    eigenvalues: np.ndarray
    max_abs_eigenvalue: np.ndarray
    stable: np.ndarray
    retraction: np.ndarray
    retraction_angle: np.ndarray
    retraction_duration: np.ndarray
    upright: np.ndarray
    branch: np.ndarray
    labels: np.ndarray
    residual: np.ndarray
    bifurcations: tuple[Bifurcation, ...]
    ends: tuple[FamilyEnd, FamilyEnd]
    state_names: tuple[str, ...] = field(default=())

    def __post_init__(self) -> None:
        for name in _ARRAYS:
            arr = np.array(getattr(self, name))
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)

    def __len__(self) -> int:
        return len(self.slope)

    @property
    def slope_extent(self) -> tuple[float, float]:
        """Smallest and largest slope reached, rad."""
        return float(np.min(self.slope)), float(np.max(self.slope))

    def main_branch(self) -> np.ndarray:
        """Indices of the segment holding the start point (between the first folds), in slope order."""
        idx = np.flatnonzero(self.branch == 0)
        return idx[np.argsort(self.slope[idx], kind="stable")]

    def exists_at(self, slope: float) -> bool:
        """Whether the main branch reaches ``slope`` (rad)."""
        s = self.slope[self.main_branch()]
        return bool(s.min() - 1e-12 <= slope <= s.max() + 1e-12)

    def state_at(self, slope: float) -> np.ndarray:
        """Main-branch state interpolated (cubic in slope, from the 4 nearest points) at ``slope``:
        a guess for :func:`~bipedlab.passive.analysis.gaits.newton_fixed_point`."""
        if not self.exists_at(slope):
            lo, hi = self.slope[self.main_branch()].min(), self.slope[self.main_branch()].max()
            raise ParameterError("slope", slope, f"{lo:.4f} <= slope <= {hi:.4f} rad (the {self.name} "
                                 "family's extent)")
        idx = self.main_branch()
        s, X = self.slope[idx], self.state[idx]
        near = np.argsort(np.abs(s - slope), kind="stable")[: min(4, len(s))]
        near.sort()
        if len(near) == 1:
            return X[near[0]].copy()
        coef = np.polyfit(s[near] - slope, X[near], len(near) - 1)
        return coef[-1].copy()

    def point(self, i: int) -> dict[str, Any]:
        """Point ``i`` as a plain dict."""
        return {"slope": float(self.slope[i]), "state": self.state[i].tolist(),
                "period": float(self.period[i]), "step_length": float(self.step_length[i]),
                "speed": float(self.speed[i]), "cost_of_transport": float(self.cost_of_transport[i]),
                "eigenvalues": [[float(e.real), float(e.imag)] for e in self.eigenvalues[i]],
                "max_abs_eigenvalue": float(self.max_abs_eigenvalue[i]), "stable": bool(self.stable[i]),
                "retraction": bool(self.retraction[i]), "retraction_angle": float(self.retraction_angle[i]),
                "retraction_duration": float(self.retraction_duration[i]), "upright": bool(self.upright[i]),
                "branch": int(self.branch[i]), "label": str(self.labels[i]),
                "arclength": float(self.arclength[i])}

    def to_dict(self, points: bool = True) -> dict[str, Any]:
        out = {"model": self.model, "name": self.name, "kind": self.kind,
               "slope_range": list(self.slope_range), "slope_extent": list(self.slope_extent),
               "n_points": len(self), "state_names": list(self.state_names),
               "bifurcations": [b.to_dict() for b in self.bifurcations],
               "ends": [e.to_dict() for e in self.ends]}
        if points:
            out["points"] = [self.point(i) for i in range(len(self))]
        return out


# ------------------------------------------------------------------------------------------------
# the continuation
# ------------------------------------------------------------------------------------------------
class _StepFailed(Exception):
    """The step map fell (or the corrector diverged) while solving."""

    def __init__(self, reason: str, detail: str = ""):
        self.reason, self.detail = reason, detail
        super().__init__(f"{reason}: {detail}" if detail else reason)


@dataclass
class _Point:
    y: np.ndarray  # (z, slope)
    J: np.ndarray  # dG/dy, (n, n + 1)
    t: np.ndarray  # unit tangent
    eig_red: np.ndarray  # eigenvalues of I + dG/dz
    residual: float
    s: float = 0.0  # arclength
    branch: int = 0
    label: str = ""
    props: dict | None = None


class _Tracer:
    """The numerics shared by continuation, location and period-2 search."""

    def __init__(self, model: WalkerModel, tol: float, backend: str | None, fd_step: float = FD_STEP):
        self.model = model
        self.tol = tol
        self.backend = backend
        self.h = fd_step
        self.P = model.section_basis()
        self.n = self.P.shape[1]

    # -- the map ---------------------------------------------------------------------------------
    def x_of(self, y: np.ndarray) -> np.ndarray:
        return self.model.from_section(y[:-1], float(y[-1]))

    def step(self, x: np.ndarray, slope: float, dense: bool = False) -> StepResult:
        lo, hi = self.model.slope_range
        if not lo < slope < hi:
            raise _StepFailed("slope_range", f"slope {slope:.6g} rad outside the model's {lo}..{hi} rad")
        r = step_map(self.model, x, slope, dense=dense, backend=self.backend)
        if r.fell:
            raise _StepFailed("fall", f"{r.reason} at t = {r.time:.3f} s")
        return r

    def G(self, y: np.ndarray) -> np.ndarray:
        x = self.x_of(y)
        return self.P.T @ (self.step(x, float(y[-1])).x - x)

    def jac(self, y: np.ndarray) -> np.ndarray:
        """``dG/dy`` (n, n + 1) by central differences."""
        J = np.empty((self.n, self.n + 1))
        for j in range(self.n + 1):
            e = np.zeros(self.n + 1)
            e[j] = self.h
            J[:, j] = (self.G(y + e) - self.G(y - e)) / (2 * self.h)
        return J

    # -- solving ---------------------------------------------------------------------------------
    def correct(self, y_p: np.ndarray, row: np.ndarray, rhs: float, J: np.ndarray,
                max_iter: int = 10) -> tuple[np.ndarray, float, int]:
        """Solve ``G(y) = 0, row . y = rhs`` from ``y_p``: chord Newton with ``J``, refreshed once
        when the residual stops falling fast. Returns ``(y, |G|, iterations)``."""
        y = y_p.copy()
        g = self.G(y)
        res = float(np.linalg.norm(g))
        refreshed = False
        history = [res]
        if res < self.tol and abs(row @ y - rhs) < 1e-14:
            return y, res, 0
        for it in range(1, max_iter + 1):
            A = np.vstack([J, row])
            b = -np.concatenate([g, [row @ y - rhs]])
            try:
                dy = np.linalg.solve(A, b)
            except np.linalg.LinAlgError:
                raise _StepFailed("corrector_failed", "singular corrector matrix") from None
            y = y + dy
            g = self.G(y)
            new = float(np.linalg.norm(g))
            history.append(new)
            if new < self.tol:
                return y, new, it
            if not np.isfinite(new) or new > 1e3:
                raise _StepFailed("corrector_failed", "corrector diverged")
            if new > 0.3 * res and not refreshed and it >= 2:
                J = self.jac(y)  # chord stalled: refresh the Jacobian once
                refreshed = True
            res = new
        raise _StepFailed("corrector_failed",
                          "corrector did not converge (|G|: " + ", ".join(f"{r:.2g}" for r in history[-5:]) + ")")

    def point(self, y: np.ndarray, residual: float, t_ref: np.ndarray | None, sign: float = 1.0,
              J: np.ndarray | None = None) -> _Point:
        J = self.jac(y) if J is None else J
        t = _null_vector(J)
        if t_ref is not None:
            t = t if t @ t_ref >= 0 else -t
        elif t[-1] * sign < 0:
            t = -t
        eig = np.linalg.eigvals(J[:, :-1] + np.eye(self.n))
        return _Point(y=y, J=J, t=t, eig_red=eig, residual=residual)

    def properties(self, pt: _Point) -> dict:
        """Period, step length, speed, cost of transport, eigenvalues, retraction at a point."""
        if pt.props is None:
            m = self.model
            slope = float(pt.y[-1])
            x = self.x_of(pt.y)
            r = self.step(x, slope, dense=True)
            weight = m.total_mass() * m.gravity()
            ret = measure_retraction(m, r)
            eig = _full_eigenvalues(pt.eig_red, m.n_x)
            pt.props = {"slope": slope, "state": x, "period": r.time, "step_length": r.step_length,
                        "speed": r.step_length / r.time,
                        "cost_of_transport": r.energy_loss / (weight * r.step_length),
                        "eigenvalues": eig, "max_abs_eigenvalue": float(np.max(np.abs(eig))),
                        "retraction": ret.present, "retraction_angle": ret.angle,
                        "retraction_duration": ret.duration, "upright": bool(m.is_upright(x)),
                        "residual": float(np.linalg.norm(r.x - x)), "x_minus": r.x_minus}
        return pt.props


def _null_vector(J: np.ndarray) -> np.ndarray:
    _, _, vt = np.linalg.svd(J)
    v = vt[-1]
    return v / np.linalg.norm(v)


def _full_eigenvalues(eig_red: np.ndarray, n_x: int) -> np.ndarray:
    eig = np.concatenate([np.asarray(eig_red, dtype=complex), np.zeros(n_x - len(eig_red), complex)])
    return eig[np.argsort(-np.abs(eig), kind="stable")]


def _complex_pairs(eig: np.ndarray, tol: float = 1e-7) -> list[complex]:
    return [e for e in eig if e.imag > tol]


def _tests(pt: _Point) -> dict[str, float]:
    """The bifurcation test functions at a point (nan where undefined)."""
    eig = pt.eig_red
    pairs = _complex_pairs(eig)
    return {
        _FOLD: float(pt.t[-1]),
        _BRANCH: float(np.linalg.det(np.vstack([pt.J, pt.t]))),
        _FLIP: float(np.real(np.prod(eig + 1.0))),
        _NS: float(np.prod([abs(e) ** 2 - 1.0 for e in pairs])) if pairs else float("nan"),
        "_n_pairs": float(len(pairs)),
    }


def _critical(kind: str, eig: np.ndarray) -> complex:
    eig = np.asarray(eig, dtype=complex)
    if kind in (_FOLD, _BRANCH):
        return complex(eig[np.argmin(np.abs(eig - 1.0))])
    if kind == _FLIP:
        return complex(eig[np.argmin(np.abs(eig + 1.0))])
    pairs = [e for e in eig if e.imag > 1e-7] or list(eig)
    return complex(pairs[int(np.argmin([abs(abs(e) - 1.0) for e in pairs]))])


def continue_family(model: WalkerModel, start: Gait | np.ndarray, slope_range: Sequence[float] | None = None,
                    *, slope: float | None = None, name: str | None = None,
                    max_slope_step: float = 0.005, max_step: float = 0.25, initial_step: float = 0.02,
                    min_step: float = 1e-5, max_points: int = 400, tol: float = DEFAULT_TOL,
                    locate: bool = True, period2: bool = True, directions: Sequence[str] = ("down", "up"),
                    backend: str | None = None,
                    progress: Callable[[str, float, int], None] | None = None) -> Family:
    """Follow the gait family through ``start`` over ``slope_range`` by pseudo-arclength continuation.

    Parameters
    ----------
    model : WalkerModel
    start : Gait or array (n_x,)
        A fixed point (or a guess of one: it is corrected first). With an array, give ``slope``.
    slope_range : (low, high), rad
        Continue down to ``low`` and up to ``high`` (default 0.005 to 0.3 rad, inside the model's
        range: :func:`default_slope_range`), or until the family ends. A family that turns back at a fold is followed on until it leaves the range.
    name : str
        Family name (default: ``start.family`` of a Gait, else ``""``).
    max_slope_step : float, rad
        Largest slope change between points (the arclength step is also capped at ``max_step``).
    locate : bool
        Locate the detected bifurcations (secant on the arclength) and add them as points.
    period2 : bool
        Search for period-2 gaits near every flip.
    directions : subset of ("down", "up")
        Which way(s) to go from the start.
    progress : callable(direction, slope, n_points), optional
        Called after every accepted point.

    Returns
    -------
    Family
    """
    slope_range = default_slope_range(model) if slope_range is None else slope_range
    lo, hi = (float(v) for v in slope_range)
    mlo, mhi = model.slope_range
    if not (mlo < lo < hi < mhi):
        raise ParameterError("slope_range", tuple(slope_range), f"{mlo} < low < high < {mhi} rad")
    for d in directions:
        if d not in ("down", "up"):
            raise ParameterError("directions", tuple(directions), "a subset of ('down', 'up')")
    if isinstance(start, Gait):
        s0, x0 = start.slope, start.state
        name = start.family if name is None else name
    else:
        if slope is None:
            raise ParameterError("slope", None, "the start state's slope (rad) when start is a state")
        s0, x0 = float(slope), model.check_state(start, "start")
    name = name or ""
    model.check_slope(s0)
    if not lo <= s0 <= hi:
        raise ParameterError("start slope", s0, f"{lo} <= slope <= {hi} rad (the requested range)")
    tr = _Tracer(model, tol, backend)
    y0 = np.concatenate([model.to_section(x0, s0), [s0]])
    row = np.zeros(tr.n + 1)
    row[-1] = 1.0
    try:
        J0 = tr.jac(y0)
        y0, res0, its = tr.correct(y0, row, s0, J0, max_iter=15)
        J0 = tr.jac(y0) if its else J0
    except _StepFailed as exc:
        raise GaitNotFoundError(f"the start point is not near a fixed point at slope {s0:g} rad ({exc})") from None
    p0 = tr.point(y0, res0, None, +1.0, J=J0)
    p0.label = "start"
    kind = "upright" if model.is_upright(tr.x_of(y0)) else "hanging"

    legs: dict[str, tuple[list[_Point], FamilyEnd]] = {}
    for d in ("down", "up"):
        if d not in directions:
            legs[d] = ([], FamilyEnd(d, s0, "not_requested", "direction not requested"))
            continue
        sign = -1.0 if d == "down" else 1.0
        first = _Point(y=p0.y, J=p0.J, t=p0.t * (1.0 if p0.t[-1] * sign > 0 else -1.0), eig_red=p0.eig_red,
                       residual=p0.residual)
        first.props = p0.props = tr.properties(p0)
        legs[d] = _trace(tr, first, lo, hi, kind, max_slope_step, max_step, initial_step,
                         min_step, max_points, locate, progress, d, y0)
    down, end_down = legs["down"]
    up, end_up = legs["up"]
    for p in down:  # the down leg runs backwards along the family
        p.s, p.branch = -p.s, -p.branch
    pts = list(reversed(down)) + [p0] + up
    base = pts[0].s
    props = [tr.properties(p) for p in pts]
    ends = (end_down, end_up)
    bifs: list[Bifurcation] = []
    for i, p in enumerate(pts):
        if p.label in (_FOLD, _BRANCH, _FLIP, _NS):
            pr = props[i]
            p2: tuple[Period2Gait, ...] = ()
            note = ""
            if p.label == _FLIP and period2:
                p2, note = _period2_near_flip(tr, p, kind)
            bifs.append(Bifurcation(kind=p.label, slope=pr["slope"], state=pr["state"], arclength=p.s - base,
                                    index=i, critical=_critical(p.label, pr["eigenvalues"]),
                                    eigenvalues=pr["eigenvalues"], located=bool(pr.get("_located", True)),
                                    period2=p2, note=note))
    arrays = {k: [pr[k] for pr in props] for k in ("slope", "state", "period", "step_length", "speed",
                                                     "cost_of_transport", "eigenvalues", "max_abs_eigenvalue",
                                                     "retraction", "retraction_angle", "retraction_duration",
                                                     "upright", "residual")}
    labels = [p.label for p in pts]
    if len(pts) > 1:
        labels[0] = labels[0] or "end"
        labels[-1] = labels[-1] or "end"
    return Family(model=model.name, name=name, kind=kind, slope_range=(lo, hi),
                  slope=np.array(arrays["slope"]), arclength=np.array([p.s - base for p in pts]),
                  state=np.array(arrays["state"]), period=np.array(arrays["period"]),
                  step_length=np.array(arrays["step_length"]), speed=np.array(arrays["speed"]),
                  cost_of_transport=np.array(arrays["cost_of_transport"]),
                  eigenvalues=np.array(arrays["eigenvalues"]),
                  max_abs_eigenvalue=np.array(arrays["max_abs_eigenvalue"]),
                  stable=np.array(arrays["max_abs_eigenvalue"]) < 1.0,
                  retraction=np.array(arrays["retraction"], dtype=bool),
                  retraction_angle=np.array(arrays["retraction_angle"]),
                  retraction_duration=np.array(arrays["retraction_duration"]),
                  upright=np.array(arrays["upright"], dtype=bool), branch=np.array([p.branch for p in pts]),
                  labels=np.array(labels, dtype=object), residual=np.array(arrays["residual"]),
                  bifurcations=tuple(bifs), ends=ends, state_names=tuple(model.state_names))


def _trace(tr: _Tracer, p0: _Point, lo: float, hi: float, kind: str, max_slope_step: float,
           max_step: float, initial_step: float, min_step: float, max_points: int, locate: bool | None,
           progress, direction: str, y_start: np.ndarray,
           stop_at_fold: bool = False) -> tuple[list[_Point], FamilyEnd]:
    """Continue from ``p0`` (excluded from the result) in the sense of its tangent."""
    out: list[_Point] = []
    prev = p0
    tests_prev = _tests(prev)
    h = initial_step
    folds = 0
    branch = 0
    s_total = 0.0
    last_fail = ("corrector_failed", "")
    end: FamilyEnd | None = None
    while end is None:
        if len(out) >= max_points:
            end = FamilyEnd(direction, float(prev.y[-1]), "max_points", f"stopped after {max_points} points",
                            folds)
            break
        ts = prev.t[-1]
        if (ts > 0 and prev.y[-1] >= hi - 1e-14) or (ts < 0 and prev.y[-1] <= lo + 1e-14):
            end = FamilyEnd(direction, float(prev.y[-1]), "slope_range",
                            f"reached the end of the range at {prev.y[-1]:g} rad", folds)
            break
        cap = max_slope_step / abs(ts) if abs(ts) > 1e-12 else max_step
        h_try = min(h, max_step, cap)
        y_pred = prev.y + h_try * prev.t
        at_bound = None
        if y_pred[-1] > hi or y_pred[-1] < lo:  # land exactly on the range end
            bound = hi if y_pred[-1] > hi else lo
            h_b = (bound - prev.y[-1]) / ts
            if h_b <= h_try + 1e-15:
                h_try, at_bound = h_b, bound
                y_pred = prev.y + h_try * prev.t
        try:
            row = np.zeros(tr.n + 1)
            row[-1] = 1.0
            if at_bound is None:
                y, res, its = tr.correct(y_pred, prev.t, float(prev.t @ y_pred), prev.J)
                if y[-1] > hi or y[-1] < lo:  # the corrector crossed the range end: land on it
                    at_bound = hi if y[-1] > hi else lo
            if at_bound is not None:
                y, res, its = tr.correct(y_pred, row, at_bound, prev.J)
            dist = float(np.linalg.norm(y - y_pred))
            if dist > 0.5 * max(h_try, 1e-6) + 1e-9:
                raise _StepFailed("jump", f"corrector moved {dist:.3g} for a step of {h_try:.3g}")
            pt = tr.point(y, res, prev.t)
            if float(pt.t @ prev.t) < math.cos(0.35):
                raise _StepFailed("jump", "tangent turned by more than 20 degrees")
            tr.properties(pt)  # dense step: also confirms the point walks
        except _StepFailed as exc:
            last_fail = (exc.reason, exc.detail)
            h = h_try / 2
            if h < min_step:
                reason, detail = last_fail
                if reason == "jump":
                    reason = "corrector_failed"
                end = FamilyEnd(direction, float(prev.y[-1]), reason,
                                _end_detail(tr, prev, reason, detail), folds)
            continue
        pt.s = s_total + float(np.linalg.norm(pt.y - prev.y))
        tests = _tests(pt)
        if tests[_FOLD] * tests_prev[_FOLD] < 0:
            if stop_at_fold:
                end = FamilyEnd(direction, float(prev.y[-1]), "fold",
                                f"the family turns back at a fold between slopes {prev.y[-1]:.5f} and "
                                f"{pt.y[-1]:.5f} rad", folds + 1)
                break
            folds += 1
            branch += 1
        pt.branch = branch
        found = _bracketed(tests_prev, tests) if locate is not None else []
        if not tr.properties(pt)["upright"] and kind == "upright":
            end = FamilyEnd(direction, float(prev.y[-1]), "not_upright",
                            f"the fixed point's torso leaves the upright range beyond slope {prev.y[-1]:.4f} rad",
                            folds)
            break
        for k in found:
            bp = _locate(tr, prev, pt, k, tests_prev[k]) if locate else _Point(
                y=pt.y, J=pt.J, t=pt.t, eig_red=pt.eig_red, residual=pt.residual, props={"_located": False})
            bp.label = k
            bp.branch = branch if k != _FOLD else branch - 1
            out.append(bp)
        out.append(pt)
        s_total = pt.s
        prev, tests_prev = pt, tests
        if progress is not None:
            progress(direction, float(pt.y[-1]), len(out))
        if at_bound is not None:
            end = FamilyEnd(direction, at_bound, "slope_range", f"reached the end of the range at {at_bound:g} rad"
                            + (f" after {folds} fold(s)" if folds else ""), folds)
            break
        if folds and np.linalg.norm(pt.y - y_start) < 0.5 * h_try and len(out) > 3:
            end = FamilyEnd(direction, float(pt.y[-1]), "closed_loop", "the family closed on its start point",
                            folds)
            break
        h = min(max_step, h_try * (1.5 if its <= 3 else (1.0 if its <= 5 else 0.6)))
    # sort located bifurcations into arclength order (they were appended before their bracket end)
    return out, end


def _bracketed(a: dict, b: dict) -> list[str]:
    found = []
    for k in (_FOLD, _BRANCH, _FLIP):
        if np.isfinite(a[k]) and np.isfinite(b[k]) and a[k] * b[k] < 0:
            found.append(k)
    if (a["_n_pairs"] == b["_n_pairs"] > 0 and np.isfinite(a[_NS]) and np.isfinite(b[_NS])
            and a[_NS] * b[_NS] < 0):
        found.append(_NS)
    if _FOLD in found and _BRANCH in found:
        found.remove(_BRANCH)  # a fold flips the sign of t[-1] only; keep the test honest
    return found


def _end_detail(tr: _Tracer, prev: _Point, reason: str, detail: str) -> str:
    """Why the family stops beyond ``prev``, in words."""
    slope = float(prev.y[-1])
    props = tr.properties(prev)
    xm = props["x_minus"]
    n = tr.model.n_q
    text = f"no fixed point found beyond slope {slope:.4f} rad ({reason}: {detail})"
    if reason == "fall":
        text = f"the gait stops existing beyond slope {slope:.4f} rad: nearby states fall ({detail})"
    # heel-strike rate: a grazing impact (swing foot arriving tangentially) ends a family smoothly
    c = np.asarray(tr.model.section_normal, dtype=float)
    rate = float(c[:n] @ xm[n:])
    text += f"; last point: period {props['period']:.4f} s, step {props['step_length']:.4f} m, " \
            f"heel-strike guard rate {rate:.3g} rad/s"
    return text


def _locate(tr: _Tracer, a: _Point, b: _Point, kind: str, fa: float, max_evals: int = 12) -> _Point:
    """Illinois search on the arclength between ``a`` and ``b`` for the zero of test ``kind``."""
    sa, sb = 0.0, float(a.t @ (b.y - a.y))
    fb = _tests(b)[kind]
    best = b
    side = 0
    located = False
    for _ in range(max_evals):
        sm = sb - fb * (sb - sa) / (fb - fa) if fb != fa else 0.5 * (sa + sb)
        if not (min(sa, sb) < sm < max(sa, sb)):
            sm = 0.5 * (sa + sb)
        y_p = a.y + sm * a.t
        try:
            y, res, _ = tr.correct(y_p, a.t, float(a.t @ a.y) + sm, a.J)
            pt = tr.point(y, res, a.t)
        except _StepFailed:
            break
        fm = _tests(pt)[kind]
        best = pt
        if abs(sb - sa) < 1e-9 or fm == 0.0:
            located = True
            break
        if fm * fb < 0:
            sa, fa = sb, fb
            sb, fb = sm, fm
            side = 0
        else:
            sb, fb = sm, fm
            fa = fa / 2 if side == -1 else fa
            side = -1
        if abs(sb - sa) < 1e-9:
            located = True
            break
    if not located and abs(sb - sa) < 1e-6:
        located = True
    try:
        tr.properties(best)
    except _StepFailed:
        best = b
        tr.properties(best)
    out = _Point(y=best.y, J=best.J, t=best.t, eig_red=best.eig_red, residual=best.residual,
                 props=dict(best.props or {}))
    out.s = b.s - float(np.linalg.norm(b.y - best.y))
    out.props["_located"] = located
    return out


@dataclass(frozen=True)
class FamilyPoint(EigenvalueStability):
    """One analysed fixed point (see :func:`follow`). ``eigenvalues`` sorted by decreasing modulus."""

    slope: float
    state: np.ndarray
    period: float
    step_length: float
    speed: float
    cost_of_transport: float
    eigenvalues: np.ndarray
    retraction: bool
    retraction_angle: float
    retraction_duration: float
    upright: bool
    residual: float


def follow(model: WalkerModel, state: np.ndarray, slope: float, target: float, *,
           max_slope_step: float = 0.005, max_step: float = 0.25, min_step: float = 1e-5,
           tol: float = DEFAULT_TOL, backend: str | None = None) -> FamilyPoint:
    """Follow the family through the fixed point ``state`` at ``slope`` to ``target`` (rad).

    Pseudo-arclength steps from ``(state, slope)`` (corrected first if needed) that stop exactly on
    ``target``. The result depends only on ``(state, slope, target)`` -- nothing is carried between
    calls -- so a chain of calls (a sweep) gives bit-identical results when restarted from any stored
    state. Raises :class:`~bipedlab.errors.GaitNotFoundError` when the family turns back at a fold,
    falls or stops being upright before ``target``.
    """
    slope = model.check_slope(slope)
    target = model.check_slope(target)
    tr = _Tracer(model, tol, backend)
    x = model.check_state(state)
    y = np.concatenate([model.to_section(x, slope), [slope]])
    row = np.zeros(tr.n + 1)
    row[-1] = 1.0
    try:
        J = tr.jac(y)
        y, res, its = tr.correct(y, row, slope, J, max_iter=15)
        if its:
            J = tr.jac(y)
    except _StepFailed as exc:
        raise GaitNotFoundError(f"no fixed point near the given state at slope {slope:g} rad ({exc})") from None
    kind = "upright" if model.is_upright(tr.x_of(y)) else "hanging"
    if target == slope:
        pt = tr.point(y, res, None, J=J)
    else:
        sign = 1.0 if target > slope else -1.0
        p0 = tr.point(y, res, None, sign, J=J)
        lo, hi = (slope, target) if sign > 0 else (target, slope)
        pad = 0.5 * (model.slope_range[1] - model.slope_range[0])
        lo, hi = (lo - pad, hi) if sign > 0 else (lo, hi + pad)
        lo, hi = max(lo, model.slope_range[0] + 1e-9), min(hi, model.slope_range[1] - 1e-9)
        pts, end = _trace(tr, p0, lo, hi, kind, max_slope_step, max_step, 0.02, min_step, 10_000, None,
                          None, "up" if sign > 0 else "down", y, stop_at_fold=True)
        if end.reason != "slope_range" or not pts or abs(pts[-1].y[-1] - target) > 1e-12:
            raise GaitNotFoundError(f"the family does not reach {target:g} rad from {slope:g} rad: "
                                    f"{end.reason} ({end.detail})")
        pt = pts[-1]
    pr = tr.properties(pt)
    return FamilyPoint(slope=pr["slope"], state=pr["state"], period=pr["period"],
                       step_length=pr["step_length"], speed=pr["speed"],
                       cost_of_transport=pr["cost_of_transport"], eigenvalues=pr["eigenvalues"],
                       retraction=bool(pr["retraction"]), retraction_angle=pr["retraction_angle"],
                       retraction_duration=pr["retraction_duration"], upright=pr["upright"],
                       residual=pr["residual"])


# ------------------------------------------------------------------------------------------------
# period-2 gaits
# ------------------------------------------------------------------------------------------------
def find_period2(model: WalkerModel, guess: np.ndarray, slope: float, *, tol: float = PERIOD2_TOL,
                 max_iter: int = 25, backend: str | None = None) -> Period2Gait:
    """A period-2 gait (fixed point of ``S o S`` that is not one of ``S``) near ``guess``.

    Raises :class:`~bipedlab.errors.GaitNotFoundError` when Newton fails or lands on a period-1 gait.
    """
    slope = model.check_slope(slope)
    tr = _Tracer(model, tol, backend)
    return _period2(tr, model.check_state(guess, "guess"), slope, max_iter)


def _period2(tr: _Tracer, guess: np.ndarray, slope: float, max_iter: int = 25) -> Period2Gait:
    model, P = tr.model, tr.P

    def F(z):
        x = model.from_section(z, slope)
        x1 = tr.step(x, slope).x
        return P.T @ (tr.step(x1, slope).x - x)

    z = model.to_section(guess, slope)
    residuals: list[float] = []
    try:
        Fz = F(z)
        for _ in range(max_iter):
            res = float(np.linalg.norm(Fz))
            residuals.append(res)
            if res < tr.tol:
                break
            J = np.empty((tr.n, tr.n))
            for j in range(tr.n):
                e = np.zeros(tr.n)
                e[j] = tr.h
                J[:, j] = (F(z + e) - F(z - e)) / (2 * tr.h)
            dz = np.linalg.solve(J, -Fz)
            lam = 1.0
            while True:
                try:
                    Fn = F(z + lam * dz)
                    if np.linalg.norm(Fn) < res or lam < 1e-3:
                        break
                except _StepFailed:
                    if lam < 1e-3:
                        raise
                lam *= 0.5
            z, Fz = z + lam * dz, Fn
        else:
            raise GaitNotFoundError("Newton on S o S did not converge", residuals)
    except (_StepFailed, np.linalg.LinAlgError) as exc:
        raise GaitNotFoundError(f"period-2 search failed ({exc})", residuals) from None
    x0 = model.from_section(z, slope)
    r0 = tr.step(x0, slope)
    r1 = tr.step(r0.x, slope)
    if np.linalg.norm(r0.x - x0) < 1e-6:
        raise GaitNotFoundError("Newton on S o S converged to a period-1 gait", residuals)
    eig = _period2_multipliers(tr, np.array([x0, r0.x]), slope)
    return Period2Gait(slope=float(slope), states=np.array([x0, r0.x]), periods=(r0.time, r1.time),
                       step_lengths=(r0.step_length, r1.step_length), eigenvalues=eig,
                       residual=float(np.linalg.norm(r1.x - x0)))


def _period2_multipliers(tr: _Tracer, states: np.ndarray, slope: float) -> np.ndarray:
    """Eigenvalues of ``d(S o S)/dx`` as the product of the one-step Jacobians along the orbit (each
    reduced to the section), far less noisy than differencing ``S o S``; the section's 0 appended."""
    prod = np.eye(tr.n)
    for x in states:
        y = np.concatenate([tr.model.to_section(x, slope), [slope]])
        prod = (tr.jac(y)[:, :-1] + np.eye(tr.n)) @ prod
    return _full_eigenvalues(np.linalg.eigvals(prod), tr.model.n_x)


def _period2_near_flip(tr: _Tracer, p: _Point, kind: str,
                       amplitudes: Sequence[float] = (3e-3, 1e-2)) -> tuple[tuple[Period2Gait, ...], str]:
    """Branch switching at a flip ``p``.

    The period-2 branch leaves the period-1 one along ``d = (v, 0)``, ``v`` the critical eigenvector
    (eigenvalue -1), at constant slope to first order. From ``y_flip + eps d`` solve
    ``F2 = P^T (S(S(x)) - x) = 0`` in ``(z, slope)`` on the hyperplane ``d . (y - y_flip) = eps`` (chord
    Newton with the Jacobian at the predictor, where it is regular); the first root that is not a
    period-1 gait is the period-2 gait. Tried for both signs of ``eps`` and a few amplitudes.
    """
    model = tr.model
    n = tr.n
    Ar = p.J[:, :-1] + np.eye(n)
    w, V = np.linalg.eig(Ar)
    k = int(np.argmin(np.abs(w + 1.0)))
    if abs(w[k].imag) > 1e-6:
        return (), "critical eigenvalue is not real: no period-2 search"
    v = np.real(V[:, k])
    d = np.concatenate([v / np.linalg.norm(v), [0.0]])

    def F2(y):
        x = tr.x_of(y)
        slope = float(y[-1])
        return tr.P.T @ (tr.step(tr.step(x, slope).x, slope).x - x)

    def jac2(y):
        J = np.empty((n, n + 1))
        for j in range(n + 1):
            e = np.zeros(n + 1)
            e[j] = tr.h
            J[:, j] = (F2(y + e) - F2(y - e)) / (2 * tr.h)
        return J

    tried = 0
    for eps in amplitudes:
        for sgn in (1.0, -1.0):
            tried += 1
            y = p.y + sgn * eps * d
            rhs = float(d @ p.y) + sgn * eps
            try:
                J = jac2(y)
                ok = False
                res_prev = np.inf
                for it in range(40):
                    g = F2(y)
                    res = float(np.linalg.norm(g))
                    if res < PERIOD2_TOL:
                        ok = True
                        break
                    if res > 0.7 * res_prev:  # chord stalls: refresh the Jacobian
                        J = jac2(y)
                    res_prev = res
                    dy = np.linalg.solve(np.vstack([J, d]), -np.concatenate([g, [d @ y - rhs]]))
                    y = y + dy
                    if np.linalg.norm(dy) > 0.2:
                        break
                if not ok:
                    continue
                slope = float(y[-1])
                x0 = tr.x_of(y)
                r0 = tr.step(x0, slope)
                r1 = tr.step(r0.x, slope)
            except (_StepFailed, np.linalg.LinAlgError):
                continue
            if np.linalg.norm(r0.x - x0) < 1e-6:
                continue  # landed on the period-1 gait
            states = np.array([x0, r0.x])
            if kind == "upright" and not all(model.is_upright(s) for s in states):
                continue
            eig = _period2_multipliers(tr, states, slope)
            g2 = Period2Gait(slope=slope, states=states, periods=(r0.time, r1.time),
                             step_lengths=(r0.step_length, r1.step_length), eigenvalues=eig,
                             residual=float(np.linalg.norm(r1.x - x0)))
            side = "above" if slope > p.y[-1] else "below"
            return (g2,), (f"an unstable period-2 gait branches off {side} the flip (found at slope "
                           f"{slope:.6f} rad, periods {r0.time:.4f}/{r1.time:.4f} s, max |lambda| of "
                           f"S o S = {g2.max_abs_eigenvalue:.4g})" if not g2.stable else
                           f"a STABLE period-2 gait branches off {side} the flip (slope {slope:.6f} rad)")
    return (), f"no period-2 gait found near the flip ({tried} branch-switching starts)"


# ------------------------------------------------------------------------------------------------
# families of a model, and what they say
# ------------------------------------------------------------------------------------------------
def model_families(model: WalkerModel, slope_range: Sequence[float] | None = None, *,
                   gaits: Sequence[str] = ("long", "short"), starts: dict[str, np.ndarray] | None = None,
                   backend: str | None = None, **kwargs) -> dict[str, Family]:
    """Every family of ``model`` found by the gait scan at its reference slope, continued over
    ``slope_range``. ``starts`` maps a family name to a fixed-point guess at the reference slope
    (skipping the scan)."""
    from bipedlab.passive.analysis.gaits import scan_gaits

    s0 = model.reference_slope
    out: dict[str, Family] = {}
    scan = None
    for g in gaits:
        if g not in ("long", "short"):
            raise ParameterError("gait", g, "'long' or 'short'")
        if starts and g in starts:
            x0 = np.asarray(starts[g], dtype=float)
        else:
            if scan is None:
                scan = scan_gaits(model, s0, backend=backend)
            if not scan or (g == "short" and len(scan) < 2):
                continue
            x0 = (scan[-1] if g == "long" else scan[0]).state
        out[g] = continue_family(model, x0, slope_range, slope=s0, name=g, backend=backend, **kwargs)
    return out


@dataclass(frozen=True)
class FixedPoint:
    """A fixed point found by :func:`fixed_points`: ``state``, ``slope``, ``period`` (s),
    ``step_length`` (m) and ``upright`` (``model.is_upright``: False for e.g. a hanging torso)."""

    state: np.ndarray
    slope: float
    period: float
    step_length: float
    upright: bool


def fixed_points(model: WalkerModel, slope: float, seeds: np.ndarray | None = None, *,
                 backend: str | None = None) -> list[FixedPoint]:
    """Every distinct period-1 fixed point Newton reaches from ``seeds`` (default: the model's
    :meth:`~bipedlab.passive.models.base.WalkerModel.gait_seeds`), each labelled upright or not, by
    increasing period. Unlike :func:`~bipedlab.passive.analysis.gaits.scan_gaits`, non-upright ones are kept
    (labelled), so they can be reported and continued as ``kind = "hanging"`` families."""
    from bipedlab.errors import ConvergenceError
    from bipedlab.passive.analysis.gaits import newton_fixed_point

    slope = model.check_slope(slope)
    seeds = model.gait_seeds(slope) if seeds is None else np.atleast_2d(np.asarray(seeds, dtype=float))
    found: list[FixedPoint] = []
    for seed in seeds:
        try:
            x = newton_fixed_point(model, seed, slope, max_iter=25, backend=backend)
        except ConvergenceError:
            continue
        if any(np.linalg.norm(x - f.state) < 1e-6 for f in found):
            continue
        r = step_map(model, x, slope, backend=backend)
        if r.fell:
            continue
        found.append(FixedPoint(x, slope, r.time, r.step_length, bool(model.is_upright(x))))
    return sorted(found, key=lambda f: (not f.upright, f.period))


def flipped_seeds(model: WalkerModel, slope: float, coordinate: str, n: int = 64) -> np.ndarray:
    """The model's gait seeds with ``coordinate`` (a name in ``model.coordinate_names``, e.g. the
    torso walker's ``"th3"``) turned by pi: seeds for fixed points with that link hanging down."""
    if coordinate not in model.coordinate_names:
        raise ParameterError("coordinate", coordinate, f"one of {', '.join(model.coordinate_names)}")
    seeds = model.gait_seeds(slope, n).copy()
    seeds[:, model.coordinate_names.index(coordinate)] += math.pi
    return seeds


@dataclass(frozen=True)
class FamilySummary:
    """What a set of families says about the paper's claims (see :func:`summarize_families`)."""

    slope_range: tuple[float, float]
    families: tuple[dict[str, Any], ...]
    claims: dict[str, dict[str, Any]]
    text: str

    def to_dict(self) -> dict[str, Any]:
        return {"slope_range": list(self.slope_range), "families": list(self.families),
                "claims": self.claims, "text": self.text}


def summarize_families(families: dict[str, Family] | Sequence[Family],
                       trend_range: tuple[float, float] = (0.01, 0.15)) -> FamilySummary:
    """Check the paper's claims over the families' whole range and say where each family ends.

    Claims (paper 000): (1) two unstable period-1 families (upright), (2) no stable gait, (3) no
    multi-period gait (no flip with a period-2 branch), (4) over ``trend_range``: the long gait's
    period rises, the short gait's falls, step lengths rise and stay within 10 % of each other, the
    long one longer, and the long gait retracts its swing leg while the short one does not.
    """
    fams = list(families.values()) if isinstance(families, dict) else list(families)
    if not fams:
        raise ParameterError("families", "[]", "at least one family")
    upright = [f for f in fams if f.kind == "upright"]
    rows = []
    for f in fams:
        ext = f.slope_extent
        main = f.main_branch()
        rows.append({
            "name": f.name, "kind": f.kind, "slope_extent": list(ext),
            "main_branch_extent": [float(f.slope[main].min()), float(f.slope[main].max())],
            "n_points": len(f), "stable_points": int(np.sum(f.stable & f.upright)),
            "min_max_abs_eigenvalue": float(np.min(f.max_abs_eigenvalue)),
            "retraction_fraction": float(np.mean(f.retraction)),
            "bifurcations": [{"kind": b.kind, "slope": b.slope, "critical": [b.critical.real, b.critical.imag],
                              "period2": len(b.period2)} for b in f.bifurcations],
            "ends": [e.to_dict() for e in f.ends],
        })
    lo = min(f.slope_range[0] for f in fams)
    hi = max(f.slope_range[1] for f in fams)
    claims: dict[str, dict[str, Any]] = {}
    n_up = len(upright)
    all_unstable = all(not np.any(f.stable[f.upright]) for f in upright)
    claims["two_unstable_families"] = {
        "holds": n_up == 2 and all_unstable,
        "detail": f"{n_up} upright famil{'y' if n_up == 1 else 'ies'} followed; "
                  + ("every point unstable" if all_unstable else "some points stable")}
    stable_pts = [(f.name, float(s)) for f in upright for s, st in zip(f.slope[f.upright], f.stable[f.upright]) if st]
    claims["no_stable_gait"] = {
        "holds": not stable_pts,
        "detail": "no point has every eigenvalue inside the unit circle; smallest max |lambda| = "
                  + ", ".join(f"{f.name} {np.min(f.max_abs_eigenvalue):.4g}" for f in upright)
        if not stable_pts else f"stable points at {stable_pts[:5]}"}
    flips = [(f.name, b) for f in upright for b in f.bifurcations if b.kind == _FLIP]
    p2 = [(n, b, g) for n, b in flips for g in b.period2]
    if p2:
        detail = "; ".join(f"a period-2 gait branches off the {n} family's flip at {b.slope:.5f} rad "
                           f"({'stable' if g.stable else 'unstable'}, max |lambda| of S o S {g.max_abs_eigenvalue:.4g})"
                           for n, b, g in p2)
    elif flips:
        detail = f"{len(flips)} flip(s), but no period-2 gait was found near them"
    else:
        detail = "no eigenvalue crosses -1, so no period-doubling branch leaves these families"
    claims["no_multi_period_gait"] = {"holds": not p2, "detail": detail}
    claims["no_stable_multi_period_gait"] = {
        "holds": not any(g.stable for _, _, g in p2),
        "detail": "only period-2 gaits next to the flips were searched for (fixed points of S o S)"}
    by_name = {f.name: f for f in upright}
    trend: dict[str, Any] = {"holds": None, "detail": "needs the 'long' and 'short' families"}
    if "long" in by_name and "short" in by_name:
        a, b = trend_range
        L, S = by_name["long"], by_name["short"]
        if L.exists_at(a) and L.exists_at(b) and S.exists_at(a) and S.exists_at(b):
            grid = np.linspace(a, b, 15)
            pl, ps, ll, ls = (_interp(L, "period", grid), _interp(S, "period", grid),
                              _interp(L, "step_length", grid), _interp(S, "step_length", grid))
            checks = {
                "long_period_rises": bool(np.all(np.diff(pl) > 0)),
                "short_period_falls": bool(np.all(np.diff(ps) < 0)),
                "step_lengths_rise": bool(np.all(np.diff(ll) > 0) and np.all(np.diff(ls) > 0)),
                "long_step_longer": bool(np.all(ll > ls)),
                "step_lengths_within_10_percent": bool(np.all(np.abs(ll - ls) / ls < 0.10)),
            }
            trend = {"holds": all(checks.values()), "checks": checks,
                     "detail": f"over {a:g}..{b:g} rad: long period {pl[0]:.4f} -> {pl[-1]:.4f} s, short "
                               f"{ps[0]:.4f} -> {ps[-1]:.4f} s; steps long {ll[0]:.4f} -> {ll[-1]:.4f} m, "
                               f"short {ls[0]:.4f} -> {ls[-1]:.4f} m"}
        else:
            trend = {"holds": False, "detail": f"a family does not cover {a:g}..{b:g} rad"}
        iL, iS = L.main_branch(), S.main_branch()
        rl, rs = float(np.mean(L.retraction[iL])), float(np.mean(S.retraction[iS]))
        detail = (f"swing-leg retraction on {100 * rl:.0f} % of the long family's points "
                  f"({math.degrees(L.retraction_angle[iL].min()):.2f} to "
                  f"{math.degrees(L.retraction_angle[iL].max()):.1f} deg) and {100 * rs:.0f} % of the short "
                  f"family's (at most {math.degrees(S.retraction_angle[iS].max()):.2f} deg")
        if rs > 0:
            on = S.slope[iS][S.retraction[iS]]
            detail += f", above the 1 deg threshold for {on.min():.4f}..{on.max():.4f} rad"
        claims["retraction_long_only"] = {"holds": rl == 1.0 and rs == 0.0, "detail": detail + ")"}
    claims["trends"] = trend
    lines = [f"Gait families over {lo:g}..{hi:g} rad:"]
    for r in rows:
        lines.append(f"  {r['name'] or '(unnamed)'} ({r['kind']}): slopes {r['slope_extent'][0]:.4f}..."
                     f"{r['slope_extent'][1]:.4f} rad, {r['n_points']} points, max|lambda| >= "
                     f"{r['min_max_abs_eigenvalue']:.4g}")
        for b in r["bifurcations"]:
            lines.append(f"    {b['kind']} at slope {b['slope']:.5f} rad (lambda = {b['critical'][0]:.4f}"
                         f"{b['critical'][1]:+.4f}i)")
        for e in r["ends"]:
            lines.append(f"    ends going {e['direction']} at {e['slope']:.4f} rad: {e['reason']} - {e['detail']}")
    for k, c in claims.items():
        verdict = "holds" if c["holds"] else ("n/a" if c["holds"] is None else "does NOT hold")
        lines.append(f"  claim {k}: {verdict} ({c['detail']})")
    return FamilySummary(slope_range=(lo, hi), families=tuple(rows), claims=claims, text="\n".join(lines))


def _interp(f: Family, key: str, grid: np.ndarray) -> np.ndarray:
    idx = f.main_branch()
    return np.interp(grid, f.slope[idx], getattr(f, key)[idx])


__all__ = ["Bifurcation", "Family", "FamilyEnd", "FamilySummary", "Period2Gait", "continue_family",
           "find_period2", "follow", "FamilyPoint", "FixedPoint", "fixed_points", "flipped_seeds", "model_families", "summarize_families", "DEFAULT_SLOPE_RANGE",
           "default_slope_range"]
