"""Fixtures shared by the stabilizer and closed-loop tests: the torso walker, its long gait at slope
0.05 (Newton from the paper's printed state) and the paper's pole placement on it."""

import numpy as np
import pytest

from bipedlab.passive.analysis.gaits import find_gait
from bipedlab.passive.control.stabilizer import stabilize
from bipedlab.passive.models.torso import TorsoWalker

PAPER_STATE = (-0.19697, 0.29697, -0.03792, 1.06195, 0.35413, -0.60450)


@pytest.fixture(scope="module")
def model():
    return TorsoWalker()


@pytest.fixture(scope="module")
def gait(model):
    return find_gait(model, 0.05, guess=np.array(PAPER_STATE))


@pytest.fixture(scope="module")
def pole(model, gait):
    return stabilize(model, 0.05, "pole", gait=gait)
