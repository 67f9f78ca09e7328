"""Walking on command on the Booster T1 (issue 14's T1 targets, under ``slow``)."""

import pytest

from bipedlab.sim.command_walk import constant_command, simulate_command_walk


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason="issue 14 T1 target: falls at 3.6 s of a 0.3 m/s command")
def test_t1_walks_forward_on_command(t1_sim):
    """Target (issue 14): the T1 forward >= 0.5 m/s (and a command sequence without falling).
    Achieved: it falls at 3.6 s of a 0.3 m/s command, 57 % of the time with a servo saturated (the
    controller's balance gains are not scaled to the T1 as BalanceFeedback's are)."""
    r = simulate_command_walk("t1", constant_command(0.5, 0, 0, 10.0), t1_sim)
    assert not r.fell and r.segments[0].mean_velocity[0] >= 0.5
