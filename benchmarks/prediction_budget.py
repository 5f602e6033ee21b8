"""Error budget of the release-time prediction one second ahead: which unknown dominates.

Truth flights as in ``benchmarks/prediction.py`` (``predict/calibration.py``), but of
campaign seed ``--truth-seed`` (default 2000), so that no choice made from this budget
is scored on the flights of seed 1000 that the benchmark and the acceptance test score.
At one second before each true release a predictor (32 samples fixed, seed 7) predicts
from the history; each *variant* hands it the truth in place of some of what it cannot
know:

* ``noise``: the telemetry without noise, and the predictor's sigmas zero (the canopy
  is still estimated from the UAV's attitude and the airflow);
* ``state``: every sample starts from the flight's own full state at the estimate (the
  UAV and the canopy, the swivel, the canopy's modes);
* ``params``: every sample has the flight's own parameters (its drawn scenario);
* ``air``: every sample flies the flight's own air (steady wind and turbulence table)
  and keeps it (no wind update from the history);
* ``air now``: every sample's own air, corrected to the flight's air at the UAV at the
  estimate as a gust of its own process (``predict/gust.py``, ``AirCorrection``): the
  air of now known, its future drawn given it;
* ``u future`` / ``vw future`` (with ``air now``): besides, from the estimate on, the
  component of every sample's air along the flight's ``u`` gust axis (its mean wind) /
  across it and vertical replaced by the flight's own, at the UAV's height at the
  estimate: which gust's future the remaining error comes from;
* ``vw past`` (with ``air now``): from the estimate on, every sample's v and w gusts
  drawn from the Dryden process given the flight's whole v and w gust history up to
  the estimate (a Kalman filter on their exact two-state shaping filters, MIL-F-8785C;
  the flight's steady wind kept), not only their value now: what the v and w past can
  tell beyond their value.

These rows run the predictor without its ensemble filter (``assimilate=False``: the
samples start from the estimate); the row ``filter`` is the default predictor, which
estimates the canopy and the air from the history.  The row ``state+params+air now`` is
the predictability limit of the check: everything about the flight known up to the
estimate, only the gusts to come unknown.

The row ``conditioned gusts`` is the predictor without the filter but with the gust
conditioning on the window-mean wind (``predict/gust.py``); the other rows are without it.

Prints, for each variant, the median absolute error of the median release time, the
fraction of flights within 0.3 s, the fraction whose interval contains the truth, and
the median interval width.  With everything known the samples are copies of the truth
flight, so that row checks the harness (errors ~0).

    python benchmarks/prediction_budget.py [--flights 16] [--truth-seed 2000]
                                           [--wind-window 5] [--variants N]
                                           [--rows 2,6] [--samples 32]
                                           [--setting NAME=VALUE]

It also prints how well the gusts' own past forecasts them one lead ahead (the root mean
square error over ``--forecast-series`` simulated Dryden series of the flights'
intensity and time constant): the gust's value now, scaled by its correlation, against
the optimal forecast from its whole past (a Kalman filter on the exact shaping filter).
"""

from __future__ import annotations

import argparse
import os
import time
from dataclasses import replace

import numpy as np

from airdropsim.models.air import turbulence_settings
from airdropsim.models.params import pack_params
from airdropsim.physics.dryden import (
    _discretize,
    _filter_first_order,
    _filter_second_order,
    _stationary_root,
    dryden_series,
)
from airdropsim.physics.environment import sample_environment, wind_velocity
from airdropsim.predict import Predictor, PredictorSettings
from airdropsim.predict.calibration import check_at, truth_flight
from airdropsim.predict.gust import (
    AirCorrection,
    gust_model,
    gust_time_constants,
    gust_u_heading,
)
from airdropsim.predict.pool import SamplePool
from airdropsim.predict.start import SampleStarts
from airdropsim.scenario.load import reference_scenario

VARIANTS = (
    ("filter",),
    ("state", "params", "air now"),
    ("state", "params", "air now", "u future"),
    ("state", "params", "air now", "vw future"),
    ("state", "params", "air now", "vw past"),
    ("conditioned gusts",),
    (),
    ("noise",),
    ("state",),
    ("params",),
    ("air",),
    ("params", "air"),
    ("state", "params"),
    ("state", "air"),
    ("state", "params", "air"),
)


