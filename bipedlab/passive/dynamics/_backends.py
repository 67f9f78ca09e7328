"""The one place a backend is chosen: :func:`get_backend`.

A backend provides ``tolerances(rtol, atol)``, ``step(...)`` (the hybrid step map) and ``jacobian(...)``.
``None`` (the default) is heyoka where it can be imported, else scipy with a one-line notice on
stderr naming conda-forge's ``heyoka.py`` (heyoka's wheels on PyPI are for Linux x86-64 and aarch64
only). ``BIPEDLAB_BACKEND=scipy`` forces that fallback (as if heyoka were missing);
``BIPEDLAB_BACKEND=heyoka`` makes the default explicit.

Given the model, :func:`get_backend` also checks that the backend can run it: the heyoka backend
compiles one vector field and one set of fall guards per model, so a model whose phases have their
own (a ``constraint`` or ``falls`` on a phase guard: the kneed walker's locked knee,
:func:`~bipedlab.passive.models.base.phase_vector_fields`) runs on scipy by default (with a
one-line notice on stderr), and asking for heyoka for it is a :class:`~bipedlab.errors.ParameterError`.
On scipy the step Jacobian is the 5-point central difference of the step map.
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


_PHASE_NOTIFIED: set = set()


def get_backend(name: str | None = None, model=None):
    """The backend called ``name``, checked against ``model`` when given.

    With ``model``, a backend that can run it: None gives scipy for a model with per-phase vector
    fields (see the module docstring).

    Parameters
    ----------
    name : {"heyoka", "scipy", None}
        Backend name (case-insensitive); None: heyoka where available (and not switched off by
        ``BIPEDLAB_BACKEND``), else scipy.
    model : WalkerModel, optional
        The walker the backend will run.

    Returns
    -------
    HeyokaBackend or ScipyBackend
        The backend object (one per process), with ``tolerances``, ``step`` and ``jacobian``.

    Raises
    ------
    ParameterError
        For an unknown name (or ``BIPEDLAB_BACKEND`` value), for "heyoka" where it is not available,
        or for "heyoka" with a model it cannot run.
    """
    if model is not None and _has_phase_fields(model):
        key = None if name is None else str(name).strip().lower()
        if key == "heyoka":
            raise ParameterError(
                "backend",
                name,
                f"scipy: the {model.name} walker's phases have their own vector fields, "
                "which the heyoka backend does not integrate",
            )
        if key is None and model.name not in _PHASE_NOTIFIED:
            _PHASE_NOTIFIED.add(model.name)
            print(
                f"bipedlab: the {model.name} walker runs on the scipy backend (its phases "
                "have their own vector fields); step Jacobians by finite differences",
                file=sys.stderr,
            )
        return get_backend("scipy" if key is None else name)
    if name is None:
        # the common call: the default for the environment as it is now (read at every call: tests
        # and users switch it at run time), resolved once per value
        raw = os.environ.get("BIPEDLAB_BACKEND", "")
        b = _DEFAULT.get(raw)
        if b is None:
            b = _DEFAULT[raw] = _default_backend()
        return b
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


_DEFAULT: dict[str, object] = {}


_PHASE_FIELDS: dict[str, bool] = {}


def _has_phase_fields(model) -> bool:
    """Whether ``model`` has per-phase vector fields, looked up once per spec (the step map asks at
    every call; the phase structure is the spec's, whatever the parameter values)."""
    found = _PHASE_FIELDS.get(model.spec.key)
    if found is None:
        from bipedlab.passive.models.base import phase_vector_fields

        found = _PHASE_FIELDS[model.spec.key] = phase_vector_fields(model)
    return found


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
