"""Test-session settings shared by every folder.

Tests marked ``@pytest.mark.slow`` (full families, full-distance walks, 100-step closed loops) run only
with ``BIPEDLAB_FULL=1`` (``make test-full``); the default run, which CI uses, keeps a short form of
each of them.
"""

import os

import pytest


def pytest_collection_modifyitems(config, items):
    if os.environ.get("BIPEDLAB_FULL") == "1":
        return
    skip = pytest.mark.skip(reason="slow: runs with BIPEDLAB_FULL=1 (make test-full)")
    for item in items:
        if "slow" in item.keywords:
            item.add_marker(skip)


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    """A test (or fixture) that needs a robot model file from ``../shared/models`` (or its
    environment variable) which is absent on this machine is reported as skipped, with the
    loader's message as the reason, instead of failing: the project's rule for shared files."""
    from bipedlab.errors import ModelNotFoundError

    outcome = yield
    report = outcome.get_result()
    if call.excinfo is not None and call.excinfo.errisinstance(ModelNotFoundError):
        report.outcome = "skipped"
        path, line, _ = item.location
        report.longrepr = (str(path), (line or 0) + 1, f"Skipped: {call.excinfo.value}")
