"""The dispersion spec: random deviations on named scenario parameters, kept as data.

A ``[dispersion]`` table of the scenario maps dotted scenario keys to distributions::

    [dispersion]
    "deployment.horizontal_speed" = { dist = "normal", mean = "nominal", sd = 2.0 }
    "wind.speed" = "truncnormal(sd=0.5, lo=0, hi=60)"       # the same, written short
    "uav.inertia[1]" = "uniform(0.37, 0.40)"                 # one element of a tuple
    "parachute.stages[1].drag_area" = "normal(sd=0.2)"       # a field of one list table

Distributions (``mean`` is a number or ``"nominal"``, the deterministic scenario's value):

* ``normal(mean, sd)``: Gaussian; ``sd >= 0`` (0: always the mean);
* ``uniform(lo, hi)``: uniform on ``[lo, hi)``, ``lo < hi``;
* ``truncnormal(sd, lo, hi[, mean])``: Gaussian about ``mean`` (default ``"nominal"``)
  truncated to ``[lo, hi]``, ``lo < hi``; bounds are absolute values of the parameter;
* ``circnormal(sd[, mean])``: for an angle in degrees (a heading): Gaussian about ``mean``
  (default ``"nominal"``) wrapped onto the circle, drawn values in ``[-180, 180)``;
* ``independent()``: for an integer ``*_seed`` key only (``wind.turbulence_seed``):
  every sample gets a seed of its own, ``floor(u 2^53)`` of its variate ``u``, so each
  sample flies its own turbulence realisation (without it every sample meets the same
  gusts).  The reference spec has it.

The deterministic scenario stays the nominal case; the spec only says how samples
deviate from it.  A distribution about ``"nominal"`` follows the nominal value: a
``--set`` of a dispersed key moves the centre of its distribution.  A ``uniform`` or a
numeric ``mean`` replaces the nominal value entirely; :func:`nominal_notes` says so for
each such entry (the campaign and ``airdropsim example`` print it).  A file's
``[dispersion]`` table replaces the reference spec as a whole (``--set 'dispersion={}'``
removes every entry).  Keys must name a real-valued scenario
parameter (integers, switches and names cannot be dispersed); the ``[integrator]`` table
cannot be dispersed either (a batch shares one set of tolerances).  Every error is one
line (:class:`~airdropsim.scenario.errors.ScenarioError`, exit status 2 in the CLI).

Random draws (reproducible whatever the chunking, workers or scheduler)
    Sample ``k`` of a campaign with seed ``S`` draws from its own generator,
    ``numpy.random.default_rng(numpy.random.SeedSequence(entropy=S, spawn_key=(k,)))``,
    which is exactly the ``k``-th child of ``SeedSequence(S).spawn(...)``.  It takes one
    uniform variate per entry, in the order of the spec, and maps it through the entry's
    inverse cumulative distribution function (``scipy.special.ndtri`` for the normal
    ones).  One variate per entry makes the draws "common random numbers": changing the
    width of one entry moves only that entry's values, monotonically, and leaves the
    others untouched; appending an entry leaves the earlier ones untouched.  Reordering
    the entries changes the draws.

Applying a draw
    A sample is the nominal scenario with the drawn values written in, valid as any
    scenario (no attribute paths are set on live objects): a value that breaks a schema
    bound (a negative wind speed, a zero mass) or rule makes that sample an ``invalid
    draw`` with the schema's one-line message; the campaign records it and goes on.
    :func:`apply_draws` writes a draw into the scenario's dict for full validation; a
    campaign draws and checks a chunk of samples at once
    (:class:`airdropsim.scenario.sampling.ChunkSampler`), with the same draws, samples
    and messages.

The reference spec (:func:`reference_dispersion`; :data:`REFERENCE_DISPERSION` for the
calm reference wind) is an assumption of this project (the paper gives no numbers for
its "random deviations"); each entry says why.  It is built from the scenario's nominal
wind: a scenario (file or ``--set``) that gives no ``[dispersion]`` table gets the
reference spec of its own wind.
"""

from __future__ import annotations

import math
import re
from collections.abc import Collection
from typing import TYPE_CHECKING, Any, get_args

from pydantic import BaseModel, ValidationError

