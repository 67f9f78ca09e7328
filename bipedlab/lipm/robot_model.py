"""Read a biped from its MuJoCo model file (MJCF, or URDF through MuJoCo's own URDF loader).

What is detected (:func:`read_model`), with the model compiled by ``mujoco.MjModel.from_xml_path``,
whatever conventions its maker used:

* **the base**: the body with the free joint (the pelvis/trunk); without one (a URDF), the root link
  (the world's child with the most mass below it);
* **the legs**: from the kinematic tree, not from collision flags: the two branches below the base
  that reach lowest at the zero pose (:func:`find_legs`; a waist above them is not part of a leg),
  each followed down to the end of its chain. Their hinge joints are the leg joints, six per leg in
  any order and about any axes (roles are told apart by :func:`bipedlab.lipm.robots.joint_roles`),
  or the twelve names are given (``leg_joints``);
* **the feet**: the bodies of the last joint of each chain; their floor-contact geoms, whether the
  model declares contacts by collision bitmasks or by explicit ``<pair>`` elements, and the sole from the
  compiled geoms' extents (:mod:`bipedlab.lipm.soles`);
* **each joint**: its axis and a point on it in the base frame at the zero pose, its limits (when
  the model has none, ``None``), and the actuator driving it as declared
  (:func:`bipedlab.lipm.servos.read_servo`);
* **the standing keyframe**: keyframe ``home``, else the model's first, if it stands (level soles at
  one height, the CoM above the support polygon, joints in range; else why not);
* **mass** (the base's subtree) and the keyframe's **CoM height** above the soles.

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
from bipedlab.lipm.soles import contact_geoms, sole_rectangle, sole_rotation, support_points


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
    resolved = model_file(path).resolve()
    return _compiled(str(resolved), resolved.stat().st_mtime_ns)


def _shown(text: str) -> str:
    return text if len(text) <= 80 else f"{text[:48]}...{text[-24:]}"


def model_file(path: str | os.PathLike, *, must_exist: bool = True) -> Path | None:
    """``path`` as an existing model file (``~`` expanded).

    Parameters
    ----------
    path : path-like
    must_exist : bool
        Raise when it is not a file; else return ``None``.

    Returns
    -------
    Path or None

    Raises
    ------
    ModelNotFoundError
        It does not exist, is a directory, or cannot be read (a name too long for the system),
        in one line with the name shortened to 80 characters.
    """
    p = Path(path).expanduser()
    shown = _shown(str(path))
    try:
        if p.is_file():
            return p
        problem = "is a directory, not a model file" if p.is_dir() else "does not exist"
    except OSError as exc:  # a name too long, a path through a file
        problem = f"cannot be read ({exc.strerror or exc})"
    if not must_exist:
        return None
    raise ModelNotFoundError(f"model file {shown!r} {problem}")


@functools.lru_cache(maxsize=8)
def _compiled(path: str, mtime_ns: int):
    mujoco = require_mujoco("reading a robot model file")
    try:
        if not is_urdf(path):
            return mujoco.MjModel.from_xml_path(path)
        return model_spec(path).compile()
    except ValueError as exc:  # MuJoCo's parse/compile errors
        raise ModelNotFoundError(f"cannot load {path!r}: {str(exc).splitlines()[0]}") from None


def is_urdf(path: str | os.PathLike) -> bool:
    """Whether ``path`` is a URDF (``.urdf``, or a ``<robot>`` document), not an MJCF.

    Parameters
    ----------
    path : path-like

    Returns
    -------
    bool
    """
    p = Path(path)
    if p.suffix.lower() == ".urdf":
        return True
    try:
        head = p.read_text(errors="replace")[:4000]
    except OSError:
        return False
    return "<robot" in head and "<mujoco" not in head


def model_spec(path: str | os.PathLike):
    """The ``mujoco.MjSpec`` of a model file, as bipedlab compiles it.

    A URDF keeps its links as bodies: MuJoCo's URDF loader would fuse the links fixed to their
    parent, the root link (the base) into the world among them; ``fusestatic`` is turned off.

    Parameters
    ----------
    path : path-like
        An MJCF or URDF file.

    Returns
    -------
    mujoco.MjSpec

    Raises
    ------
    ValueError
        MuJoCo cannot parse it.
    """
    mujoco = require_mujoco("reading a robot model file")
    spec = mujoco.MjSpec.from_file(str(path))
    if is_urdf(path):
        spec.compiler.fusestatic = False
    return spec


# ---------------------------------------------------------------------------------------------
# What a model file says about its legs.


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
        The 12 leg actuators as the model declares them (:func:`bipedlab.lipm.servos.read_servo`).
    foot_contacts : tuple[tuple[str, ...], tuple[str, ...]]
        Each foot's floor-contact geoms, described (``"box 'l_sole' (pair)"``).
    sole_rect : tuple[float, float, float, float]
        Left sole at the zero pose in its sole frame (the base frame turned by
        ``legs[0].sole_rotation``, the identity for a level sole): x_min, x_max, y_min, y_max, m.
    sole_z : float
        Height of the left sole plane in that frame, m.
    mass : float
        Total mass, kg.
    keyframe : str
        The standing keyframe's label (``"keyframe home"``), or ``""`` when the model has none.
    keyframe_problem : str
        Why that keyframe does not stand (``""`` when it does, or there is none).
    standing_com_height : float
        CoM above the soles in the keyframe, m (0 without a standing keyframe).
    home_qpos : numpy.ndarray
        (nq,) the keyframe's configuration, else ``qpos0``.
    home_ctrl : numpy.ndarray
        (nu,) its actuator targets (keyframe ``ctrl``, else zeros).
    """

    source: str
    model: object
    base_body: str
    legs: tuple[LegChain, LegChain]
    lower: tuple
    upper: tuple
    servos: tuple
    foot_contacts: tuple
    sole_rect: tuple[float, float, float, float]
    sole_z: float
    mass: float
    keyframe: str
    keyframe_problem: str
    standing_com_height: float
    home_qpos: np.ndarray
    home_ctrl: np.ndarray

    @property
    def standing_pose(self) -> str:
        """``"keyframe NAME"`` when the model's keyframe stands, else ``""``."""
        return "" if self.keyframe_problem else self.keyframe


