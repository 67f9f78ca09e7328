"""The LIPM pattern animation: a whole GIF at real-time pacing, or none at all."""

import math

import pytest
from matplotlib.animation import PillowWriter
from PIL import Image

from bipedlab.lipm.pattern import plan_walk
from bipedlab.viz import lipm_plots
from bipedlab.viz.lipm_plots import animate_pattern


@pytest.fixture(scope="module")
def pattern():
    return plan_walk("af10", distance=0.3, rate=50)


def test_the_gif_is_written_whole_with_one_frame_per_1_over_fps(pattern, tmp_path):
    gif = tmp_path / "walk.gif"
    path, n = animate_pattern(pattern, gif, fps=2)
    assert path == gif and n == int(math.floor(pattern.duration * 2 + 1e-9)) + 1
    with Image.open(gif) as im:
        assert im.n_frames == n and im.info["duration"] == 500  # ms: real time at 2 frames/s
    assert [p.name for p in tmp_path.iterdir()] == ["walk.gif"]  # no temporary left behind


class _FailingWriter(PillowWriter):
    """Writes the first bytes of a GIF to the file it is given, then fails (a full disk, a kill)."""

    seen: list[str] = []

    def finish(self):
        _FailingWriter.seen.append(str(self.outfile))
        with open(self.outfile, "wb") as f:
            f.write(b"GIF89a")  # a header and nothing else: what a non-atomic writer would leave
        raise OSError(28, "No space left on device")


def test_a_failure_mid_write_leaves_the_old_file_and_no_partial_one(pattern, tmp_path, monkeypatch):
    gif = tmp_path / "walk.gif"
    gif.write_bytes(b"the previous animation")
    monkeypatch.setattr(lipm_plots, "PillowWriter", _FailingWriter)
    with pytest.raises(OSError, match="No space"):
        animate_pattern(pattern, gif, fps=2)
    # the writer was handed a temporary name beside the target, not the target itself
    assert _FailingWriter.seen and all(s != str(gif) for s in _FailingWriter.seen)
    assert gif.read_bytes() == b"the previous animation"
    assert [p.name for p in tmp_path.iterdir()] == ["walk.gif"]