from airdropsim.scenario.distributions import (
    CircNormal,
    Distribution,
    Independent,
    Normal,
    TruncNormal,
    Uniform,
    _Dist,
)
from airdropsim.scenario.errors import ScenarioError

if TYPE_CHECKING:
    import numpy as np

__all__ = [
    "REFERENCE_DISPERSION",
    "CircNormal",
    "Distribution",
    "Independent",
    "Normal",
    "TruncNormal",
    "Uniform",
    "apply_draws",
    "check_spec",
    "draw_chunk",
    "draw_sample",
    "draws_of",
    "nominal_notes",
    "nominal_values",
    "parse_distribution",
    "reference_dispersion",
    "resolve_key",
    "sample_rng",
    "validate_dispersion",
]

#: Smallest uniform variate used (keeps the inverse CDF finite: about -8.3 sd).
_U_MIN = 2.0**-54


_KINDS: dict[str, type[_Dist]] = {
    "normal": Normal,
    "uniform": Uniform,
    "truncnormal": TruncNormal,
    "circnormal": CircNormal,
    "independent": Independent,
}
_POSITIONAL = {
    "normal": ("mean", "sd"),
    "uniform": ("lo", "hi"),
    "truncnormal": ("sd", "lo", "hi"),
    "circnormal": ("sd", "mean"),
    "independent": (),
}
_CHOICES = "normal, uniform, truncnormal, circnormal or independent"
_CALL = re.compile(r"^\s*([A-Za-z_]+)\s*\((.*)\)\s*$")
_NAME = r"[A-Za-z_][A-Za-z0-9_]*(\[(0|[1-9][0-9]*)\])?"  # no leading zeros: one key, one text
_KEY = re.compile(rf"^{_NAME}(\.{_NAME})*$")


def _parse_text(text: str) -> dict[str, Any]:
    """``"normal(nominal, 2)"`` or ``"truncnormal(sd=1, lo=0, hi=4)"`` -> a dict."""
    m = _CALL.match(text)
    if not m:
        raise ValueError(
            f"{text!r} is not a distribution: write normal(mean|nominal, sd), uniform(lo, hi), "
            "truncnormal(sd, lo, hi), circnormal(sd) or independent()"
        )
    kind = m.group(1).lower()
    if kind not in _KINDS:
        raise ValueError(f"unknown distribution {kind!r}; choose {_CHOICES}")
    out: dict[str, Any] = {"dist": kind}
    args = [a.strip() for a in m.group(2).split(",")] if m.group(2).strip() else []
    positional = list(_POSITIONAL[kind])
    seen_keyword = False
    for i, arg in enumerate(args):
        if not arg:
            raise ValueError(f"{text!r}: empty argument")
        if "=" in arg:
            name, raw = (s.strip() for s in arg.split("=", 1))
            seen_keyword = True
        else:
            if seen_keyword:
                raise ValueError(f"{text!r}: positional argument after a keyword")
            if i >= len(positional):
                raise ValueError(f"{text!r}: too many arguments for {kind}")
            name, raw = positional[i], arg
        if name in out:
            raise ValueError(f"{text!r}: {name} given twice")
        if raw.strip("\"'") == "nominal":
            out[name] = "nominal"
            continue
        try:
            out[name] = float(raw)
        except ValueError:
            raise ValueError(f"{text!r}: {name} = {raw!r} is not a number") from None
    return out


def _one_line(err: ValidationError) -> str:
    first = err.errors()[0]
    where = ".".join(str(p) for p in first["loc"] if not isinstance(p, int))
    kind = first["type"]
    msg = first["msg"].removeprefix("Value error, ")
    if kind == "extra_forbidden":
        msg = "unknown parameter of the distribution"
    elif kind == "missing":
        msg = "missing"
    elif kind == "finite_number":
        msg = "must be a finite number (NaN and inf are not allowed)"
    elif kind == "union_tag_invalid":
        msg = f"unknown distribution; choose {_CHOICES}"
        where = "dist"
    elif kind == "union_tag_not_found":
        msg = f"needs dist = one of {_CHOICES}"
        where = ""
    # the discriminated union puts the tag first in the location
    parts = where.split(".", 1)
    if parts[0] in _KINDS:
        where = parts[1] if len(parts) > 1 else ""
    if where in ("sd",) and kind == "greater_than_equal":
        msg = f"must be >= 0, got {first.get('input')!r}"
    return f"{where}: {msg}" if where else msg


