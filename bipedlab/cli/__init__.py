"""The ``bipedlab`` command: a thin typer app over the Python API.

Each command group lives in its own module (``passive``, ``lipm``, ``sim``...) that registers its
commands on the group apps defined in :mod:`bipedlab.cli.common`; this module only assembles them and
turns :class:`bipedlab.errors.BipedlabError` into a one-line message with exit code 2.
"""

from __future__ import annotations

import importlib
import sys

from bipedlab.cli.common import app

# Modules that register commands. A module whose optional dependency is missing still registers its
# commands; they raise OptionalDependencyError when run.
_COMMAND_MODULES = [
    "bipedlab.cli.passive",
    "bipedlab.cli.passive_families",
    "bipedlab.cli.passive_control",
    "bipedlab.cli.passive_basin",
    "bipedlab.cli.passive_bifurcation",
    "bipedlab.cli.passive_mujoco",
    "bipedlab.cli.robot",
    "bipedlab.cli.robot_profile",
    "bipedlab.cli.lipm",
    "bipedlab.cli.sim",
    "bipedlab.cli.reproduce",
]

for _name in _COMMAND_MODULES:
    try:
        importlib.import_module(_name)
    except ModuleNotFoundError as exc:  # a group not written yet
        if exc.name != _name:
            raise


def main(argv: list[str] | None = None) -> None:
    """Console entry point."""
    from bipedlab.cli.common import run_app

    run_app(app, sys.argv[1:] if argv is None else argv)


__all__ = ["app", "main"]
