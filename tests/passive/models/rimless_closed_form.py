"""The closed form of the rimless wheel, against which its spec ``specs/rimless.toml`` is tested.

A hub point mass ``m`` on ``n`` massless spokes of length ``l`` (``--model rimless``, parameters
``spokes``, ``leg_length``, ``g``), rolling down a slope ``gamma``; ``alpha = pi / n`` is the half
angle between neighbouring spokes. The model's one coordinate ``th`` is the stance spoke's angle from
the vertical (clockwise positive, hub at ``l (sin th, cos th)``). A step runs from
``th = gamma - alpha`` (just after impact, the Poincare section) to ``th = gamma + alpha`` (the next
spoke touches the slope). The closed form (McGeer 1990; Coleman, Chatterjee & Ruina, Dynamics and
Stability of Systems 12(3):139, 1997; Tedrake, *Underactuated Robotics*, ch. "Simple models of
walking", section "The rimless wheel"):

* **Stance** is an inverted pendulum: energy ``1/2 m l^2 w^2 + m g l cos th`` is conserved, so from
  the section to impact ``w-^2 = w+^2 + (2 g / l)(cos(gamma - alpha) - cos(gamma + alpha))
  = w+^2 + 4 (g / l) sin(alpha) sin(gamma)``.
* **Impact** (plastic, the new spoke's tip sticks): angular momentum about the new contact point is
  conserved; before impact it is ``m l^2 cos(2 alpha) w-`` (the hub velocity is perpendicular to the
  old spoke, which makes the angle ``2 alpha`` with the new one), after it ``m l^2 w+``:
  ``w+ = cos(2 alpha) w-``.
* **The step map** on the section is therefore
  ``w+_{k+1} = cos(2 alpha) sqrt(w+_k^2 + 4 (g / l) sin(alpha) sin(gamma))``, and its fixed point
  (the rolling gait) ``w*^2 = cos^2(2 alpha) (w*^2 + 4 (g/l) sin alpha sin gamma)``, i.e.

      w* = cot(2 alpha) sqrt(4 (g / l) sin(alpha) sin(gamma)),

  Tedrake's ``omega*_roll``. Its eigenvalue is ``dw+_{k+1}/dw+_k = cos^2(2 alpha) w+_k / w+_{k+1}
  = cos^2(2 alpha)`` at the fixed point: stable for every ``n > 4`` (``cos 2 alpha > 0``).
* **The basin** on the section: the wheel passes the top (``th = 0``) iff
  ``w+^2 > (2 g / l)(1 - cos(gamma - alpha))`` (for ``gamma < alpha``); every such ``w+ > 0``
  converges to ``w*`` (the map is monotone with one fixed point), every slower one stalls and rolls
  back. The rolling gait exists iff ``w*`` itself clears that threshold.
"""

from __future__ import annotations

import math


def half_angle(spokes: float) -> float:
    """``alpha = pi / spokes``: half the angle between neighbouring spokes.

    Parameters
    ----------
    spokes : float
        Number of spokes ``n``.

    Returns
    -------
    float
        ``alpha``, rad.
    """
    return math.pi / spokes


def impact_ratio(spokes: float) -> float:
    """``w+ / w- = cos(2 alpha)`` at a plastic spoke impact.

    Parameters
    ----------
    spokes : float
        Number of spokes ``n``.

    Returns
    -------
    float
        The ratio (dimensionless).
    """
    return math.cos(2.0 * half_angle(spokes))


def pre_impact_speed(
    w_plus: float, slope: float, spokes: float, leg_length: float = 1.0, g: float = 9.81
) -> float:
    """``w-`` from ``w+`` on the section, by energy conservation in stance.

    Parameters
    ----------
    w_plus : float
        Rate just after impact, rad/s (clockwise positive, rolling forward).
    slope : float
        Slope angle ``gamma``, rad.
    spokes : float
        Number of spokes ``n``.
    leg_length : float
        Spoke length ``l``, m.
    g : float
        Gravitational acceleration, m/s^2.

    Returns
    -------
    float
        ``w-``, rad/s.
    """
    a = half_angle(spokes)
    return math.sqrt(w_plus**2 + 4.0 * g / leg_length * math.sin(a) * math.sin(slope))


def step_speed(
    w_plus: float, slope: float, spokes: float, leg_length: float = 1.0, g: float = 9.81
) -> float:
    """The step map ``w+_k -> w+_{k+1}`` for a wheel that clears the top.

    Parameters
    ----------
    w_plus : float
        Rate after impact, rad/s.
    slope, spokes, leg_length, g : float
        As for :func:`pre_impact_speed` (rad, count, m, m/s^2).

    Returns
    -------
    float
        ``w+`` after the next impact, rad/s.
    """
    return impact_ratio(spokes) * pre_impact_speed(w_plus, slope, spokes, leg_length, g)


def rolling_speed(slope: float, spokes: float, leg_length: float = 1.0, g: float = 9.81) -> float:
    """The fixed point ``w* = cot(2 alpha) sqrt(4 (g/l) sin alpha sin gamma)`` (Tedrake's
    ``omega*_roll``).

    Parameters
    ----------
    slope, spokes, leg_length, g : float
        As for :func:`pre_impact_speed` (rad, count, m, m/s^2).

    Returns
    -------
    float
        ``w*``, rad/s.
    """
    a = half_angle(spokes)
    return math.sqrt(4.0 * g / leg_length * math.sin(a) * math.sin(slope)) / math.tan(2.0 * a)


def eigenvalue(spokes: float) -> float:
    """The step map's derivative at the fixed point, ``cos^2(2 alpha)``.

    Parameters
    ----------
    spokes : float
        Number of spokes ``n``.

    Returns
    -------
    float
        The eigenvalue (dimensionless; < 1 for ``n > 4``).
    """
    return impact_ratio(spokes) ** 2


def basin_threshold(slope: float, spokes: float, leg_length: float = 1.0, g: float = 9.81) -> float:
    """The least ``w+`` on the section that clears the top.

    ``sqrt((2g/l)(1 - cos(gamma - alpha)))``; 0 when ``gamma >= alpha`` (the hub starts past the
    top).

    Parameters
    ----------
    slope, spokes, leg_length, g : float
        As for :func:`pre_impact_speed` (rad, count, m, m/s^2).

    Returns
    -------
    float
        The threshold, rad/s.
    """
    a = half_angle(spokes)
    if slope >= a:
        return 0.0
    return math.sqrt(2.0 * g / leg_length * (1.0 - math.cos(slope - a)))


__all__ = [
    "basin_threshold",
    "eigenvalue",
    "half_angle",
    "impact_ratio",
    "pre_impact_speed",
    "rolling_speed",
    "step_speed",
]
