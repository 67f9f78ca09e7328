"""``bipedlab passive gait`` and ``bipedlab passive simulate``."""

from __future__ import annotations

import typer

from bipedlab.cli.common import parse_floats, passive_app, print_json, print_table
from bipedlab.errors import ConvergenceError, ParameterError


def load_model(name: str):
    """A walker model by name (``torso``, and the others of :mod:`bipedlab.passive.models.registry`)."""
    from bipedlab.passive.models.registry import get_model

    return get_model(name)


ModelOpt = typer.Option("torso", "--model", help="Walker model: torso, compass or simplest.")


@passive_app.command("gait")
def gait_cmd(
    slope: float = typer.Option(0.05, help="Ground slope, rad (0 < slope < 0.5)."),
    gait: str = typer.Option("long", help="Gait family: long or short (period)."),
    model: str = ModelOpt,
    state: str = typer.Option(None, help="Newton guess s1,...,s6 (default: found by a scan)."),
    json: bool = typer.Option(False, "--json", help="One JSON object on stdout."),
) -> None:
    """Find a period-1 gait (fixed point of the step map) and its stability."""
    from bipedlab.passive.analysis.gaits import find_gait

    m = load_model(model)
    guess = parse_floats("--state", state, m.n_x)
    try:
        g = find_gait(m, slope, guess=guess, gait=gait)
    except ConvergenceError as exc:
        if guess is None:
            raise
        raise ParameterError("--state", state, "a guess near a period-1 gait (Newton from it failed: "
                             f"{exc})") from None
    d = g.to_dict() | {"model": m.name, "state_names": list(m.state_names)}
    if json:
        print_json(d)
        return
    rows = [(n, f"{v:.6f}") for n, v in zip(m.state_names, g.state)]
    lu, tu = m.length_unit, m.time_unit
    rows += [("period", f"{g.period:.5f} {tu}"), ("step length", f"{g.step_length:.5f} {lu}"),
             ("speed", f"{g.speed:.5f} {lu}/{tu}"), ("cost of transport", f"{g.cost_of_transport:.5f}"),
             ("retraction", f"{g.retraction.present} ({g.retraction.angle:.4f} rad)"),
             ("max |eigenvalue|", f"{g.max_abs_eigenvalue:.5f}"), ("stable", str(g.stable))]
    rows += [(f"eigenvalue {i + 1}", f"{e.real:.5f}{e.imag:+.5f}i") for i, e in enumerate(g.eigenvalues)]
    print_table(f"{gait} gait of the {m.name} walker on slope {slope:g} rad", rows, ("quantity", "value"))


@passive_app.command("simulate")
def simulate_cmd(
    slope: float = typer.Option(0.05, help="Ground slope, rad."),
    steps: int = typer.Option(10, help="Number of steps to walk (0 to 1,000,000: each is held in memory)."),
    state: str = typer.Option(None, help="Initial post-impact state s1,...,s6 (default: long gait)."),
    model: str = ModelOpt,
    controller: str = typer.Option("none", help="none, pole or lqr (torso walker stabilizer)."),
    gain: str = typer.Option(None, help="Explicit feedback gain L1,...,L6 (u = -L (x - x*))."),
    perturb: str = typer.Option(None, help="Perturbation d1,...,d6 added to the initial state."),
    torque_limit: float = typer.Option(None, help="Saturate the hip torque at this |u|, N m."),
    json: bool = typer.Option(False, "--json", help="One JSON object on stdout."),
) -> None:
    """Walk N steps from a state and report each step or the fall."""
    from bipedlab.passive.control.closed_loop import check_held_steps

    m = load_model(model)
    check_held_steps(steps, "--steps")
    x0 = parse_floats("--state", state, m.n_x)
    if controller != "none" or gain is not None or torque_limit is not None:
        from bipedlab.passive.control.closed_loop import closed_loop_walk

        if gain is not None and controller not in ("none", "pole"):
            raise ParameterError("--gain", gain, f"either --gain or --controller {controller}, not "
                                 "both (an explicit gain replaces the design)")
        if controller == "none" and gain is not None:
            controller = "pole"  # an explicit gain is a state-feedback controller
        res = closed_loop_walk(m, slope, steps, controller=controller,
                               gain=parse_floats("--gain", gain, m.n_x),
                               perturbation=parse_floats("--perturb", perturb, m.n_x),
                               torque_limit=torque_limit, x0=x0)
        d = res.to_dict()
    else:
        d = walk_passive(m, slope, steps, x0, parse_floats("--perturb", perturb, m.n_x))
    if json:
        print_json(d)
        return
    rows = [(k, ", ".join(f"{v:+.6f}" for v in s)) for k, s in enumerate(d["states"])]
    print_table(f"{m.name} walker on slope {slope:g} rad", rows, ("step", "post-impact state"))
    if d["fell"]:
        print(f"fell after {d['steps_walked']} steps: {d['fall_reason']} at t = {d['fall_time']:.3f} s "
              "into the step")
    else:
        print(f"walked {d['steps_walked']} steps")


def walk_passive(model, slope: float, steps: int, x0=None, perturbation=None) -> dict:
    """The passive walk behind ``simulate`` as a JSON-ready dict."""
    import numpy as np

    from bipedlab.passive.analysis.gaits import find_gait
    from bipedlab.passive.dynamics.hybrid import simulate

    slope = model.check_slope(slope)
    x = np.asarray(x0, dtype=float) if x0 is not None else find_gait(model, slope).state
    if perturbation is not None:
        x = x + np.asarray(perturbation)
    walk = simulate(model, x, slope, steps)
    return {
        "model": model.name, "slope": slope, "fell": walk.fell,
        "fall_reason": walk.fall.reason if walk.fell else None,
        "fall_time": walk.fall.time if walk.fell else None,
        "steps_walked": walk.steps_walked, "states": walk.states.tolist(),
        "step_times": [s.time for s in walk.steps],
        "step_lengths": [s.step_length for s in walk.steps],
    }
