"""One continuation engine for branches of periodic orbits, one bifurcation locator, one branch switch.

A period-``k`` orbit at slope ``gamma`` is a zero of ``G(z, gamma) = P^T (S^k(x) - x)`` with
``x = from_section(z, gamma)`` (``P`` the section basis, ``n = n_x - 1`` unknowns ``z``). The engine
(:func:`trace_curve`) follows the curve ``G = 0`` in ``y = (z, gamma)``:

* predictor: a step ``h`` along the unit tangent ``t`` (the null vector of ``dG/dy``);
* corrector, **pseudo-arclength** (the default): Newton on ``G = 0`` plus the hyperplane
  ``t . (y - y_pred) = 0``, so the curve is followed through folds where the slope turns back;
  **natural-parameter** (``method="natural"``): the hyperplane is ``gamma = gamma_pred`` instead, its
  special case that stops at the first fold;
* a corrector that lands more than :data:`JUMP_FRACTION` of the step from its predictor, or a tangent
  that turns by more than :data:`MAX_TURN`, has jumped to another branch: the step is halved.

``dG/dz = P^T (M - I) P`` is exact (``M = d S^k / dx``, the product of the one-step Jacobians from the
variational equations); only ``dG/dgamma`` is a central difference. The eigenvalues come with it: the
step map lands on the section, so in the basis ``(P, c)`` the full ``M`` is block triangular with
blocks ``P^T M P = I + dG/dz`` and ``0``.

Test functions, evaluated at every point, detect the codimension-one bifurcations:

* fold (turning point, a real eigenvalue through +1): the slope component of the tangent changes sign;
* branch point (an eigenvalue through +1 without a fold): ``det [dG; t^T]`` changes sign;
* flip (period doubling, a real eigenvalue through -1): ``det(I + P^T M P)`` changes sign;
* Neimark-Sacker (a complex pair through the unit circle): ``prod (|lambda|^2 - 1)`` over the complex
  pairs changes sign while the number of complex pairs stays the same.

Each is located by the Illinois (secant) method on the arclength (:func:`locate_bifurcation`) and
inserted into the branch in arclength order; at a flip :func:`period_doubled_orbit` switches to the
period-``2k`` branch born there.

On top of the engine: :func:`continue_family` (a whole family over a slope range, with its
bifurcations and ends), :func:`follow` (from one orbit to a target slope, stopping at a fold; what
sweeps, cascades and :func:`~bipedlab.passive.analysis.gaits.find_gait` use), and
:func:`summarize_families` (the statements of paper 000: two unstable families, no stable gait, no
multi-period gait, with where each family ends and why).

Only the model interface is used (section basis, step map, ``is_upright``), so any
:class:`~bipedlab.passive.models.base.WalkerModel` works unchanged. Fixed points whose torso hangs below
the hip (``model.is_upright`` false) are never mixed into an upright family: an upright family that
reaches one ends there (:attr:`EndReason.NOT_UPRIGHT`), and a family started from one is a
``kind = "hanging"`` family.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from enum import StrEnum
from typing import Any, Callable, Sequence

import numpy as np

from bipedlab.errors import GaitNotFoundError, ParameterError
from bipedlab.passive.analysis.orbits import (
    CollapsedOrbitError,
    PeriodicOrbit,
    analyze_orbit,
    check_period,
    newton_fixed_point,
    orbit_tol,
    periodic_orbit,
)
from bipedlab.passive.analysis.stepping import FD_STEP, linearized_step, step
from bipedlab.passive.models.base import WalkerModel

#: default slope range of a family, rad (from a near-level slope to a steep one), for a spec without
#: ``family_slopes``, fitted to the model by :func:`default_slope_range`
DEFAULT_SLOPE_RANGE = (0.005, 0.3)
#: tolerance on ``|G|`` (= ``|S^k(x) - x|`` on the section) at every accepted point
DEFAULT_TOL = 1e-10
#: the "Newton jumped" test: the corrector moved farther than this fraction of the step ...
JUMP_FRACTION = 0.5
#: ... or the tangent turned by more than this, rad (20 degrees)
MAX_TURN = 0.35
#: width of the final arclength bracket of a located bifurcation
LOCATE_TOL = 1e-9


def default_slope_range(model: WalkerModel) -> tuple[float, float]:
    """A family's default slope range: the spec's ``family_slopes``, else
    :data:`DEFAULT_SLOPE_RANGE` reaching the model's reference slope (where the gait scan starts
    the families) and inside its open slope range.

    Parameters
    ----------
    model : WalkerModel

    Returns
    -------
    (low, high) : tuple of float
        Slopes, rad, 1e-4 rad clear of the model's range ends (so differences in slope stay inside).
    """
    if model.spec.family_slopes is not None:
        return model.spec.family_slopes
    mlo, mhi = model.slope_range
    ref = model.reference_slope
    lo = max(min(DEFAULT_SLOPE_RANGE[0], ref), mlo + 1e-4)
    hi = min(max(DEFAULT_SLOPE_RANGE[1], ref), mhi - 1e-4)
    return lo, hi


class BifurcationKind(StrEnum):
    """Codimension-one bifurcations of a branch of periodic orbits.

    ``FOLD``: a real multiplier crosses +1 and the branch turns back in slope; ``BRANCH_POINT``: +1
    without a turn (another branch crosses); ``FLIP``: a real multiplier crosses -1 (period
    doubling); ``NEIMARK_SACKER``: a complex pair crosses the unit circle.
    """

    FOLD = "fold"
    BRANCH_POINT = "branch_point"
    FLIP = "flip"
    NEIMARK_SACKER = "neimark_sacker"


class EndReason(StrEnum):
    """Why a branch stopped.

    A :class:`FamilyEnd`, :class:`StepFailedError` and
    :class:`~bipedlab.passive.analysis.bifurcation.Branch` carry one; compare with the members, never
    with their text.
    """

    #: reached the end of the requested slope range (or the target slope)
    SLOPE_RANGE = "slope_range"
    #: the step map falls just beyond: the orbit stops existing
    FALL = "fall"
    #: the orbit's torso leaves the upright range
    NOT_UPRIGHT = "not_upright"
    #: no corrector converged even with the smallest step
    CORRECTOR_FAILED = "corrector_failed"
    #: the branch closed on its start point
    CLOSED_LOOP = "closed_loop"
    MAX_POINTS = "max_points"
    NOT_REQUESTED = "not_requested"
    #: the branch turned back at a fold before its target (:func:`follow`)
    FOLD = "fold"
    #: a period-k branch merged into one of a lower period
    COLLAPSED = "collapsed"
    #: the largest multiplier passed the caller's limit (a cascade's ``max_multiplier``)
    UNSTABLE = "unstable"


class StepFailedError(Exception):
    """A predictor-corrector step failed.

    Parameters
    ----------
    reason : EndReason
        Why (kept as :attr:`reason`); the engine halves its step, and ends the branch with this
        reason at the smallest step.
    detail : str
        In words (kept as :attr:`detail`).
    """

    def __init__(self, reason: EndReason, detail: str = ""):
        self.reason, self.detail = reason, detail
        super().__init__(f"{reason}: {detail}" if detail else str(reason))


class BranchEndError(GaitNotFoundError):
    """:func:`follow` did not reach its target: :attr:`end` says where and why.

    Parameters
    ----------
    message : str
    end : FamilyEnd
        The last slope reached (rad) and the :class:`EndReason`.
    """

    def __init__(self, message: str, end: "FamilyEnd"):
        self.end = end
        super().__init__(message)


# ------------------------------------------------------------------------------------------------
# results
# ------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Bifurcation:
    """A located bifurcation on a branch.

    Attributes
    ----------
    kind : BifurcationKind
    orbit : PeriodicOrbit
        The orbit at the located point (``slope``, ``state``, ``eigenvalues`` are its).
    critical : complex
        The eigenvalue that crosses (closest to +1, -1 or the unit circle).
    arclength : float
        Arclength coordinate along the branch (as :attr:`Family.arclength`).
    index : int
        Index of the point in the family's arrays (-1 when located outside a family).
    located : bool
        Whether the secant search converged (else the point is the best bracket end).
    bracket : (float, float)
        Slopes of the final bracket ends, rad.
    eigenvector : ndarray (n_x,) or None
        For a flip: the real unit eigenvector of ``orbit.jacobian`` for the multiplier -1.
    unstable_above : bool
        For a flip: the orbit is flip-unstable on the side of larger slopes.
    doubled : tuple of PeriodicOrbit
        The period-``2k`` orbit born at a flip, when searched for and found.
    note : str
        What the search for ``doubled`` found, in words.
    """

    kind: BifurcationKind
    orbit: PeriodicOrbit
    critical: complex
    arclength: float
    index: int
    located: bool
    bracket: tuple[float, float]
    eigenvector: np.ndarray | None = None
    unstable_above: bool = True
    doubled: tuple[PeriodicOrbit, ...] = ()
    note: str = ""

    @property
    def slope(self) -> float:
        """Slope of the located point, rad."""
        return self.orbit.slope

    @property
    def state(self) -> np.ndarray:
        """First state of the orbit at the located point."""
        return self.orbit.state

    @property
    def eigenvalues(self) -> np.ndarray:
        """The orbit's multipliers there, by decreasing modulus."""
        return self.orbit.eigenvalues

    @property
    def k(self) -> int:
        """Period of the branch the bifurcation is on."""
        return self.orbit.k

    def to_dict(self) -> dict[str, Any]:
        """Plain-JSON summary (``period``: the branch's ``k``).

        Returns
        -------
        dict
            ``kind``, ``period``, ``slope`` (rad) and ``slope_deg``, ``bracket`` (rad), ``state``,
            ``arclength``, ``index``, ``critical`` and ``eigenvalues`` as ``[re, im]`` pairs,
            ``located``, ``doubled`` (the period-doubled orbits born at a flip) and ``note``.
        """
        return {
            "kind": str(self.kind),
            "period": self.k,
            "slope": self.slope,
            "slope_deg": math.degrees(self.slope),
            "bracket": list(self.bracket),
            "state": self.state.tolist(),
            "arclength": self.arclength,
            "index": self.index,
            "critical": [float(self.critical.real), float(self.critical.imag)],
            "eigenvalues": [[float(e.real), float(e.imag)] for e in self.eigenvalues],
            "located": self.located,
            "doubled": [p.to_dict() for p in self.doubled],
            "note": self.note,
        }


