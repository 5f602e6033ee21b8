"""Dryden turbulence after MIL-F-8785C: intensities, scale lengths and sampled series.

Frame and units as in :mod:`airdropsim.physics.wind` (SI; the MIL-F-8785C formulas,
written in feet, are converted internally).  Turbulence axes: ``u`` along the horizontal
mean relative-wind direction, ``v`` to its right, ``w`` positive down.

* :func:`dryden_parameters` -- sigma_u, sigma_v, sigma_w and L_u, L_v, L_w at a height and
  severity (low-altitude model below 1000 ft, the probability-of-exceedance table above
  2000 ft, blended in between);
* :func:`dryden_series` -- a sampled gust series: each component's forming filter (first
  order for u, second order for v and w) discretised exactly (zero-order-hold state
  transition and the Van Loan noise covariance) and driven by unit white noise from the
  caller's generator;
* :func:`gust_uvw_to_ground` -- rotate turbulence-axis gusts into the ground frame.

References
----------
MIL-F-8785C, *Military Specification: Flying Qualities of Piloted Airplanes*, US DoD,
5 November 1980, sec. 3.7 (atmospheric disturbances).
MIL-HDBK-1797, *Flying Qualities of Piloted Aircraft*, US DoD, 1997.
Van Loan, C. F., "Computing integrals involving the matrix exponential", IEEE Trans.
Automatic Control 23(3), 395-404, 1978.
Berndt, J. S. et al., JSBSim flight dynamics model, ``FGWinds`` (the 1000-2000 ft blend).
"""

from __future__ import annotations

import math

import numba
import numpy as np

__all__ = [
    "FT",
    "KNOT",
    "SEVERITIES",
    "W20_KNOTS",
    "dryden_parameters",
    "dryden_series",
    "gust_uvw_to_ground",
]

FT = 0.3048  # m per ft
KNOT = 1852.0 / 3600.0  # m/s per kt

SEVERITIES = ("light", "moderate", "severe")
#: Wind speed at 20 ft for each severity (MIL-F-8785C), kt.
W20_KNOTS = {"light": 15.0, "moderate": 30.0, "severe": 45.0}

# MIL-F-8785C Fig. 7 (probability of exceedance 1e-2 / 1e-3 / 1e-5): sigma in ft/s.
_POE_ALTITUDE_FT = np.array([500.0, 1750.0, 3750.0, 7500.0, 15000.0, 25000.0])
_POE_SIGMA_FPS = {
    "light": np.array([6.6, 6.9, 7.4, 6.7, 4.6, 2.7]),
    "moderate": np.array([8.6, 9.6, 10.6, 10.1, 8.0, 6.6]),
    "severe": np.array([15.6, 17.6, 23.0, 23.6, 22.1, 20.0]),
}
_LOW_ALTITUDE_TOP_FT = 1000.0
_HIGH_ALTITUDE_BASE_FT = 2000.0
_HIGH_ALTITUDE_SCALE_FT = 1750.0
_MIN_HEIGHT_FT = 10.0


def _check_severity(severity):
    """Normalised severity name, or ValueError naming the allowed values."""
    key = severity.strip().lower() if isinstance(severity, str) else None
    if key not in SEVERITIES:
        raise ValueError(
            f"unknown turbulence severity {severity!r}; allowed: {', '.join(SEVERITIES)}"
        )
    return key


def _low_altitude_ft(h_ft, w20_fps):
    """MIL-F-8785C low-altitude model (h < 1000 ft): sigmas in ft/s, lengths in ft."""
    base = 0.177 + 0.000823 * h_ft
    sigma_w = 0.1 * w20_fps
    sigma_u = sigma_w / base**0.4
    length_u = h_ft / base**1.2
    return sigma_u, sigma_u, sigma_w, length_u, length_u, h_ft


