"""Walking animations of a planar passive walker, drawn to scale in the world frame.

The world frame is the model's drawing frame (x forward along the horizontal, y up) with the first
stance foot at the origin; the slope is the line ``y = -tan(gamma) x`` and each heel strike moves the
stance foot to where the swing foot landed, so the feet advance down the slope step after step. Legs
are drawn from each foot to the hip (through the knee, ``knee`` and ``stance_knee`` drawing points, when
the model has knees: thigh and shank), the torso from the hip to its mass, and every point mass and
rigid link's centre of mass as a disc whose area is proportional to its mass.

Pacing is real time: frames are sampled every ``dt`` seconds of simulated time and shown for ``dt``
seconds each (``dt = 1/fps``, rounded to the 10 ms resolution of GIF frame delays).

The passive gaits are unstable (the long gait's largest eigenvalue is about 69 at 0.05 rad), so
integrating several steps from the fixed point amplifies its ~1e-10 residual until the walker falls
after 5 or 6 steps. ``mode="periodic"`` (the default) therefore animates the gait itself: the exact
periodic step, repeated. ``mode="simulate"`` integrates the steps one after another and shows the
drift (and the fall, if it comes).
"""

from __future__ import annotations

import math
import shutil
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np

from bipedlab._io import atomic_path
from bipedlab.errors import ParameterError
from bipedlab.passive.dynamics.hybrid import simulate, step_map
from bipedlab.passive.models.base import WalkerModel


@dataclass(frozen=True)
class WalkFrames:
    """Samples of a walk for drawing.

    ``times`` (n,), s; ``states`` (n, n_x); ``feet`` (n, 2) world position of the stance foot, m;
    ``step_index`` (n,) which step each frame is in; ``dt`` frame interval, s; ``fell``: whether the
    walk ended in a fall; ``slope``, rad.
    """

    times: np.ndarray
    states: np.ndarray
    feet: np.ndarray
    step_index: np.ndarray
    dt: float
    slope: float
    fell: bool

    def __len__(self) -> int:
        return len(self.times)


def frame_interval(fps: float) -> float:
    """Frame interval for ``fps`` frames per second, rounded to the 10 ms of a GIF delay.

    Parameters
    ----------
    fps : float
        Frames per second, 1/s; 1 to 100.

    Returns
    -------
    float
        The interval, s: ``round(100 / fps) / 100`` (at least 0.01), so the frames' timing and their
        GIF delays agree exactly.

    Raises
    ------
    ParameterError
        Naming ``fps``, when it is not a finite number in [1, 100].
    """
    if not (isinstance(fps, (int, float)) and math.isfinite(fps) and 1 <= fps <= 100):
        raise ParameterError("fps", fps, "1 <= fps <= 100 frames per second")
    return max(1, round(100.0 / fps)) / 100.0


def expected_frames(total_time: float, dt: float) -> int:
    """Number of frames sampled every ``dt`` over ``[0, total_time]``, both ends included.

    Parameters
    ----------
    total_time : float
        Duration of the walk, s.
    dt : float
        Frame interval, s (see :func:`frame_interval`).

    Returns
    -------
    int
        ``floor(total_time / dt) + 1`` (a frame at ``t = 0`` and one every ``dt`` up to the end; a
        1e-9 slack keeps an end that falls on a frame time from being lost to rounding).
    """
    return int(math.floor(total_time / dt + 1e-9)) + 1


