"""MuJoCo physics validation of walks (optional extra ``sim``: the ``mujoco`` package): one engine.

* :mod:`~bipedlab.sim.models` — the robots' MuJoCo models: the AF10 generated from bipedlab's own
  description (:mod:`~bipedlab.sim.af10_mjcf`), any robot read from its model file;
  :func:`load_sim_model`.
* :mod:`~bipedlab.sim.sensing` — :class:`Sensors`: what a robot's IMU, encoders and foot sensors
  give, read once per tick (:class:`Measurement`), with one definition of the support phase.
* :mod:`~bipedlab.sim.controller` — the one :class:`Controller` protocol; its implementations are
  :class:`PlannedWalk` (:mod:`~bipedlab.sim.playback`: a pattern played open loop),
  :class:`CommandedWalk` (:mod:`~bipedlab.sim.command_walk`: the walking controller on velocity
  commands) and :class:`FootstepWalk` (the same controller walking a pattern's footsteps: a
  planned walk with feedback).
* :mod:`~bipedlab.sim.engine` — :func:`run`: the one loop (clock, servos, pushes, falls, trace).
* :mod:`~bipedlab.sim.metrics` — every metric of a trace, once: :class:`WalkReport`,
  :class:`CommandWalkReport`.
* :func:`simulate_walk` (a planned walk) and :func:`simulate_command_walk` (on command): a
  controller, the loop, the report.
* :mod:`~bipedlab.sim.study` — speed studies on one resumable runner (planned and commanded
  trials).
* :mod:`~bipedlab.sim.gait_search` — gaits found by search: :func:`tune`, the profile's walking
  parameters optimised in MuJoCo by optuna (extra ``tune``), resumable and parallel from its
  storage, its :class:`TuneResult`; :mod:`~bipedlab.sim.gait_trial` — one trial, a walk scored
  and checked (:class:`TrialOutcome`); :mod:`~bipedlab.sim.tune_space` — what it searches
  (:func:`search_space`, :class:`SearchParam`).
* :mod:`~bipedlab.sim.passive_walker` — :func:`walk_in_mujoco`: a passive walker (torso walker,
  compass gait) as a planar MJCF of its own parameters (:mod:`~bipedlab.sim.passive_mjcf`) on a
  MuJoCo slope, the step-to-step stabilizer fed the state MuJoCo measures at each heel strike;
  returns a :class:`MujocoWalk` beside the hybrid model's gait.
* :func:`tune` (:mod:`~bipedlab.sim.gait_search`, :mod:`~bipedlab.sim.gait_trial`,
  :mod:`~bipedlab.sim.tune_space`) — a robot's profile searched in MuJoCo (optuna): resumable,
  parallel, its best profile written as a file.
* :mod:`~bipedlab.sim.render`, :mod:`~bipedlab.sim.viewer` — offscreen video, live viewer.

What a robot walks with comes from its profile (:mod:`bipedlab.lipm.profile`). MuJoCo is imported
only when a function needs it; without it they raise
:class:`bipedlab.errors.OptionalDependencyError`.
"""

from bipedlab.sim.command_walk import CommandedWalk, FootstepWalk, simulate_command_walk
from bipedlab.sim.controller import Controller, Reference, StartPose, Targets
from bipedlab.sim.engine import Run, run
from bipedlab.sim.gait_search import TuneResult, tune
from bipedlab.sim.gait_trial import TrialOutcome
from bipedlab.sim.metrics import CommandWalkReport, WalkReport, WalkTrace
from bipedlab.sim.models import SimModel, load_sim_model
from bipedlab.sim.passive_walker import MujocoWalk, walk_in_mujoco
from bipedlab.sim.playback import PlannedWalk, simulate_walk
from bipedlab.sim.push import TorsoPush
from bipedlab.sim.sensing import Measurement, Sensors
from bipedlab.sim.tune_space import SearchParam, search_space

__all__ = [
    "CommandWalkReport",
    "CommandedWalk",
    "Controller",
    "FootstepWalk",
    "Measurement",
    "MujocoWalk",
    "PlannedWalk",
    "Reference",
    "Run",
    "SearchParam",
    "Sensors",
    "SimModel",
    "StartPose",
    "Targets",
    "TorsoPush",
    "TrialOutcome",
    "TuneResult",
    "WalkReport",
    "WalkTrace",
    "load_sim_model",
    "run",
    "search_space",
    "simulate_command_walk",
    "simulate_walk",
    "tune",
    "walk_in_mujoco",
]
