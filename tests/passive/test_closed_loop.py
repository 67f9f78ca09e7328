"""Closed-loop walking: convergence, the passive fall, saturation, noise, pushes, slope changes."""

import json

import numpy as np
import pytest

from bipedlab.errors import ParameterError
from bipedlab.passive.control.closed_loop import Push, SlopeChange, closed_loop_walk
from bipedlab.passive.control.stabilizer import stabilize

#: a 1e-3 perturbation that keeps the start on the section (d1 + d2 = 0)
PERTURBATION = 1e-3 * np.array([-1.0, 1.0, 1.0, 1.0, 1.0, 1.0]) / np.sqrt(6.0)


@pytest.fixture(scope="module")
def passive(model, gait):
    return stabilize(model, 0.05, "none", gait=gait)


def test_passive_walker_falls_from_the_perturbation_within_30_steps(model, passive):
    w = closed_loop_walk(model, 0.05, 30, controller=passive, perturbation=PERTURBATION)
    assert w.fell and w.steps_walked < 30 and w.fall.reason
    assert np.all(w.torques == 0.0)


def test_30_closed_loop_steps_converge_below_1e_6(model, pole):
    w = closed_loop_walk(model, 0.05, 30, controller=pole, perturbation=PERTURBATION)
    assert not w.fell and w.steps_walked == 30
    assert w.errors[0] == pytest.approx(1e-3)
    assert w.final_error_norm < 1e-6
    assert 0 < w.max_abs_torque < 0.1
    d = w.to_dict()
    for key in (
        "fell",
        "fall_reason",
        "steps_walked",
        "final_error_norm",
        "max_abs_torque",
        "states",
        "torques",
    ):
        assert key in d
    assert len(d["states"]) == 31 and len(d["torques"]) == 30
    json.dumps(d)


@pytest.mark.parametrize("controller", ["pole", "lqr"])
def test_100_closed_loop_steps_converge_below_1e_9_and_the_passive_walker_falls(
    model, gait, controller
):
    stab = stabilize(model, 0.05, controller, gait=gait)
    w = closed_loop_walk(model, 0.05, 100, controller=stab, perturbation=PERTURBATION)
    assert not w.fell and w.steps_walked == 100 and w.final_error_norm < 1e-9
    p = closed_loop_walk(model, 0.05, 100, controller="none", gait=gait, perturbation=PERTURBATION)
    assert p.fell and p.steps_walked < 30


def test_a_named_controller_designs_its_own_stabilizer(model, gait):
    w = closed_loop_walk(model, 0.05, 3, controller="lqr", gait=gait, perturbation=PERTURBATION)
    assert w.stabilizer.method == "lqr" and not w.fell and w.errors[-1] < w.errors[0]


def test_deadbeat_settles_in_a_few_steps(model, gait):
    """Linearly (A - B L)^6 = 0; what is left after 6 steps is the nonlinear remainder."""
    w = closed_loop_walk(
        model, 0.05, 9, controller="deadbeat", gait=gait, perturbation=PERTURBATION
    )
    assert not w.fell and w.errors[6] < 1e-6 and w.errors[9] < 1e-9


def test_a_torque_limit_that_binds_is_reported(model, pole):
    free = closed_loop_walk(model, 0.05, 4, controller=pole, perturbation=PERTURBATION)
    peak = free.max_abs_torque
    roomy = closed_loop_walk(
        model, 0.05, 4, controller=pole, perturbation=PERTURBATION, torque_limit=2 * peak
    )
    assert not roomy.saturated.any() and np.allclose(roomy.torques, free.torques)
    tight = closed_loop_walk(
        model, 0.05, 10, controller=pole, perturbation=PERTURBATION, torque_limit=0.5 * peak
    )
    assert tight.saturated[0] and np.all(np.abs(tight.torques) <= 0.5 * peak + 1e-15)
    assert abs(tight.commanded[0]) > 0.5 * peak
    assert tight.to_dict()["saturated_steps"] >= 1
    # the gait is open-loop unstable (eigenvalue 69): a torque deficit is not made up later
    assert tight.fell


