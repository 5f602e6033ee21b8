"""Wind models: steady wind, shear profiles, Dryden turbulence and discrete gusts.

Frame and units
---------------
Ground frame: ``x`` along the carrier's track, ``y`` up, ``z = x cross y`` cross-track
(to the right of the track).  A *heading* is an angle in degrees measured clockwise from
``+x`` as seen from above, so 90 deg points to ``+z``.  SI units throughout (m, s, m/s);
the MIL-F-8785C formulas, written in feet, are converted internally.

Contents
--------
* :func:`steady_wind_vector` -- a uniform wind given by speed and meteorological
  "from" heading;
* :func:`shear_factor_power`, :func:`shear_factor_log` -- height profiles of the mean
  wind, as a factor applied to the wind at a reference height;
* :func:`dryden_parameters`, :func:`dryden_series`, :func:`gust_uvw_to_ground` --
  MIL-F-8785C Dryden turbulence (written in :mod:`airdropsim.physics.dryden`, exported
  here with the rest of the wind);
* :func:`one_minus_cosine_gust` -- the discrete "1 - cosine" gust;
* :func:`wind_components`, :func:`pack_wind_params` -- the compiled evaluator used
  inside the integration loop (its scalars; :func:`wind_into` writes them into a given
  array, :func:`wind_at` returns a new one) and the packing of its flat parameter array;
* :func:`wind_acceleration_into` -- the acceleration of the air that
  :func:`wind_components` describes (its material derivative), for the apparent-mass
  reaction (:func:`wind_acceleration_at`: as a new array).

References
----------
MIL-F-8785C, *Military Specification: Flying Qualities of Piloted Airplanes*, US DoD,
5 November 1980, sec. 3.7 (atmospheric disturbances).
MIL-HDBK-1797, *Flying Qualities of Piloted Aircraft*, US DoD, 1997.
Hoblit, F. M., *Gust Loads on Aircraft: Concepts and Applications*, AIAA, 1988.
Van Loan, C. F., "Computing integrals involving the matrix exponential", IEEE Trans.
Automatic Control 23(3), 395-404, 1978.
Berndt, J. S. et al., JSBSim flight dynamics model, ``FGWinds`` (the 1000-2000 ft blend).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from airdropsim.physics.dryden import (
    FT,
    SEVERITIES,
    W20_KNOTS,
    dryden_parameters,
    dryden_series,
    gust_uvw_to_ground,
)
from airdropsim.physics.layout import Layout
from airdropsim.physics.turbulence_table import table_rate, table_value

__all__ = [
    "ALPHA_DEFAULT",
    "Z0_TERMINAL_M",
    "Z0_OTHER_M",
    "H_REF_MILSPEC_M",
    "H_REF_ANEMOMETER_M",
    "SEVERITIES",
    "W20_KNOTS",
    "SHEAR_NONE",
    "SHEAR_POWER",
    "SHEAR_LOG",
    "W_SPEED",
    "W_FROM_HEADING",
    "W_SHEAR_MODEL",
    "W_SHEAR_REF_HEIGHT",
    "W_SHEAR_ALPHA",
    "W_SHEAR_Z0",
    "W_GUST_AMPLITUDE",
    "W_GUST_START_TIME",
    "W_GUST_DURATION",
    "W_GUST_DIR_X",
    "W_GUST_DIR_Y",
    "W_GUST_DIR_Z",
    "W_TURB_ON",
    "N_WIND_PARAMS",
    "steady_wind_vector",
    "shear_factor_power",
    "shear_factor_log",
    "dryden_parameters",
    "dryden_series",
    "gust_uvw_to_ground",
    "one_minus_cosine_gust",
    "pack_wind_params",
    "wind_at",
    "wind_components",
    "wind_into",
    "wind_acceleration_at",
    "wind_acceleration_into",
]


#: Power-law shear exponent for neutral stability over open terrain (1/7).
ALPHA_DEFAULT = 1.0 / 7.0
#: MIL-F-8785C log-law roughness length for Category C (terminal) phases: 0.15 ft, in m.
Z0_TERMINAL_M = 0.15 * FT
#: MIL-F-8785C log-law roughness length for all other flight phases: 2.0 ft, in m.
Z0_OTHER_M = 2.0 * FT
#: MIL-F-8785C reference height of the wind speed W20: 20 ft, in m.
H_REF_MILSPEC_M = 20.0 * FT
#: Standard meteorological anemometer height (WMO), m.
H_REF_ANEMOMETER_M = 10.0

#: Allowed turbulence severities, mildest first.

# Shear model codes stored in ``wind_params[W_SHEAR_MODEL]``.
SHEAR_NONE = 0
SHEAR_POWER = 1
SHEAR_LOG = 2
_SHEAR_CODES = {"none": SHEAR_NONE, "power": SHEAR_POWER, "log": SHEAR_LOG}

# Layout of the flat ``wind_params`` array read by :func:`wind_at`.
WIND_PARAMS = Layout()
W_SPEED = WIND_PARAMS.add("speed")  # reference wind speed at the shear reference height, m/s
W_FROM_HEADING = WIND_PARAMS.add(
    "from_heading"
)  # direction the wind comes from, deg clockwise from +x (seen from above)
W_SHEAR_MODEL = WIND_PARAMS.add("shear_model")  # SHEAR_NONE (0), SHEAR_POWER (1) or SHEAR_LOG (2)
W_SHEAR_REF_HEIGHT = WIND_PARAMS.add(
    "shear_ref_height"
)  # height above ground at which W_SPEED applies, m
W_SHEAR_ALPHA = WIND_PARAMS.add("shear_alpha")  # power-law exponent, -
W_SHEAR_Z0 = WIND_PARAMS.add("shear_z0")  # log-law roughness length, m
W_GUST_AMPLITUDE = WIND_PARAMS.add("gust_amplitude")  # peak speed of the discrete gust, m/s
W_GUST_START_TIME = WIND_PARAMS.add(
    "gust_start_time"
)  # simulation time at which the gust starts, s
W_GUST_DURATION = WIND_PARAMS.add(
    "gust_duration"
)  # total duration of the gust (rise + fall), s; 0 disables it
W_GUST_DIR_X = WIND_PARAMS.add("gust_dir_x")  # unit vector of the gust velocity, ground frame
W_GUST_DIR_Y = WIND_PARAMS.add("gust_dir_y")
W_GUST_DIR_Z = WIND_PARAMS.add("gust_dir_z")
W_TURB_ON = WIND_PARAMS.add("turb_on")  # 1.0 adds the interpolated turbulence table, 0.0 ignores it
N_WIND_PARAMS = WIND_PARAMS.size


# --------------------------------------------------------------------------- steady wind


@numba.njit(cache=True)
def _steady_components(speed, from_heading_deg):
    """Ground-frame (x, z) components of a wind of ``speed`` coming from the heading."""
    heading = math.radians(from_heading_deg)
    return -speed * math.cos(heading), -speed * math.sin(heading)


@numba.njit(cache=True)
def steady_wind_vector(speed, from_heading_deg):
    """Horizontal steady wind as a ground-frame velocity vector.

    Parameters
    ----------
    speed : float
        Wind speed, m/s.
    from_heading_deg : float
        Meteorological direction: where the wind comes *from*, in degrees clockwise from
        the track ``+x`` as seen from above (toward ``+z``).  0 is a headwind (blowing
        toward ``-x``), 180 a tailwind, 90 a wind from ``+z`` blowing toward ``-z``.

    Returns
    -------
    numpy.ndarray
        Shape (3,), the air velocity in the ground frame, m/s (``y`` component zero).

    References
    ----------
    WMO, *Guide to Instruments and Methods of Observation* (WMO-No. 8): the wind
    direction is the direction from which the wind blows.
    """
    wx, wz = _steady_components(speed, from_heading_deg)
    return np.array([wx, 0.0, wz])


# --------------------------------------------------------------------------------- shear


@numba.njit(cache=True)
def shear_factor_power(h_agl, h_ref, alpha=ALPHA_DEFAULT):
    """Power-law wind profile factor ``(h / h_ref) ** alpha``.

    Parameters
    ----------
    h_agl : float
        Height above ground level, m.  At or below the ground the factor is 0.
    h_ref : float
        Reference height at which the wind is known, m (> 0).
    alpha : float, optional
        Shear exponent, -.  Default 1/7 (neutral stability, open terrain); typical range
        0.10 (open water) to 0.40 (city centre).

    Returns
    -------
    float
        Ratio of the wind speed at ``h_agl`` to the wind speed at ``h_ref``.

    References
    ----------
    Patel, M. R., *Wind and Solar Power Systems*, CRC Press, Table 4-3;
    docs/references.md §7.
    """
    if h_agl <= 0.0:
        return 0.0
    return (h_agl / h_ref) ** alpha


@numba.njit(cache=True)
def shear_factor_log(h_agl, h_ref, z0=Z0_TERMINAL_M):
    """Logarithmic wind profile factor ``ln(h / z0) / ln(h_ref / z0)`` (MIL-F-8785C).

    Parameters
    ----------
    h_agl : float
        Height above ground level, m.  At or below ``z0`` the factor is 0.
    h_ref : float
        Reference height at which the wind is known, m (> ``z0``).  MIL-F-8785C uses
        20 ft (``H_REF_MILSPEC_M`` = 6.096 m).
    z0 : float, optional
        Surface roughness length, m.  Default 0.15 ft = 0.0457 m (``Z0_TERMINAL_M``,
        Category C terminal phases, the near-ground part of a descent); 2.0 ft = 0.610 m
        (``Z0_OTHER_M``) for other phases.

    Returns
    -------
    float
        Ratio of the wind speed at ``h_agl`` to the wind speed at ``h_ref``.

    Notes
    -----
    The log law describes the surface layer (up to roughly 300 m); far above ``h_ref``
    it keeps growing slowly, so the reference height should be chosen near the heights
    of interest.

    References
    ----------
    MIL-F-8785C, sec. 3.7 (wind shear), ``u(h) = W20 ln(h/z0) / ln(20/z0)`` with h, z0
    in ft; docs/references.md §7.
    """
    if h_agl <= z0:
        return 0.0
    return math.log(h_agl / z0) / math.log(h_ref / z0)


@numba.njit(cache=True)
def _shear_factor(h_agl, model, h_ref, alpha, z0):
    """Shear factor for a model code (SHEAR_NONE / SHEAR_POWER / SHEAR_LOG)."""
    if model == SHEAR_POWER:
        return shear_factor_power(h_agl, h_ref, alpha)
    if model == SHEAR_LOG:
        return shear_factor_log(h_agl, h_ref, z0)
    return 1.0


# ------------------------------------------------------------------------ discrete gust


@numba.njit(cache=True)
def one_minus_cosine_gust(x, amplitude, length):
    """Discrete "1 - cosine" gust ramp.

    Parameters
    ----------
    x : float
        Distance (or time) since the gust onset, m (or s).
    amplitude : float
        Gust amplitude v_m, m/s.
    length : float
        Build-up length d_m over which the gust reaches its amplitude, same unit as ``x``.
        A non-positive length gives a step.

    Returns
    -------
    float
        0 for ``x < 0``, ``(v_m/2)(1 - cos(pi x / d_m))`` for ``0 <= x <= d_m`` and
        ``v_m`` for ``x > d_m``, m/s.

    References
    ----------
    MIL-F-8785C, sec. 3.7 (discrete gust model); MathWorks Aerospace Blockset,
    "Discrete Wind Gust Model"; docs/references.md §6.
    """
    if x < 0.0:
        return 0.0
    if x >= length:
        return amplitude
    return 0.5 * amplitude * (1.0 - math.cos(math.pi * x / length))


@numba.njit(cache=True)
def _gust_pulse(tau, amplitude, duration):
    """Full 1-cosine pulse: rises to ``amplitude`` at duration/2, back to 0 at duration."""
    if duration <= 0.0 or tau < 0.0 or tau > duration:
        return 0.0
    return one_minus_cosine_gust(min(tau, duration - tau), amplitude, 0.5 * duration)


# ---------------------------------------------------------------- compiled evaluator


def pack_wind_params(
    *,
    speed=0.0,
    from_heading_deg=0.0,
    shear_model="none",
    shear_ref_height=None,
    shear_alpha=ALPHA_DEFAULT,
    shear_z0=Z0_TERMINAL_M,
    gust_amplitude=0.0,
    gust_start_time=0.0,
    gust_duration=0.0,
    gust_direction=(1.0, 0.0, 0.0),
    turbulence=False,
):
    """Pack wind settings into the flat float64 array read by :func:`wind_at`.

    Parameters
    ----------
    speed : float
        Mean wind speed at ``shear_ref_height``, m/s (>= 0).
    from_heading_deg : float
        Direction the wind comes from, degrees clockwise from ``+x`` seen from above.
    shear_model : {"none", "power", "log"} or {0, 1, 2}
        Height profile of the mean wind.
    shear_ref_height : float, optional
        Height above ground at which ``speed`` applies, m.  Default: 6.096 m (20 ft,
        MIL-F-8785C) for the log law, 10 m (anemometer height) otherwise.
    shear_alpha : float
        Power-law exponent, - (default 1/7).
    shear_z0 : float
        Log-law roughness length, m (default 0.15 ft = 0.0457 m).
    gust_amplitude : float
        Peak speed of the discrete gust, m/s.
    gust_start_time : float
        Simulation time at which the gust starts, s.
    gust_duration : float
        Total duration of the 1-cosine gust pulse, s; it peaks at half this time and
        is zero afterwards.  0 disables the gust.
    gust_direction : sequence of 3 floats
        Ground-frame direction of the gust velocity; normalised here.
    turbulence : bool
        Whether :func:`wind_at` adds the interpolated turbulence table.

    Returns
    -------
    numpy.ndarray
        Shape (N_WIND_PARAMS,), float64, laid out as the ``W_*`` index constants.

    Raises
    ------
    ValueError
        For an unknown shear model or non-physical values.
    """
    model = _shear_code(shear_model)
    if shear_ref_height is None:
        shear_ref_height = H_REF_MILSPEC_M if model == SHEAR_LOG else H_REF_ANEMOMETER_M
    direction = np.asarray(gust_direction, dtype=float).reshape(3)
    norm = float(np.linalg.norm(direction))
    if speed < 0.0 or gust_duration < 0.0 or shear_alpha < 0.0:
        raise ValueError("speed, gust_duration and shear_alpha must be non-negative")
    if shear_z0 <= 0.0 or shear_ref_height <= shear_z0:
        raise ValueError("need 0 < shear_z0 < shear_ref_height")
    if norm == 0.0:
        raise ValueError("gust_direction must be a non-zero vector")
    params = np.zeros(N_WIND_PARAMS)
    params[W_SPEED] = speed
    params[W_FROM_HEADING] = from_heading_deg
    params[W_SHEAR_MODEL] = model
    params[W_SHEAR_REF_HEIGHT] = shear_ref_height
    params[W_SHEAR_ALPHA] = shear_alpha
    params[W_SHEAR_Z0] = shear_z0
    params[W_GUST_AMPLITUDE] = gust_amplitude
    params[W_GUST_START_TIME] = gust_start_time
    params[W_GUST_DURATION] = gust_duration
    params[W_GUST_DIR_X : W_GUST_DIR_Z + 1] = direction / norm
    params[W_TURB_ON] = 1.0 if turbulence else 0.0
    return params


def _shear_code(shear_model):
    """Integer shear-model code from a name or a code."""
    if isinstance(shear_model, str) and shear_model.strip().lower() in _SHEAR_CODES:
        return _SHEAR_CODES[shear_model.strip().lower()]
    if not isinstance(shear_model, str) and shear_model in _SHEAR_CODES.values():
        return int(shear_model)
    raise ValueError(f"unknown shear model {shear_model!r}; allowed: {', '.join(_SHEAR_CODES)}")


@numba.njit(cache=True, nogil=True)
def wind_at(t, height_agl, wind_params, turb_t0, turb_dt, turb_table):
    """:func:`wind_components` as a new (3,) array, m/s (for callers outside the
    integrator's hot path)."""
    out = np.empty(3)
    wind_into(t, height_agl, wind_params, turb_t0, turb_dt, turb_table, out)
    return out


@numba.njit(cache=True, nogil=True)
def wind_into(t, height_agl, wind_params, turb_t0, turb_dt, turb_table, out):
    """:func:`wind_components` written into ``out`` (3,), m/s: no allocation."""
    x, y, z = wind_components(t, height_agl, wind_params, turb_t0, turb_dt, turb_table)
    out[0] = x
    out[1] = y
    out[2] = z


@numba.njit(cache=True, nogil=True)
def wind_components(t, height_agl, wind_params, turb_t0, turb_dt, turb_table):
    """Ground-frame wind velocity at time ``t`` and height ``height_agl``.

    Sum of the sheared steady wind, the discrete 1-cosine gust pulse and, when
    ``wind_params[W_TURB_ON]`` is non-zero, the turbulence table interpolated in time
    (a C1 cubic spline through its samples, ``physics/turbulence_table.py``).

    Parameters
    ----------
    t : float
        Simulation time, s.
    height_agl : float
        Height above ground level, m (used by the shear profile).
    wind_params : numpy.ndarray
        Flat float64 array from :func:`pack_wind_params` (layout: ``W_*`` constants).
    turb_t0 : float
        Time of the first turbulence sample, s.
    turb_dt : float
        Turbulence sample spacing, s (> 0 unless the table has a single row).
    turb_table : numpy.ndarray
        Shape (n, 3), ground-frame gust velocities at ``turb_t0 + k turb_dt``, m/s; held
        at the end values outside the table.  Pass ``np.zeros((1, 3))`` when off.

    Returns
    -------
    tuple of float
        ``(x, y, z)``: wind (air) velocity in the ground frame, m/s.

    References
    ----------
    MIL-F-8785C, sec. 3.7 (mean wind, shear, turbulence and discrete gust combined by
    superposition); FAR/CS 25.341 for the full 1-cosine pulse shape.
    """
    p = wind_params
    wx, wz = _steady_components(p[W_SPEED], p[W_FROM_HEADING])
    factor = _shear_factor(
        height_agl, int(p[W_SHEAR_MODEL]), p[W_SHEAR_REF_HEIGHT], p[W_SHEAR_ALPHA], p[W_SHEAR_Z0]
    )
    gust = _gust_pulse(t - p[W_GUST_START_TIME], p[W_GUST_AMPLITUDE], p[W_GUST_DURATION])
    x = factor * wx + gust * p[W_GUST_DIR_X]
    y = gust * p[W_GUST_DIR_Y]
    z = factor * wz + gust * p[W_GUST_DIR_Z]
    if p[W_TURB_ON] != 0.0:
        tx, ty, tz = table_value(t, turb_t0, turb_dt, turb_table)
        x += tx
        y += ty
        z += tz
    return x, y, z


@numba.njit(cache=True, nogil=True)
def wind_acceleration_at(t, height_agl, wind_params, turb_t0, turb_dt, turb_table):
    """:func:`wind_acceleration_into` as a new (3,) array, m/s^2."""
    out = np.empty(3)
    wind_acceleration_into(t, height_agl, wind_params, turb_t0, turb_dt, turb_table, out)
    return out


@numba.njit(cache=True, nogil=True)
def wind_acceleration_into(t, height_agl, wind_params, turb_t0, turb_dt, turb_table, out):
    """Ground-frame acceleration of the air at time ``t`` and height ``height_agl``.

    The material derivative ``Dw/Dt = dw/dt + (w . grad) w`` of the wind of
    :func:`wind_at`, with the same arguments.  The gust pulse and the turbulence table
    vary in time only (uniform in space), the shear profile in height only, so::

        Dw/Dt = d(gust)/dt + d(turbulence)/dt + w_y (d factor / d h) (w_x0, 0, w_z0)

    where ``(w_x0, w_z0)`` is the steady wind at the reference height and ``w_y`` the
    vertical air velocity (gust and turbulence).  The gust term is the derivative of the
    full 1-cosine pulse, ``(pi v_m / T) sin(2 pi tau / T)``; the turbulence term is the
    time derivative of the table's C1 spline (``physics/turbulence_table.table_rate``,
    0 where the table's ends are held), so it is exactly the time derivative of the wind
    that the bodies see, and continuous.

    Parameters
    ----------
    t, height_agl, wind_params, turb_t0, turb_dt, turb_table
        As :func:`wind_components`.
    out : numpy.ndarray
        Shape (3,), filled with the acceleration of the air in the ground frame, m/s^2.

    References
    ----------
    Maxey, M. R., Riley, J. J., "Equation of motion for a small rigid sphere in a
    nonuniform flow", Phys. Fluids 26(4), 883-889, 1983 (the added-mass force acts on
    the acceleration relative to the fluid's ``Du/Dt``).
    """
    p = wind_params
    for k in range(3):
        out[k] = 0.0
    # discrete gust: rate of the full pulse, and its vertical air velocity
    tau = t - p[W_GUST_START_TIME]
    amp = p[W_GUST_AMPLITUDE]
    dur = p[W_GUST_DURATION]
    w_up = _gust_pulse(tau, amp, dur) * p[W_GUST_DIR_Y]
    if dur > 0.0 and 0.0 <= tau <= dur:
        rate = math.pi * amp / dur * math.sin(2.0 * math.pi * tau / dur)
        out[0] = rate * p[W_GUST_DIR_X]
        out[1] = rate * p[W_GUST_DIR_Y]
        out[2] = rate * p[W_GUST_DIR_Z]
    # turbulence table: the rate of its C1 spline (physics/turbulence_table.py)
    if p[W_TURB_ON] != 0.0:
        w_up += table_value(t, turb_t0, turb_dt, turb_table)[1]
        rx, ry, rz = table_rate(t, turb_t0, turb_dt, turb_table)
        out[0] += rx
        out[1] += ry
        out[2] += rz
    # convection through the shear profile by the vertical air velocity
    model = int(p[W_SHEAR_MODEL])
    h = height_agl
    grad = 0.0
    if model == SHEAR_POWER and h > 0.0:
        grad = p[W_SHEAR_ALPHA] / h * (h / p[W_SHEAR_REF_HEIGHT]) ** p[W_SHEAR_ALPHA]
    elif model == SHEAR_LOG and h > p[W_SHEAR_Z0]:
        grad = 1.0 / (h * math.log(p[W_SHEAR_REF_HEIGHT] / p[W_SHEAR_Z0]))
    if grad != 0.0 and w_up != 0.0:
        wx, wz = _steady_components(p[W_SPEED], p[W_FROM_HEADING])
        out[0] += w_up * grad * wx
        out[2] += w_up * grad * wz
