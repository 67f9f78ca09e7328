"""The walker registry: every built-in model by name, with parameter overrides checked by name."""

import pytest

from bipedlab.errors import ParameterError
from bipedlab.passive.models import (
    MODELS,
    CompassGait,
    KneedWalker,
    RimlessWheel,
    SimplestWalker,
    TorsoWalker,
    describe_models,
    get_model,
)


def test_registry_builds_each_model_by_name():
    assert MODELS == {
        "torso": TorsoWalker,
        "compass": CompassGait,
        "simplest": SimplestWalker,
        "rimless": RimlessWheel,
        "kneed": KneedWalker,
    }
    assert isinstance(get_model("compass"), CompassGait)
    assert get_model("compass", m_h=20.0).params.m_h == 20.0
    assert isinstance(get_model("Simplest"), SimplestWalker)
    with pytest.raises(ParameterError, match="model"):
        get_model("hexapod")
    with pytest.raises(ParameterError, match="m_u"):
        get_model("compass", m_u=3.0)
    rows = {r["name"]: r for r in describe_models()}
    assert rows["simplest"]["state_names"] == ["th", "phi", "dth", "dphi"]
    assert rows["compass"]["state_names"] == ["th1", "th2", "dth1", "dth2"]
    assert rows["kneed"]["state_names"] == ["th1", "th2", "th3", "dth1", "dth2", "dth3"]
