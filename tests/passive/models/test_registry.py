"""The built-in walkers are the shipped specs, by name; a spec file by path, checked before it is
opened; parameter overrides checked by name."""

import pytest

from bipedlab.errors import ParameterError
from bipedlab.passive import models
from bipedlab.passive.models import (
    MODELS,
    CompassGait,
    KneedWalker,
    RimlessWheel,
    SimplestWalker,
    TorsoWalker,
    WalkerModel,
    describe_models,
    load_model,
)
from bipedlab.passive.models.spec import SPEC_DIR


def test_every_shipped_spec_is_a_built_in_walker_by_its_name():
    assert sorted(MODELS) == sorted(p.stem for p in SPEC_DIR.glob("*.toml"))
    for make, name in (
        (TorsoWalker, "torso"),
        (CompassGait, "compass"),
        (SimplestWalker, "simplest"),
        (RimlessWheel, "rimless"),
        (KneedWalker, "kneed"),
    ):
        m = make()
        assert type(m) is WalkerModel and m.name == name and m == load_model(name)
    assert (
        load_model("compass", {"m_h": "20"})
        == CompassGait(m_h=20.0)
        == load_model("compass", m_h=20)
    )
    assert load_model("Simplest") == SimplestWalker()  # names are case-insensitive
    rows = {r["name"]: r for r in describe_models()}
    assert list(rows) == list(MODELS)
    assert rows["simplest"]["state_names"] == ["th", "phi", "dth", "dphi"]
    assert rows["compass"]["state_names"] == ["th1", "th2", "dth1", "dth2"]
    assert rows["kneed"]["state_names"] == ["th1", "th2", "th3", "dth1", "dth2", "dth3"]


def test_no_walker_is_written_twice():
    """The spec is the one definition: the models package has no module per walker."""
    files = {p.stem for p in SPEC_DIR.parent.glob("*.py")}
    assert not files & set(MODELS)
    assert not hasattr(models, "TorsoWalkerParams")


def test_unknown_walkers_and_parameters_are_named():
    with pytest.raises(ParameterError, match=r"model = 'hexapod'.*one of torso, compass"):
        load_model("hexapod")
    with pytest.raises(ParameterError, match="m_u.*a parameter of the compass model: a, b, g"):
        load_model("compass", m_u=3.0)
    with pytest.raises(ParameterError, match=r"invalid m_h = -1.0: expected 0.0 <= value"):
        CompassGait(m_h=-1.0)


@pytest.mark.parametrize(
    "case,reason",
    [
        ("long", "File name too long"),
        ("folder", "it is a folder"),
        ("missing", "No such file"),
        ("not_toml", None),
        ("not_toml_suffix_dir", None),
    ],
)
def test_a_spec_path_is_checked_before_it_is_opened(case, reason, tmp_path):
    (tmp_path / "walkers.toml").mkdir()
    (tmp_path / "walker.csv").write_text("th1,th2\n")
    (tmp_path / "notes").mkdir()
    path = {
        "long": "w" * 300 + ".toml",
        "folder": str(tmp_path / "walkers.toml"),
        "missing": str(tmp_path / "missing.toml"),
        "not_toml": str(tmp_path / "walker.csv"),
        "not_toml_suffix_dir": str(tmp_path / "notes"),
    }[case]
    with pytest.raises(ParameterError) as info:
        load_model(path)
    err = info.value
    assert err.name == "model" and "a walker spec file (.toml)" in str(err)
    assert "\n" not in str(err) and len(str(err)) < 300
    if reason:
        assert reason in str(err)


def test_the_passive_package_exports_what_a_user_needs_first():
    import bipedlab.passive as P

    needed = {"load_model", "find_gait", "continue_family", "stabilize", "closed_loop_walk"}
    needed |= {"basin", "TorsoWalker", "CompassGait", "SimplestWalker", "RimlessWheel"}
    needed |= {"KneedWalker", "WalkerModel", "step_map", "simulate"}
    assert needed <= set(P.__all__) and all(hasattr(P, n) for n in P.__all__)
    assert P.find_gait(P.TorsoWalker(), 0.05, guess=None).period == pytest.approx(0.71753, abs=1e-5)


def test_importing_the_package_leaves_python_control_unloaded():
    """python-control (with scipy.signal and matplotlib, ~3 s) loads where a gain is designed, not
    with every walker command."""
    import subprocess
    import sys

    code = (
        "import sys, bipedlab.passive; print('control' in sys.modules, 'matplotlib' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["False", "False"]
