"""Walker models: the spec format, the walker model, the sympy derivation and the built-in walkers.

A walker is data: a spec (:mod:`~bipedlab.passive.models.spec`, a TOML file: links, masses,
inputs, guards, impacts, section, parameters) and the values of its parameters, together a
:class:`WalkerModel`. The built-in walkers are the shipped specs (``torso``, ``compass``,
``simplest``, ``rimless``, ``kneed``: :func:`load_model` by name, or :func:`TorsoWalker` and its
siblings); everything downstream takes a :class:`WalkerModel` and never asks which one it is.
"""

from bipedlab.passive.models.base import Guard, WalkerModel
from bipedlab.passive.models.bodies import RigidBody
from bipedlab.passive.models.derivation import Definition, PointMass
from bipedlab.passive.models.registry import (
    MODELS,
    CompassGait,
    KneedWalker,
    RimlessWheel,
    SimplestWalker,
    TorsoWalker,
    describe_models,
    load_model,
    walker_spec,
)
from bipedlab.passive.models.spec import SpecError, WalkerSpec, load_spec, parse_spec

__all__ = [
    "Guard",
    "WalkerModel",
    "WalkerSpec",
    "Definition",
    "PointMass",
    "RigidBody",
    "MODELS",
    "load_model",
    "walker_spec",
    "describe_models",
    "TorsoWalker",
    "CompassGait",
    "SimplestWalker",
    "RimlessWheel",
    "KneedWalker",
    "SpecError",
    "load_spec",
    "parse_spec",
]
