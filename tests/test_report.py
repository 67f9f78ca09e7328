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
    """The report, its sections on two worker processes."""
    out = tmp_path_factory.mktemp("out")
    path, sections = reproduce(out, quick=True, sections=section_names() if FULL else None, jobs=2)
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
    assert timings["jobs"] == 2 and set(timings["sections"]) == set(
        section_names() if FULL else section_names(quick=True)
    )
    assert set(timings["cpu"]) == set(timings["sections"])
    assert all(s.seconds > 0 and s.cpu_seconds > 0 for s in ran)


def test_the_parallel_report_is_the_serial_one_byte_for_byte(report, tmp_path):
    """Two sections again, in this process: the same tables, raw data and figures, to the bit."""
    out, _, sections = report
    _, serial = reproduce(tmp_path, quick=True, sections=["passive_gait", "lipm"], jobs=1)
    again = [s for s in serial if not s.skipped]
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
