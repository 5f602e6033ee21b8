"""The air a sample flies through: one structure for the wind and the density.

Every right-hand side, event and output column reads the atmosphere through the two
compiled functions of this module, :func:`air_density` and :func:`wind_velocity`, so
the density rule (vacuum; a measured or forecast profile's temperature and pressure;
or the 1976 standard atmosphere above the ground elevation) and the wind (steady and
sheared, or a profile; the 1-cosine gust and the Dryden turbulence table added to it)
are written once.

:class:`Environment` holds one sample's numbers; :class:`EnvironmentBatch` holds ``n``
samples' numbers with a leading sample axis (the turbulence tables padded to one
length), and :func:`sample_environment` takes sample ``j`` out of it inside compiled
code.  Both are ``typing.NamedTuple`` s of floats and arrays, which numba passes as
one structured argument.

References
----------
U.S. Standard Atmosphere, 1976 (``physics/atmosphere.py``); MIL-F-8785C sec. 3.7
(wind, shear, turbulence and gust by superposition, ``physics/wind.py``).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numba
import numpy as np

from airdropsim.physics.atmosphere import isa_density
from airdropsim.physics.turbulence_table import next_knot
from airdropsim.physics.wind import (
    N_WIND_PARAMS,
    W_GUST_AMPLITUDE,
    W_GUST_DURATION,
    W_GUST_START_TIME,
    W_TURB_ON,
    pack_wind_params,
    wind_components,
    wind_into,
)
from airdropsim.physics.wind import wind_acceleration_into as _air_acceleration_into
from airdropsim.physics.wind_profile import (
    N_PROFILE_COLUMNS,
    profile_density,
    profile_wind,
    profile_wind_gradient,
)

__all__ = [
    "Environment",
    "EnvironmentBatch",
    "air_density",
    "air_relative_velocity_into",
    "calm_environment",
    "next_wind_knot",
    "sample_environment",
    "stack_environments",
    "wind_acceleration",
    "wind_acceleration_into",
    "wind_velocity",
    "wind_velocity_into",
]


class Environment(NamedTuple):
    """The air of one sample.

    Attributes
    ----------
    wind : numpy.ndarray
        Shape (``wind.N_WIND_PARAMS``,): steady wind, shear, gust and the turbulence
        switch (``physics.wind.pack_wind_params``).
    vacuum : float
        1.0: no air (density 0, aerodynamics off), 0.0: the standard atmosphere.
    ground_elevation : float
        Ground elevation above mean sea level, m (heights are above ground).
    turb_t0, turb_dt : float
        Time of the first turbulence sample and the sample spacing, s.
    turbulence : numpy.ndarray
        Shape (k, 3): ground-frame Dryden gust velocities at ``turb_t0 + i turb_dt``,
        m/s (held at the ends; read only when the turbulence switch is on).
    profile : numpy.ndarray
        Shape (levels, ``wind_profile.N_PROFILE_COLUMNS``): a wind profile packed by
        ``physics.wind_profile.pack_profile`` (at least one row; read only when
        ``profile_levels > 0``).
    profile_levels : float
        Number of levels of ``profile``; 0: no profile (the steady wind of ``wind`` and
        the standard atmosphere).
    """

    wind: np.ndarray
    vacuum: float
    ground_elevation: float
    turb_t0: float
    turb_dt: float
    turbulence: np.ndarray
    profile: np.ndarray
    profile_levels: float


class EnvironmentBatch(NamedTuple):
    """The air of ``n`` samples: the fields of :class:`Environment` with a sample axis.

    ``wind`` (n, W), ``vacuum``, ``ground_elevation``, ``turb_t0``, ``turb_dt`` (n,),
    ``turbulence`` (n, k, 3) and ``turb_rows`` (n,): sample ``j``'s table is
    ``turbulence[j, :turb_rows[j]]`` (the rest is padding, never read); ``profile``
    (n, levels, columns) and ``profile_levels`` (n,) likewise.
    """

    wind: np.ndarray
    vacuum: np.ndarray
    ground_elevation: np.ndarray
    turb_t0: np.ndarray
    turb_dt: np.ndarray
    turbulence: np.ndarray
    turb_rows: np.ndarray
    profile: np.ndarray
    profile_levels: np.ndarray

    def take(self, index) -> EnvironmentBatch:
        """The samples ``index`` (an index array or a slice) as a batch of their own."""
        return EnvironmentBatch(*(np.ascontiguousarray(np.asarray(f)[index]) for f in self))


@numba.njit(cache=True, nogil=True)
def air_density(env, height_agl):
    """Air density at ``height_agl`` (m above ground), kg/m^3; 0 in vacuum.

    The profile's own temperature and pressure where it has them
    (``physics.wind_profile.profile_density``), else ISA 1976 above the ground elevation.
    """
    if env.vacuum > 0.5:
        return 0.0
    if env.profile_levels > 0.5:
        return profile_density(
            height_agl, env.profile, int(env.profile_levels), env.ground_elevation
        )
    return isa_density(height_agl + env.ground_elevation)


@numba.njit(cache=True, nogil=True)
def wind_velocity(env, t, height_agl):
    """:func:`wind_velocity_into` as a new (3,) array, m/s (off the integrator's hot
    path: output columns, hand-offs)."""
    out = np.empty(3)
    wind_velocity_into(env, t, height_agl, out)
    return out


@numba.njit(cache=True, nogil=True)
def wind_velocity_into(env, t, height_agl, out):
    """Ground-frame wind velocity at time ``t`` (s) and ``height_agl`` (m) into ``out``
    (3,), m/s.

    The steady wind with its shear (``physics.wind.wind_components``; zero speed when a
    profile replaces it) plus the profile's wind (``physics.wind_profile.profile_wind``),
    the gust and the turbulence.
    """
    wind_into(t, height_agl, env.wind, env.turb_t0, env.turb_dt, env.turbulence, out)
    if env.profile_levels > 0.5:
        px, py, pz = profile_wind(height_agl, env.profile, int(env.profile_levels))
        out[0] += px
        out[1] += py
        out[2] += pz


@numba.njit(cache=True, nogil=True)
def air_relative_velocity_into(env, t, height_agl, v, wind, v_rel):
    """Velocity ``v`` (3,) relative to the air at ``height_agl`` (m) into ``v_rel``, and
    the wind there (:func:`wind_velocity_into`) into ``wind``; ground axes, m/s."""
    wind_velocity_into(env, t, height_agl, wind)
    for k in range(3):
        v_rel[k] = v[k] - wind[k]


@numba.njit(cache=True, nogil=True)
def wind_acceleration(env, t, height_agl):
    """:func:`wind_acceleration_into` as a new (3,) array, m/s^2."""
    out = np.empty(3)
    wind_acceleration_into(env, t, height_agl, out)
    return out


@numba.njit(cache=True, nogil=True)
def wind_acceleration_into(env, t, height_agl, out):
    """Ground-frame acceleration of the air at ``t`` and ``height_agl`` into ``out``
    (3,), m/s^2.

    The material derivative ``Dw/Dt`` of :func:`wind_velocity_into`
    (``physics.wind.wind_acceleration_into``), with a profile's convective part
    ``w_y d(profile)/dh`` (its vertical air velocity is the gust's and the turbulence's).
    """
    _air_acceleration_into(t, height_agl, env.wind, env.turb_t0, env.turb_dt, env.turbulence, out)
    if env.profile_levels > 0.5:
        w_up = wind_components(t, height_agl, env.wind, env.turb_t0, env.turb_dt, env.turbulence)[1]
        if w_up != 0.0:
            gx, gz = profile_wind_gradient(height_agl, env.profile, int(env.profile_levels))
            out[0] += w_up * gx
            out[2] += w_up * gz


@numba.njit(cache=True, nogil=True)
def next_wind_knot(env, t, min_gap):
    """The next time after ``t + min_gap`` where the wind's time history changes piece.

    The pieces are those of the turbulence table (``physics/turbulence_table.py``: one
    cubic between two of its samples) and of the discrete gust (``physics/wind.py``:
    the 1-cosine pulse starts and ends with a jump in the rate of the air's
    acceleration); +inf when the wind has neither.  An integration step that ends there
    integrates a smooth wind.
    """
    t_next = math.inf
    p = env.wind
    if p[W_TURB_ON] != 0.0:
        t_next = next_knot(t, env.turb_t0, env.turb_dt, env.turbulence.shape[0], min_gap)
    if p[W_GUST_DURATION] > 0.0 and p[W_GUST_AMPLITUDE] != 0.0:
        t_on = p[W_GUST_START_TIME]
        t_off = t_on + p[W_GUST_DURATION]
        after = t + min_gap
        if t_on > after:
            t_next = min(t_next, t_on)
        elif t_off > after:
            t_next = min(t_next, t_off)
    return t_next


@numba.njit(cache=True, nogil=True)
def sample_environment(batch, j):
    """The :class:`Environment` of sample ``j`` of an :class:`EnvironmentBatch`."""
    return Environment(
        batch.wind[j],
        batch.vacuum[j],
        batch.ground_elevation[j],
        batch.turb_t0[j],
        batch.turb_dt[j],
        batch.turbulence[j, : batch.turb_rows[j]],
        batch.profile[j, : max(1, int(batch.profile_levels[j]))],
        batch.profile_levels[j],
    )


def calm_environment(vacuum: bool = False, ground_elevation: float = 0.0) -> Environment:
    """Still air (no wind, no turbulence) of the standard atmosphere, or vacuum."""
    return Environment(
        pack_wind_params(),
        1.0 if vacuum else 0.0,
        float(ground_elevation),
        0.0,
        1.0,
        np.zeros((1, 3)),
        np.zeros((1, N_PROFILE_COLUMNS)),
        0.0,
    )


def stack_environments(envs: list[Environment]) -> EnvironmentBatch:
    """One :class:`EnvironmentBatch` of the samples' environments (in order)."""
    n = len(envs)
    k = max(e.turbulence.shape[0] for e in envs)
    table = np.zeros((n, k, 3))
    rows = np.empty(n, dtype=np.int64)
    for j, e in enumerate(envs):
        rows[j] = e.turbulence.shape[0]
        table[j, : rows[j]] = e.turbulence
    levels = max(e.profile.shape[0] for e in envs)
    profiles = np.zeros((n, levels, N_PROFILE_COLUMNS))
    for j, e in enumerate(envs):
        profiles[j, : e.profile.shape[0]] = e.profile
    return EnvironmentBatch(
        np.ascontiguousarray(np.stack([e.wind for e in envs]), dtype=np.float64).reshape(
            n, N_WIND_PARAMS
        ),
        np.array([e.vacuum for e in envs], dtype=np.float64),
        np.array([e.ground_elevation for e in envs], dtype=np.float64),
        np.array([e.turb_t0 for e in envs], dtype=np.float64),
        np.array([e.turb_dt for e in envs], dtype=np.float64),
        table,
        rows,
        profiles,
        np.array([e.profile_levels for e in envs], dtype=np.float64),
    )
