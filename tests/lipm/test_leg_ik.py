"""The control loop's leg IK, :class:`ChainSolver`: its forward kinematics against the batch one and
its Jacobian against finite differences, its compiled Newton step against the Python step, joint
limits, targets out of reach."""

import os

import numpy as np
import pytest
from scipy.optimize import least_squares

from bipedlab.errors import ParameterError
from bipedlab.lipm import get_robot
from bipedlab.lipm.leg_ik import ChainSolver, LegChain, chain_fk, rotation_error


def random_chain(rng, sole_tilt: float = 0.0) -> LegChain:
    """Six joints with random axes and anchors (a leg-sized, arbitrary chain)."""
    axes = rng.normal(size=(6, 3))
    axes /= np.linalg.norm(axes, axis=1)[:, None]
    anchors = rng.normal(scale=0.1, size=(6, 3))
    c, s = np.cos(sole_tilt), np.sin(sole_tilt)
    sole_rotation = ((c, 0.0, s), (0.0, 1.0, 0.0), (-s, 0.0, c))
    return LegChain(
        tuple(f"j{i}" for i in range(6)),
        tuple(map(tuple, anchors)),
        tuple(map(tuple, axes)),
        tuple(rng.normal(scale=0.1, size=3)),
        sole_rotation=sole_rotation,
    )


def random_limits(rng):
    return -rng.uniform(0.5, 2.0, 6), rng.uniform(0.5, 2.0, 6)


@pytest.fixture(scope="session")
def compiled():
    """Skip where the compiled step cannot run."""
    if os.environ.get("BIPEDLAB_BACKEND", "").strip().lower() == "scipy":
        pytest.skip("BIPEDLAB_BACKEND=scipy switches heyoka off")
    pytest.importorskip("heyoka")


def _pose(solver, q):
    p, rot, _ = solver.fk(list(q))
    return tuple(p), tuple(map(tuple, rot))


def test_fk_is_the_batch_fk_and_its_jacobian_the_derivative():
    rng = np.random.default_rng(0)
    h = 1e-6
    for _ in range(20):
        chain = random_chain(rng, sole_tilt=rng.uniform(-0.3, 0.3))
        solver = ChainSolver(chain, -np.full(6, 9.0), np.full(6, 9.0), np.zeros(6), compiled=False)
        q = rng.uniform(-1.5, 1.5, 6)
        p, rot, cols = solver.fk(list(q))
        pb, rb = chain_fk(chain, q)
        np.testing.assert_allclose(p, pb[0], atol=1e-14)
        np.testing.assert_allclose(rot, rb[0], atol=1e-14)
        jac = np.array(cols).T
        for j in range(6):
            dq = np.zeros(6)
            dq[j] = h
            (pp, rp), (pm, rm) = chain_fk(chain, q + dq), chain_fk(chain, q - dq)
            np.testing.assert_allclose(jac[:3, j], (pp[0] - pm[0]) / (2 * h), atol=1e-8)
            # angular velocity: the rotation vector of R(q + h) R(q - h)^T over 2h
            np.testing.assert_allclose(jac[3:, j], rotation_error(rp, rm)[0] / (2 * h), atol=1e-8)


def test_compiled_step_is_the_python_step_on_random_chains(compiled):
    rng = np.random.default_rng(1)
    checked = 0
    for trial in range(120):
        chain = random_chain(rng, sole_tilt=rng.uniform(-0.3, 0.3))
        lower, upper = random_limits(rng)
        q = rng.uniform(lower, upper)
        if trial % 3 == 0:  # a joint on a limit: left out of the step or not, by the gradient
            j = trial % 6
            q[j] = lower[j] if trial % 2 else upper[j]
        fast = ChainSolver(chain, lower, upper, q, compiled=True)
        slow = ChainSolver(chain, lower, upper, q, compiled=False)
        jac = np.array(slow.fk(list(q))[2]).T
        # LU (numpy) and Cholesky (compiled) of J^T J agree to rounding times cond(J)^2
        if np.linalg.cond(jac) > 1e3:
            continue
        position, rotation = _pose(slow, rng.uniform(lower, upper))
        for max_step in (0.5, 0.05):
            qa, ra = fast.step(list(q), position, rotation, max_step, 0.0)
            qb, rb = slow.step(list(q), position, rotation, max_step, 0.0)
            np.testing.assert_allclose(qa, qb, rtol=0, atol=1e-10)
            assert ra == pytest.approx(rb, abs=1e-12)
            assert np.all((np.array(qa) >= lower) & (np.array(qa) <= upper))
        checked += 1
    assert checked > 80