def parse_distribution(value: Any) -> Normal | Uniform | TruncNormal | CircNormal | Independent:
    """A distribution from its table form, its text form, or an instance.

    Raises ``ValueError`` with a one-line message.
    """
    if isinstance(value, _Dist):
        return value  # type: ignore[return-value]
    if isinstance(value, str):
        value = _parse_text(value)
    if not isinstance(value, dict):
        raise ValueError(
            "expected a distribution: a table { dist = ..., ... } or text such as "
            "'normal(nominal, 1.0)'"
        )
    kind = value.get("dist")
    cls = _KINDS.get(kind) if isinstance(kind, str) else None
    if cls is None:
        raise ValueError(
            f"dist: unknown distribution {kind!r}; choose {_CHOICES}"
            if kind is not None
            else f"needs dist = one of {_CHOICES}"
        )
    for k, v in value.items():
        if isinstance(v, float) and not math.isfinite(v):
            raise ValueError(f"{k}: must be a finite number (NaN and inf are not allowed)")
    try:
        return cls.model_validate(value)  # type: ignore[return-value]
    except ValidationError as err:
        raise ValueError(_one_line(err)) from None


# ----------------------------------------------------------------------------- keys
def _split_key(key: str) -> tuple[list[str | int], int | None]:
    """``(steps, index)`` of a dotted key: field names, each list element an int after
    its list's name (``parachute.stages[1].drag_area`` -> ``["parachute", "stages", 1,
    "drag_area"]``), and the element of a tuple-valued last field (or None)."""
    if not isinstance(key, str) or not _KEY.match(key):
        raise ValueError(
            f"{key!r}: not a dotted scenario key (e.g. deployment.pitch, uav.inertia[1] or "
            "parachute.stages[1].drag_area)"
        )
    steps: list[str | int] = []
    for word in key.split("."):
        name, _, raw = word.partition("[")
        steps.append(name)
        if raw:
            steps.append(int(raw[:-1]))
    index = steps.pop() if isinstance(steps[-1], int) else None
    return steps, index


def _path_text(steps: list[str | int]) -> str:
    """The dotted text of ``steps`` (:func:`_split_key`'s), list elements as ``[i]``."""
    return "".join(f"[{s}]" if isinstance(s, int) else f".{s}" for s in steps).lstrip(".")


def _holds_tables(owner: Any, name: Any, node: Any) -> bool:
    """Whether ``node``, field ``name`` of table ``owner``, is a list of tables."""
    if not isinstance(node, list | tuple):
        return False
    if node:
        return isinstance(node[0], BaseModel | dict)
    if not isinstance(owner, BaseModel):
        return False
    args = get_args(type(owner).model_fields[name].annotation)
    return any(isinstance(a, type) and issubclass(a, BaseModel) for a in args)


