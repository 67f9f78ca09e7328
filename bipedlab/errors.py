"""Typed exceptions of bipedlab.

Every error a user can cause derives from :class:`BipedlabError`; the CLI turns any of them into a
one-line message and exit code 2. Physics outcomes (a walker that falls) are *not* exceptions: they are
returned as :class:`bipedlab.passive.dynamics.hybrid.Fall`.
"""

from __future__ import annotations


class BipedlabError(Exception):
    """Base class of every error bipedlab raises on purpose.

    Catch it to handle any user-caused error; the CLI turns it into a one-line message and exit code 2.
    Subclasses also derive from the matching built-in (``ValueError``, ``RuntimeError``,
    ``FileNotFoundError``, ``ImportError``), so generic handlers keep working.
    """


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
        """The message, naming the parameter as ``shown_name``.

        Parameters
        ----------
        shown_name : str
            How to call the parameter: the keyword (the library) or the option (``--step-length``, the
            CLI).

        Returns
        -------
        str
            ``"invalid <shown_name> = <value>: expected <valid>"``, with the hint in parentheses if any.
        """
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
    """No period-1 gait was found where one was asked for.

    A :class:`ConvergenceError`: ``residuals`` holds the Newton residual history of the failed search.
    """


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
    """A footstep plan cannot be built within the robot's limits.

    Raised, for example, when a path needs a step longer or a turn sharper than the robot's gait limits
    allow, or when two soles would overlap.
    """


class ModelNotFoundError(BipedlabError, FileNotFoundError):
    """A robot model file, or a part of it that bipedlab needs, cannot be found.

    Raised for a missing model file (e.g. the ROBOTIS OP3 MJCF) and for a model that lacks what a
    simulation needs: a named joint or body, a position servo on a leg joint, a foot collision geom,
    a floor plane.
    """


class OptionalDependencyError(BipedlabError, ImportError):
    """An optional extra (``sim``, ``dask``, ``placo``) is needed but not installed.

    Parameters
    ----------
    package : str
        The missing importable package (``mujoco``).
    extra : str
        The bipedlab extra that installs it; the message says ``pip install 'bipedlab[<extra>]'``.
    purpose : str
        What needed it, shown first in the message (``"MuJoCo simulation"``).
    """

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
    """Check that ``value`` is a finite number within a range.

    Parameters
    ----------
    name : str
        The keyword the value came from, named in the error.
    value : float
        The value to check (anything ``float()`` accepts).
    low, high : float, optional
        The bounds; ``None``: unbounded on that side.
    low_open, high_open : bool
        Make the bound strict (``low < value`` instead of ``low <= value``).
    unit : str
        Unit shown after the range in the error (``"rad"``).

    Returns
    -------
    float
        ``float(value)``.

    Raises
    ------
    ParameterError
        If ``value`` is not a number, is NaN or infinite, or lies outside the range.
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
    """Check a random seed: an integer >= 0, as ``numpy.random.default_rng`` accepts.

    Parameters
    ----------
    seed : object
        The value to check; ``3.0`` passes, ``3.5`` and ``-1`` do not.
    name : str
        The keyword named in the error.

    Returns
    -------
    int
        ``int(seed)``.

    Raises
    ------
    ParameterError
        If ``seed`` is not a non-negative integer.
    """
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
