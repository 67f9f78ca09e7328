"""Typed exceptions of bipedlab.

Every error a user can cause derives from :class:`BipedlabError`; the CLI turns any of them into a
one-line message and exit code 2. Physics outcomes (a walker that falls) are *not* exceptions: they are
returned as :class:`bipedlab.passive.dynamics.hybrid.Fall`.
"""

from __future__ import annotations


class BipedlabError(Exception):
    """Base class of every error bipedlab raises on purpose."""


class ParameterError(BipedlabError, ValueError):
    """A parameter is outside its valid range.

    Parameters
    ----------
    name : str
        The keyword the caller passed (``slope``, ``step_length``), optionally followed by the part
        at fault (``push time``). The CLI shows the matching option (``--step-length``) instead.
    value : object
        The rejected value.
    valid : str
        The valid range in words, e.g. ``"0 < slope < 0.5 rad"``.
    """

    def __init__(self, name: str, value: object, valid: str, hint: str = ""):
        self.name, self.value, self.valid, self.hint = name, value, valid, hint
        super().__init__(self.render(name))

    def render(self, shown_name: str) -> str:
        """The message with the parameter called ``shown_name`` (the CLI shows its option name)."""
        msg = f"invalid {shown_name} = {self.value!r}: expected {self.valid}"
        return msg + (f" ({self.hint})" if self.hint else "")


class ConvergenceError(BipedlabError, RuntimeError):
    """An iterative solve (Newton, continuation) did not converge.

    Attributes
    ----------
    residuals : list[float]
        The residual norm after each iteration, so the caller can see how it went.
    """

    def __init__(self, message: str, residuals: list[float] | None = None):
        self.residuals = list(residuals or [])
        if self.residuals:
            message += f" (residual history: {', '.join(f'{r:.3g}' for r in self.residuals[-8:])})"
        super().__init__(message)


class GaitNotFoundError(ConvergenceError):
    """No period-1 gait was found where one was asked for."""


class UnreachableError(BipedlabError, ValueError):
    """A foot target lies outside the leg's workspace.

    Attributes
    ----------
    step : int | None
        Index of the footstep being executed.
    time : float | None
        Time of the sample, s.
    """

    def __init__(self, message: str, step: int | None = None, time: float | None = None):
        self.step, self.time = step, time
        where = []
        if step is not None:
            where.append(f"step {step}")
        if time is not None:
            where.append(f"t = {time:.3f} s")
        if where:
            message = f"{message} at {', '.join(where)}"
        super().__init__(message)


class PlanError(BipedlabError, ValueError):
    """A footstep plan cannot be built within the robot's limits."""


class ModelNotFoundError(BipedlabError, FileNotFoundError):
    """A robot model file (e.g. the ROBOTIS OP3 MJCF) cannot be found."""


class OptionalDependencyError(BipedlabError, ImportError):
    """An optional extra (``sim``, ``dask``, ``placo``) is needed but not installed."""

    def __init__(self, package: str, extra: str, purpose: str):
        super().__init__(
            f"{purpose} needs the '{package}' package: pip install 'bipedlab[{extra}]'"
        )


def check_range(
    name: str,
    value: float,
    low: float | None = None,
    high: float | None = None,
    *,
    low_open: bool = False,
    high_open: bool = False,
    unit: str = "",
) -> float:
    """Return ``float(value)`` or raise :class:`ParameterError` naming ``name`` and the range.

    ``low_open``/``high_open`` make the bound strict. NaN and infinities are always rejected.
    """
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ParameterError(
            name, value, _range_text(low, high, low_open, high_open, unit)
        ) from None
    ok = v == v and v not in (float("inf"), float("-inf"))
    if ok and low is not None:
        ok = v > low if low_open else v >= low
    if ok and high is not None:
        ok = v < high if high_open else v <= high
    if not ok:
        raise ParameterError(name, value, _range_text(low, high, low_open, high_open, unit))
    return v


def check_seed(seed: object, name: str = "seed") -> int:
    """Return ``int(seed)`` for a random seed ``numpy.random.default_rng`` accepts (an integer
    >= 0), or raise :class:`ParameterError` naming ``name``."""
    try:
        ok = int(seed) == seed and int(seed) >= 0  # type: ignore[call-overload]
    except (TypeError, ValueError, OverflowError):
        ok = False
    if not ok:
        raise ParameterError(name, seed, "an integer >= 0")
    return int(seed)  # type: ignore[call-overload]


def _range_text(low, high, low_open, high_open, unit) -> str:
    u = f" {unit}" if unit else ""
    if low is not None and high is not None:
        return f"{low} {'<' if low_open else '<='} value {'<' if high_open else '<='} {high}{u}"
    if low is not None:
        return f"value {'>' if low_open else '>='} {low}{u}"
    if high is not None:
        return f"value {'<' if high_open else '<='} {high}{u}"
    return f"a finite number{u}"
