"""Offscreen video: written where a GL context exists, skipped with a reason where not."""

import shutil

import mujoco
import pytest
from PIL import Image

from bipedlab.errors import ParameterError
from bipedlab.sim.render import FPS, VideoRecorder, check_video_path


def test_gif_of_a_few_frames_or_a_clear_skip(af10_sim, tmp_path):
    path = tmp_path / "walk.gif"
    recorder = VideoRecorder(af10_sim.model, path, track_body=af10_sim.torso_body)
    data = mujoco.MjData(af10_sim.model)
    for i in range(3):
        data.qpos[2] = 0.3 + 0.05 * i  # move the robot: a GIF merges identical frames
        mujoco.mj_forward(af10_sim.model, data)
        recorder.maybe_capture(data)
        recorder.maybe_capture(data)  # same time: no second frame
        data.time += 1.0 / FPS
    written = recorder.close()
    if not recorder.active and recorder.skipped:
        assert written is None and "OpenGL" in recorder.skipped
        pytest.skip(f"no GL here: {recorder.skipped}")
    assert written == path
    with Image.open(path) as im:
        assert im.n_frames == 3 and im.size == (480, 360)


def test_video_names_are_checked_before_simulating(tmp_path):
    with pytest.raises(ParameterError, match="video"):
        check_video_path(tmp_path / "walk.avi")
    with pytest.raises(ParameterError, match="existing folder"):
        check_video_path(tmp_path / "missing" / "walk.gif")
    if shutil.which("ffmpeg") is None:
        with pytest.raises(ParameterError, match="ffmpeg"):
            check_video_path(tmp_path / "walk.mp4")
