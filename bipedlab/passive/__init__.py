"""Planar passive dynamic walkers: models, the hybrid step map, gaits and their analyses, control.

The package reads top-down: :mod:`~bipedlab.passive.models` (the spec format, the walker model,
the derivation, the built-in walkers) -> :mod:`~bipedlab.passive.dynamics` (step map, backends,
Jacobians) -> :mod:`~bipedlab.passive.analysis` (gaits, continuation, bifurcations, basins, sweeps)
and :mod:`~bipedlab.passive.control` (stabilizer, closed loop, robustness).

What a user needs first is here: a walker (:func:`load_model` by name or spec file, or a built-in
one by its name: :func:`TorsoWalker` of paper 000, :func:`CompassGait`, :func:`SimplestWalker`,
:func:`RimlessWheel`, :func:`KneedWalker`), its gait (:func:`find_gait`), its family over slope
(:func:`continue_family`), a stabilizer (:func:`stabilize`), a walk (:func:`simulate`,
:func:`closed_loop_walk`) and a basin of attraction (:func:`basin`).
"""

from bipedlab.passive.analysis import basin, continue_family, find_gait
from bipedlab.passive.control import closed_loop_walk, stabilize
from bipedlab.passive.dynamics import Fall, StepResult, simulate, step_map, walk_batch
from bipedlab.passive.models import (
    MODELS,
    CompassGait,
    KneedWalker,
    RimlessWheel,
    SimplestWalker,
    TorsoWalker,
    WalkerModel,
    load_model,
)

__all__ = [
    "WalkerModel",
    "MODELS",
    "load_model",
    "TorsoWalker",
    "CompassGait",
    "SimplestWalker",
    "RimlessWheel",
    "KneedWalker",
    "step_map",
    "simulate",
    "walk_batch",
    "StepResult",
    "Fall",
    "find_gait",
    "continue_family",
    "basin",
    "stabilize",
    "closed_loop_walk",
]
