"""Walker models: the interface, the sympy derivation, the built-in walkers and their registry.

A model is data (coordinates, declared parameters, the bodies the equations are derived from, the
Poincare section, guards, impact and relabelling, what counts as a fall); everything downstream takes a
:class:`WalkerModel` and never asks which one it is.
"""

from bipedlab.passive.models.base import Guard, WalkerModel
from bipedlab.passive.models.bodies import RigidBody
from bipedlab.passive.models.compass import CompassGait, CompassGaitParams
from bipedlab.passive.models.derivation import Definition, PointMass
from bipedlab.passive.models.kneed import KneedWalker, KneedWalkerParams
from bipedlab.passive.models.registry import (
    MODELS,
    describe_model,
    describe_models,
    get_model,
    load_model,
)
from bipedlab.passive.models.rimless import RimlessWheel
from bipedlab.passive.models.simplest import SimplestWalker, SimplestWalkerParams
from bipedlab.passive.models.spec import SpecError, load_spec, parse_spec
from bipedlab.passive.models.torso import TorsoWalker, TorsoWalkerParams

__all__ = [
    "Guard",
    "WalkerModel",
    "Definition",
    "PointMass",
    "TorsoWalker",
    "TorsoWalkerParams",
    "CompassGait",
    "CompassGaitParams",
    "SimplestWalker",
    "SimplestWalkerParams",
    "MODELS",
    "get_model",
    "load_model",
    "describe_model",
    "describe_models",
    "RigidBody",
    "RimlessWheel",
    "KneedWalker",
    "KneedWalkerParams",
    "SpecError",
    "load_spec",
    "parse_spec",
]
