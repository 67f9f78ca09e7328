"""Run the ``bipedlab`` CLI in-process, as the console script does (shared by the CLI tests).

In-process runs skip the ~2 s an interpreter takes to start and import bipedlab; each command group
keeps one test that runs the real entry point (``python -m bipedlab``) in a subprocess, for the
console script and its exit codes.
"""

import subprocess

from bipedlab.cli import main


def run_in_process(capsys, *args):
    """``(exit code, stdout, stderr)`` of ``bipedlab ARGS``."""
    try:
        main(list(args))
        code = 0
    except SystemExit as exc:
        code = exc.code or 0
    out, err = capsys.readouterr()
    return code, out, err


def completed_in_process(capsys, *args) -> subprocess.CompletedProcess:
    """``bipedlab ARGS`` run in-process, as the :class:`subprocess.CompletedProcess` a subprocess
    run gives (``returncode``, ``stdout``, ``stderr``)."""
    code, out, err = run_in_process(capsys, *args)
    return subprocess.CompletedProcess(["bipedlab", *args], code, out, err)
