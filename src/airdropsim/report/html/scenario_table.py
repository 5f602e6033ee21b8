"""The scenario section: every value that differs from the reference scenario.

The reference is the schema's defaults (``Scenario()``, docs/model.md); the scenario of a
run is the folder's ``scenario.json`` (written beside the results by the command) or,
for a campaign, ``campaign.json``.  Units come from the schema's field metadata.
"""

from __future__ import annotations

import json
from typing import Any, get_args

from airdropsim.report.html.page import Section, esc, table
from airdropsim.scenario.schema import Scenario

__all__ = ["scenario_differences", "scenario_section", "scenario_unit"]


def _flatten(data: Any, prefix: str = "") -> dict[str, Any]:
    if isinstance(data, dict):
        out: dict[str, Any] = {}
        for k, v in data.items():
            out.update(_flatten(v, f"{prefix}.{k}" if prefix else str(k)))
        return out
    return {prefix: data}


def scenario_unit(key: str) -> str:
    """The unit of a dotted scenario key from the schema (``-`` when it has none)."""
    model: Any = Scenario
    unit = "-"
    for part in key.split("."):
        part = part.split("[")[0]  # an element of a list field: the field's unit
        fields = getattr(model, "model_fields", None)
        if not fields or part not in fields:
            return unit
        info = fields[part]
        extra = info.json_schema_extra if isinstance(info.json_schema_extra, dict) else {}
        unit = str(extra.get("unit", "-"))
        model = info.annotation
        tables = [a for a in get_args(model) if hasattr(a, "model_fields")]
        if tables:  # a list of tables (parachute.stages): its element's fields
            model = tables[0]
    return unit


def scenario_differences(scenario: dict[str, Any]) -> list[tuple[str, Any, Any, str]]:
    """(dotted key, value, reference value, unit) of every value that differs."""
    ours = _flatten(scenario)
    ref = _flatten(Scenario().to_dict())
    keys = list(ours) + [k for k in ref if k not in ours]
    return [
        (k, ours.get(k), ref.get(k), scenario_unit(k)) for k in keys if ours.get(k) != ref.get(k)
    ]


def _cell(v: Any) -> str:
    if v is None:
        return "<i>unset</i>"
    if isinstance(v, float):
        return f"<code>{esc(repr(v))}</code>"
    return f"<code>{esc(json.dumps(v))}</code>"


def scenario_section(section: Section, scenario: dict[str, Any] | None) -> Section:
    """Fill ``section`` with the table of differences (or say that none is known)."""
    if scenario is None:
        return section.para(
            "This folder holds no scenario file (<code>scenario.toml</code>), so the values "
            "that differ from the reference are not known here."
        )
    rows = scenario_differences(scenario)
    if not rows:
        return section.para("The reference scenario: no value differs from it.")
    section.para(
        f"{len(rows)} values differ from the reference scenario (the schema's defaults, "
        "<code>airdropsim example</code>); every other value is the reference's."
    )
    return section.html(
        table(
            ["key", "value", "reference", "unit"],
            [[f"<code>{esc(k)}</code>", _cell(v), _cell(r), esc(u)] for k, v, r, u in rows],
        )
    )