def resolve_key(root: Any, key: str, *, seed: bool = False) -> float:
    """The nominal value of dotted ``key`` in ``root`` (a scenario or its validated fields).

    ``root`` is a :class:`~airdropsim.scenario.schema.Scenario`, or the dict of already
    validated fields a validator sees.  Raises ``ValueError`` (one line) for a key that
    does not name a real-valued parameter (with ``seed``: an integer ``*_seed`` one).
    """
    parts, index = _split_key(key)
    if parts[0] in ("integrator", "dispersion", "name"):
        what = "[integrator] settings are shared by a batch" if parts[0] == "integrator" else ""
        raise ValueError(f"{key}: cannot be dispersed{' (' + what + ')' if what else ''}")
    node: Any = root
    owner: Any = None  # the table ``node`` was read from (a list of tables' owner)
    for i, part in enumerate(parts):
        here = _path_text(parts[: i + 1])
        if isinstance(part, int):
            if not isinstance(node, list | tuple):
                owner_text = _path_text(parts[:i])
                raise ValueError(f"{key}: {owner_text} is not a list, it takes no [index]")
            if part >= len(node):
                raise ValueError(
                    f"{key}: index {part} out of range ({_path_text(parts[:i])} has {len(node)})"
                )
            node = node[part]
            if not isinstance(node, BaseModel | dict):
                raise ValueError(f"{key}: {here} is a value, not a table")
        elif isinstance(node, dict | BaseModel):
            names = node if isinstance(node, dict) else type(node).model_fields
            if part not in names:
                raise ValueError(
                    f"{key}: unknown dispersed key ({here} is not in the scenario; see "
                    "'airdropsim example')"
                )
            owner = node
            node = node[part] if isinstance(node, dict) else getattr(node, part)
        elif _holds_tables(owner, parts[i - 1], node):
            raise ValueError(
                f"{key}: {_path_text(parts[:i])} is a list of tables; name one, e.g. "
                f"{_path_text(parts[:i])}[0].{part}"
            )
        else:
            raise ValueError(f"{key}: {_path_text(parts[:i])} is a value, not a table")
    if isinstance(node, BaseModel | dict):
        raise ValueError(f"{key}: is a table, not a parameter")
    if index is not None:
        if not isinstance(node, tuple | list):
            raise ValueError(f"{key}: {_path_text(parts)} is not a list, it takes no [index]")
        if index >= len(node):
            raise ValueError(f"{key}: index {index} out of range (length {len(node)})")
        node = node[index]
        if isinstance(node, BaseModel | dict):
            raise ValueError(f"{key}: is a table, not a parameter")
    elif isinstance(node, tuple | list):
        raise ValueError(f"{key}: is a list; disperse one element, e.g. {key}[0]")
    is_seed = isinstance(node, int) and not isinstance(node, bool) and parts[-1].endswith("seed")
    if seed:
        if not is_seed:
            raise ValueError(
                f"{key}: independent() gives every sample its own seed; it takes an integer "
                f"*_seed key (got {node!r})"
            )
        return float(node)
    if isinstance(node, bool) or not isinstance(node, float):
        hint = "; a seed takes independent()" if is_seed else ""
        raise ValueError(
            f"{key}: only real-valued parameters can be dispersed (got {node!r}){hint}"
        )
    return float(node)


def _unit(root: Any, key: str) -> str | None:
    """The unit of the (resolvable) dotted ``key``, from its schema field."""
    parts, _ = _split_key(key)
    node = root
    for part in parts[:-1]:
        if isinstance(part, int) or isinstance(node, dict):
            node = node[part]
        else:
            node = getattr(node, part)
    field = type(node).model_fields.get(parts[-1]) if isinstance(node, BaseModel) else None
    extra = field.json_schema_extra if field is not None else None
    return extra.get("unit") if isinstance(extra, dict) else None


def validate_dispersion(
    value: Any, fields: dict[str, Any] | None, tables: Collection[str] = ()
) -> dict[str, Any]:
    """Validate a ``[dispersion]`` table (the ``Scenario`` field validator calls this).

    ``fields`` are the scenario's already validated fields (``None``: keys unchecked).
    ``tables`` are the names of the scenario's fields: a key in one of them that is not
    in ``fields`` failed its own validation, which reports it, so its dispersion entry is
    not checked (no cascade of a second error).  Returns ``{key: distribution}`` in the
    given order.
    """
    if not isinstance(value, dict):
        raise ValueError("must be a table of dotted.key = distribution entries")
    out: dict[str, Any] = {}
    for key, spec in value.items():
        try:
            dist = parse_distribution(spec)
        except ValueError as err:
            raise ValueError(f"{key}: {err}") from None
        if fields is not None:
            head = _split_key(key)[0][0]
            if head not in tables or head in fields:
                resolve_key(fields, key, seed=isinstance(dist, Independent))
                if isinstance(dist, CircNormal) and _unit(fields, key) != "deg":
                    raise ValueError(f"{key}: circnormal() takes an angle in degrees")
        out[key] = dist
    return out


def check_spec(scenario: Any) -> None:
    """Checks that need the nominal values, made when a campaign starts.

    A truncated normal whose ``[lo, hi]`` holds no probability about the nominal (or,
    with ``sd = 0``, excludes it) cannot be sampled.  This is not part of the scenario's
    validation, so that changing a nominal value (``--set wind.speed=6``) never makes a
    deterministic scenario invalid.  Raises ``ScenarioError`` (one line).
    """
    for key, dist in scenario.dispersion.items():
        if isinstance(dist, TruncNormal):
            try:
                dist.check_mass(resolve_key(scenario, key))
            except ValueError as err:
                raise ScenarioError(f"dispersion: {key}: {err}") from None


