"""On-disk cache of compiled heyoka integrators and functions (pickles, compiled code included).

Where: ``$BIPEDLAB_CACHE/heyoka/`` (default ``~/.cache/bipedlab/heyoka/``; see
:func:`bipedlab.passive.models.derivation.cache_dir`). One file per compiled object, named
``<model>-<kind>-<key>.pkl``; the key is a SHA-256 over everything the compiled code depends on:

* the model definition's key (its sympy description) and the symbolic guards, jump and relabelling,
* the source of the code that generates them (:func:`source_key`),
* the tolerance the integrator was compiled for,
* the heyoka version and this backend's :data:`BACKEND_VERSION`,
* the CPU (machine, model name and instruction-set flags: LLVM compiles for the host CPU).

So a change to any of them names a new file, and a stale file is never read. Writing is atomic (a
temporary file, then ``os.replace``) and guarded by an advisory lock (``fcntl.flock``) on a lock file
beside it: when two processes compile the same object at once, the second waits and loads the first's
file instead of compiling again. A file that cannot be read (truncated, another heyoka) is rebuilt.
"""

from __future__ import annotations

import hashlib
import json
import os
import pickle
import platform
from functools import lru_cache
from pathlib import Path
from typing import Any, Callable

from bipedlab.passive.models.derivation import cache_dir

#: bump when the meaning of the compiled objects changes without their inputs changing
BACKEND_VERSION = "3"


@lru_cache(maxsize=1)
def cpu_id() -> str:
    """Machine, CPU model name and flags (Linux: from /proc/cpuinfo), hashed.

    Returns
    -------
    str
        16 hex digits; the same on every run on one CPU model.
    """
    text = platform.machine() + platform.processor()
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith(("model name", "flags", "Features", "CPU part")):
                    text += line
                if line.strip() == "":  # the first CPU describes them all
                    break
    except OSError:
        pass
    return hashlib.sha256(text.encode()).hexdigest()[:16]


@lru_cache(maxsize=None)
def source_key(files: tuple[str, ...]) -> str:
    """A hash of the source files that generate the compiled objects: a change to that code names
    new cache files.

    Parameters
    ----------
    files : tuple of str
        Source file paths.

    Returns
    -------
    str
        16 hex digits.
    """
    h = hashlib.sha256()
    for f in files:
        h.update(Path(f).read_bytes())
    return h.hexdigest()[:16]


def heyoka_dir() -> Path:
    """The folder of the compiled heyoka objects, ``<cache>/heyoka`` beside the models' folder.

    Returns
    -------
    pathlib.Path
        The folder (created).
    """
    path = cache_dir().parent / "heyoka"
    path.mkdir(parents=True, exist_ok=True)
    return path


def cache_key(parts: dict[str, Any]) -> str:
    """The cache key of a compiled object: a SHA-256 over ``parts``, the heyoka version,
    :data:`BACKEND_VERSION` and :func:`cpu_id`.

    Parameters
    ----------
    parts : dict
        What the compiled code depends on (JSON-serialisable, ``str`` used for the rest).

    Returns
    -------
    str
        24 hex digits.
    """
    import heyoka

    full = dict(parts, heyoka=heyoka.__version__, backend=BACKEND_VERSION, cpu=cpu_id())
    return hashlib.sha256(json.dumps(full, sort_keys=True, default=str).encode()).hexdigest()[:24]


def load_or_build(name: str, parts: dict[str, Any], build: Callable[[], Any]) -> Any:
    """The object cached under ``name`` and ``parts``, built (and written) if absent or unreadable.

    Writing is atomic and guarded by a lock file, so concurrent processes compile once.

    Parameters
    ----------
    name : str
        File name prefix, ``<model>-<kind>``.
    parts : dict
        Cache key parts (see :func:`cache_key`).
    build : callable
        ``build()`` makes the object on a miss; it must be picklable.

    Returns
    -------
    object
        The cached or freshly built object.
    """
    path = heyoka_dir() / f"{name}-{cache_key(parts)}.pkl"
    obj = _read(path)
    if obj is not None:
        return obj
    lock = path.with_suffix(".lock")
    with open(lock, "a") as lf:
        _flock(lf)
        obj = _read(path)  # another process may have written it while we waited
        if obj is None:
            obj = build()
            tmp = path.with_suffix(f".tmp{os.getpid()}")
            with open(tmp, "wb") as f:
                pickle.dump(obj, f, protocol=pickle.HIGHEST_PROTOCOL)
            os.replace(tmp, path)  # atomic: readers see the old name or the whole new file
    return obj


def _read(path: Path) -> Any | None:
    try:
        with open(path, "rb") as f:
            return pickle.load(f)
    except FileNotFoundError:
        return None
    except Exception:  # noqa: BLE001 - truncated or foreign file: rebuild it
        return None


def _flock(f) -> None:
    try:
        import fcntl
    except ImportError:  # not POSIX: atomic replacement alone keeps readers safe
        return
    fcntl.flock(f.fileno(), fcntl.LOCK_EX)