class KnowingPredictor(Predictor):
    """A predictor told the truth flight's ``known`` parts (module docstring)."""

    def __init__(self, scenario, settings, flight, known) -> None:
        super().__init__(scenario, settings)
        self.flight, self.known = flight, known
        n = self.pool.size
        if "params" in known:
            s = flight.scenario
            p = np.repeat(pack_params(s)[None, :], n, axis=0)
            self.pool = SamplePool([s] * n, p, self.pool.envs, self.pool.indices)
            self.gusts = gust_model(self.pool.scenarios) if self.gusts is not None else None
        if "air" in known:
            self.pool = replace(self.pool, envs=flight.envs.take(np.zeros(n, dtype=int)))
        self.state_dt = 0.0
        self.tau = gust_time_constants(self.pool.scenarios)

    def wind(self):
        return (None, None, None) if "air" in self.known else super().wind()

    def starts(self, est, members, normals, wind) -> SampleStarts:
        s = super().starts(est, members, normals, wind)
        y = s.y
        if "state" in self.known:
            t, rows = self.flight.states
            j = int(np.argmin(np.abs(t - est.t)))
            self.state_dt = max(self.state_dt, abs(float(t[j]) - est.t))
            y = np.repeat(rows[j][None, :], len(members), axis=0)
        if "air now" in self.known:
            envs = s.envs
            truth = wind_velocity(sample_environment(self.flight.envs, 0), est.t, y[0, 1])
            own = np.array([wind_velocity(sample_environment(envs, k), est.t, y[k, 1])
                            for k in range(len(members))])  # fmt: skip
            corr = AirCorrection(envs, None if self.tau is None else self.tau[members])
            corr.t = est.t
            corr.add(est.t, truth[None, :] - own)
            corr.write(envs, np.arange(len(members)), est.t, np.inf)
            axes = [a for a, key in ((0, "u future"), (1, "vw future"), (2, "vw future"))
                    if key in self.known]  # fmt: skip
            if axes:
                self._future(envs, est.t, y[0, 1], axes)
            if "vw past" in self.known:
                self._vw_from_past(envs, est.t, y[0, 1])
        return SampleStarts(y, s.envs, s.wind)

    def _vw_from_past(self, envs, t_now, height) -> None:
        """From ``t_now`` on, every sample's v and w air: the flight's steady wind plus a
        gust drawn given the flight's v and w gust rows up to ``t_now`` (class doc)."""
        rng = np.random.default_rng([7, 3])
        fenv = self.flight.envs
        d = turbulence_settings(self.flight.scenario)
        dt = float(fenv.turb_dt[0])
        basis = self._truth_axes()
        truth_gust = fenv.turbulence[0, : int(fenv.turb_rows[0])] @ basis.T  # (k, uvw)
        # the last row at or before the estimate (its time, not past it by rounding)
        k_now = int(np.floor((t_now - float(fenv.turb_t0[0])) / dt + 1e-9))
        truth_env = sample_environment(fenv, 0)
        t_knot = float(fenv.turb_t0[0]) + dt * k_now
        steady = basis @ wind_velocity(truth_env, t_knot, height) - truth_gust[k_now]
        n = envs.wind.shape[0]
        future = {}
        for axis in (1, 2):
            phi, q, c, p0 = _shaping_filter(d, axis, dt)
            x, cov = _given_rows(truth_gust[: k_now + 1, axis], phi, q, c, p0)
            root = np.linalg.cholesky(0.5 * (cov + cov.T) + 1e-18 * np.eye(2))
            q_root = np.linalg.cholesky(q + 1e-18 * np.eye(2))
            xs = x[None, :] + rng.standard_normal((n, 2)) @ root.T
            rows = int(envs.turb_rows[0])
            series = np.empty((n, rows - k_now))
            for r in range(rows - k_now):
                if r:
                    xs = xs @ phi.T + rng.standard_normal((n, 2)) @ q_root.T
                series[:, r] = xs @ c
            future[axis] = series
        for k in range(n):
            own_env = sample_environment(envs, k)
            t0k, dtk = float(envs.turb_t0[k]), float(envs.turb_dt[k])
            for r in range(k_now, int(envs.turb_rows[k])):
                j = r - k_now
                if j >= future[1].shape[1]:
                    break
                t_r = t0k + dtk * r
                own = basis @ wind_velocity(own_env, t_r, height)
                delta = np.zeros(3)
                for axis in (1, 2):
                    delta[axis] = steady[axis] + future[axis][k, j] - own[axis]
                envs.turbulence[k, r] += basis.T @ delta

    def _truth_axes(self) -> np.ndarray:
        """Rows u, v, w of the flight's gust axes in ground axes (x, up, z): u along its
        steady wind, v across, w vertical (up).  The samples' own steady winds point
        elsewhere, so the truth's axes are used for every sample."""
        heading = gust_u_heading(self.flight.envs)[0]
        c, s = np.cos(heading), np.sin(heading)
        return np.array([[c, 0.0, s], [-s, 0.0, c], [0.0, 1.0, 0.0]])

    def _future(self, envs, t_now, height, axes) -> None:
        """From ``t_now`` on, the gust axes ``axes`` (0 u, 1 v, 2 w) of every sample's
        air made the flight's own at ``height`` (the tables' rows at and after ``t_now``)."""
        truth_env = sample_environment(self.flight.envs, 0)
        basis = self._truth_axes()
        for k in range(envs.wind.shape[0]):
            rows = int(envs.turb_rows[k])
            dt = float(envs.turb_dt[k])
            k0 = int(np.ceil((t_now - envs.turb_t0[k]) / dt))
            own_env = sample_environment(envs, k)
            for r in range(k0, rows):
                t_r = float(envs.turb_t0[k]) + dt * r
                delta = basis @ (wind_velocity(truth_env, t_r, height)
                                 - wind_velocity(own_env, t_r, height))  # fmt: skip
                keep = np.zeros(3)
                keep[axes] = delta[axes]
                envs.turbulence[k, r] += basis.T @ keep