def _name(mujoco, model, kind, i: int) -> str:
    return mujoco.mj_id2name(model, kind, i) or f"#{i}"


def base_body_id(mujoco, model) -> int:
    """The floating base: the body with the free joint; without one (a URDF), the child of the world
    with the largest subtree mass (the root link).

    Parameters
    ----------
    mujoco : module
    model : mujoco.MjModel

    Returns
    -------
    int
        Body id.

    Raises
    ------
    ModelNotFoundError
        The model has no body.
    """
    for j in range(model.njnt):
        if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_FREE:
            return int(model.jnt_bodyid[j])
    roots = [b for b in range(1, model.nbody) if model.body_parentid[b] == 0]
    if not roots:
        raise ModelNotFoundError("the model has no bodies")
    return max(roots, key=lambda b: (float(model.body_subtreemass[b]), -b))


def _ancestors(model, body: int) -> list[int]:
    out = [body]
    while out[-1] != 0:
        out.append(int(model.body_parentid[out[-1]]))
    return out


def zero_pose_data(mujoco, model, base: int):
    """MjData at the zero pose (``qpos0``) with a free base at the origin, level, after kinematics.

    Parameters
    ----------
    mujoco : module
    model : mujoco.MjModel
    base : int
        The base body.

    Returns
    -------
    mujoco.MjData
    """
    data = mujoco.MjData(model)
    data.qpos[:] = model.qpos0
    free = model.body_jntadr[base]
    if free >= 0 and model.jnt_type[free] == mujoco.mjtJoint.mjJNT_FREE:
        adr = model.jnt_qposadr[free]
        data.qpos[adr : adr + 7] = [0, 0, 0, 1, 0, 0, 0]
    mujoco.mj_kinematics(model, data)
    return data


