"""``bipedlab reproduce``: the report has every table, and renders in a real browser."""

import re
import shutil
import subprocess

import pytest

from bipedlab.report import reproduce

BROWSERS = ("chromium", "chromium-browser", "google-chrome")


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("out")
    path, sections = reproduce(out, quick=True)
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
