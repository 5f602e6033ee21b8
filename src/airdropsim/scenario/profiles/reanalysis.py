"""Wind profiles from a reanalysis or forecast on pressure levels (ERA5 netCDF or GRIB).

The file is opened with xarray (netCDF through h5netcdf, GRIB through cfgrib) and its
variables and coordinates are found by their CF ``standard_name`` first, then by the
usual short names, so both ERA5 layouts are read: the current CDS one (``valid_time``,
``pressure_level``) and the older one (``time``, ``level``), as well as other
CF-compliant pressure-level products:

* wind ``eastward_wind`` / ``u`` and ``northward_wind`` / ``v`` (m/s), temperature
  ``air_temperature`` / ``t`` (K);
* height ``geopotential`` / ``z`` (m^2/s^2, divided by the IFS's g0 = 9.80665 m/s^2) or
  ``geopotential_height`` / ``gh`` (m), converted to geometric height
  (:func:`~airdropsim.scenario.profiles.data.geometric_height`);
* pressure levels in hPa (also ``millibars``) or Pa; an ensemble dimension ``number``.

At the site the fields are interpolated bilinearly in latitude and longitude and
linearly in time (``xarray.Dataset.interp``).  A site outside the grid, or a time outside
the file's range, is a one-line error; so is a file with several times and no time given.
"""

from __future__ import annotations

import contextlib
import functools
import logging
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from airdropsim.scenario.errors import ScenarioError
from airdropsim.scenario.fields import parse_utc
from airdropsim.scenario.profiles.data import ECMWF_G0, WindProfile, geometric_height

__all__ = ["read_reanalysis", "reanalysis_members", "reanalysis_times", "utc_datetime64"]

_NAMES = {
    "u": ("eastward_wind", ("u", "u_component_of_wind", "ugrd")),
    "v": ("northward_wind", ("v", "v_component_of_wind", "vgrd")),
    "t": ("air_temperature", ("t", "temperature", "tmp")),
    "z": ("geopotential", ("z",)),
    "gh": ("geopotential_height", ("gh", "hgt")),
}
_DIMS = {
    "time": ("time", ("valid_time", "time")),
    "level": ("air_pressure", ("pressure_level", "level", "isobaricInhPa", "plev", "lev")),
    "latitude": ("latitude", ("latitude", "lat")),
    "longitude": ("longitude", ("longitude", "lon")),
    "member": ("realization", ("number", "member", "realization")),
}
_PRESSURE_UNITS = {"hpa": 100.0, "millibars": 100.0, "mbar": 100.0, "mb": 100.0, "pa": 1.0}


def utc_datetime64(text: str, where: str = "wind.profile_time") -> np.datetime64:
    """An ISO 8601 time (``2020-02-23T16:00Z``; no zone: UTC) as a UTC ``datetime64[ns]``."""
    try:
        return np.datetime64(parse_utc(text), "ns")
    except ValueError as err:
        raise ScenarioError(f"{where}: {err}") from None


def _find(ds, kind: str, table: dict, variables: bool):
    standard, names = table[kind]
    pool = ds.data_vars if variables else ds.coords
    for name in pool:
        if ds[name].attrs.get("standard_name") == standard:
            return name
    for name in names:
        if name in pool:
            return name
    return None


#: The loggers of the GRIB decoders: cfgrib logs every message it cannot decode with its
#: traceback (``LOG.exception("skipping corrupted Message")``), which Python's last-resort
#: handler prints on stderr, dozens to thousands of lines before the one-line error.
_GRIB_LOGGERS = ("cfgrib", "eccodes", "gribapi")


@contextlib.contextmanager
def _quiet_grib_loggers() -> Iterator[None]:
    """Silence the GRIB decoders' loggers (and their children) while a file is opened;
    their levels are restored afterwards.  A file that cannot be read is still reported,
    in one line, by the ``ScenarioError`` of :func:`_open`."""
    names = set(_GRIB_LOGGERS)
    names.update(
        n for n in list(logging.root.manager.loggerDict) if n.split(".")[0] in _GRIB_LOGGERS
    )
    saved = []
    for name in sorted(names):
        logger = logging.getLogger(name)
        saved.append((logger, logger.level))
        logger.setLevel(logging.CRITICAL + 1)
    try:
        yield
    finally:
        for logger, level in saved:
            logger.setLevel(level)


