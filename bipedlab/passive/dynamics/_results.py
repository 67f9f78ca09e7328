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
    """Swing-phase samples of one or more steps.

    Attributes
    ----------
    t : numpy.ndarray
        Sample times ``(n,)``, s (``time_unit``), from the start of the step.
    x : numpy.ndarray
        States ``(n, n_x)``, rad and rad/s.
    events : tuple of (str, float)
        Guards crossed, by name, with their times, s.
    """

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
    """The walker fell during a step.

    Attributes
    ----------
    reason : str
        A fall guard's name, a start-fall outcome, ``"no_heel_strike"`` or ``"integration_failed"``.
    time : float
        When, s from the start of the step.
    x : numpy.ndarray
        The state at the fall ``(n_x,)``, rad and rad/s.
    trajectory : Trajectory or None
        Dense samples, when asked for.
    """

    reason: str
    time: float
    x: np.ndarray
    trajectory: Trajectory | None = None
    fell: bool = field(default=True, init=False)


def new_step(
    x: np.ndarray,
    time: float,
    x_minus: np.ndarray,
    step_length: float,
    energy_loss: float,
    trajectory: Trajectory | None,
    impact_losses: tuple[tuple[str, float], ...],
) -> StepResult:
    """A :class:`StepResult` made without the frozen dataclass's ``__init__``, which sets each field
    through ``object.__setattr__`` (4 us of the 45 us of a torso step on heyoka): the hot path of
    the step map. The same object as ``StepResult(...)`` gives."""
    r = object.__new__(StepResult)
    r.__dict__.update(
        x=x,
        time=time,
        x_minus=x_minus,
        step_length=step_length,
        energy_loss=energy_loss,
        trajectory=trajectory,
        impact_losses=impact_losses,
        fell=False,
    )
    return r


def finish_step(
    model: WalkerModel,
    x_minus: np.ndarray,
    t: float,
    trajectory: Trajectory | None,
    losses: tuple[tuple[str, float], ...] = (),
) -> StepResult:
    """The jump at heel strike, shared by every backend.

    Parameters
    ----------
    model : WalkerModel
        The walker.
    x_minus : numpy.ndarray
        State just before heel strike ``(n_x,)``, rad and rad/s.
    t : float
        Step duration, s.
    trajectory : Trajectory or None
        Dense samples of the step.
    losses : tuple of (str, float)
        The energy (J) lost at the step's earlier impacts, by guard name.

    Returns
    -------
    StepResult
        With the post-impact relabelled state, the step length (m) and every impact's loss (J).
    """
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
    """A sequence of steps, stopped at a fall.

    Attributes
    ----------
    states : numpy.ndarray
        Post-impact states ``(n_steps + 1, n_x)``, the first the initial state, rad and rad/s.
    inputs : numpy.ndarray
        Input held during each step tried ``(n_tried, n_u)`` (N m; one column of 0 for no inputs).
    steps : tuple of StepResult
        The completed steps.
    fall : Fall or None
        The fall that ended the walk, if any.
    """

    states: np.ndarray
    inputs: np.ndarray
    steps: tuple[StepResult, ...]
    fall: Fall | None

    @property
    def fell(self) -> bool:
        """Whether the walk ended in a fall."""
        return self.fall is not None

    @property
    def steps_walked(self) -> int:
        """Number of completed steps."""
        return len(self.steps)


def fall_reasons(model: WalkerModel) -> tuple[str, ...]:
    """Names of the codes of :func:`walk_batch`.

    Parameters
    ----------
    model : WalkerModel
        The walker.

    Returns
    -------
    tuple of str
        ``("ok", <fall guards>..., <phases' own fall guards>..., <start falls>...,
        "no_heel_strike", "integration_failed")``: ``reasons[code]`` names a code.
    """
    phase_falls = []
    for g in model.phase_guards():
        for f in g.falls:
            if f.name not in phase_falls and f.name not in [h.name for h in model.fall_guards()]:
                phase_falls.append(f.name)
    return (
        ("ok",)
        + tuple(g.name for g in model.fall_guards())
        + tuple(phase_falls)
        + tuple(model.start_fall_names)
        + ("no_heel_strike", "integration_failed")
    )
