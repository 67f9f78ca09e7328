"""Shared pieces of the CLI: the group apps, error handling, JSON and table output."""

from __future__ import annotations

import json
import math
import os
import sys
from typing import Any

import numpy as np
import typer
from rich.console import Console
from rich.table import Table

from bipedlab._io import to_jsonable
from bipedlab.errors import BipedlabError, ParameterError

app = typer.Typer(
    help="bipedlab: passive dynamic walking with a torso, its stabilizer, and 3D-LIPM walking.",
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    add_completion=False,
)
passive_app = typer.Typer(help="Planar passive dynamic walkers (paper 000).", no_args_is_help=True)
lipm_app = typer.Typer(help="3D-LIPM walking pattern generator (paper 002).", no_args_is_help=True)
sim_app = typer.Typer(help="MuJoCo physics validation of planned walks.", no_args_is_help=True)
app.add_typer(passive_app, name="passive")
app.add_typer(lipm_app, name="lipm")
app.add_typer(sim_app, name="sim")

console = Console(stderr=False)
err_console = Console(stderr=True)


def show_progress(stream: Console | None = None) -> bool:
    """Whether to draw a progress bar on ``stream``: only on a terminal.

    In a pipe, a log or a test a bar would leave its last frame or a blank line beside the one-line
    error.

    Parameters
    ----------
    stream : rich.console.Console, optional
        The console the bar would draw on (default: the stderr console).

    Returns
    -------
    bool
        True when ``stream`` is a terminal.
    """
    return (stream or err_console).is_terminal


def run_app(application: typer.Typer, argv: list[str]) -> None:
    """Run ``application`` on ``argv``, turning errors into one line on stderr and an exit code.

    A :class:`~bipedlab.errors.BipedlabError` becomes ``error: ...`` with exit code 2 (a
    :class:`~bipedlab.errors.ParameterError`'s library keyword replaced by the command's option
    name, see :func:`option_for`); a click/typer usage error the same; Ctrl-C exit code 130 with a
    note that finished work is kept. Other exceptions propagate (a bug shows its traceback).

    Parameters
    ----------
    application : typer.Typer
        The app (or group) to run.
    argv : list of str
        The command line after the program name.

    Raises
    ------
    SystemExit
        With the command's own exit code, 2 on a user error, 130 when interrupted.
    """
    try:
        code = application(argv, standalone_mode=False)
    except BipedlabError as exc:
        msg = str(exc)
        if isinstance(exc, ParameterError):
            msg = _with_option_name(exc, _leaf_options(application, argv))
        sys.stderr.write(f"error: {' '.join(msg.split())}\n")
        sys.exit(2)
    except KeyboardInterrupt:
        sys.stderr.write("interrupted: finished work is kept on disk; rerun to resume\n")
        sys.exit(130)
    except SystemExit:
        raise
    except Exception as exc:  # click usage errors (typer >= 0.20 vendors click as typer._click)
        _exit_for_usage_error(exc)
        raise
    # typer returns the code of an Exit in this mode instead of raising it, Ctrl-C's (130) too
    if isinstance(code, int) and not isinstance(code, bool) and code:
        if code == 130:
            sys.stderr.write("interrupted: finished work is kept on disk; rerun to resume\n")
        sys.exit(code)


def _exit_for_usage_error(exc: Exception) -> None:
    """Exit for a click/typer usage error (bad type, unknown or missing option); return otherwise.

    A usage error is one line on stderr (``error: Invalid value for '--slope': ...``) and exit code 2;
    ``typer.Exit``/``Abort`` keep their meaning. Both typer's own click and a standalone click count.
    """
    exit_types: tuple = (typer.Exit,)
    abort_types: tuple = (typer.Abort,)
    error_types: tuple = (typer.TyperException,)
    try:
        import click
    except ImportError:  # pragma: no cover - typer vendors click
        pass
    else:
        exit_types += (click.exceptions.Exit,)
        abort_types += (click.exceptions.Abort,)
        error_types += (click.ClickException,)
    if isinstance(exc, exit_types):
        sys.exit(exc.exit_code)
    if isinstance(exc, abort_types):
        sys.exit(130)
    if not isinstance(exc, error_types):
        return
    if type(exc).__name__ == "NoArgsIsHelpError":  # a group run bare: its help is the answer
        exc.show()
        sys.exit(2)
    msg = " ".join(exc.format_message().split())
    ctx = getattr(exc, "ctx", None)
    if ctx is not None:
        msg += f" (see '{ctx.command_path} --help')"
    sys.stderr.write(f"error: {msg}\n")
    code = getattr(exc, "exit_code", 2)
    sys.exit(code if isinstance(code, int) and code != 1 else 2)