def _shaping_filter(d, axis, dt):
    """The exact discretisation ``(phi, q, c, p0)`` over ``dt`` of gust ``axis``'s
    MIL-F-8785C shaping filter (0 u: first order; 1 v, 2 w: second order) for the
    turbulence settings ``d`` (``models.air.turbulence_settings``), with the filter
    state's stationary covariance ``p0`` (closed form of the Lyapunov equation)."""
    sigma, length = float(d["sigma_" + "uvw"[axis]]), float(d["length_" + "uvw"[axis]])
    v = float(d["airspeed"])
    make = _filter_first_order if axis == 0 else _filter_second_order
    a, b, c = make(sigma, length, v)
    root = _stationary_root(a, b)
    phi, q = _discretize(a, b, dt)
    return phi, q, c, root @ root.T


def _given_rows(rows, phi, q, c, p0):
    """Mean and covariance of the shaping filter's state at the last of the exactly
    observed output ``rows`` (a Kalman filter from the stationary start, a tiny
    measurement variance)."""
    x, cov = np.zeros(len(c)), p0.copy()
    for k, value in enumerate(rows):
        if k:
            x, cov = phi @ x, phi @ cov @ phi.T + q
        gain = cov @ c / (c @ cov @ c + 1e-12)
        x = x + gain * (value - c @ x)
        cov = cov - np.outer(gain, c @ cov)
    return x, cov


