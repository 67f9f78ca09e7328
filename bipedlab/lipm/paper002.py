"""The numbers paper 002 prints (3D linear inverted pendulum walking for a biped), as printed.

Each value is kept as the paper's text (``*_TEXT``) and as the float parsed from it. The source is
``002_d96e0f37c1b004bf.txt``; its frames (x lateral, y forward) and the walking primitive are in
``shared/papers/README.md``. The paper's step length is ``2y`` and its step width ``2x``.

Units: time s, length m.
"""

from __future__ import annotations

from decimal import Decimal

SOURCE = "002_d96e0f37c1b004bf.txt"

#: the demo walk: single-support time T_s, step length 2y, step width 2x, CoM height z_c, and the
#: distance the robot walked before stopping
SINGLE_SUPPORT_TEXT = "0.34"
STEP_LENGTH_TEXT = "0.2"
STEP_WIDTH_TEXT = "0.05"
COM_HEIGHT_TEXT = "0.3"
DISTANCE_TEXT = "2.8"


def value(text: str) -> float:
    """The float nearest the printed decimal ``text``.

    Parameters
    ----------
    text : str

    Returns
    -------
    float
    """
    return float(Decimal(text))


SINGLE_SUPPORT = value(SINGLE_SUPPORT_TEXT)
STEP_LENGTH = value(STEP_LENGTH_TEXT)
STEP_WIDTH = value(STEP_WIDTH_TEXT)
COM_HEIGHT = value(COM_HEIGHT_TEXT)
DISTANCE = value(DISTANCE_TEXT)

__all__ = [
    "SOURCE",
    "SINGLE_SUPPORT_TEXT",
    "STEP_LENGTH_TEXT",
    "STEP_WIDTH_TEXT",
    "COM_HEIGHT_TEXT",
    "DISTANCE_TEXT",
    "SINGLE_SUPPORT",
    "STEP_LENGTH",
    "STEP_WIDTH",
    "COM_HEIGHT",
    "DISTANCE",
    "value",
]