def _reach(mujoco, model, data, base: int) -> np.ndarray:
    """Lowest point (base-frame z) of each body's subtree: its body origins and geoms, m."""
    rot, origin = data.xmat[base].reshape(3, 3), data.xpos[base]
    low = np.array([(rot.T @ (data.xpos[b] - origin))[2] for b in range(model.nbody)])
    for g in range(model.ngeom):
        b = int(model.geom_bodyid[g])
        if b and model.geom_type[g] != mujoco.mjtGeom.mjGEOM_PLANE:
            z = float(support_points(mujoco, model, data, g, rot, origin)[:, 2].min())
            low[b] = min(low[b], z)
    for b in range(model.nbody - 1, 0, -1):  # children come after their parents
        parent = int(model.body_parentid[b])
        low[parent] = min(low[parent], low[b])
    return low


LEG_SPLIT_TOLERANCE = 0.05
"""Two branches of the body tree are the legs when their lowest points (zero pose) differ by less
than this share of the branching body's height above the lowest point."""


def find_legs(mujoco, model, base: int) -> tuple[list[int], list[int]]:
    """The two leg chains of the body tree, as lists of bodies from the hip down (left, right).

    From the base down, the first body with two child branches that reach (nearly) equally low at
    the zero pose (within :data:`LEG_SPLIT_TOLERANCE`) is where the legs branch (the T1's waist lies
    above it); a body whose branches do not is passed through toward its lowest branch. Each leg
    then follows its lowest-reaching child to the end of the chain; the left leg is the one whose
    end lies at y > 0 in the base frame.

    Parameters
    ----------
    mujoco : module
    model : mujoco.MjModel
    base : int

    Returns
    -------
    left, right : list of int
        Body ids, the hip body first.

    Raises
    ------
    ModelNotFoundError
        No body has two such branches.
    """
    data = zero_pose_data(mujoco, model, base)
    low = _reach(mujoco, model, data, base)
    children: dict[int, list[int]] = {}
    for b in range(1, model.nbody):
        children.setdefault(int(model.body_parentid[b]), []).append(b)
    rot, origin = data.xmat[base].reshape(3, 3), data.xpos[base]
    node = base
    while True:
        kids = sorted(children.get(node, []), key=lambda b: (low[b], b))
        if not kids:
            raise ModelNotFoundError(
                "cannot find two feet: no body below the base has two branches (the legs) that "
                "reach the ground"
            )
        height = float((rot.T @ (data.xpos[node] - origin))[2] - low[kids[0]])
        if len(kids) >= 2 and low[kids[1]] - low[kids[0]] <= LEG_SPLIT_TOLERANCE * max(height, 0):
            break
        node = kids[0]
    legs = []
    for top in kids[:2]:
        chain = [top]
        while children.get(chain[-1]):
            chain.append(min(children[chain[-1]], key=lambda b: (low[b], b)))
        legs.append(chain)
    ys = [(rot.T @ (data.xpos[chain[-1]] - origin))[1] for chain in legs]
    return (legs[0], legs[1]) if ys[0] > ys[1] else (legs[1], legs[0])


def _leg_joints(mujoco, model, chain: list[int], side: str) -> list[int]:
    """The hinge joints along a leg chain, hip first; anything else than hinges is an error."""
    joints = []
    for b in chain:
        for j in range(model.body_jntadr[b], model.body_jntadr[b] + model.body_jntnum[b]):
            if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE:
                joints.append(j)
            else:
                kind = {1: "ball", 2: "slide"}.get(int(model.jnt_type[j]), "free")
                raise ModelNotFoundError(
                    f"the {side} leg has a {kind} joint "
                    f"{_name(mujoco, model, mujoco.mjtObj.mjOBJ_JOINT, j)!r}: bipedlab walks legs "
                    "of six hinge joints"
                )
    if len(joints) != 6:
        names = [_name(mujoco, model, mujoco.mjtObj.mjOBJ_JOINT, j) for j in joints]
        raise ModelNotFoundError(
            f"the {side} leg has {len(joints)} hinge joints {names}, not 6: bipedlab walks legs of "
            "six (hip yaw, roll, pitch, knee, ankle pitch, roll; a leg with fewer cannot keep its "
            "sole level as the pelvis sways), or name the twelve leg joints (leg_joints)"
        )
    return joints


