"""Walking on command on the Booster T1: the targets of issues 21 and 22 (under ``slow``), with its
shipped (searched) profile. Each test asserts what it achieves now, a real bound a regression
fails; a target it misses is a strict xfail, which fails as soon as the target is met."""

import pytest

from bipedlab.sim.command_walk import COMMAND_SEQUENCE, constant_command, simulate_command_walk

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def forward(t1_sim):
    return simulate_command_walk("t1", constant_command(0.5, 0, 0, 10.0), t1_sim)


@pytest.fixture(scope="module")
def sequence(t1_sim):
    return simulate_command_walk("t1", COMMAND_SEQUENCE, t1_sim)


def test_t1_walks_forward_on_command_and_stops_standing(forward):
    """Achieved: 0.45 m/s of a 0.5 m/s command for 10 s, stopped standing, servos saturated 7 %
    of the time (the rules' profile: 0.27 m/s of a 0.3 command; before this controller it fell)."""
    r = forward
    assert not r.fell and r.standing_at_end
    assert r.segments[0].mean_velocity[0] >= 0.42
    assert r.saturated_fraction <= 0.15


@pytest.mark.xfail(strict=True, reason="issue 21 target 0.5 m/s: the T1 walks 0.45 m/s")
def test_t1_forward_target(forward):
    """Target (issue 21): >= 0.5 m/s forward, 10 s, stop standing, saturated <= 15 %."""
    assert forward.segments[0].mean_velocity[0] >= 0.5 and forward.saturated_fraction <= 0.15


def test_t1_walks_the_command_sequence_within_fifteen_percent(sequence):
    """Target (issue 21): forward, curve, sidestep, turn in place, backward, stop: no fall, every
    row within 15 %. Met: it stops standing; errors 5 / 7 / 13 / 11 / 6 % (the turn in place 27 %
    while a step turned at most the planner's 0.3 rad, not the profile rule's 0.8)."""
    r = sequence
    assert not r.fell and r.standing_at_end
    errors = [s.tracking_error for s in r.segments if s.tracking_error is not None]
    assert len(errors) == 5 and max(errors) <= 0.15, errors


def test_t1_turns_in_place(t1_sim):
    """The shipped profile's turn in place: 0.79 rad/s of a 1.2 command, in place, stopped
    standing (0.40 at 0.3 rad a step)."""
    r = simulate_command_walk("t1", constant_command(0, 0, 1.2, 10.0), t1_sim)
    assert not r.fell and r.standing_at_end
    vx, vy, wz = r.segments[0].mean_velocity
    assert wz >= 0.7 and abs(vx) < 0.05 and abs(vy) < 0.05
