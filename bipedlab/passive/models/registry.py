"""The walker models by name: ``torso``, ``compass``, ``simplest``, ``rimless`` and ``kneed``, and
their state coordinates.

* ``torso`` — :class:`~bipedlab.passive.models.torso.TorsoWalker`, state ``(th1, th2, th3, dth1, dth2,
  dth3)``: stance leg, swing leg and torso angles from the vertical, clockwise positive; SI units.
* ``compass`` — :class:`~bipedlab.passive.models.compass.CompassGait`, state ``(th1, th2, dth1, dth2)``:
  stance and swing leg from the vertical, clockwise positive (as the torso walker's legs); SI units.
* ``simplest`` — :class:`~bipedlab.passive.models.simplest.SimplestWalker`, state ``(th, phi, dth, dphi)``:
  stance leg from the vertical, counter-clockwise positive (the paper's ``theta`` minus the slope),
  and the inter-leg angle; scaled units (``l = g = M = 1``, time in ``sqrt(l / g)``).

* ``rimless`` — :data:`~bipedlab.passive.models.rimless.RimlessWheel` (the shipped spec
  ``specs/rimless.toml``), state ``(th, dth)``: the stance spoke from the vertical, clockwise positive.
* ``kneed`` — :class:`~bipedlab.passive.models.kneed.KneedWalker`, state ``(th1, th2, th3, dth1,
  dth2, dth3)``: stance leg, swing thigh and swing shank from the vertical, clockwise positive (as
  the compass gait's legs); knee strike, then heel strike; SI units; runs on the scipy backend.

All walk toward +x down the slope, and all put the Poincare section at the state just after heel
strike. :func:`get_model` builds one with optional parameter overrides; a name ending in ``.toml``
(or naming an existing file) is a walker spec (:mod:`bipedlab.passive.models.spec`).
:func:`load_model` takes the overrides as a dict of strings or numbers (``--param KEY=VALUE``).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import fields
from pathlib import Path
from typing import Any

from bipedlab.errors import ParameterError
from bipedlab.passive.models.base import WalkerModel
from bipedlab.passive.models.compass import CompassGait
from bipedlab.passive.models.kneed import KneedWalker
from bipedlab.passive.models.rimless import RimlessWheel
from bipedlab.passive.models.simplest import SimplestWalker
from bipedlab.passive.models.spec import load_spec
from bipedlab.passive.models.torso import TorsoWalker

MODELS: dict[str, type[WalkerModel]] = {
    "torso": TorsoWalker,
    "compass": CompassGait,
    "simplest": SimplestWalker,
    "rimless": RimlessWheel,
    "kneed": KneedWalker,
}

#: one line per model, for help texts
DESCRIPTIONS: dict[str, str] = {
    "torso": "planar biped with a torso (paper 000)",
    "compass": "compass gait of Goswami, Thuilot & Espiau (1998)",
    "simplest": "simplest walking model of Garcia, Chatterjee, Ruina & Coleman (1998), m/M -> 0",
    "rimless": "rimless wheel (McGeer 1990; Coleman, Chatterjee & Ruina 1997)",
    "kneed": "kneed walker with knee strike (McGeer 1990; Hsu Chen 2007's parameters)",
}


def get_model(name: str, **params: float) -> WalkerModel:
    """The model called ``name`` with parameter overrides.

    Parameters
    ----------
    name : str
        A built-in model name (see :data:`MODELS`) or a walker spec file (``*.toml``).
    **params : float
        Overrides by field name of the model's ``Params``, in each field's unit.

    Returns
    -------
    WalkerModel
        The model instance.

    Raises
    ------
    ParameterError
        For an unknown model or parameter name, or a parameter outside its range.
    """
    cls = model_class_of(name)
    known = {f.name for f in fields(cls.Params)}
    for key in params:
        if key not in known:
            valid = ", ".join(sorted(known)) if known else "none (the model has no parameters)"
            raise ParameterError(key, params[key], f"a parameter of the {cls.name} model: {valid}")
    return cls(**params)


def model_class_of(name: str) -> type[WalkerModel]:
    """The model class of a built-in name or a walker spec file.

    Parameters
    ----------
    name : str
        A name in :data:`MODELS` (case-insensitive), or a path ending in ``.toml`` or naming an
        existing file.

    Returns
    -------
    type
        The :class:`WalkerModel` subclass.

    Raises
    ------
    ParameterError
        If ``name`` is neither.
    SpecError
        For a malformed spec file.
    """
    text = str(name).strip()
    if text.lower() in MODELS:
        return MODELS[text.lower()]
    if text.lower().endswith(".toml") or Path(text).is_file():
        return load_spec(text)
    raise ParameterError(
        "model", name, f"one of {', '.join(MODELS)}, or a walker spec file (.toml)"
    )


def load_model(name_or_path: str, params: Mapping[str, Any] | None = None) -> WalkerModel:
    """The model ``name_or_path`` with the parameter values ``params`` (``--param KEY=VALUE``).

    Parameters
    ----------
    name_or_path : str
        A built-in model name (see :data:`MODELS`) or the path of a walker spec (TOML).
    params : mapping of str to float or str, optional
        Parameter overrides by name; values may be numeric strings.

    Returns
    -------
    WalkerModel
        The model instance.

    Raises
    ------
    ParameterError
        For an unknown model or parameter (naming it and the valid names), or a value outside its
        declared range (naming the key and the range).
    SpecError
        For a malformed spec file (naming the line and the key).
    """
    values: dict[str, float] = {}
    for key, value in (params or {}).items():
        if isinstance(value, str):
            try:
                value = float(value)
            except ValueError:
                raise ParameterError(key, value, "a number") from None
        values[key] = value
    return get_model(name_or_path, **values)


def describe_model(model: WalkerModel) -> dict[str, Any]:
    """A model's description for ``--json`` listings.

    Parameters
    ----------
    model : WalkerModel
        The model.

    Returns
    -------
    dict
        ``{name, class, description, state_names, params, reference_slope, slope_range}``;
        ``params`` as :meth:`WalkerModel.describe_params`, slopes in rad.
    """
    cls = type(model)
    doc = (cls.__doc__ or "").strip().splitlines()
    return {
        "name": model.name,
        "class": cls.__name__,
        "description": DESCRIPTIONS.get(model.name, doc[0] if doc else ""),
        "state_names": list(model.state_names),
        "params": model.describe_params(),
        "reference_slope": cls.reference_slope,
        "slope_range": list(cls.slope_range),
    }


def describe_models() -> list[dict[str, Any]]:
    """:func:`describe_model` of each built-in model at its default parameters.

    Returns
    -------
    list of dict
        One entry per name in :data:`MODELS`.
    """
    return [describe_model(cls()) for cls in MODELS.values()]


__all__ = [
    "DESCRIPTIONS",
    "MODELS",
    "describe_model",
    "describe_models",
    "get_model",
    "load_model",
    "model_class_of",
]
