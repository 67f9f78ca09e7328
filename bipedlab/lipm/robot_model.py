"""Read a biped from its MuJoCo model file (MJCF, or URDF through MuJoCo's own URDF loader).

What is detected (:func:`read_model`), with the model compiled by ``mujoco.MjModel.from_xml_path``:

* **the base**: the body with the free joint (the pelvis/trunk); without one (a URDF), the first body;
* **the feet**: in the standing pose (keyframe ``home`` if the model has one, else the zero pose) the
  two bodies with collision geoms whose lowest point is nearest the ground, one left (y > 0) and one
  right of the base;
* **the legs**: the hinge joints on the path from each foot up to the bodies both legs share (the
  T1's waist joint lies above: it is not a leg joint); there must be six per leg, or the twelve
  names are given (``leg_joints``);
* **each joint**: its axis and a point on it in the base frame at the zero pose, its limits (when
  the model has none, ``None``), and the actuator driving it: kind (position servo, motor...),
  gains ``kp``/``kv``, torque limit;
* **the sole**: the bounding rectangle of the foot's collision boxes seen from below, and its plane
  (their lowest face);
* **mass** (the base's subtree) and the **CoM height** above the soles in the standing pose.

MuJoCo is imported here and only here (with :mod:`bipedlab.sim`, which imports it through
:func:`require_mujoco`): reading a model file needs the optional extra ``sim``.
"""

from __future__ import annotations

import functools
import os
import platform
import sys
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType

import numpy as np

from bipedlab.errors import ModelNotFoundError, OptionalDependencyError
from bipedlab.lipm.leg_ik import LegChain


def require_mujoco(purpose: str = "MuJoCo simulation") -> ModuleType:
    """Import and return the ``mujoco`` module.

    On Linux, a first import selects the EGL backend for offscreen rendering unless ``MUJOCO_GL`` is
    already set: MuJoCo reads that variable once, at import, and EGL is the backend that works without
    a display. A missing EGL library only matters when rendering (see :mod:`bipedlab.sim.render`).

    Parameters
    ----------
    purpose : str
        What needs MuJoCo, named in the error.

    Returns
    -------
    module
        The ``mujoco`` module.

    Raises
    ------
    OptionalDependencyError
        If ``mujoco`` is not installed (the message names ``pip install 'bipedlab[sim]'``).
    """
    if "mujoco" not in sys.modules and platform.system() == "Linux":
        os.environ.setdefault("MUJOCO_GL", "egl")
    try:
        import mujoco
    except ImportError:
        raise OptionalDependencyError("mujoco", "sim", purpose) from None
    return mujoco


# ---------------------------------------------------------------------------------------------
# Built-in robots are files: where each is found.


@dataclass(frozen=True)
class BuiltinModel:
    """Where a built-in robot's model file is looked for.

    Attributes
    ----------
    name : str
        The ``--robot`` name.
    title : str
        Human name and licence.
    env_var : str
        Environment variable naming the scene file.
    dev_path : pathlib.Path
        The scene relative to the repository root in development.
    menagerie : str
        Its name in the ``mujoco-menagerie`` package.
    """

    name: str
    title: str
    env_var: str
    dev_path: Path
    menagerie: str

    def not_found(self) -> str:
        """The message when the model cannot be found.

        Returns
        -------
        str
            One line naming the three ways to provide the model: ``--robot PATH``, the environment
            variable, the ``mujoco-menagerie`` package.
        """
        return (
            f"the {self.title} model was not found: pass --robot PATH/TO/{self.dev_path.parent.name}"
            f"/scene.xml, set ${self.env_var}, or pip install mujoco-menagerie (downloads it "
            f"when online)"
        )


BUILTIN_MODELS = {
    "op3": BuiltinModel(
        "op3",
        "ROBOTIS OP3 (MuJoCo Menagerie robotis_op3, Apache-2.0)",
        "BIPEDLAB_OP3_XML",
        Path("..") / "shared" / "models" / "robotis_op3" / "scene.xml",
        "robotis_op3",
    ),
    "t1": BuiltinModel(
        "t1",
        "Booster T1 (MuJoCo Menagerie booster_t1, Apache-2.0)",
        "BIPEDLAB_T1_XML",
        Path("..") / "shared" / "models" / "booster_t1" / "scene.xml",
        "booster_t1",
    ),
}
"""Robots read from a model file found on this machine."""


