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
        Kinetic energy lost in the step's impacts, J (>= 0): heel strike plus any intermediate
        impact (a knee strike), so that the cost of transport counts them all.
    trajectory : Trajectory | None
        Dense swing-phase samples, when asked for.
    impact_losses : tuple of (str, float)
        Kinetic energy (J) lost at each impact of the step, by guard name, in order (heel strike
        last); empty where a backend reports only the total.
    """

    x: np.ndarray
    time: float
    x_minus: np.ndarray
    step_length: float
    energy_loss: float
    trajectory: Trajectory | None = None
    impact_losses: tuple[tuple[str, float], ...] = ()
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
    model: WalkerModel,
    x_minus: np.ndarray,
    t: float,
    trajectory: Trajectory | None,
    losses: tuple[tuple[str, float], ...] = (),
) -> StepResult:
    """The jump at heel strike, shared by every backend; ``losses``: the energy (J) lost at the
    step's earlier impacts, by guard name."""
    x_plus = model.impact(x_minus)
    # T+ must be evaluated with the new stance foot pinned, i.e. on the relabelled state
    t_minus = model.energy(x_minus)[0]
    t_plus = model.energy(x_plus)[0]
    heel = (model.phase_guards()[-1].name, float(t_minus - t_plus))
    losses = tuple(losses) + (heel,)
    return StepResult(
        x=x_plus,
        time=t,
        x_minus=x_minus,
        step_length=model.step_length(x_minus),
        energy_loss=float(sum(v for _, v in losses)),
        trajectory=trajectory,
        impact_losses=losses,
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
