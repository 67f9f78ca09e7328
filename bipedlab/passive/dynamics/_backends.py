"""The one place a backend is chosen: :func:`get_backend`.

A backend provides ``tolerances(rtol, atol)``, ``step(...)`` (the hybrid step map) and ``jacobian(...)``.
``None`` (the default) is heyoka where it can be imported, else scipy with a one-line notice on
stderr naming conda-forge's ``heyoka.py`` (heyoka's wheels on PyPI are for Linux x86-64 and aarch64
only). ``BIPEDLAB_BACKEND=scipy`` forces that fallback (as if heyoka were missing);
``BIPEDLAB_BACKEND=heyoka`` makes the default explicit; the variable is read once per process, when
the default backend is first asked for. Both run every walker (phases with their
own vector fields and falls included); on scipy the step Jacobian is the 5-point central difference
of the step map.
"""

from __future__ import annotations

import os
import sys
from functools import lru_cache

from bipedlab.errors import ParameterError

NAMES = ("heyoka", "scipy")
NOTICE = (
    "bipedlab: heyoka is not installed; the passive dynamics run on the slower scipy backend "
    "(install conda-forge's heyoka.py for the fast path)"
)


@lru_cache(maxsize=None)
def _heyoka():
    from bipedlab.passive.dynamics._heyoka import HeyokaBackend

    return HeyokaBackend()


@lru_cache(maxsize=None)
def _scipy():
    from bipedlab.passive.dynamics._scipy import ScipyBackend

    return ScipyBackend()


def heyoka_available() -> bool:
    """Whether the heyoka backend can be used (importable, and not switched off by the environment).

    Returns
    -------
    bool
        False when ``BIPEDLAB_BACKEND=scipy`` or heyoka cannot be imported.
    """
    if os.environ.get("BIPEDLAB_BACKEND", "").strip().lower() == "scipy":
        return False
    try:
        _heyoka()
    except ImportError:
        return False
    return True


_NOTIFIED = []


def get_backend(name: str | None = None):
    """The backend called ``name``.

    Parameters
    ----------
    name : {"heyoka", "scipy", None}
        Backend name (case-insensitive); None: heyoka where available (and not switched off by
        ``BIPEDLAB_BACKEND``, read at the first such call), else scipy.

    Returns
    -------
    HeyokaBackend or ScipyBackend
        The backend object (one per process), with ``tolerances``, ``step`` and ``jacobian``.

    Raises
    ------
    ParameterError
        For an unknown name (or ``BIPEDLAB_BACKEND`` value), or for "heyoka" where it is not
        available.
    """
    if name is None:
        # the common call (every step): the environment is read once per process, when the default
        # is first asked for (reading os.environ costs 1-3 us, the step 45 us)
        if not _DEFAULT:
            _DEFAULT.append(_default_backend())
        return _DEFAULT[0]
    key = str(name).strip().lower()
    if key == "scipy":
        return _scipy()
    if key == "heyoka":
        if not heyoka_available():
            raise ParameterError(
                "backend",
                name,
                "scipy (heyoka is not available here: conda-forge's heyoka.py provides it)",
            )
        return _heyoka()
    raise ParameterError("backend", name, f"one of {', '.join(NAMES)}")


_DEFAULT: list = []


def _default_backend():
    env = os.environ.get("BIPEDLAB_BACKEND", "").strip().lower()
    if env and env not in NAMES:
        raise ParameterError("BIPEDLAB_BACKEND", env, f"one of {', '.join(NAMES)}")
    if heyoka_available():
        return _heyoka()
    if not _NOTIFIED:
        _NOTIFIED.append(True)
        print(NOTICE, file=sys.stderr)
    return _scipy()