#: library keywords whose option is not ``--`` + the keyword with ``-`` for ``_`` (the one such map)
OPTION_FLAGS = {
    "n_random": "--random",
    "n_steps": "--steps",
    "tile_size": "--tile",
    "n_transient": "--transient",
    "n_keep": "--keep",
    "perturbation": "--perturb",
    "x0": "--state",
    "guess": "--state",
    "slopes": "--slopes",
    "slope_range": "--slopes",
    "max_slope_step": "--slopes",
    "Q": "--q",
    "R": "--r",
    "sections": "--section",
}


def option_for(keyword: str) -> str:
    """The CLI option of a library keyword (``torque_limit`` -> ``--torque-limit``).

    Parameters
    ----------
    keyword : str
        A keyword argument name of a library function.

    Returns
    -------
    str
        The option from :data:`OPTION_FLAGS` where the two differ, else ``--`` + the keyword in lower
        case with ``_`` as ``-``.
    """
    return OPTION_FLAGS.get(keyword, "--" + keyword.lower().replace("_", "-"))


def _leaf_options(application: typer.Typer, argv: list[str]) -> set[str]:
    """The option names (``--slope``...) of the command that ``argv`` runs; empty if unknown."""
    try:
        cmd = typer.main.get_command(application)
        for token in argv:
            sub = getattr(cmd, "commands", None)
            if sub is None:  # the command itself: the rest are its options
                break
            if token in sub:
                cmd = sub[token]
            elif not token.startswith("-"):
                return set()
        return {
            o
            for p in getattr(cmd, "params", ())
            for o in getattr(p, "opts", ())
            if o.startswith("--")
        }
    except Exception:  # noqa: BLE001 - only a nicer message is at stake
        return set()


def _with_option_name(exc: ParameterError, options: set[str]) -> str:
    """The message of ``exc`` naming the option the user typed or can type (``--slope``,
    ``--torque-limit``, ``--push time``) instead of the library keyword, when the command has it."""
    name = str(exc.name)
    # "push.step" or "push step": the keyword, then the part of it at fault
    keyword, _, rest = name.replace(".", " ", 1).partition(" ")
    if name.startswith("-") or not keyword.isidentifier():
        return str(exc)
    flag = option_for(keyword)
    option = next(
        (c for c in (flag, flag + "s") if c in options), None
    )  # generator -> --generators
    if option is None:
        return str(exc)
    return exc.render(f"{option} {rest}" if rest else option)


def print_json(obj: Any) -> None:
    """Print ``obj`` as one JSON object on one line of stdout.

    Parameters
    ----------
    obj : object
        Converted by :func:`bipedlab._io.to_jsonable` (numpy types, dataclasses, NaN as null).
    """
    sys.stdout.write(json.dumps(to_jsonable(obj)) + "\n")


def print_table(title: str, rows: list[tuple], headers: tuple[str, ...]) -> None:
    """Print a table for people (rich) on stdout.

    Parameters
    ----------
    title : str
        Shown above the table.
    rows : list of tuple
        One tuple per row; each cell is shown with ``str``.
    headers : tuple of str
        Column headers, one per cell of a row.
    """
    table = Table(title=title)
    for h in headers:
        table.add_column(h)
    for r in rows:
        table.add_row(*[str(c) for c in r])
    console.print(table)


def parse_floats(name: str, text: str | None, n: int | None = None) -> list[float] | None:
    """Parse ``"a,b,c"`` into floats.

    Parameters
    ----------
    name : str
        The option the text came from, named in the error (e.g. ``"--poles"``).
    text : str or None
        Comma-separated numbers; empty items are skipped.
    n : int, optional
        The exact count required.

    Returns
    -------
    list of float or None
        The numbers, or None when ``text`` is None.

    Raises
    ------
    ParameterError
        Naming ``name``: a non-number, a wrong count, or a non-finite value.
    """
    if text is None:
        return None
    try:
        vals = [float(s) for s in text.split(",") if s.strip() != ""]
    except ValueError:
        raise ParameterError(name, text, "comma-separated numbers") from None
    if n is not None and len(vals) != n:
        raise ParameterError(name, text, f"exactly {n} comma-separated numbers (got {len(vals)})")
    if any(not math.isfinite(v) for v in vals):
        raise ParameterError(name, text, "finite numbers")
    return vals