def walk_frames(
    model: WalkerModel,
    state: np.ndarray,
    slope: float,
    steps: int,
    *,
    fps: float = 25,
    mode: str = "periodic",
) -> WalkFrames:
    """Sample ``steps`` steps from the post-impact ``state`` every ``1/fps`` s (see the module docstring).

    Parameters
    ----------
    model : WalkerModel
        The walker.
    state : numpy.ndarray
        Post-impact state at the start of the first step, shape ``(model.n_x,)``, the model's
        coordinates (rad, rad/s).
    slope : float
        Ground slope ``gamma``, rad (positive: downhill in +x).
    steps : int
        Number of steps, >= 1.
    fps : float
        Frames per second of simulated time, 1 to 100; the interval is rounded as in
        :func:`frame_interval`.
    mode : {"periodic", "simulate"}
        ``"periodic"``: the one step from ``state``, repeated ``steps`` times (the exact gait);
        ``"simulate"``: the steps integrated one after another (drift, and the fall if it comes; the
        falling motion is included).

    Returns
    -------
    WalkFrames
        The sampled states, stance-foot positions (m, world frame) and step indices.

    Raises
    ------
    ParameterError
        For ``steps`` not an integer >= 1, an unknown ``mode``, an invalid ``slope``, ``state`` or
        ``fps``, or a ``state`` from which the walker falls before completing its first step.
    """
    if int(steps) != steps or steps < 1:
        raise ParameterError("steps", steps, "an integer >= 1")
    if mode not in ("periodic", "simulate"):
        raise ParameterError("mode", mode, "'periodic' or 'simulate'")
    steps = int(steps)
    slope = model.check_slope(slope)
    x0 = model.check_state(state)
    dt = frame_interval(fps)
    if mode == "periodic":
        r = step_map(model, x0, slope, dense=True)
        if r.fell:
            raise ParameterError(
                "state", list(x0), f"a state that completes a step (the walker fell: {r.reason})"
            )
        trajs = [(r.trajectory.t, r.trajectory.x)] * steps
        offsets = [model.swing_foot(r.x_minus)] * steps
        fell = False
    else:
        walk = simulate(model, x0, slope, steps, dense=True)
        trajs = [(s.trajectory.t, s.trajectory.x) for s in walk.steps]
        offsets = [model.swing_foot(s.x_minus) for s in walk.steps]
        fell = walk.fell
        if walk.fell and walk.fall.trajectory is not None and len(walk.fall.trajectory.t) > 1:
            trajs.append((walk.fall.trajectory.t, walk.fall.trajectory.x))
            offsets.append(np.zeros(2))
        if not trajs:
            raise ParameterError("state", list(x0), "a state that completes a step")
    starts = np.concatenate([[0.0], np.cumsum([t[-1] for t, _ in trajs])])
    total = float(starts[-1])
    feet_at_step = np.vstack([np.zeros(2), np.cumsum(np.array(offsets), axis=0)])
    n = expected_frames(total, dt)
    times = np.arange(n) * dt
    states = np.empty((n, model.n_x))
    feet = np.empty((n, 2))
    idx = np.minimum(np.searchsorted(starts, times, side="right") - 1, len(trajs) - 1)
    for i, (tg, k) in enumerate(zip(times, idx)):
        t, X = trajs[k]
        local = min(tg - starts[k], t[-1])
        states[i] = [np.interp(local, t, X[:, j]) for j in range(model.n_x)]
        feet[i] = feet_at_step[k]
    return WalkFrames(
        times=times, states=states, feet=feet, step_index=idx, dt=dt, slope=slope, fell=fell
    )


def mass_values(model: WalkerModel) -> dict[str, float]:
    """Point-mass and rigid-link mass values by name, from the model's definition and parameters.

    A mass that is a limit symbol (like the simplest walker's feet, ``m/M -> 0``) counts as 0. A
    link's disc is drawn where the model has a drawing point of its name (its centre of mass).

    Parameters
    ----------
    model : WalkerModel
        The walker; its parameter values ``model.p`` are substituted into the mass expressions.

    Returns
    -------
    dict of str to float
        Mass of each point mass and rigid body, in the model's mass unit (kg for the dimensional
        models; the simplest walker's unit hip mass for its scaled equations).
    """
    import sympy as sp

    defn = model.definition()
    subs = dict(zip(defn.params, model.p))
    out = {}
    for pm in list(defn.masses) + list(defn.bodies):
        expr = sp.sympify(pm.mass).subs(subs)
        expr = expr.subs({s: 0 for s in expr.free_symbols})  # singular-limit masses (m/M -> 0)
        out[pm.name] = float(expr)
    return out


def world_points(model: WalkerModel, x: np.ndarray, foot: np.ndarray) -> dict[str, np.ndarray]:
    """Drawing points of state ``x`` with the stance foot at world position ``foot``.

    Parameters
    ----------
    model : WalkerModel
        The walker.
    x : numpy.ndarray
        State, shape ``(model.n_x,)``, rad and rad/s.
    foot : numpy.ndarray
        World position of the stance foot ``(x, y)``, m (x forward along the horizontal, y up).

    Returns
    -------
    dict of str to numpy.ndarray
        Each of the model's drawing points (``hip``, ``torso``, ``knee``, ...) as a world position
        ``(x, y)``, m, plus ``stance_foot`` and ``swing_foot``.
    """
    pts = {k: np.asarray(v) + foot for k, v in model.points(x).items()}
    pts.setdefault("stance_foot", np.asarray(foot, dtype=float))
    pts["swing_foot"] = model.swing_foot(x) + foot
    return pts


