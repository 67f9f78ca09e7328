"""A simulated walk live in MuJoCo's own viewer (``mujoco.viewer.launch_passive``), in real time.

:func:`check_display` says before any work whether a window can open: it needs a display
(``DISPLAY`` or ``WAYLAND_DISPLAY`` on Linux) and a GLFW window with an OpenGL context, which it
opens hidden and closes again. MuJoCo's viewer reports a GLFW failure from its own thread and
leaves the caller waiting or ends the process, so the probe is the only way to turn "no display"
into a clear error (:class:`NoDisplayError`).

:class:`LiveViewer` is the ``on_tick`` hook of :func:`bipedlab.sim.simulate_walk`: on the first tick
it opens the passive viewer on the walk's own ``MjData``; on every tick it copies the state to the
window (``Handle.sync``) and sleeps until the wall clock has caught up with simulated time, so the
walk plays at real time (where the physics is slower than real time it plays as fast as it runs).
Closing the window lets the walk finish unpaced.
"""

from __future__ import annotations

import os
import sys
import threading
import time as wallclock
import warnings
from typing import Self

from bipedlab.errors import BipedlabError
from bipedlab.lipm.robot_model import require_mujoco

CLOSE_TIMEOUT = 5.0
"""How long :meth:`LiveViewer.close` waits for the viewer's thread to end, s."""


class NoDisplayError(BipedlabError, RuntimeError):
    """No window can be opened for the live viewer (no display, or no OpenGL through GLFW).

    Raised by :func:`check_display`; the message says what is missing. Offscreen video
    (:mod:`bipedlab.sim.render`) still works without a display.
    """


def check_display() -> None:
    """Raise :class:`NoDisplayError` unless the live viewer can open a window here.

    Checks, in order: a display variable on Linux, MuJoCo's ``mjpython`` launcher on macOS, that
    GLFW initialises, and that it opens a (hidden) window with an OpenGL context.
    """
    if sys.platform.startswith("linux") and not (
        os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
    ):
        raise NoDisplayError(
            "--viewer needs a display: DISPLAY is not set (run it on a desktop, "
            "over ssh -X, or under xvfb-run; --video records without one)"
        )
    require_mujoco("The live viewer")
    try:
        import glfw
    except ImportError as exc:  # a dependency of mujoco, but it loads the GLFW shared library
        raise NoDisplayError(f"--viewer needs GLFW: {exc}") from None
    if sys.platform == "darwin" and "mjpython" not in os.path.basename(sys.executable):
        raise NoDisplayError(
            "--viewer on macOS needs MuJoCo's launcher: run 'mjpython -m bipedlab "
            "sim walk --viewer ...'"
        )
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        ok = glfw.init()
        window = None
        if ok:
            glfw.window_hint(glfw.VISIBLE, glfw.FALSE)
            window = glfw.create_window(64, 64, "bipedlab probe", None, None)
    if window:
        glfw.destroy_window(window)
    if ok:
        glfw.terminate()  # the viewer initialises GLFW again in its own thread
    if window:
        return
    why = "; ".join(str(w.message) for w in caught) or "unknown GLFW error"
    step = "GLFW could not open an OpenGL window" if ok else "GLFW could not initialise"
    raise NoDisplayError(f"--viewer: {step} on display {os.environ.get('DISPLAY', '?')!r} ({why})")


class LiveViewer:
    """The passive viewer as an ``on_tick`` hook of :func:`bipedlab.sim.simulate_walk`.

    Parameters
    ----------
    model : mujoco.MjModel
        The model the walk runs on.
    realtime : bool
        Pace the walk to the wall clock (simulated time = wall time since the first tick).

    Attributes
    ----------
    ticks : int
        Ticks shown so far.
    closed : bool
        The user closed the window (the walk then runs on unpaced).
    """

    def __init__(self, model, realtime: bool = True):
        self.model = model
        self.realtime = realtime
        self.handle = None
        self.ticks = 0
        self.closed = False
        self._t0 = 0.0
        self._wall0 = 0.0
        self._threads: list[threading.Thread] = []

    def __call__(self, data) -> None:
        if self.closed:
            return
        if self.handle is None:
            require_mujoco("The live viewer")  # first: it picks the GL backend
            import mujoco.viewer  # a submodule that ``import mujoco`` does not load

            before = set(threading.enumerate())
            self.handle = mujoco.viewer.launch_passive(self.model, data)
            # The viewer's render thread: joined on close, because an interpreter that exits while
            # it tears its window down crashes (seen under Xvfb).
            self._threads = [t for t in threading.enumerate() if t not in before]
            self._t0, self._wall0 = float(data.time), wallclock.perf_counter()
        if not self.handle.is_running():
            self.closed = True
            return
        self.handle.sync()
        self.ticks += 1
        if self.realtime:
            ahead = (float(data.time) - self._t0) - (wallclock.perf_counter() - self._wall0)
            if ahead > 0:
                wallclock.sleep(ahead)

    def close(self) -> None:
        """Close the window (if it is still open)."""
        if self.handle is not None:
            self.handle.close()
            self.handle = None
        for thread in self._threads:
            thread.join(timeout=CLOSE_TIMEOUT)
        self._threads = []

    def __enter__(self) -> Self:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
