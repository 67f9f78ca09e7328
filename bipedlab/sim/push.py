"""A push: a short horizontal force on the torso, sized by its impulse, at a time or a gait phase."""

from __future__ import annotations

import math
from dataclasses import dataclass

from bipedlab.errors import ParameterError, check_range

DEFAULT_PUSH_DURATION = 0.1
"""How long a push lasts, s: short against the step time, long against the physics step."""


@dataclass(frozen=True)
class TorsoPush:
    """A constant horizontal force on the torso's CoM for ``duration``, along or across its heading.

    It starts at a walk time (``time``) or at a gait phase: during step ``step`` (footsteps landed so
    far) once ``phase`` of it has elapsed (the controller's :meth:`~bipedlab.sim.controller.
    Controller.gait_phase`).

    Attributes
    ----------
    impulse : float
        Force times duration, N s; positive toward the robot's left (lateral) or front (forward).
    time : float or None
        Start of the push after the walk starts, s; ``None`` for a push at a gait phase.
    direction : str
        ``"lateral"`` (across the torso's heading) or ``"forward"`` (along it).
    duration : float
        s.
    step : int or None
        The step during which a push at a gait phase starts.
    phase : float or None
        Share of that step elapsed when it starts, in [0, 1).
    """

    impulse: float
    time: float | None
    direction: str = "lateral"
    duration: float = DEFAULT_PUSH_DURATION
    step: int | None = None
    phase: float | None = None

    def __post_init__(self):
        check_range("push impulse", self.impulse, -100.0, 100.0, unit="N s")
        if (self.time is None) == (self.step is None):
            raise ParameterError("push", self, "a time, or a step and a phase")
        if self.time is not None:
            check_range("push time", self.time, 0.0, None, unit="s")
        else:
            check_range("push step", self.step, 0, None)
            check_range(
                "push phase", 0.0 if self.phase is None else self.phase, 0.0, 1.0, high_open=True
            )
        check_range("push duration", self.duration, 0.0, 10.0, low_open=True, unit="s")
        if self.direction not in ("lateral", "forward"):
            raise ParameterError("push direction", self.direction, "'lateral' or 'forward'")

    @classmethod
    def at_phase(
        cls,
        impulse: float,
        step: int,
        phase: float,
        direction: str = "lateral",
        duration: float = DEFAULT_PUSH_DURATION,
    ) -> TorsoPush:
        """A push that starts once ``phase`` of step ``step`` has elapsed (see the class)."""
        return cls(impulse, None, direction, duration, int(step), float(phase))

    @property
    def force(self) -> float:
        """Magnitude of the force while it acts (signed), N."""
        return self.impulse / self.duration

    def active(self, t: float) -> bool:
        """Whether the push acts at walk time ``t``.

        Parameters
        ----------
        t : float
            Time since the walk started, s.

        Returns
        -------
        bool
            True for ``time <= t < time + duration``.
        """
        return self.time is not None and self.time <= t < self.time + self.duration

    @classmethod
    def parse(cls, text: str) -> TorsoPush:
        """A push from its command-line form.

        Parameters
        ----------
        text : str
            ``"IMPULSE@TIME"`` (N s @ s, e.g. ``0.3@4.5``; a negative impulse pushes to the right),
            optionally ``":forward"`` at the end for a push from behind.

        Returns
        -------
        TorsoPush
            With the default duration.

        Raises
        ------
        ParameterError
            On anything else, or a value out of range.
        """
        spec = (
            "NEWTON_SECONDS@TIME[:forward], e.g. 0.3@4.5 (a lateral push of 0.3 N s at t = 4.5 s)"
        )
        body, _, direction = str(text).strip().partition(":")
        impulse, at, when = body.partition("@")
        try:
            values = float(impulse), float(when)
        except ValueError:
            raise ParameterError("push", text, spec) from None
        if not at or not all(math.isfinite(v) for v in values):
            raise ParameterError("push", text, spec)
        return cls(values[0], values[1], direction or "lateral")

    def describe(self) -> str:
        """The push in words, e.g. ``+0.3 N s lateral at t = 4.5 s``.

        Returns
        -------
        str
            The signed impulse (N s), the direction and the start time (s); the duration is left out.
        """
        if self.time is None:
            return f"{self.impulse:+g} N s {self.direction} at {self.phase:g} of step {self.step}"
        return f"{self.impulse:+g} N s {self.direction} at t = {self.time:g} s"
