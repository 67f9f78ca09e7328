"""``bipedlab passive gait`` and ``bipedlab passive simulate``."""

from __future__ import annotations

import typer

from bipedlab.cli.common import (
    GAIN_OPTION,
    GAIT_OPTION,
    JSON_OPTION,
    PARAM_OPTION,
    POLES_OPTION,
    Q_OPTION,
    R_OPTION,
    SLOPE_OPTION,
    controller_design,
    controller_option,
    load_model,
    model_option,
    parse_floats,
    passive_app,
    print_json,
    print_table,
)
from bipedlab.errors import ConvergenceError, ParameterError


@passive_app.command("gait")
def gait_cmd(
    slope: float = SLOPE_OPTION,
    gait: str = GAIT_OPTION,
    model: str = model_option(),
    param: list[str] = PARAM_OPTION,
    state: str = typer.Option(None, help="Newton guess s1,...,sn (default: found by a scan)."),
    json: bool = JSON_OPTION,
) -> None:
    """Find a period-1 gait (fixed point of the step map) and its stability."""
    from bipedlab.passive.analysis.gaits import find_gait

    m = load_model(model, param)
    guess = parse_floats("--state", state, m.n_x)
    try:
        g = find_gait(m, slope, guess=guess, gait=gait)
    except ConvergenceError as exc:
        if guess is None:
            raise
        raise ParameterError(
            "--state", state, f"a guess near a period-1 gait (Newton from it failed: {exc})"
        ) from None
    d = g.to_dict() | {"model": m.name, "state_names": list(m.state_names)}
    if json:
        print_json(d)
        return
    rows = [(n, f"{v:.6f}") for n, v in zip(m.state_names, g.state)]
    lu, tu = m.length_unit, m.time_unit
    rows += [
        ("period", f"{g.period:.5f} {tu}"),
        ("step length", f"{g.step_length:.5f} {lu}"),
        ("speed", f"{g.speed:.5f} {lu}/{tu}"),
        ("cost of transport", f"{g.cost_of_transport:.5f}"),
        ("retraction", f"{g.retraction.present} ({g.retraction.angle:.4f} rad)"),
        ("max |eigenvalue|", f"{g.max_abs_eigenvalue:.5f}"),
        ("stable", str(g.stable)),
    ]
    rows += [
        (f"eigenvalue {i + 1}", f"{e.real:.5f}{e.imag:+.5f}i") for i, e in enumerate(g.eigenvalues)
    ]
    print_table(
        f"{gait} gait of the {m.name} walker on slope {slope:g} rad", rows, ("quantity", "value")
    )


@passive_app.command("simulate")
def simulate_cmd(
    slope: float = SLOPE_OPTION,
    steps: int = typer.Option(
        10, help="Number of steps to walk (0 to 1,000,000: each is held in memory)."
    ),
    state: str = typer.Option(
        None, help="Initial post-impact state s1,...,sn (default: the gait)."
    ),
    model: str = model_option(),
    param: list[str] = PARAM_OPTION,
    controller: str = controller_option(),
    poles: str = POLES_OPTION,
    gain: str = GAIN_OPTION,
    q: str = Q_OPTION,
    r: float = R_OPTION,
    perturb: str = typer.Option(None, help="Perturbation d1,...,dn added to the initial state."),
    torque_limit: float = typer.Option(None, help="Saturate the input torque at this |u|, N m."),
    gait: str = GAIT_OPTION,
    json: bool = JSON_OPTION,
) -> None:
    """Walk N steps from a state (passive, or with the step-to-step stabilizer) and report each step
    or the fall."""
    from bipedlab.passive.control import closed_loop_walk

    m = load_model(model, param)
    res = closed_loop_walk(
        m,
        slope,
        steps,
        **controller_design(m, controller, poles, gain, q, r),
        perturbation=parse_floats("--perturb", perturb, m.n_x),
        x0=parse_floats("--state", state, m.n_x),
        torque_limit=torque_limit,
        gait=gait,
    )
    d = res.to_dict() | {"model": m.name, "slope": slope, "state_names": list(m.state_names)}
    if json:
        print_json(d)
        return
    rows = [(k, ", ".join(f"{v:+.6f}" for v in s)) for k, s in enumerate(d["states"])]
    print_table(
        f"{m.name} walker on slope {slope:g} rad ({res.stabilizer.method})",
        rows,
        ("step", "post-impact state"),
    )
    if d["fell"]:
        print(
            f"fell after {d['steps_walked']} steps: {d['fall_reason']} at t = {d['fall_time']:.3f} "
            f"{m.time_unit} into the step"
        )
    else:
        print(f"walked {d['steps_walked']} steps")


@passive_app.command("models")
def models_cmd(
    model: str = typer.Option(
        None,
        "--model",
        help="Only this walker: a built-in name or a walker "
        "spec file (.toml); default: every built-in walker.",
    ),
    json: bool = JSON_OPTION,
) -> None:
    """The passive walkers: state coordinates, slope range and parameters (unit, range, default),
    the names --param sets."""
    from bipedlab.passive.models import describe_models

    info = describe_models() if model is None else [load_model(model).describe()]
    if json:
        print_json({"models": info})
        return
    for d in info:
        rows = [("coordinate", c["name"], "", "rad", "", c["doc"]) for c in d["coordinates"]]
        rows += [
            ("parameter", p["name"], f"{p['value']:g}", p["unit"], p["range"], p["doc"])
            for p in d["params"]
        ]
        print_table(
            f"{d['name']}: {d['description']} (slope {d['slope_range'][0]:g}.."
            f"{d['slope_range'][1]:g} rad; {d['source']})",
            rows,
            ("", "name", "value", "unit", "range", "meaning"),
        )
