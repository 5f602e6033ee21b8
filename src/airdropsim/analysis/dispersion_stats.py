"""Statistics of impact-point dispersion and of the success probability.

Impact points are ground-plane points ``(x, z)`` in metres: ``x`` along track, ``z``
cross track (to the right of the track).  Every function takes plain arrays.

Definitions
-----------
Mean point of impact (MPI) and covariance
    The sample mean and the unbiased sample covariance (``ddof = 1``) of the points.
CEP50 and R95
    Radii of the circles about a centre that hold 50 % and 95 % of the points: the
    empirical quantiles (``numpy.quantile``, linear interpolation) of the radial miss
    distances.  ``cep50``/``r95`` are taken about the MPI (the precision of the drop);
    ``*_about_nominal`` about the nominal impact point (the accuracy, aim point =
    nominal).  Empirical radii need no Gaussian assumption; for comparison
    :func:`gaussian_radius` gives the radius of a bivariate normal with the sample
    covariance (``cep50_gaussian``).  The standard error of an empirical radial
    quantile is ``sqrt(p (1 - p) / n) / f(r_p)`` (``f`` the radial density at the
    quantile; Serfling 1980, sec. 2.3.3).
kσ error ellipses
    ``(p - mean)^T C^-1 (p - mean) = k^2``, semi-axes ``k sqrt(lambda_i)`` from the
    eigenvalues of the covariance, orientation of the major axis measured from +x toward
    +z (degrees in (-90, 90]).  For a bivariate normal the kσ ellipse holds
    ``1 - exp(-k^2 / 2)`` of the points: 39.3 %, 86.5 %, 98.9 % for k = 1, 2, 3.
Wilson score interval (Wilson 1927; Newcombe 1998, method 3)
    For ``s`` successes in ``n`` trials, ``p = s / n`` and ``z`` the normal quantile of
    the confidence level::

        centre = (p + z^2 / 2n) / (1 + z^2 / n)
        half   = z / (1 + z^2 / n) * sqrt(p (1 - p) / n + z^2 / 4n^2)

    It keeps its coverage near 0 and 1 and at small ``n``, where the Wald interval fails.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

#: The scipy modules the functions here import when first called (not at import: they take
#: about 0.5 s, which a campaign's start need not wait for; :data:`PREFETCH` lets a caller
#: import them while it waits for something else).
PREFETCH = ("scipy.special", "scipy.optimize", "scipy.integrate")

__all__ = [
    "ellipse_probability",
    "error_ellipses",
    "gaussian_radial_cdf",
    "gaussian_radius",
    "impact_statistics",
    "radial_quantile",
    "wilson_interval",
]


def wilson_interval(successes: int, n: int, confidence: float = 0.95) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion (module docstring).

    ``n = 0`` gives ``(0, 1)`` (no information).
    """
    if n < 0 or successes < 0 or successes > n:
        raise ValueError(f"need 0 <= successes <= n, got {successes}/{n}")
    if not 0.0 < confidence < 1.0:
        raise ValueError("confidence must be in (0, 1)")
    if n == 0:
        return 0.0, 1.0
    from scipy.special import ndtri

    z = float(ndtri(0.5 + 0.5 * confidence))
    p = successes / n
    z2n = z * z / n
    centre = (p + 0.5 * z2n) / (1.0 + z2n)
    half = z / (1.0 + z2n) * math.sqrt(p * (1.0 - p) / n + z * z / (4.0 * n * n))
    return max(0.0, centre - half), min(1.0, centre + half)


def radial_quantile(x: ArrayLike, z: ArrayLike, centre: tuple[float, float], q: float) -> float:
    """Radius about ``centre`` holding the fraction ``q`` of the points (empirical)."""
    x = np.asarray(x, dtype=float)
    z = np.asarray(z, dtype=float)
    if x.size == 0:
        return math.nan
    r = np.hypot(x - centre[0], z - centre[1])
    return float(np.quantile(r, q))


def ellipse_probability(k: float) -> float:
    """Probability content of the kσ ellipse of a bivariate normal."""
    return 1.0 - math.exp(-0.5 * k * k)