def repo_root() -> Path:
    """The source tree's root (where ``pyproject.toml`` is) for an editable install.

    Returns
    -------
    Path
        Two folders above this package's ``lipm`` folder.
    """
    return Path(__file__).resolve().parents[2]


def find_model_file(name: str) -> Path | None:
    """The scene file of built-in robot ``name``.

    Looked for in ``$ENV_VAR`` (:attr:`BuiltinModel.env_var`, which must then exist), else at
    ``../shared/models/...`` relative to the repository root.

    Parameters
    ----------
    name : str
        A key of :data:`BUILTIN_MODELS` (``"op3"``, ``"t1"``).

    Returns
    -------
    Path or None
        The file, or ``None`` when neither place has it (then :func:`load_builtin` tries
        ``mujoco-menagerie``).

    Raises
    ------
    ModelNotFoundError
        When the environment variable names a file that does not exist.
    """
    spec = BUILTIN_MODELS[name]
    env = os.environ.get(spec.env_var)
    if env:
        p = Path(env).expanduser()
        if not p.is_file():
            raise ModelNotFoundError(f"${spec.env_var} = {env!r}: no such file")
        return p
    dev = (repo_root() / spec.dev_path).resolve()
    return dev if dev.is_file() else None


def load_builtin(name: str):
    """The compiled model of built-in robot ``name``.

    The file found by :func:`find_model_file`, else the ``mujoco-menagerie`` package's scene (it
    downloads on first use).

    Parameters
    ----------
    name : str
        A key of :data:`BUILTIN_MODELS`.

    Returns
    -------
    model : mujoco.MjModel
        The compiled scene (shared: do not modify).
    source : str
        The file's path, or ``"mujoco-menagerie"``.

    Raises
    ------
    ModelNotFoundError
        Neither exists (or the menagerie cannot provide it, e.g. offline).
    """
    found = find_model_file(name)
    if found is not None:
        return compile_file(found), str(found)
    try:
        import mujoco_menagerie
    except ImportError:
        raise ModelNotFoundError(BUILTIN_MODELS[name].not_found()) from None
    try:
        return mujoco_menagerie.get(BUILTIN_MODELS[name].menagerie).model(
            "scene"
        ), "mujoco-menagerie"
    except Exception:  # noqa: BLE001 - offline, or the package changed its API
        raise ModelNotFoundError(BUILTIN_MODELS[name].not_found()) from None


def compile_file(path: str | os.PathLike):
    """The compiled ``MjModel`` of an MJCF or URDF file, once per file version (meshes take seconds).

    Callers share the returned model and must not modify it (the MuJoCo playback restores the one
    flag it changes).

    Parameters
    ----------
    path : path-like
        The MJCF (``.xml``) or URDF file; ``~`` is expanded.

    Returns
    -------
    mujoco.MjModel
        Cached per resolved path and modification time.

    Raises
    ------
    ModelNotFoundError
        The file does not exist or MuJoCo cannot load it.
    OptionalDependencyError
        ``mujoco`` is not installed.
    """
    p = Path(path).expanduser()
    if not p.is_file():
        raise ModelNotFoundError(f"model file {str(p)!r} does not exist")
    resolved = p.resolve()
    return _compiled(str(resolved), resolved.stat().st_mtime_ns)


@functools.lru_cache(maxsize=8)
def _compiled(path: str, mtime_ns: int):
    mujoco = require_mujoco("reading a robot model file")
    try:
        return mujoco.MjModel.from_xml_path(path)
    except ValueError as exc:  # MuJoCo's parse/compile errors
        raise ModelNotFoundError(f"cannot load {path!r}: {str(exc).splitlines()[0]}") from None


# ---------------------------------------------------------------------------------------------
# What a model file says about its legs.


@dataclass(frozen=True)
class Servo:
    """The actuator of one leg joint as the model declares it.

    Attributes
    ----------
    joint : str
    kind : str
        ``position`` (a PD servo: kp, kv), ``motor`` (torque), ``velocity``, ``general`` or ``none``.
    kp : float
        Position gain, N m/rad (0 for other kinds).
    kv : float
        Velocity gain (damping), N m s/rad.
    torque_limit : float
        Largest |torque|, N m (``inf`` when unlimited).
    armature : float
        Rotor inertia reflected to the joint, kg m^2.
    damping : float
        Joint damping, N m s/rad.
    """

    joint: str
    kind: str
    kp: float
    kv: float
    torque_limit: float
    armature: float
    damping: float


