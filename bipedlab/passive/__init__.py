"""Planar passive dynamic walkers: models, the hybrid step map, gaits and their analyses, control.

The package reads top-down: :mod:`~bipedlab.passive.models` (walker interface, derivation, built-in
walkers, registry) -> :mod:`~bipedlab.passive.dynamics` (step map, backends, Jacobians) ->
:mod:`~bipedlab.passive.analysis` (gaits, continuation, bifurcations, basins, sweeps) and
:mod:`~bipedlab.passive.control` (stabilizer, closed loop, robustness).

Models (``get_model(name)``): ``torso`` (paper 000), ``compass`` (Goswami et al. 1998), ``simplest``
(Garcia et al. 1998, scaled units g = l = 1).
"""

from bipedlab.passive.dynamics import Fall, StepResult, simulate, step_map, walk_batch
from bipedlab.passive.models import (
    CompassGait,
    Guard,
    SimplestWalker,
    TorsoWalker,
    TorsoWalkerParams,
    WalkerModel,
    get_model,
)

__all__ = [
    "Guard",
    "WalkerModel",
    "TorsoWalker",
    "TorsoWalkerParams",
    "CompassGait",
    "SimplestWalker",
    "get_model",
    "step_map",
    "simulate",
    "walk_batch",
    "StepResult",
    "Fall",
]