@dataclass(frozen=True)
class FamilyEnd:
    """Where a continuation direction stopped, and why.

    ``direction``: ``"down"`` or ``"up"`` (the initial sense in slope from the start point);
    ``slope``: slope of the last point, rad; ``reason``: an :class:`EndReason`; ``detail``: in words
    (for a fall, the guard); ``folds``: folds passed on the way (the family turned back in slope).
    """

    direction: str
    slope: float
    reason: EndReason
    detail: str
    folds: int = 0

    def to_dict(self) -> dict[str, Any]:
        """Plain-JSON summary.

        Returns
        -------
        dict
            ``direction``, ``slope`` (rad), ``reason``, ``detail``, ``folds``.
        """
        return {
            "direction": self.direction,
            "slope": self.slope,
            "reason": str(self.reason),
            "detail": self.detail,
            "folds": self.folds,
        }


_ARRAYS = (
    "slope",
    "arclength",
    "state",
    "period",
    "step_length",
    "speed",
    "cost_of_transport",
    "eigenvalues",
    "max_abs_eigenvalue",
    "stable",
    "retraction",
    "retraction_angle",
    "retraction_duration",
    "upright",
    "branch",
    "labels",
    "residual",
)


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
        """The points of the segment holding the start point (between the first folds).

        Returns
        -------
        ndarray of int
            Their indices, in slope order.
        """
        idx = np.flatnonzero(self.branch == 0)
        return idx[np.argsort(self.slope[idx], kind="stable")]

    def exists_at(self, slope: float) -> bool:
        """Whether the main branch reaches a slope.

        Parameters
        ----------
        slope : float
            rad.

        Returns
        -------
        bool
            True when ``slope`` lies within the main branch's extent (1e-12 rad of slack).
        """
        s = self.slope[self.main_branch()]
        return bool(s.min() - 1e-12 <= slope <= s.max() + 1e-12)

    def state_at(self, slope: float) -> np.ndarray:
        """The main branch's state at a slope, interpolated (cubic in slope, from the 4 nearest points).

        A guess for :func:`~bipedlab.passive.analysis.orbits.newton_fixed_point`, not a gait.

        Parameters
        ----------
        slope : float
            rad, within the main branch's extent.

        Returns
        -------
        ndarray (n_x,)
            rad and rad/s.

        Raises
        ------
        ParameterError
            ``slope`` outside the main branch.
        """
        if not self.exists_at(slope):
            lo, hi = self.slope[self.main_branch()].min(), self.slope[self.main_branch()].max()
            raise ParameterError(
                "slope",
                slope,
                f"{lo:.4f} <= slope <= {hi:.4f} rad (the {self.name} family's extent)",
            )
        idx = self.main_branch()
        s, X = self.slope[idx], self.state[idx]
        near = np.argsort(np.abs(s - slope), kind="stable")[: min(4, len(s))]
        near.sort()
        if len(near) == 1:
            return X[near[0]].copy()
        coef = np.polyfit(s[near] - slope, X[near], len(near) - 1)
        return coef[-1].copy()

    def point(self, i: int) -> dict[str, Any]:
        """One point of the family as a plain dict.

        Parameters
        ----------
        i : int
            Index along the arclength.

        Returns
        -------
        dict
            ``slope`` (rad), ``state``, ``period`` (s), ``step_length`` (m), ``speed`` (m/s),
            ``cost_of_transport``, ``eigenvalues`` (``[re, im]`` pairs), ``max_abs_eigenvalue``,
            ``stable``, ``retraction``, ``retraction_angle`` (rad), ``retraction_duration`` (s),
            ``upright``, ``branch``, ``label``, ``arclength``.
        """
        return {
            "slope": float(self.slope[i]),
            "state": self.state[i].tolist(),
            "period": float(self.period[i]),
            "step_length": float(self.step_length[i]),
            "speed": float(self.speed[i]),
            "cost_of_transport": float(self.cost_of_transport[i]),
            "eigenvalues": [[float(e.real), float(e.imag)] for e in self.eigenvalues[i]],
            "max_abs_eigenvalue": float(self.max_abs_eigenvalue[i]),
            "stable": bool(self.stable[i]),
            "retraction": bool(self.retraction[i]),
            "retraction_angle": float(self.retraction_angle[i]),
            "retraction_duration": float(self.retraction_duration[i]),
            "upright": bool(self.upright[i]),
            "branch": int(self.branch[i]),
            "label": str(self.labels[i]),
            "arclength": float(self.arclength[i]),
        }

    def to_dict(self, points: bool = True) -> dict[str, Any]:
        """Plain-JSON summary of the family.

        Parameters
        ----------
        points : bool
            Include every point (:meth:`point`), default True.

        Returns
        -------
        dict
            ``model``, ``name``, ``kind``, ``slope_range`` and ``slope_extent`` (rad), ``n_points``,
            ``state_names``, ``bifurcations``, ``ends`` and (with ``points``) ``points``.
        """
        out = {
            "model": self.model,
            "name": self.name,
            "kind": self.kind,
            "slope_range": list(self.slope_range),
            "slope_extent": list(self.slope_extent),
            "n_points": len(self),
            "state_names": list(self.state_names),
            "bifurcations": [b.to_dict() for b in self.bifurcations],
            "ends": [e.to_dict() for e in self.ends],
        }
        if points:
            out["points"] = [self.point(i) for i in range(len(self))]
        return out


# ------------------------------------------------------------------------------------------------
# the engine
# ------------------------------------------------------------------------------------------------
@dataclass(eq=False)
class CurvePoint:
    """A point of a traced curve ``G(y) = 0``.

    ``y``: ``(z, slope)``; ``J``: ``dG/dy`` (n, n + 1); ``M``: the full ``d S^k / dx`` when the curve
    has one (else None); ``t``: unit tangent; ``eig_red``: eigenvalues of ``I + dG/dz``;
    ``residual``: ``|G|``; ``s``: arclength from the start; ``branch``: fold count from the start;
    ``label``: the bifurcation located here (None for a regular point); ``located``, ``bracket``
    (slopes, rad) and ``unstable_above`` describe a located point; ``orbit``: the analysed orbit.
    """

    y: np.ndarray
    J: np.ndarray
    M: np.ndarray | None
    t: np.ndarray
    eig_red: np.ndarray
    residual: float
    s: float = 0.0
    branch: int = 0
    label: BifurcationKind | None = None
    located: bool = True
    bracket: tuple[float, float] | None = None
    unstable_above: bool = True
    orbit: PeriodicOrbit | None = None


