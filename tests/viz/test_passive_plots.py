"""The paper's figures and the walking animation are produced with sensible content."""

import math
import os
import shutil

import numpy as np
import pytest
from PIL import Image

from bipedlab.errors import ParameterError
from bipedlab.passive.analysis import continue_family
from bipedlab.passive.dynamics import step_map
from bipedlab.passive.models import TorsoWalker
from bipedlab.viz.passive_animation import animate_walk, expected_frames, walk_frames
from bipedlab.viz.passive_plots import FIGURES, make_figures

LONG = np.array(
    [
        -0.19696976467079452,
        0.29696976467079456,
        -0.037919878171581024,
        1.0619490384040735,
        0.35413485318004817,
        -0.6045017488998072,
    ]
)
SHORT = np.array(
    [
        -0.1917635360331305,
        0.29176353603313054,
        -0.018297120491577716,
        1.182005965673976,
        0.614762668847947,
        -0.5947726235381827,
    ]
)


@pytest.fixture(scope="module")
def model():
    return TorsoWalker()


@pytest.fixture(scope="module")
def families(model):
    kw = dict(slope=0.05, doubling=False, max_slope_step=0.004)
    return {
        "long": continue_family(model, LONG, (0.046, 0.054), name="long", **kw),
        "short": continue_family(model, SHORT, (0.046, 0.054), name="short", **kw),
    }


def test_every_figure_as_png_and_svg_with_content(model, families, tmp_path):
    paths = make_figures(model, tmp_path / "figs", families)
    assert len(paths) == 2 * len(FIGURES)
    for stem in FIGURES:
        png, svg = tmp_path / "figs" / f"{stem}.png", tmp_path / "figs" / f"{stem}.svg"
        assert png in paths and svg in paths
        im = np.asarray(Image.open(png).convert("RGB"), dtype=float)
        assert im.shape[0] > 300 and im.shape[1] > 400
        assert im.std() > 10  # not blank
        # both gait families are drawn: their colours (tab:blue, tab:orange) are present
        blue = np.all(np.abs(im - [31, 119, 180]) < 40, axis=-1).sum()
        orange = np.all(np.abs(im - [255, 127, 14]) < 40, axis=-1).sum()
        assert blue > 50 and orange > 50, stem
        text = svg.read_text()
        assert text.lstrip().startswith("<?xml") and "<svg" in text
    assert "slope (rad)" in (tmp_path / "figs" / "fig5_step_length.svg").read_text()
    assert "(s)" in (tmp_path / "figs" / "fig6_period.svg").read_text()


def test_figures_refuse_an_unwritable_folder(model, families, tmp_path):
    (tmp_path / "file").write_text("x")
    with pytest.raises(ParameterError, match="out_dir"):
        make_figures(model, tmp_path / "file", families)


def test_walk_frames_feet_advance_along_the_slope(model):
    r = step_map(model, LONG, 0.05)
    fr = walk_frames(model, LONG, 0.05, 3, fps=25)
    assert len(fr) == expected_frames(3 * r.time, 0.04)
    assert np.allclose(np.diff(fr.times), 0.04)
    d = model.swing_foot(r.x_minus)
    assert math.hypot(*d) == pytest.approx(r.step_length)
    for k in range(3):
        feet = fr.feet[fr.step_index == k]
        assert np.allclose(feet, k * d)
        assert np.allclose(feet[:, 1], -math.tan(0.05) * feet[:, 0])  # on the slope


def test_gif_has_the_expected_frames_at_real_time_pacing(model, tmp_path):
    info = animate_walk(model, LONG, 0.05, 1, tmp_path / "walk.gif", fps=10)
    T = step_map(model, LONG, 0.05).time
    assert info.frames == expected_frames(T, 0.1) == 8
    im = Image.open(info.path)
    assert im.n_frames == info.frames and im.info["duration"] == 100
    frames = []
    for i in range(im.n_frames):
        im.seek(i)
        frames.append(np.asarray(im.convert("L"), dtype=float))
    assert frames[0].std() > 5 and np.abs(frames[0] - frames[4]).sum() > 0  # it moves


def test_a_gif_that_fails_mid_write_leaves_the_old_file_and_no_partial_one(
    model, tmp_path, monkeypatch
):
    gif = tmp_path / "walk.gif"
    gif.write_bytes(b"the previous animation")
    seen = []

    def failing_save(self, fp, *args, **kwargs):  # a full disk after the header was written
        seen.append(str(fp))
        with open(fp, "wb") as f:
            f.write(b"GIF89a")
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(Image.Image, "save", failing_save)
    with pytest.raises(ParameterError, match="No space left"):
        animate_walk(model, LONG, 0.05, 1, gif, fps=10)
    assert seen and str(gif) not in seen  # written under a temporary name beside the target
    assert gif.read_bytes() == b"the previous animation"
    assert [p.name for p in tmp_path.iterdir()] == ["walk.gif"]


def test_animation_bad_output(model, tmp_path):
    with pytest.raises(ParameterError, match="gif or .mp4"):
        animate_walk(model, LONG, 0.05, 1, tmp_path / "walk.avi")
    if shutil.which("ffmpeg") is None:
        with pytest.raises(ParameterError, match="ffmpeg"):
            animate_walk(model, LONG, 0.05, 1, tmp_path / "walk.mp4")
    with pytest.raises(ParameterError, match="steps"):
        animate_walk(model, LONG, 0.05, 0, tmp_path / "walk.gif")


@pytest.mark.skipif(shutil.which("ffmpeg") is None, reason="ffmpeg not installed")
def test_mp4_with_ffmpeg(model, tmp_path):
    info = animate_walk(model, LONG, 0.05, 1, tmp_path / "walk.mp4", fps=10)
    assert info.path.stat().st_size > 1000


def test_mp4_frames_are_piped_to_ffmpeg(model, tmp_path, monkeypatch):
    """With a stand-in ffmpeg that stores its raw input: every frame arrives, RGBA, at figure size."""
    fake = tmp_path / "bin" / "ffmpeg"
    fake.parent.mkdir()
    fake.write_text('#!/bin/sh\nfor last; do :; done\ncat > "$last"\n')
    fake.chmod(0o755)
    monkeypatch.setenv("PATH", f"{fake.parent}{os.pathsep}{os.environ['PATH']}")
    info = animate_walk(model, LONG, 0.05, 1, tmp_path / "walk.mp4", fps=10, dpi=50)
    size = info.path.stat().st_size
    assert info.frames == 8 and size % (4 * info.frames) == 0
    pixels = size // (4 * info.frames)
    assert pixels % 500 == 0 and pixels // 500 >= 125  # 10 in x 50 dpi wide, at least 2.5 in high
