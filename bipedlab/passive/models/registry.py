"""The built-in walkers by name, and walker spec files by path.

A built-in walker is a shipped spec, ``specs/<name>.toml``, which says what its coordinates are,
its parameters (unit, range, meaning), its slope range and its analyses' default slopes
(``bipedlab passive models`` lists them):

* ``torso`` -- the planar biped with a torso of paper 000 (Table 1's parameters);
* ``compass`` -- the compass gait of Goswami, Thuilot & Espiau (1998);
* ``simplest`` -- the simplest walking model of Garcia, Chatterjee, Ruina & Coleman (1998),
  ``m/M -> 0``, scaled units ``l = g = M = 1``;
* ``rimless`` -- the rimless wheel (McGeer 1990; Coleman, Chatterjee & Ruina 1997);
* ``kneed`` -- the kneed walker with knee strike (McGeer 1990; Hsu Chen 2007's parameters).

All walk toward +x down the slope and put the Poincare section just after heel strike.
:func:`load_model` gives a walker (a :class:`~bipedlab.passive.models.base.WalkerModel`) with
parameter values, from a built-in name or a spec file's path; the path is checked before it is
opened. :func:`TorsoWalker` and its siblings are the built-in walkers by their own names.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from typing import Any

from bipedlab._io import check_in_file
from bipedlab.passive.models.base import WalkerModel
from bipedlab.passive.models.spec import WalkerSpec, load_spec, shipped_spec

#: the built-in walkers: the names of the shipped specs, in listing order
MODELS = ("torso", "compass", "simplest", "rimless", "kneed")
#: what ``model`` accepts, for errors
MODEL_VALID = f"one of {', '.join(MODELS)}, or a walker spec file (.toml)"


def walker_spec(name_or_path: str | os.PathLike) -> WalkerSpec:
    """The spec of a built-in walker or of a spec file.

    Parameters
    ----------
    name_or_path : str or path-like
        A name in :data:`MODELS` (case-insensitive) or the path of a walker spec (``*.toml``).

    Returns
    -------
    WalkerSpec

    Raises
    ------
    ParameterError
        Naming ``model``: neither a built-in name nor a readable ``.toml`` file (checked before it
        is opened: too long a name, a folder, a missing file, another kind of file).
    SpecError
        For a malformed spec (naming the file, the line and the key).
    """
    text = str(name_or_path).strip()
    if text.lower() in MODELS:
        return load_spec(shipped_spec(text.lower()))
    return load_spec(check_in_file("model", text, (".toml",), MODEL_VALID))


def load_model(
    name_or_path: str | os.PathLike,
    params: Mapping[str, Any] | None = None,
    **overrides: Any,
) -> WalkerModel:
    """A walker: a built-in one or a spec file, with parameter values (``--param KEY=VALUE``).

    Parameters
    ----------
    name_or_path : str or path-like
        A built-in walker name (see :data:`MODELS`) or the path of a walker spec (TOML).
    params : mapping of str to float or str, optional
        Parameter values by name; values may be numeric strings.
    **overrides : float
        More values by name (``load_model("compass", m_h=20.0)``).

    Returns
    -------
    WalkerModel

    Raises
    ------
    ParameterError
        For an unknown walker or parameter (naming it and the valid names), or a value outside
        its declared range or failing a ``[[checks]]`` condition (naming the key and the range).
    SpecError
        For a malformed spec file (naming the line and the key).
    """
    return WalkerModel(walker_spec(name_or_path), dict(params or {}) | overrides)


def describe_models() -> list[dict[str, Any]]:
    """:meth:`~bipedlab.passive.models.base.WalkerModel.describe` of each built-in walker at its
    default parameters.

    Returns
    -------
    list of dict
        One entry per name in :data:`MODELS`.
    """
    return [load_model(name).describe() for name in MODELS]


def TorsoWalker(**params: float) -> WalkerModel:  # noqa: N802 - the walker's name
    """The planar biped with a torso of paper 000 (``specs/torso.toml``; Table 1's parameters
    unless given), state ``(th1, th2, th3, dth1, dth2, dth3)``."""
    return load_model("torso", params)


def CompassGait(**params: float) -> WalkerModel:  # noqa: N802 - the walker's name
    """The compass gait of Goswami, Thuilot & Espiau 1998 (``specs/compass.toml``), state
    ``(th1, th2, dth1, dth2)``."""
    return load_model("compass", params)


def SimplestWalker(**params: float) -> WalkerModel:  # noqa: N802 - the walker's name
    """The simplest walking model of Garcia et al. 1998 (``specs/simplest.toml``; no parameters,
    scaled units), state ``(th, phi, dth, dphi)``."""
    return load_model("simplest", params)


def RimlessWheel(**params: float) -> WalkerModel:  # noqa: N802 - the walker's name
    """The rimless wheel (``specs/rimless.toml``), state ``(th, dth)``."""
    return load_model("rimless", params)


def KneedWalker(**params: float) -> WalkerModel:  # noqa: N802 - the walker's name
    """The kneed walker with knee strike, Hsu Chen 2007's parameters (``specs/kneed.toml``),
    state ``(th1, th2, th3, dth1, dth2, dth3)``."""
    return load_model("kneed", params)


__all__ = [
    "MODELS",
    "MODEL_VALID",
    "CompassGait",
    "KneedWalker",
    "RimlessWheel",
    "SimplestWalker",
    "TorsoWalker",
    "describe_models",
    "load_model",
    "walker_spec",
]
