"""Offscreen video of a simulated walk: GIF (Pillow) or MP4 (``ffmpeg`` on the PATH).

Rendering needs an OpenGL context without a display:
:func:`bipedlab.lipm.robot_model.require_mujoco` selects MuJoCo's EGL
backend (``MUJOCO_GL=egl``) before MuJoCo is first imported. Where no GL context can be made (no EGL
library, no GPU driver) the recorder says why in :attr:`VideoRecorder.skipped` and records nothing:
the walk itself is unaffected.
"""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import numpy as np

from bipedlab.errors import ParameterError
from bipedlab.lipm.robot_model import require_mujoco

FPS = 20
"""Frames per second of the video (and of simulated time: real-time playback)."""

SIZE = (480, 360)
"""Width and height of the frames, pixels."""

CAMERA_DISTANCE = 1.1
"""Distance of the tracking camera from the torso, m."""

VIDEO_MARK = b"written by bipedlab"
"""The comment every video bipedlab writes carries: an existing file without it is not replaced."""


def check_video_path(path: str | os.PathLike) -> Path:
    """Check that bipedlab can write a video at ``path``.

    Parameters
    ----------
    path : path-like
        A ``.gif`` or ``.mp4`` file (an MP4 needs ``ffmpeg`` on the PATH) in an existing folder.

    Returns
    -------
    Path
        ``path`` as a :class:`~pathlib.Path`.

    Raises
    ------
    ParameterError
        Naming ``video``, for another suffix, a missing ``ffmpeg``, a missing or unwritable folder,
        or an existing file that bipedlab did not write (:data:`VIDEO_MARK`).
    """
    p = Path(path)
    suffix = p.suffix.lower()
    if suffix not in (".gif", ".mp4"):
        raise ParameterError("video", str(path), "a .gif or .mp4 file name")
    if suffix == ".mp4" and shutil.which("ffmpeg") is None:
        raise ParameterError("video", str(path), "a .gif (an .mp4 needs ffmpeg on the PATH)")
    if not p.parent.exists():
        raise ParameterError("video", str(path), "a file in an existing folder")
    if p.is_dir():
        raise ParameterError("video", str(path), "a file path (it is a folder)")
    if not os.access(p.parent, os.W_OK) or (p.exists() and not os.access(p, os.W_OK)):
        raise ParameterError("video", str(path), "a writable file path", "permission denied")
    if p.exists() and not _written_by_bipedlab(p):
        raise ParameterError(
            "video",
            str(path),
            "a new file or a video bipedlab wrote",
            "it exists and bipedlab did not write it: not overwritten",
        )
    return p


def _written_by_bipedlab(path: Path) -> bool:
    # the GIF comment follows the header; ffmpeg writes an MP4's metadata in its trailing moov box
    try:
        with path.open("rb") as fh:
            text = fh.read(65536)
            fh.seek(max(0, path.stat().st_size - 65536))
            text += fh.read()
    except OSError:
        return False
    return VIDEO_MARK in text