@pytest.mark.parametrize("name", ["af10", "op3", "t1"])
def test_compiled_solve_is_the_python_solve_on_robots(compiled, name):
    """Both legs, warm-started along a moving target, every tick as the controller calls it."""
    robot = get_robot(name)
    rng = np.random.default_rng(2)
    for k, chain in enumerate(robot.chains):
        lower, upper = robot.joint_lower[6 * k : 6 * k + 6], robot.joint_upper[6 * k : 6 * k + 6]
        if robot.standing_joints:
            seed = np.asarray(robot.standing_joints[6 * k : 6 * k + 6])
        else:
            seed = (np.asarray(lower) + upper) / 2
        fast = ChainSolver(chain, lower, upper, seed, compiled=True)
        slow = ChainSolver(chain, lower, upper, seed, compiled=False)
        assert fast.compiled and not slow.compiled
        wiggle = rng.uniform(-0.3, 0.3, (3, 6))
        for t in np.linspace(0.0, 2.0, 120):
            q_target = seed + wiggle[0] * np.sin(3 * t) + wiggle[1] * np.sin(5 * t) ** 2
            position, rotation = _pose(slow, np.clip(q_target, lower, upper))
            qa = fast.solve(position, rotation, tol=1e-10, iterations=4, max_step=0.2)
            qb = slow.solve(position, rotation, tol=1e-10, iterations=4, max_step=0.2)
            np.testing.assert_allclose(qa, qb, rtol=0, atol=1e-10)
            assert fast.residual == pytest.approx(slow.residual, abs=1e-12)


@pytest.mark.parametrize("use_compiled", [False, True])
def test_a_reachable_target_is_reached_from_a_nearly_straight_leg(use_compiled, request):
    """Near the straight knee J is nearly singular: the damping and the largest step keep the
    steps bounded, Newton then converges (at the straight knee itself a target straight above is a
    stationary point of the error: no step can start)."""
    if use_compiled:
        request.getfixturevalue("compiled")
    robot = get_robot("op3")
    lower, upper = robot.joint_lower[:6], robot.joint_upper[:6]
    seed = [0.0, 0.0, -0.01, 0.02, 0.01, 0.0]
    solver = ChainSolver(robot.chains[0], lower, upper, seed, compiled=use_compiled)
    position, rotation = _pose(solver, robot.standing_joints[:6])
    q = solver.solve(position, rotation, tol=1e-11, iterations=50, converged=0.0)
    assert solver.residual <= 1e-11
    np.testing.assert_allclose(q, robot.standing_joints[:6], atol=1e-8)


def test_the_compiled_step_is_chosen_where_heyoka_is_and_refused_where_it_is_not(monkeypatch):
    chain = get_robot("af10").chains[0]
    monkeypatch.setenv("BIPEDLAB_BACKEND", "scipy")
    assert not ChainSolver(chain, -np.ones(6), np.ones(6), np.zeros(6)).compiled
    with pytest.raises(ParameterError, match="compiled"):
        ChainSolver(chain, -np.ones(6), np.ones(6), np.zeros(6), compiled=True)


@pytest.mark.parametrize("use_compiled", [False, True])
def test_a_target_beyond_a_limit_is_approached_as_closely_as_the_limits_allow(
    use_compiled, request
):
    """A control loop asking for a pose that needs one joint 0.3 rad past its limit, tick after
    tick from the standing pose: it settles (no cycle) at a local minimum of the error within the
    limits (bounded least squares from there cannot improve it), held there by a limit."""
    if use_compiled:
        request.getfixturevalue("compiled")
    robot = get_robot("op3")
    chain = robot.chains[0]
    lower, upper = np.asarray(robot.joint_lower[:6]), np.asarray(robot.joint_upper[:6])
    rng = np.random.default_rng(1)
    for trial in range(12):
        target_q = rng.uniform(0.8 * lower, 0.8 * upper)
        target_q[3] = rng.uniform(0.3, 2.0)  # the knee bent
        k = (0, 1, 2, 4, 5)[trial % 5]
        target_q[k] = upper[k] + 0.3 if trial % 2 else lower[k] - 0.3
        p, r = (x[0] for x in chain_fk(chain, target_q))

        def error(q, p=p, r=r):
            pq, rq = chain_fk(chain, q)
            return np.concatenate([p - pq[0], rotation_error(r[None], rq)[0]])

        solver = ChainSolver(chain, lower, upper, robot.standing_joints[:6], compiled=use_compiled)
        errors = []
        for _ in range(40):
            q = solver.solve(tuple(p), tuple(map(tuple, r)), iterations=4, max_step=0.2)
            errors.append(np.linalg.norm(error(np.array(q))))
        assert np.all((np.array(q) >= lower) & (np.array(q) <= upper))
        assert np.any((np.array(q) == lower) | (np.array(q) == upper))  # held by a limit
        settled = errors[20:]
        assert max(settled) - min(settled) <= 1e-9 * min(settled)
        best = least_squares(error, q, bounds=(lower, upper), xtol=1e-15, ftol=1e-15, gtol=1e-15)
        assert max(settled) <= 1.001 * np.linalg.norm(best.fun)
