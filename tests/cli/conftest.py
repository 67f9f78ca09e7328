"""Fixtures of the CLI tests."""

import functools

import pytest
from cli_runner import completed_in_process


@pytest.fixture
def bipedlab_cli(capsys):
    """``bipedlab_cli(*args)``: the CLI run in-process, its ``CompletedProcess``."""
    return functools.partial(completed_in_process, capsys)
