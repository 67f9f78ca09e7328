"""Writing export files safely: atomically, and never over a file bipedlab did not write.

A file (the joint table) is written to a temporary file beside it and moved into place with
``os.replace``: a reader sees the old file or the new one, never half of one. A ROS 2 bag is a
folder: it is written into a temporary folder beside the target and renamed into place; an older bag
of ours there is first renamed aside and deleted only after the new one is in place.

An existing target is replaced only when bipedlab wrote it, as its ``owned`` test says (a marker in
the file: the joint table's first line, the bag's ``custom_data``); anything else is refused with a
:class:`~bipedlab.errors.ParameterError` naming the option.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from collections.abc import Callable
from pathlib import Path

from bipedlab.errors import ParameterError


def check_target(
    path: str | os.PathLike, owned: Callable[[Path], bool], option: str = "out"
) -> Path:
    """Check that ``path`` may be written: it does not exist or bipedlab wrote it; its folder exists.

    Parameters
    ----------
    path : path-like
        The file or bag folder to write.
    owned : callable
        ``owned(path) -> bool``: whether an existing ``path`` is an export bipedlab wrote (e.g.
        :func:`~bipedlab.export.joint_table.is_joint_table`).
    option : str
        The keyword (or option) named in the error.

    Returns
    -------
    Path
        ``path`` as a :class:`~pathlib.Path`.

    Raises
    ------
    ParameterError
        If ``path`` exists and is not ours, or its folder does not exist.
    """
    p = Path(path)
    if p.exists() and not owned(p):
        raise ParameterError(
            option,
            str(path),
            "a new path or an export bipedlab wrote",
            "it exists and bipedlab did not write it: remove it or choose another path",
        )
    if not p.parent.is_dir():
        raise ParameterError(option, str(path), "a path in an existing folder")
    return p


def write_file_atomically(path: Path, write: Callable[[Path], None]) -> Path:
    """Call ``write(tmp)`` on a temporary file beside ``path``, then move it onto ``path``.

    Parameters
    ----------
    path : Path
        The target file (checked beforehand with :func:`check_target`).
    write : callable
        ``write(tmp)`` writes the whole content to the file ``tmp``. On an exception the temporary
        file is removed and ``path`` is left as it was.

    Returns
    -------
    Path
        ``path``.
    """
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".partial", dir=path.parent)
    os.close(fd)
    try:
        write(Path(tmp))
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def write_folder_atomically(path: Path, write: Callable[[Path], None]) -> Path:
    """Call ``write(tmp)`` with a new folder path beside ``path``, then rename it onto ``path``.

    An existing folder at ``path`` is renamed aside first, put back if the rename fails, and deleted
    only once the new folder is in place.

    Parameters
    ----------
    path : Path
        The target folder (checked beforehand with :func:`check_target`).
    write : callable
        ``write(tmp)`` creates the folder ``tmp`` (not yet existing) and writes into it.

    Returns
    -------
    Path
        ``path``.
    """
    work = Path(tempfile.mkdtemp(prefix=f".{path.name}.", suffix=".partial", dir=path.parent))
    tmp = work / path.name  # writers such as rosbags' create the folder themselves
    try:
        write(tmp)
    except BaseException:
        shutil.rmtree(work, ignore_errors=True)
        raise
    aside = work / (path.name + ".old") if path.exists() else None
    if aside is not None:
        os.replace(path, aside)
    try:
        os.replace(tmp, path)
    except BaseException:
        if aside is not None:  # put the old export back
            os.replace(aside, path)
        shutil.rmtree(work, ignore_errors=True)
        raise
    shutil.rmtree(work, ignore_errors=True)  # the old export, if any
    return path