@dataclass(frozen=True, eq=False)
class ModelDescription:
    """What :func:`read_model` found (lengths in m, angles in rad, the base frame at the zero pose).

    Attributes
    ----------
    source : str
        The file read.
    model : mujoco.MjModel
        The compiled model (shared: do not modify).
    base_body : str
    legs : tuple[LegChain, LegChain]
        Left and right.
    lower, upper : tuple[float | None, ...]
        The 12 joint limits (left then right, chain order), ``None`` where the model has none.
    servos : tuple[Servo, ...]
        The 12 leg actuators.
    sole_rect : tuple[float, float, float, float]
        Left sole in the base frame at the zero pose: x_min, x_max, y_min, y_max, m.
    sole_z : float
        Height of the sole plane in the base frame at the zero pose, m.
    mass : float
        Total mass, kg.
    standing_pose : str
        ``"keyframe home"`` or ``"zero pose"``.
    standing_com_height : float
        CoM above the lowest sole point in that pose, m.
    home_qpos : numpy.ndarray
        (nq,) the standing pose's configuration.
    home_ctrl : numpy.ndarray
        (nu,) its actuator targets (keyframe ``ctrl``, else zeros).
    """

    source: str
    model: object
    base_body: str
    legs: tuple[LegChain, LegChain]
    lower: tuple
    upper: tuple
    servos: tuple[Servo, ...]
    sole_rect: tuple[float, float, float, float]
    sole_z: float
    mass: float
    standing_pose: str
    standing_com_height: float
    home_qpos: np.ndarray
    home_ctrl: np.ndarray


def _name(mujoco, model, kind, i: int) -> str:
    return mujoco.mj_id2name(model, kind, i) or f"#{i}"


def _base(mujoco, model) -> int:
    for j in range(model.njnt):
        if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_FREE:
            return int(model.jnt_bodyid[j])
    if model.nbody < 2:
        raise ModelNotFoundError("the model has no bodies")
    return 1  # a fixed-base model (URDF): its first body


def _is_collision(model, g: int) -> bool:
    return bool(model.geom_contype[g] or model.geom_conaffinity[g])


def _lowest_point(mujoco, model, data, g: int) -> float:
    """Lowest world z of geom ``g``'s bounding box (MuJoCo's ``geom_aabb`` in the geom frame: exact
    for boxes, tight for meshes), m."""
    rot = data.geom_xmat[g].reshape(3, 3)
    centre = data.geom_xpos[g] + rot @ model.geom_aabb[g, :3]
    return float(centre[2] - np.abs(rot[2]) @ model.geom_aabb[g, 3:])


def _ancestors(model, body: int) -> list[int]:
    out = [body]
    while out[-1] != 0:
        out.append(int(model.body_parentid[out[-1]]))
    return out


def _standing(mujoco, model):
    """(data at the standing pose, pose label, qpos, ctrl)."""
    data = mujoco.MjData(model)
    key = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, "home")
    if key >= 0:
        qpos, ctrl, label = model.key_qpos[key].copy(), model.key_ctrl[key].copy(), "keyframe home"
    else:
        qpos, ctrl, label = model.qpos0.copy(), np.zeros(model.nu), "zero pose"
    data.qpos[:] = qpos
    mujoco.mj_kinematics(model, data)
    mujoco.mj_comPos(model, data)
    return data, label, qpos, ctrl


def _find_feet(mujoco, model, data, base: int) -> tuple[int, int]:
    lowest: dict[int, float] = {}
    for g in range(model.ngeom):
        b = int(model.geom_bodyid[g])
        if b == 0 or not _is_collision(model, g) or base not in _ancestors(model, b) or b == base:
            continue
        lowest[b] = min(lowest.get(b, np.inf), _lowest_point(mujoco, model, data, g))
    base_rot, base_pos = data.xmat[base].reshape(3, 3), data.xpos[base]
    sides: dict[int, tuple[float, int]] = {}
    for b, z in lowest.items():
        y = float((base_rot.T @ (data.xpos[b] - base_pos))[1])
        side = 0 if y > 0 else 1
        if side not in sides or z < sides[side][0] - 1e-9:
            sides[side] = (z, b)
    if len(sides) < 2:
        raise ModelNotFoundError(
            "cannot find two feet: no collision geoms left and right of the base"
        )
    return sides[0][1], sides[1][1]


