"""The robustness study: bisection, resume, atomic results, the figure, and one real margin."""

import json
from types import SimpleNamespace

import numpy as np
import pytest

from bipedlab.errors import ParameterError
from bipedlab.passive import TorsoWalker, paper000
from bipedlab.passive.analysis import find_gait
from bipedlab.passive.control import robustness as rb
from bipedlab.viz.passive_analysis import plot_robustness

#: the fake walker survives up to this magnitude (pole: any direction; halved with a torque limit)
EDGE = 0.0123


@pytest.fixture
def fake(monkeypatch):
    """Replace the walks and designs by a walker with a known survival edge, counting the walks."""
    calls = []

    def walk(
        model,
        slope,
        n_steps,
        *,
        controller,
        perturbation,
        torque_limit=None,
        stop_below=None,
        backend=None,
    ):
        calls.append((controller.method, torque_limit, float(np.linalg.norm(perturbation))))
        edge = 0.0 if controller.method == "none" else EDGE / (2 if torque_limit else 1)
        fell = np.linalg.norm(perturbation) > edge
        return SimpleNamespace(fell=fell, steps_walked=3 if fell else n_steps)

    def design(model, slope, controller, gait=None, backend=None):
        return SimpleNamespace(
            method=controller, slope=slope, spectral_radius=0.5 if controller != "none" else 68.9
        )

    monkeypatch.setattr(rb, "closed_loop_walk", walk)
    monkeypatch.setattr(rb, "stabilize", design)
    monkeypatch.setattr(rb, "find_gait", lambda *a, **k: SimpleNamespace(family="long"))
    return calls


def test_bisection_finds_the_edge_to_the_relative_tolerance(fake):
    stab = SimpleNamespace(method="pole", slope=0.05, spectral_radius=0.5)
    margin, failed_at, n = rb.survival_margin(TorsoWalker(), stab, np.ones(6), rel_tol=0.01)
    assert margin <= EDGE < failed_at <= margin * 1.01 and n == len(fake)
    passive = SimpleNamespace(method="none", slope=0.05, spectral_radius=68.9)
    assert rb.survival_margin(TorsoWalker(), passive, np.ones(6))[:2] == (0.0, 1e-6)
    assert rb.survival_margin(TorsoWalker(), stab, np.ones(6), max_magnitude=0.01)[:2] == (
        0.01,
        None,
    )


def test_directions_are_unit_and_the_random_ones_do_not_depend_on_how_many(fake):
    m = TorsoWalker()
    few, many = rb.study_directions(m, 2, seed=1), rb.study_directions(m, 5, seed=1)
    assert [n for n, _ in few[:2]] == ["+th1", "-th1"] and len(few) == 14 and len(many) == 17
    assert np.allclose(few[12][1], many[12][1])
    assert all(abs(np.linalg.norm(v) - 1) < 1e-12 for _, v in many)


def test_the_study_writes_atomically_resumes_and_refuses_other_settings(fake, tmp_path):
    m = TorsoWalker()
    kw = dict(
        n_steps=10,
        torque_limit=0.3,
        n_random=1,
        directions=["+th3", "random 0"],
        rel_tol=0.2,
        out=tmp_path,
    )
    study = rb.robustness_study(m, 0.05, **kw)
    assert len(study.margins) == 2 * 5  # passive, pole, pole limited, lqr, lqr limited
    first = len(fake)
    data = json.loads((tmp_path / rb.RESULTS_FILE).read_text())
    assert len(data["margins"]) == 10 and set(data["passive_steps"]) == {"+th3", "random 0"}
    assert not list(tmp_path.glob("*.tmp"))
    by = {(x.controller, x.torque_limit): x.margin for x in study.margins if x.direction == "+th3"}
    assert by[("none", None)] == 0.0 and by[("pole", None)] <= EDGE < by[("pole", None)] * 1.2
    assert by[("lqr", 0.3)] <= EDGE / 2 < by[("lqr", 0.3)] * 1.2
    # a rerun does no walking at all; adding a direction computes only that one
    again = rb.robustness_study(m, 0.05, **kw)
    assert len(fake) == first and again.to_dict()["margins"] == study.to_dict()["margins"]
    rb.robustness_study(m, 0.05, **(kw | {"directions": ["+th3", "random 0", "-th3"]}))
    assert {c[0] for c in fake[first:]} == {"none", "pole", "lqr"}
    with pytest.raises(ParameterError) as exc:
        rb.robustness_study(m, 0.06, **kw)
    assert exc.value.name == "out"


def test_the_figure_is_written(fake, tmp_path):
    study = rb.robustness_study(
        TorsoWalker(), 0.05, n_steps=10, n_random=0, directions=["+th3", "-dth1"], rel_tol=0.5
    )
    path = plot_robustness(study, tmp_path / "fig" / "r.png")
    assert (
        path.exists()
        and path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        and path.stat().st_size > 20000
    )


@pytest.mark.parametrize(
    "kwargs,name",
    [
        ({"n_steps": 0}, "steps"),
        ({"torque_limit": -1.0}, "torque_limit"),
        ({"controllers": ["pid"]}, "controllers"),
        ({"directions": ["+th9"]}, "directions"),
        ({"rel_tol": 0.0}, "rel_tol"),
        ({"n_random": -1}, "n_random"),
    ],
)
def test_bad_settings_are_parameter_errors(fake, kwargs, name):
    with pytest.raises(ParameterError) as exc:
        rb.robustness_study(TorsoWalker(), 0.05, **kwargs)
    assert exc.value.name == name


def test_one_real_margin_stabilized_versus_passive():
    """Short form of the study (4 steps, coarse bisection): the stabilized walker survives a
    perturbation of order 1e-2 along the torso angle, the passive walker none."""
    m = TorsoWalker()
    gait = find_gait(m, paper000.SLOPE, guess=paper000.STATE)
    study = rb.robustness_study(
        m,
        0.05,
        n_steps=4,
        controllers=("none", "pole"),
        torque_limit=None,
        n_random=0,
        directions=["+th3"],
        rel_tol=1.0,
        gait=gait,
    )
    by = {x.controller: x for x in study.margins}
    assert by["none"].margin == 0.0
    assert 3e-3 < by["pole"].margin < 0.5
    steps = study.passive_steps["+th3"]  # from magnitudes 1e-9 ... 1e-1
    assert (
        len(steps) == len(rb.PASSIVE_MAGNITUDES) and np.all(np.diff(steps) <= 0) and steps[-1] <= 1
    )
