"""Load scenarios from TOML, apply ``--set`` overrides, and report bad input in one line.

Every error is a :class:`ScenarioError` whose message names the field and the rule;
the CLI prints it and exits with status 2.
"""

from __future__ import annotations

import math
import tomllib
from pathlib import Path
from typing import Any

from pydantic import BaseModel, ValidationError

from airdropsim.scenario.dispersion import nominal_notes
from airdropsim.scenario.errors import ScenarioError, format_validation_error
from airdropsim.scenario.schema import Scenario

__all__ = [
    "ScenarioError",
    "apply_overrides",
    "example_toml",
    "load_scenario",
    "parse_override",
    "reference_scenario",
    "validate",
    "validate_sample",
]


def _check_finite(data: Any, path: str = "") -> None:
    """Reject NaN/inf anywhere (TOML allows ``nan`` and ``inf`` literals)."""
    if isinstance(data, dict):
        for k, v in data.items():
            _check_finite(v, f"{path}.{k}" if path else str(k))
    elif isinstance(data, list | tuple):
        for i, v in enumerate(data):
            _check_finite(v, f"{path}[{i}]")
    elif isinstance(data, float) and not math.isfinite(data):
        raise ScenarioError(f"{path}: must be a finite number (NaN and inf are not allowed)")


def validate(data: dict[str, Any]) -> Scenario:
    """Validate a nested dict; raise :class:`ScenarioError` with a one-line message."""
    _check_finite(data)
    try:
        return Scenario.model_validate(data)
    except ValidationError as err:
        raise ScenarioError(format_validation_error(err)) from None


def validate_sample(data: dict[str, Any]) -> Scenario:
    """Validate a Monte Carlo sample's scenario dict (``dispersion.apply_draws`` output).

    As :func:`validate` without its NaN/inf walk: the base scenario was checked and
    every drawn value is finite.  Raises :class:`ScenarioError` (one line).
    """
    try:
        return Scenario.model_validate(data)
    except ValidationError as err:
        raise ScenarioError(format_validation_error(err)) from None


def parse_override(item: str) -> tuple[list[str], Any]:
    """Split ``dotted.key=value``; the value is read as a TOML value, else as a string."""
    if "=" not in item:
        raise ScenarioError(f"--set {item!r}: expected dotted.key=value")
    key, raw = item.split("=", 1)
    key = key.strip()
    if not key or any(not part for part in key.split(".")):
        raise ScenarioError(f"--set {item!r}: empty key")
    raw = raw.strip()
    try:
        value = tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw
    return key.split("."), value


def apply_overrides(data: dict[str, Any], overrides: list[str]) -> dict[str, Any]:
    """Return a copy of ``data`` with each ``dotted.key=value`` override applied."""
    import copy

    out = copy.deepcopy(data)
    for item in overrides:
        parts, value = parse_override(item)
        node = out
        for i, part in enumerate(parts[:-1]):
            nxt = node.get(part)
            if nxt is None:
                nxt = node[part] = {}
            if not isinstance(nxt, dict):
                raise ScenarioError(
                    f"--set {item!r}: {'.'.join(parts[: i + 1])} is a value, not a table"
                )
            node = nxt
        node[parts[-1]] = value
    return out


def reference_scenario(overrides: list[str] | None = None) -> Scenario:
    """The embedded reference scenario (docs/model.md), with overrides.

    Without an override of the ``dispersion`` table, the scenario gets the reference
    dispersion of its own (overridden) wind (``dispersion.reference_dispersion``).
    """
    data = Scenario().to_dict()
    overrides = overrides or []
    if not any(parse_override(item)[0][0] == "dispersion" for item in overrides):
        del data["dispersion"]
    return validate(apply_overrides(data, overrides))


#: The largest scenario file read, bytes: a scenario is a few kB; this refuses a device
#: such as ``/dev/zero`` or a wrong file before it fills the memory.
MAX_SCENARIO_BYTES = 4 * 2**20