def error_ellipses(cov: ArrayLike, ks: tuple[float, ...] = (1.0, 2.0, 3.0)) -> list[dict]:
    """The kσ ellipses of a 2x2 covariance (module docstring)."""
    c = np.asarray(cov, dtype=float)
    lam, vec = np.linalg.eigh(c)  # ascending
    lam = np.clip(lam, 0.0, None)
    major = vec[:, 1]
    angle = math.degrees(math.atan2(major[1], major[0]))
    if angle <= -90.0:
        angle += 180.0
    elif angle > 90.0:
        angle -= 180.0
    return [
        {
            "k": float(k),
            "semi_major": float(k * math.sqrt(lam[1])),
            "semi_minor": float(k * math.sqrt(lam[0])),
            "orientation_deg": float(angle),
            "probability_if_normal": ellipse_probability(k),
        }
        for k in ks
    ]


def gaussian_radial_cdf(r: float, cov: ArrayLike) -> float:
    """``P(|X - mu| <= r)`` for ``X ~ N(mu, cov)`` in the plane (exact quadrature).

    With eigenvalues ``l1, l2``: ``1/2pi int_0^2pi (1 - exp(-r^2 / 2 g(t))) dt``,
    ``g(t) = l1 cos^2 t + l2 sin^2 t``.
    """
    lam = np.clip(np.linalg.eigvalsh(np.asarray(cov, dtype=float)), 0.0, None)
    if r <= 0:
        return 0.0
    if lam[1] == 0.0:
        return 1.0

    def integrand(t: float) -> float:
        g = lam[1] * math.cos(t) ** 2 + lam[0] * math.sin(t) ** 2
        return 1.0 if g <= 0 else 1.0 - math.exp(-0.5 * r * r / g)

    from scipy.integrate import quad

    value, _ = quad(integrand, 0.0, 0.5 * math.pi, epsabs=1e-13, epsrel=1e-12, limit=200)
    return value / (0.5 * math.pi)


def gaussian_radius(p: float, cov: ArrayLike) -> float:
    """Radius of the circle about the mean holding ``p`` of a bivariate normal."""
    lam = np.clip(np.linalg.eigvalsh(np.asarray(cov, dtype=float)), 0.0, None)
    if lam[1] == 0.0:
        return 0.0
    hi = math.sqrt(lam[1]) * math.sqrt(-2.0 * math.log(1.0 - p)) * 1.01 + 1e-300
    lo = math.sqrt(lam[0]) * math.sqrt(-2.0 * math.log(1.0 - p)) * 0.99
    from scipy.optimize import brentq

    return float(brentq(lambda r: gaussian_radial_cdf(r, cov) - p, lo, hi, xtol=1e-12))


def impact_statistics(
    x: ArrayLike, z: ArrayLike, nominal: tuple[float, float] | None = None
) -> dict[str, Any]:
    """Mean, covariance, CEP50, R95 and the 1-3σ ellipses of impact points (m).

    ``nominal`` adds the radii about the nominal impact point.  Fewer than 2 points give
    NaN statistics (and no ellipses).
    """
    x = np.asarray(x, dtype=float)
    z = np.asarray(z, dtype=float)
    n = int(x.size)
    out: dict[str, Any] = {"n": n}
    if n == 0:
        mean = (math.nan, math.nan)
    else:
        mean = (float(x.mean()), float(z.mean()))
    out["mean"] = list(mean)
    if n >= 2:
        cov = np.cov(np.vstack([x, z]), ddof=1)
        out["covariance"] = cov.tolist()
        out["std"] = [float(math.sqrt(cov[0, 0])), float(math.sqrt(cov[1, 1]))]
        out["correlation"] = (
            float(cov[0, 1] / math.sqrt(cov[0, 0] * cov[1, 1]))
            if cov[0, 0] > 0 and cov[1, 1] > 0
            else math.nan
        )
        out["ellipses"] = error_ellipses(cov)
        out["cep50_gaussian"] = gaussian_radius(0.5, cov)
        out["r95_gaussian"] = gaussian_radius(0.95, cov)
    else:
        out["covariance"] = [[math.nan, math.nan], [math.nan, math.nan]]
        out["std"] = [math.nan, math.nan]
        out["correlation"] = math.nan
        out["ellipses"] = []
        out["cep50_gaussian"] = math.nan
        out["r95_gaussian"] = math.nan
    out["cep50"] = radial_quantile(x, z, mean, 0.5)
    out["r95"] = radial_quantile(x, z, mean, 0.95)
    if nominal is not None:
        out["cep50_about_nominal"] = radial_quantile(x, z, nominal, 0.5)
        out["r95_about_nominal"] = radial_quantile(x, z, nominal, 0.95)
        out["mean_offset_from_nominal"] = (
            math.hypot(mean[0] - nominal[0], mean[1] - nominal[1]) if n else math.nan
        )
    return out
