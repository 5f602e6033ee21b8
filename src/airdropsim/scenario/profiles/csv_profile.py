"""Wind profiles from a plain CSV file with the ``#`` header of ``annotated_csv``.

Columns (names matched without regard to case; units in the header cell, ``height [ft]``,
or by directive, ``# units: speed=kn``; docs/weather.md)::

    # a profile over the drop zone, heights above ground
    height [m AGL], speed [kn], direction [deg], temperature [degC], pressure [hPa]
    0, 8, 250, 12.0, 1002.1
    ...

* ``height`` (aliases ``h``, ``hght``, ``altitude``): m by default; its unit may carry
  the datum, ``m AGL`` or ``ft ASL`` (else ``wind.profile_height_reference`` says it);
* either ``speed`` (``wind_speed``, ``ws``, ``sknt``) and ``direction`` (``wind_direction``,
  ``wd``, ``dir``, ``drct``; meteorological: where the wind comes from, deg clockwise from
  true north), or ``u`` and ``v`` (``u_east``, ``v_north``: toward east and north);
* optionally ``temperature`` (``t``, ``temp``; K by default, ``degC``, ``degF``) and
  ``pressure`` (``p``, ``pres``; Pa by default, ``hPa``), both or neither.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from airdropsim.scenario.annotated_csv import (
    AnnotatedTable,
    ReferenceDataError,
    read_annotated_csv,
)
from airdropsim.scenario.errors import ScenarioError
from airdropsim.scenario.profiles.data import (
    MAX_PROFILE_WIND,
    WindProfile,
    uv_from_speed_direction,
)

__all__ = ["PROFILE_ALIASES", "PROFILE_QUANTITIES", "read_csv_profile"]

#: Quantities of a profile CSV, with their kinds (``annotated_csv.UNITS``).
PROFILE_QUANTITIES = {
    "height": "length",
    "speed": "speed",
    "direction": "angle",
    "u": "speed",
    "v": "speed",
    "temperature": "temperature",
    "pressure": "pressure",
}

#: Other header names accepted for them.
PROFILE_ALIASES = {
    "h": "height",
    "hght": "height",
    "altitude": "height",
    "wind_speed": "speed",
    "ws": "speed",
    "sknt": "speed",
    "wind_direction": "direction",
    "wd": "direction",
    "dir": "direction",
    "drct": "direction",
    "u_east": "u",
    "v_north": "v",
    "t": "temperature",
    "temp": "temperature",
    "p": "pressure",
    "pres": "pressure",
}


def _check_speeds(table: AnnotatedTable, speed: np.ndarray, columns: tuple[str, ...]) -> None:
    """Every level's horizontal wind speed (m/s) in ``[0, MAX_PROFILE_WIND]``, refused by
    file, line and column(s) in one line (``WindProfile`` checks it again, by level, for
    every format)."""
    bad = (speed < 0) | (speed > MAX_PROFILE_WIND)
    if bad.any():
        r = int(np.argmax(bad))
        cols = ", ".join(repr(table.source_columns.get(c, c)) for c in columns)
        what = "column" if len(columns) == 1 else "columns"
        value = float(speed[r])
        rule = (
            "a negative wind speed"
            if value < 0
            else f"wind speed {value:g} m/s, above {MAX_PROFILE_WIND:g} m/s (stronger than "
            "any measured wind: a unit or file error)"
        )
        raise ScenarioError(
            f"wind.profile: {table.path}: line {int(table.lines[r])}: {what} {cols}: {rule}"
        )


def read_csv_profile(path: str | Path, height_reference: str) -> tuple[WindProfile, str]:
    """Read a profile CSV; return it with heights in its datum, and the datum.

    Parameters
    ----------
    path : str or Path
        The file.
    height_reference : {"auto", "agl", "asl"}
        ``wind.profile_height_reference``: ``"auto"`` takes the datum of the height
        unit (``m AGL``); a file that states none then is an error.

    Returns
    -------
    (WindProfile, str)
        The profile (heights as in the file, in m) and ``"agl"`` or ``"asl"``.

    Raises
    ------
    ScenarioError
        One line naming the file and the rule.
    """
    try:
        table = read_annotated_csv(path, PROFILE_QUANTITIES, PROFILE_ALIASES)
    except ReferenceDataError as err:
        raise ScenarioError(f"wind.profile: {err}") from None
    src = str(table.path)
    cols = table.columns
    if "height" not in cols:
        raise ScenarioError(
            f"wind.profile: {src}: missing the height column (map another name with "
            "'# column: height = NAME [m]')"
        )
    polar = [k for k in ("speed", "direction") if k in cols]
    cartesian = [k for k in ("u", "v") if k in cols]
    if polar and cartesian:
        raise ScenarioError(
            f"wind.profile: {src}: give speed and direction or u and v, not both "
            f"(has {', '.join(polar + cartesian)})"
        )
    if len(polar) == 2:
        _check_speeds(table, cols["speed"], ("speed",))
        u, v = uv_from_speed_direction(cols["speed"], cols["direction"])
    elif len(cartesian) == 2:
        u, v = cols["u"], cols["v"]
        _check_speeds(table, np.hypot(u, v), ("u", "v"))
    else:
        have = polar or cartesian
        raise ScenarioError(
            f"wind.profile: {src}: needs the wind as speed and direction or as u and v"
            + (f" (has only {have[0]})" if have else "")
        )
    datum = table.datums.get("height")
    if height_reference == "auto":
        if datum is None:
            raise ScenarioError(
                f"wind.profile: {src}: the heights do not say whether they are above ground "
                "or sea level: write the unit as 'm AGL' or 'm ASL', or set "
                "wind.profile_height_reference"
            )
    elif datum is not None and datum != height_reference:
        raise ScenarioError(
            f"wind.profile: {src}: the height unit says {datum.upper()}, "
            f"wind.profile_height_reference is {height_reference!r}"
        )
    else:
        datum = height_reference
    thermo = "temperature" in cols, "pressure" in cols
    if any(thermo) and not all(thermo):
        raise ScenarioError(
            f"wind.profile: {src}: temperature and pressure go together (give both, for the "
            "density, or neither, for ISA)"
        )
    profile = WindProfile(
        cols["height"],
        u,
        v,
        cols["temperature"] if all(thermo) else None,
        cols["pressure"] if all(thermo) else None,
        source=f"{src} (CSV, heights {datum.upper()})",
    )
    return profile, datum