def test_actuator_work_closes_the_energy_balance_of_each_step(model, pole):
    w = closed_loop_walk(model, 0.05, 2, controller=pole, perturbation=10 * PERTURBATION)
    x0 = w.states[0]
    step = closed_loop_walk(model, 0.05, 1, controller=pole, perturbation=10 * PERTURBATION)
    from bipedlab.passive.dynamics.hybrid import step_map

    r = step_map(model, x0, 0.05, w.torques[0])
    e0, e1 = sum(model.energy(x0)), sum(model.energy(r.x_minus))
    assert w.work[0] == pytest.approx(e1 - e0, rel=1e-6, abs=1e-9)
    assert w.impact_loss[0] == pytest.approx(r.energy_loss)
    assert step.work[0] == w.work[0]


def test_measurement_noise_is_seeded(model, pole):
    a = closed_loop_walk(model, 0.05, 2, controller=pole, noise=1e-6, seed=5)
    b = closed_loop_walk(model, 0.05, 2, controller=pole, noise=1e-6, seed=5)
    c = closed_loop_walk(model, 0.05, 2, controller=pole, noise=1e-6, seed=6)
    assert np.array_equal(a.torques, b.torques) and not np.array_equal(a.torques, c.torques)
    assert a.torques[0] != 0.0


def test_a_push_changes_the_rates_at_the_start_of_its_step_and_is_recovered_from(model, pole):
    w = closed_loop_walk(model, 0.05, 14, controller=pole, push=Push(2, (0.0, 0.0, 0.02)))
    assert not w.fell
    assert w.errors[1] < 1e-9 and w.errors[2] == pytest.approx(0.02, rel=1e-6)
    assert w.states[2][5] - pole.x_star[5] == pytest.approx(0.02, rel=1e-6)
    assert w.errors[-1] < 1e-3 and np.all(np.diff(w.errors[-6:]) < 0)
    assert any("push" in e for e in w.events)


def test_a_slope_change_mid_walk_leaves_a_steady_offset(model, pole):
    """The stabilizer regulates to the old gait: a 1e-5 rad steeper slope leaves an offset of
    ~(I - A + B L)^-1 dS/dslope * 1e-5 ~ 7e-4 and a steady torque, and it walks on."""
    w = closed_loop_walk(model, 0.05, 12, controller=pole, slope_change=SlopeChange(1, 0.05001))
    assert not w.fell and w.slopes[0] == 0.05 and np.all(w.slopes[1:] == 0.05001)
    assert 1e-4 < w.final_error_norm < 2e-3 and abs(w.torques[-1]) > 1e-3
    assert w.events == ("step 1: slope 0.05001 rad",)


def test_stop_below_ends_a_converged_walk_early(model, pole):
    w = closed_loop_walk(
        model, 0.05, 60, controller=pole, perturbation=PERTURBATION, stop_below=1e-6
    )
    assert w.stopped_converged and w.steps_walked % 5 == 0 and w.steps_walked < 30
    assert w.final_error_norm < 1e-6 and w.errors[w.steps_walked - 5] >= 1e-6


@pytest.mark.parametrize(
    "kwargs,name",
    [
        ({"torque_limit": 0.0}, "torque_limit"),
        ({"torque_limit": -1.0}, "torque_limit"),
        ({"noise": -1e-3}, "noise"),
        ({"perturbation": [1e-3, 0.0]}, "perturbation"),
        ({"push": Push(3, (0.1, 0.0))}, "push"),
        ({"push": Push(9, (0.1, 0.0, 0.0))}, "push.step"),
        ({"slope_change": SlopeChange(2, 0.9)}, "slope_change.slope"),
        ({"seed": -1}, "seed"),
        ({"gain": [1.0] * 6}, "gain"),
    ],
)
def test_bad_inputs_are_parameter_errors(model, pole, kwargs, name):
    with pytest.raises(ParameterError) as exc:
        closed_loop_walk(model, 0.05, 5, controller=pole, **kwargs)
    assert exc.value.name == name


def test_bad_controller_names_fail_before_any_walking(model):
    with pytest.raises(ParameterError, match="controller"):
        closed_loop_walk(model, 0.05, 5, controller="mpc")
    with pytest.raises(ParameterError, match="steps"):
        closed_loop_walk(model, 0.05, -1, controller="pole")
