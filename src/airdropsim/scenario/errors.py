"""The one error of bad scenario input, and its one-line message.

Every bad input (a file that does not exist, malformed TOML, an unknown key, a value out
of its bounds) raises :class:`ScenarioError` with a one-line message naming the field and
the rule; the CLI prints it and exits with status 2.
"""

from __future__ import annotations

import re

from pydantic import ValidationError

# a whole-scenario check that names its own field first: ``parachute.diameter: ...``
_NAMES_ITS_FIELD = re.compile(r"^[A-Za-z_][\w.]*(\[\d+\][\w.]*)*: ")

__all__ = ["ScenarioError", "format_validation_error"]


class ScenarioError(ValueError):
    """Invalid scenario input; the message is one line naming the field and the rule."""


def _describe(error: dict) -> str:
    """``dotted.key: rule`` of one pydantic error."""
    loc = "".join(f"[{p}]" if isinstance(p, int) else f".{p}" for p in error["loc"])
    loc = loc.lstrip(".") or "scenario"  # a list's element in place: stages[1].drag_area
    kind = error["type"]
    msg = error["msg"]
    if kind == "extra_forbidden":
        msg = "unknown key (not in the schema; see 'airdropsim example')"
    elif kind == "finite_number":
        msg = "must be a finite number (NaN and inf are not allowed)"
    msg = msg.removeprefix("Value error, ")
    # a check that names its own (deeper) key first: ``wind.profile: ...`` raised by the
    # [wind] table, or ``parachute.diameter: ...`` by the whole scenario
    if msg.startswith(f"{loc}.") or (not error["loc"] and _NAMES_ITS_FIELD.match(msg)):
        return msg
    return f"{loc}: {msg}"


def format_validation_error(err: ValidationError) -> str:
    """One line naming every error of a pydantic ``ValidationError``: ``key: rule; ...``.

    Each error is shown (joined by ``"; "``); none is only counted.  A table that failed
    its own validation does not also fail the checks that depend on it (the
    ``[dispersion]`` keys of that table are not checked, ``schema.Scenario``), so every
    error shown is a real one.
    """
    return "; ".join(dict.fromkeys(_describe(e) for e in err.errors()))