def _keyframe(mujoco, model) -> tuple[str, np.ndarray, np.ndarray]:
    """(label, qpos, ctrl) of keyframe ``home``, else the model's first keyframe; ("", qpos0, 0)."""
    if model.nkey == 0:
        return "", model.qpos0.copy(), np.zeros(model.nu)
    key = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, "home")
    key = key if key >= 0 else 0
    name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_KEY, key)
    label = f"keyframe {name}" if name else f"keyframe {key}"
    return label, model.key_qpos[key].copy(), model.key_ctrl[key].copy()


KEYFRAME_TILT = 0.02
"""Largest sole tilt (rad) of a keyframe that stands."""

KEYFRAME_STEP = 0.005
"""Largest height difference between the two soles (m) of a keyframe that stands."""


def _support(mujoco, model, data, geoms, rot=np.eye(3), origin=np.zeros(3)) -> np.ndarray:
    return np.concatenate([support_points(mujoco, model, data, g, rot, origin) for g in geoms])


def _keyframe_problem(mujoco, model, qpos, base, feet, soles, joints) -> str:
    """Why keyframe ``qpos`` does not stand ("" when it does): soles level and at one height, the
    CoM above the support polygon, leg joints within their limits.

    ``soles`` holds, per foot, its zero-pose body pose (position, rotation) and its sole's corners
    and normal in the world at the zero pose."""
    data = mujoco.MjData(model)
    data.qpos[:] = qpos
    mujoco.mj_kinematics(model, data)
    mujoco.mj_comPos(model, data)
    for j in joints:
        q = float(qpos[model.jnt_qposadr[j]])
        lo, hi = model.jnt_range[j]
        if model.jnt_limited[j] and not lo - 1e-6 <= q <= hi + 1e-6:
            name = _name(mujoco, model, mujoco.mjtObj.mjOBJ_JOINT, j)
            return f"joint {name} = {q:.3f} rad is outside its range"
    corners = []
    for foot, (pos0, rot0, sole_corners, normal) in zip(feet, soles):
        moved = data.xmat[foot].reshape(3, 3) @ rot0.T  # the foot's rotation from the zero pose
        tilt = float(np.arccos(np.clip((moved @ normal)[2], -1.0, 1.0)))
        if tilt > KEYFRAME_TILT:
            return f"a sole is tilted {tilt:.3f} rad"
        corners.append((sole_corners - pos0) @ moved.T + data.xpos[foot])
    heights = [float(c[:, 2].mean()) for c in corners]
    if abs(heights[0] - heights[1]) > KEYFRAME_STEP:
        return f"the soles are {abs(heights[0] - heights[1]):.3f} m apart in height"
    if not _inside_hull(data.subtree_com[base][:2], np.concatenate(corners)[:, :2]):
        return "its CoM is outside the support polygon"
    return ""


def _inside_hull(point: np.ndarray, points: np.ndarray) -> bool:
    from scipy.spatial import ConvexHull, QhullError

    try:
        hull = ConvexHull(points)
    except QhullError:  # degenerate (collinear) support: nothing is strictly inside
        return False
    return bool(np.all(hull.equations[:, :2] @ point + hull.equations[:, 2] <= 1e-9))


