"""The walker models by name: ``torso``, ``compass`` and ``simplest``, and their state coordinates.

* ``torso`` — :class:`~bipedlab.passive.models.torso.TorsoWalker`, state ``(th1, th2, th3, dth1, dth2,
  dth3)``: stance leg, swing leg and torso angles from the vertical, clockwise positive; SI units.
* ``compass`` — :class:`~bipedlab.passive.models.compass.CompassGait`, state ``(th1, th2, dth1, dth2)``:
  stance and swing leg from the vertical, clockwise positive (as the torso walker's legs); SI units.
* ``simplest`` — :class:`~bipedlab.passive.models.simplest.SimplestWalker`, state ``(th, phi, dth, dphi)``:
  stance leg from the vertical, counter-clockwise positive (the paper's ``theta`` minus the slope),
  and the inter-leg angle; scaled units (``l = g = M = 1``, time in ``sqrt(l / g)``).

All walk toward +x down the slope, and all put the Poincare section at the state just after heel
strike. :func:`get_model` builds one with optional parameter overrides.
"""

from __future__ import annotations

from dataclasses import fields
from typing import Any

from bipedlab.errors import ParameterError
from bipedlab.passive.models.compass import CompassGait
from bipedlab.passive.models.base import WalkerModel
from bipedlab.passive.models.simplest import SimplestWalker
from bipedlab.passive.models.torso import TorsoWalker

MODELS: dict[str, type[WalkerModel]] = {
    "torso": TorsoWalker,
    "compass": CompassGait,
    "simplest": SimplestWalker,
}

#: one line per model, for help texts
DESCRIPTIONS: dict[str, str] = {
    "torso": "planar biped with a torso (paper 000)",
    "compass": "compass gait of Goswami, Thuilot & Espiau (1998)",
    "simplest": "simplest walking model of Garcia, Chatterjee, Ruina & Coleman (1998), m/M -> 0",
}


def get_model(name: str, **params: float) -> WalkerModel:
    """The model called ``name`` with parameter overrides (names of its ``Params`` fields).

    Raises :class:`~bipedlab.errors.ParameterError` for an unknown model or parameter name, or a
    parameter outside its range.
    """
    try:
        cls = MODELS[str(name).strip().lower()]
    except KeyError:
        raise ParameterError("--model", name, f"one of {', '.join(MODELS)}") from None
    known = {f.name for f in fields(cls.Params)}
    for key in params:
        if key not in known:
            valid = ", ".join(sorted(known)) if known else "none (the model has no parameters)"
            raise ParameterError(key, params[key], f"a parameter of the {cls.name} model: {valid}")
    return cls(**params)


def describe_models() -> list[dict[str, Any]]:
    """``{name, class, description, state_names, params}`` for each model (for ``--json`` listings)."""
    out = []
    for name, cls in MODELS.items():
        m = cls()
        out.append({"name": name, "class": cls.__name__, "description": DESCRIPTIONS[name],
                    "state_names": list(m.state_names), "params": m.describe_params(),
                    "reference_slope": cls.reference_slope, "slope_range": list(cls.slope_range)})
    return out


__all__ = ["MODELS", "DESCRIPTIONS", "get_model", "describe_models"]