class WalkerArtist:
    """Matplotlib artists of one walker pose (legs, torso, masses); :meth:`update` moves them.

    The stance leg is drawn solid, the swing leg lighter, the torso from the hip to its mass, and each
    positive mass as a disc whose area is proportional to its mass (the largest is ``mass_scale``
    points across); the feet are triangles.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The axes to draw in (equal aspect, metres, for a figure to scale).
    model : WalkerModel
        The walker.
    color : str
        Matplotlib colour of every artist.
    alpha : float
        Opacity, 0 to 1 (the swing leg is drawn at 0.55 of it).
    mass_scale : float
        Marker size of the largest mass's disc, points.
    """

    def __init__(
        self, ax, model: WalkerModel, color: str = "k", alpha: float = 1.0, mass_scale: float = 12.0
    ):
        self.model = model
        self.masses = mass_values(model)
        names = model.compiled.POINT_NAMES
        self.hip = "hip" if "hip" in names else None
        self.torso = "torso" if "torso" in names else None
        # knees: the legs are drawn as thigh and shank
        self.knee = "knee" if "knee" in names else None
        self.stance_knee = "stance_knee" if "stance_knee" in names else None
        kw = dict(color=color, alpha=alpha, solid_capstyle="round")
        (self.stance,) = ax.plot([], [], lw=2.5, **kw)
        (self.swing,) = ax.plot([], [], lw=2.5, ls="-", **{**kw, "alpha": 0.55 * alpha})
        (self.body,) = ax.plot([], [], lw=3.0, **kw)
        big = max(self.masses.values()) if self.masses else 1.0
        self.discs = {
            name: ax.plot(
                [], [], "o", color=color, alpha=alpha, ms=mass_scale * math.sqrt(max(m, 1e-9) / big)
            )[0]
            for name, m in self.masses.items()
            if m > 0
        }
        (self.feet,) = ax.plot([], [], "^", color=color, alpha=alpha, ms=5)

    def update(self, x: np.ndarray, foot: np.ndarray) -> list:
        """Move the artists to the pose of state ``x`` with the stance foot at ``foot``.

        Parameters
        ----------
        x : numpy.ndarray
            State, shape ``(model.n_x,)``, rad and rad/s.
        foot : numpy.ndarray
            World position of the stance foot ``(x, y)``, m.

        Returns
        -------
        list of matplotlib.artist.Artist
            Every artist that moved, for blitting.
        """
        p = world_points(self.model, x, foot)
        hip = p[self.hip] if self.hip else p["stance_foot"]
        stance = [p["stance_foot"]] + ([p[self.stance_knee]] if self.stance_knee else []) + [hip]
        swing = [hip] + ([p[self.knee]] if self.knee else []) + [p["swing_foot"]]
        self.stance.set_data([v[0] for v in stance], [v[1] for v in stance])
        self.swing.set_data([v[0] for v in swing], [v[1] for v in swing])
        if self.torso:
            self.body.set_data([hip[0], p[self.torso][0]], [hip[1], p[self.torso][1]])
        for name, art in self.discs.items():
            if name in p:
                art.set_data([p[name][0]], [p[name][1]])
        self.feet.set_data(
            [p["stance_foot"][0], p["swing_foot"][0]], [p["stance_foot"][1], p["swing_foot"][1]]
        )
        return [self.stance, self.swing, self.body, self.feet, *self.discs.values()]


def draw_slope(ax, slope: float, x0: float, x1: float, color: str = "0.3") -> None:
    """The ground line ``y = -tan(slope) x`` from ``x0`` to ``x1``, shaded 0.08 m below.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The axes to draw in.
    slope : float
        Ground slope, rad (positive: downhill in +x).
    x0, x1 : float
        Horizontal extent of the line, m.
    color : str
        Matplotlib colour of the line and its shading.
    """
    xs = np.array([x0, x1])
    ys = -math.tan(slope) * xs
    ax.plot(xs, ys, color=color, lw=1.5)
    ax.fill_between(xs, ys, ys - 0.08, color=color, alpha=0.15, lw=0)


