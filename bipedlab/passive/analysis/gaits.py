"""Period-1 gaits of a walker without a guess: the gait scan, the gait of a family on a slope, and the
families of a model.

:func:`scan_gaits` runs :func:`~bipedlab.passive.analysis.orbits.newton_fixed_point` (Newton on the
Poincare section with the exact Jacobian of the step map) from a fixed, model-supplied set of seeds
and keeps the distinct solutions, by increasing period: for the walkers here the short- and the
long-period gait. :func:`find_gait` picks the family asked for at the model's reference slope and
follows it to the slope asked for with the continuation engine
(:func:`~bipedlab.passive.analysis.continuation.follow`); :func:`model_families` continues every
family the scan finds over a slope range.
"""

from __future__ import annotations

import math
from functools import lru_cache
from typing import Sequence

import numpy as np

from bipedlab.errors import GaitNotFoundError, ParameterError
from bipedlab.passive.analysis.continuation import (
    Family,
    continue_family,
    default_slope_range,
    follow,
)
from bipedlab.passive.analysis.orbits import (
    PeriodicOrbit,
    analyze_orbit,
    newton_fixed_point,
    periodic_orbit,
)
from bipedlab.passive.models.base import WalkerModel

#: the period-1 families, by period: "short" is the first gait of the scan, "long" the last
FAMILIES = ("long", "short")


def _check_family(gait: str) -> str:
    if gait not in FAMILIES:
        raise ParameterError("gait", gait, "'long' or 'short'")
    return gait


def find_gait(
    model: WalkerModel,
    slope: float,
    guess: np.ndarray | None = None,
    gait: str = "long",
    *,
    u: float | np.ndarray = 0.0,
    tol: float = 1e-10,
    backend: str | None = None,
) -> PeriodicOrbit:
    """The period-1 gait of ``model`` on ``slope``.

    Parameters
    ----------
    model : WalkerModel
    slope : float
        Ground slope, rad.
    guess : ndarray (n_x,), optional
        Start Newton here (rad, rad/s); without it the family ``gait`` is found by :func:`scan_gaits`
        at the model's reference slope and followed to ``slope``.
    gait : {"long", "short"}
        Which family, by period, when there are two.
    u : float or ndarray (n_u,)
        Input held during every step, N m.
    tol : float
        Residual ``|S(x) - x|``.
    backend : str, optional

    Returns
    -------
    PeriodicOrbit
        With ``k = 1`` and ``family = gait``.

    Raises
    ------
    GaitNotFoundError
        When Newton fails, the scan finds no such family, or it does not reach ``slope``.
    """
    slope = model.check_slope(slope)
    _check_family(gait)
    if guess is None:
        s0 = model.reference_slope
        gaits = scan_gaits(model, s0, backend=backend)
        if len(gaits) < (2 if gait == "short" else 1):
            raise GaitNotFoundError(
                f"the gait scan found {len(gaits)} gait(s) of the {model.name} walker "
                f"on the reference slope {s0:g} rad"
            )
        guess = (gaits[-1] if gait == "long" else gaits[0]).state
        if slope != s0:
            guess = follow(model, guess, s0, slope, backend=backend).state
    return periodic_orbit(model, guess, slope, 1, u, tol=tol, family=gait, backend=backend)


def scan_gaits(
    model: WalkerModel,
    slope: float,
    seeds: np.ndarray | None = None,
    *,
    upright_only: bool = True,
    max_gaits: int | None = 2,
    backend: str | None = None,
) -> list[PeriodicOrbit]:
    """Distinct period-1 gaits Newton reaches from ``seeds``, by increasing period.

    Parameters
    ----------
    model : WalkerModel
    slope : float
        Ground slope, rad.
    seeds : ndarray (m, n_x), optional
        Newton starts (default: the model's
        :meth:`~bipedlab.passive.models.base.WalkerModel.gait_seeds`).
    upright_only : bool
        Drop the gaits that are not upright (e.g. a hanging torso); else keep them, labelled by
        ``upright`` and sorted after the upright ones.
    max_gaits : int or None
        Stop after this many distinct gaits (None: try every seed).
    backend : str, optional

    Returns
    -------
    list of PeriodicOrbit
    """
    slope = float(model.check_slope(slope))
    if seeds is None:
        return list(_default_scan(model, slope, upright_only, max_gaits, backend))
    return _scan(
        model,
        slope,
        np.atleast_2d(np.asarray(seeds, dtype=float)),
        upright_only,
        max_gaits,
        backend,
    )


@lru_cache(maxsize=64)
def _default_scan(model, slope, upright_only, max_gaits, backend) -> tuple[PeriodicOrbit, ...]:
    return tuple(_scan(model, slope, model.gait_seeds(slope), upright_only, max_gaits, backend))


