"""``bipedlab reproduce``: the report has every table, renders in a real browser, and is the same
whether its sections run in parallel processes or one after the other.

The report built here is the quick one (:func:`bipedlab.report.section_names` ``(quick=True)``, each
section in its short form); with ``BIPEDLAB_FULL=1`` every section, in its short form.
"""

import json
import os
import re
import shutil
import subprocess

import pytest

from bipedlab.report import reproduce, section_names

BROWSERS = ("chromium", "chromium-browser", "google-chrome")
FULL = os.environ.get("BIPEDLAB_FULL") == "1"


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    """The report, its sections in this process (one after the other)."""
    out = tmp_path_factory.mktemp("out")
    path, sections = reproduce(out, quick=True, sections=section_names() if FULL else None, jobs=1)
    return out, path, sections


def test_report_has_every_paper_table_with_our_value_beside_each_printed_number(report):
    out, path, sections = report
    text = path.read_text()
    for sec in sections:
        if sec.skipped:
            continue
        for t in sec.tables:
            assert f'id="{t.name}"' in text
            assert (out / f"{t.name}.csv").exists()
            for r in t.rows:
                assert r.ours == r.ours  # not NaN
                if r.ok is not None:
                    assert r.ok, f"{t.name}: {r.quantity} paper {r.printed} ours {r.ours}"
    assert (out / "report.json").exists()
    names = [t.name for s in sections for t in s.tables]
    assert "passive_gait" in names
    # every registered section is in the report: run, or listed as skipped with the reason
    assert len(sections) == len(section_names())
    ran = [s for s in sections if not s.skipped]
    assert len(ran) == len(section_names() if FULL else section_names(quick=True))
    if not FULL:
        left_out = [s for s in sections if s.skipped]
        assert all("not in the quick report" in s.skipped for s in left_out)
        assert f"Skipped: {left_out[0].skipped}" in text
    timings = json.loads((out / "timings.json").read_text())
    assert timings["jobs"] == 1 and set(timings["sections"]) == set(
        section_names() if FULL else section_names(quick=True)
    )
    assert set(timings["cpu"]) == set(timings["sections"])
    assert all(s.seconds > 0 and s.cpu_seconds > 0 for s in ran)


def test_the_parallel_report_is_the_serial_one_byte_for_byte(report, tmp_path):
    """Two sections again, on two worker processes: the same tables, raw data and figures, to the
    bit, and progress told as they finish."""
    out, _, sections = report
    said = []
    _, parallel = reproduce(
        tmp_path, quick=True, sections=["passive_gait", "lipm"], jobs=2, progress=said.append
    )
    assert said[0] == "[0/2 done on 2 processes] left: passive_gait, lipm"  # longest first
    assert json.loads((tmp_path / "timings.json").read_text())["jobs"] == 2
    again = [s for s in parallel if not s.skipped]
    assert len(again) == 2
    ours = json.loads((out / "report.json").read_text())
    theirs = json.loads((tmp_path / "report.json").read_text())
    for sec in again:
        assert theirs[sec.title] == ours[sec.title]
        for t in sec.tables:
            name = f"{t.name}.csv"
            assert (tmp_path / name).read_bytes() == (out / name).read_bytes(), name
        for _, fig in sec.figures:
            assert fig.read_bytes() == (out / fig.relative_to(tmp_path)).read_bytes(), fig.name


def test_report_renders_in_headless_chromium_with_every_image_loaded(report):
    out, path, _ = report
    browser = next((shutil.which(b) for b in BROWSERS if shutil.which(b)), None)
    if browser is None:
        pytest.skip("no chromium on this machine (CI installs Debian's chromium in .ci/run)")
    flags = [
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        f"--user-data-dir={out / 'chromium-profile'}",
        "--virtual-time-budget=10000",
    ]
    dom = subprocess.run(
        [browser, *flags, "--dump-dom", path.as_uri()], capture_output=True, text=True, timeout=120
    ).stdout
    m = re.search(r'data-images-loaded="(\d+)/(\d+)"', dom)
    assert m, "the page's load script did not run"
    assert m.group(1) == m.group(2)
    assert dom.count("<table") == path.read_text().count("<table")
    shot = out / "report.png"
    subprocess.run(
        [browser, *flags, "--window-size=1200,2400", f"--screenshot={shot}", path.as_uri()],
        capture_output=True,
        timeout=120,
    )
    assert shot.exists() and shot.stat().st_size > 10_000


def test_the_docs_name_every_section():
    from pathlib import Path

    text = (Path(__file__).parents[1] / "docs" / "papers.rst").read_text()
    for name in section_names():
        assert f"``{name}``" in text, name


@pytest.fixture
def extra_sections(tmp_path, monkeypatch):
    """Two sections of a module of the user's own (importable by the worker processes): one that
    fails, one whose optional package is missing."""
    import importlib
    import sys

    from bipedlab import report as R

    (tmp_path / "user_sections.py").write_text(
        "def failing_section(out, quick):\n"
        "    '''A section with a bug.'''\n"
        "    raise RuntimeError('a bug in the section')\n\n\n"
        "def needs_pkg_section(out, quick):\n"
        "    '''A section that needs a package this machine lacks.'''\n"
        "    import a_package_nobody_installed  # noqa: F401\n"
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    mod = importlib.import_module("user_sections")
    section_names()  # the built-in sections registered first, then a copy to add to
    monkeypatch.setattr(R, "SECTIONS", list(R.SECTIONS))
    R.register_section(mod.failing_section, in_quick=False)
    R.register_section(mod.needs_pkg_section, in_quick=False)
    yield
    sys.modules.pop("user_sections", None)


@pytest.mark.parametrize("jobs", [1, 2])
def test_a_failing_section_fails_the_report_and_a_missing_package_skips_it(
    extra_sections, tmp_path, jobs
):
    with pytest.raises(RuntimeError, match="a bug in the section"):
        reproduce(tmp_path / "a", sections=["failing", "lipm"], jobs=jobs)
    assert not (tmp_path / "a" / "report.html").exists()
    _, sections = reproduce(tmp_path / "b", sections=["needs_pkg", "lipm"], jobs=jobs)
    (skipped,) = [s for s in sections if s.title.startswith("A section that needs")]
    assert "optional dependency missing" in skipped.skipped
    assert "a_package_nobody_installed" in skipped.skipped
    assert any(s.tables for s in sections)  # lipm ran beside it


def test_free_cores_is_between_one_and_the_usable_cores():
    from bipedlab.report import free_cores

    usable = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    assert 1 <= free_cores() <= usable