def gust_forecast_errors(scenario, lead, n_series, seed=11):
    """RMS error (m/s) of forecasting each Dryden gust ``lead`` s ahead from its value now
    (``rho(lead) g(now)``, what ``AirCorrection`` uses) and from its whole past (the
    Kalman-filter mean on the exact discretised shaping filter), over ``n_series``
    simulated series of 4 s of past; ``(axis, value-only, whole past)`` per axis."""
    d = turbulence_settings(scenario)
    v, dt = float(d["airspeed"]), 0.1
    rng = np.random.default_rng(seed)
    k_now, k_lead = 40, int(round(lead / dt))
    params = [float(d[k]) for k in
              ("sigma_u", "sigma_v", "sigma_w", "length_u", "length_v", "length_w")]  # fmt: skip
    series = [dryden_series(rng, dt * (k_now + k_lead), dt, v, params)[1]
              for _ in range(n_series)]  # fmt: skip
    out = []
    for axis, name in enumerate("uvw"):
        tau, s = params[3 + axis] / v, lead
        rho = np.exp(-s / tau) * (1.0 if axis == 0 else 1.0 - s / (2.0 * tau))
        phi, q, c, p0 = _shaping_filter(d, axis, dt)
        ahead = np.linalg.matrix_power(phi, k_lead)
        e_value, e_past = [], []
        for g in series:
            x, _ = _given_rows(g[: k_now + 1, axis], phi, q, c, p0)
            truth = g[k_now + k_lead, axis]
            e_value.append(truth - rho * g[k_now, axis])
            e_past.append(truth - c @ (ahead @ x))
        out.append((name, float(np.sqrt(np.mean(np.square(e_value)))),
                    float(np.sqrt(np.mean(np.square(e_past))))))  # fmt: skip
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--flights", type=int, default=16)
    ap.add_argument("--truth-seed", type=int, default=2000)
    ap.add_argument("--samples", type=int, default=32)
    ap.add_argument("--lead", type=float, default=1.0)
    ap.add_argument("--wind-window", type=float, default=PredictorSettings.wind_window)
    ap.add_argument("--variants", type=int, default=len(VARIANTS), help="the first N rows")
    ap.add_argument("--rows", default="", help="these rows only (1-based, comma-separated)")
    ap.add_argument("--forecast-series", type=int, default=2000)
    ap.add_argument(
        "--setting",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="a PredictorSettings field for every row (a number), repeatable",
    )
    args = ap.parse_args()
    base = reference_scenario(["wind.turbulence=moderate"])
    fixed = {"seed": 7, "min_samples": args.samples, "max_samples": args.samples,
             "wind_window": args.wind_window}  # fmt: skip
    fixed.update({k: float(v) for k, v in (item.split("=", 1) for item in args.setting)})
    exact = {k: (0.0, 0.0, 0.0) for k in
             ("position_sigma", "velocity_sigma", "attitude_sigma", "rate_sigma")}  # fmt: skip
    load0, cpu0, wall0 = os.getloadavg()[0], time.process_time(), time.perf_counter()
    flights = [f for k in range(args.flights) if (f := truth_flight(base, args.truth_seed, k))]
    picked = [int(i) for i in args.rows.split(",")] if args.rows else []
    if any(not 1 <= i <= len(VARIANTS) for i in picked):
        ap.error(f"--rows: each row must be 1..{len(VARIANTS)}, got {args.rows}")
    rows = [VARIANTS[i - 1] for i in picked] or None
    results = {v: [] for v in (rows or VARIANTS[: args.variants])}
    worst_dt = 0.0
    for f in flights:
        for v in results:
            noisefree = "noise" in v
            settings = PredictorSettings(
                **fixed, **(exact if noisefree else {}),
                condition_gusts="conditioned gusts" in v, assimilate="filter" in v,
            )  # fmt: skip
            pred = KnowingPredictor(base, settings, f, () if "filter" in v else v)
            c = check_at(pred, replace(f, telemetry=f.exact) if noisefree else f, args.lead)
            if c is None:
                continue
            worst_dt = max(worst_dt, pred.state_dt)
            p = c.prediction
            results[v].append((c.release_error, c.covered, p.release_t_hi - p.release_t_lo))
    n = len(next(iter(results.values())))
    print(f"{len(flights)} truth flights of seed {args.truth_seed}, {n} scored at "
          f"{args.lead:g} s before the release, {args.samples} samples, wind window "
          f"{args.wind_window:g} s")  # fmt: skip
    print(f"(truth state taken from the row nearest the estimate: at most {worst_dt:.3f} s off)")
    print(f"{'known':32s} {'median |err| s':>14s} {'within 0.3 s':>13s} {'covered':>8s} "
          f"{'width s':>8s}")  # fmt: skip
    for v, res in results.items():
        err = np.abs([r[0] for r in res])
        width = np.array([r[2] for r in res])
        print(f"{'+'.join(v) or 'nothing (baseline)':32s} {np.median(err):14.2f} "
              f"{np.mean(err <= 0.3):12.0%} {np.mean([r[1] for r in res]):8.0%} "
              f"{np.median(width):8.2f}")  # fmt: skip
    if args.forecast_series:
        print(f"gust forecast {args.lead:g} s ahead, RMS error over {args.forecast_series} "
              f"Dryden series (m/s): axis, from its value now, from its whole past")  # fmt: skip
        for name, e_value, e_past in gust_forecast_errors(base, args.lead, args.forecast_series):
            print(f"  {name}: {e_value:.3f}  {e_past:.3f}")
    print(
        f"load average before {load0:.2f}, after {os.getloadavg()[0]:.2f}; "
        f"{time.process_time() - cpu0:.0f} s CPU, {time.perf_counter() - wall0:.0f} s wall"
    )


if __name__ == "__main__":
    main()