def _high_altitude_ft(h_ft, severity):
    """MIL-F-8785C medium/high-altitude model (h > 2000 ft): isotropic, L = 1750 ft."""
    sigma = float(np.interp(h_ft, _POE_ALTITUDE_FT, _POE_SIGMA_FPS[severity]))
    length = _HIGH_ALTITUDE_SCALE_FT
    return sigma, sigma, sigma, length, length, length


def dryden_parameters(h_agl_m, severity, w20=None):
    """Dryden turbulence intensities and scale lengths after MIL-F-8785C.

    Parameters
    ----------
    h_agl_m : float
        Height above ground level, m.  Heights below 10 ft (3.05 m) use the 10 ft values.
    severity : {"light", "moderate", "severe"}
        Turbulence severity.  It sets W20 (15, 30, 45 kt) for the low-altitude model and
        the probability-of-exceedance curve (1e-2, 1e-3, 1e-5) above 2000 ft.
    w20 : float, optional
        Wind speed at 20 ft, m/s, overriding the severity's W20 in the low-altitude model.

    Returns
    -------
    tuple of float
        ``(sigma_u, sigma_v, sigma_w, L_u, L_v, L_w)``: RMS gust velocities in m/s and
        scale lengths in m.

    Raises
    ------
    ValueError
        If ``severity`` is not one of ``SEVERITIES``.

    Notes
    -----
    * below 1000 ft: ``L_u = L_v = h / (0.177 + 0.000823 h)**1.2``, ``L_w = h``,
      ``sigma_w = 0.1 W20``, ``sigma_u = sigma_v = sigma_w / (0.177 + 0.000823 h)**0.4``
      (h in ft);
    * above 2000 ft: ``L = 1750 ft``, ``sigma`` interpolated linearly in altitude in the
      exceedance table (held constant outside 500-25000 ft);
    * 1000-2000 ft: linear blend in altitude between the low-altitude values at 1000 ft
      and the high-altitude values at h (as in JSBSim), continuous at both ends.

    These lengths belong to the MIL-F-8785C spectra (coefficients ``2L`` for u, ``L`` for
    v and w).  MIL-HDBK-1797 writes the same spectra with halved lengths.

    References
    ----------
    MIL-F-8785C, sec. 3.7 and Figs. 7, 10, 11; MIL-HDBK-1797 (halved-length form);
    docs/references.md §6.
    """
    key = _check_severity(severity)
    w20_mps = W20_KNOTS[key] * KNOT if w20 is None else float(w20)
    h_ft = max(float(h_agl_m) / FT, _MIN_HEIGHT_FT)
    if h_ft <= _LOW_ALTITUDE_TOP_FT:
        values = _low_altitude_ft(h_ft, w20_mps / FT)
    elif h_ft >= _HIGH_ALTITUDE_BASE_FT:
        values = _high_altitude_ft(h_ft, key)
    else:
        weight = (h_ft - _LOW_ALTITUDE_TOP_FT) / (_HIGH_ALTITUDE_BASE_FT - _LOW_ALTITUDE_TOP_FT)
        low = _low_altitude_ft(_LOW_ALTITUDE_TOP_FT, w20_mps / FT)
        high = _high_altitude_ft(h_ft, key)
        values = tuple((1.0 - weight) * a + weight * b for a, b in zip(low, high, strict=True))
    return tuple(FT * value for value in values)


def _filter_first_order(sigma, length, airspeed):
    """State space (A, B, C) of H_u = sigma sqrt(2L/(pi V)) / (1 + (L/V) s).

    B includes the factor sqrt(pi) that converts the MIL-F-8785C "unit" white noise
    (one-sided PSD 1 per rad/s, autocorrelation pi delta) to unit-intensity noise.
    """
    tau = length / airspeed
    a = np.array([[-1.0 / tau]])
    b = np.array([[sigma * math.sqrt(2.0 / tau)]])
    c = np.array([1.0])
    return a, b, c


