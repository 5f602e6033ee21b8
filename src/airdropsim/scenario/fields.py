"""Shared building blocks of the scenario tables: a field with its unit, the base model.

Every field of every table is built with :func:`_f`: a default, a unit, a description,
an optional source of the default (all printed by ``airdropsim example``) and bounds.
"""

from __future__ import annotations

import math
from datetime import UTC, datetime
from typing import Any, get_args

from pydantic import BaseModel, ConfigDict, Field, model_validator
from pydantic.fields import FieldInfo

from airdropsim.scenario.errors import ScenarioError

__all__ = [
    "INPUT_TYPE_CHECKS",
    "ScenarioTable",
    "_f",
    "check_in_range",
    "check_triangle",
    "field_bounds",
    "parse_utc",
]


def _f(default: Any, unit: str, description: str, source: str = "", **bounds: Any) -> Any:
    """A field with a unit, a description and the source of its default value.

    All three are printed by ``airdropsim example``.
    """
    extra = {"unit": unit, "source": source} if source else {"unit": unit}
    return Field(default, description=description, json_schema_extra=extra, **bounds)


def _numeric(annotation: Any) -> bool:
    """Whether a field's type is a number or numbers (``float``, ``int | None``,
    ``tuple[float, ...]``), where a boolean is not a value but a mistake."""
    if annotation in (float, int):
        return True
    return any(_numeric(a) for a in get_args(annotation) if a is not Ellipsis)


class ScenarioTable(BaseModel):
    """Base of every scenario table: unknown keys, NaN and inf are refused; assignment
    is validated; a boolean given for a number is refused (pydantic would read ``true``
    as 1)."""

    model_config = ConfigDict(extra="forbid", validate_assignment=True, allow_inf_nan=False)

    @model_validator(mode="before")
    @classmethod
    def _no_boolean_numbers(cls, data: Any) -> Any:
        if isinstance(data, dict):
            numeric = _NUMERIC_FIELDS.get(cls)
            if numeric is None:
                numeric = frozenset(
                    n for n, f in cls.model_fields.items() if _numeric(f.annotation)
                )
                _NUMERIC_FIELDS[cls] = numeric
            for name in numeric.intersection(data):
                value = data[name]
                values = value if isinstance(value, list | tuple) else (value,)
                if any(isinstance(v, bool) for v in values):
                    raise ValueError(f"{name}: a number, got a boolean ({value!r})")
        return data


#: The numeric fields of each table (:meth:`ScenarioTable._no_boolean_numbers`).
_NUMERIC_FIELDS: dict[type, frozenset[str]] = {}

#: The validators of every table that check the types of input values only: a chunk's
#: draws (``scenario/sampling.py``) are floats, so its fast path need not run them.
INPUT_TYPE_CHECKS = frozenset({"_no_boolean_numbers"})


def check_triangle(name: str, ixx: float, iyy: float, izz: float) -> None:
    """Principal moments of a rigid body obey the triangle inequality."""
    for a, b, c, label in ((ixx, iyy, izz, "xx"), (iyy, izz, ixx, "yy"), (izz, ixx, iyy, "zz")):
        if a > b + c:
            raise ValueError(
                f"{name} inertia breaks the triangle inequality: I{label} = {a:g} > "
                f"{b:g} + {c:g} (sum of the other two principal moments)"
            )


def parse_utc(text: str) -> datetime:
    """An ISO 8601 time (``2020-02-23T16:00Z``; without a zone: UTC) as naive UTC.

    Raises
    ------
    ValueError
        If ``text`` is not an ISO 8601 time.
    """
    try:
        t = datetime.fromisoformat(text.strip().replace("z", "Z").replace("Z", "+00:00"))
    except ValueError:
        raise ValueError(f"{text!r} is not an ISO 8601 time (e.g. 2020-02-23T16:00Z)") from None
    return t.astimezone(UTC).replace(tzinfo=None) if t.tzinfo is not None else t


_BOUND_WORDS = (
    ("gt", "greater than", lambda v, b: v > b),
    ("ge", "greater than or equal to", lambda v, b: v >= b),
    ("lt", "less than", lambda v, b: v < b),
    ("le", "less than or equal to", lambda v, b: v <= b),
)


def field_bounds(field: FieldInfo) -> list[tuple[str, Any, Any]] | None:
    """The ``gt``/``ge``/``lt``/``le`` bounds of a schema field, as ``(words, holds,
    bound)``.

    ``holds(value, bound)`` is the rule (it takes numbers or numpy arrays elementwise),
    ``words`` its wording in the schema's error (``"greater than or equal to"``).  None
    when the field has any other constraint (a length, a pattern, ...), which only full
    validation checks.
    """
    out = []
    for constraint in field.metadata:
        found = [
            (words, holds, getattr(constraint, attr))
            for attr, words, holds in _BOUND_WORDS
            if getattr(constraint, attr, None) is not None
        ]
        if not found:
            return None
        out.extend(found)
    return out


def check_in_range(name: str, value: float, table: type[BaseModel], field: str) -> float:
    """``value`` of the command-line option ``name`` within the bounds of ``table.field``.

    A number given outside the scenario (e.g. ``stability --height``) that means the same
    quantity as a scenario field gets that field's range and the schema's one-line error
    (:class:`ScenarioError`: ``--height: Input should be less than or equal to 20000
    (the range of deployment.altitude)``).
    """
    where = f"{table.__name__.lower()}.{field}"
    if not math.isfinite(value):
        raise ScenarioError(f"{name}: must be a finite number (NaN and inf are not allowed)")
    for words, holds, bound in field_bounds(table.model_fields[field]) or []:
        if not holds(value, bound):
            raise ScenarioError(f"{name}: Input should be {words} {bound:g} (the range of {where})")
    return value