# ----------------------------------------------------------------------------- draws
def sample_rng(seed: int, index: int) -> np.random.Generator:
    """Generator of sample ``index``: child ``index`` of ``SeedSequence(seed)``.

    ``SeedSequence(entropy=seed, spawn_key=(index,))`` is what
    ``SeedSequence(seed).spawn(n)[index]`` returns, for any ``n > index``.  (numpy is
    imported here, on first use, so that loading a scenario does not import it.)
    """
    import numpy as np

    if seed < 0 or index < 0:
        raise ValueError("seed and sample index must be non-negative")
    return np.random.default_rng(np.random.SeedSequence(entropy=int(seed), spawn_key=(int(index),)))


def nominal_values(scenario: Any) -> dict[str, float]:
    """The nominal value of every dispersed key of ``scenario``."""
    return {
        key: resolve_key(scenario, key, seed=isinstance(dist, Independent))
        for key, dist in scenario.dispersion.items()
    }


def draw_chunk(
    spec: dict[str, Any], nominal: dict[str, float], seed: int, indices: Any
) -> np.ndarray:
    """The values of samples ``indices``: row ``i`` holds sample ``indices[i]``'s draws.

    Each sample takes one uniform per entry from its own generator (:func:`sample_rng`),
    in the order of the spec; each entry's column goes through its inverse CDF at once.
    Returns a float array (len(indices), len(spec)); an ``independent()`` seed is a
    whole number below 2**53, exact in float64 (:func:`draws_of` makes it an int).
    """
    import numpy as np

    u = np.empty((len(indices), len(spec)))
    for i, k in enumerate(indices):
        u[i] = sample_rng(seed, k).random(len(spec))
    u = np.maximum(u, _U_MIN)
    out = np.empty_like(u)
    for j, (key, dist) in enumerate(spec.items()):
        out[:, j] = dist.ppf(u[:, j], nominal[key])
    return out


def draws_of(spec: dict[str, Any], row: Any) -> dict[str, float]:
    """One sample's row of :func:`draw_chunk` as ``{key: value}`` (an int for a seed)."""
    return {
        key: int(v) if isinstance(dist, Independent) else float(v)
        for (key, dist), v in zip(spec.items(), row, strict=True)
    }


def draw_sample(
    spec: dict[str, Any], nominal: dict[str, float], seed: int, index: int
) -> dict[str, float]:
    """The values of sample ``index``: one uniform per entry, through its inverse CDF."""
    return draws_of(spec, draw_chunk(spec, nominal, seed, [index])[0])


def apply_draws(data: dict[str, Any], draws: dict[str, float]) -> dict[str, Any]:
    """A copy of the scenario dict ``data`` with the drawn values written in.

    Only the tables on the drawn keys' paths are copied (``data`` is never modified).
    The caller validates the result (``load.validate_sample``); a bound it breaks makes
    the sample an invalid draw.
    """
    out = dict(data)
    copied: set[tuple[str, ...]] = set()
    for key, value in draws.items():
        parts, index = _split_key(key)
        node = out
        for i, part in enumerate(parts[:-1]):
            path = tuple(parts[: i + 1])
            if path not in copied:  # a table (dict) or a list of tables
                child = node[part]
                node[part] = list(child) if isinstance(child, list | tuple) else dict(child)
                copied.add(path)
            node = node[part]
        if index is None:
            node[parts[-1]] = value
        else:
            seq = list(node[parts[-1]])
            seq[index] = value
            node[parts[-1]] = seq
    return out