def _leg_joints_of(mujoco, model, foot: int, other_foot: int) -> list[int]:
    """Hinge joints from the shared bodies down to ``foot``, pelvis first."""
    shared = set(_ancestors(model, other_foot))
    path = []
    for b in _ancestors(model, foot):
        if b in shared:
            break
        path.append(b)
    joints = []
    for b in reversed(path):
        for j in range(model.body_jntadr[b], model.body_jntadr[b] + model.body_jntnum[b]):
            if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE:
                joints.append(j)
    return joints


def _servo(mujoco, model, j: int, name: str) -> Servo:
    dof = int(model.jnt_dofadr[j])
    acts = [
        a
        for a in range(model.nu)
        if model.actuator_trnid[a, 0] == j
        and model.actuator_trntype[a] == mujoco.mjtTrn.mjTRN_JOINT
    ]
    armature, damping = float(model.dof_armature[dof]), float(model.dof_damping[dof])
    if not acts:
        return Servo(name, "none", 0.0, 0.0, 0.0, armature, damping)
    a = acts[0]
    gain, bias = model.actuator_gainprm[a], model.actuator_biasprm[a]
    kp = float(gain[0])
    # MuJoCo's position servo: force = kp ctrl - kp q - kv qdot (biasprm = 0, -kp, -kv).
    if (
        model.actuator_biastype[a] == mujoco.mjtBias.mjBIAS_AFFINE
        and abs(bias[1] + kp) < 1e-9 * max(kp, 1.0)
        and kp > 0
    ):
        kind, kv = "position", float(-bias[2]) + 0.0
    elif model.actuator_biastype[a] == mujoco.mjtBias.mjBIAS_NONE:
        kind, kp, kv = "motor", 0.0, 0.0
    elif (
        model.actuator_biastype[a] == mujoco.mjtBias.mjBIAS_AFFINE and bias[1] == 0 and bias[2] < 0
    ):
        kind, kp, kv = "velocity", 0.0, float(-bias[2])
    else:
        kind, kv = "general", 0.0
    limit = np.inf
    if model.actuator_forcelimited[a]:
        limit = float(np.max(np.abs(model.actuator_forcerange[a])))
    if model.jnt_actfrclimited[j]:
        limit = min(limit, float(np.max(np.abs(model.jnt_actfrcrange[j]))))
    if kind == "motor" and model.actuator_ctrllimited[a]:
        limit = min(limit, float(np.max(np.abs(model.actuator_ctrlrange[a]))) * float(gain[0]))
    return Servo(name, kind, kp, kv, limit, armature, damping)


def _sole(mujoco, model, data, foot: int):
    """Sole rectangle (x0, x1, y0, y1) and plane height of ``foot``'s collision boxes, base frame."""
    boxes = [
        g for g in range(model.ngeom) if model.geom_bodyid[g] == foot and _is_collision(model, g)
    ]
    if not boxes:
        raise ModelNotFoundError(
            f"foot body {_name(mujoco, model, mujoco.mjtObj.mjOBJ_BODY, foot)!r}"
            " has no collision geom"
        )
    lo = np.full(3, np.inf)
    hi = np.full(3, -np.inf)
    for g in boxes:
        rot, c, size = data.geom_xmat[g].reshape(3, 3), data.geom_xpos[g], model.geom_size[g]
        c = c + rot @ model.geom_aabb[g, :3]
        half = np.abs(rot) @ (
            size if model.geom_type[g] == mujoco.mjtGeom.mjGEOM_BOX else model.geom_aabb[g, 3:]
        )
        lo, hi = np.minimum(lo, c - half), np.maximum(hi, c + half)
    return (float(lo[0]), float(hi[0]), float(lo[1]), float(hi[1])), float(lo[2])


def _ankle_centre(data, j_pitch: int, j_roll: int) -> np.ndarray:
    """Midpoint of the closest points of the two ankle axes (their crossing when they cross)."""
    p1, d1 = data.xanchor[j_pitch], data.xaxis[j_pitch]
    p2, d2 = data.xanchor[j_roll], data.xaxis[j_roll]
    if np.linalg.norm(np.cross(d1, d2)) < 1e-9:
        raise ModelNotFoundError("the two ankle joints turn about parallel axes")
    a, b = np.linalg.lstsq(np.column_stack([d1, -d2]), p2 - p1, rcond=None)[0]
    return 0.5 * (p1 + a * d1 + p2 + b * d2)