def refuse_options(given: dict[str, Any], valid: str) -> None:
    """Refuse the first option that was given where it does not apply (its value not None).

    Parameters
    ----------
    given : dict
        Option name -> its value, None when not given (a flag: ``True`` or None).
    valid : str
        What is valid instead, for the error.

    Raises
    ------
    ParameterError
        Naming the first option given.
    """
    for name, value in given.items():
        if value is not None:
            raise ParameterError(
                name, str(value) if isinstance(value, os.PathLike) else value, valid
            )


def parse_range(name: str, text: str) -> np.ndarray:
    """Parse ``START:STOP:STEP`` into the array of values, STOP included (within STEP/1e9).

    Parameters
    ----------
    name : str
        The option the text came from, named in the error.
    text : str
        E.g. ``"0.01:0.15:0.01"``; in the option's unit.

    Returns
    -------
    numpy.ndarray
        ``START + STEP * k`` for ``k = 0, 1, ...`` up to STOP; at most 100000 values.

    Raises
    ------
    ParameterError
        Naming ``name``: not three finite numbers, ``STEP <= 0``, ``STOP < START``, or too many
        values.
    """
    parts = text.split(":")
    if len(parts) != 3:
        raise ParameterError(name, text, "START:STOP:STEP, e.g. 0.01:0.15:0.01")
    try:
        start, stop, step = (float(p) for p in parts)
    except ValueError:
        raise ParameterError(name, text, "START:STOP:STEP with numbers") from None
    if not all(math.isfinite(v) for v in (start, stop, step)):
        raise ParameterError(name, text, "START:STOP:STEP with finite numbers")
    if not (step > 0 and stop >= start):
        raise ParameterError(name, text, "STEP > 0 and STOP >= START")
    n = int(math.floor((stop - start) / step + 1e-9)) + 1
    if n > 100000:
        raise ParameterError(name, text, "at most 100000 values")
    return start + step * np.arange(n)


# -- options shared by several commands: each defined once, so a flag means one thing everywhere ---


def model_option(default: str = "torso") -> Any:
    """The ``--model NAME|FILE`` option: a passive walker (a built-in name or a walker spec file).

    Parameters
    ----------
    default : str
        The walker when the option is not given.

    Returns
    -------
    typer.models.OptionInfo
        The option, for a command parameter's default.
    """
    return typer.Option(
        default,
        "--model",
        # the names of bipedlab.passive.models.MODELS, written out (importing the registry here would
        # slow every command's start by ~0.4 s); a test keeps the two in step
        help="Passive walker: a built-in name (torso, compass, simplest, rimless, kneed; "
        "'bipedlab passive models' describes them) or a walker spec file (.toml).",
    )


SLOPE_OPTION = typer.Option(
    0.05,
    "--slope",
    help="Ground slope, rad (torso walker: 0 < slope < 0.5; each model declares its range).",
)
GAIT_OPTION = typer.Option("long", "--gait", help="Gait family: long or short (by period).")
JSON_OPTION = typer.Option(False, "--json", help="One JSON object on stdout.")
CONTROLLER_KINDS = ("none", "pole", "lqr", "deadbeat", "gain")


def controller_option(default: str = "none") -> Any:
    """The ``--controller none|pole|lqr|deadbeat|gain`` option: how the step-to-step gain is chosen.

    Its arguments are ``--poles`` (pole), ``--q``/``--r`` (lqr) and ``--gain`` (gain); see
    :func:`controller_design`.

    Parameters
    ----------
    default : str
        The controller when the option is not given, one of :data:`CONTROLLER_KINDS`.

    Returns
    -------
    typer.models.OptionInfo
        The option, for a command parameter's default.
    """
    return typer.Option(
        default,
        "--controller",
        help="Step-to-step feedback u_k = u* - L (x_k - x*), "
        "recomputed at each heel strike: none (passive), pole (pole placement at "
        "--poles), lqr (weights --q, --r), deadbeat, or gain (the explicit --gain).",
    )