@functools.lru_cache(maxsize=4)
def _open(path: str, engine: str | None, stamp: tuple[int, int]):
    """The file's fields in memory, on canonical dimensions (cached by path and mtime).

    GRIB: with the decoders' loggers silenced (:func:`_quiet_grib_loggers`) from the
    opening to the last decoded value (cfgrib decodes lazily)."""
    if engine != "cfgrib":
        return _read(path, engine)
    with _quiet_grib_loggers():
        return _read(path, engine)


def _read(path: str, engine: str | None):
    import xarray as xr

    src = f"wind.profile: {path}"
    kwargs = {}
    if engine == "cfgrib":
        try:
            import cfgrib  # noqa: F401
        except ImportError:
            raise ScenarioError(
                f"{src}: reading GRIB needs cfgrib (pip install 'airdropsim[grib]')"
            ) from None
        kwargs = {
            "backend_kwargs": {"indexpath": "", "filter_by_keys": {"typeOfLevel": "isobaricInhPa"}}
        }
    try:
        ds = xr.open_dataset(path, engine=engine, **kwargs)
    except Exception as err:  # any decoder error of a bad file: one line
        raise ScenarioError(
            f"{src}: cannot read as {'GRIB' if engine == 'cfgrib' else 'netCDF'} "
            f"({_first_line(err)})"
        ) from None
    names = {k: _find(ds, k, _NAMES, True) for k in _NAMES}
    height = "z" if names["z"] else "gh"
    need = {"u": names["u"], "v": names["v"], "height": names[height]}
    missing = [k for k, v in need.items() if v is None]
    if missing:
        raise ScenarioError(
            f"{src}: no {', '.join(missing)} variable (needs eastward_wind u, northward_wind v "
            "and geopotential z or geopotential_height gh on pressure levels)"
        )
    dims = {k: _find(ds, k, _DIMS, False) for k in _DIMS}
    for k in ("level", "latitude", "longitude"):
        if dims[k] is None or dims[k] not in ds[names["u"]].dims:
            raise ScenarioError(f"{src}: no {k} dimension of the winds")
    keep = [names["u"], names["v"], names[height]] + ([names["t"]] if names["t"] else [])
    ds = ds[keep]
    ds = ds.drop_vars([c for c in ds.coords if c not in set(dims.values())])
    rename = {v: k for k, v in dims.items() if v is not None}
    rename.update({names["u"]: "u", names["v"]: "v", names[height]: height})
    if names["t"]:
        rename[names["t"]] = "t"
    ds = ds.rename(rename)
    for k in ("time", "member"):
        if k in ds.coords and k not in ds.dims:
            ds = ds.expand_dims(k)
    unit = str(ds["level"].attrs.get("units", "hPa")).strip().lower()
    if unit not in _PRESSURE_UNITS:
        raise ScenarioError(f"{src}: pressure levels in {unit!r} (known: hPa, millibars, Pa)")
    ds = ds.assign_coords(
        level=ds["level"].astype(float) * _PRESSURE_UNITS[unit],
        latitude=ds["latitude"].astype(float),  # float32 in older files: exact weights
        longitude=ds["longitude"].astype(float),
    )
    try:
        ds = ds.sortby("latitude").sortby("longitude").load()
    except Exception as err:  # a message that indexed but does not decode: one line
        raise ScenarioError(f"{src}: cannot decode the fields ({_first_line(err)})") from None
    ds.close()
    return ds, height


def _first_line(err: Exception) -> str:
    """``Class: first line of the message`` (at most 120 characters of it)."""
    text = str(err)
    return f"{err.__class__.__name__}: {text.splitlines()[0][:120] if text else ''}"


def _dataset(path: Path, engine: str | None):
    st = path.stat()
    return _open(str(path), engine, (st.st_mtime_ns, st.st_size))


def reanalysis_times(path: str | Path, engine: str | None = None) -> np.ndarray:
    """The times the file holds (``datetime64[ns]``, UTC); empty if it has no time."""
    ds, _ = _dataset(Path(path), engine)
    return ds["time"].values if "time" in ds.coords else np.array([], dtype="datetime64[ns]")


