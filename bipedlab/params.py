"""Declared parameters: one frozen dataclass per model, each field with unit, doc and valid range.

A field is declared with :func:`param`; :func:`validate` (called from ``__post_init__``) checks every
field against its range and raises :class:`bipedlab.errors.ParameterError` naming the field.

Example
-------
>>> @dataclass(frozen=True)
... class Pendulum:
...     length: float = param(1.0, "m", "rod length", low=0.0, low_open=True)
...     def __post_init__(self):
...         validate(self)
"""

from __future__ import annotations

from dataclasses import MISSING, field, fields
from typing import Any

from bipedlab.errors import check_range


def param(
    default: float,
    unit: str,
    doc: str,
    *,
    low: float | None = None,
    high: float | None = None,
    low_open: bool = False,
    high_open: bool = False,
) -> Any:
    """A dataclass field with its unit, meaning and valid range in ``metadata``.

    Parameters
    ----------
    default : float
        The default value, in ``unit``.
    unit : str
        The unit (``"m"``, ``"rad"``, ``"kg"``; ``""`` for a pure number).
    doc : str
        What the parameter means, for documentation and ``--json`` output.
    low, high : float, optional
        The valid range; ``None``: unbounded on that side.
    low_open, high_open : bool
        Make the bound strict.

    Returns
    -------
    dataclasses.Field
        The field, to assign to a class attribute of a dataclass.
    """
    return field(
        default=default,
        metadata={
            "unit": unit,
            "doc": doc,
            "low": low,
            "high": high,
            "low_open": low_open,
            "high_open": high_open,
        },
    )


def validate(obj: Any) -> None:
    """Check every declared field of the dataclass ``obj`` against its range.

    Fields declared with :func:`param` are converted to ``float`` in place (the dataclass may be
    frozen); others are left alone.

    Parameters
    ----------
    obj : dataclass instance
        The object, usually ``self`` in ``__post_init__``.

    Raises
    ------
    ParameterError
        Naming the first field out of range and its range.
    """
    for f in fields(obj):
        md = f.metadata
        if "unit" not in md:
            continue
        value = check_range(
            f.name,
            getattr(obj, f.name),
            md["low"],
            md["high"],
            low_open=md["low_open"],
            high_open=md["high_open"],
            unit=md["unit"],
        )
        object.__setattr__(obj, f.name, value)


def describe(cls_or_obj: Any) -> list[dict[str, Any]]:
    """One row per declared field, for documentation and ``--json`` output.

    Parameters
    ----------
    cls_or_obj : dataclass type or instance
        A class (``value`` is then the default) or an instance (its current value).

    Returns
    -------
    list of dict
        ``{name, default, value, unit, doc, range}`` per field, ``range`` in interval notation
        (``"(0.0, inf]"``).
    """
    rows = []
    for f in fields(cls_or_obj):
        md = f.metadata
        if "unit" not in md:
            continue
        lo = "-inf" if md["low"] is None else f"{md['low']}"
        hi = "inf" if md["high"] is None else f"{md['high']}"
        rng = f"{'(' if md['low_open'] else '['}{lo}, {hi}{')' if md['high_open'] else ']'}"
        value = getattr(cls_or_obj, f.name) if not isinstance(cls_or_obj, type) else f.default
        rows.append(
            {
                "name": f.name,
                "default": None if f.default is MISSING else f.default,
                "value": value,
                "unit": md["unit"],
                "doc": md["doc"],
                "range": rng,
            }
        )
    return rows