def _filter_second_order(sigma, length, airspeed):
    """State space (A, B, C) of H = sigma sqrt(L/(pi V)) (1 + sqrt3 (L/V) s)/(1 + (L/V) s)^2.

    Controllable canonical form; the sqrt(pi) noise conversion is folded into C.
    """
    tau = length / airspeed
    rate = 1.0 / tau
    a = np.array([[0.0, 1.0], [-(rate**2), -2.0 * rate]])
    b = np.array([[0.0], [1.0]])
    gain = sigma * math.sqrt(tau) / tau**2
    c = gain * np.array([1.0, math.sqrt(3.0) * tau])
    return a, b, c


@numba.njit(cache=True, nogil=True)
def _expm_small(m):
    """``exp(m)`` of a small square matrix: scaling and squaring over a Taylor series.

    The matrix is scaled by ``2^-s`` to a 1-norm at most 1/2, where 18 Taylor terms leave
    a truncation below ``0.5^19 / 19! ~ 1e-23`` relative, then squared ``s`` times (Moler
    & Van Loan 2003, method 3).  For the 2x2 and 4x4 blocks of the shaping filters this
    agrees with ``scipy.linalg.expm`` to round-off, at a small fraction of its cost.

    References
    ----------
    Moler, C. & Van Loan, C., "Nineteen dubious ways to compute the exponential of a
    matrix, twenty-five years later", SIAM Review 45(1), 3-49, 2003.
    """
    n = m.shape[0]
    norm = 0.0
    for j in range(n):
        col = 0.0
        for i in range(n):
            col += abs(m[i, j])
        norm = max(norm, col)
    s = 0
    if norm > 0.5:
        s = int(math.ceil(math.log2(norm / 0.5)))
    a = m / (2.0**s)
    result = np.eye(n)
    term = np.eye(n)
    for k in range(1, 19):
        term = (term @ a) / k
        result += term
    for _ in range(s):
        result = result @ result
    return result


@numba.njit(cache=True, nogil=True)
def _discretize(a, b, dt):
    """Exact discretisation of dx = A x dt + B dW (unit-intensity W) over ``dt``.

    Returns the transition matrix ``expm(A dt)`` and the covariance of the integrated
    noise ``int_0^dt expm(A s) B B^T expm(A^T s) ds`` (Van Loan, 1978), symmetrised.
    """
    m = a.shape[0]
    block = np.zeros((2 * m, 2 * m))
    for i in range(m):
        for j in range(m):
            bbt = 0.0
            for k in range(b.shape[1]):
                bbt += b[i, k] * b[j, k]
            block[i, j] = -a[i, j] * dt
            block[i, m + j] = bbt * dt
            block[m + i, m + j] = a[j, i] * dt
    exp_block = _expm_small(block)
    phi = np.empty((m, m))
    for i in range(m):
        for j in range(m):
            phi[i, j] = exp_block[m + j, m + i]
    cov = np.empty((m, m))
    for i in range(m):
        for j in range(m):
            acc = 0.0
            for k in range(m):
                acc += phi[i, k] * exp_block[k, m + j]
            cov[i, j] = acc
    return phi, 0.5 * (cov + cov.T)


@numba.njit(cache=True, nogil=True)
def _cholesky_small(cov):
    """Lower-triangular ``S`` with ``S S^T = cov`` (1x1 or 2x2, positive semi-definite).

    A closed-form Cholesky root: unique (positive diagonal), so no sign is left to a
    LAPACK build's eigenvector convention.  A pivot below zero from round-off is taken
    as zero.
    """
    m = cov.shape[0]
    root = np.zeros((m, m))
    root[0, 0] = math.sqrt(max(cov[0, 0], 0.0))
    if m == 2:
        if root[0, 0] > 0.0:
            root[1, 0] = cov[1, 0] / root[0, 0]
        root[1, 1] = math.sqrt(max(cov[1, 1] - root[1, 0] ** 2, 0.0))
    return root