class ZeroCurve:
    """The curve ``G(y) = 0``, ``y`` in R^(n + 1), that :func:`trace_curve` follows.

    Subclasses give :meth:`G` (and may give an exact :meth:`jacobian` and an :meth:`accept` hook);
    the default Jacobian is central differences with step :data:`FD_STEP`.

    Parameters
    ----------
    n : int
        Number of equations (``y`` has ``n + 1`` components, the last one the slope, rad).
    tol : float
        ``|G|`` accepted by the corrector.
    """

    def __init__(self, n: int, tol: float = DEFAULT_TOL):
        self.n = n
        self.tol = tol

    def G(self, y: np.ndarray) -> np.ndarray:
        """The curve's equations.

        Parameters
        ----------
        y : ndarray (n + 1,)
            ``(z, slope)``, slope in rad.

        Returns
        -------
        ndarray (n,)
            ``G(y)``.

        Raises
        ------
        StepFailedError
            Where ``G`` is not defined (a fall, a slope out of range).
        """
        raise NotImplementedError

    def jacobian(self, y: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
        """The Jacobian of :meth:`G` (central differences with step :data:`FD_STEP` here).

        Parameters
        ----------
        y : ndarray (n + 1,)

        Returns
        -------
        (ndarray (n, n + 1), ndarray or None)
            ``dG/dy`` and the full monodromy ``d S^k / dx`` when the curve has one (None here).
        """
        J = np.empty((self.n, self.n + 1))
        for j in range(self.n + 1):
            e = np.zeros(self.n + 1)
            e[j] = FD_STEP
            J[:, j] = (self.G(y + e) - self.G(y - e)) / (2 * FD_STEP)
        return J, None

    def accept(self, pt: CurvePoint) -> EndReason | None:
        """Hook called on every accepted point.

        Parameters
        ----------
        pt : CurvePoint

        Returns
        -------
        EndReason or None
            A reason ends the curve there (the point is kept before it); None goes on.

        Raises
        ------
        StepFailedError
            To reject the point (the engine retries with a smaller step).
        """
        return None

    # -- shared numerics ---------------------------------------------------------------------------
    def correct(
        self, y_p: np.ndarray, row: np.ndarray, rhs: float, J: np.ndarray, max_iter: int = 10
    ) -> tuple[np.ndarray, float, int]:
        """Solve ``G(y) = 0, row . y = rhs`` from ``y_p``.

        Chord Newton with ``J``, refreshed whenever the residual falls too slowly to meet the
        tolerance in the iterations left.

        Parameters
        ----------
        y_p : ndarray (n + 1,)
            The predicted point.
        row, rhs : ndarray (n + 1,), float
            The extra equation: the pseudo-arclength condition ``t . (y - y_0) = ds``, or
            ``slope = const`` for a natural-parameter step.
        J : ndarray (n, n + 1)
            ``dG/dy`` near ``y_p``.
        max_iter : int
            Newton iterations at most (default 10).

        Returns
        -------
        (ndarray, float, int)
            ``(y, |G(y)|, iterations)``.

        Raises
        ------
        StepFailedError
            ``CORRECTOR_FAILED``: singular, diverging or not converged in ``max_iter``.
        """
        y = y_p.copy()
        g = self.G(y)
        res = float(np.linalg.norm(g))
        history = [res]
        if res < self.tol and abs(row @ y - rhs) < 1e-14:
            return y, res, 0
        for it in range(1, max_iter + 1):
            try:
                dy = np.linalg.solve(np.vstack([J, row]), -np.concatenate([g, [row @ y - rhs]]))
            except np.linalg.LinAlgError:
                raise StepFailedError(
                    EndReason.CORRECTOR_FAILED, "singular corrector matrix"
                ) from None
            y = y + dy
            g = self.G(y)
            new = float(np.linalg.norm(g))
            history.append(new)
            if new < self.tol:
                return y, new, it
            if not np.isfinite(new) or new > 1e3:
                raise StepFailedError(EndReason.CORRECTOR_FAILED, "corrector diverged")
            # A chord step shrinks |G| linearly, by the rate new / res: refresh the Jacobian
            # whenever that rate would not reach the tolerance in the iterations left (on a
            # strongly curved branch -- the simplest walker's period-4 orbits -- a Jacobian from
            # the bracket's end contracts by ~0.3 a step even after one refresh, too slow for 10)
            rate = new / res
            if it >= 2 and (rate >= 1.0 or new * rate ** (max_iter - it) > self.tol):
                J = self.jacobian(y)[0]
            res = new
        raise StepFailedError(
            EndReason.CORRECTOR_FAILED,
            "corrector did not converge (|G|: " + ", ".join(f"{r:.2g}" for r in history[-5:]) + ")",
        )

    def point(
        self,
        y: np.ndarray,
        residual: float,
        t_ref: np.ndarray | None,
        sign: float = 1.0,
        JM: tuple[np.ndarray, np.ndarray | None] | None = None,
    ) -> CurvePoint:
        """The curve point at ``y`` with its tangent and reduced eigenvalues.

        Parameters
        ----------
        y : ndarray (n + 1,)
            A solution of ``G(y) = 0``.
        residual : float
            ``|G(y)|``.
        t_ref : ndarray (n + 1,) or None
            The previous tangent: the new one is oriented along it.
        sign : float
            Without ``t_ref``: the tangent's sign in slope (+1: increasing slope).
        JM : (ndarray, ndarray or None), optional
            :meth:`jacobian` at ``y`` when already computed.

        Returns
        -------
        CurvePoint
        """
        J, M = self.jacobian(y) if JM is None else JM
        t = _null_vector(J)
        if t_ref is not None:
            t = t if t @ t_ref >= 0 else -t
        elif t[-1] * sign < 0:
            t = -t
        eig = np.linalg.eigvals(J[:, :-1] + np.eye(self.n))
        return CurvePoint(y=y, J=J, M=M, t=t, eig_red=eig, residual=residual)


def _null_vector(J: np.ndarray) -> np.ndarray:
    _, _, vt = np.linalg.svd(J)
    v = vt[-1]
    return v / np.linalg.norm(v)


def _complex_pairs(eig: np.ndarray, tol: float = 1e-7) -> list[complex]:
    return [e for e in eig if e.imag > tol]


def _tests(pt: CurvePoint) -> dict[BifurcationKind, float]:
    """The bifurcation test functions at a point (nan where undefined)."""
    eig = pt.eig_red
    pairs = _complex_pairs(eig)
    return {
        BifurcationKind.FOLD: float(pt.t[-1]),
        BifurcationKind.BRANCH_POINT: float(np.linalg.det(np.vstack([pt.J, pt.t]))),
        BifurcationKind.FLIP: float(np.real(np.prod(eig + 1.0))),
        BifurcationKind.NEIMARK_SACKER: float(np.prod([abs(e) ** 2 - 1.0 for e in pairs]))
        if pairs
        else float("nan"),
    }


def _bracketed(a: CurvePoint, b: CurvePoint, ta: dict, tb: dict) -> list[BifurcationKind]:
    found = [
        k
        for k in (BifurcationKind.FOLD, BifurcationKind.BRANCH_POINT, BifurcationKind.FLIP)
        if np.isfinite(ta[k]) and np.isfinite(tb[k]) and ta[k] * tb[k] < 0
    ]
    ns = BifurcationKind.NEIMARK_SACKER
    if (
        len(_complex_pairs(a.eig_red)) == len(_complex_pairs(b.eig_red)) > 0
        and np.isfinite(ta[ns])
        and np.isfinite(tb[ns])
        and ta[ns] * tb[ns] < 0
    ):
        found.append(ns)
    if BifurcationKind.FOLD in found and BifurcationKind.BRANCH_POINT in found:
        found.remove(BifurcationKind.BRANCH_POINT)  # a fold flips the sign of t[-1] only
    return found


def _critical(kind: BifurcationKind, eig: np.ndarray) -> complex:
    eig = np.asarray(eig, dtype=complex)
    if kind in (BifurcationKind.FOLD, BifurcationKind.BRANCH_POINT):
        return complex(eig[np.argmin(np.abs(eig - 1.0))])
    if kind == BifurcationKind.FLIP:
        return complex(eig[np.argmin(np.abs(eig + 1.0))])
    pairs = _complex_pairs(eig) or list(eig)
    return complex(pairs[int(np.argmin([abs(abs(e) - 1.0) for e in pairs]))])


def trace_curve(
    curve: ZeroCurve,
    start: CurvePoint,
    lo: float,
    hi: float,
    *,
    direction: str = "up",
    method: str = "arclength",
    max_slope_step: float = 0.005,
    max_step: float = 0.25,
    initial_step: float = 0.02,
    min_step: float = 1e-5,
    max_points: int = 400,
    locate: bool = True,
    stop_at_fold: bool = False,
    progress: Callable[[str, float, int], None] | None = None,
) -> tuple[list[CurvePoint], FamilyEnd]:
    """Follow ``curve`` from ``start`` (excluded from the result) in the sense of its tangent.

    Parameters
    ----------
    curve : ZeroCurve
    start : CurvePoint
        A point on the curve (:meth:`ZeroCurve.point`), its tangent pointing the way to go.
    lo, hi : float
        Slope range, rad: the curve ends exactly on the bound it reaches.
    direction : {"down", "up"}
        Label of the ends (the initial sense in slope).
    method : {"arclength", "natural"}
        Pseudo-arclength or natural-parameter corrector (see the module docstring).
    max_slope_step : float
        Largest slope change between points, rad.
    max_step, initial_step, min_step : float
        Arclength steps (in the units of ``y``): cap, first, smallest before giving up.
    max_points : int
    locate : bool
        Locate the detected bifurcations (:func:`locate_on_curve`) and insert them in arclength order.
    stop_at_fold : bool
        End at the first fold (:attr:`EndReason.FOLD`) instead of following the curve round it.
    progress : callable(direction, slope, n_points), optional

    Returns
    -------
    points : list of CurvePoint
        In arclength order; located bifurcations are labelled.
    end : FamilyEnd
    """
    if method not in ("arclength", "natural"):
        raise ParameterError("method", method, "'arclength' or 'natural'")
    e_slope = np.zeros(curve.n + 1)
    e_slope[-1] = 1.0
    out: list[CurvePoint] = []
    prev, tests_prev = start, _tests(start)
    h = initial_step
    folds = branch = 0
    s_total = 0.0
    last_fail = (EndReason.CORRECTOR_FAILED, "")

    def end(reason: EndReason, slope: float, detail: str) -> tuple[list[CurvePoint], FamilyEnd]:
        return out, FamilyEnd(direction, float(slope), reason, detail, folds)

    while True:
        if len(out) >= max_points:
            return end(EndReason.MAX_POINTS, prev.y[-1], f"stopped after {max_points} points")
        ts = prev.t[-1]
        if (ts > 0 and prev.y[-1] >= hi - 1e-14) or (ts < 0 and prev.y[-1] <= lo + 1e-14):
            return end(
                EndReason.SLOPE_RANGE,
                prev.y[-1],
                f"reached the end of the range at {prev.y[-1]:g} rad",
            )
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
            if at_bound is None:
                row, rhs = (
                    (prev.t, float(prev.t @ y_pred))
                    if method == "arclength"
                    else (e_slope, y_pred[-1])
                )
                y, res, its = curve.correct(y_pred, row, rhs, prev.J)
                if y[-1] > hi or y[-1] < lo:  # the corrector crossed the range end: land on it
                    at_bound = hi if y[-1] > hi else lo
            if at_bound is not None:
                y, res, its = curve.correct(y_pred, e_slope, at_bound, prev.J)
            dist = float(np.linalg.norm(y - y_pred))
            if dist > JUMP_FRACTION * max(h_try, 1e-6) + 1e-9:
                raise StepFailedError(
                    EndReason.CORRECTOR_FAILED,
                    f"the corrector jumped {dist:.3g} for a step of {h_try:.3g}",
                )
            pt = curve.point(y, res, prev.t)
            if method == "natural" and pt.t[-1] * prev.t[-1] < 0:
                # at fixed slope the corrector can only have crossed onto the other branch
                raise StepFailedError(
                    EndReason.CORRECTOR_FAILED,
                    "natural-parameter stepping does not pass a fold (the slope turned back)",
                )
            if float(pt.t @ prev.t) < math.cos(MAX_TURN):
                raise StepFailedError(
                    EndReason.CORRECTOR_FAILED,
                    f"the tangent turned by more than {math.degrees(MAX_TURN):.0f} degrees",
                )
            stop = curve.accept(pt)
        except StepFailedError as exc:
            last_fail = (exc.reason, exc.detail)
            h = h_try / 2
            if h < min_step:
                return end(last_fail[0], prev.y[-1], last_fail[1])
            continue
        pt.s = s_total + float(np.linalg.norm(pt.y - prev.y))
        tests = _tests(pt)
        fold = tests[BifurcationKind.FOLD] * tests_prev[BifurcationKind.FOLD] < 0
        if fold and stop_at_fold:
            folds += 1
            return end(
                EndReason.FOLD,
                prev.y[-1],
                f"the branch turns back at a fold between slopes "
                f"{prev.y[-1]:.5f} and {pt.y[-1]:.5f} rad",
            )
        if fold:
            folds += 1
            branch += 1
        pt.branch = branch
        if stop is not None:
            return end(stop, prev.y[-1], f"beyond slope {prev.y[-1]:.4f} rad")
        for kind in _bracketed(prev, pt, tests_prev, tests):
            bp = (
                locate_on_curve(curve, prev, pt, kind)
                if locate
                else CurvePoint(
                    y=pt.y,
                    J=pt.J,
                    M=pt.M,
                    t=pt.t,
                    eig_red=pt.eig_red,
                    residual=pt.residual,
                    located=False,
                    bracket=(float(prev.y[-1]), float(pt.y[-1])),
                    orbit=pt.orbit,
                )
            )
            bp.s = s_total + float(np.linalg.norm(bp.y - prev.y))
            bp.label = kind
            bp.branch = branch if kind != BifurcationKind.FOLD else branch - 1
            out.append(bp)
        out.sort(key=lambda p: p.s)  # located points come before the bracket end that found them
        out.append(pt)
        s_total = pt.s
        prev, tests_prev = pt, tests
        if progress is not None:
            progress(direction, float(pt.y[-1]), len(out))
        if at_bound is not None:
            return end(
                EndReason.SLOPE_RANGE,
                at_bound,
                f"reached the end of the range at {at_bound:g} rad"
                + (f" after {folds} fold(s)" if folds else ""),
            )
        if folds and np.linalg.norm(pt.y - start.y) < 0.5 * h_try and len(out) > 3:
            return end(EndReason.CLOSED_LOOP, pt.y[-1], "the branch closed on its start point")
        h = min(max_step, h_try * (1.5 if its <= 3 else (1.0 if its <= 5 else 0.6)))


def locate_on_curve(
    curve: ZeroCurve,
    a: CurvePoint,
    b: CurvePoint,
    kind: BifurcationKind,
    *,
    tol: float = LOCATE_TOL,
    max_evals: int = 40,
) -> CurvePoint:
    """The zero of test function ``kind`` between the points ``a`` and ``b`` of ``curve``.

    Illinois (modified regula falsi) between the two ends of the bracket: each trial point lies on
    the secant through them and is corrected onto the curve on the hyperplane normal to that
    secant (chord Jacobian: the nearer end's), until the ends are closer than ``tol`` (units of
    ``y``). The secant stays near a curved branch where the tangent line of one end leaves it (a
    period-4 branch of the compass gait falls there); a trial whose correction fails is tried
    again at the secant's midpoint.

    Parameters
    ----------
    curve : ZeroCurve
    a, b : CurvePoint
        Consecutive points whose test functions ``kind`` differ in sign.
    kind : BifurcationKind
    tol : float
    max_evals : int

    Returns
    -------
    CurvePoint
        ``located`` True when the bracket closed to ``tol``; ``bracket`` the final end slopes (rad).
    """
    fa, fb = _tests(a)[kind], _tests(b)[kind]
    pa, pb = a, b
    best = b
    side = 0
    width = float(np.linalg.norm(b.y - a.y))
    for _ in range(max_evals):
        if width < tol:
            break
        d = (pb.y - pa.y) / width
        w = fa / (fa - fb) if fb != fa else 0.5
        pt = None
        for frac in dict.fromkeys((w if 0.0 < w < 1.0 else 0.5, 0.5)):
            y_p = pa.y + frac * width * d
            try:
                y, res, _ = curve.correct(y_p, d, float(d @ y_p), (pa if frac < 0.5 else pb).J)
                pt = curve.point(y, res, a.t)
                curve.accept(pt)
                break
            except StepFailedError:
                pt = None
        if pt is None:
            break
        fm = _tests(pt)[kind]
        best = pt
        if fm == 0.0:
            pa = pb = pt
            width = 0.0
            break
        if fm * fb < 0:
            pa, fa = pb, fb
            side = 0
        else:
            fa = fa / 2 if side == -1 else fa
            side = -1
        pb, fb = pt, fm
        width = float(np.linalg.norm(pb.y - pa.y))
    lo_s, hi_s = sorted((float(pa.y[-1]), float(pb.y[-1])))
    f_hi = fa if pa.y[-1] > pb.y[-1] else fb
    best.located = width < max(tol, 1e-6)
    best.bracket = (lo_s, hi_s)
    best.unstable_above = bool(f_hi < 0)
    return best


# ------------------------------------------------------------------------------------------------
# the walker's curves
# ------------------------------------------------------------------------------------------------
class OrbitCurve(ZeroCurve):
    """The branch of period-``k`` orbits of a walker: ``G(z, slope) = P^T (S^k(x) - x)``.

    Parameters
    ----------
    model : WalkerModel
    k : int
        Steps per period.
    tol : float
        ``|G|`` accepted.
    backend : str, optional
    kind : {"upright", "hanging", None}
        An ``"upright"`` branch ends where the orbit stops being upright; None: no check.
    """

    def __init__(
        self,
        model: WalkerModel,
        k: int = 1,
        tol: float = DEFAULT_TOL,
        backend: str | None = None,
        kind: str | None = None,
    ):
        self.model, self.k, self.backend, self.kind = model, check_period(k), backend, kind
        self.P = model.section_basis()
        super().__init__(self.P.shape[1], tol)

    def x_of(self, y: np.ndarray) -> np.ndarray:
        """The state with section coordinates ``y[:-1]`` at slope ``y[-1]``.

        Parameters
        ----------
        y : ndarray (n + 1,)

        Returns
        -------
        ndarray (n_x,)
            On the Poincare section, rad and rad/s.
        """
        return self.model.from_section(y[:-1], float(y[-1]))

    def y_of(self, x: np.ndarray, slope: float) -> np.ndarray:
        """The curve coordinates of a state.

        Parameters
        ----------
        x : ndarray (n_x,)
            On the section at ``slope``.
        slope : float
            rad.

        Returns
        -------
        ndarray (n + 1,)
            ``(z, slope)``.
        """
        return np.concatenate([self.model.to_section(x, slope), [slope]])

    def _check_slope(self, slope: float) -> None:
        lo, hi = self.model.slope_range
        if not lo < slope < hi:
            raise StepFailedError(
                EndReason.SLOPE_RANGE, f"slope {slope:.6g} rad outside the model's {lo}..{hi} rad"
            )

    def G(self, y: np.ndarray) -> np.ndarray:
        """``P^T (S^k(x) - x)`` with ``x`` the state of ``y``.

        Parameters
        ----------
        y : ndarray (n + 1,)

        Returns
        -------
        ndarray (n,)

        Raises
        ------
        StepFailedError
            ``SLOPE_RANGE`` outside the model's slopes, ``FALL`` when a step falls.
        """
        slope = float(y[-1])
        self._check_slope(slope)
        x = xk = self.x_of(y)
        try:
            for _ in range(self.k):
                xk = step(self.model, xk, slope, backend=self.backend).x
        except GaitNotFoundError as exc:
            raise StepFailedError(EndReason.FALL, str(exc)) from None
        return self.P.T @ (xk - x)

    def jacobian(self, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``dG/dz = P^T (M - I) P`` exact, ``dG/dslope`` by central differences; and ``M``.

        Parameters
        ----------
        y : ndarray (n + 1,)

        Returns
        -------
        (ndarray (n, n + 1), ndarray (n_x, n_x))
            ``dG/dy`` and the monodromy ``M = d S^k / dx`` from the variational equations.

        Raises
        ------
        StepFailedError
            As :meth:`G`.
        """
        slope = float(y[-1])
        self._check_slope(slope)
        xk = self.x_of(y)
        M = np.eye(self.model.n_x)
        try:
            for _ in range(self.k):
                xk, A, _ = linearized_step(self.model, xk, slope, backend=self.backend)
                M = A @ M
        except GaitNotFoundError as exc:
            raise StepFailedError(EndReason.FALL, str(exc)) from None
        e = np.zeros(self.n + 1)
        e[-1] = FD_STEP
        g_slope = (self.G(y + e) - self.G(y - e)) / (2 * FD_STEP)
        J = np.hstack([self.P.T @ (M - np.eye(self.model.n_x)) @ self.P, g_slope[:, None]])
        return J, M

    def analyze(self, pt: CurvePoint) -> PeriodicOrbit:
        """The orbit at a curve point (cached on it).

        Parameters
        ----------
        pt : CurvePoint

        Returns
        -------
        PeriodicOrbit

        Raises
        ------
        StepFailedError
            ``COLLAPSED`` when the orbit has a lower period, ``FALL`` when it falls.
        """
        if pt.orbit is None:
            try:
                pt.orbit = analyze_orbit(
                    self.model,
                    self.x_of(pt.y),
                    float(pt.y[-1]),
                    self.k,
                    backend=self.backend,
                    monodromy=pt.M,
                )
            except CollapsedOrbitError as exc:
                raise StepFailedError(EndReason.COLLAPSED, str(exc)) from None
            except GaitNotFoundError as exc:
                raise StepFailedError(EndReason.FALL, str(exc)) from None
        return pt.orbit

    def accept(self, pt: CurvePoint) -> EndReason | None:
        """End an ``"upright"`` branch where its orbit stops being upright.

        Parameters
        ----------
        pt : CurvePoint

        Returns
        -------
        EndReason or None
            ``NOT_UPRIGHT``, or None to go on.
        """
        if not self.analyze(pt).upright and self.kind == "upright":
            return EndReason.NOT_UPRIGHT
        return None

    def start(self, x: np.ndarray, slope: float, sign: float = 1.0) -> CurvePoint:
        """The point of the branch through (a guess ``x`` of) an orbit at ``slope``.

        Corrected at fixed slope; its tangent points toward ``sign`` in slope.

        Parameters
        ----------
        x : ndarray (n_x,)
            A guess of an orbit's first state, rad and rad/s.
        slope : float
            rad.
        sign : float
            +1: the tangent points to increasing slope, -1: decreasing.

        Returns
        -------
        CurvePoint

        Raises
        ------
        GaitNotFoundError
            When no orbit is near ``x``.
        """
        y = self.y_of(self.model.check_state(x, "start"), slope)
        row = np.zeros(self.n + 1)
        row[-1] = 1.0
        try:
            JM = self.jacobian(y)
            y, res, its = self.correct(y, row, slope, JM[0], max_iter=15)
            pt = self.point(y, res, None, sign, JM=self.jacobian(y) if its else JM)
            self.analyze(pt)
        except StepFailedError as exc:
            raise GaitNotFoundError(
                f"no period-{self.k} orbit near the given state at slope {slope:g} rad ({exc})"
            ) from None
        return pt


def _bifurcation(curve: OrbitCurve, pt: CurvePoint, index: int, arclength: float) -> Bifurcation:
    orbit = curve.analyze(pt)
    kind = pt.label
    assert kind is not None
    vec = None
    if kind == BifurcationKind.FLIP:
        w, V = np.linalg.eig(orbit.jacobian)
        i = int(np.argmin(np.abs(w + 1.0)))
        vec = np.real(V[:, i]) / np.linalg.norm(np.real(V[:, i]))
    return Bifurcation(
        kind=kind,
        orbit=orbit,
        critical=_critical(kind, orbit.eigenvalues),
        arclength=arclength,
        index=index,
        located=pt.located,
        bracket=pt.bracket or (orbit.slope, orbit.slope),
        eigenvector=vec,
        unstable_above=pt.unstable_above,
    )


def locate_bifurcation(
    model: WalkerModel,
    a: PeriodicOrbit,
    b: PeriodicOrbit,
    kind: BifurcationKind = BifurcationKind.FLIP,
    *,
    tol: float = LOCATE_TOL,
    backend: str | None = None,
) -> Bifurcation:
    """The bifurcation ``kind`` between two orbits of one branch (:func:`locate_on_curve`).

    Parameters
    ----------
    model : WalkerModel
    a, b : PeriodicOrbit
        Orbits of one period-``k`` branch at nearby slopes whose test functions differ in sign.
    kind : BifurcationKind
    tol : float
        Final bracket width (arclength, about rad of slope).
    backend : str, optional

    Returns
    -------
    Bifurcation
    """
    if a.k != b.k:
        raise ParameterError("b", b.k, f"an orbit of period {a.k}")
    if a.slope > b.slope:
        a, b = b, a
    curve = OrbitCurve(model, a.k, backend=backend)
    pa = curve.point(curve.y_of(a.state, a.slope), a.residual, None, +1.0)
    pb = curve.point(curve.y_of(b.state, b.slope), b.residual, pa.t)
    pa.orbit, pb.orbit = a, b
    if not _tests(pa)[kind] * _tests(pb)[kind] < 0:
        raise ParameterError(
            "orbits", (a.slope, b.slope), f"two orbits whose {kind} tests differ in sign"
        )
    pt = locate_on_curve(curve, pa, pb, kind, tol=tol)
    pt.label = kind
    return _bifurcation(curve, pt, -1, float(np.linalg.norm(pt.y - pa.y)))


#: near its flip the period-2k orbit's critical multiplier is close to +1 and the others are about
#: the period-k ones squared: a candidate with a multiplier above this factor times that is another orbit
BORN_MULTIPLIER_MAX = 3.0


def period_doubled_orbit(
    model: WalkerModel,
    flip: Bifurcation,
    *,
    offsets: Sequence[float] = (1e-4, 3e-4, 1e-3),
    amplitudes: Sequence[float] = (1e-2, 3e-3, 3e-2, 1e-3),
    tol: float | None = None,
    backend: str | None = None,
) -> PeriodicOrbit:
    """The period-``2k`` orbit born at the flip ``flip`` (branch switching), found a little past it.

    Tries slopes ``flip.slope +/- offset`` (past the flip first: a supercritical flip's new orbit is on
    the side where the period-``k`` orbit is unstable) and guesses ``x* + a v`` (``v`` the critical
    eigenvector, ``x*`` the period-``k`` orbit there) with Newton on ``S^{2k}``; then a short walk
    from ``x* + 1e-3 v`` (a supercritical flip's new orbit attracts).

    Parameters
    ----------
    model : WalkerModel
    flip : Bifurcation
        A located flip (kind ``FLIP``).
    offsets : sequence of float
        Slope offsets from the flip, rad.
    amplitudes : sequence of float
        Multiples of ``v`` added to ``x*``, state units.
    tol : float, optional
        Residual of the period-``2k`` orbit (default :func:`~bipedlab.passive.analysis.orbits.orbit_tol`).
    backend : str, optional

    Returns
    -------
    PeriodicOrbit

    Raises
    ------
    GaitNotFoundError
        When no period-``2k`` orbit born at the flip is found.
    """
    if flip.kind != BifurcationKind.FLIP or flip.eigenvector is None:
        raise ParameterError("flip", str(flip.kind), "a located flip")
    k = flip.k
    o = flip.orbit
    past = 1.0 if flip.unstable_above else -1.0
    bound = BORN_MULTIPLIER_MAX * max(1.0, o.max_abs_eigenvalue) ** 2
    last = ""
    for direction in (past, -past):
        for ds in offsets:
            try:
                s = model.check_slope(flip.slope + direction * ds)
                base = newton_fixed_point(model, o.state, s, period=k, backend=backend)
            except (GaitNotFoundError, ParameterError) as exc:
                last = str(exc)
                continue
            for amp in amplitudes:
                for sign in (1.0, -1.0):
                    try:
                        orbit = periodic_orbit(
                            model,
                            base + sign * amp * flip.eigenvector,
                            s,
                            2 * k,
                            tol=tol,
                            backend=backend,
                        )
                    except GaitNotFoundError as exc:
                        last = str(exc)
                        continue
                    # the orbit born at the flip has a multiplier near +1 and stays near x*:
                    # Newton from a large amplitude can land on an unrelated period-2k orbit
                    if (
                        orbit.max_abs_eigenvalue < bound
                        and np.linalg.norm(orbit.state - base) < 10 * amp
                    ):
                        return orbit
                    last = (
                        f"Newton from amplitude {amp:g} found a period-{2 * k} orbit that was not "
                        f"born at the flip (max |multiplier| {orbit.max_abs_eigenvalue:.3g})"
                    )
            try:
                x = base + 1e-3 * flip.eigenvector
                for _ in range(400 * k):
                    x = step(model, x, s, backend=backend).x
                return periodic_orbit(model, x, s, 2 * k, tol=tol, backend=backend)
            except GaitNotFoundError as exc:
                last = str(exc)
    raise GaitNotFoundError(
        f"no period-{2 * k} gait found near the flip at slope {flip.slope:.7f} ({last})"
    )


def _doubling_note(flip: Bifurcation, g2: PeriodicOrbit) -> str:
    side = "above" if g2.slope > flip.slope else "below"
    if g2.stable:
        return (
            f"a STABLE period-{g2.k} gait branches off {side} the flip (slope {g2.slope:.6f} rad)"
        )
    return (
        f"an unstable period-{g2.k} gait branches off {side} the flip (found at slope {g2.slope:.6f} "
        f"rad, periods {'/'.join(f'{t:.4f}' for t in g2.times)} s, max |lambda| of S^{g2.k} = "
        f"{g2.max_abs_eigenvalue:.4g})"
    )


# ------------------------------------------------------------------------------------------------
# families and single orbits along a branch
# ------------------------------------------------------------------------------------------------
def continue_family(
    model: WalkerModel,
    start: PeriodicOrbit | np.ndarray,
    slope_range: Sequence[float] | None = None,
    *,
    slope: float | None = None,
    name: str | None = None,
    method: str = "arclength",
    max_slope_step: float = 0.005,
    max_step: float = 0.25,
    initial_step: float = 0.02,
    min_step: float = 1e-5,
    max_points: int = 400,
    tol: float = DEFAULT_TOL,
    locate: bool = True,
    doubling: bool = True,
    directions: Sequence[str] = ("down", "up"),
    backend: str | None = None,
    progress: Callable[[str, float, int], None] | None = None,
) -> Family:
    """Follow the period-1 family through ``start`` over ``slope_range``.

    Parameters
    ----------
    model : WalkerModel
    start : PeriodicOrbit or ndarray (n_x,)
        A gait (or a guess of one: it is corrected first). With an array, give ``slope``.
    slope_range : (low, high), rad
        Continue down to ``low`` and up to ``high`` (default :func:`default_slope_range`), or until
        the family ends. A family that turns back at a fold is followed on until it leaves the range.
    slope : float, rad
        The slope of an array ``start``.
    name : str
        Family name (default: ``start.family`` of an orbit, else ``""``).
    method : {"arclength", "natural"}
        Pseudo-arclength (through folds) or natural-parameter (ends at a fold) correction.
    max_slope_step : float, rad
        Largest slope change between points (the arclength step is also capped at ``max_step``).
    max_step, initial_step, min_step : float
        Arclength steps (units of ``(z, slope)``).
    max_points : int
        Per direction.
    tol : float
        ``|S(x) - x|`` at every point.
    locate : bool
        Locate the detected bifurcations and add them as points.
    doubling : bool
        Search for the period-2 gait born at every flip (:func:`period_doubled_orbit`).
    directions : subset of ("down", "up")
        Which way(s) to go from the start.
    backend : str, optional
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
    if isinstance(start, PeriodicOrbit):
        s0, x0 = start.slope, start.state
        name = start.family if name is None else name
    else:
        if slope is None:
            raise ParameterError(
                "slope", None, "the start state's slope (rad) when start is a state"
            )
        s0, x0 = float(slope), model.check_state(start, "start")
    name = name or ""
    model.check_slope(s0)
    if not lo <= s0 <= hi:
        raise ParameterError("start slope", s0, f"{lo} <= slope <= {hi} rad (the requested range)")
    curve = OrbitCurve(model, 1, tol, backend)
    p0 = curve.start(x0, s0)
    curve.kind = kind = "upright" if p0.orbit.upright else "hanging"
    opts = dict(
        method=method,
        max_slope_step=max_slope_step,
        max_step=max_step,
        initial_step=initial_step,
        min_step=min_step,
        max_points=max_points,
        locate=locate,
        progress=progress,
    )
    legs: dict[str, tuple[list[CurvePoint], FamilyEnd]] = {}
    for d in ("down", "up"):
        if d not in directions:
            legs[d] = ([], FamilyEnd(d, s0, EndReason.NOT_REQUESTED, "direction not requested"))
            continue
        sign = -1.0 if d == "down" else 1.0
        first = CurvePoint(
            y=p0.y,
            J=p0.J,
            M=p0.M,
            t=p0.t * (1.0 if p0.t[-1] * sign > 0 else -1.0),
            eig_red=p0.eig_red,
            residual=p0.residual,
            orbit=p0.orbit,
        )
        pts, end = trace_curve(curve, first, lo, hi, direction=d, **opts)
        legs[d] = (pts, _explain_end(curve, pts[-1] if pts else first, end))
    down, end_down = legs["down"]
    up, end_up = legs["up"]
    for p in down:  # the down leg runs backwards along the family
        p.s, p.branch = -p.s, -p.branch
    pts = list(reversed(down)) + [p0] + up
    base = pts[0].s
    orbits = [curve.analyze(p) for p in pts]
    bifs: list[Bifurcation] = []
    for i, p in enumerate(pts):
        if p.label is None:
            continue
        b = _bifurcation(curve, p, i, p.s - base)
        if p.label == BifurcationKind.FLIP and doubling:
            try:
                g2 = period_doubled_orbit(model, b, backend=backend)
                if kind == "upright" and not g2.upright:
                    raise GaitNotFoundError("the period-2 gait found is not upright")
                b = replace(b, doubled=(g2,), note=_doubling_note(b, g2))
            except GaitNotFoundError as exc:
                b = replace(b, note=f"no period-2 gait found near the flip ({exc})")
        bifs.append(b)
    labels = [str(p.label) if p.label is not None else "" for p in pts]
    labels[len(down)] = "start"
    if len(pts) > 1:
        labels[0] = labels[0] or "end"
        labels[-1] = labels[-1] or "end"
    return Family(
        model=model.name,
        name=name,
        kind=kind,
        slope_range=(lo, hi),
        slope=np.array([o.slope for o in orbits]),
        arclength=np.array([p.s - base for p in pts]),
        state=np.array([o.state for o in orbits]),
        period=np.array([o.period for o in orbits]),
        step_length=np.array([o.step_length for o in orbits]),
        speed=np.array([o.speed for o in orbits]),
        cost_of_transport=np.array([o.cost_of_transport for o in orbits]),
        eigenvalues=np.array([o.eigenvalues for o in orbits]),
        max_abs_eigenvalue=np.array([o.max_abs_eigenvalue for o in orbits]),
        stable=np.array([o.stable for o in orbits], dtype=bool),
        retraction=np.array([o.retraction.present for o in orbits], dtype=bool),
        retraction_angle=np.array([o.retraction.angle for o in orbits]),
        retraction_duration=np.array([o.retraction.duration for o in orbits]),
        upright=np.array([o.upright for o in orbits], dtype=bool),
        branch=np.array([p.branch for p in pts]),
        labels=np.array(labels, dtype=object),
        residual=np.array([o.residual for o in orbits]),
        bifurcations=tuple(bifs),
        ends=(end_down, end_up),
        state_names=tuple(model.state_names),
    )


def _explain_end(curve: OrbitCurve, last: CurvePoint, end: FamilyEnd) -> FamilyEnd:
    """``end`` with its detail in words: where the family stops and what its last point looks like."""
    if end.reason in (EndReason.SLOPE_RANGE, EndReason.MAX_POINTS, EndReason.CLOSED_LOOP):
        return end
    o = curve.analyze(last)
    slope = o.slope
    if end.reason == EndReason.FALL:
        text = f"the gait stops existing beyond slope {slope:.4f} rad: nearby states fall ({end.detail})"
    elif end.reason == EndReason.NOT_UPRIGHT:
        text = f"the fixed point's torso leaves the upright range beyond slope {slope:.4f} rad"
    else:
        text = f"no fixed point found beyond slope {slope:.4f} rad ({end.reason}: {end.detail})"
    # heel-strike rate: a grazing impact (swing foot arriving tangentially) ends a family smoothly
    n = curve.model.n_q
    c = np.asarray(curve.model.section_normal, dtype=float)
    rate = float(c[:n] @ o.x_minus[n:])
    text += (
        f"; last point: period {o.period:.4f} s, step {o.step_length:.4f} m, heel-strike guard "
        f"rate {rate:.3g} rad/s"
    )
    return FamilyEnd(end.direction, end.slope, end.reason, text, end.folds)


def follow(
    model: WalkerModel,
    state: np.ndarray,
    slope: float,
    target: float,
    *,
    period: int = 1,
    method: str = "arclength",
    max_slope_step: float = 0.005,
    max_step: float = 0.25,
    min_step: float = 1e-5,
    tol: float | None = None,
    upright: bool | None = None,
    backend: str | None = None,
) -> PeriodicOrbit:
    """Follow the branch through the period-``period`` orbit ``state`` at ``slope`` to ``target``.

    Steps of :func:`trace_curve` from ``(state, slope)`` (corrected first if needed) that stop
    exactly on ``target``. The result depends only on ``(state, slope, target)`` -- nothing is carried
    between calls -- so a chain of calls (a sweep) gives bit-identical results when restarted from
    any stored state.

    Parameters
    ----------
    model : WalkerModel
    state : ndarray (n_x,)
        An orbit's first state (or a guess of one), rad and rad/s.
    slope, target : float
        Start and target slopes, rad.
    period : int
        ``k``.
    method : {"arclength", "natural"}
    max_slope_step, max_step, min_step : float
        As in :func:`trace_curve`.
    tol : float, optional
        ``|G|`` at every point (default :func:`~bipedlab.passive.analysis.orbits.orbit_tol`).
    upright : bool, optional
        End where the orbit stops being upright (default: when the start is upright).
    backend : str, optional

    Returns
    -------
    PeriodicOrbit
        At ``target``.

    Raises
    ------
    BranchEndError
        When the branch turns back at a fold, falls, collapses or stops being upright before
        ``target`` (its ``end`` says which, an :class:`EndReason`).
    """
    slope = model.check_slope(slope)
    target = model.check_slope(target)
    k = check_period(period)
    curve = OrbitCurve(model, k, orbit_tol(k) if tol is None else tol, backend)
    sign = 1.0 if target >= slope else -1.0
    p0 = curve.start(state, slope, sign)
    if upright is None:
        upright = p0.orbit.upright
    curve.kind = "upright" if upright else None
    if target == slope:
        return curve.analyze(p0)
    lo, hi = (slope, target) if sign > 0 else (target, slope)
    pad = 0.5 * (model.slope_range[1] - model.slope_range[0])
    lo, hi = (lo - pad, hi) if sign > 0 else (lo, hi + pad)
    lo, hi = max(lo, model.slope_range[0] + 1e-9), min(hi, model.slope_range[1] - 1e-9)
    pts, end = trace_curve(
        curve,
        p0,
        lo,
        hi,
        direction="up" if sign > 0 else "down",
        method=method,
        max_slope_step=max_slope_step,
        max_step=max_step,
        min_step=min_step,
        max_points=10_000,
        locate=False,
        stop_at_fold=True,
    )
    if end.reason != EndReason.SLOPE_RANGE or not pts or abs(pts[-1].y[-1] - target) > 1e-12:
        raise BranchEndError(
            f"the family does not reach {target:g} rad from {slope:g} rad: "
            f"{end.reason} ({end.detail})",
            end,
        )
    return curve.analyze(pts[-1])


@dataclass(frozen=True)
class FamilySummary:
    """What a set of families says about the paper's claims (see :func:`summarize_families`).

    Attributes
    ----------
    slope_range : (float, float)
        The trend range the claims were checked over, rad.
    families : tuple of dict
        Per family: name, kind, slope extents (rad), points, stable points, smallest largest
        multiplier, retraction fraction, bifurcations, ends.
    claims : dict of str to dict
        Per claim: ``holds`` (bool) and the numbers behind it.
    text : str
        The same in words.
    """

    slope_range: tuple[float, float]
    families: tuple[dict[str, Any], ...]
    claims: dict[str, dict[str, Any]]
    text: str

    def to_dict(self) -> dict[str, Any]:
        """Plain-JSON summary.

        Returns
        -------
        dict
            ``slope_range``, ``families``, ``claims``, ``text``.
        """
        return {
            "slope_range": list(self.slope_range),
            "families": list(self.families),
            "claims": self.claims,
            "text": self.text,
        }


def summarize_families(
    families: dict[str, Family] | Sequence[Family], trend_range: tuple[float, float] = (0.01, 0.15)
) -> FamilySummary:
    """Check the paper's claims over the families' whole range and say where each family ends.

    Claims (paper 000): (1) two unstable period-1 families (upright), (2) no stable gait, (3) no
    multi-period gait (no flip with a period-2 branch), (4) over ``trend_range``: the long gait's
    period rises, the short gait's falls, step lengths rise and stay within 10 % of each other, the
    long one longer, and the long gait retracts its swing leg while the short one does not.

    Parameters
    ----------
    families : dict of str to Family, or sequence of Family
        From :func:`continue_family` (for the torso walker: ``"long"`` and ``"short"``).
    trend_range : (float, float)
        Slopes over which claim (4) is checked, rad (default 0.01 .. 0.15).

    Returns
    -------
    FamilySummary

    Raises
    ------
    ParameterError
        No family.
    """
    fams = list(families.values()) if isinstance(families, dict) else list(families)
    if not fams:
        raise ParameterError("families", "[]", "at least one family")
    upright = [f for f in fams if f.kind == "upright"]
    rows = []
    for f in fams:
        ext = f.slope_extent
        main = f.main_branch()
        rows.append(
            {
                "name": f.name,
                "kind": f.kind,
                "slope_extent": list(ext),
                "main_branch_extent": [float(f.slope[main].min()), float(f.slope[main].max())],
                "n_points": len(f),
                "stable_points": int(np.sum(f.stable & f.upright)),
                "min_max_abs_eigenvalue": float(np.min(f.max_abs_eigenvalue)),
                "retraction_fraction": float(np.mean(f.retraction)),
                "bifurcations": [
                    {
                        "kind": str(b.kind),
                        "slope": b.slope,
                        "critical": [b.critical.real, b.critical.imag],
                        "doubled": len(b.doubled),
                    }
                    for b in f.bifurcations
                ],
                "ends": [e.to_dict() for e in f.ends],
            }
        )
    lo = min(f.slope_range[0] for f in fams)
    hi = max(f.slope_range[1] for f in fams)
    claims: dict[str, dict[str, Any]] = {}
    n_up = len(upright)
    all_unstable = all(not np.any(f.stable[f.upright]) for f in upright)
    claims["two_unstable_families"] = {
        "holds": n_up == 2 and all_unstable,
        "detail": f"{n_up} upright famil{'y' if n_up == 1 else 'ies'} followed; "
        + ("every point unstable" if all_unstable else "some points stable"),
    }
    stable_pts = [
        (f.name, float(s))
        for f in upright
        for s, st in zip(f.slope[f.upright], f.stable[f.upright])
        if st
    ]
    claims["no_stable_gait"] = {
        "holds": not stable_pts,
        "detail": "no point has every eigenvalue inside the unit circle; smallest max |lambda| = "
        + ", ".join(f"{f.name} {np.min(f.max_abs_eigenvalue):.4g}" for f in upright)
        if not stable_pts
        else f"stable points at {stable_pts[:5]}",
    }
    flips = [(f.name, b) for f in upright for b in f.bifurcations if b.kind == BifurcationKind.FLIP]
    p2 = [(n, b, g) for n, b in flips for g in b.doubled]
    if p2:
        detail = "; ".join(
            f"a period-2 gait branches off the {n} family's flip at {b.slope:.5f} rad "
            f"({'stable' if g.stable else 'unstable'}, max |lambda| of S o S {g.max_abs_eigenvalue:.4g})"
            for n, b, g in p2
        )
    elif flips:
        detail = f"{len(flips)} flip(s), but no period-2 gait was found near them"
    else:
        detail = "no eigenvalue crosses -1, so no period-doubling branch leaves these families"
    claims["no_multi_period_gait"] = {"holds": not p2, "detail": detail}
    claims["no_stable_multi_period_gait"] = {
        "holds": not any(g.stable for _, _, g in p2),
        "detail": "only period-2 gaits next to the flips were searched for (fixed points of S o S)",
    }
    by_name = {f.name: f for f in upright}
    trend: dict[str, Any] = {"holds": None, "detail": "needs the 'long' and 'short' families"}
    if "long" in by_name and "short" in by_name:
        a, b = trend_range
        L, S = by_name["long"], by_name["short"]
        if L.exists_at(a) and L.exists_at(b) and S.exists_at(a) and S.exists_at(b):
            grid = np.linspace(a, b, 15)
            pl, ps, ll, ls = (
                _interp(L, "period", grid),
                _interp(S, "period", grid),
                _interp(L, "step_length", grid),
                _interp(S, "step_length", grid),
            )
            checks = {
                "long_period_rises": bool(np.all(np.diff(pl) > 0)),
                "short_period_falls": bool(np.all(np.diff(ps) < 0)),
                "step_lengths_rise": bool(np.all(np.diff(ll) > 0) and np.all(np.diff(ls) > 0)),
                "long_step_longer": bool(np.all(ll > ls)),
                "step_lengths_within_10_percent": bool(np.all(np.abs(ll - ls) / ls < 0.10)),
            }
            trend = {
                "holds": all(checks.values()),
                "checks": checks,
                "detail": f"over {a:g}..{b:g} rad: long period {pl[0]:.4f} -> {pl[-1]:.4f} s, short "
                f"{ps[0]:.4f} -> {ps[-1]:.4f} s; steps long {ll[0]:.4f} -> {ll[-1]:.4f} m, "
                f"short {ls[0]:.4f} -> {ls[-1]:.4f} m",
            }
        else:
            trend = {"holds": False, "detail": f"a family does not cover {a:g}..{b:g} rad"}
        iL, iS = L.main_branch(), S.main_branch()
        rl, rs = float(np.mean(L.retraction[iL])), float(np.mean(S.retraction[iS]))
        detail = (
            f"swing-leg retraction on {100 * rl:.0f} % of the long family's points "
            f"({math.degrees(L.retraction_angle[iL].min()):.2f} to "
            f"{math.degrees(L.retraction_angle[iL].max()):.1f} deg) and {100 * rs:.0f} % of the short "
            f"family's (at most {math.degrees(S.retraction_angle[iS].max()):.2f} deg"
        )
        if rs > 0:
            on = S.slope[iS][S.retraction[iS]]
            detail += f", above the 1 deg threshold for {on.min():.4f}..{on.max():.4f} rad"
        claims["retraction_long_only"] = {"holds": rl == 1.0 and rs == 0.0, "detail": detail + ")"}
    claims["trends"] = trend
    lines = [f"Gait families over {lo:g}..{hi:g} rad:"]
    for r in rows:
        lines.append(
            f"  {r['name'] or '(unnamed)'} ({r['kind']}): slopes {r['slope_extent'][0]:.4f}..."
            f"{r['slope_extent'][1]:.4f} rad, {r['n_points']} points, max|lambda| >= "
            f"{r['min_max_abs_eigenvalue']:.4g}"
        )
        for b in r["bifurcations"]:
            lines.append(
                f"    {b['kind']} at slope {b['slope']:.5f} rad (lambda = {b['critical'][0]:.4f}"
                f"{b['critical'][1]:+.4f}i)"
            )
        for e in r["ends"]:
            lines.append(
                f"    ends going {e['direction']} at {e['slope']:.4f} rad: {e['reason']} - {e['detail']}"
            )
    for k, c in claims.items():
        verdict = "holds" if c["holds"] else ("n/a" if c["holds"] is None else "does NOT hold")
        lines.append(f"  claim {k}: {verdict} ({c['detail']})")
    return FamilySummary(
        slope_range=(lo, hi), families=tuple(rows), claims=claims, text="\n".join(lines)
    )


def _interp(f: Family, key: str, grid: np.ndarray) -> np.ndarray:
    idx = f.main_branch()
    return np.interp(grid, f.slope[idx], getattr(f, key)[idx])


__all__ = [
    "BifurcationKind",
    "EndReason",
    "Bifurcation",
    "FamilyEnd",
    "Family",
    "FamilySummary",
    "CurvePoint",
    "ZeroCurve",
    "OrbitCurve",
    "StepFailedError",
    "BranchEndError",
    "trace_curve",
    "locate_on_curve",
    "locate_bifurcation",
    "period_doubled_orbit",
    "continue_family",
    "follow",
    "summarize_families",
    "default_slope_range",
    "DEFAULT_SLOPE_RANGE",
    "DEFAULT_TOL",
    "JUMP_FRACTION",
    "MAX_TURN",
    "LOCATE_TOL",
    "BORN_MULTIPLIER_MAX",
]
