"""MuJoCo physics validation of planned walks (optional extra ``sim``: the ``mujoco`` package).

* :mod:`~bipedlab.sim.models` — the robots' MuJoCo models: the AF10 generated from bipedlab's own
  description (:mod:`~bipedlab.sim.af10_mjcf`), any robot read from its model file (the OP3, the
  T1, a user's MJCF); :func:`load_sim_model`.
* :mod:`~bipedlab.sim.playback` — :func:`simulate_walk`: a pattern played through the position
  servos, with the servo feedforward (:mod:`~bipedlab.sim.feedforward`), optional balance
  feedback (:mod:`~bipedlab.sim.feedback`, its gains scaled to the robot by :func:`robot_gains`)
  and a push (:class:`TorsoPush`); returns a :class:`WalkReport` (:mod:`~bipedlab.sim.metrics`).
* :mod:`~bipedlab.sim.command_walk` — :func:`simulate_command_walk`: walking on command (the
  :class:`bipedlab.lipm.WalkingController` driven from the measured state), with its metrics.
* :mod:`~bipedlab.sim.passive_walker` — :func:`walk_in_mujoco`: a passive walker (torso walker,
  compass gait) as a planar MJCF of its own parameters (:mod:`~bipedlab.sim.passive_mjcf`) on a
  MuJoCo slope, the step-to-step stabilizer fed the state MuJoCo measures at each heel strike;
  returns a :class:`MujocoWalk` beside the hybrid model's gait.
* :mod:`~bipedlab.sim.render` — offscreen video (EGL), skipped with a message where no GL exists.
* :mod:`~bipedlab.sim.study` — :func:`speed_limits`: step length x single support, walked or fell,
  and what limits the speed (figure: :mod:`~bipedlab.sim.study_figure`).
* :mod:`~bipedlab.sim.tuning` — :func:`sim_robot`: the gaits each robot walks with in MuJoCo.

MuJoCo is imported only when a function needs it; without it they raise
:class:`bipedlab.errors.OptionalDependencyError`.
"""

from bipedlab.sim.command_walk import CommandWalkReport, simulate_command_walk
from bipedlab.sim.feedback import DEFAULT_GAINS, BalanceFeedback, FeedbackGains, robot_gains
from bipedlab.sim.metrics import WalkReport, WalkTrace
from bipedlab.sim.models import SimModel, load_sim_model
from bipedlab.sim.passive_walker import MujocoWalk, walk_in_mujoco
from bipedlab.sim.playback import simulate_walk
from bipedlab.sim.push import TorsoPush
from bipedlab.sim.study import SpeedStudy, SpeedTrial, speed_limits
from bipedlab.sim.tuning import sim_robot

__all__ = [
    "DEFAULT_GAINS",
    "BalanceFeedback",
    "CommandWalkReport",
    "FeedbackGains",
    "MujocoWalk",
    "SimModel",
    "SpeedStudy",
    "SpeedTrial",
    "TorsoPush",
    "WalkReport",
    "WalkTrace",
    "load_sim_model",
    "robot_gains",
    "sim_robot",
    "simulate_command_walk",
    "simulate_walk",
    "speed_limits",
    "walk_in_mujoco",
]
