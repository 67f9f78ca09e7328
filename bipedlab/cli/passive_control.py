"""``bipedlab passive stabilize``, ``control-sim`` and ``robustness``: the step-to-step stabilizer."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import typer

from bipedlab._io import check_out_dir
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
    show_progress,
)
from bipedlab.errors import ParameterError


def _complex(e) -> str:
    return f"{e.real:+.6f}{e.imag:+.6f}i" if abs(e.imag) > 0 else f"{e.real:+.6f}"


@passive_app.command("stabilize")
def stabilize_cmd(
    slope: float = SLOPE_OPTION,
    controller: str = controller_option("pole"),
    poles: str = POLES_OPTION,
    gain: str = GAIN_OPTION,
    q: str = Q_OPTION,
    r: float = R_OPTION,
    gait: str = GAIT_OPTION,
    model: str = model_option(),
    param: list[str] = PARAM_OPTION,
    json: bool = JSON_OPTION,
) -> None:
    """Design the step-to-step stabilizer u = -L (x - x*) at a gait and check it on the nonlinear map."""
    from bipedlab.passive.control.stabilizer import nonlinear_closed_loop_eigenvalues, stabilize

    m = load_model(model, param)
    kw = controller_design(m, controller, poles, gain, q, r)
    stab = stabilize(m, slope, gait=gait, **kw)
    nonlinear = nonlinear_closed_loop_eigenvalues(m, stab)
    d = stab.to_dict() | {
        "model": m.name,
        "gait": gait,
        "state_names": list(m.state_names),
        "nonlinear_closed_loop_eigenvalues": [[float(e.real), float(e.imag)] for e in nonlinear],
        "nonlinear_spectral_radius": float(np.max(np.abs(nonlinear))),
        "design": {k: (np.diag(v).tolist() if k == "Q" else v) for k, v in kw.items()},
        "uncontrollable_mode": "one eigenvalue is 0 whatever L: every post-impact state lies on "
        "th1 + th2 = 2 slope, so A and B have no component along that normal",
    }
    if json:
        print_json(d)
        return
    rows = [
        (n, f"{v:+.6f}", f"{b:+.6f}", f"{g:+.6f}")
        for n, v, b, g in zip(m.state_names, stab.x_star, stab.B.ravel(), stab.L.ravel())
    ]
    print_table(
        f"{stab.method} stabilizer of the {gait} gait on slope {slope:g} rad",
        rows,
        ("state", "gait x*", "B = dS/du", "gain L"),
    )
    rows = [
        (i + 1, _complex(a), _complex(b))
        for i, (a, b) in enumerate(zip(stab.closed_loop_eigenvalues, nonlinear))
    ]
    print_table(
        "closed-loop eigenvalues (one is 0: the uncontrollable mode along th1 + th2)",
        rows,
        ("#", "A - B L", "nonlinear map x -> S(x, u(x))"),
    )


def _parse_event(name: str, text: str | None, n_values: int | None, what: str):
    if text is None:
        return None
    head, sep, tail = text.partition(":")
    try:
        step = int(head)
    except ValueError:
        step = -1
    if not sep or step < 0:
        raise ParameterError(name, text, f"STEP:{what} with STEP an integer >= 0")
    return step, parse_floats(name, tail, n_values)


@passive_app.command("control-sim")
def control_sim_cmd(
    slope: float = SLOPE_OPTION,
    steps: int = typer.Option(30, "--steps", help="Number of steps to walk (>= 0)."),
    controller: str = controller_option("pole"),
    poles: str = POLES_OPTION,
    gain: str = GAIN_OPTION,
    q: str = Q_OPTION,
    r: float = R_OPTION,
    perturb: str = typer.Option(
        None, "--perturb", help="Initial perturbation d1,...,dn of the gait state (rad, rad/s)."
    ),
    torque_limit: float = typer.Option(None, "--torque-limit", help="Saturate |u| at this, N m."),
    noise: float = typer.Option(
        0.0,
        "--noise",
        help="Std of measurement noise on each state, rad and rad/s (seeded by --seed).",
    ),
    seed: int = typer.Option(0, "--seed", help="Seed of the measurement noise."),
    push: str = typer.Option(
        None, "--push", help="K:DV1,DV2,DV3: rates jump by DV (rad/s) at the start of step K."
    ),
    slope_change: str = typer.Option(
        None,
        "--slope-change",
        help="K:SLOPE: the ground slope becomes "
        "SLOPE rad from step K (the stabilizer is not redesigned).",
    ),
    gait: str = GAIT_OPTION,
    model: str = model_option(),
    param: list[str] = PARAM_OPTION,
    json: bool = JSON_OPTION,
) -> None:
    """Walk N steps with the stabilizer in the loop (torque recomputed at each heel strike)."""
    from bipedlab.passive.control.closed_loop import Push, SlopeChange, closed_loop_walk

    m = load_model(model, param)
    kw = controller_design(m, controller, poles, gain, q, r)
    p = _parse_event("--push", push, m.n_q, "DV1,DV2,DV3")
    s = _parse_event("--slope-change", slope_change, 1, "SLOPE")
    res = closed_loop_walk(
        m,
        slope,
        steps,
        perturbation=parse_floats("--perturb", perturb, m.n_x),
        torque_limit=torque_limit,
        noise=noise,
        seed=seed,
        push=Push(p[0], tuple(p[1])) if p else None,
        slope_change=SlopeChange(s[0], s[1][0]) if s else None,
        gait=gait,
        **kw,
    )
    d = res.to_dict() | {"model": m.name, "slope": slope, "state_names": list(m.state_names)}
    if json:
        print_json(d)
        return
    n = res.steps_walked
    shown = list(range(n)) if n <= 20 else list(range(10)) + list(range(n - 10, n))
    rows = [
        (
            k,
            f"{res.errors[k]:.3e}",
            f"{res.torques[k]:+.4e}{' (sat)' if res.saturated[k] else ''}",
            f"{res.work[k]:+.3e}",
            f"{res.impact_loss[k]:.4f}",
        )
        for k in shown
    ]
    if n > 20:
        rows.insert(10, ("...", "", "", "", ""))
    print_table(
        f"{res.stabilizer.method} controller, {m.name} walker, slope {slope:g} rad",
        rows,
        ("step", "|x - x*| at start", "torque u (N m)", "actuator work (J)", "impact loss (J)"),
    )
    for e in res.events:
        print(e)
    if res.fell:
        print(f"fell after {n} steps: {res.fall.reason} at t = {res.fall.time:.3f} s into step {n}")
    else:
        print(f"walked {n} steps; final |x - x*| = {res.final_error_norm:.3e}")
    print(
        f"max |u| = {res.max_abs_torque:.4f} N m"
        + (f", saturated in {int(res.saturated.sum())} steps" if res.torque_limit else "")
    )


@passive_app.command("robustness")
def robustness_cmd(
    slope: float = SLOPE_OPTION,
    steps: int = typer.Option(100, "--steps", help="Steps the walker must survive."),
    torque_limit: float = typer.Option(
        None,
        "--torque-limit",
        help="Torque limit of the limited runs, "
        "N m (default 0.3; each controller also runs without).",
    ),
    no_limit: bool = typer.Option(False, "--no-limit", help="Skip the torque-limited runs."),
    random: int = typer.Option(4, "--random", help="Number of seeded random directions."),
    seed: int = typer.Option(0, "--seed", help="Seed of the random directions."),
    controllers: str = typer.Option(
        "none,pole,lqr", "--controllers", help="Comma-separated: none, pole, lqr, deadbeat."
    ),
    directions: str = typer.Option(
        None,
        "--directions",
        help="Only these directions, e.g. +th3,-dth1,'random 0' (default all).",
    ),
    rel_tol: float = typer.Option(0.05, "--rel-tol", help="Relative tolerance of the bisection."),
    out: Path = typer.Option(
        None, "--out", help="Folder for robustness.json (resumed on rerun) and robustness.png."
    ),
    gait: str = GAIT_OPTION,
    model: str = model_option(),
    param: list[str] = PARAM_OPTION,
    json: bool = JSON_OPTION,
    quiet: bool = typer.Option(False, "--quiet", help="No progress bar."),
) -> None:
    """Largest perturbation the stabilized walker survives, per direction, vs the passive walker."""
    from bipedlab.passive.control.robustness import (
        DEFAULT_TORQUE_LIMIT,
        FIGURE_FILE,
        config_label,
        robustness_study,
    )
    from bipedlab.viz.passive_analysis import plot_robustness

    m = load_model(model, param)
    if out is not None:
        check_out_dir("--out", out)
    if torque_limit is None:
        torque_limit = DEFAULT_TORQUE_LIMIT
    names = [c.strip() for c in controllers.split(",") if c.strip()]
    dirs = [d.strip() for d in directions.split(",") if d.strip()] if directions else None
    study = robustness_study(
        m,
        slope,
        n_steps=steps,
        controllers=names,
        torque_limit=None if no_limit else torque_limit,
        n_random=random,
        seed=seed,
        directions=dirs,
        rel_tol=rel_tol,
        gait=gait,
        out=out,
        progress=not (quiet or json) and show_progress(),
    )
    figure = plot_robustness(study, Path(out) / FIGURE_FILE) if out is not None else None
    d = study.to_dict() | {
        "figure": str(figure) if figure else None,
        "results": str(study.path) if study.path else None,
    }
    if json:
        print_json(d)
        return
    labels = list(dict.fromkeys(config_label(x.controller, x.torque_limit) for x in study.margins))
    table = {
        (config_label(x.controller, x.torque_limit), x.direction): x.margin for x in study.margins
    }
    dnames = list(dict.fromkeys(x.direction for x in study.margins))
    rows = [(dn, *(f"{table.get((lb, dn), float('nan')):.3g}" for lb in labels)) for dn in dnames]
    print_table(
        f"largest perturbation |dx| surviving {steps} steps (slope {slope:g} rad)",
        rows,
        ("direction", *labels),
    )
    if figure:
        print(f"figure: {figure}\nresults: {study.path}")
    else:
        print("use --out DIR to keep the results (a rerun resumes) and draw the figure")