def read_model(
    path: str | os.PathLike | None = None,
    *,
    model=None,
    source: str | None = None,
    leg_joints: tuple[tuple[str, ...], tuple[str, ...]] | None = None,
) -> ModelDescription:
    """Detect a biped's legs, soles, servos and mass in a MuJoCo model (see the module docstring).

    Parameters
    ----------
    path : path-like, optional
        An MJCF or URDF file.
    model : mujoco.MjModel, optional
        An already compiled model instead (``source`` names it).
    source : str, optional
        Where ``model`` came from, recorded in the description (with ``path``: the path;
    default ``"model"``).
    leg_joints : (tuple[str, ...], tuple[str, ...]), optional
        The left and right leg joints, six each, pelvis to foot, when detection is ambiguous.

    Returns
    -------
    ModelDescription
        The legs (pelvis frame, x forward, y left, z up, m), soles, servos, mass (kg) and standing
        pose found.

    Raises
    ------
    ModelNotFoundError
        The file does not load, or has no two 6-joint legs with feet.
    """
    mujoco = require_mujoco("reading a robot model file")
    if model is None:
        if path is None:
            raise ModelNotFoundError("read_model needs a path or a compiled model")
        model, source = compile_file(path), str(path)
    source = source or "model"
    base = _base(mujoco, model)
    data_home, label, home_qpos, home_ctrl = _standing(mujoco, model)
    joint_id = functools.partial(mujoco.mj_name2id, model, mujoco.mjtObj.mjOBJ_JOINT)
    if leg_joints is not None:
        ids = []
        for names in leg_joints:
            if len(names) != 6:
                raise ModelNotFoundError(f"leg joints {list(names)}: six names per leg are needed")
            missing = [n for n in names if joint_id(n) < 0]
            if missing:
                raise ModelNotFoundError(f"the model has no joint named {missing[0]!r}")
            ids.append([joint_id(n) for n in names])
        feet = tuple(int(model.jnt_bodyid[j[-1]]) for j in ids)
    else:
        feet = _find_feet(mujoco, model, data_home, base)
        ids = [
            _leg_joints_of(mujoco, model, feet[0], feet[1]),
            _leg_joints_of(mujoco, model, feet[1], feet[0]),
        ]
        for side, j in zip(("left", "right"), ids):
            if len(j) != 6:
                names = [_name(mujoco, model, mujoco.mjtObj.mjOBJ_JOINT, i) for i in j]
                raise ModelNotFoundError(
                    f"the {side} leg has {len(j)} hinge joints {names}, not 6: "
                    "name the twelve leg joints (leg_joints)"
                )
    # The zero pose with the base at the origin: the legs' reference geometry.
    data = mujoco.MjData(model)
    data.qpos[:] = model.qpos0
    free = model.body_jntadr[base]
    if free >= 0 and model.jnt_type[free] == mujoco.mjtJoint.mjJNT_FREE:
        adr = model.jnt_qposadr[free]
        data.qpos[adr : adr + 7] = [0, 0, 0, 1, 0, 0, 0]
    mujoco.mj_kinematics(model, data)
    rot0, pos0 = data.xmat[base].reshape(3, 3), data.xpos[base].copy()

    def local(p):
        return rot0.T @ (np.asarray(p) - pos0)

    legs, lower, upper, servos = [], [], [], []
    rect, sole_z = None, None
    for side, (j_ids, foot) in enumerate(zip(ids, feet)):
        r, z = _sole(mujoco, model, data, foot)
        ankle = local(_ankle_centre(data, j_ids[4], j_ids[5]))
        sole_pt = np.array([ankle[0], ankle[1], local([0, 0, z])[2]])
        if side == 0:
            rect = tuple(
                float(v)
                for v in (
                    local([r[0], r[2], z])[0],
                    local([r[1], r[3], z])[0],
                    local([r[0], r[2], z])[1],
                    local([r[1], r[3], z])[1],
                )
            )
            sole_z = float(sole_pt[2])
        names = tuple(_name(mujoco, model, mujoco.mjtObj.mjOBJ_JOINT, j) for j in j_ids)
        legs.append(
            LegChain(
                names,
                tuple(tuple(float(v) for v in local(data.xanchor[j])) for j in j_ids),
                tuple(tuple(float(v) for v in rot0.T @ data.xaxis[j]) for j in j_ids),
                tuple(float(v) for v in sole_pt),
                _name(mujoco, model, mujoco.mjtObj.mjOBJ_BODY, foot),
            )
        )
        for j, name in zip(j_ids, names):
            limited = bool(model.jnt_limited[j])
            lower.append(float(model.jnt_range[j, 0]) if limited else None)
            upper.append(float(model.jnt_range[j, 1]) if limited else None)
            servos.append(_servo(mujoco, model, j, name))
    soles = [
        min(
            _lowest_point(mujoco, model, data_home, g)
            for g in range(model.ngeom)
            if model.geom_bodyid[g] == f and _is_collision(model, g)
        )
        for f in feet
    ]
    com_height = float(data_home.subtree_com[base][2] - min(soles))
    return ModelDescription(
        source=source,
        model=model,
        base_body=_name(mujoco, model, mujoco.mjtObj.mjOBJ_BODY, base),
        legs=(legs[0], legs[1]),
        lower=tuple(lower),
        upper=tuple(upper),
        servos=tuple(servos),
        sole_rect=rect,
        sole_z=sole_z,
        mass=float(model.body_subtreemass[base]),
        standing_pose=label,
        standing_com_height=com_height,
        home_qpos=home_qpos,
        home_ctrl=home_ctrl,
    )


