"""The outcomes of the step map (shared by every backend) and the jump at heel strike."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from bipedlab.passive.models.base import WalkerModel

#: default tolerances of the fast backend (heyoka's ``tol`` is the smaller of the two)
DEFAULT_RTOL = 1e-10
DEFAULT_ATOL = 1e-10
#: default tolerances of the scipy reference backend
REFERENCE_TOL = 1e-12
DEFAULT_T_MAX = 5.0  # s: no heel strike within this is a fall
DENSE_DT = 1e-3  # s: sampling of the dense trajectory


@dataclass(frozen=True)
class Trajectory:
    """Swing-phase samples of one or more steps: ``t`` (n,), s and ``x`` (n, n_x)."""

    t: np.ndarray
    x: np.ndarray
    events: tuple[tuple[str, float], ...] = ()


@dataclass(frozen=True)
class StepResult:
    """One completed step.

    Attributes
    ----------
    x : ndarray (n_x,)
        State just after heel strike (relabelled): the next step's initial state.
    time : float
        Step duration, s.
    x_minus : ndarray (n_x,)
        State just before heel strike.
    step_length : float
        Distance between the feet at heel strike, m.
    energy_loss : float
        Kinetic energy lost at impact, J (>= 0).
    trajectory : Trajectory | None
        Dense swing-phase samples, when asked for.
    """

    x: np.ndarray
    time: float
    x_minus: np.ndarray
    step_length: float
    energy_loss: float
    trajectory: Trajectory | None = None
    fell: bool = field(default=False, init=False)


@dataclass(frozen=True)
class Fall:
    """The walker fell during a step: ``reason`` (guard name or ``"no_heel_strike"``) at ``time`` (s)."""

    reason: str
    time: float
    x: np.ndarray
    trajectory: Trajectory | None = None
    fell: bool = field(default=True, init=False)


def finish_step(
    model: WalkerModel, x_minus: np.ndarray, t: float, trajectory: Trajectory | None
) -> StepResult:
    """The jump at heel strike, shared by every backend."""
    x_plus = model.impact(x_minus)
    # T+ must be evaluated with the new stance foot pinned, i.e. on the relabelled state
    t_minus = model.energy(x_minus)[0]
    t_plus = model.energy(x_plus)[0]
    return StepResult(
        x=x_plus,
        time=t,
        x_minus=x_minus,
        step_length=model.step_length(x_minus),
        energy_loss=float(t_minus - t_plus),
        trajectory=trajectory,
    )


@dataclass(frozen=True)
class Walk:
    """A sequence of steps: ``states`` (n_steps + 1, n_x) post-impact states, and the fall if any."""

    states: np.ndarray
    inputs: np.ndarray
    steps: tuple[StepResult, ...]
    fall: Fall | None

    @property
    def fell(self) -> bool:
        return self.fall is not None

    @property
    def steps_walked(self) -> int:
        return len(self.steps)
