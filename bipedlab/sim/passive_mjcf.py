"""A passive walker as a planar MuJoCo model, built from the walker's own parameter values.

The torso walker (paper 000) and the compass gait are point masses on massless straight legs, pinned
at the hip. Their MJCF is generated from the parameter values of the model instance (masses, lengths,
gravity, read by name; nothing typed by hand):

* a ``hip`` body moving in the sagittal plane (slide joints ``hip_x``, ``hip_z``; it does not
  rotate), carrying the hip mass;
* two legs ``leg_a``, ``leg_b`` and (torso walker) a ``torso``, each on a hinge about +y at the hip.
  The hip body never rotates, so each hinge angle is that link's angle from the vertical, clockwise
  positive seen with x forward and z up: exactly the walker's ``th1``/``th2``/``th3`` (the leg angle
  gives the foot-to-hip direction, ``R_y(th) (0, 0, -l)`` is the hip-to-foot vector);
* each link's point mass as an inertial at its place (``l_b`` below the hip on a leg, ``l_u`` above
  it on the torso) with a rotational inertia of 1e-12 of ``M l^2`` (``M`` the total mass; MuJoCo
  needs one);
* a point foot: a sphere of radius ``1e-5 l`` whose surface point at the leg's end is where the
  walker's foot is (its centre ``l - r`` from the hip), so rolling moves the pivot by ``r`` per rad;
* the slope as a floor plane tilted by ``gamma`` about +y (it descends toward +x), gravity along -z.

Only the feet collide, and only with the floor; which foot may touch is switched at run time
(:mod:`bipedlab.sim.passive_walker`). :class:`ContactModel` holds the contact, solver and integrator
settings and says why each was chosen.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

from bipedlab.errors import ParameterError
from bipedlab.lipm.robot_model import require_mujoco


@dataclass(frozen=True)
class PlanarBiped:
    """The mass distribution of a straight-legged planar biped with an optional torso.

    Attributes
    ----------
    leg_length : float
        Hip to foot, m.
    leg_mass : float
        Point mass of each leg, kg.
    leg_mass_below_hip : float
        Distance from the hip down the leg to its mass, m.
    hip_mass : float
        Point mass at the hip, kg (>= 0).
    torso_mass : float
        Point mass of the torso, kg; 0: no torso.
    torso_length : float
        Hip to the torso mass, m.
    g : float
        Gravitational acceleration, m/s^2.
    """

    leg_length: float
    leg_mass: float
    leg_mass_below_hip: float
    hip_mass: float
    torso_mass: float
    torso_length: float
    g: float

    @property
    def has_torso(self) -> bool:
        """Whether there is a torso link (state ``(th1, th2, th3, ...)``)."""
        return self.torso_mass > 0.0

    @property
    def total_mass(self) -> float:
        """All the point masses, kg."""
        return self.hip_mass + 2.0 * self.leg_mass + self.torso_mass


def _torso_walker(p: Callable[[str], float]) -> PlanarBiped:
    return PlanarBiped(
        leg_length=p("l_a") + p("l_b"),
        leg_mass=p("m_l"),
        leg_mass_below_hip=p("l_b"),
        hip_mass=p("m_h"),
        torso_mass=p("m_u"),
        torso_length=p("l_u"),
        g=p("g"),
    )


def _compass_gait(p: Callable[[str], float]) -> PlanarBiped:
    return PlanarBiped(
        leg_length=p("a") + p("b"),
        leg_mass=p("m"),
        leg_mass_below_hip=p("b"),
        hip_mass=p("m_h"),
        torso_mass=0.0,
        torso_length=0.0,
        g=p("g"),
    )


#: the smallest hip mass, over the total, that MuJoCo can walk: with less, the floating walker has a
#: mode of (almost) no mass when the legs cross (the hip swinging about the leg masses), which its
#: soft contact excites and RK4 cannot integrate (at 1e-4 of the total the compass gait's stance
#: foot is thrown off the floor as the legs cross; at 1e-3 it walks)
HIP_MASS_MIN = 1e-3

#: the walkers with a MuJoCo model: name -> their bodies from the parameter values (by name)
MJCF_WALKERS: dict[str, Callable[[Callable[[str], float]], PlanarBiped]] = {
    "torso": _torso_walker,
    "compass": _compass_gait,
}


def planar_biped(model: Any) -> PlanarBiped:
    """The bodies of a walker that has a MuJoCo mapping, from its parameter values.

    Parameters
    ----------
    model : WalkerModel
        A walker named in :data:`MJCF_WALKERS` (``torso``, ``compass``), any parameter values.

    Returns
    -------
    PlanarBiped

    Raises
    ------
    ParameterError
        Naming ``model``, for a walker without a MuJoCo mapping (the error lists those with one);
        naming ``m_h``, for a hip mass below :data:`HIP_MASS_MIN` of the total.
    """
    build = MJCF_WALKERS.get(model.name)
    if build is None:
        raise ParameterError(
            "model",
            model.name,
            f"a walker with a MuJoCo model: {', '.join(MJCF_WALKERS)} (the kneed walker, the "
            "simplest walker, the rimless wheel and spec files have none yet)",
        )
    body = build(lambda name: float(getattr(model.params, name)))
    if body.hip_mass < HIP_MASS_MIN * body.total_mass:
        raise ParameterError(
            "m_h",
            body.hip_mass,
            f">= {HIP_MASS_MIN * body.total_mass:.3g} kg ({HIP_MASS_MIN:g} of the total) for the "
            "MuJoCo model: a near-massless hip leaves it a mode without mass as the legs cross",
        )
    return body


@dataclass(frozen=True)
class ContactModel:
    """MuJoCo settings that make its soft contact approximate a plastic, non-slipping heel strike.

    Attributes
    ----------
    timestep : float
        Integration step over the walker's time scale ``sqrt(l / g)`` (3.1e-4: 1e-4 s for a 1 m
        leg), RK4. The torso walker's gait multiplies a step's errors by 69; RK4 ends its first step
        within 4e-4 (rad, rad/s) of the hybrid model, at this step or half of it (what is left is the
        contact), where semi-implicit Euler and implicitfast are 1.4e-2 off (7e-3 at half the step).
        At twice this step the stabilized torso walker falls after 22 steps.
    damping : float
        The contact's damping times the timestep, ``b dt`` (1.6: RK4's fastest decay of
        ``v' = -b v``). The contact is a pure damper, ``solref = (0, -b)`` (no spring): a foot
        that lands is stopped and stays where it stopped, with no rebound -- a plastic impact.
        (MuJoCo's default critically damped spring hands back ``e^-2 = 13.5 %`` of the landing
        speed when the contact opens.) The friction directions use the same damper.
    impact_substeps : int
        At heel strike the step shrinks by this factor and the damping grows by it until the new
        stance foot has stopped (100: the impact lasts ~6 us), so that the rates measured after the
        impact are those of the instant of heel strike.
    settle : float
        The impact is over when the new stance foot's contact point moves at less than this fraction
        of its landing speed.
    solimp : tuple of float
        Impedance ``(d0, dwidth, width)``: 0.999-0.9999, nearly hard (the foot creeps into the floor
        at ``(1 - d) g / b``, ~1e-6 m/s).
    friction : float
        Sliding friction coefficient, elliptic cone (2; the gaits of the torso walker and the compass
        gait at 0.05 rad ask at most 0.27 of the normal force, at heel strike and in stance).
    impratio : float
        Friction-to-normal impedance ratio (10: friction nearly as hard as the normal direction, so
        the stance foot does not creep sideways).
    foot_radius : float
        The foot sphere's radius over the leg length (1e-5: a point foot; MuJoCo's sphere-plane test
        is exact at any radius).
    """

    timestep: float = 3.1e-4
    damping: float = 1.6
    impact_substeps: int = 100
    settle: float = 1e-4
    solimp: tuple[float, float, float] = (0.999, 0.9999, 0.001)
    friction: float = 2.0
    impratio: float = 10.0
    foot_radius: float = 1e-5

    def step(self, body: PlanarBiped) -> float:
        """The integration step for ``body``, s."""
        return self.timestep * math.sqrt(body.leg_length / body.g)

    def describe(self, body: PlanarBiped) -> dict[str, Any]:
        """The settings in MuJoCo's terms, for reports.

        Parameters
        ----------
        body : PlanarBiped

        Returns
        -------
        dict
            ``integrator``, ``timestep`` (s), ``solref`` (the pure damper, 1/s), ``solimp``,
            ``friction``, ``cone``, ``impratio``, ``foot_radius`` (m), ``impact_timestep`` (s).
        """
        dt = self.step(body)
        return {
            "integrator": "RK4",
            "timestep": dt,
            "solref": [0.0, -self.damping / dt],
            "solimp": list(self.solimp),
            "friction": self.friction,
            "cone": "elliptic",
            "impratio": self.impratio,
            "foot_radius": self.foot_radius * body.leg_length,
            "impact_timestep": dt / self.impact_substeps,
            "impact_solref": [0.0, -self.damping * self.impact_substeps / dt],
        }


LEG_NAMES = ("leg_a", "leg_b")


def passive_mjcf(body: PlanarBiped, slope: float, contact: ContactModel = ContactModel()) -> str:
    """The MJCF text of the walker on the slope (see the module docstring for its layout).

    Parameters
    ----------
    body : PlanarBiped
    slope : float
        Slope angle ``gamma``, rad (the floor descends toward +x).
    contact : ContactModel

    Returns
    -------
    str
        The model: joints ``hip_x``, ``hip_z``, ``leg_a``, ``leg_b`` (and ``torso``), geoms
        ``floor``, ``leg_a_foot``, ``leg_b_foot``; ``leg_a`` starts as the stance leg (its foot
        collides, ``leg_b``'s does not).
    """
    l, dt = body.leg_length, contact.step(body)
    r = contact.foot_radius * l
    b = contact.damping / dt
    sol = (
        f'solref="0 {-b:.9g}" solimp="{" ".join(f"{v:g}" for v in contact.solimp)}" '
        f'friction="{contact.friction:g} 0 0"'
    )
    scale = 0.04 * l / max(body.total_mass, 1e-12) ** (1.0 / 3.0)

    def mass(name: str, m: float, z: float, rgba: str) -> str:
        # a point mass: its inertial, and a sphere to see it (no collision, no mass of its own)
        if m <= 0.0:
            return ""
        inertia = _tiny_inertia(body)
        return (
            f'<inertial pos="0 0 {z:.12g}" mass="{m:.12g}" diaginertia="{inertia:.6g} '
            f'{inertia:.6g} {inertia:.6g}"/>\n'
            f'        <geom name="{name}_mass" type="sphere" pos="0 0 {z:.12g}" '
            f'size="{scale * m ** (1 / 3):.6g}" rgba="{rgba}" {_VISUAL}/>'
        )

    legs = []
    for i, name in enumerate(LEG_NAMES):
        legs.append(
            f"""
      <body name="{name}">
        <joint name="{name}" type="hinge" axis="0 1 0"/>
        {mass(name, body.leg_mass, -body.leg_mass_below_hip, _LEG_RGBA[i])}
        <geom name="{name}_link" type="capsule" fromto="0 0 0 0 0 {-(l - r):.12g}"
              size="{0.008 * l:.6g}" rgba="{_LEG_RGBA[i]}" {_VISUAL}/>
        <geom name="{name}_foot" type="sphere" pos="0 0 {-(l - r):.12g}" size="{r:.6g}"
              contype="{1 if i == 0 else 0}" conaffinity="0" condim="3" {sol}/>
      </body>"""
        )
    torso = ""
    if body.has_torso:
        torso = f"""
      <body name="torso">
        <joint name="torso" type="hinge" axis="0 1 0"/>
        {mass("torso", body.torso_mass, body.torso_length, _TORSO_RGBA)}
        <geom name="torso_link" type="capsule" fromto="0 0 0 0 0 {body.torso_length:.12g}"
              size="{0.008 * l:.6g}" rgba="{_TORSO_RGBA}" {_VISUAL}/>
      </body>"""
    hip_mass = body.hip_mass
    hip_inertia = " ".join([f"{_tiny_inertia(body):.6g}"] * 3)
    hip_size = scale * max(body.hip_mass, 0.0) ** (1 / 3) + 0.01 * l
    children = "".join(legs) + torso
    return f"""<mujoco model="passive_{"torso" if body.has_torso else "compass"}_walker">
  <compiler angle="radian" inertiafromgeom="false"/>
  <option timestep="{dt:.9g}" gravity="0 0 {-body.g:.12g}" integrator="RK4" cone="elliptic"
          impratio="{contact.impratio:g}"/>
  <visual><global offwidth="640" offheight="480"/><quality shadowsize="0"/></visual>
  <asset>
    <texture type="skybox" builtin="gradient" rgb1=".55 .65 .78" rgb2=".95 .96 .98" width="64"
             height="64"/>
    <texture name="grid" type="2d" builtin="checker" width="256" height="256"
             rgb1=".82 .84 .86" rgb2=".68 .70 .73"/>
    <material name="grid" texture="grid" texrepeat="{1 / (0.25 * l):.6g} {1 / (0.25 * l):.6g}"
              texuniform="true"/>
  </asset>
  <worldbody>
    <light pos="0 -3 4" dir="0 .6 -.8" directional="true"/>
    <geom name="floor" type="plane" size="{400 * l:.6g} {0.6 * l:.6g} {0.1 * l:.6g}"
          euler="0 {slope:.15g} 0" material="grid" contype="1" conaffinity="1" condim="3" {sol}/>
    <body name="hip">
      <joint name="hip_x" type="slide" axis="1 0 0"/>
      <joint name="hip_z" type="slide" axis="0 0 1"/>
      <inertial pos="0 0 0" mass="{hip_mass:.12g}" diaginertia="{hip_inertia}"/>
      <geom name="hip_mass" type="sphere" size="{hip_size:.6g}" rgba="{_TORSO_RGBA}" {_VISUAL}/>{children}
    </body>
  </worldbody>
</mujoco>
"""


_VISUAL = 'contype="0" conaffinity="0" mass="0"'


def _tiny_inertia(body: PlanarBiped) -> float:
    # a point mass has none; MuJoCo needs more than mjMINVAL (1e-15) on a moving body
    return max(1e-12 * body.total_mass * body.leg_length**2, 1e-13)


_LEG_RGBA = (".20 .45 .75 1", ".85 .45 .15 1")
_TORSO_RGBA = ".35 .35 .38 1"


def compile_passive(body: PlanarBiped, slope: float, contact: ContactModel = ContactModel()):
    """The compiled MuJoCo model of :func:`passive_mjcf`.

    Parameters
    ----------
    body : PlanarBiped
    slope : float
        Slope angle, rad.
    contact : ContactModel

    Returns
    -------
    mujoco.MjModel
    """
    mujoco = require_mujoco("the passive walker in MuJoCo")
    model = mujoco.MjModel.from_xml_string(passive_mjcf(body, slope, contact))
    # MuJoCo's broad phase filters by body_contype, the OR of the body's geoms at compile time: the
    # swing leg's body must stay a collision candidate for its foot to be switched on at run time
    for name in LEG_NAMES:
        model.body_contype[model.body(name).id] = 1
    return model


def walker_mass_matrix(mj_model, body: PlanarBiped, q: np.ndarray) -> np.ndarray:
    """MuJoCo's mass matrix in the walker's coordinates, the stance foot (``leg_a``'s) pinned.

    With the stance foot at rest the hip moves as ``l (sin th1, cos th1)``: ``M_w = J^T M_mj J``
    with ``J = d(hip_x, hip_z, leg_a, leg_b, torso) / d(th1, th2, th3)``. It equals the walker's
    ``M(q)`` when the MJCF holds the walker's masses and lengths (the build-time check and the
    tests compare the two).

    Parameters
    ----------
    mj_model : mujoco.MjModel
        From :func:`compile_passive`.
    body : PlanarBiped
    q : numpy.ndarray
        The walker's angles ``(th1, th2[, th3])``, rad.

    Returns
    -------
    numpy.ndarray
        ``(n_q, n_q)``, kg m^2.
    """
    mujoco = require_mujoco("the passive walker in MuJoCo")
    data = mujoco.MjData(mj_model)
    n = len(q)
    data.qpos[2 : 2 + n] = q
    mujoco.mj_forward(mj_model, data)
    full = np.zeros((mj_model.nv, mj_model.nv))
    mujoco.mj_fullM(mj_model, data, full)
    # the pivot is the foot point, r below the sphere centre: l from the hip along the leg
    l = body.leg_length
    J = np.zeros((mj_model.nv, n))
    J[0, 0], J[1, 0] = l * math.cos(q[0]), -l * math.sin(q[0])
    J[2:, :] = np.eye(n)
    return J.T @ full @ J


__all__ = [
    "HIP_MASS_MIN",
    "MJCF_WALKERS",
    "LEG_NAMES",
    "ContactModel",
    "PlanarBiped",
    "compile_passive",
    "passive_mjcf",
    "planar_biped",
    "walker_mass_matrix",
]
