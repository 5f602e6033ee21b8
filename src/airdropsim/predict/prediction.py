"""What one update of a predictor answers, and the statistics it is made of.

From the rows of the samples flown from the current estimate (``samples.csv``'s columns,
``analysis.montecarlo.samples``):

* the release time: median (order statistic, no interpolation) and a prediction
  interval of the samples' release times (the end of the verified dwell, as the Monte
  Carlo's ``release_t``), an undecided sample (still watching at the horizon) counting
  as +inf: an order statistic that falls among them is +inf, "beyond the horizon".  The
  interval is ``[X_(r), X_(n+1-r)]`` of the ``n`` sorted times: a new draw of the same
  distribution lies inside with probability ``(n + 1 - 2 r) / (n + 1)`` whatever the
  distribution (Wilks 1941), its *content*.  ``r`` is the rank whose content is nearest
  90 %, ``r = round(0.05 (n + 1))`` (a tie to the larger content), so that a 90 %
  interval holds 90 % on average over the sample counts and within ``1 / (n + 1)`` of it
  at each (88 % with 32 samples, 89 % with 36, 91 % with 64); below 9 samples the
  interval is the samples' range (``r = 1``), with its lower content stated
  (``release_t_content``: 60 % with 4 samples, 78 % with 8);
  the median release point of the samples that released;
* the probability that the criteria hold above the floor height: the fraction of all
  samples (failures count against it) that released at or above it; the undecided ones
  are counted apart;
* the end point (impact or level flight): the mean and covariance ``S`` of the ``m``
  samples' end points.  The k-sigma ellipse is the *prediction* region of a new end
  point with the content of a normal's k-sigma ellipse, ``P = 1 - exp(-k^2 / 2)``
  (39.3 % and 86.5 % for k = 1, 2).  A covariance of ``m`` points under-covers: a new
  point's Mahalanobis distance ``d`` in ``S`` has ``d^2 ~ p (m+1)(m-1) / (m (m-p))
  F_{p,m-p}`` (Hotelling's T^2; Chew 1966), so the k-sigma ellipse is ``d <= c_m(k)``
  with, for p = 2 (where F_{2,v} and chi^2_2 have closed forms),
  ``c_m(k)^2 = (m^2 - 1) / m * (exp(k^2 / (m - 2)) - 1)``, which tends to ``k^2`` as
  ``m`` grows (4 points: 2.45 k at k = 2; 32 points: 1.07 k).  :func:`sigma_level` is
  the inverse: the ``k`` of the ellipse through a point;
* the advice: ``abort`` when the release above the floor is less likely than
  ``abort_probability`` even if every undecided sample released above it (or the UAV
  is below the floor already), ``cut`` when at least
  half of the samples release within ``cut_lead`` of now, else ``wait``, each with its
  reason.

References
----------
Chew, V., "Confidence, prediction, and tolerance regions for the multivariate normal
distribution", *J. Amer. Statist. Assoc.* 61, 605-617, 1966 (the prediction region).
Wilks, S. S., "Determination of sample sizes for setting tolerance limits", *Ann.
Math. Statist.* 12, 91-96, 1941 (the content of an interval between order statistics).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

__all__ = [
    "CSV_COLUMNS",
    "Prediction",
    "ellipse_axes",
    "interval_rank",
    "predictive_radius",
    "sigma_level",
    "summarise",
]

#: Content aimed at by the release-time interval: 90 %, 5 % in each tail.
TAIL = 0.05


def interval_rank(n: int) -> tuple[int, float]:
    """Rank ``r`` (1-based) of the interval ``[X_(r), X_(n+1-r)]`` of ``n`` samples and
    its content ``(n + 1 - 2 r) / (n + 1)``: the content nearest 90 %, a tie to the larger
    (module docstring)."""
    r = max(1, math.floor(TAIL * (n + 1) + 0.5 - 1e-9))
    return r, (n + 1 - 2 * r) / (n + 1)


def predictive_radius(k: float, m: int) -> float:
    """Mahalanobis radius, in the covariance of ``m`` two-dimensional points, of the
    prediction region of a new point with the content of the normal's k-sigma ellipse
    (module docstring); +inf for ``m <= 2``."""
    if m <= 2:
        return math.inf
    return math.sqrt((m * m - 1) / m * math.expm1(k * k / (m - 2)))


def sigma_level(d: float, m: int) -> float:
    """The ``k`` of the predictive k-sigma ellipse (:func:`predictive_radius`) through a
    point at Mahalanobis distance ``d`` in the covariance of ``m`` points; NaN for
    ``m <= 2``."""
    if m <= 2 or not math.isfinite(d):
        return math.nan
    return math.sqrt((m - 2) * math.log1p(d * d * m / (m * m - 1)))


@dataclass(frozen=True)
class Prediction:
    """One update's answer (times in s, positions in the ground frame in m).

    Attributes
    ----------
    update : int
        Update number (0 first).
    t : float
        Time of the estimate it was made from.
    height : float
        The estimate's height, m.
    samples, released, undecided, failed : int
        Samples flown; those whose criteria held; those still watching at the horizon;
        those that failed otherwise.
    release_t, release_t_lo, release_t_hi : float
        Median release time and its prediction interval (+inf: beyond the horizon).
    release_t_content : float
        The interval's content: the probability that a new sample lies inside (within
        ``1 / (n + 1)`` of 0.9 from 9 samples on; the samples' range below,
        ``(n - 1) / (n + 1)``).
    horizon : float
        The time the release watch ended at the latest (estimate time + horizon).
    release_x, release_y, release_z : float
        Median release point.
    floor_height, p_release_above_floor : float
        The floor, m, and the probability that the criteria hold at or above it.
    end_x, end_z : float
        Mean end point (impact or level flight).
    end_sxx, end_sxz, end_szz : float
        Its sample covariance, m^2.
    end_n : int
        The end points it is made of (the ellipses widen for few, module docstring).
    wind_x, wind_z : float
        Mean horizontal wind the samples started in, m/s; ``wind_source`` ``"ensemble"``
        (the ensemble filter's air at the UAV now, gust included: the default),
        ``"estimate"`` (the steady wind updated with both axes of the settled history),
        ``"estimate x"`` or ``"estimate z"`` (one settled axis) or ``"prior"`` (the
        scenario's wind and dispersion).
    stage : str
        The canopy stage the samples fly (its name; ``"stage 0"`` for a single canopy).
    stage_source : str
        Where that stage comes from: ``"rules"`` (the scenario's trigger rules on the
        stream) or ``"stream"`` (the drag area the stream measures: a stage held open
        or opened by the canopy check, ``predict/stages.py``).
    drag_area_measured, drag_area_expected : float
        The system's drag area measured from the stream (NaN: not checked yet) and the
        one of the stage flown, m^2 (``predict/canopy_check.py``); ``canopy_consistent``:
        the two agree (an inconsistent canopy that no stage fits makes the advice
        ``wait``).
    recommendation, reason : str
        ``cut``, ``wait`` or ``abort``, and why.
    latency, deadline : float
        Wall time of the update and the deadline, s; ``late``: the deadline was missed.
    """

    update: int
    t: float
    height: float
    samples: int
    released: int
    undecided: int
    failed: int
    release_t: float
    release_t_lo: float
    release_t_hi: float
    release_t_content: float
    horizon: float
    release_x: float
    release_y: float
    release_z: float
    floor_height: float
    p_release_above_floor: float
    end_x: float
    end_z: float
    end_sxx: float
    end_sxz: float
    end_szz: float
    end_n: int
    wind_x: float
    wind_z: float
    wind_source: str
    stage: str
    stage_source: str
    drag_area_measured: float
    drag_area_expected: float
    canopy_consistent: bool
    recommendation: str
    reason: str
    latency: float
    deadline: float
    late: bool

    @property
    def end_covariance(self) -> np.ndarray:
        return np.array([[self.end_sxx, self.end_sxz], [self.end_sxz, self.end_szz]])

    def mahalanobis(self, x: float, z: float) -> float:
        """Mahalanobis distance of the ground point ``(x, z)`` from the end point in the
        sample covariance; NaN without one (:meth:`sigma_distance` is the ellipse's
        level)."""
        d = np.array([x - self.end_x, z - self.end_z])
        try:
            return float(math.sqrt(d @ np.linalg.solve(self.end_covariance, d)))
        except (np.linalg.LinAlgError, ValueError):
            return math.nan

    def sigma_distance(self, x: float, z: float) -> float:
        """The ``k`` of the predictive k-sigma ellipse through the ground point ``(x, z)``
        (inside the 2-sigma ellipse: ``<= 2``); NaN without a covariance."""
        return sigma_level(self.mahalanobis(x, z), self.end_n)

    def row(self) -> dict:
        """The ``predictions.csv`` row."""
        out = asdict(self)
        out["late"] = int(self.late)
        out["canopy_consistent"] = int(self.canopy_consistent)
        return out


CSV_COLUMNS = tuple(Prediction.__dataclass_fields__)


def ellipse_axes(cov: np.ndarray) -> tuple[float, float, float]:
    """1-sigma semi-axes (major, minor, m) and the major axis's angle from +x towards +z
    (rad) of a 2x2 covariance."""
    vals, vecs = np.linalg.eigh(np.asarray(cov, dtype=float))
    vals = np.clip(vals, 0.0, None)
    major = vecs[:, 1]
    return (
        float(math.sqrt(vals[1])),
        float(math.sqrt(vals[0])),
        float(math.atan2(major[1], major[0])),
    )


def _median(a: np.ndarray) -> float:
    return float(np.median(a)) if a.size else math.nan


def _quantiles(values: np.ndarray, q) -> np.ndarray:
    if not values.size:
        return np.full(len(q), math.nan)
    return np.quantile(values, q, method="inverted_cdf")


def summarise(
    rows: list[dict], undecided: np.ndarray, est_t: float, height: float, floor: float, settings
) -> dict:
    """The statistics of the sample rows (module docstring) as Prediction fields;
    ``undecided`` marks the samples still watching at the horizon."""
    n = len(rows)
    col = {k: np.array([r[k] for r in rows], dtype=float) for k in
           ("release_t", "release_x", "release_y", "release_z", "end_x", "end_z")}  # fmt: skip
    released = np.isfinite(col["release_t"])
    undecided = np.asarray(undecided, dtype=bool) & ~released
    failed = sum(1 for r, u in zip(rows, undecided, strict=True) if r["failure"] and not u)
    rt = col["release_t"][released]
    times = np.sort(np.concatenate([rt, np.full(int(undecided.sum()), math.inf)]))
    (mid,) = _quantiles(times, (0.5,))
    r, content = interval_rank(times.size)
    lo, hi = (times[r - 1], times[-r]) if times.size else (math.nan, math.nan)
    above = released & (col["release_y"] >= floor)
    p_floor = float(above.sum()) / n if n else 0.0
    p_best = float(above.sum() + undecided.sum()) / n if n else 0.0
    ends = np.isfinite(col["end_x"]) & np.isfinite(col["end_z"])
    e = np.column_stack([col["end_x"][ends], col["end_z"][ends]])
    if e.shape[0] >= 3:
        mean, cov = e.mean(axis=0), np.cov(e.T)
    else:
        mean, cov = np.full(2, math.nan), np.full((2, 2), math.nan)
    soon = float(np.count_nonzero(rt <= est_t + settings.cut_lead)) / n if n else 0.0
    if height < floor:
        rec, why = "abort", f"height {height:.1f} m is below the floor {floor:g} m"
    elif p_best < settings.abort_probability:
        rec, why = (
            "abort",
            (
                f"P(release above {floor:g} m) = {p_floor:.2f} (at most {p_best:.2f} with the "
                f"undecided samples) < {settings.abort_probability:g}"
            ),
        )
    elif not rt.size:
        rec, why = "wait", f"no release within the {settings.horizon:g} s horizon"
    elif soon >= 0.5:
        rec, why = (
            "cut",
            (
                f"criteria hold within {settings.cut_lead:g} s in {soon:.0%} of samples; "
                f"P(release above {floor:g} m) = {p_floor:.2f}"
            ),
        )
    else:
        rec, why = (
            "wait",
            (
                f"release in {mid - est_t:.2f} s ({content:.0%}: {lo - est_t:.2f} .. "
                f"{hi - est_t:.2f} s); "
                f"P(release above {floor:g} m) = {p_floor:.2f}"
                + (f" ({int(undecided.sum())} undecided)" if undecided.any() else "")
            ),
        )
    return {
        "samples": n,
        "released": int(released.sum()),
        "undecided": int(undecided.sum()),
        "failed": int(failed),
        "release_t": float(mid),
        "release_t_lo": float(lo),
        "release_t_hi": float(hi),
        "release_t_content": float(content) if times.size else math.nan,
        "horizon": float(est_t + settings.horizon),
        "release_x": _median(col["release_x"][released]),
        "release_y": _median(col["release_y"][released]),
        "release_z": _median(col["release_z"][released]),
        "floor_height": float(floor),
        "p_release_above_floor": p_floor,
        "end_x": float(mean[0]),
        "end_z": float(mean[1]),
        "end_sxx": float(cov[0, 0]),
        "end_sxz": float(cov[0, 1]),
        "end_szz": float(cov[1, 1]),
        "end_n": int(e.shape[0]),
        "recommendation": rec,
        "reason": why,
    }
