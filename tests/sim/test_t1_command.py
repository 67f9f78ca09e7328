"""Walking on command on the Booster T1 (issue 14's T1 targets, under ``slow``)."""

import pytest

from bipedlab.sim.command_walk import COMMAND_SEQUENCE, constant_command, simulate_command_walk


@pytest.mark.slow
def test_t1_stands_up_through_a_slow_command(t1_sim):
    """Achieved now: a 0.3 m/s command for 6 s without falling (before the gains were scaled it
    fell at 3.6 s), but it makes no headway (mean vx -0.02 m/s) with a servo saturated 76 % of
    the time, most often an ankle (ankle pitch clipped ~40 %, roll ~20 % of the ticks: 20 and
    15 N m ankles under a 31.6 kg robot)."""
    r = simulate_command_walk("t1", constant_command(0.3, 0, 0, 6.0), t1_sim)
    assert r.fall_time is None or r.fall_time > 6.0
    assert abs(r.segments[0].mean_velocity[0]) < 0.1
    assert r.saturated_fraction < 0.9


@pytest.mark.slow
@pytest.mark.xfail(
    strict=True,
    reason="issue 14 T1 target: at 0.5 m/s it falls at 4.0 s, mean vx -0.29 m/s, 78 % saturated",
)
def test_t1_walks_forward_on_command(t1_sim):
    """Target (issue 14): the T1 forward >= 0.5 m/s. Achieved: it falls at 4.0 s of a 0.5 m/s
    command (78 % of the time a servo saturated); the scaled ankle strategy brakes it (the CoP runs
    to the toe when the torso pitches forward, ~8 degrees each step) and the DCM-anchored reference
    follows the lag, so it makes no headway at any command."""
    r = simulate_command_walk("t1", constant_command(0.5, 0, 0, 10.0), t1_sim)
    assert not r.fell and r.segments[0].mean_velocity[0] >= 0.5


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason="issue 14 T1 target: the sequence falls at 8.7 s")
def test_t1_command_sequence_without_falling(t1_sim):
    """Target (issue 14): the command sequence without falling. Achieved: it falls at 8.7 s, as
    the sidestep begins, having walked the first row at 0.05 of 0.2 m/s (78 % error)."""
    r = simulate_command_walk("t1", COMMAND_SEQUENCE, t1_sim)
    assert not r.fell
