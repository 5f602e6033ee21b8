"""The descent's unmeasured state and air, estimated from the stream by an ensemble filter.

A flight controller measures the UAV; it does not measure the canopy or the air.  The
predictor's sample pool is flown along with the stream as an ensemble (Evensen 1994):
member ``k`` is pool member ``k`` (its parameters, its own turbulence), started at the
first estimate as a prediction's samples start (``predict/start.py``: the measured UAV
with its errors, the canopy taut along the riser), then, at each later estimate,

1. **propagated** on the compiled engine from the previous estimate's time to this one
   (the descent model alone, no release watch);
2. **analysed** with the estimate: the UAV's ground velocity, attitude and body rates
   (what the model's ``uav_state`` reads; only the velocity for a model without an
   attitude) update every component of every member's state and its air at the UAV
   (ground axes) by the ensemble Kalman filter with perturbed observations,
   ``z_k += K (y + e_k - h(z_k))``, ``K = C_zh (C_hh + R)^-1`` from the ensemble's own
   anomalies.  A cross-covariance entry of ``C_zh`` whose ensemble correlation is
   within sampling noise (``|r| < 2 / sqrt(n - 1)``) is dropped (a localisation by
   significance): with tens of members a spurious correlation would otherwise drive
   the unobservable parts, the canopy's spin about its own axis for one.  The attitude
   enters as the small rotation from the measured attitude to the member's (ground
   axes).  Quaternion blocks are renormalised after the update.  ``R`` is the estimate's
   stated variances (at least :data:`SIGMA_FLOOR`); those of the attitude and the rates
   are multiplied by ``correlated_sigma_factor**2`` because their errors are correlated
   in time (Gauss-Markov attitude, a constant gyro bias) while the
   filter takes each estimate's error as new.
3. The member's **air** correction is a gust of its own process (``predict/gust.py``,
   ``AirCorrection``): it persists over the Dryden time constant and relaxes after it.
   It is written into the member's turbulence table for the window each propagation
   flies, and for the whole future when a prediction starts from the member.

An estimate the ensemble cannot explain (its mean innovation beyond
:data:`RESTART_SIGMAS` of the predicted spread on an observable: a model that does not
match the flight, a missed event) restarts the ensemble from it, as at the first
estimate, instead of an update that would throw the members off; ``restarts`` counts
them.

The position is not updated: the GNSS position error is correlated over a minute
(``telemetry/noise.py``), and nothing else measures it; each member keeps its position
drawn at the start, moved by its own velocity.

A prediction then flies members from their analysed states and air: the canopy's state
and the gust of now come from the history through the model, not from a rule of thumb.
Measured on truth flights in moderate turbulence (docs/prediction.md): the ensemble's
air at the UAV agrees with the truth's within a few tenths of a m/s per axis after two
seconds of history.

Reproducible: the observation errors of analysis ``i`` (from 1) are drawn from the seed
``(seed, 2, i)``, the start's errors from ``(seed, 2, 0, r + 1)`` after ``r`` restarts
(a last word that is not zero: numpy pads a shorter seed with zeros, so ``(seed, 2, 0,
0)`` would be update 2's ``(seed, 2)``), a failed member's new start from ``(seed, 2,
i, 1, m)`` with ``m`` the members re-drawn before; the stream and the seed fix every
member.

References
----------
Evensen, G., "Sequential data assimilation with a nonlinear quasi-geostrophic model
using Monte Carlo methods to forecast error statistics", *J. Geophys. Res.* 99(C5),
10143-10162, 1994.
Burgers, G., van Leeuwen, P. J. and Evensen, G., "Analysis scheme in the ensemble
Kalman filter", *Mon. Weather Rev.* 126, 1719-1724, 1998 (perturbed observations).
Hamill, T. M., Whitaker, J. S. and Snyder, C., "Distance-dependent filtering of
background error covariance estimates in an ensemble Kalman filter", *Mon. Weather Rev.*
129, 2776-2790, 2001 (spurious correlations of small ensembles).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.spatial.transform import Rotation

from airdropsim.integrate.plan import DESCENT, Phase, Plan, Until
from airdropsim.integrate.runner import run_plan
from airdropsim.integrate.stage_events import state_under_stage
from airdropsim.physics.environment import sample_environment, wind_velocity
from airdropsim.physics.rotation import quat_to_dcm_many
from airdropsim.predict.gust import AirCorrection, gust_time_constants
from airdropsim.predict.start import N_NORMALS, SampleStarts, draw_starts, stated_sigma
from airdropsim.telemetry.estimate import Estimate

__all__ = ["EnsembleFilter"]

#: Seed stream of the analyses' observation errors (the updates use ``(seed, u)``).
SEED_STREAM = 2
#: An estimate whose mean innovation exceeds this many sigmas of its predicted spread
#: (ensemble plus measurement) on any observable restarts the ensemble from it.
RESTART_SIGMAS = 8.0
#: The least measurement sigma the analysis uses (m/s, rad, rad/s).
SIGMA_FLOOR = 1e-6


class EnsembleFilter:
    """The sample pool flown along the stream and analysed at each estimate.

    Parameters
    ----------
    predictor : Predictor
        Its pool (members ``0 .. size - 1``), descent model, engine, settings and plan's
        air duration are used.
    size : int
        Number of members.
    """

    def __init__(self, predictor, size: int) -> None:
        self.pred = predictor
        self.size = int(size)
        self.members = np.arange(self.size)
        self.params = predictor.pool.params[: self.size]
        #: the canopy stage the members fly (``predict/stages.py``; 0 without stages)
        self.stage = 0
        self.scenarios = predictor.pool.scenarios[: self.size]
        self.spec = predictor.spec
        self.t: float | None = None
        self.y: np.ndarray | None = None
        self.envs = None
        self.analyses = 0
        self.restarts = 0
        #: members started again from an estimate after they failed
        self.redrawn = 0
        #: the largest |mean innovation| / predicted sigma of the last analysis
        self.innovation_sigmas = 0.0
        self.correction: AirCorrection | None = None
        self.tau = gust_time_constants(self.scenarios)
        r0 = self.spec.state.blocks[_position_block(self.spec)][0]
        self._position = slice(r0, r0 + 3)
        self._quats = [
            (start, start + length)
            for name, (start, length) in self.spec.state.blocks.items()
            if name.startswith("quat")
        ]

    # ------------------------------------------------------------------ the stream
    def step(self, est: Estimate) -> None:
        """Bring the ensemble to ``est``: start it, or propagate it and analyse."""
        if self.y is None:
            self._start(est)
            return
        self._propagate(est)
        self._analyse(est)

    def starts(self, members: np.ndarray) -> SampleStarts:
        """The members' states and air from now on (copies), as a prediction's sample
        starts."""
        envs = self.envs.take(members)
        self.correction.write(envs, members, self.t, math.inf)
        return SampleStarts(self.y[members].copy(), envs, self.air(members))

    def air(self, members: np.ndarray | None = None) -> np.ndarray:
        """The air at the UAV now of the ``members`` (default all), ground axes (k, 3), m/s."""
        idx = self.members if members is None else np.asarray(members)
        h = self.y[idx, self._position.start + 1]
        return np.array(
            [
                wind_velocity(sample_environment(self.envs, j), self.t, hj)
                for j, hj in zip(idx, h, strict=True)
            ]
        )

    # ------------------------------------------------------------------ the parts
    def _start(self, est: Estimate) -> None:
        p = self.pred
        self.params = p.params(self.members, est.t)[0]
        self.stage = 0 if p.stages is None else p.stages.index
        s = self._drawn(est, self.members, [0, self.restarts + 1])
        self.y, self.envs, self.t = s.y, s.envs, est.t
        self.correction = AirCorrection(self.envs, self.tau)
        self.correction.t = est.t

    def _propagate(self, est: Estimate) -> None:
        """Fly the members to ``est``'s time, through the canopy stages the stream opened
        since the last estimate (each member's state rebuilt under the stage at its
        trigger, as the simulation's stage event does); members that fail start again
        from ``est``."""
        failed = np.zeros(self.size, dtype=bool)
        tracker = self.pred.stages
        while tracker is not None and self.stage < tracker.index:
            opening = tracker.openings[self.stage + 1]
            if opening.t > self.t:
                failed |= ~self._fly_to(min(opening.t, est.t))
            self._stage_change(opening, failed)
        if est.t > self.t:
            failed |= ~self._fly_to(est.t)
        if failed.any():
            self._redraw(est, np.flatnonzero(failed))

    def follow_stages(self) -> None:
        """The stream revised the canopy stage (``predict/stages.py``,
        ``StageTracker.follow``): each member's state is rebuilt now under its parameters
        of the stage the stream measures, as at a stage's trigger."""
        if self.y is not None:
            self._stage_change(self.pred.stages.current, np.zeros(self.size, dtype=bool))

    def _stage_change(self, opening, failed: np.ndarray) -> None:
        p_new = self.pred.params_under(self.members, opening, self.t)[0]
        for j in np.flatnonzero(~failed):
            self.y[j] = state_under_stage(self.spec, self.y[j], self.params[j], p_new[j])
        self.params = p_new
        self.stage = opening.index

    def _fly_to(self, t1: float) -> np.ndarray:
        """Fly the members from ``self.t`` to ``t1``; returns which did not fail."""
        p = self.pred
        y0, t0, params, spec = self.y, self.t, self.params, self.spec
        self.correction.write(self.envs, self.members, t0, t1)

        def start(run) -> None:
            run.switch(spec)
            run.p[:] = params
            run.y[:] = y0
            run.t[:] = t0
            run.data["p"] = params.copy()
            run.data["skip_front"] = True

        def until(run, idx):
            return np.full(len(idx), t1)

        plan = Plan("assimilate", (Phase("descent", DESCENT, Until(until)),), start,
                    lambda s: math.inf, p.plan.air_duration, "propagated")  # fmt: skip
        with np.errstate(all="ignore"):
            run = run_plan(plan, self.scenarios, spec.name, p.engine, envs=self.envs)
        self.y, self.t = run.y.copy(), t1
        return run.alive & np.all(np.isfinite(run.y), axis=1)

    def _redraw(self, est: Estimate, failed: np.ndarray) -> None:
        """The ``failed`` members (ground contact, a numerical failure: no state at the
        estimate's time) start again from ``est``, as at the first estimate, with their own
        parameters and prior air; the analysis then pulls them in with the others."""
        # (seed, 2, i, 1, m): i the next analysis, m the members re-drawn before
        s = self._drawn(est, failed, [self.analyses + 1, 1, self.redrawn])
        self.redrawn += int(failed.size)
        self.y[failed] = s.y
        for mine, prior in zip(self.envs, s.envs, strict=True):
            mine[failed] = prior
        self.correction.forget(failed)

    def _drawn(self, est: Estimate, members: np.ndarray, stream: list[int]) -> SampleStarts:
        """The ``members``' starts from ``est`` as at the first estimate (their own
        parameters and prior air), their normals drawn from ``(seed, 2, *stream)``."""
        p = self.pred
        rng = np.random.default_rng([p.settings.seed, SEED_STREAM, *stream])
        normals = rng.standard_normal((len(members), N_NORMALS))
        return draw_starts(
            est, self.spec, self.params[members], p.pool.envs.take(members), normals,
            p.settings, None, None, p.prior_wind_cov, p.gust_sigma,
        )  # fmt: skip

    def _observed(self, est: Estimate):
        """Each member's observables ``h`` (n, k) and the measured values ``m`` (k,)
        with their 1-sigma (k,): velocity, then attitude and rates when it rotates."""
        st = self.pred.settings
        uav = [self.spec.uav_state(self.y[j], self.params[j]) for j in range(self.size)]
        v = np.array([u.v for u in uav])
        sig_v = stated_sigma(est.velocity_sigma, st.velocity_sigma)
        if not self.spec.rotates:
            return v, est.velocity, sig_v
        dcm = quat_to_dcm_many(np.array([u.e for u in uav]))
        att = Rotation.from_matrix(dcm @ est.dcm.T).as_rotvec()  # measured -> member
        w = np.array([u.w for u in uav])
        f = st.correlated_sigma_factor
        sig = np.concatenate([
            sig_v, f * stated_sigma(est.attitude_sigma, st.attitude_sigma),
            f * stated_sigma(est.rate_sigma, st.rate_sigma),
        ])  # fmt: skip
        return (
            np.hstack([v, att, w]),
            np.concatenate([est.velocity, np.zeros(3), est.body_rates]),
            sig,
        )

    def _analyse(self, est: Estimate) -> None:
        n = self.y.shape[0]
        air = self.air()
        z = np.hstack([self.y, air])
        h, m, sig = self._observed(est)
        sig = np.maximum(sig, SIGMA_FLOOR)  # an exact source (sigma 0) keeps C_hh + R regular
        za = z - z.mean(axis=0)
        ha = h - h.mean(axis=0)
        c_zh = za.T @ ha / (n - 1)
        sd_z = np.sqrt(np.einsum("ij,ij->j", za, za) / (n - 1))
        sd_h = np.sqrt(np.einsum("ij,ij->j", ha, ha) / (n - 1))
        with np.errstate(invalid="ignore", divide="ignore"):
            r = c_zh / np.outer(sd_z, sd_h)
        c_zh = np.where(np.abs(np.nan_to_num(r)) >= 2.0 / math.sqrt(n - 1), c_zh, 0.0)
        c_hh = ha.T @ ha / (n - 1)
        spread = np.sqrt(np.diag(c_hh) + sig**2)
        self.innovation_sigmas = float(np.max(np.abs(m - h.mean(axis=0)) / spread))
        if self.innovation_sigmas > RESTART_SIGMAS:
            # the members cannot explain the estimate (a model that does not match the
            # flight, an event the stream missed): a linear update would throw them
            # off, so the ensemble starts again from the estimate
            self.restarts += 1
            self._start(est)
            return
        gain = np.linalg.solve(c_hh + np.diag(sig**2), c_zh.T).T
        gain[self._position, :] = 0.0  # the GNSS error is correlated over a minute
        rng = np.random.default_rng([self.pred.settings.seed, SEED_STREAM, self.analyses + 1])
        self.analyses += 1
        innovation = m + rng.standard_normal((n, m.size)) * sig - h
        z = z + innovation @ gain.T
        y = z[:, : self.y.shape[1]]
        for a, b in self._quats:
            y[:, a:b] /= np.linalg.norm(y[:, a:b], axis=1)[:, None]
        self.y = np.ascontiguousarray(y)
        self.correction.add(self.t, z[:, -3:] - air)


def _position_block(spec) -> str:
    """The state block holding the position whose height the air is read at."""
    return next(name for name in spec.state.blocks if name.startswith("r_"))