def _ffmpeg(path: Path, fig, fps: float):
    """An ffmpeg process reading raw RGBA frames of ``fig`` on stdin and writing an H.264 mp4."""
    import subprocess

    w, h = (int(round(v)) for v in fig.canvas.get_width_height())
    cmd = [
        shutil.which("ffmpeg") or "ffmpeg",
        "-y",
        "-loglevel",
        "error",
        "-f",
        "rawvideo",
        "-pix_fmt",
        "rgba",
        "-s",
        f"{w}x{h}",
        "-r",
        f"{fps:g}",
        "-i",
        "-",
        "-vf",
        "pad=ceil(iw/2)*2:ceil(ih/2)*2",
        "-pix_fmt",
        "yuv420p",
        "-vcodec",
        "libx264",
        str(path),
    ]
    return subprocess.Popen(cmd, stdin=subprocess.PIPE, stderr=subprocess.PIPE)


@dataclass(frozen=True)
class AnimationInfo:
    """What :func:`animate_walk` wrote.

    Attributes
    ----------
    path : Path
        The animation file.
    frames : int
        Number of frames.
    dt : float
        Time per frame, s (simulated time and display time alike: real-time pacing).
    duration : float
        Simulated time of the last frame, s.
    fell : bool
        Whether the walk ended in a fall (only in ``mode="simulate"``).
    """

    path: Path
    frames: int
    dt: float
    duration: float
    fell: bool

    def to_dict(self) -> dict:
        """The fields as plain JSON types.

        Returns
        -------
        dict
            ``path`` (str), ``frames``, ``dt`` (s), ``duration`` (s) and ``fell``.
        """
        return {
            "path": str(self.path),
            "frames": self.frames,
            "dt": self.dt,
            "duration": self.duration,
            "fell": self.fell,
        }


def check_output(out: str | Path) -> tuple[Path, str]:
    """Check an animation file name before any drawing, creating its folder.

    Parameters
    ----------
    out : str or Path
        The file to write; ``.gif`` or ``.mp4`` (the latter needs ``ffmpeg`` on ``PATH``).

    Returns
    -------
    path, format : Path, str
        The path and ``"gif"`` or ``"mp4"``.

    Raises
    ------
    ParameterError
        Naming ``out``: a suffix other than .gif/.mp4, .mp4 without ffmpeg, a folder of that name, or
        a folder that cannot be created or written in.
    """
    path = Path(out)
    fmt = path.suffix.lower().lstrip(".")
    if fmt not in ("gif", "mp4"):
        raise ParameterError("out", str(out), "a file name ending in .gif or .mp4")
    if fmt == "mp4" and shutil.which("ffmpeg") is None:
        raise ParameterError(
            "out",
            str(out),
            "a .gif file name",
            "writing .mp4 needs the ffmpeg program on PATH, which was not found; "
            "install ffmpeg or use --out walk.gif",
        )
    parent = path.parent if str(path.parent) else Path(".")
    if path.is_dir():
        raise ParameterError("out", str(out), "a file path (it is a directory)")
    try:
        parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ParameterError("out", str(out), "a writable path", exc.strerror or str(exc)) from None
    import os

    if not os.access(parent, os.W_OK):
        raise ParameterError("out", str(out), "a writable path", f"cannot write in {parent}")
    return path, fmt


