"""The passive gait walked in MuJoCo, with the discrete stabilizer closing the loop from what MuJoCo
measures at each heel strike.

bipedlab's hybrid model assumes an instantaneous plastic impact and a rigid, non-slipping stance foot.
:func:`walk_in_mujoco` puts the same walker (:mod:`bipedlab.sim.passive_mjcf`, built from its
parameter values) on a MuJoCo slope with MuJoCo's own soft contact, starts it on the hybrid model's
gait and walks it step by step:

* **Swing.** The swing foot cannot touch the floor until it has passed the stance leg and is clear of
  the floor: a straight-legged walker's swing foot passes through the ground at mid-stance, and
  ignoring that scuffing is the standard remedy (McGeer 1990; Garcia et al. 1998; the hybrid model
  does the same). From then on the step watches MuJoCo's foot-floor distance (``mj_geomDistance``,
  its collision test) and ends the integration step where it reaches zero.
* **Heel strike.** There the swing foot's contact is switched on and the old stance foot's off
  (instantaneous transfer of support, as the hybrid model assumes; left on, the straight trailing
  leg would scuff as it swings forward). MuJoCo then stops the new stance foot with its contact
  (:class:`~bipedlab.sim.passive_mjcf.ContactModel`: a pure damper, integrated in
  ``impact_substeps`` smaller steps) until its contact point is at rest.
* **Measurement.** The state at heel strike is read from MuJoCo: the angles where the foot touched,
  the rates once it has stopped (~6 us later), each hinge's angle and rate being the walker's
  coordinate (relabelled: the new stance leg is ``th1``). The heel strike is found from the contact,
  never from the clock.
* **Control.** The stabilizer (:func:`bipedlab.passive.control.stabilize`) gives the torque for the
  step from that state, projected on the Poincare section: ``u_k = u* - L (x_k - x*)``, applied between
  the torso and the stance leg and held during the step (paper 000); the previous step's torque is
  held during the few microseconds of the impact.

A fall in MuJoCo is an outcome (:attr:`MujocoWalk.fall_reason`), never an exception. Each step is also
compared with the hybrid model: its step map from MuJoCo's measured state with the same torque
(:attr:`MujocoWalk.hybrid_times`), and the plastic impact map from MuJoCo's pre-impact state
(:attr:`MujocoWalk.impact_errors`): how close MuJoCo's contact gets to the model's assumptions.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import numpy as np

from bipedlab.errors import ParameterError, check_range
from bipedlab.lipm.robot_model import require_mujoco
from bipedlab.sim.passive_mjcf import (
    LEG_NAMES,
    ContactModel,
    PlanarBiped,
    compile_passive,
    planar_biped,
    walker_mass_matrix,
)

#: a hip this close to the slope (over the leg length) has fallen
HIP_FALL_HEIGHT = 0.25
#: the swing foot is armed once this far above the floor (over the leg length) after passing
ARM_CLEARANCE = 1e-4
#: a stance foot this far above the floor (over the leg length) has left it (the hybrid model's
#: pinned foot never does: it would pull the walker down if the gait asked for it)
LIFT_OFF = 1e-4
#: integration steps taken at once while no event is near (one Python call)
CHUNK = 10
#: the longest walk (~5 min at 2.5x real time): no longer walk without a checkpoint
MAX_STEPS = 1000


@dataclass(frozen=True, eq=False)
class MujocoWalk:
    """A walk of a passive walker in MuJoCo and the hybrid model's numbers beside it.

    Steps are counted from 0; step ``k`` starts at the post-impact state ``states[k]`` and ends at a
    heel strike (MuJoCo's touchdown of the swing foot).

    Attributes
    ----------
    model : str
        The walker's name.
    slope : float
        Slope, rad.
    controller : str
        The stabilizer's method (``"none"``: no feedback).
    steps_requested : int
    state_names : tuple of str
    states : numpy.ndarray
        ``(steps_walked + 1, n_x)`` post-impact states in the walker's coordinates (rad, rad/s):
        the start (the gait) and each one MuJoCo measured, projected on the Poincare section.
    section_residuals : numpy.ndarray
        ``(steps_walked,)`` how far each measured state was off the section (rad; the foot radius and
        the floor's compliance), before the projection.
    pre_impact : numpy.ndarray
        ``(steps_walked, n_x)`` the state at each touchdown, before the impact (old labels).
    torques : numpy.ndarray
        ``(n_started,)`` torque between torso and stance leg held during each step, N m (zeros for a
        walker without an input).
    step_times, step_lengths : numpy.ndarray
        ``(steps_walked,)`` MuJoCo: touchdown to touchdown (s; step 0 from the start on the
        section), and the distance between the feet's contact points at touchdown (m).
    hybrid_times, hybrid_lengths : numpy.ndarray
        ``(steps_walked,)`` the hybrid model's step from ``states[k]`` with ``torques[k]`` (NaN
        where the model falls from there).
    impact_errors : numpy.ndarray
        ``(steps_walked,)`` largest difference of the rates after MuJoCo's impact from the plastic
        impact map of the hybrid model applied to MuJoCo's pre-impact state, rad/s.
    impact_durations : numpy.ndarray
        ``(steps_walked,)`` touchdown to the new stance foot at rest, s.
    slips : numpy.ndarray
        ``(steps_walked,)`` how far the stance foot's contact point moved along the slope during the
        step, m.
    gait_period, gait_step_length : float
        The hybrid model's gait (s, m).
    x_star : numpy.ndarray
        The gait's post-impact state.
    fall_reason : str or None
        ``hip_on_ground`` (the hip within a quarter leg of the slope), ``torso_past_horizontal``,
        ``stance_foot_lifted`` (the stance foot left the floor, which the hybrid model's pinned foot
        never does), ``no_heel_strike`` (none within the model's time limit),
        ``simulation_unstable``; None: no fall.
    fall_time : float or None
        When, s into the step that fell.
    contact : dict
        The MuJoCo settings (:meth:`ContactModel.describe`).
    sim_time, wall_time : float
        Simulated and elapsed seconds.
    video : str or None
        The video written.
    video_skipped : str
        Why no video was written although one was asked for (no OpenGL), else ``""``.
    """

    model: str
    slope: float
    controller: str
    steps_requested: int
    state_names: tuple[str, ...]
    states: np.ndarray
    section_residuals: np.ndarray
    pre_impact: np.ndarray
    torques: np.ndarray
    step_times: np.ndarray
    step_lengths: np.ndarray
    hybrid_times: np.ndarray
    hybrid_lengths: np.ndarray
    impact_errors: np.ndarray
    impact_durations: np.ndarray
    slips: np.ndarray
    gait_period: float
    gait_step_length: float
    x_star: np.ndarray
    fall_reason: str | None
    fall_time: float | None
    contact: dict[str, Any] = field(default_factory=dict)
    sim_time: float = 0.0
    wall_time: float = 0.0
    video: str | None = None
    video_skipped: str = ""

    @property
    def steps_walked(self) -> int:
        """Heel strikes reached."""
        return len(self.step_times)

    @property
    def fell(self) -> bool:
        """Whether the walker fell before walking the steps asked for."""
        return self.fall_reason is not None

    def _relative(self, values: np.ndarray, reference: float) -> tuple[float, float]:
        if len(values) == 0:
            return math.nan, math.nan
        rel = (values - reference) / reference
        return float(np.mean(values) / reference - 1.0), float(np.max(np.abs(rel)))

    def summary(self) -> dict[str, Any]:
        """The walk's numbers (no per-step arrays).

        Returns
        -------
        dict
            ``model``, ``slope`` (rad), ``controller``, ``steps_requested``, ``steps_walked``,
            ``fell``, ``fall_reason``, ``fall_time`` (s); the mean ``period`` (s) and
            ``step_length`` (m) in MuJoCo beside the gait's, their relative errors
            (``period_error``, ``step_length_error``: mean over the steps vs the gait) and the
            largest per-step ones (``max_step_time_error``, ``max_step_length_error``); the largest
            ``impact_error`` (rad/s), ``impact_duration`` (s), ``slip`` (m), ``section_residual``
            (rad) and ``|torque|`` (N m); the last state's distance from the gait
            (``final_state_error``); ``contact``, ``sim_time``, ``wall_time``,
            ``real_time_factor``, ``video``, ``video_skipped``.
        """
        period_err, step_time_err = self._relative(self.step_times, self.gait_period)
        length_err, step_length_err = self._relative(self.step_lengths, self.gait_step_length)

        def largest(a: np.ndarray) -> float:
            return float(np.max(np.abs(a))) if len(a) else math.nan

        return {
            "model": self.model,
            "slope": self.slope,
            "controller": self.controller,
            "steps_requested": self.steps_requested,
            "steps_walked": self.steps_walked,
            "fell": self.fell,
            "fall_reason": self.fall_reason,
            "fall_time": self.fall_time,
            "period": float(np.mean(self.step_times)) if self.steps_walked else math.nan,
            "gait_period": self.gait_period,
            "period_error": period_err,
            "max_step_time_error": step_time_err,
            "step_length": float(np.mean(self.step_lengths)) if self.steps_walked else math.nan,
            "gait_step_length": self.gait_step_length,
            "step_length_error": length_err,
            "max_step_length_error": step_length_err,
            "max_impact_error": largest(self.impact_errors),
            "max_impact_duration": largest(self.impact_durations),
            "max_slip": largest(self.slips),
            "max_section_residual": largest(self.section_residuals),
            "max_torque": largest(self.torques),
            "final_state_error": float(np.max(np.abs(self.states[-1] - self.x_star))),
            "contact": self.contact,
            "sim_time": self.sim_time,
            "wall_time": self.wall_time,
            "real_time_factor": self.sim_time / self.wall_time if self.wall_time > 0 else math.nan,
            "video": self.video,
            "video_skipped": self.video_skipped,
        }

    def to_dict(self) -> dict[str, Any]:
        """:meth:`summary` plus the per-step arrays (``states``, ``pre_impact``, ``torques``,
        ``step_times``, ``step_lengths``, ``hybrid_times``, ``hybrid_lengths``, ``impact_errors``,
        ``impact_durations``, ``slips``, ``section_residuals``), ``x_star`` and ``state_names``.

        Returns
        -------
        dict
        """
        return self.summary() | {
            "state_names": list(self.state_names),
            "x_star": self.x_star,
            "states": self.states,
            "pre_impact": self.pre_impact,
            "torques": self.torques,
            "step_times": self.step_times,
            "step_lengths": self.step_lengths,
            "hybrid_times": self.hybrid_times,
            "hybrid_lengths": self.hybrid_lengths,
            "impact_errors": self.impact_errors,
            "impact_durations": self.impact_durations,
            "slips": self.slips,
            "section_residuals": self.section_residuals,
        }


class _Touchdown:
    """What one step measured at its heel strike."""

    __slots__ = ("time", "x_minus", "x_plus", "length", "impact_duration", "slip")

    def __init__(self, t, x_minus, x_plus, length, impact_duration, slip):
        self.time, self.x_minus, self.x_plus = t, x_minus, x_plus
        self.length, self.impact_duration, self.slip = length, impact_duration, slip


class PassiveSim:
    """The walker in MuJoCo, stepped from heel strike to heel strike (see the module docstring).

    Parameters
    ----------
    body : PlanarBiped
    slope : float
        Slope angle, rad.
    contact : ContactModel
    time_limit : float
        No touchdown within this long after the last is a fall, s.
    """

    def __init__(
        self, body: PlanarBiped, slope: float, contact: ContactModel, time_limit: float = 5.0
    ):
        self.mujoco = require_mujoco("the passive walker in MuJoCo")
        self.body, self.slope, self.contact = body, slope, contact
        self.model = compile_passive(body, slope, contact)
        self.data = self.mujoco.MjData(self.model)
        m = self.model
        self.dt = m.opt.timestep
        self.radius = contact.foot_radius * body.leg_length
        self.hinges = [m.joint(n).qposadr[0] for n in LEG_NAMES]
        self.torso = m.joint("torso").qposadr[0] if body.has_torso else None
        self.feet = [m.geom(f"{n}_foot").id for n in LEG_NAMES]
        self.floor = m.geom("floor").id
        self.hip_body = m.body("hip").id
        self.contact_geoms = [self.floor, *self.feet]
        self.stance_solref = m.geom_solref[self.contact_geoms].copy()
        self.normal = np.array([math.sin(slope), 0.0, math.cos(slope)])
        self.tangent = np.array([math.cos(slope), 0.0, -math.sin(slope)])  # downhill
        self.time_limit = time_limit
        self.stance = 0
        self.torque = 0.0
        self.stance_start = np.zeros(3)
        self.stance_angle = 0.0
        warn = self.mujoco.mjtWarning
        self._bad = [
            int(w) for w in (warn.mjWARN_BADQACC, warn.mjWARN_BADQVEL, warn.mjWARN_BADQPOS)
        ]
        self._state_kind = self.mujoco.mjtState.mjSTATE_INTEGRATION
        self._checkpoint = np.zeros(self.mujoco.mj_stateSize(self.model, self._state_kind))
        self.on_chunk: Callable[[Any], None] | None = None

    # -- the walker's coordinates <-> MuJoCo -------------------------------------------------------
    def _order(self) -> list[int]:
        legs = [self.hinges[self.stance], self.hinges[1 - self.stance]]
        return legs + ([self.torso] if self.torso is not None else [])

    def state(self) -> np.ndarray:
        """The walker's state ``(th1, th2[, th3], rates)``: stance leg, swing leg, torso hinges."""
        # every joint here has one degree of freedom: its qpos and qvel addresses are the same
        order = self._order()
        d = self.data
        return np.array([d.qpos[i] for i in order] + [d.qvel[i] for i in order])

    def start(self, x: np.ndarray) -> None:
        """Put the walker at the post-impact state ``x``, the stance foot (``leg_a``) at the origin.

        The hip is where the pinned foot puts it, ``l (sin th1, cos th1)`` from the foot point, and
        moves with it.
        """
        d, l, r = self.data, self.body.leg_length, self.radius
        self.mujoco.mj_resetData(self.model, d)
        self.stance = 0
        self._enable(0, True)
        self._enable(1, False)
        n = len(x) // 2
        for i, adr in enumerate(self._order()):
            d.qpos[adr], d.qvel[adr] = x[i], x[n + i]
        th1, w1 = x[0], x[n]
        foot_centre = r * self.normal  # the sphere's lowest point at the origin
        hip = foot_centre + (l - r) * np.array([math.sin(th1), 0.0, math.cos(th1)])
        d.qpos[0], d.qpos[1] = hip[0], hip[2]
        # pinned foot at the origin: v_hip = w x hip, w = w1 about +y
        d.qvel[0], d.qvel[1] = w1 * hip[2], -w1 * hip[0]
        self.mujoco.mj_forward(self.model, d)
        self._mark_stance()

    def _mark_stance(self) -> None:
        # where the stance foot's contact point and leg angle are when its stance begins
        self.stance_start = self.contact_point(self.stance)
        self.stance_angle = float(self.data.qpos[self.hinges[self.stance]])

    def _enable(self, leg: int, on: bool) -> None:
        self.model.geom_contype[self.feet[leg]] = 1 if on else 0

    def apply(self, u: float) -> None:
        """Hold ``u`` (N m) between the torso and the stance leg: ``-u`` on ``th1``, ``+u`` on ``th3``."""
        d = self.data
        d.qfrc_applied[:] = 0.0
        self.torque = float(u)
        if self.torso is not None:
            d.qfrc_applied[self.hinges[self.stance]] = -u
            d.qfrc_applied[self.torso] = u

    def contact_point(self, leg: int) -> np.ndarray:
        """The lowest point of ``leg``'s foot sphere (from the last kinematics), m."""
        return self.data.geom_xpos[self.feet[leg]] - self.radius * self.normal

    def _distance(self, leg: int) -> float:
        self.mujoco.mj_kinematics(self.model, self.data)
        return float(
            self.mujoco.mj_geomDistance(
                self.model, self.data, self.feet[leg], self.floor, self.body.leg_length, None
            )
        )

    def _foot_speed(self, leg: int) -> float:
        """Speed of ``leg``'s contact point (needs current kinematics and velocities)."""
        vel = np.zeros(6)
        self.mujoco.mj_objectVelocity(
            self.model, self.data, self.mujoco.mjtObj.mjOBJ_GEOM, self.feet[leg], vel, 0
        )
        return float(np.linalg.norm(vel[3:] + np.cross(vel[:3], -self.radius * self.normal)))

    def _fall(self) -> str | None:
        # scalars only: this runs every few integration steps
        d = self.data
        if self._diverged():
            return "simulation_unstable"
        x, z = d.qpos[0], d.qpos[1]
        if x * self.normal[0] + z * self.normal[2] < HIP_FALL_HEIGHT * self.body.leg_length:
            return "hip_on_ground"
        if self.torso is not None and math.cos(d.qpos[self.torso]) < 0.0:
            return "torso_past_horizontal"
        if self._distance(self.stance) > LIFT_OFF * self.body.leg_length:
            return "stance_foot_lifted"
        return None

    def _advance(self, n: int) -> None:
        mj, m, d = self.mujoco, self.model, self.data
        mj.mj_getState(m, d, self._checkpoint, self._state_kind)
        mj.mj_step(m, d, nstep=n)
        if n > 1 and self._diverged():
            # MuJoCo reset the data: replay the chunk one step at a time to find what went first
            # (a stance foot that lifts off, then a flight it cannot integrate, takes < 1 ms)
            self._clear_warnings()
            mj.mj_setState(m, d, self._checkpoint, self._state_kind)
            for _ in range(n):
                mj.mj_getState(m, d, self._checkpoint, self._state_kind)
                mj.mj_step(m, d)
                if self._diverged() or self._fall() is not None:
                    break
        if self.on_chunk is not None:
            self.on_chunk(d)

    def _diverged(self) -> bool:
        w = self.data.warning
        return w[self._bad[0]].number + w[self._bad[1]].number + w[self._bad[2]].number > 0

    def _clear_warnings(self) -> None:
        for w in self.data.warning:
            w.number = 0

    # -- one step ------------------------------------------------------------------------------
    def step(self, t0: float) -> _Touchdown | tuple[str, float]:
        """Walk from the current post-impact state to the next heel strike.

        Parameters
        ----------
        t0 : float
            The time the step started (the last touchdown), s.

        Returns
        -------
        _Touchdown or (str, float)
            The heel strike, or a fall: its reason and the time into the step, s.
        """
        d = self.data
        swing = 1 - self.stance
        armed = False
        prev: tuple[float, float] | None = None  # (time, distance) of the last look
        while True:
            if (reason := self._fall()) is not None:
                # after a divergence MuJoCo has reset the data: the time is the last good step's
                when = self._checkpoint[0] if reason == "simulation_unstable" else d.time
                return reason, when - t0
            if d.time - t0 > self.time_limit:
                return "no_heel_strike", d.time - t0
            if not armed:
                self._advance(CHUNK)
                # passed: the swing foot is ahead of the stance foot along the slope
                xpos = d.geom_xpos
                ahead = (xpos[self.feet[swing]] - xpos[self.feet[self.stance]]) @ self.tangent
                if ahead > 0.0 and self._distance(swing) > ARM_CLEARANCE * self.body.leg_length:
                    armed = True
                continue
            dist = self._distance(swing)
            n = CHUNK
            if prev is not None and dist < prev[1]:
                rate = (dist - prev[1]) / (d.time - prev[0])  # m/s, < 0: coming down
                steps_to_floor = dist / (-rate * self.dt)
                if steps_to_floor <= 1.0:
                    return self._heel_strike(t0, dist, rate)
                n = int(min(CHUNK, max(1, steps_to_floor // 2)))
            prev = (d.time, dist)
            self._advance(n)

    def _heel_strike(self, t0: float, dist: float, rate: float) -> _Touchdown:
        m, d, mj = self.model, self.data, self.mujoco
        swing = 1 - self.stance
        # land on the floor: the partial step to the distance's zero (the contact is not on yet,
        # so no force acts before touchdown), refined by secant steps
        for _ in range(4):
            tau = dist / -rate
            if not (0.0 < tau < 2.0 * self.dt):
                break
            m.opt.timestep = tau
            mj.mj_step(m, d)
            m.opt.timestep = self.dt
            new = self._distance(swing)
            rate, dist = (new - dist) / tau, new
            if abs(dist) < 1e-9 * self.body.leg_length or dist < 0.0 or rate >= 0.0:
                break
        mj.mj_forward(m, d)
        t_strike = d.time
        x_minus = self.state()
        stance_foot, swing_foot = self.contact_point(self.stance), self.contact_point(swing)
        # the sphere rolls r per radian of the stance leg; what is left is slip
        rolled = self.radius * (self.data.qpos[self.hinges[self.stance]] - self.stance_angle)
        slip = float((stance_foot - self.stance_start) @ self.tangent - rolled)
        length = float(np.linalg.norm(swing_foot - stance_foot))
        landing_speed = self._foot_speed(swing)
        # transfer of support, then MuJoCo's impact in short steps with a proportionally stronger
        # damper (the same decay per step) until the new stance foot is at rest
        self._enable(swing, True)
        self._enable(self.stance, False)
        self.stance = swing
        self.apply(self.torque)
        k = self.contact.impact_substeps
        m.opt.timestep = self.dt / k
        m.geom_solref[self.contact_geoms, 1] = self.stance_solref[:, 1] * k
        for _ in range(50 * k):
            mj.mj_step(m, d)
            mj.mj_forward(m, d)
            if self._foot_speed(self.stance) < self.contact.settle * landing_speed:
                break
        m.opt.timestep = self.dt
        m.geom_solref[self.contact_geoms] = self.stance_solref
        x_after = self.state()
        n = len(x_after) // 2
        relabel = [1, 0] + list(range(2, n))
        x_plus = np.concatenate([x_minus[:n][relabel], x_after[n:]])
        self._mark_stance()
        return _Touchdown(t_strike, x_minus, x_plus, length, d.time - t_strike, slip)


def check_mjcf(model: Any, sim_model, body: PlanarBiped, *, tol: float = 1e-6) -> float:
    """Compare MuJoCo's mass matrix (stance foot pinned) with the walker's own at a few poses.

    Parameters
    ----------
    model : WalkerModel
        The walker (its ``mass_matrix``).
    sim_model : mujoco.MjModel
        Its MJCF, compiled.
    body : PlanarBiped
    tol : float
        Largest relative difference allowed.

    Returns
    -------
    float
        The largest relative difference found.

    Raises
    ------
    ParameterError
        Naming ``model``, when the MJCF does not hold the walker's masses and lengths (a spec of
        that name with another geometry).
    """
    rng = np.random.default_rng(0)
    worst = 0.0
    for _ in range(3):
        q = rng.uniform(-0.6, 0.6, model.n_q)
        ours, theirs = walker_mass_matrix(sim_model, body, q), model.mass_matrix(q)
        worst = max(worst, float(np.max(np.abs(ours - theirs)) / np.max(np.abs(theirs))))
    if not worst <= tol:
        raise ParameterError(
            "model",
            model.name,
            f"a {model.name} walker whose bodies the MuJoCo mapping knows (its mass matrix differs "
            f"by {worst:.1e})",
        )
    return worst


def walk_in_mujoco(
    model: Any,
    slope: float,
    steps: int = 100,
    controller: str = "none",
    *,
    gait: Any = "long",
    contact: ContactModel = ContactModel(),
    video: str | Path | None = None,
    progress: Callable[[int, int], None] | None = None,
    **design: Any,
) -> MujocoWalk:
    """Walk ``steps`` steps in MuJoCo from the hybrid model's gait, with the stabilizer in the loop.

    Parameters
    ----------
    model : WalkerModel
        A walker with a MuJoCo mapping (:data:`~bipedlab.sim.passive_mjcf.MJCF_WALKERS`: ``torso``,
        ``compass``), any parameter values.
    slope : float
        Slope angle, rad, in the model's range.
    steps : int
        Heel strikes to walk, 1 to ``MAX_STEPS`` (1000).
    controller : str
        The stabilizer (:func:`bipedlab.passive.control.stabilize`): ``"none"`` (no feedback: the
        compass gait's stable gait walks so), ``"pole"``, ``"lqr"``, ``"deadbeat"``, ``"gain"``.
    gait : {"long", "short"} or PeriodicOrbit
        The gait family to start on, or a period-1 gait of ``model`` on ``slope`` already found.
    contact : ContactModel
        MuJoCo's contact, solver and integrator settings.
    video : path, optional
        A ``.gif`` or ``.mp4`` (:mod:`bipedlab.sim.render`; skipped with a reason where no OpenGL
        exists).
    progress : callable, optional
        ``progress(steps_done, steps)`` after each heel strike.
    **design
        The stabilizer's keywords (``poles``, ``Q``, ``R``, ``gain``).

    Returns
    -------
    MujocoWalk
        A fall is an outcome (``fall_reason``).

    Raises
    ------
    ParameterError
        For a walker without a MuJoCo mapping, a slope outside the model's range, a bad ``steps``,
        a controller the walker cannot take, or a bad video path.
    GaitNotFoundError
        When the hybrid model has no such gait on ``slope``.
    """
    from bipedlab.passive.analysis import PeriodicOrbit, find_gait
    from bipedlab.passive.control import stabilize
    from bipedlab.passive.dynamics import step_map

    body = planar_biped(model)
    slope = model.check_slope(slope)
    if isinstance(steps, bool) or int(steps) != steps:
        raise ParameterError("steps", steps, f"an integer from 1 to {MAX_STEPS}")
    steps = int(check_range("steps", steps, 1, MAX_STEPS))
    recorder = None
    if video is not None:
        from bipedlab.sim.render import check_video_path

        check_video_path(video)
    orbit = gait if isinstance(gait, PeriodicOrbit) else find_gait(model, slope, gait=gait)
    stab = stabilize(model, slope, controller, gait=orbit, **design)
    sim = PassiveSim(body, slope, contact, float(model.time_limit))
    check_mjcf(model, sim.model, body)
    if video is not None:
        from bipedlab.sim.render import VideoRecorder

        recorder = VideoRecorder(
            sim.model,
            video,
            track_body=sim.hip_body,
            distance=3.0 * body.leg_length,
            azimuth=90.0,
            elevation=-8.0,
        )
        sim.on_chunk = recorder.maybe_capture
    n_u = model.n_u

    def torque(x: np.ndarray) -> float:
        return float(stab.u(x)[0]) if n_u else 0.0

    wall0 = time.perf_counter()
    x = np.array(stab.x_star, dtype=float)
    states, residuals, pre, torques = [x], [], [], []
    times, lengths, durations, slips, impact_errors = [], [], [], [], []
    fall_reason, fall_time = None, None
    t_last = 0.0
    try:
        sim.start(x)
        if recorder is not None:
            recorder.maybe_capture(sim.data)
        for k in range(steps):
            u = torque(x)
            sim.apply(u)
            torques.append(u)
            outcome = sim.step(t_last)
            if isinstance(outcome, tuple):
                fall_reason, fall_time = outcome
                break
            raw = outcome.x_plus
            residuals.append(model.on_section(raw, slope))
            x = model.from_section(model.to_section(raw, slope), slope)
            plastic = model.impact(outcome.x_minus)
            impact_errors.append(float(np.max(np.abs(raw[model.n_q :] - plastic[model.n_q :]))))
            states.append(x)
            pre.append(outcome.x_minus)
            times.append(outcome.time - t_last)
            lengths.append(outcome.length)
            durations.append(outcome.impact_duration)
            slips.append(outcome.slip)
            t_last = outcome.time
            if progress is not None:
                progress(k + 1, steps)
    finally:  # an interrupted walk still leaves the video of what it walked, and no ffmpeg behind
        written = recorder.close() if recorder is not None else None
    wall = time.perf_counter() - wall0
    video_path = str(written) if written is not None else None
    skipped = recorder.skipped if recorder is not None else ""
    hybrid_t, hybrid_l = [], []
    for xk, uk in zip(states[: len(times)], torques):
        res = step_map(model, xk, slope, uk if n_u else 0.0)
        hybrid_t.append(math.nan if res.fell else res.time)
        hybrid_l.append(math.nan if res.fell else res.step_length)
    n_x = model.n_x
    return MujocoWalk(
        model=model.name,
        slope=slope,
        controller=stab.method,
        steps_requested=steps,
        state_names=tuple(model.state_names),
        states=np.array(states),
        section_residuals=np.array(residuals),
        pre_impact=np.array(pre).reshape(-1, n_x),
        torques=np.array(torques),
        step_times=np.array(times),
        step_lengths=np.array(lengths),
        hybrid_times=np.array(hybrid_t),
        hybrid_lengths=np.array(hybrid_l),
        impact_errors=np.array(impact_errors),
        impact_durations=np.array(durations),
        slips=np.array(slips),
        gait_period=float(orbit.period),
        gait_step_length=float(orbit.step_lengths[0]),
        x_star=np.array(stab.x_star, dtype=float),
        fall_reason=fall_reason,
        fall_time=fall_time,
        contact=contact.describe(body),
        sim_time=float(sim.data.time),
        wall_time=wall,
        video=video_path,
        video_skipped=skipped,
    )


__all__ = ["MujocoWalk", "PassiveSim", "check_mjcf", "walk_in_mujoco"]