def load_scenario(path: str | Path | None = None, overrides: list[str] | None = None) -> Scenario:
    """Load a scenario TOML file (or the reference when ``path`` is None).

    A file gives only what differs from the reference: missing keys take the
    reference values.
    """
    if path is None:
        return reference_scenario(overrides)
    p = Path(path)
    if not p.exists():
        raise ScenarioError(f"{p}: scenario file not found")
    if p.is_dir():
        raise ScenarioError(f"{p}: is a directory, expected a TOML file")
    try:
        with p.open("rb") as f:  # a file, or a pipe (process substitution)
            raw = f.read(MAX_SCENARIO_BYTES + 1)
    except OSError as err:
        raise ScenarioError(f"{p}: cannot read ({err.__class__.__name__})") from None
    if len(raw) > MAX_SCENARIO_BYTES:
        raise ScenarioError(
            f"{p}: larger than {MAX_SCENARIO_BYTES // 2**20} MiB, not a scenario file "
            "(a scenario is a few kB)"
        )
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as err:
        raise ScenarioError(f"{p}: cannot read ({err.__class__.__name__})") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise ScenarioError(f"{p}: malformed TOML: {str(err).splitlines()[0]}") from None
    return validate(apply_overrides(data, overrides or []))


#: TOML's escapes in a basic string (TOML 1.0, "String"); other control characters are
#: written as a ``\\u`` escape of their four hex digits (:func:`_toml_string`).
_TOML_ESCAPES = {
    '"': '\\"',
    "\\": "\\\\",
    "\b": "\\b",
    "\t": "\\t",
    "\n": "\\n",
    "\f": "\\f",
    "\r": "\\r",
}


def _toml_string(text: str) -> str:
    """``text`` as a TOML basic string: quotes, backslashes and control characters escaped."""
    out = []
    for ch in text:
        if ch in _TOML_ESCAPES:
            out.append(_TOML_ESCAPES[ch])
        elif ord(ch) < 0x20 or ord(ch) == 0x7F:
            out.append(f"\\u{ord(ch):04X}")
        else:
            out.append(ch)
    return '"' + "".join(out) + '"'


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return _toml_string(v)
    if isinstance(v, list | tuple):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, float):
        return repr(v)
    if isinstance(v, BaseModel):  # e.g. a dispersion distribution: an inline table
        v = v.model_dump(mode="json")
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{k} = {_toml_value(x)}" for k, x in v.items()) + " }"
    return str(v)


def _emit(model: BaseModel, table: str, lines: list[str]) -> None:
    cls = type(model)
    doc = (cls.__doc__ or "").strip().splitlines()
    if table:
        lines.append("")
        for d in doc:
            lines.append(f"# {d.strip()}".rstrip())
        lines.append(f"[{table}]")
    subtables = []
    entry_tables = []  # dict-valued fields (the [dispersion] spec): a table of entries
    for name, field in cls.model_fields.items():
        value = getattr(model, name)
        if isinstance(value, BaseModel):
            subtables.append((name, value))
            continue
        if isinstance(value, dict):
            entry_tables.append((name, field, value))
            continue
        extra = field.json_schema_extra or {}
        unit = extra.get("unit", "-") if isinstance(extra, dict) else "-"
        source = extra.get("source", "") if isinstance(extra, dict) else ""
        note = f"; source: {source}" if source else ""
        lines.append(f"{name} = {_toml_value(value)}  # [{unit}] {field.description}{note}")
    for name, value in subtables:
        _emit(value, f"{table}.{name}" if table else name, lines)
    for name, field, value in entry_tables:
        lines.append("")
        lines.append(f"# {field.description}")
        lines.append(f"[{f'{table}.{name}' if table else name}]")
        for key, entry in value.items():
            lines.append(f'"{key}" = {_toml_value(entry)}')


def example_toml(scenario: Scenario | None = None) -> str:
    """The scenario as commented TOML: each key with its unit, meaning and source."""
    scenario = scenario or Scenario()
    u, d = scenario.uav, scenario.deployment
    system = u.mass + scenario.bearing.mass + scenario.parachute.mass
    ref = Scenario()
    ref_system = ref.uav.mass + ref.bearing.mass + ref.parachute.mass
    lines = [
        "# airdropsim scenario (docs/model.md; sources in each comment).",
        f"# A {u.mass:g} kg tube-launched folding-wing UAV, {u.length:g} m x {u.diameter:g} m,"
        f" under a {scenario.parachute.diameter:g} m canopy,",
        f"# ejected at {d.horizontal_speed:g} m/s along track and {d.descent_rate:g} m/s"
        f" downward from {d.altitude:g} m above ground;",
        f"# system mass (UAV, bearing, canopy) {system:g} kg.",
        f"# On the reference vehicle ({ref_system:g} kg) the 1.2 m and 0.6 m"
        " canopies descend at ~10",
        "# and ~20 m/s, the edges of the paper's release window (docs/model.md, section 16).",
        "# Units in brackets; a file needs only the keys that differ from these.",
    ]
    _emit(scenario, "", lines)
    lines.extend(f"# note: {n}" for n in nominal_notes(scenario))
    return "\n".join(lines) + "\n"