def reanalysis_members(path: str | Path, engine: str | None = None) -> int:
    """The number of ensemble members the file holds (1 without a ``number`` axis)."""
    ds, _ = _dataset(Path(path), engine)
    return int(ds.sizes.get("member", 1))


def _check_inside(value: float, axis: np.ndarray, what: str, src: str, unit: str) -> None:
    lo, hi = float(np.min(axis)), float(np.max(axis))
    if not lo <= value <= hi:
        raise ScenarioError(
            f"{src}: the site's {what} {value:g} {unit} is outside the file's grid "
            f"[{lo:g}, {hi:g}] {unit}"
        )


def read_reanalysis(
    path: str | Path,
    latitude: float,
    longitude: float,
    time: str = "",
    member: int = 0,
    engine: str | None = None,
) -> WindProfile:
    """The profile at a site and time; heights geometric above sea level (m).

    Parameters
    ----------
    path : str or Path
        ERA5 (or CF) pressure-level file: netCDF (``engine=None``: xarray picks h5netcdf for
        netCDF-4, scipy for netCDF-3) or GRIB (``engine="cfgrib"``).
    latitude, longitude : float
        The site, deg (WGS84; longitudes may be given -180..180 for a 0..360 grid).
    time : str
        ISO 8601 UTC; may be empty when the file holds a single time.
    member : int
        Index along the ensemble dimension ``number``, when the file has one.

    Raises
    ------
    ScenarioError
        A missing variable, a site outside the grid, a time outside the range (one line).
    """
    p = Path(path)
    src = f"wind.profile: {p}"
    ds, height = _dataset(p, engine)
    lons = ds["longitude"].values
    lon = float(longitude)
    if lon < float(np.min(lons)) and lon + 360.0 <= float(np.max(lons)):
        lon += 360.0
    _check_inside(float(latitude), ds["latitude"].values, "latitude", src, "deg")
    _check_inside(lon, lons, "longitude", src, "deg")
    at = {"latitude": float(latitude), "longitude": lon}
    label = ""
    if "time" in ds.dims:
        times = ds["time"].values
        if time:
            t = utc_datetime64(time)
            if not times.min() <= t <= times.max():
                raise ScenarioError(
                    f"{src}: wind.profile_time {time} is outside the file's times "
                    f"[{np.datetime_as_string(times.min(), 'm')}, "
                    f"{np.datetime_as_string(times.max(), 'm')}] UTC"
                )
        elif times.size == 1:
            t = times[0]
        else:
            raise ScenarioError(
                f"{src}: the file holds {times.size} times "
                f"({np.datetime_as_string(times.min(), 'm')} to "
                f"{np.datetime_as_string(times.max(), 'm')}): set wind.profile_time"
            )
        label = f" at {np.datetime_as_string(t, 'm')}Z"
        ds = ds.sel(time=t) if times.size == 1 or t in times else ds.interp(time=t)
    if "member" in ds.dims:
        n = ds.sizes["member"]
        if not 0 <= member < n:
            raise ScenarioError(f"wind.profile_member {member}: the file has {n} member(s)")
        ds = ds.isel(member=member)
        label += f", member {member} of {n}" if n > 1 else ""
    point = ds.interp(at)
    hh = point[height].values / ECMWF_G0 if height == "z" else point[height].values
    arrays = {
        "height": geometric_height(hh),
        "u": point["u"].values,
        "v": point["v"].values,
        "t": point["t"].values if "t" in point else None,
    }
    for k, a in arrays.items():
        if a is not None and not np.all(np.isfinite(a)):
            raise ScenarioError(f"{src}: missing values of {k} at the site")
    order = np.argsort(arrays["height"])
    pressure = point["level"].values.astype(float)
    thermo = arrays["t"] is not None
    return WindProfile(
        arrays["height"][order],
        arrays["u"][order].astype(float),
        arrays["v"][order].astype(float),
        arrays["t"][order].astype(float) if thermo else None,
        pressure[order] if thermo else None,
        source=(
            f"{p} (pressure levels, {pressure.size} levels, at {latitude:g} N {longitude:g} E"
            f"{label})"
        ),
    )
