"""The report's sections beyond the typical gait: stabilizer, LIPM demo (and, when present, families,
other walkers and MuJoCo walks). Each computes its numbers with the public API."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from bipedlab.report import Row, Section, Table, register_section

#: agreement asked of our gain with the printed one on its controllable part, N m/rad (N m s/rad):
#: the printed L has 5 decimals (rounding 5e-6); ours differs by up to 3e-5 (L ~ A / B amplifies the
#: ~1e-6 differences between the printed and our A and B)
GAIN_TOL = 1e-4


@register_section(in_quick=True, cost=1)
def stabilizer_section(out: Path, quick: bool) -> Section:
    """Paper 000, section 4: the stabilizer (B, and closed-loop poles with the printed L).

    Parameters
    ----------
    out : pathlib.Path
        The report's folder; figures go there.
    quick : bool
        A fast smoke run: the same design, a 30-step closed-loop walk instead of 100.

    Returns
    -------
    Section
    """
    from bipedlab.passive import paper000 as P
    from bipedlab.passive.control import nonlinear_closed_loop_eigenvalues, stabilize
    from bipedlab.passive.models import TorsoWalker

    model = TorsoWalker()
    paper = stabilize(model, P.SLOPE, gain=P.GAIN)
    ours = stabilize(model, P.SLOPE, controller="pole", poles=P.DESIRED_POLES)
    b = paper.B.ravel()
    rows = [
        Row(f"B[{n}]", p, float(v), "", 2e-5) for n, p, v in zip(model.state_names, P.B_TEXT, b)
    ]
    # the gain on its controllable part: L's component along the section normal c = (1, 1, 0, ...)/sqrt 2
    # moves no closed-loop pole (c^T A = c^T B = 0), so only L1 - L2 and L3..L6 are determined
    L = ours.L.ravel()
    l12 = f"{P.GAIN[0] - P.GAIN[1]:.5f}"  # exact: both printed to 5 decimals
    rows.append(Row("L1 - L2 (our pole placement)", l12, float(L[0] - L[1]), "N m/rad", GAIN_TOL))
    rows += [
        Row(
            f"L{k + 1} (our pole placement)",
            P.GAIN_TEXT[k],
            float(L[k]),
            "N m/rad" if k < 3 else "N m s/rad",
            GAIN_TOL,
        )
        for k in range(2, 6)
    ]
    rows += [
        Row(
            f"L{k + 1} alone (not determined: shown, not judged)",
            P.GAIN_TEXT[k],
            float(L[k]),
            "N m/rad",
        )
        for k in range(2)
    ]
    lin = np.sort(np.abs(paper.closed_loop_eigenvalues))
    nonlin = np.sort(np.abs(nonlinear_closed_loop_eigenvalues(model, paper)))
    rows += [
        Row(f"pole {k + 1} of A - B L (printed L)", p, float(v), "", 3e-3)
        for k, (p, v) in enumerate(zip(P.CLOSED_LOOP_POLES_TEXT, lin))
    ]
    rows += [
        Row(f"pole {k + 1} of the nonlinear closed loop (printed L)", p, float(v), "", 3e-3)
        for k, (p, v) in enumerate(zip(P.CLOSED_LOOP_POLES_TEXT, nonlin))
    ]
    own = np.sort(np.abs(ours.closed_loop_eigenvalues))
    rows += [
        Row(f"pole {k + 1}, our pole placement (requested)", p, float(v), "", 1e-6)
        for k, (p, v) in enumerate(zip(P.DESIRED_POLES_TEXT, own))
    ]
    from bipedlab.passive.control.closed_loop import closed_loop_walk
    from bipedlab.viz.control_plots import plot_convergence

    dx = np.array([0.0, 0.0, 0.0, 1e-3, 0.0, 0.0])
    n = 30 if quick else 100
    walks = [
        ("paper's printed L", closed_loop_walk(model, 0.05, n, controller=paper, perturbation=dx)),
        ("LQR (Q = I, R = 1)", closed_loop_walk(model, 0.05, n, controller="lqr", perturbation=dx)),
        (
            "passive (no torque)",
            closed_loop_walk(model, 0.05, n, controller="none", perturbation=dx),
        ),
    ]
    fig = plot_convergence(walks, out / "stabilizer_convergence.png")
    rows += [
        Row(
            f"{label}: steps walked of {n}",
            float(n) if "passive" not in label else None,
            float(w.steps_walked),
            "",
            0.0 if "passive" not in label else None,
        )
        for label, w in walks
    ]
    rows += [Row(f"{label}: final error", None, w.final_error_norm) for label, w in walks]
    return Section(
        "The stabilizer (paper 000, section 4)",
        text=(
            "Torque u between torso and stance leg, constant during a step; B = dS/du at the gait "
            "(variational equations). The mode along th1 + th2 is uncontrollable and sits at 0: every "
            "post-impact state lies on the section th1 + th2 = 2 gamma, so c^T A = c^T B = 0 for "
            "c = (1, 1, 0, 0, 0, 0), and the gain's component along c moves no pole. L is therefore "
            "determined only on the controllable part, L1 - L2 and L3..L6, which is where our pole "
            "placement (designed on the 5-D section) is compared with the printed L; L1 and L2 alone "
            "are shown, not judged. The printed L is also checked through the closed-loop poles it "
            "gives."
        ),
        tables=[Table("stabilizer", "Stabilizer: paper vs bipedlab", tuple(rows))],
        figures=[("Closed-loop walking from a 1e-3 perturbation: error and torque per step", fig)],
        data={"paper_gain": paper.to_dict(), "pole_placement": ours.to_dict()},
    )


@register_section(in_quick=True, cost=0.3)
def lipm_section(out: Path, quick: bool) -> Section:
    """Paper 002: the 3D-LIPM demo walk (0.34 s, 0.2 m, 0.05 m, z_c 0.3 m) on af10.

    Parameters
    ----------
    out : pathlib.Path
        The report's folder; figures go there.
    quick : bool
        A fast smoke run: the same plan (the section is the same either way).

    Returns
    -------
    Section
    """
    from bipedlab.lipm import paper002 as P
    from bipedlab.lipm.footsteps import LEFT
    from bipedlab.lipm.pattern import plan_walk
    from bipedlab.lipm.pendulum import time_constant
    from bipedlab.viz.lipm_plots import plot_top_view

    ts, zc = P.SINGLE_SUPPORT, P.COM_HEIGHT
    walk = plan_walk(
        "af10",
        step_length=P.STEP_LENGTH,
        step_width=P.STEP_WIDTH,
        single_support=ts,
        com_height=zc,
        distance=P.DISTANCE,
        rate=200.0,
    )
    tc = time_constant(zc)
    c, s = math.cosh(ts / tc), math.sinh(ts / tc)
    vx13 = P.STEP_WIDTH / 2 * (c - 1) / (tc * s)  # paper eq. 13, lateral (|v_x|), m/s
    vy13 = P.STEP_LENGTH / 2 * (c + 1) / (tc * s)  # paper eq. 13, forward, m/s
    plan = walk.footprints()
    k = walk.n_steps // 2  # a steady step in the middle of the walk
    t_end = walk.time[walk.step == k].min() + ts if np.any(walk.step == k) else 0.0
    j = int(np.argmin(np.abs(walk.time - t_end)))
    v = walk.com_velocity[j]
    final_v = float(np.hypot(*walk.com_velocity[-1, :2]))
    pos = plan.position
    distance = float(np.sum(np.hypot(*np.diff(pos[::2], axis=0).T))) if len(pos) > 2 else 0.0
    rows = [
        Row("distance walked", P.DISTANCE_TEXT, float(walk.com[-1, 0] - walk.com[0, 0]), "m", 0.01),
        Row("final CoM speed (stops)", 0.0, final_v, "m/s", 0.01),
        Row("steady step: forward end velocity (eq. 13)", vy13, float(v[0]), "m/s", 1e-6),
        Row("steady step: lateral end speed (eq. 13)", vx13, float(abs(v[1])), "m/s", 1e-6),
        Row("steps", None, float(walk.n_steps)),
        Row("duration", None, float(walk.time[-1]), "s"),
    ]
    fig = plot_top_view(walk, out / "lipm_top_view.png")
    return Section(
        "3D-LIPM walking (paper 002): the demo on af10",
        text=(
            "Start from standing with a weight shift and a smaller first step, the paper's walking "
            "primitive for steady steps, and one larger final step to the capture point; world frame "
            "x forward, y left (the paper's y and -x). Sampled at 200 Hz."
        ),
        tables=[Table("lipm_demo", "LIPM demo: paper vs bipedlab", tuple(rows))],
        figures=[("Top view: footprints, ZMP and CoM of the 2.8 m demo walk", fig)],
        data={
            "steps": walk.n_steps,
            "distance_footprints": distance,
            "sides": plan.side.tolist(),
            "left": int(LEFT),
        },
    )


@register_section(in_quick=True, cost=6)
def families_section(out: Path, quick: bool) -> Section:
    """Paper 000, section 2.2 and Figs. 2-7: both gait families over slope, and the paper's claims.

    Parameters
    ----------
    out : pathlib.Path
        The report's folder; figures go there.
    quick : bool
        A fast smoke run: the families over 0.01..0.15 rad instead of 0.005..0.3, the figures as PNG
        only (no SVG), a 2-step animation.

    Returns
    -------
    Section
    """
    from bipedlab.passive.analysis import model_families, summarize_families
    from bipedlab.passive.models import TorsoWalker
    from bipedlab.viz.passive_animation import animate_walk
    from bipedlab.viz.passive_plots import make_figures

    model = TorsoWalker()
    fams = model_families(model, (0.01, 0.15) if quick else (0.005, 0.3))
    summary = summarize_families(fams)
    figdir = out / "figures"
    paths = make_figures(model, figdir, fams, formats=("png",) if quick else ("png", "svg"))
    captions = {
        "fig2_stick_figure": "Fig. 2: a step of each gait on the 0.05 rad slope",
        "fig3_joint_angles": "Fig. 3: joint angles vs time",
        "fig4_torso_phase": "Fig. 4: torso phase portrait",
        "fig5_step_length": "Fig. 5: step length vs slope",
        "fig6_period": "Fig. 6: period vs slope",
        "fig7_cot_speed": "Fig. 7: cost of transport vs speed",
        "fig_eigenvalues": "Eigenvalue moduli vs slope against the unit circle",
        "fig_retraction": "Swing-leg retraction vs slope",
    }
    figures = [(captions.get(p.stem, p.stem), p) for p in paths if p.suffix == ".png"]
    long = fams["long"]
    i = int(np.argmin(np.abs(long.slope - 0.05)))
    anim = animate_walk(
        model, long.state[i], float(long.slope[i]), 2 if quick else 6, out / "walk_long.gif"
    )
    figures.append(("Animation: the long gait at 0.05 rad, to scale, real time", Path(anim.path)))
    rows = []
    for name, claim in summary.claims.items():
        holds = claim.get("holds")
        if holds is None:
            continue
        rows.append(
            Row(f"claim: {name.replace('_', ' ')}", 1.0, 1.0 if holds else 0.0, "1 = holds")
        )
    for f in summary.families:
        rows.append(
            Row(f"{f['name']} ({f['kind']}): slope range from", None, f["slope_extent"][0], "rad")
        )
        rows.append(
            Row(f"{f['name']} ({f['kind']}): slope range to", None, f["slope_extent"][1], "rad")
        )
    for f in fams.values():
        for b in f.bifurcations:
            rows.append(Row(f"{f.name}: {b.kind} at", None, float(b.slope), "rad"))
    return Section(
        "Gait families over slope (paper 000, section 2.2, Figs. 2-7)",
        text=summary.text,
        tables=[
            Table(
                "families",
                "Both families and the paper's claims (1 = holds, 0 = does not)",
                tuple(rows),
            )
        ],
        figures=figures,
        data=summary.to_dict(),
    )


@register_section(in_quick=True, cost=4)
def kneed_walker_section(out: Path, quick: bool) -> Section:
    """Your own walker: the kneed walker (knee strike, then heel strike), its gait and family.

    The cost of transport of a passive gait is the potential energy released per unit weight and
    distance, ``sin(slope)``: the two impacts' losses summed must give it.

    Parameters
    ----------
    out : pathlib.Path
        The report's folder; figures go to ``out/kneed``.
    quick : bool
        A fast smoke run: the family over 0.045..0.06 rad instead of 0.035..0.10, 2 animated steps.

    Returns
    -------
    Section
    """
    from bipedlab.passive.analysis import continue_family, find_gait
    from bipedlab.passive.dynamics import step_map
    from bipedlab.passive.models import load_model
    from bipedlab.viz.kneed_plots import make_kneed_figures

    model = load_model("kneed")
    gait = find_gait(model, model.reference_slope)
    step = step_map(model, gait.state, gait.slope)
    span = (0.045, 0.06) if quick else (0.035, 0.10)
    family = continue_family(
        model, gait, span, name="long", max_slope_step=0.01, locate=False, doubling=False
    )
    paths = make_kneed_figures(
        model, gait, {"long": family}, out / "kneed", steps=2 if quick else 4
    )
    cot_error = float(np.max(np.abs(family.cost_of_transport - np.sin(family.slope))))
    rows = [
        Row("slope", None, gait.slope, "rad"),
        Row("period", None, gait.period, "s"),
        Row("step length", None, gait.step_length, "m"),
        Row("max |eigenvalue| (stable below 1)", None, float(np.max(np.abs(gait.eigenvalues)))),
        *(
            Row(f"{name.replace('_', '-')} loss", None, loss, "J")
            for name, loss in step.impact_losses
        ),
        Row(
            "cost of transport vs sin(slope)",
            float(np.sin(gait.slope)),
            gait.cost_of_transport,
            "",
            1e-9,
        ),
        Row(f"max |COT - sin(slope)| over {span[0]:g}..{span[1]:g} rad", 0.0, cot_error, "", 1e-8),
    ]
    return Section(
        "Your own walker: the kneed walker (Hsu Chen 2007 parameters)",
        text=(
            "A walker with rigid thigh and shank whose swing knee is free until it locks at full "
            "extension (a plastic knee strike), then heel strike with the knee locked; built from "
            "the same derivation and step map as every model (bipedlab passive gait --model kneed)."
        ),
        tables=[Table("kneed", "Kneed walker: gait and energy balance", tuple(rows))],
        figures=[
            ("The kneed gait: a pose every fifth of a step, and the angles", paths["gait"]),
            ("The kneed walker's family over slope", paths["family"]),
            ("Animation: the kneed gait, to scale, real time", paths["animation"]),
        ],
    )


@register_section(in_quick=False, cost=8)
def mujoco_section(out: Path, quick: bool) -> Section:
    """Physics validation in MuJoCo: the planned walks played on af10 and the ROBOTIS OP3.

    Targets: each walk ends standing, walks its planned distance within 15 %, the OP3 at 0.2 m/s open
    loop and 0.25 m/s with feedback; the first OP3 walk's measured-vs-planned figures
    (:func:`bipedlab.viz.sim_plots.walk_figures`) are embedded.

    Parameters
    ----------
    out : pathlib.Path
        The report's folder; figures go there.
    quick : bool
        A fast smoke run: two 0.8 m walks instead of five 2.8 m ones.

    Returns
    -------
    Section
    """
    from bipedlab.errors import ModelNotFoundError
    from bipedlab.lipm.preview import plan_with
    from bipedlab.lipm.profile import robot_profile
    from bipedlab.lipm.robots import get_robot
    from bipedlab.sim import TorsoPush, load_sim_model, simulate_walk

    distance = 0.8 if quick else 2.8
    runs = [("af10", "lipm", False, None), ("op3", "lipm", False, None)]
    if not quick:
        runs += [
            ("op3", "preview", False, None),
            ("op3", "lipm", True, TorsoPush.parse("0.3@5")),
            ("af10", "preview", False, None),
        ]
    rows, data, skipped, figures = [], [], [], []
    for robot, generator, feedback, push in runs:
        try:
            model_robot = get_robot(robot)
            sim = load_sim_model(model_robot)
        except ModelNotFoundError as exc:
            skipped.append(f"{robot}: {exc}")
            continue
        profile = robot_profile(model_robot)
        bot = profile.with_gait(model_robot)
        pattern = plan_with(generator, bot, distance=distance)
        rep = simulate_walk(pattern, bot, sim, feedback=feedback, push=push, profile=profile)
        s = rep.summary()
        label = f"{robot}, {generator}" + (", feedback" if feedback else "")
        label += f", push {push.describe()}" if push else ""
        want_speed = 0.25 if (robot == "op3" and feedback) else (0.2 if robot == "op3" else None)
        rows += [
            Row(f"{label}: fell (0 = no)", 0.0, float(rep.fell), "", 0.0),
            Row(f"{label}: distance", distance, float(rep.distance), "m", 0.15 * distance),
            Row(f"{label}: average speed", want_speed, float(rep.speed), "m/s", None),
            Row(
                f"{label}: standing at the end (1 = yes)", 1.0, float(rep.standing_at_end), "", 0.0
            ),
            Row(f"{label}: max torso tilt", None, float(s["max_tilt_deg"]), "deg"),
            Row(f"{label}: CoP tracking RMS", None, float(s["cop_tracking_rms"]), "m"),
            Row(f"{label}: real-time factor", None, float(s["real_time_factor"]), "x"),
        ]
        data.append({"run": label} | s)
        if (
            robot == "op3" and not figures
        ):  # one walk's measured-vs-planned figures: the first OP3's
            from bipedlab.viz.sim_plots import walk_figures

            paths = walk_figures(rep, pattern, out / "figures", bot)
            captions = (
                "CoM and capture point, measured vs planned",
                "Centre of pressure vs planned ZMP, inside the support polygon",
                "Foot placement, measured vs planned",
                "Joint tracking error and torque vs limit",
            )
            figures = [(f"{label}: {c}", path) for c, path in zip(captions, paths)]
    if not rows:
        return Section(
            "Physics validation in MuJoCo", skipped="; ".join(skipped) or "no robot model"
        )
    text = (
        "Planned walks played through the position servos from a settled standing pose. Targets: "
        "OP3 >= 0.2 m/s open loop, >= 0.25 m/s with feedback (and a 0.3 N s lateral push); af10 "
        "walks the paper's demo. Distances are of the midpoint between the feet."
    )
    if skipped:
        text += " Skipped: " + "; ".join(skipped)
    return Section(
        "Physics validation in MuJoCo (af10 and the ROBOTIS OP3)",
        text=text,
        tables=[Table("mujoco", "MuJoCo walks: target vs measured", tuple(rows))],
        figures=figures,
        data={"runs": data},
    )


@register_section(in_quick=False, cost=35)
def passive_mujoco_section(out: Path, quick: bool) -> Section:
    """The passive gait in MuJoCo: the torso walker with the stabilizer in the loop, the compass gait
    with none (issue 23's targets: 100 steps, period and step length within 1 % of the hybrid model).

    Parameters
    ----------
    out : pathlib.Path
        The report's folder; the figure goes to ``out/figures``.
    quick : bool
        A fast smoke run: 10 steps each instead of 100.

    Returns
    -------
    Section
    """
    from bipedlab.passive.models import load_model
    from bipedlab.sim import walk_in_mujoco
    from bipedlab.viz.passive_mujoco_plots import plot_mujoco_walk

    steps, slope = (10 if quick else 100), 0.05
    rows, data, figures = [], {}, []
    for name, controller in (("torso", "pole"), ("compass", "none")):
        walk = walk_in_mujoco(load_model(name), slope, steps, controller)
        s = walk.summary()
        label = f"{name} ({walk.controller})"
        rows += [
            Row(f"{label}: steps walked", float(steps), float(walk.steps_walked), "", 0.0),
            Row(
                f"{label}: period vs the hybrid gait's",
                s["gait_period"],
                s["period"],
                "s",
                0.01 * s["gait_period"],
            ),
            Row(
                f"{label}: step length vs the hybrid gait's",
                s["gait_step_length"],
                s["step_length"],
                "m",
                0.01 * s["gait_step_length"],
            ),
            Row(f"{label}: largest step-time error", None, s["max_step_time_error"]),
            Row(f"{label}: impact, rates vs the plastic map", None, s["max_impact_error"], "rad/s"),
            Row(f"{label}: stance foot slip (largest)", None, s["max_slip"], "m"),
        ]
        data[name] = s
        path = out / "figures" / f"mujoco_{name}_walker.png"
        path.parent.mkdir(parents=True, exist_ok=True)
        plot_mujoco_walk(walk, path)
        figures.append(
            (f"The {name} walker in MuJoCo ({walk.controller}) vs the hybrid model", path)
        )
    c = data["torso"]["contact"]
    text = (
        f"The torso walker and the compass gait as planar MJCF models of their own parameters on a "
        f"{slope:g} rad slope, started on the hybrid model's gait (bipedlab passive mujoco). "
        "MuJoCo's contact replaces the plastic impact and the pinned stance foot: a pure damper "
        f"(solref 0 {c['solref'][1]:.3g}, solimp {' '.join(map(str, c['solimp']))}, friction "
        f"{c['friction']:g}, elliptic cone, impratio {c['impratio']:g}), RK4 at {c['timestep']:.2g} s, "
        f"each heel strike in steps of {c['impact_timestep']:.1g} s. The swing foot touches the floor "
        "only once it has passed the stance leg (the usual remedy for a straight leg's scuffing); "
        "heel strike is where MuJoCo's foot-floor distance reaches zero; the stabilizer's torque is "
        "computed from the state MuJoCo measures there and held during the step."
    )
    return Section(
        "The passive gait in MuJoCo",
        text=text,
        tables=[Table("passive_mujoco", "MuJoCo walks vs the hybrid model", tuple(rows))],
        figures=figures,
        data=data,
    )


@register_section(in_quick=False, cost=6)
def your_robot_section(out: Path, quick: bool) -> Section:
    """Your robot: the OP3 and the Booster T1 read from their model files, their derived gaits, and their
    walks in MuJoCo with bipedlab's balance feedback.

    The T1's targets (its walks take about a second each, so ``quick`` walks them too): 2.8 m, a
    90 deg turn over 1.5 m (final yaw within 5 deg) and a 5 N s lateral push at 4 s, each ending
    standing.

    Parameters
    ----------
    out : pathlib.Path
        The report's folder; figures go there.
    quick : bool
        A fast smoke run: the OP3 walks 0.8 m instead of 2.8 m.

    Returns
    -------
    Section
    """
    from bipedlab.errors import BipedlabError
    from bipedlab.lipm.pattern import plan_walk
    from bipedlab.lipm.profile import derive_profile
    from bipedlab.lipm.robots import get_robot
    from bipedlab.sim import TorsoPush, load_sim_model, simulate_walk

    # The T1's walks take about a second each in MuJoCo, so --quick walks the full targets too.
    walks = {
        "op3": [("walk", 0.8 if quick else 2.8, 0.0, None)],
        "t1": [
            ("walk", 2.8, 0.0, None),
            ("turn 90 deg", 1.5, 90.0, None),
            ("5 N s lateral push at 4 s", 2.8, 0.0, TorsoPush(5.0, 4.0)),
        ],
    }
    rows, data, skipped = [], [], []
    for name, runs in walks.items():
        try:
            robot = get_robot(name)
            sim = load_sim_model(robot)
        except BipedlabError as exc:  # the model file is absent on this machine
            skipped.append(f"{name}: {exc}")
            continue
        g = robot.gait
        label = f"{name} ({'closed-form' if robot.closed_form else 'Newton'} IK)"
        rows += [
            Row(f"{label}: leg length", None, robot.leg_length, "m"),
            Row(f"{label}: mass", None, robot.mass, "kg"),
            Row(f"{label}: derived CoM height", None, g.com_height, "m"),
            Row(f"{label}: derived step length", None, g.step_length, "m"),
            Row(f"{label}: derived single support", None, g.single_support, "s"),
        ]
        walked = []
        for what, distance, turn, push in runs:
            pattern = plan_walk(robot, distance=distance, turn=math.radians(turn))
            rep = simulate_walk(
                pattern, robot, sim, feedback=True, push=push, profile=derive_profile(robot)
            )
            run = f"{name} {what}, {distance:g} m"
            # The T1: +-5 % (+-10 % after a push, whose recovery steps sideways lengthen the feet's
            # path). The OP3 on its description's gait: +-15 %, as in the MuJoCo section (its
            # servos saturate through the swing, and the feedback's steps land up to ~6 % long).
            frac = 0.15 if name == "op3" else (0.10 if push else 0.05)
            tol = frac * distance
            rows += [
                Row(f"{run}: fell (0 = no)", 0.0, float(rep.fell), "", 0.0),
                Row(f"{run}: distance", distance, float(rep.distance), "m", tol),
                Row(
                    f"{run}: standing at the end (1 = yes)",
                    1.0,
                    float(rep.standing_at_end),
                    "",
                    0.0,
                ),
            ]
            if turn:
                yaw = math.degrees(float(rep.trace.torso_rpy[-1, 2]))
                rows.append(Row(f"{run}: final torso yaw", turn, yaw, "deg", 5.0))
            rows += [
                Row(f"{run}: speed", None, float(rep.speed), "m/s"),
                Row(f"{run}: max torso tilt", None, float(rep.max_tilt_deg), "deg"),
                Row(f"{run}: saturated fraction", None, float(rep.saturated_fraction), ""),
            ]
            walked.append({"walk": run, "turn_deg": turn} | rep.summary())
        data.append({"robot": robot.describe(), "walks": walked})
    if not rows:
        return Section("Your robot", skipped="; ".join(skipped))
    text = (
        "Each robot is read from its MJCF (Robot.from_mjcf): legs, joints, sole, servos, mass; "
        "the gait comes from the rules of bipedlab.lipm.robots.derive_gait, untuned, and is "
        "walked with the balance feedback (bipedlab sim walk --robot FILE --feedback), its gains "
        "scaled to the robot's mass and servo stiffness by the profile's rules "
        "(bipedlab.lipm.profile.derive_profile). "
        "Targets for the Booster T1: walk 2.8 m, turn 90 deg over 1.5 m (final yaw within 5 deg) "
        "and survive a 5 N s lateral push at 4 s, each ending standing; distances within 5 % "
        "(10 % after the push, whose recovery steps lengthen the path); the OP3's within 15 %."
    )
    if skipped:
        text += " Skipped: " + "; ".join(skipped)
    return Section(
        "Your robot (OP3 and Booster T1 from their model files)",
        text=text,
        tables=[Table("your_robot", "Detected, derived, walked: target vs measured", tuple(rows))],
        data={"robots": data},
    )


@register_section(in_quick=True, cost=11)
def command_walk_section(out: Path, quick: bool) -> Section:
    """Walking on command in MuJoCo (issue 14): the OP3's walking controller on velocity commands.

    Targets: turn in place >= 1.2 rad/s, sidestep >= 0.10 m/s, the command sequence (forward
    0.2 m/s, curve, sidestep, turn in place, backward, stop) without a fall within 15 % of each
    command, forward >= 0.40 m/s; each walk ends standing. Every number is measured.

    Parameters
    ----------
    out : pathlib.Path
        The report's folder (unused: the section has no figure).
    quick : bool
        A fast smoke run: a 2 s forward walk only.

    Returns
    -------
    Section
    """
    from bipedlab.errors import BipedlabError
    from bipedlab.lipm.robots import get_robot
    from bipedlab.sim import load_sim_model
    from bipedlab.sim.command_walk import (
        COMMAND_SEQUENCE,
        constant_command,
        simulate_command_walk,
    )

    try:
        robot = get_robot("op3")
        sim = load_sim_model(robot)
    except BipedlabError as exc:
        return Section("Walking on command in MuJoCo", skipped=str(exc))
    runs = [("forward 0.3 m/s command", constant_command(0.3, 0, 0, 2.0 if quick else 10.0))]
    if not quick:
        runs += [
            ("turn in place, 1.5 rad/s command", constant_command(0, 0, 1.5, 6.0)),
            ("sidestep, 0.11 m/s command", constant_command(0, 0.11, 0, 6.0)),
            ("command sequence", COMMAND_SEQUENCE),
        ]
    rows, data = [], []
    for label, commands in runs:
        rep = simulate_command_walk(robot, commands, sim)
        first = rep.segments[0].mean_velocity
        rows += [
            Row(f"{label}: fell (0 = no)", 0.0, float(rep.fell), "", 0.0),
            Row(
                f"{label}: standing at the end (1 = yes)", 1.0, float(rep.standing_at_end), "", 0.0
            ),
        ]
        if label.startswith("forward") and not quick:
            rows.append(
                Row(f"{label}: >= 0.40 m/s (1 = met)", 1.0, float(first[0] >= 0.40), "", 0.0)
            )
            rows.append(Row(f"{label}: achieved speed", None, float(first[0]), "m/s"))
        elif label.startswith("turn"):
            rows.append(
                Row(f"{label}: >= 1.2 rad/s (1 = met)", 1.0, float(first[2] >= 1.2), "", 0.0)
            )
            rows.append(Row(f"{label}: achieved rate", None, float(first[2]), "rad/s"))
        elif label.startswith("sidestep"):
            rows.append(
                Row(f"{label}: >= 0.10 m/s (1 = met)", 1.0, float(first[1] >= 0.10), "", 0.0)
            )
            rows.append(Row(f"{label}: achieved speed", None, float(first[1]), "m/s"))
        elif label == "command sequence":
            worst = max(s.tracking_error for s in rep.segments if s.tracking_error is not None)
            rows.append(Row(f"{label}: largest tracking error", 0.0, float(worst), "", 0.15))
        rows.append(Row(f"{label}: saturated fraction", None, float(rep.saturated_fraction), ""))
        data.append({"run": label} | rep.summary())
    text = (
        "The walking controller (bipedlab.lipm.walking_controller) on velocity commands, replanning "
        "every 4 ms from the measured state. Saturated: a servo at its torque limit or asked for "
        "more than the torque clip lets through. What bounds the forward speed is measured by "
        "`bipedlab sim speed-study --commanded`."
    )
    return Section(
        "Walking on command in MuJoCo (the ROBOTIS OP3)",
        text=text,
        tables=[Table("command", "Walking on command: target vs measured", tuple(rows))],
        data={"runs": data},
    )
