"""The command-walk figure's windowed velocity against a closed form (the CLI writing the figure is
tested in tests/cli/test_sim_command_cli.py)."""

import numpy as np

from bipedlab.viz.command_plots import windowed_velocity


def test_windowed_velocity_of_a_circle_is_its_speed_along_the_heading():
    """A CoM on a circle of radius R at rate w, heading along the tangent: forward speed R w (the
    chord over a window of length s shortens it by sin(w s / 2) / (w s / 2)), no sideways speed,
    turn rate w."""
    R, w, window = 0.5, 0.3, 0.64
    t = np.arange(0, 10, 0.004)
    com = np.column_stack([R * np.sin(w * t), R * (1 - np.cos(w * t))])
    tc, v = windowed_velocity(t, com, w * t, window)
    assert tc[0] >= window / 2 - 1e-9 and tc[-1] <= t[-1] - window / 2 + 1e-9
    x = w * window / 2
    np.testing.assert_allclose(v[:, 0], R * w * np.sin(x) / x, rtol=2e-3)
    np.testing.assert_allclose(v[:, 1], 0.0, atol=2e-4)
    np.testing.assert_allclose(v[:, 2], w, rtol=1e-9)
