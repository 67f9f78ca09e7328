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
    """A dataclass field with its unit, meaning and valid range in ``metadata``."""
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
    """Check every declared field of the dataclass ``obj`` against its range."""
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
    """Rows ``{name, default, value, unit, doc, range}`` for documentation and ``--json`` output."""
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