@numba.njit(cache=True, nogil=True)
def _stationary_root(a, b):
    """Diagonal root of the stationary state covariance of the shaping filter (A, B).

    The covariance ``P`` solves ``A P + P A^T + B B^T = 0``; for the two forms of this
    module it is diagonal in closed form: ``P = b^2 / (-2 a)`` (``= sigma_u^2``) for the
    first-order filter, and for the second-order one in controllable canonical form,
    ``A = [[0, 1], [-a0, -a1]]``, ``B = [0, beta]^T``,
    ``P = beta^2 diag(1 / (2 a0 a1), 1 / (2 a1))``.  The root is ``diag(sqrt(P))``.
    """
    m = a.shape[0]
    root = np.zeros((m, m))
    if m == 1:
        root[0, 0] = math.sqrt(b[0, 0] * b[0, 0] / (-2.0 * a[0, 0]))
    else:
        a0, a1, beta2 = -a[1, 0], -a[1, 1], b[1, 0] * b[1, 0]
        root[0, 0] = math.sqrt(beta2 / (2.0 * a0 * a1))
        root[1, 1] = math.sqrt(beta2 / (2.0 * a1))
    return root


@numba.njit(cache=True, nogil=True)
def _run_filter(phi, noise_root, out, x0, noise):
    """Outputs ``out . x_k`` of ``x_{k+1} = phi x_k + noise_root noise_k`` from ``x0``."""
    m = x0.shape[0]
    n = noise.shape[0] + 1
    y = np.empty(n)
    x = x0.copy()
    x_next = np.empty(m)
    for k in range(n):
        acc = 0.0
        for i in range(m):
            acc += out[i] * x[i]
        y[k] = acc
        if k == n - 1:
            break
        for i in range(m):
            acc = 0.0
            for j in range(m):
                acc += phi[i, j] * x[j] + noise_root[i, j] * noise[k, j]
            x_next[i] = acc
        x[:] = x_next
    return y


@numba.njit(cache=True, nogil=True)
def _filter_output(a, b, c, dt, start, noise):
    """Stationary sampled output of the filter (A, B, C) from unit normal draws.

    ``start`` (m) draws the initial state from the stationary distribution; row k of
    ``noise`` (n - 1, m) drives step k.  Compiled end to end (no scipy per sample).
    """
    phi, cov = _discretize(a, b, dt)
    root = _stationary_root(a, b)
    m = a.shape[0]
    x0 = np.empty(m)
    for i in range(m):
        x0[i] = root[i, i] * start[i]
    return _run_filter(phi, _cholesky_small(cov), c, x0, noise)


def _sample_component(rng, n, dt, a, b, c):
    """Stationary sampled output of the filter (A, B, C), n samples at spacing dt."""
    m = a.shape[0]
    if m not in (1, 2) or a.shape != (m, m) or b.shape != (m, 1):
        raise ValueError(f"a shaping filter has 1 or 2 states and one input, got A {a.shape}")
    canonical = m == 1 or (a[0, 0] == 0.0 and a[0, 1] == 1.0 and b[0, 0] == 0.0)
    stable = a[0, 0] < 0.0 if m == 1 else (a[1, 0] < 0.0 and a[1, 1] < 0.0)
    if not (canonical and stable):
        raise ValueError("the shaping filter must be stable and in controllable canonical form")
    start = rng.standard_normal(m)
    noise = rng.standard_normal((n - 1, m))
    return _filter_output(a, b, c, float(dt), start, noise)


