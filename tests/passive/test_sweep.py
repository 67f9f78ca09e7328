"""The slope sweep: rows, absent gaits, the CSV written row by row, and resuming it."""

import csv
import os

import numpy as np
import pytest

from bipedlab.errors import ParameterError
from bipedlab.passive.analysis.sweeps import columns, parse_gaits, read_sweep, rows_to_arrays, sweep
from bipedlab.passive.models import TorsoWalker

FULL = os.environ.get("BIPEDLAB_FULL") == "1"
LONG = np.array(
    [
        -0.19696976467079452,
        0.29696976467079456,
        -0.037919878171581024,
        1.0619490384040735,
        0.35413485318004817,
        -0.6045017488998072,
    ]
)
SHORT = np.array(
    [
        -0.1917635360331305,
        0.29176353603313054,
        -0.018297120491577716,
        1.182005965673976,
        0.614762668847947,
        -0.5947726235381827,
    ]
)
STARTS = {"long": LONG, "short": SHORT}


@pytest.fixture(scope="module")
def model():
    return TorsoWalker()


@pytest.fixture(scope="module")
def full_run(model, tmp_path_factory):
    out = tmp_path_factory.mktemp("sweep") / "sweep.csv"
    rows = sweep(model, [0.05, 0.055], "long", out=out, starts=STARTS)
    return out, rows


def test_rows_have_the_documented_columns_and_values(model, full_run):
    out, rows = full_run
    assert [(r["gait"], r["slope"]) for r in rows] == [("long", 0.05), ("long", 0.055)]
    r = rows[0]
    assert r["exists"] and r["period"] == pytest.approx(0.71753, abs=1e-5)
    assert r["step_length"] == pytest.approx(0.48893, abs=1e-5)
    assert r["speed"] == pytest.approx(r["step_length"] / r["period"])
    assert r["cost_of_transport"] == pytest.approx(
        np.sin(0.05), rel=1e-6
    )  # passive: COT = sin(slope)
    assert r["max_abs_eigenvalue"] == pytest.approx(68.89246, abs=5e-5) and r["stable"] is False
    assert r["retraction"] is True and r["retraction_angle"] > 0.1
    assert np.allclose(r["state"], LONG, atol=1e-9) and r["state_names"] == list(model.state_names)
    with open(out, newline="") as fh:
        recs = list(csv.reader(fh))
    assert tuple(recs[0]) == columns(model) and len(recs) == 3
    assert read_sweep(out, model) == rows  # floats round-trip exactly


def test_resume_after_a_partial_write_gives_the_identical_file(model, full_run, tmp_path):
    out, rows = full_run
    text = out.read_text()
    lines = text.splitlines(keepends=True)
    part = tmp_path / "sweep.csv"
    part.write_text(lines[0] + lines[1] + lines[2][:40])  # killed in the middle of row 2
    seen = []
    again = sweep(
        model,
        [0.05, 0.055],
        "long",
        out=part,
        starts=STARTS,
        progress=lambda row, done, total: seen.append((done, total)),
    )
    assert part.read_text() == text
    assert again == rows and seen == [(1, 2), (2, 2)]
    # a finished file is not touched again
    sweep(model, [0.05, 0.055], "long", out=part, starts=STARTS)
    assert part.read_text() == text


def test_absent_family_gives_rows_with_a_reason(model, tmp_path):
    bogus = {"short": np.array([-0.45, 0.55, 0.0, 0.2, -2.0, 0.0])}  # falls at once: no short gait
    out = tmp_path / "absent.csv"
    rows = sweep(model, [0.05, 0.06], "short", out=out, starts=bogus)
    assert [r["exists"] for r in rows] == [False, False]
    assert all(r["note"] and r["period"] is None and r["state"] is None for r in rows)
    assert rows[1]["note"] == rows[0]["note"]  # above the reference an absent family stays absent
    rec = list(csv.DictReader(open(out, newline="")))
    assert rec[0]["exists"] == "false" and rec[0]["period"] == "" and rec[0]["note"]
    a = rows_to_arrays(rows, "short")
    assert a["slope"].size == 0


def test_bad_input(model, tmp_path):
    with pytest.raises(ParameterError, match="gait"):
        parse_gaits("fast")
    assert parse_gaits("both") == ("long", "short")
    with pytest.raises(ParameterError, match="slopes"):
        sweep(model, [0.6], "long", starts=STARTS)
    with pytest.raises(ParameterError, match="slopes"):
        sweep(model, [], "long", starts=STARTS)
    wrong = tmp_path / "other.csv"
    wrong.write_text("a,b,c\n1,2,3\n")
    with pytest.raises(ParameterError, match="out"):
        sweep(model, [0.05], "long", out=wrong, starts=STARTS)
    blocker = tmp_path / "file"
    blocker.write_text("x")
    with pytest.raises(ParameterError, match="out"):
        sweep(model, [0.05], "long", out=blocker / "sweep.csv", starts=STARTS)
    with pytest.raises(ParameterError, match="out"):
        sweep(model, [0.05], "long", out=tmp_path, starts=STARTS)


@pytest.mark.slow
@pytest.mark.skipif(not FULL, reason="slow: runs with BIPEDLAB_FULL=1")
def test_full_sweep_shows_the_papers_trends(model, tmp_path):
    slopes = np.round(np.arange(0.01, 0.1501, 0.01), 10)
    rows = sweep(model, slopes, "both", out=tmp_path / "s.csv")
    L, S = rows_to_arrays(rows, "long"), rows_to_arrays(rows, "short")
    assert len(L["slope"]) == len(S["slope"]) == len(slopes)
    assert np.all(np.diff(L["period"]) > 0) and np.all(np.diff(S["period"]) < 0)
    assert np.all(np.diff(L["step_length"]) > 0) and np.all(np.diff(S["step_length"]) > 0)
    assert np.all(L["step_length"] > S["step_length"])
    assert np.all((L["step_length"] - S["step_length"]) / S["step_length"] < 0.10)
    assert np.all(L["max_abs_eigenvalue"] > 1) and np.all(S["max_abs_eigenvalue"] > 1)