class VideoRecorder:
    """Captures frames at :data:`FPS` of simulated time from a camera that follows the torso.

    Frames go straight to their file's encoder (palette images for a GIF, an ``ffmpeg`` pipe for an
    MP4), so a long walk does not hold raw frames in memory.

    Parameters
    ----------
    model : mujoco.MjModel
    path : path-like
        ``.gif`` or ``.mp4``.
    track_body : int
        Body the camera follows.
    distance, azimuth, elevation : float
        The camera's distance from the body (m) and its direction (deg, MuJoCo's convention:
        azimuth 90 looks along +y, a side view of a walk along +x).
    """

    def __init__(
        self,
        model,
        path: str | os.PathLike,
        track_body: int = 1,
        *,
        distance: float = CAMERA_DISTANCE,
        azimuth: float = 150.0,
        elevation: float = -15.0,
    ):
        self.path = check_video_path(path)
        self.skipped = ""
        self._next_time = 0.0
        self._renderer = None
        self._sink = None
        mujoco = require_mujoco("video rendering")
        try:
            self._renderer = mujoco.Renderer(model, SIZE[1], SIZE[0])
        except Exception as exc:  # noqa: BLE001 - no EGL / GL driver: MuJoCo raises several types
            first = str(exc).splitlines()[0] if str(exc) else "unavailable"
            self.skipped = (
                f"no OpenGL context for offscreen rendering ({type(exc).__name__}: {first})"
            )
            return
        # Shadows and reflections cost ~5x the frame time in a software (llvmpipe) GL context.
        for flag in (mujoco.mjtRndFlag.mjRND_SHADOW, mujoco.mjtRndFlag.mjRND_REFLECTION):
            self._renderer.scene.flags[flag] = 0
        self._camera = mujoco.MjvCamera()
        self._camera.type = mujoco.mjtCamera.mjCAMERA_TRACKING
        self._camera.trackbodyid = track_body
        self._camera.distance = distance
        self._camera.azimuth = azimuth
        self._camera.elevation = elevation
        self._sink = (
            _GifSink(self.path) if self.path.suffix.lower() == ".gif" else _Mp4Sink(self.path)
        )

    @property
    def active(self) -> bool:
        """Whether frames are being recorded (False when no OpenGL context could be made)."""
        return self._renderer is not None

    def maybe_capture(self, data) -> None:
        """Render a frame if the simulated time has reached the next frame time (every 1 / :data:`FPS` s).

        Parameters
        ----------
        data : mujoco.MjData
            The current simulation state.
        """
        if self._renderer is None or data.time + 1e-9 < self._next_time:
            return
        self._next_time = data.time + 1.0 / FPS
        self._renderer.update_scene(data, camera=self._camera)
        self._sink.add(self._renderer.render())

    def close(self) -> Path | None:
        """Finish the file.

        Returns
        -------
        Path or None
            The video written, or ``None`` when rendering was skipped (see ``skipped`` for why).
        """
        if self._renderer is None:
            return None
        self._renderer.close()
        self._renderer = None
        return self._sink.finish()


class _GifSink:
    def __init__(self, path: Path):
        self.path, self.images = path, []

    def add(self, frame: np.ndarray) -> None:
        from PIL import Image

        self.images.append(
            Image.fromarray(frame).convert("P", palette=Image.Palette.ADAPTIVE, colors=128)
        )

    def finish(self) -> Path | None:
        if not self.images:
            return None
        tmp = self.path.with_name(self.path.name + ".tmp.gif")
        self.images[0].save(
            tmp,
            save_all=True,
            append_images=self.images[1:],
            duration=int(1000 / FPS),
            loop=0,
            comment=VIDEO_MARK,
        )
        os.replace(tmp, self.path)
        return self.path


class _Mp4Sink:
    def __init__(self, path: Path):
        self.path = path
        self.tmp = path.with_name(path.name + ".tmp.mp4")
        self.proc = None

    def add(self, frame: np.ndarray) -> None:
        if self.proc is None:
            height, width = frame.shape[:2]
            cmd = [
                "ffmpeg",
                "-loglevel",
                "error",
                "-y",
                "-f",
                "rawvideo",
                "-pix_fmt",
                "rgb24",
                "-s",
                f"{width}x{height}",
                "-r",
                str(FPS),
                "-i",
                "-",
                "-pix_fmt",
                "yuv420p",
                "-metadata",
                f"comment={VIDEO_MARK.decode()}",
                "-vcodec",
                "libx264",
                str(self.tmp),
            ]
            self.proc = subprocess.Popen(cmd, stdin=subprocess.PIPE, stderr=subprocess.PIPE)
        self.proc.stdin.write(np.ascontiguousarray(frame).tobytes())

    def finish(self) -> Path | None:
        if self.proc is None:
            return None
        self.proc.stdin.close()
        err = self.proc.stderr.read().decode(errors="replace")
        if self.proc.wait() != 0:
            raise ParameterError("video", str(self.path), f"a file ffmpeg can write ({err[:200]})")
        os.replace(self.tmp, self.path)
        return self.path