def dryden_series(rng, duration, dt, airspeed, params):
    """Sampled Dryden gust velocities (MIL-F-8785C form, frozen field flown at ``airspeed``).

    Parameters
    ----------
    rng : numpy.random.Generator
        Source of the white noise.  The series is a deterministic function of its state.
    duration : float
        Length of the series, s (the last sample is at or just below ``duration``).
    dt : float
        Sample spacing, s.
    airspeed : float
        Mean airspeed V through the frozen turbulence field, m/s (> 0); it turns the
        spatial scale lengths into time constants ``tau = L / V``.
    params : sequence of 6 floats
        ``(sigma_u, sigma_v, sigma_w, L_u, L_v, L_w)`` in m/s and m, e.g. from
        :func:`dryden_parameters`.

    Returns
    -------
    t : numpy.ndarray
        Shape (n,), sample times ``k dt`` from 0, s.
    gusts : numpy.ndarray
        Shape (n, 3), columns u (along the mean relative wind), v (lateral, to the right)
        and w (vertical, positive down as in the specification), m/s.

    Notes
    -----
    Each component is the output of its MIL-F-8785C shaping filter,

    * ``H_u(s) = sigma_u sqrt(2 L_u / (pi V)) / (1 + (L_u/V) s)``,
    * ``H_v(s) = sigma_v sqrt(L_v / (pi V)) (1 + sqrt(3) (L_v/V) s) / (1 + (L_v/V) s)**2``,
      and ``H_w`` likewise with ``L_w``,

    driven by white noise of one-sided PSD 1 per rad/s -- the normalisation under which
    the output variance is ``sigma**2`` (a continuous white noise of unit intensity has
    autocorrelation ``delta(t)``, so this one is ``pi delta(t)``).  The filters are
    discretised exactly (Van Loan, 1978): the transition matrix ``expm(A dt)`` and the
    covariance of the noise integrated over a step.  This accounts for the ``1/dt``
    variance of sampled white noise, and the state starts from the stationary
    distribution (its covariance in closed form, :func:`_stationary_root`), so every
    sample has exactly the Dryden covariance and the series has no start-up transient.
    The step noise enters through the Cholesky root of its covariance.  Both roots are
    unique, so a seed gives the same series on any LAPACK build, to the round-off of
    the exponential's matrix products; the whole filter runs compiled.  The one-sided
    spectra (per Hz) of the samples are the
    aliased versions of ``S_u(f) = 4 sigma_u**2 (L_u/V) / (1 + (2 pi f L_u/V)**2)`` and
    ``S_w(f) = 2 sigma_w**2 (L_w/V) (1 + 3 (2 pi f L_w/V)**2) / (1 + (2 pi f L_w/V)**2)**2``.

    References
    ----------
    MIL-F-8785C, sec. 3.7 (Dryden form); Hoblit (1988); Van Loan, IEEE TAC 23(3),
    1978; docs/references.md §6.
    """
    if not isinstance(rng, np.random.Generator):
        raise TypeError("rng must be a numpy.random.Generator")
    if dt <= 0.0 or duration < 0.0 or airspeed <= 0.0:
        raise ValueError("need dt > 0, duration >= 0 and airspeed > 0")
    sigma_u, sigma_v, sigma_w, length_u, length_v, length_w = (float(p) for p in params)
    n = int(math.floor(duration / dt + 1e-9)) + 1
    filters = (
        _filter_first_order(sigma_u, length_u, airspeed),
        _filter_second_order(sigma_v, length_v, airspeed),
        _filter_second_order(sigma_w, length_w, airspeed),
    )
    gusts = np.column_stack([_sample_component(rng, n, dt, *abc) for abc in filters])
    return dt * np.arange(n), gusts


def gust_uvw_to_ground(uvw, u_heading_deg):
    """Rotate turbulence-axis gusts (u, v, w) into the ground frame.

    Parameters
    ----------
    uvw : array_like
        Shape (..., 3): u along the horizontal mean relative-wind direction, v to its
        right, w positive down, m/s (as returned by :func:`dryden_series`).
    u_heading_deg : float
        Heading toward which the u axis points, degrees clockwise from ``+x`` seen from
        above.

    Returns
    -------
    numpy.ndarray
        Shape (..., 3), gust velocities in the ground frame (x track, y up, z right), m/s.

    References
    ----------
    MIL-F-8785C, sec. 3.7 (turbulence axes aligned with the mean wind at low altitude).
    """
    heading = math.radians(u_heading_deg)
    along = np.array([math.cos(heading), 0.0, math.sin(heading)])
    right = np.array([-math.sin(heading), 0.0, math.cos(heading)])
    down = np.array([0.0, -1.0, 0.0])
    return np.asarray(uvw, dtype=float) @ np.vstack([along, right, down])
