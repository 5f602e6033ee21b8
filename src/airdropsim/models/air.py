"""The scenario's air as an :class:`~airdropsim.physics.environment.Environment`.

The only reader of the ``[atmosphere]`` and ``[wind]`` tables for the equations of
motion: the steady wind with its shear, the 1-cosine gust, the switch and the seeded
table of the Dryden turbulence, the vacuum flag and the ground elevation.

References
----------
MIL-F-8785C, sec. 3.7 (Dryden turbulence, shear, discrete gust); Van Loan (1978) for
the exact discretisation of the shaping filters (``physics/wind.py``).
"""

from __future__ import annotations

import math

import numpy as np

from airdropsim.models import layout as L
from airdropsim.models.params import pack_params
from airdropsim.models.weather import profile_table
from airdropsim.physics.atmosphere import isa_density
from airdropsim.physics.environment import Environment
from airdropsim.physics.wind import (
    dryden_parameters,
    dryden_series,
    gust_uvw_to_ground,
    pack_wind_params,
)
from airdropsim.physics.wind_profile import profile_wind
from airdropsim.scenario.schema import Scenario

__all__ = [
    "TURBULENCE_DT",
    "environment",
    "turbulence_settings",
    "turbulence_table",
    "wind_params",
]

#: Sample spacing of the turbulence table, s: a 5 Hz Nyquist frequency, 50 or more times
#: the Dryden break frequencies V / (2 pi L) ~ 0.005-0.1 Hz of a descent (the first-order
#: u spectrum keeps 99.8 % of its variance below 5 Hz at V / L = 0.1 /s, and the system's
#: own modes, the 1.5 Hz pendulum and the heave, lie below it); a C1 cubic spline between
#: the samples (``physics/turbulence_table.py``), and the integrator's steps end on them.
TURBULENCE_DT = 0.1


def wind_params(scenario: Scenario) -> np.ndarray:
    """Flat wind parameter vector read by the compiled wind evaluator.

    Steady wind with its shear profile, the 1-cos gust and the turbulence switch (the
    turbulence samples themselves are the table of :func:`turbulence_table`).  A wind
    profile file (``wind.profile``) replaces the steady wind: its speed is packed as 0
    and the profile's wind is added by ``physics.environment.wind_velocity``.
    """
    w = scenario.wind
    return pack_wind_params(
        speed=w.steady_speed,
        from_heading_deg=w.from_heading,
        shear_model=w.shear,
        shear_ref_height=w.reference_height,
        shear_alpha=w.shear_exponent,
        shear_z0=w.roughness_length,
        gust_amplitude=w.gust_amplitude,
        gust_start_time=w.gust_start,
        gust_duration=w.gust_duration,
        gust_direction=w.gust_direction,
        turbulence=w.turbulence != "none",
    )


def turbulence_settings(scenario: Scenario) -> dict[str, float | str]:
    """Height, airspeed and Dryden parameters the scenario's turbulence is built with.

    The MIL-F-8785C scales and intensities are taken at ``wind.turbulence_height``
    (0: the ejection altitude) and the frozen field is flown at
    ``wind.turbulence_airspeed`` (0: the steady descent rate there, the speed of the
    parachute through the air mass).
    """
    from airdropsim.models import pointmass

    w = scenario.wind
    height = w.turbulence_height if w.turbulence_height > 0 else scenario.deployment.altitude
    airspeed = w.turbulence_airspeed
    if airspeed <= 0:
        rho = (
            0.0
            if scenario.atmosphere.model == "vacuum"
            else float(isa_density(height + scenario.atmosphere.ground_elevation))
        )
        p = pack_params(scenario)
        airspeed = (
            math.sqrt(2.0 * p[L.P_M_TOTAL] * p[L.P_GRAVITY] / (rho * pointmass.drag_area(p)))
            if rho > 0
            else 10.0
        )
    out: dict[str, float | str] = {"height": height, "airspeed": airspeed}
    if w.turbulence != "none":
        names = ("sigma_u", "sigma_v", "sigma_w", "length_u", "length_v", "length_w")
        values = dryden_parameters(height, w.turbulence, w.w20 if w.w20 > 0 else None)
        out.update(dict(zip(names, values, strict=True)))
        out["severity"] = w.turbulence
    return out


def turbulence_table(
    scenario: Scenario, duration: float | None = None, dt: float = TURBULENCE_DT
) -> tuple[float, float, np.ndarray]:
    """The seeded Dryden turbulence table ``(t0, dt, table)`` of the scenario.

    ``wind.turbulence = "none"``: one zero row (never read: the switch is off).
    Otherwise the MIL-F-8785C Dryden gusts (``physics.wind.dryden_series``: exact
    discretisation, stationary start) at the height and airspeed of
    :func:`turbulence_settings`, drawn from
    ``numpy.random.default_rng(wind.turbulence_seed)`` (never a global seed), with u
    along the mean wind (along track +x in calm air), v to its right and w down, rotated
    into the ground frame; ``duration`` (default ``integrator.t_end``) plus 1 s is covered
    from t = 0, and the evaluator holds the last row beyond.  The same table acts at every
    body: the frozen field is correlated over its scale lengths (tens to hundreds of
    metres), far more than the 2 m between the UAV and the canopy.
    """
    w = scenario.wind
    if w.turbulence == "none":
        return 0.0, 1.0, np.zeros((1, 3))
    settings = turbulence_settings(scenario)
    length = float(scenario.integrator.t_end if duration is None else duration) + 1.0
    rng = np.random.default_rng(w.turbulence_seed)
    params = tuple(
        float(settings[k])
        for k in ("sigma_u", "sigma_v", "sigma_w", "length_u", "length_v", "length_w")
    )
    _, uvw = dryden_series(rng, length, dt, float(settings["airspeed"]), params)
    toward = _mean_wind_heading(scenario, float(settings["height"]))
    return 0.0, float(dt), np.ascontiguousarray(gust_uvw_to_ground(uvw, toward))


def _mean_wind_heading(scenario: Scenario, height: float) -> float:
    """Heading the mean wind blows toward at ``height``, deg clockwise from +x (0 calm).

    The steady wind's, or the profile's at that height when a profile replaces it (the
    turbulence u axis is along the mean wind, MIL-F-8785C sec. 3.7).
    """
    w = scenario.wind
    if w.profile:
        table, levels = profile_table(scenario)
        wx, _, wz = profile_wind(height, table, levels)
        return math.degrees(math.atan2(wz, wx)) if (wx or wz) else 0.0
    return (w.from_heading + 180.0) if w.speed > 0 else 0.0


def environment(scenario: Scenario, duration: float) -> Environment:
    """The scenario's air over ``duration`` seconds from t = 0 (turbulence table length).

    With ``wind.profile`` the profile (``models.weather.profile_table``, drawn under
    ``[wind.uncertainty]``) is packed with its levels only.
    """
    t0, dt, table = turbulence_table(scenario, duration)
    profile, levels = profile_table(scenario)
    atm = scenario.atmosphere
    return Environment(
        wind_params(scenario),
        1.0 if atm.model == "vacuum" else 0.0,
        float(atm.ground_elevation),
        float(t0),
        float(dt),
        table,
        np.ascontiguousarray(profile[: max(1, levels)]),
        float(levels),
    )
