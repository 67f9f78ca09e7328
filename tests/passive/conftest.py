"""Fixtures shared by the stabilizer and closed-loop tests: the torso walker, its long gait at slope
0.05 (Newton from the paper's printed state) and the paper's pole placement on it."""

import pytest

from bipedlab.passive import paper000
from bipedlab.passive.analysis import find_gait
from bipedlab.passive.control import stabilize
from bipedlab.passive.models import TorsoWalker


@pytest.fixture(scope="module")
def model():
    return TorsoWalker()


@pytest.fixture(scope="module")
def gait(model):
    return find_gait(model, paper000.SLOPE, guess=paper000.STATE)


@pytest.fixture(scope="module")
def pole(model, gait):
    return stabilize(model, 0.05, "pole", gait=gait)