def _scan(model, slope, seeds, upright_only, max_gaits, backend) -> list[PeriodicOrbit]:
    found: list[PeriodicOrbit] = []
    for seed in seeds:
        if max_gaits is not None and len(found) >= max_gaits:
            break
        try:
            x, A = newton_fixed_point(
                model, seed, slope, max_iter=25, backend=backend, return_jacobian=True
            )
            if any(np.linalg.norm(x - g.state) < 1e-6 for g in found):
                continue
            g = analyze_orbit(model, x, slope, backend=backend, monodromy=A)
        except GaitNotFoundError:
            continue
        if g.upright or not upright_only:
            found.append(g)
    found.sort(key=lambda g: (not g.upright, g.period))
    return found


def flipped_seeds(model: WalkerModel, slope: float, coordinate: str, n: int = 64) -> np.ndarray:
    """The model's gait seeds with ``coordinate`` turned by pi: seeds for gaits with that link hanging.

    Parameters
    ----------
    model : WalkerModel
    slope : float
        Ground slope, rad.
    coordinate : str
        A name in ``model.coordinate_names`` (e.g. the torso walker's ``"th3"``).
    n : int
        Number of seeds.

    Returns
    -------
    ndarray (n, n_x)
    """
    if coordinate not in model.coordinate_names:
        raise ParameterError(
            "coordinate", coordinate, f"one of {', '.join(model.coordinate_names)}"
        )
    seeds = model.gait_seeds(slope, n).copy()
    seeds[:, model.coordinate_names.index(coordinate)] += math.pi
    return seeds


def family_slope_range(
    model: WalkerModel, slope_range: Sequence[float] | None = None
) -> tuple[float, float]:
    """The slope range of ``model``'s families: ``slope_range`` checked, or the default.

    Parameters
    ----------
    model : WalkerModel
    slope_range : (low, high), rad, optional
        Default :func:`~bipedlab.passive.analysis.continuation.default_slope_range`.

    Returns
    -------
    (float, float)

    Raises
    ------
    ParameterError
        Naming ``slope_range``: not inside the model's slope range, or not around its reference
        slope (where the gait scan starts the families).
    """
    s0 = model.reference_slope
    if slope_range is None:
        return default_slope_range(model)
    lo, hi = (float(v) for v in slope_range)
    mlo, mhi = model.slope_range
    if not (mlo < lo <= s0 <= hi < mhi and lo < hi):
        raise ParameterError(
            "slope_range",
            (lo, hi),
            f"{mlo} < low < high < {mhi} rad around the reference slope {s0:g} rad, where the "
            "gait scan starts the families",
        )
    return lo, hi


def model_families(
    model: WalkerModel,
    slope_range: Sequence[float] | None = None,
    *,
    gaits: Sequence[str] = FAMILIES,
    starts: dict[str, np.ndarray] | None = None,
    backend: str | None = None,
    **kwargs,
) -> dict[str, Family]:
    """Every family of ``model`` found by the gait scan at its reference slope, continued over
    ``slope_range`` by :func:`~bipedlab.passive.analysis.continuation.continue_family`.

    Parameters
    ----------
    model : WalkerModel
    slope_range : (low, high), rad, optional
        Within the model's slope range and around its reference slope (default:
        :func:`~bipedlab.passive.analysis.continuation.default_slope_range`); checked before any
        work.
    gaits : sequence of {"long", "short"}
    starts : dict family -> ndarray (n_x,), optional
        Gait guesses at the reference slope (skipping the scan).
    backend : str, optional
    **kwargs
        Passed to ``continue_family``.

    Returns
    -------
    dict family -> Family
        The families found (a model with one gait has no ``"short"``).

    Raises
    ------
    ParameterError
        Naming ``slope_range``: not inside the model's slope range, or not around its reference
        slope; naming ``gait`` for another family name.
    """
    s0 = model.reference_slope
    lo, hi = family_slope_range(model, slope_range)
    for g in gaits:
        _check_family(g)
    out: dict[str, Family] = {}
    for g in gaits:
        if starts and g in starts:
            x0 = np.asarray(starts[g], dtype=float)
        else:
            scan = scan_gaits(model, s0, backend=backend)
            if not scan or (g == "short" and len(scan) < 2):
                continue
            x0 = (scan[-1] if g == "long" else scan[0]).state
        out[g] = continue_family(model, x0, (lo, hi), slope=s0, name=g, backend=backend, **kwargs)
    return out


__all__ = [
    "find_gait",
    "scan_gaits",
    "flipped_seeds",
    "family_slope_range",
    "model_families",
    "FAMILIES",
]
