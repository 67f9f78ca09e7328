"""The numbers paper 000 prints (passive dynamic walking of a biped with a torso, and its stabilizer),
as printed.

Each value is kept as the paper's text (``*_TEXT``: the digits exactly as printed, so a report can show
``68.89246`` and not ``68.8925``) and as floats parsed from that text (exact decimal to nearest float).
:func:`decimals` gives the number of printed decimals of a text, :func:`as_printed` formats one of
our values to the same decimals. The source is ``000_1668d77a5feeb255.txt``; the conventions that
reproduce these numbers are in ``shared/papers/README.md``.

Units: angles rad, rates rad/s, time s, length m, torque N m; the state is
``(th1, th2, th3, dth1, dth2, dth3)`` just after heel strike.
"""

from __future__ import annotations

from decimal import Decimal

import numpy as np

SOURCE = "000_1668d77a5feeb255.txt"

#: Table 1: masses (kg), lengths (m), gravity (m/s^2)
PARAMETERS_TEXT = {
    "m_u": "10",
    "m_h": "10",
    "m_l": "5",
    "l_u": "0.5",
    "l_a": "0.5",
    "l_b": "0.5",
    "g": "9.81",
}
#: slope of the typical gait, rad
SLOPE_TEXT = "0.05"
#: the typical (long-period) gait's post-impact state x*
STATE_TEXT = ("-0.19697", "0.29697", "-0.03792", "1.06195", "0.35413", "-0.60450")
#: its step period, s, and step length, m
PERIOD_TEXT = "0.718"
STEP_LENGTH_TEXT = "0.489"
#: eigenvalues of A = dS/dx at x*, as (real part, imaginary part) ("0" where the paper prints a real one)
EIGENVALUES_TEXT = (
    ("68.89246", "0"),
    ("-0.05672", "0.64713"),
    ("-0.05672", "-0.64713"),
    ("0.14375", "0"),
    ("0.00898", "0"),
    ("0", "0"),
)
#: the stabilizer: desired poles, B = dS/du, the gain L (u = -L (x - x*)), and the closed-loop poles of
#: the nonlinear map with that L
DESIRED_POLES_TEXT = ("0", "0.1", "0.2", "0.3", "0.4", "0.5")
B_TEXT = ("0.01653", "-0.01653", "0.82701", "-0.83367", "-0.96876", "5.66332")
GAIN_TEXT = ("-45.03174", "5.17955", "35.86010", "-6.32360", "0.67410", "6.00108")
CLOSED_LOOP_POLES_TEXT = ("0", "0.1", "0.20015", "0.29897", "0.40176", "0.49912")


def value(text: str) -> float:
    """The float nearest the printed decimal ``text``.

    Parameters
    ----------
    text : str
        A printed real number, e.g. ``"0.29697"``.

    Returns
    -------
    float
    """
    return float(Decimal(text))


def decimals(text: str) -> int:
    """Number of decimals printed in ``text``.

    Parameters
    ----------
    text : str

    Returns
    -------
    int
    """
    return len(text.split(".")[1]) if "." in text else 0


def as_printed(x: float, text: str) -> str:
    """``x`` formatted with as many decimals as the paper printed in ``text``.

    Parameters
    ----------
    x : float
        Our value, in the unit of the printed one.
    text : str
        The paper's text of the same quantity.

    Returns
    -------
    str
    """
    return f"{x:.{decimals(text)}f}"


PARAMETERS = {k: value(v) for k, v in PARAMETERS_TEXT.items()}
SLOPE = value(SLOPE_TEXT)
STATE = np.array([value(t) for t in STATE_TEXT])
PERIOD = value(PERIOD_TEXT)
STEP_LENGTH = value(STEP_LENGTH_TEXT)
EIGENVALUES = np.array([complex(value(re), value(im)) for re, im in EIGENVALUES_TEXT])
DESIRED_POLES = tuple(value(t) for t in DESIRED_POLES_TEXT)
B = np.array([value(t) for t in B_TEXT])
GAIN = np.array([value(t) for t in GAIN_TEXT])
CLOSED_LOOP_POLES = np.array([value(t) for t in CLOSED_LOOP_POLES_TEXT])
for _a in (STATE, EIGENVALUES, B, GAIN, CLOSED_LOOP_POLES):
    _a.setflags(write=False)

__all__ = [
    "SOURCE",
    "PARAMETERS_TEXT",
    "SLOPE_TEXT",
    "STATE_TEXT",
    "PERIOD_TEXT",
    "STEP_LENGTH_TEXT",
    "EIGENVALUES_TEXT",
    "DESIRED_POLES_TEXT",
    "B_TEXT",
    "GAIN_TEXT",
    "CLOSED_LOOP_POLES_TEXT",
    "PARAMETERS",
    "SLOPE",
    "STATE",
    "PERIOD",
    "STEP_LENGTH",
    "EIGENVALUES",
    "DESIRED_POLES",
    "B",
    "GAIN",
    "CLOSED_LOOP_POLES",
    "value",
    "decimals",
    "as_printed",
]