POLES_OPTION = typer.Option(
    None,
    "--poles",
    help="With --controller pole: closed-loop poles "
    "p1,...,pn (|p| < 1; one of them 0, the uncontrollable mode) or n-1 of "
    "them. Default: the paper's 0,0.1,0.2,0.3,0.4,0.5.",
)
GAIN_OPTION = typer.Option(
    None, "--gain", help="With --controller gain: the gain L1,...,Ln (u = u* - L (x - x*))."
)
Q_OPTION = typer.Option(
    None,
    "--q",
    help="With --controller lqr: diagonal of the state weight Q, n numbers (default all 1).",
)
R_OPTION = typer.Option(
    None, "--r", help="With --controller lqr: input weight R, 1/(N m)^2 (> 0; default 1)."
)


PARAM_OPTION = typer.Option(
    None,
    "--param",
    help="KEY=VALUE: set a parameter of the --model walker "
    "(repeatable), checked against its declared range; 'bipedlab passive "
    "models' lists them.",
)


def load_model(name: str, param: list[str] | None = None) -> Any:
    """The passive walker ``--model`` names, with the ``--param`` values applied.

    Parameters
    ----------
    name : str
        A built-in walker name or a walker spec file (.toml).
    param : list of str, optional
        ``KEY=VALUE`` items, each a parameter of that walker, checked against its declared range.

    Returns
    -------
    WalkerModel
        The walker.

    Raises
    ------
    ParameterError
        For an item not of the form ``KEY=VALUE`` (naming ``--param``), an unknown key or a value
        out of range (naming ``--param KEY``), or an unknown walker, a path that is not a readable
        ``.toml`` file or a malformed spec (naming ``model``: ``--model`` on the command line).
    """
    from bipedlab.passive.models import SpecError
    from bipedlab.passive.models import load_model as load_walker

    values: dict[str, str] = {}
    for item in param or ():
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise ParameterError("--param", item, "KEY=VALUE, e.g. m_u=8")
        values[key.strip()] = value.strip()
    try:
        return load_walker(name, values)
    except ParameterError as exc:
        if exc.name in values:
            raise ParameterError(f"--param {exc.name}", exc.value, exc.valid, exc.hint) from None
        raise
    except SpecError as exc:  # the file's line and key, under the option's name
        raise ParameterError("model", name, "a valid walker spec", str(exc)) from None


def controller_design(
    model: Any,
    controller: str,
    poles: str | None = None,
    gain: str | None = None,
    q: str | None = None,
    r: float | None = None,
) -> dict[str, Any]:
    """The keywords of :func:`bipedlab.passive.control.stabilize` that the controller options give.

    Only parsing happens here (text to numbers); which combinations are valid is the library's to
    say, by keyword, and :func:`run_app` shows its error with the option names.

    Parameters
    ----------
    model : WalkerModel
        The walker, for the sizes: ``n_x`` states, ``n_u`` inputs.
    controller : str
        One of :data:`CONTROLLER_KINDS`.
    poles : str, optional
        ``--poles``: comma-separated closed-loop poles (dimensionless, ``|p| < 1``).
    gain : str, optional
        ``--gain``: the gain L, ``n_x * max(n_u, 1)`` comma-separated numbers (N m per rad, per
        rad/s).
    q : str, optional
        ``--q``: the diagonal of the LQR state weight Q, ``n_x`` numbers.
    r : float, optional
        ``--r``: the LQR input weight R, 1/(N m)^2.

    Returns
    -------
    dict
        ``controller`` and those of ``poles``, ``gain``, ``Q`` (an ``n_x`` x ``n_x`` diagonal array)
        and ``R`` that were given.

    Raises
    ------
    ParameterError
        Naming the option, for text that is not the required count of finite numbers.
    """
    kw: dict[str, Any] = {"controller": controller}
    if poles is not None:
        kw["poles"] = parse_floats("--poles", poles)
    if gain is not None:
        kw["gain"] = parse_floats("--gain", gain, model.n_x * max(model.n_u, 1))
    if q is not None:
        kw["Q"] = np.diag(parse_floats("--q", q, model.n_x))
    if r is not None:
        kw["R"] = r
    return kw
