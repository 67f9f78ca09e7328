"""Declared parameters: each with a unit, a meaning and a valid range; their values by name.

A walker spec declares its parameters (:class:`Param`, one ``[parameters]`` entry each); a walker
holds their values as a :class:`ParamVector`, a named vector in the manner of Drake's: ``p.m_h`` or
``p["m_h"]`` by name, :meth:`ParamVector.as_array` in declaration order, :meth:`ParamVector.replace`
for new values. Every value is checked against its declaration when a vector is made, and the error
(:class:`bipedlab.errors.ParameterError`) names the parameter and its range.

Example
-------
>>> length = Param("length", 1.0, "m", "rod length", low=0.0, low_open=True)
>>> p = ParamVector((length,), {"length": 2.0})
>>> p.length, p.replace(length=3.0)["length"]
(2.0, 3.0)
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, fields, replace
from typing import Any

import numpy as np

from bipedlab.errors import ParameterError, check_range


@dataclass(frozen=True)
class Param:
    """One declared parameter.

    Attributes
    ----------
    name : str
        The parameter's name (a symbol in a spec's expressions).
    default : float
        Its value when none is given, in ``unit``.
    unit : str
        E.g. ``"kg"``, ``"m"``; ``""`` for a pure number.
    doc : str
        What it means, one line.
    low, high : float or None
        The valid range; None: unbounded on that side.
    low_open, high_open : bool
        Whether each bound is excluded.
    integer : bool
        Whether the value must be a whole number (e.g. the rimless wheel's spokes).
    """

    name: str
    default: float
    unit: str = ""
    doc: str = ""
    low: float | None = None
    high: float | None = None
    low_open: bool = False
    high_open: bool = False
    integer: bool = False

    @property
    def interval(self) -> str:
        """The range in interval notation, e.g. ``"(0.0, 10000.0]"`` (``inf`` where unbounded)."""
        lo = "-inf" if self.low is None else f"{float(self.low)}"
        hi = "inf" if self.high is None else f"{float(self.high)}"
        return f"{'(' if self.low_open else '['}{lo}, {hi}{')' if self.high_open else ']'}"

    def check(self, value: Any) -> float:
        """``value`` as a float, checked against the declared range.

        Parameters
        ----------
        value : float or str
            The value, in :attr:`unit` (anything ``float()`` accepts).

        Returns
        -------
        float

        Raises
        ------
        ParameterError
            Naming the parameter: not a finite number, outside the range, or not whole for an
            integer parameter.
        """
        v = check_range(
            self.name,
            value,
            self.low,
            self.high,
            low_open=self.low_open,
            high_open=self.high_open,
            unit=self.unit,
        )
        if self.integer and v != math.floor(v):
            raise ParameterError(
                self.name, value, f"an integer in {self.interval} {self.unit}".rstrip()
            )
        return v

    def describe(self, value: float) -> dict[str, Any]:
        """The declaration with a value, for listings and ``--json``.

        Parameters
        ----------
        value : float
            The current value.

        Returns
        -------
        dict
            ``{name, default, value, unit, doc, range}``, ``range`` as :attr:`interval`.
        """
        return {
            "name": self.name,
            "default": self.default,
            "value": value,
            "unit": self.unit,
            "doc": self.doc,
            "range": self.interval,
        }


class ParamVector:
    """The values of declared parameters, by name (immutable).

    Parameters
    ----------
    declared : sequence of Param
        The declarations, in vector order.
    values : mapping of str to float or str, optional
        Values by name (numeric strings are accepted, as ``--param KEY=VALUE`` gives them); the
        others take their defaults.
    owner : str
        What the parameters belong to, for the error naming an unknown one (``"the compass
        walker"``).

    Raises
    ------
    ParameterError
        For an unknown name (naming it and the known ones) or a value outside its range.

    Notes
    -----
    ``p.NAME`` and ``p["NAME"]`` give a value; the names of this class's own attributes
    (:data:`RESERVED`) cannot be parameter names.
    """

    __slots__ = ("_declared", "_values")

    def __init__(
        self,
        declared: Sequence[Param],
        values: Mapping[str, Any] | None = None,
        owner: str = "the model",
    ):
        declared = tuple(declared)
        given = dict(values or {})
        names = [p.name for p in declared]
        for key, value in given.items():
            if key not in names:
                valid = ", ".join(sorted(names)) if names else "none (it has no parameters)"
                raise ParameterError(key, value, f"a parameter of {owner}: {valid}")
        checked = tuple(p.check(given.get(p.name, p.default)) for p in declared)
        object.__setattr__(self, "_declared", declared)
        object.__setattr__(self, "_values", checked)

    @property
    def declared(self) -> tuple[Param, ...]:
        """The declarations, in vector order."""
        return self._declared

    @property
    def names(self) -> tuple[str, ...]:
        """The parameter names, in vector order."""
        return tuple(p.name for p in self._declared)

    def as_array(self) -> np.ndarray:
        """The values in vector order (a new float array)."""
        return np.array(self._values, dtype=float)

    def as_dict(self) -> dict[str, float]:
        """The values by name (a new dict)."""
        return dict(zip(self.names, self._values))

    def replace(self, **values: Any) -> ParamVector:
        """A vector with some values changed (checked as the constructor checks them).

        Parameters
        ----------
        **values : float or str
            New values by name.

        Returns
        -------
        ParamVector
        """
        return ParamVector(self._declared, self.as_dict() | values)

    def describe(self) -> list[dict[str, Any]]:
        """:meth:`Param.describe` of each parameter with its value, in vector order."""
        return [p.describe(v) for p, v in zip(self._declared, self._values)]

    def __getitem__(self, name: str) -> float:
        try:
            return self._values[self.names.index(name)]
        except ValueError:
            raise KeyError(name) from None

    def __getattr__(self, name: str) -> float:
        if name.startswith("_"):
            raise AttributeError(name)
        try:
            return self[name]
        except KeyError:
            raise AttributeError(f"no parameter {name!r} (parameters: {self.names})") from None

    def __setattr__(self, name: str, value: Any) -> None:
        raise AttributeError("a ParamVector is immutable: use replace()")

    def __len__(self) -> int:
        return len(self._values)

    def __iter__(self):
        return iter(self.names)

    def __eq__(self, other: object) -> bool:
        return (
            isinstance(other, ParamVector)
            and self.names == other.names
            and self._values == other._values
        )

    def __hash__(self) -> int:
        return hash((self.names, self._values))

    def __reduce__(self):
        return (ParamVector, (self._declared, self.as_dict()))

    def __repr__(self) -> str:
        return f"ParamVector({', '.join(f'{k}={v:g}' for k, v in self.as_dict().items())})"


#: attribute names of :class:`ParamVector` (no parameter may be called so)
RESERVED = frozenset(n for n in dir(ParamVector) if not n.startswith("_"))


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
    """A dataclass field declared as a :class:`Param` (its unit, meaning and range in the field's
    metadata): the parameters of a controller, checked by :func:`validate` and listed by
    :func:`declarations` (what a search may tune).

    Parameters
    ----------
    default : float
        The field's default, in ``unit``.
    unit, doc : str
        As :class:`Param`'s.
    low, high : float, optional
        The valid range.
    low_open, high_open : bool
        Whether each bound is excluded.

    Returns
    -------
    dataclasses.Field
    """
    declared = Param("", default, unit, doc, low, high, low_open, high_open)
    return field(default=default, metadata={"param": declared})


def declarations(cls_or_obj) -> tuple[Param, ...]:
    """The :func:`param` fields of a dataclass as :class:`Param` s named after their fields."""
    return tuple(
        replace(f.metadata["param"], name=f.name)
        for f in fields(cls_or_obj)
        if "param" in f.metadata
    )


def validate(obj, prefix: str = "") -> None:
    """Check every :func:`param` field of the dataclass ``obj`` (may be frozen) against its range,
    converting it to float; the error names the field (after ``prefix.``) and its range."""
    for p in declarations(obj):
        name = p.name
        named = replace(p, name=f"{prefix}.{name}") if prefix else p
        object.__setattr__(obj, name, named.check(getattr(obj, name)))


__all__ = ["Param", "ParamVector", "RESERVED", "declarations", "param", "validate"]