# ----------------------------------------------------------------- the reference spec
#: The reference dispersion (assumed values; the paper gives none).  One sigma each:
#:
#: * carrier speed hold 2 m/s (a small carrier's airspeed control, gusts);
#: * ejection (compressed-air) speed 1 m/s of the nominal 10 m/s, and 0.5 m/s of
#:   sideways ejection from carrier sideslip;
#: * ejection attitude 3 deg in pitch and yaw, 5 deg in roll (tube alignment, carrier
#:   attitude at the command);
#: * canopy drag coefficient 0.04 (about 5 %, the scatter of small canopies' C_D0 between
#:   packs and tests);
#: * UAV mass 0.1 kg (payload and battery), canopy mass 0.01 kg;
#: * release-mechanism delay 0.05 s about its 0.2 s nominal, within 0.1-0.4 s (servo
#:   hook timing and the detection latency, see ``release.mechanism_delay``);
#: * steady wind: 0.5 m/s about the nominal speed, truncated to the schema's [0, 60] m/s;
#:   about the calm reference a half-normal (calm air, Beaufort 0-1: the paper's
#:   windless setting with a residual), from any direction: a calm nominal wind has no
#:   direction to centre on, so ``uniform(-180, 180)`` replaces the nominal heading.
#:   A nominal wind of speed U > 0 has a direction: the heading is then drawn about the
#:   nominal heading, ``circnormal(sd = atan(0.5 m/s / U))``, the direction error of
#:   the same 0.5 m/s wind uncertainty taken across the wind (5.7 deg at 5 m/s, 2.9 deg
#:   at 10 m/s; :data:`WIND_SPEED_SD`).
#:   The dispersion is wind-dominated: the UAV drifts with the air under the canopy and
#:   during its fall (with ``release.velocity_frame = "ground"`` a crosswind above
#:   ~1 m/s also keeps the cross-track speed criterion from ever holding);
#: * the turbulence realisation: a seed of its own per sample (no effect while
#:   ``wind.turbulence = "none"``, the reference).
REFERENCE_DISPERSION: dict[str, Normal | Uniform | TruncNormal | Independent] = {
    "deployment.horizontal_speed": Normal(sd=2.0),
    "deployment.descent_rate": Normal(sd=1.0),
    "deployment.cross_track_speed": Normal(sd=0.5),
    "deployment.pitch": Normal(sd=3.0),
    "deployment.yaw": Normal(sd=3.0),
    "deployment.roll": Normal(sd=5.0),
    "parachute.drag_coefficient": Normal(sd=0.04),
    "uav.mass": Normal(sd=0.1),
    "parachute.mass": Normal(sd=0.01),
    "release.mechanism_delay": TruncNormal(sd=0.05, lo=0.1, hi=0.4),
    "wind.speed": TruncNormal(sd=0.5, lo=0.0, hi=60.0),
    "wind.from_heading": Uniform(lo=-180.0, hi=180.0),
    "wind.turbulence_seed": Independent(),
}


#: One-sigma uncertainty of the nominal wind speed in the reference spec, m/s.
WIND_SPEED_SD = 0.5


def reference_dispersion(wind_speed: float = 0.0) -> dict[str, Any]:
    """The reference spec for a nominal wind of ``wind_speed`` (m/s).

    A calm wind (0 m/s) gives :data:`REFERENCE_DISPERSION` (the heading uniform over the
    circle); a wind of speed ``U > 0`` draws its heading about the nominal heading with
    sd ``atan(WIND_SPEED_SD / U)`` (module comment above :data:`REFERENCE_DISPERSION`).
    """
    spec = dict(REFERENCE_DISPERSION)
    if wind_speed > 0.0:
        sd = math.degrees(math.atan(WIND_SPEED_SD / wind_speed))
        spec["wind.from_heading"] = CircNormal(sd=round(sd, 6))
    return spec


#: Why an entry of the reference spec replaces its nominal value (printed with it).
_REPLACES_WHY = {
    "wind.from_heading": "a calm nominal wind has no direction to centre on; with a "
    "nominal wind.speed > 0 the reference spec draws the heading about wind.from_heading",
}


def nominal_notes(scenario: Any) -> list[str]:
    """One line for each dispersed key whose distribution replaces the nominal value.

    A ``uniform(lo, hi)`` or a distribution with a numeric ``mean`` ignores the
    scenario's value of its key: a ``--set`` of that key does not move the samples.  The
    line says so, e.g. ``wind.from_heading = 90: uniform(-180.0, 180.0) replaces the
    nominal value entirely (...)``.  The campaign summary and ``airdropsim example``
    print these lines.
    """
    notes = []
    for key, dist in scenario.dispersion.items():
        if isinstance(dist, Independent):
            continue
        if isinstance(dist, Uniform) or getattr(dist, "mean", "nominal") != "nominal":
            why = _REPLACES_WHY.get(key) if dist == REFERENCE_DISPERSION.get(key) else None
            notes.append(
                f"{key} = {resolve_key(scenario, key):g}: {dist.to_text()} replaces the "
                f"nominal value entirely" + (f" ({why})" if why else "")
            )
    return notes
