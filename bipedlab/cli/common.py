"""Shared pieces of the CLI: the group apps, error handling, JSON and table output."""

from __future__ import annotations

import json
import math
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
    """Whether to draw a progress bar on ``stream`` (default stderr): only on a terminal. In a pipe,
    a log or a test it would leave its last frame or a blank line beside the one-line error."""
    return (stream or err_console).is_terminal


def run_app(application: typer.Typer, argv: list[str]) -> None:
    """Run ``application``; a :class:`BipedlabError` becomes one line on stderr and exit code 2."""
    try:
        application(argv, standalone_mode=False)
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
    "Q": "--q",
    "R": "--r",
}


def option_for(keyword: str) -> str:
    """The CLI option of a library keyword (``torque_limit`` -> ``--torque-limit``)."""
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
    """One JSON object on stdout."""
    sys.stdout.write(json.dumps(to_jsonable(obj)) + "\n")


def print_table(title: str, rows: list[tuple], headers: tuple[str, ...]) -> None:
    """A readable table for people."""
    table = Table(title=title)
    for h in headers:
        table.add_column(h)
    for r in rows:
        table.add_row(*[str(c) for c in r])
    console.print(table)


def parse_floats(name: str, text: str | None, n: int | None = None) -> list[float] | None:
    """Parse ``"a,b,c"`` into floats, with a :class:`ParameterError` naming ``name`` on bad input."""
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


def parse_range(name: str, text: str) -> np.ndarray:
    """Parse ``START:STOP:STEP`` (STOP inclusive within STEP/1000) into an array."""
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
    """``--model NAME|FILE``: a passive walker."""
    return typer.Option(
        default,
        "--model",
        help="Passive walker: a built-in name (torso, compass, "
        "simplest, rimless) or a walker spec file (.toml).",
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
    """``--controller none|pole|lqr|deadbeat|gain``: how the step-to-step gain is chosen."""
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
    """The passive walker ``--model`` names (a built-in name or a spec file) with the ``--param``
    values applied; an unknown key or a value out of range names ``--param KEY``."""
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
    """
    import numpy as np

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