def pose_com(desc: ModelDescription, joint_angles) -> np.ndarray:
    """Whole-body CoM with the legs at ``joint_angles`` and every other joint at its standing pose.

    Parameters
    ----------
    desc : ModelDescription
        The model, from :func:`read_model`.
    joint_angles : array_like
        (12,) leg joint angles, rad, in the model's own convention: the left leg's six joints then
        the right leg's, pelvis to foot (``desc.legs`` order).

    Returns
    -------
    numpy.ndarray
        (3,) CoM in the base body's frame (x forward, y left, z up), m.
    """
    mujoco = require_mujoco("reading a robot model file")
    model = desc.model
    data = mujoco.MjData(model)
    data.qpos[:] = desc.home_qpos
    base = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, desc.base_body)
    free = model.body_jntadr[base]
    if free >= 0 and model.jnt_type[free] == mujoco.mjtJoint.mjJNT_FREE:
        adr = model.jnt_qposadr[free]
        data.qpos[adr : adr + 7] = [0, 0, 0, 1, 0, 0, 0]
    for leg, q in zip(desc.legs, np.reshape(joint_angles, (2, 6))):
        for name, angle in zip(leg.joint_names, q):
            data.qpos[
                model.jnt_qposadr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)]
            ] = angle
    mujoco.mj_kinematics(model, data)
    mujoco.mj_comPos(model, data)
    rot = data.xmat[base].reshape(3, 3)
    return rot.T @ (data.subtree_com[base] - data.xpos[base])


def swing_inertia(desc: ModelDescription, joint_angles, joint: str) -> float:
    """Inertia felt by ``joint`` with the legs at ``joint_angles``.

    The diagonal entry of the joint-space inertia matrix: the links below the joint plus the rotor's
    armature, with every other joint locked.

    Parameters
    ----------
    desc : ModelDescription
        The model, from :func:`read_model`.
    joint_angles : array_like
        (12,) leg joint angles, rad, in the model's convention (``desc.legs`` order).
    joint : str
        The joint's name in the model.

    Returns
    -------
    float
        Inertia, kg m^2.
    """
    mujoco = require_mujoco("reading a robot model file")
    model = desc.model
    data = mujoco.MjData(model)
    data.qpos[:] = desc.home_qpos
    for leg, q in zip(desc.legs, np.reshape(joint_angles, (2, 6))):
        for name, angle in zip(leg.joint_names, q):
            data.qpos[
                model.jnt_qposadr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)]
            ] = angle
    mujoco.mj_forward(model, data)
    dof = model.jnt_dofadr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, joint)]
    unit, column = np.zeros(model.nv), np.zeros(model.nv)
    unit[dof] = 1.0
    mujoco.mj_mulM(model, data, column, unit)  # M e_dof: its dof entry is M[dof, dof]
    return float(column[dof])


__all__ = [
    "BUILTIN_MODELS",
    "BuiltinModel",
    "ModelDescription",
    "Servo",
    "compile_file",
    "find_model_file",
    "load_builtin",
    "pose_com",
    "read_model",
    "repo_root",
    "require_mujoco",
    "swing_inertia",
]