def animate_walk(
    model: WalkerModel,
    state: np.ndarray,
    slope: float,
    steps: int,
    out: str | Path,
    *,
    fps: float = 25,
    mode: str = "periodic",
    dpi: int = 80,
    title: str | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> AnimationInfo:
    """Write an animation of ``steps`` steps from ``state`` on ``slope`` to ``out`` (.gif or .mp4).

    The walker is drawn to scale in the world frame (see the module docstring) at real-time pacing:
    one frame every ``dt = 1/fps`` s of simulated time (rounded to 10 ms), each shown for ``dt``.

    Parameters
    ----------
    model : WalkerModel
        The walker.
    state : numpy.ndarray
        Post-impact state at the start of the first step, shape ``(model.n_x,)``, rad and rad/s.
    slope : float
        Ground slope, rad.
    steps : int
        Number of steps, >= 1.
    out : str or Path
        The file: ``.gif`` (pillow, 64-colour palette) or ``.mp4`` (H.264 through ``ffmpeg``),
        written atomically (through a temporary file beside it; an error leaves no partial file
        and any existing one as it was).
    fps : float
        Frames per second, 1 to 100.
    mode : {"periodic", "simulate"}
        The repeated exact step, or the integrated walk (see :func:`walk_frames`).
    dpi : int
        Resolution, dots per inch (the figure is 10 inches wide).
    title : str, optional
        Figure title (default: the model, slope and mode).
    progress : callable, optional
        Called as ``progress(done, total)`` after each frame.

    Returns
    -------
    AnimationInfo
        The file, frame count, frame interval (s), duration (s) and whether the walker fell.

    Raises
    ------
    ParameterError
        For invalid arguments (see :func:`check_output` and :func:`walk_frames`), or when the file
        cannot be written (``ffmpeg`` failing included).
    """
    path, fmt = check_output(out)
    frames = walk_frames(model, state, slope, steps, fps=fps, mode=mode)
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    # extent of the whole walk (to scale: equal aspect)
    allpts = np.vstack(
        [
            np.vstack(list(world_points(model, x, f).values()))
            for x, f in zip(
                frames.states[:: max(1, len(frames) // 40)],
                frames.feet[:: max(1, len(frames) // 40)],
            )
        ]
    )
    xmin, ymin = allpts.min(axis=0) - 0.15
    xmax, ymax = allpts.max(axis=0) + 0.15
    width = 10.0
    height = max(2.5, min(8.0, width * (ymax - ymin + 0.1) / (xmax - xmin)))
    fig = plt.figure(figsize=(width, height), dpi=dpi)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(111)
    ax.set_aspect("equal")
    ax.set_xlim(xmin, xmax)
    ax.set_ylim(ymin - 0.1, ymax)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    draw_slope(ax, frames.slope, xmin - 1.0, xmax + 1.0)
    walker = WalkerArtist(ax, model)
    label = ax.text(0.01, 0.97, "", transform=ax.transAxes, va="top", family="monospace")
    ax.set_title(
        title or f"{model.name} walker on a {frames.slope:g} rad slope ({mode}, real time)"
    )
    fig.tight_layout()
    # Written through a temporary beside the target, moved into place when complete: an
    # interrupted or failed render leaves no half file (and any earlier file as it was).
    with atomic_path(path) as tmp:
        images = []
        writer = None
        if fmt == "mp4":
            writer = _ffmpeg(tmp, fig, 1.0 / frames.dt)
        moving = walker.update(frames.states[0], frames.feet[0]) + [label]
        for a in moving:
            a.set_animated(True)
        canvas = fig.canvas
        canvas.draw()  # the static background once; the walker is blitted over it per frame
        background = canvas.copy_from_bbox(fig.bbox)
        try:
            for i in range(len(frames)):
                walker.update(frames.states[i], frames.feet[i])
                label.set_text(f"t = {frames.times[i]:5.2f} s  step {frames.step_index[i] + 1}")
                canvas.restore_region(background)
                for a in moving:
                    ax.draw_artist(a)
                buf = np.asarray(canvas.buffer_rgba())[:, :, :3].copy()
                if writer is not None:
                    writer.stdin.write(
                        np.ascontiguousarray(np.asarray(canvas.buffer_rgba())).tobytes()
                    )
                else:
                    images.append(buf)
                if progress is not None:
                    progress(i + 1, len(frames))
        finally:
            if writer is not None:
                writer.stdin.close()
                err = writer.stderr.read().decode(errors="replace")
                if writer.wait() != 0:
                    raise ParameterError(
                        "out",
                        str(path),
                        "an mp4 that ffmpeg can write",
                        "ffmpeg failed: " + " ".join(err.strip().splitlines()[-1:]),
                    )
            plt.close(fig)
        if fmt == "gif":
            from PIL import Image

            first = Image.fromarray(images[0]).quantize(colors=64, method=Image.Quantize.FASTOCTREE)
            pil = [first] + [
                Image.fromarray(a).quantize(palette=first, dither=Image.Dither.NONE)
                for a in images[1:]
            ]
            try:
                pil[0].save(
                    tmp,
                    save_all=True,
                    append_images=pil[1:],
                    duration=int(round(frames.dt * 1000)),
                    loop=0,
                    optimize=False,
                    disposal=1,
                )
            except OSError as exc:
                raise ParameterError(
                    "out", str(path), "a writable path", exc.strerror or str(exc)
                ) from None
    return AnimationInfo(
        path=path,
        frames=len(frames),
        dt=frames.dt,
        duration=float(frames.times[-1]) if len(frames) else 0.0,
        fell=frames.fell,
    )


__all__ = [
    "AnimationInfo",
    "WalkFrames",
    "WalkerArtist",
    "animate_walk",
    "walk_frames",
    "world_points",
    "draw_slope",
    "frame_interval",
    "expected_frames",
    "mass_values",
    "check_output",
]