def _describe_geom(mujoco, model, g: int) -> str:
    kind = mujoco.mjtGeom(int(model.geom_type[g])).name.removeprefix("mjGEOM_").lower()
    name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, g)
    paired = any(g in (model.pair_geom1[p], model.pair_geom2[p]) for p in range(model.npair))
    return f"{kind}" + (f" {name!r}" if name else "") + (" (pair)" if paired else "")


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
        keyframe found.

    Raises
    ------
    ModelNotFoundError
        The file does not load, or has no two 6-joint legs with feet that can touch the floor.
    """
    from bipedlab.lipm.servos import read_servo

    mujoco = require_mujoco("reading a robot model file")
    if model is None:
        if path is None:
            raise ModelNotFoundError("read_model needs a path or a compiled model")
        model, source = compile_file(path), str(path)
    source = source or "model"
    base = base_body_id(mujoco, model)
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
        chains = find_legs(mujoco, model, base)
        ids = [_leg_joints(mujoco, model, c, s) for c, s in zip(chains, ("left", "right"))]
        feet = tuple(int(model.jnt_bodyid[j[-1]]) for j in ids)
    geoms = []
    for foot in feet:
        found = contact_geoms(mujoco, model, foot)
        if not found:
            raise ModelNotFoundError(
                f"foot body {_name(mujoco, model, mujoco.mjtObj.mjOBJ_BODY, foot)!r} has no geom "
                "that can touch the floor (by contype/conaffinity or a <pair> with the floor)"
            )
        geoms.append(found)
    # The zero pose with the base at the origin: the legs' reference geometry.
    data = zero_pose_data(mujoco, model, base)
    rot0, pos0 = data.xmat[base].reshape(3, 3), data.xpos[base].copy()

    def local(p):
        return rot0.T @ (np.asarray(p) - pos0)

    legs, lower, upper, servos, soles = [], [], [], [], []
    rect, sole_z = None, None
    for side, (j_ids, foot) in enumerate(zip(ids, feet)):
        foot_name = _name(mujoco, model, mujoco.mjtObj.mjOBJ_BODY, foot)
        try:
            r_sole = sole_rotation(mujoco, model, data, geoms[side], rot0)
        except ValueError as exc:
            raise ModelNotFoundError(f"foot body {foot_name!r}: {exc}") from None
        frame = rot0 @ r_sole  # the sole frame's axes in the world
        r, z = sole_rectangle(_support(mujoco, model, data, geoms[side], frame, pos0))
        ankle = r_sole.T @ local(_ankle_centre(data, j_ids[4], j_ids[5]))  # in the sole frame
        sole_pt = r_sole @ np.array([ankle[0], ankle[1], z])
        if side == 0:
            rect, sole_z = r, float(z)
        corners = np.array([[x, y, z] for x in r[:2] for y in r[2:]]) @ frame.T + pos0
        soles.append(
            (data.xpos[foot].copy(), data.xmat[foot].reshape(3, 3).copy(), corners, frame[:, 2])
        )
        names = tuple(_name(mujoco, model, mujoco.mjtObj.mjOBJ_JOINT, j) for j in j_ids)
        legs.append(
            LegChain(
                names,
                tuple(tuple(float(v) for v in local(data.xanchor[j])) for j in j_ids),
                tuple(tuple(float(v) for v in rot0.T @ data.xaxis[j]) for j in j_ids),
                tuple(float(v) for v in sole_pt),
                foot_name,
                tuple(tuple(float(v) for v in row) for row in r_sole),
            )
        )
        for j, name in zip(j_ids, names):
            limited = bool(model.jnt_limited[j])
            lower.append(float(model.jnt_range[j, 0]) if limited else None)
            upper.append(float(model.jnt_range[j, 1]) if limited else None)
            servos.append(read_servo(mujoco, model, j, name))
    label, home_qpos, home_ctrl = _keyframe(mujoco, model)
    problem, com_height = "", 0.0
    if label:
        problem = _keyframe_problem(
            mujoco, model, home_qpos, base, feet, soles, [j for j_ids in ids for j in j_ids]
        )
        if not problem:
            key = mujoco.MjData(model)
            key.qpos[:] = home_qpos
            mujoco.mj_kinematics(model, key)
            mujoco.mj_comPos(model, key)
            lowest = min(float(_support(mujoco, model, key, g)[:, 2].min()) for g in geoms)
            com_height = float(key.subtree_com[base][2] - lowest)
    return ModelDescription(
        source=source,
        model=model,
        base_body=_name(mujoco, model, mujoco.mjtObj.mjOBJ_BODY, base),
        legs=(legs[0], legs[1]),
        lower=tuple(lower),
        upper=tuple(upper),
        servos=tuple(servos),
        foot_contacts=tuple(tuple(_describe_geom(mujoco, model, g) for g in gs) for gs in geoms),
        sole_rect=rect,
        sole_z=sole_z,
        mass=float(model.body_subtreemass[base]),
        keyframe=label,
        keyframe_problem=problem,
        standing_com_height=com_height,
        home_qpos=home_qpos,
        home_ctrl=home_ctrl,
    )


def _ankle_centre(data, j_a: int, j_b: int) -> np.ndarray:
    """Midpoint of the closest points of the two ankle axes (their crossing when they cross)."""
    p1, d1 = data.xanchor[j_a], data.xaxis[j_a]
    p2, d2 = data.xanchor[j_b], data.xaxis[j_b]
    if np.linalg.norm(np.cross(d1, d2)) < 1e-9:
        raise ModelNotFoundError("the two ankle joints turn about parallel axes")
    a, b = np.linalg.lstsq(np.column_stack([d1, -d2]), p2 - p1, rcond=None)[0]
    return 0.5 * (p1 + a * d1 + p2 + b * d2)


def _posed_data(mujoco, desc: ModelDescription, joint_angles, base_at_origin: bool):
    model = desc.model
    data = mujoco.MjData(model)
    data.qpos[:] = desc.home_qpos
    base = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, desc.base_body)
    free = model.body_jntadr[base]
    if base_at_origin and free >= 0 and model.jnt_type[free] == mujoco.mjtJoint.mjJNT_FREE:
        adr = model.jnt_qposadr[free]
        data.qpos[adr : adr + 7] = [0, 0, 0, 1, 0, 0, 0]
    for leg, q in zip(desc.legs, np.reshape(joint_angles, (2, 6))):
        for name, angle in zip(leg.joint_names, q):
            data.qpos[
                model.jnt_qposadr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)]
            ] = angle
    return data, base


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
    data, base = _posed_data(mujoco, desc, joint_angles, True)
    mujoco.mj_kinematics(desc.model, data)
    mujoco.mj_comPos(desc.model, data)
    rot = data.xmat[base].reshape(3, 3)
    return rot.T @ (data.subtree_com[base] - data.xpos[base])


def joint_inertias(desc: ModelDescription, joint_angles) -> np.ndarray:
    """Inertia felt by each leg joint with the legs at ``joint_angles``.

    The diagonal of the joint-space inertia matrix: the links below each joint plus its rotor's
    armature, with every other joint locked.

    Parameters
    ----------
    desc : ModelDescription
        The model, from :func:`read_model`.
    joint_angles : array_like
        (12,) leg joint angles, rad, in the model's convention (``desc.legs`` order).

    Returns
    -------
    numpy.ndarray
        (12,) inertias, kg m^2, in ``desc.legs`` order.
    """
    mujoco = require_mujoco("reading a robot model file")
    model = desc.model
    data, _ = _posed_data(mujoco, desc, joint_angles, False)
    mujoco.mj_kinematics(model, data)
    mujoco.mj_comPos(model, data)
    mujoco.mj_crb(model, data)  # the joint-space inertia matrix
    out = []
    unit, column = np.zeros(model.nv), np.zeros(model.nv)
    for leg in desc.legs:
        for name in leg.joint_names:
            dof = model.jnt_dofadr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)]
            unit[:] = 0.0
            unit[dof] = 1.0
            mujoco.mj_mulM(model, data, column, unit)  # M e_dof: its dof entry is M[dof, dof]
            out.append(float(column[dof]))
    return np.array(out)


__all__ = [
    "BUILTIN_MODELS",
    "KEYFRAME_STEP",
    "KEYFRAME_TILT",
    "LEG_SPLIT_TOLERANCE",
    "BuiltinModel",
    "ModelDescription",
    "base_body_id",
    "compile_file",
    "find_legs",
    "find_model_file",
    "is_urdf",
    "joint_inertias",
    "load_builtin",
    "model_file",
    "model_spec",
    "pose_com",
    "read_model",
    "repo_root",
    "require_mujoco",
    "zero_pose_data",
]
