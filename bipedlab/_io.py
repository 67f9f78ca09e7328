"""Writing files safely, and plain-JSON conversion: the one place every module that writes goes through.

Atomic writes: the content goes to a temporary file beside the target (same folder, so the same file
system), is flushed to disk, and is moved over the target with :func:`os.replace`, which is atomic on
POSIX and Windows. A reader, or a run interrupted at any instant, sees the old file or the new one,
never half of one; two processes writing the same target both succeed and one of them wins whole.
Every file gets the permissions a plain ``open()`` would give it (or keeps those it had).

Owned writes (:func:`write_owned`, :func:`write_owned_folder`): an existing target is replaced only
when bipedlab wrote it, as the format's ``owned`` test says (a marker in the file:
:func:`first_line_is`); anything else is refused with a :class:`~bipedlab.errors.ParameterError`
naming the option.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import stat
import tempfile
import threading
from dataclasses import asdict, is_dataclass
from pathlib import Path
from typing import Any, Iterator

import numpy as np

from bipedlab.errors import ParameterError

__all__ = [
    "atomic_path",
    "atomic_write",
    "check_out_dir",
    "check_out_figure",
    "check_out_file",
    "check_owned",
    "first_line_is",
    "save_figure",
    "to_jsonable",
    "write_json",
    "write_owned",
    "write_owned_folder",
]


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike, *, suffix: str | None = None) -> Iterator[Path]:
    """A temporary path to write to; moved onto ``path`` when the block ends without an exception.

    Parameters
    ----------
    path : path-like
        The final file. Its folder must exist.
    suffix : str, optional
        Ending of the temporary name (default: ``path``'s own suffix), for writers that choose the
        format by extension (matplotlib, ``numpy.savez``).

    Yields
    ------
    Path
        Where to write. On an exception it is removed and ``path`` is left as it was.
    """
    final = Path(path)
    ending = final.suffix if suffix is None else suffix
    fd, name = tempfile.mkstemp(prefix=f".{final.stem}.", suffix=f".tmp{ending}", dir=final.parent)
    os.close(fd)
    tmp = Path(name)
    try:
        yield tmp
        with open(tmp, "rb+") as f:  # the data on disk before the rename makes it visible
            os.fsync(f.fileno())
        # mkstemp makes the file private (0600); give it the mode a plain open() would have
        os.chmod(tmp, _new_file_mode(final))
        os.replace(tmp, final)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def _process_umask() -> int:
    """The process's umask (read by setting it, so at most once, under a lock: threads write too)."""
    with _UMASK_LOCK:
        if not _UMASK:
            mask = os.umask(0)
            os.umask(mask)
            _UMASK.append(mask)
    return _UMASK[0]


_UMASK: list[int] = []
_UMASK_LOCK = threading.Lock()


def _new_file_mode(path: Path) -> int:
    """The permission bits of ``path`` if it exists, else those of a new file (0666 less the umask)."""
    try:
        return path.stat().st_mode & 0o777
    except FileNotFoundError:
        return 0o666 & ~_process_umask()


def atomic_write(path: str | os.PathLike, data: str | bytes) -> Path:
    """Write ``data`` to ``path`` atomically (see the module docstring).

    Parameters
    ----------
    path : path-like
        The target file. Its folder must exist; an existing file is replaced whole.
    data : str or bytes
        The content; text is encoded as UTF-8.

    Returns
    -------
    Path
        ``path`` as a :class:`~pathlib.Path`.
    """
    with atomic_path(path) as tmp:
        tmp.write_bytes(data.encode() if isinstance(data, str) else data)
    return Path(path)


def save_figure(fig: Any, path: str | os.PathLike, *, dpi: int = 110, close: bool = True) -> Path:
    """Save a matplotlib figure atomically (format from the extension: .png, .svg, .pdf).

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure to save.
    path : path-like
        The target file; no extension means PNG.
    dpi : int
        Resolution of raster formats, dots per inch.
    close : bool
        Close the figure afterwards (frees its memory in long runs).

    Returns
    -------
    Path
        ``path`` as a :class:`~pathlib.Path`.

    Notes
    -----
    The same figure gives the same bytes: no date in the SVG or PDF metadata, and the SVG's element
    ids from a fixed salt instead of a random one.
    """
    import matplotlib

    fmt = Path(path).suffix.lstrip(".") or "png"
    metadata = {"Date": None} if fmt == "svg" else {"CreationDate": None} if fmt == "pdf" else None
    with atomic_path(path) as tmp, matplotlib.rc_context({"svg.hashsalt": "bipedlab"}):
        fig.savefig(tmp, dpi=dpi, format=fmt, metadata=metadata)
    if close:
        import matplotlib.pyplot as plt

        plt.close(fig)
    return Path(path)


def to_jsonable(obj: Any) -> Any:
    """Convert ``obj`` recursively into plain JSON types.

    Dataclasses become dicts, tuples and numpy arrays lists, numpy scalars Python scalars, complex
    numbers ``[re, im]``, paths strings, and non-finite floats (NaN, infinities) ``None``. Dict keys
    become strings. Anything else is returned as it is.

    Parameters
    ----------
    obj : object
        The value to convert.

    Returns
    -------
    object
        The value made of dict, list, str, int, float, bool and None only.
    """
    if is_dataclass(obj) and not isinstance(obj, type):
        return to_jsonable(asdict(obj))
    if isinstance(obj, dict):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return to_jsonable(obj.tolist())
    if isinstance(obj, (complex, np.complexfloating)):
        return [float(obj.real), float(obj.imag)]
    if isinstance(obj, (np.bool_, bool)):
        return bool(obj)
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        f = float(obj)
        return f if math.isfinite(f) else None
    if isinstance(obj, os.PathLike):
        return os.fspath(obj)
    return obj


def write_json(path: str | os.PathLike, obj: Any, *, indent: int | None = 1) -> Path:
    """Write ``obj``, converted by :func:`to_jsonable`, as a JSON file, atomically.

    Parameters
    ----------
    path : path-like
        The target file (its folder must exist).
    obj : object
        The value to write.
    indent : int or None
        Indentation passed to :func:`json.dumps`; ``None``: one line.

    Returns
    -------
    Path
        ``path`` as a :class:`~pathlib.Path`.
    """
    return atomic_write(path, json.dumps(to_jsonable(obj), indent=indent) + "\n")


def check_out_file(name: str, path: str | os.PathLike, suffixes: tuple[str, ...] = ()) -> Path:
    """A file that will be written, checked before any work: its folder exists or is created, it is
    writable, not a folder, and (with ``suffixes``) ends in one of them.

    Parameters
    ----------
    name : str
        The keyword (or option) the path came from, named in the error.
    path : path-like
    suffixes : tuple of str
        Accepted endings, lower case with the dot (``(".npz",)``); empty: any.

    Returns
    -------
    Path

    Raises
    ------
    ParameterError
        Naming ``name``, when the path cannot be written.
    """
    p = Path(path)
    if suffixes and p.suffix.lower() not in suffixes:
        raise ParameterError(name, str(path), f"a file name ending in {', '.join(suffixes)}")
    if p.is_dir():
        raise ParameterError(name, str(path), "a file path (it is a folder)")
    _make_folder(name, str(path), p.parent, "a writable file path")
    if p.exists() and not os.access(p, os.W_OK):
        raise ParameterError(name, str(path), "a writable file path", "permission denied")
    return p


def check_in_file(
    name: str, path: str | os.PathLike, suffixes: tuple[str, ...], valid: str
) -> Path:
    """A file that will be read, checked before it is opened: it ends in one of ``suffixes``,
    and its name is one the file system takes, of a file that exists, is not a folder and can be
    read.

    Parameters
    ----------
    name : str
        The keyword (or option) the path came from, named in the error.
    path : path-like
        ``~`` is expanded.
    suffixes : tuple of str
        Accepted endings, lower case with the dot (``(".toml",)``).
    valid : str
        What is valid, for the error (``"a walker spec file (.toml)"``).

    Returns
    -------
    Path

    Raises
    ------
    ParameterError
        Naming ``name`` (and, in the error, what is wrong: too long a name, no such file, a
        folder, not readable), the path shortened to 80 characters.
    """
    typed = str(path)
    shown = typed if len(typed) <= 80 else f"{typed[:60]}...{typed[-17:]}"
    p = Path(typed).expanduser()
    try:
        info = p.stat()  # raises for a name too long, a missing file or an unreachable folder
    except OSError as exc:
        if p.suffix.lower() not in suffixes:
            raise ParameterError(name, shown, valid) from None
        raise ParameterError(name, shown, valid, exc.strerror or type(exc).__name__) from None
    if stat.S_ISDIR(info.st_mode):
        raise ParameterError(name, shown, valid, "it is a folder")
    if p.suffix.lower() not in suffixes:
        raise ParameterError(name, shown, valid)
    if not (stat.S_ISREG(info.st_mode) and os.access(p, os.R_OK)):
        raise ParameterError(name, shown, valid, "not a readable file")
    return p


def check_out_figure(name: str, path: str | os.PathLike, suffixes: tuple[str, ...]) -> Path:
    """A figure file that will be written, checked as :func:`check_out_file` does; an existing one
    must be a figure matplotlib wrote (a file bipedlab did not write is never replaced).

    matplotlib names itself in every file it saves (PNG ``Software``, SVG ``Created with
    matplotlib``, PDF ``Producer``), near the start or, for PDF, the end: the test reads those.

    Parameters
    ----------
    name : str
        The keyword (or option) the path came from, named in the error.
    path : path-like
    suffixes : tuple of str
        Accepted endings, lower case with the dot (``(".png", ".svg")``).

    Returns
    -------
    Path

    Raises
    ------
    ParameterError
        Naming ``name``, when the path cannot be written or holds a file matplotlib did not write.
    """
    p = check_out_file(name, path, suffixes)
    if p.exists():
        try:
            with p.open("rb") as fh:
                ends = fh.read(4096)
                fh.seek(max(0, p.stat().st_size - 65536))  # a PDF's xref table follows its Info
                ends += fh.read()
        except OSError:
            ends = b""
        if b"matplotlib" not in ends.lower():
            raise ParameterError(
                name,
                str(path),
                "a new file or a figure bipedlab wrote",
                "it exists and bipedlab did not write it: not overwritten",
            )
    return p


def check_out_dir(name: str, path: str | os.PathLike) -> Path:
    """A folder that will be written into, created now.

    Parameters
    ----------
    name : str
        The keyword (or option) the path came from, named in the error.
    path : path-like

    Returns
    -------
    Path

    Raises
    ------
    ParameterError
        Naming ``name``, when it cannot be (a file of that name, an unwritable or impossible path).
    """
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise ParameterError(name, str(path), "a folder (a file of that name exists)")
    _make_folder(name, str(path), p, "a writable folder")
    return p


def _make_folder(name: str, typed: str, folder: Path, valid: str) -> None:
    for anc in (folder, *folder.parents):
        if anc.exists():
            if not anc.is_dir():
                raise ParameterError(name, typed, valid, f"{anc} is not a folder")
            break
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ParameterError(name, typed, valid, exc.strerror or str(exc)) from None
    if not os.access(folder, os.W_OK):
        raise ParameterError(name, typed, valid, "permission denied")


def first_line_is(marker: str):
    """An ``owned`` test: whether a file's first line starts with ``marker`` (False for a missing,
    unreadable or binary file)."""
    prefix = marker.encode()

    def owned(path: Path) -> bool:
        try:
            with open(path, "rb") as fh:
                return fh.readline().startswith(prefix)
        except OSError:
            return False

    return owned


def check_owned(name: str, path: str | os.PathLike, owned, suffixes: tuple[str, ...] = ()) -> Path:
    """A file or folder that will be written, checked before any work: :func:`check_out_file`'s
    checks for a file, and an existing target must be one bipedlab wrote (``owned(path)``).

    Parameters
    ----------
    name : str
        The keyword (or option) the path came from, named in the error.
    path : path-like
    owned : callable
        ``owned(path) -> bool`` for an existing target.
    suffixes : tuple of str
        Accepted endings of a file, lower case with the dot; empty: any.

    Returns
    -------
    Path

    Raises
    ------
    ParameterError
        Naming ``name``: the target exists and bipedlab did not write it, or cannot be written.
    """
    p = Path(path)
    if p.exists() and not owned(p):
        raise ParameterError(
            name,
            str(path),
            "a new path or one bipedlab wrote",
            "it exists and bipedlab did not write it: not overwritten",
        )
    if p.is_dir():
        _make_folder(name, str(path), p.parent, "a writable path")
        return p
    return check_out_file(name, p, suffixes)


def write_owned(path: str | os.PathLike, write, owned, name: str = "path") -> Path:
    """Call ``write(tmp)`` on a temporary file and move it onto ``path`` atomically, when ``path``
    is new or bipedlab wrote it (``owned``); see :func:`check_owned`.

    Parameters
    ----------
    path : path-like
    write : callable
        ``write(tmp)`` writes the whole content to the file ``tmp`` (same suffix as ``path``).
    owned : callable
        ``owned(path) -> bool``.
    name : str
        The keyword (or option) named in the error.

    Returns
    -------
    Path
    """
    p = check_owned(name, path, owned)
    with atomic_path(p) as tmp:
        write(tmp)
    return p


def write_owned_folder(path: str | os.PathLike, write, owned, name: str = "path") -> Path:
    """Call ``write(tmp)`` with a new folder path beside ``path``, then rename it onto ``path``,
    when ``path`` is new or bipedlab wrote it (``owned``).

    An existing folder at ``path`` is renamed aside first, put back if the rename fails, and deleted
    only once the new folder is in place.

    Parameters
    ----------
    path : path-like
    write : callable
        ``write(tmp)`` creates the folder ``tmp`` (not yet existing) and writes into it.
    owned : callable
        ``owned(path) -> bool``.
    name : str
        The keyword (or option) named in the error.

    Returns
    -------
    Path
    """
    import shutil

    p = Path(path)
    if p.exists() and not owned(p):
        raise ParameterError(
            name,
            str(path),
            "a new path or one bipedlab wrote",
            "it exists and bipedlab did not write it: not overwritten",
        )
    _make_folder(name, str(path), p.parent, "a writable path")
    work = Path(tempfile.mkdtemp(prefix=f".{p.name}.", suffix=".partial", dir=p.parent))
    tmp = work / p.name  # writers such as rosbags' create the folder themselves
    try:
        write(tmp)
        mode = 0o777 & ~_process_umask()
        for sub in (tmp, *tmp.rglob("*")):
            os.chmod(sub, mode if sub.is_dir() else mode & 0o666)
    except BaseException:
        shutil.rmtree(work, ignore_errors=True)
        raise
    aside = work / (p.name + ".old") if p.exists() else None
    if aside is not None:
        os.replace(p, aside)
    try:
        os.replace(tmp, p)
    except BaseException:
        if aside is not None:  # put the old one back
            os.replace(aside, p)
        shutil.rmtree(work, ignore_errors=True)
        raise
    shutil.rmtree(work, ignore_errors=True)  # the old one, if any
    return p
