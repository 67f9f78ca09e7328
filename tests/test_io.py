"""bipedlab._io: atomic writes leave the old file whole on failure; JSON conversion of numpy types."""

import json

import numpy as np
import pytest

from bipedlab._io import atomic_path, atomic_write, save_figure, to_jsonable, write_json


def test_atomic_write_replaces_and_leaves_no_temporaries(tmp_path):
    p = tmp_path / "a.txt"
    atomic_write(p, "one")
    atomic_write(p, b"two")
    assert p.read_text() == "two"
    assert [q.name for q in tmp_path.iterdir()] == ["a.txt"]


def test_failed_write_keeps_the_old_file(tmp_path):
    p = tmp_path / "a.txt"
    p.write_text("old")
    with pytest.raises(RuntimeError):
        with atomic_path(p) as tmp:
            tmp.write_text("half")
            raise RuntimeError("interrupted")
    assert p.read_text() == "old"
    assert [q.name for q in tmp_path.iterdir()] == ["a.txt"]


def test_save_figure_writes_a_png(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots()
    ax.plot([0, 1], [1, 0])
    p = save_figure(fig, tmp_path / "f.png")
    assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("fmt", ["png", "svg", "pdf"])
def test_save_figure_gives_the_same_bytes_for_the_same_figure(tmp_path, fmt):
    """No date, no random ids: a report rerun (or run on parallel processes) writes the same files."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    files = []
    for k in range(2):
        fig, ax = plt.subplots()
        ax.plot([0, 1], [1, 0])
        ax.grid(True)  # clipped lines: the SVG names their clip paths by hashed ids
        files.append(save_figure(fig, tmp_path / f"f{k}.{fmt}").read_bytes())
    assert files[0] == files[1] and len(files[0]) > 1000


def test_to_jsonable_and_write_json(tmp_path):
    obj = {
        "a": np.arange(3),
        "c": 1 + 2j,
        "n": np.float64("nan"),
        "i": np.int32(4),
        "b": np.bool_(True),
    }
    assert to_jsonable(obj) == {"a": [0, 1, 2], "c": [1.0, 2.0], "n": None, "i": 4, "b": True}
    write_json(tmp_path / "x.json", obj)
    assert json.loads((tmp_path / "x.json").read_text())["c"] == [1.0, 2.0]


def test_a_new_file_gets_the_usual_permissions_and_an_old_one_keeps_its_own(tmp_path):
    import os

    umask = os.umask(0o022)
    try:
        p = atomic_write(tmp_path / "new.txt", "x")
        assert p.stat().st_mode & 0o777 == 0o644
        q = tmp_path / "old.txt"
        q.write_text("y")
        q.chmod(0o600)
        atomic_write(q, "z")
        assert q.stat().st_mode & 0o777 == 0o600
    finally:
        os.umask(umask)
