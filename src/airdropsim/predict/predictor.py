"""The live release predictor: one short Monte Carlo from each estimate, within a deadline.

``Predictor(scenario, settings).update(estimate) -> Prediction``.  By default the first
``ensemble_size`` members of the sample pool fly along the stream as an ensemble filter
(``predict/assimilate.py``): every estimate, predicted from or only observed, brings
them to its time and updates their state, the canopy's included, and their air; an
update's samples then start from those members, and steps 1 and 3 below are replaced
by it (``assimilate=False`` keeps them).  Each update

1. adds the estimate to the history and estimates the wind from its last
   ``wind_window`` seconds (``telemetry.wind_estimate``); the estimate is used when it is
   settled (each axis's drift between the window's halves within ``settled_drift``:
   under a settled canopy the ground velocity is the wind plus a zero-mean swing, while
   the carrier's decaying speed right after the opening is a trend), else each sample
   keeps its prior wind (the estimate updates the prior, ``predict/start.py``);
2. takes members of the sample pool (``predict/pool.py``) in an order drawn for the
   update and draws their start from the estimate (``predict/start.py``); with canopy
   stages, under the stage the stream is in (``predict/stages.py``: each member's
   parameters of that stage, its runs flying only the stages still ahead);
3. flies them on the compiled batch engine through the end point's phases of the Monte
   Carlo (``analysis.montecarlo.samples.plan_for``: the release watch, the mechanism
   delay, the folded fall or the wing deployment and pull-up), started at the estimate's
   time instead of the deployment; the release watch ends ``horizon`` seconds after the
   estimate at the latest (a sample still watching then is *undecided*: its release is
   later than the horizon, which bounds the cost of the early updates).  The floor of
   ``min_samples`` is flown in one engine call, then batches of ``batch`` samples (one
   per engine thread) while the next batch, costed as 1.5 times the slowest batch of
   this update so far (before the first, the floor's call per sample), still fits in
   the deadline less the time kept for the summary (twice the last summary's), up to
   ``max_samples``;
4. summarises them (``predict/prediction.py``): every prediction states its count;
5. checks the canopy against the drag area the stream measures
   (``predict/canopy_check.py``): an inconsistent canopy that no stage fits makes the
   advice ``wait``.  With canopy stages the check is made as each estimate comes,
   observed or predicted from (so before step 2): when the stage flown is inconsistent
   and another stage consistent, the stream is followed to that stage
   (``follow_canopy``, ``predict/stages.py``), and the samples fly it.

Reproducible: update ``u``'s sample ``k`` (its pool member and its normal draws) depends
only on ``(seed, u, k)`` (and, with the filter, on the members the stream before it
made), never on how the samples were batched, so a stream gives the
same predictions whenever the sample counts are the same; with ``min_samples =
max_samples`` the count is fixed and the predictions are the same on any machine.  An
update that misses its deadline (the floor alone took longer) is still returned,
marked ``late``.

Known limit: the release watch starts at the estimate; a dwell (``release.dwell``)
already partly held before it is not credited (the reference scenario's dwell is 0).
"""

from __future__ import annotations

import bisect
import math
import time
from dataclasses import dataclass, replace

import numba
import numpy as np

from airdropsim.analysis.montecarlo.samples import END_POINTS, plan_for, sample_rows
from airdropsim.integrate.engines import engine_for
from airdropsim.integrate.plan import Trigger, Watch
from airdropsim.integrate.runner import run_plan
from airdropsim.integrate.stage_events import opened_stage_params
from airdropsim.models import layout as L
from airdropsim.models.air import environment, turbulence_settings
from airdropsim.models.pointmass import drag_area
from airdropsim.models.registry import MODELS, get_model
from airdropsim.models.stages import stage_count, stage_inflation, stage_name, stage_params
from airdropsim.physics.environment import air_density, sample_environment, wind_velocity
from airdropsim.physics.wind import W_FROM_HEADING, W_SPEED
from airdropsim.predict.assimilate import EnsembleFilter
from airdropsim.predict.canopy_check import (
    CALM_AIR_CAVEAT,
    CanopyCheck,
    advice,
    judge,
    measure_drag_area,
)
from airdropsim.predict.gust import gust_model
from airdropsim.predict.pool import draw_pool
from airdropsim.predict.prediction import Prediction, summarise
from airdropsim.predict.settings import PredictorSettings, PredictorSettingsError
from airdropsim.predict.stages import StageTracker
from airdropsim.predict.start import N_NORMALS, SampleStarts, draw_starts, steady_wind
from airdropsim.scenario.schema import Scenario
from airdropsim.telemetry.estimate import Estimate, TelemetryError
from airdropsim.telemetry.wind_estimate import estimate_wind

__all__ = ["Predictor"]

#: A batch is costed at this many times the slowest batch of the update so far: under
#: load the wall time of equal batches varies by tens of per cent (measured: aiming at
#: 1.0 times put 6 % of the updates over a 200 ms deadline, by up to ~15 ms).
BATCH_MARGIN = 1.5
#: The time kept for summarising the samples: this many times the last summary's wall time.
RESERVE_FACTOR = 2.0
#: The reserve before any summary was timed, s.
FIRST_RESERVE = 0.01
#: Run categories of a sample still watching at the horizon (the release criteria, a
#: canopy stage's trigger): undecided, its release later than the horizon.
UNDECIDED = ("no_release", "no_stage")


class Predictor:
    """Release prediction from a stream of estimates (module docstring).

    Parameters
    ----------
    scenario : Scenario
        The flight's scenario with its ``[dispersion]`` (the parameter dispersion of the
        samples; its deployment draws do not matter, the start is the estimate).
    settings : PredictorSettings, optional

    Raises
    ------
    PredictorSettingsError
        For an end point or model the predictor cannot fly.
    """

    def __init__(self, scenario: Scenario, settings: PredictorSettings | None = None) -> None:
        self.settings = settings or PredictorSettings()
        st = self.settings
        if st.end_point not in END_POINTS:
            raise PredictorSettingsError(
                f"end_point: must be one of {', '.join(END_POINTS)}, got {st.end_point!r}"
            )
        spec = get_model(st.model)
        if spec.from_uav is None or spec.name not in ("multibody", "rigid", "pointmass"):
            raise PredictorSettingsError(f"model: {st.model!r} is not a descent model")
        if scenario.integrator.method != "RK45":
            raise PredictorSettingsError(
                f"integrator.method: the compiled engine is RK45 only, got "
                f"{scenario.integrator.method}"
            )
        if st.end_point == "level_flight" and scenario.mission.end_point != "level_flight":
            raise PredictorSettingsError(
                "end_point: level_flight needs mission.end_point = 'level_flight'"
            )
        self.scenario = scenario
        self.spec = MODELS[st.model]
        self.floor = (
            float(scenario.flight.pullup.min_height) if st.floor_height is None
            else float(st.floor_height)
        )  # fmt: skip
        self.plan = plan_for(st.end_point)
        # with the filter the pool holds the whole ensemble, however few samples fly
        size = max(st.max_samples, st.ensemble_size) if st.assimilate else st.max_samples
        self.pool = draw_pool(scenario, size, st.seed, self.plan.air_duration(scenario))
        self.engine = engine_for("batch", st.threads)
        prior = steady_wind(
            self.pool.envs.wind[:, W_SPEED], self.pool.envs.wind[:, W_FROM_HEADING]
        )[:, [0, 2]]
        self.prior_wind_cov = np.cov(prior.T) if self.pool.size > 2 else np.zeros((2, 2))
        dryden = turbulence_settings(scenario)
        self.gust_sigma = float(max(dryden.get("sigma_u", 0.0), dryden.get("sigma_v", 0.0)))
        self.gusts = gust_model(self.pool.scenarios) if st.condition_gusts else None
        self._t: list[float] = []
        self._v: list[np.ndarray] = []
        self.updates = 0
        #: samples per batch after the floor: one per engine thread unless set
        self.batch = st.batch or (numba.get_num_threads() if st.threads is None else st.threads)
        self._reserve = FIRST_RESERVE
        self._prior_wind = np.insert(prior.mean(axis=0), 1, 0.0)
        #: the canopy stage of the stream (``predict/stages.py``), or None without stages
        self.stages = (
            StageTracker(scenario, st.line_stretch_time, self._prior_wind)
            if scenario.parachute.stages else None
        )  # fmt: skip
        self._stage_params: dict[tuple[int, int, float], tuple[np.ndarray, float]] = {}
        #: the canopy check (``predict/canopy_check.py``): each stage's drag area and name
        nominal = [stage_params(scenario, k) for k in range(stage_count(scenario))]
        self.canopy_areas = np.array([drag_area(p) for p in nominal])
        self.canopy_names = [stage_name(scenario, k) for k in range(stage_count(scenario))]
        self._check_gust = float(max(dryden.get(k, 0.0) for k in ("sigma_u", "sigma_v", "sigma_w")))
        #: the canopy check allows no gust: the scenario has no turbulence, and a vertical
        #: gust reads as another canopy (``canopy_check.CALM_AIR_CAVEAT``)
        self.calm_air = self._check_gust == 0.0
        self._check_params = nominal[0]  # the nominal mass and gravity
        self._check_env = environment(scenario, 1.0)  # the nominal air's density
        self._first_open: float | None = None  # the first stage fully open, s
        #: the last estimate's time, wind and canopy check, and what it followed
        self._checked: tuple[float, tuple, CanopyCheck] | None = None
        self._followed = ""
        #: the ensemble filter of the stream (``predict/assimilate.py``), or None
        self.filter = EnsembleFilter(self, st.ensemble_size) if st.assimilate else None
        #: the pool members an update may fly: the ensemble's, or the whole pool
        self.capacity = self.pool.size if self.filter is None else self.filter.size

    # ------------------------------------------------------------------ the wind
    def wind(self) -> tuple[np.ndarray | None, np.ndarray | None, np.ndarray | None]:
        """The wind estimate of the history and which of its axes are settled.

        The window is the last ``wind_window`` seconds, or the whole history when it is
        shorter but at least ``min_wind_window``.  An axis (x, z) is settled when its
        drift between the window's halves is at most ``settled_drift``: right after the
        opening the carrier's decaying speed is a trend along the track, while the
        cross-track velocity has settled already.  Returns the mean (3,), its covariance
        (x, z) and the settled mask (2,), or ``(None, None, None)`` without a settled
        axis.
        """
        st = self.settings
        span = self._t[-1] - self._t[0] if self._t else 0.0
        if span < st.min_wind_window:
            return None, None, None
        try:
            est = estimate_wind(np.array(self._t), np.array(self._v), min(st.wind_window, span))
        except ValueError:
            return None, None, None
        settled = np.abs(est.drift) <= st.settled_drift
        if not settled.any():
            return None, None, None
        return est.wind, est.covariance, settled

    # ---------------------------------------------------------------- one update
    def observe(self, est: Estimate) -> None:
        """Add ``est`` to the history without predicting (e.g. between checkpoints).

        Raises
        ------
        TelemetryError
            If ``est`` is not later than the previous estimate.
        """
        self._observe(self._on_scenario_clock(est))

    def _on_scenario_clock(self, est: Estimate) -> Estimate:
        """``est`` on the scenario's clock: its time less ``settings.time_origin``."""
        origin = self.settings.time_origin
        return est if origin == 0.0 else replace(est, t=est.t - origin)

    def _observe(self, est: Estimate) -> None:
        if self._t and not est.t > self._t[-1]:
            origin = self.settings.time_origin
            raise TelemetryError(
                f"estimate at t = {est.t + origin:.6g} s does not follow "
                f"t = {self._t[-1] + origin:.6g} s"
            )
        self._t.append(est.t)
        self._v.append(np.asarray(est.velocity, dtype=float))
        if self._first_open is None:  # the first stage's filling from line stretch
            s = self.scenario
            airspeed = float(np.linalg.norm(self._v[-1] - self._prior_wind))
            fill = stage_inflation(s, 0, max(airspeed, 0.1)).fill_time
            reduced = s.inflation.model == "reduced_order"
            self._first_open = self.settings.line_stretch_time + (fill if reduced else 0.0)
        if self.stages is not None:
            self.stages.observe(est)
        if self.filter is not None:
            self.filter.step(est)
        if self.stages is not None and self.settings.follow_canopy:
            self._follow(est)

    def update(self, est: Estimate) -> Prediction:
        """The prediction from the estimate ``est`` (and the history before it).

        Raises
        ------
        TelemetryError
            If ``est`` is not later than the previous estimate.
        """
        start = time.perf_counter()
        est = self._on_scenario_clock(est)
        self._observe(est)
        st = self.settings
        u = self.updates
        self.updates += 1
        rng = np.random.default_rng([st.seed, u])
        order = rng.permutation(self.capacity)
        normals = rng.standard_normal((self.capacity, N_NORMALS))
        if self._checked is not None and self._checked[0] == est.t:
            _, wind, check = self._checked  # made as the estimate came (:meth:`_follow`)
        else:
            wind = self.wind()
            check = self.canopy_check(est, wind)
        followed, self._followed = self._followed, ""
        flown: list[_Flown] = []
        n, floor_wall, worst = 0, 0.0, 0.0
        most = min(st.max_samples, self.capacity)
        while n < most:
            # the floor is one call; then batches of one sample per thread while the
            # next batch, costed as the slowest batch of this update so far (before the
            # first, the floor's call per sample), with a margin, fits in what is left
            m = min(st.min_samples, most) if n == 0 else min(self.batch, most - n)
            cost = BATCH_MARGIN * (worst or floor_wall * m / st.min_samples)
            if n and time.perf_counter() - start + cost + self._reserve > st.deadline:
                break
            t0 = time.perf_counter()
            flown.append(self._fly(est, order[n : n + m], normals[n : n + m], wind))
            wall = time.perf_counter() - t0
            if n:
                worst = max(worst, wall)
            else:
                floor_wall = wall
            n += m
        t_sum = time.perf_counter()
        rows = [r for f in flown for r in f.rows]
        censored = np.concatenate([f.censored for f in flown])
        stats = summarise(rows, censored, est.t, float(est.position[1]), self.floor, st)
        stats["recommendation"], stats["reason"] = advice(
            check, self.canopy_names, stats["recommendation"], stats["reason"],
            calm=self.calm_air,
        )  # fmt: skip
        if followed:
            stats["reason"] = f"{followed}; {stats['reason']}"
        mean_wind = np.concatenate([f.wind for f in flown]).mean(axis=0)
        origin = st.time_origin
        if origin != 0.0:  # back on the stream's clock
            for key in ("release_t", "release_t_lo", "release_t_hi", "horizon"):
                stats[key] = stats[key] + origin
        latency = time.perf_counter() - start
        self._reserve = RESERVE_FACTOR * (latency - (t_sum - start))
        return Prediction(
            update=u,
            t=est.t + origin,
            height=float(est.position[1]),
            wind_x=float(mean_wind[0]),
            wind_z=float(mean_wind[2]),
            wind_source="ensemble" if self.filter is not None else _source(wind[2]),
            stage=self.canopy_names[check.flown],
            stage_source=self._stage_source(),
            drag_area_measured=check.measured,
            drag_area_expected=check.expected,
            canopy_consistent=check.consistent,
            latency=latency,
            deadline=st.deadline,
            late=latency > st.deadline,
            **stats,
        )

    # ------------------------------------------------------------- the canopy check
    def _follow(self, est: Estimate) -> None:
        """The canopy check as the estimate ``est`` comes (observed or predicted from,
        so the stage depends on the stream only), and the stream followed to the stage it
        measures (``follow_canopy``: the stage flown inconsistent, another one consistent;
        ``predict/stages.py``); the next prediction reports what was followed."""
        wind = self.wind()
        check = self.canopy_check(est, wind)
        st = self.settings
        k = check.match
        if not check.consistent and k != check.flown:
            fits = judge(check.measured, check.sigma, self.canopy_areas, k, st.canopy_sigmas)
            if fits.consistent:  # else no stage fits the stream: the advice waits
                before = self.canopy_names[check.flown]
                self.stages.follow(k, est, st.canopy_window)
                if self.filter is not None:
                    self.filter.follow_stages()
                self._followed = (
                    f"canopy: flying stage {self.canopy_names[k]!r}, which the stream "
                    f"measures (C_D S {check.measured:.3g} m^2 at t = "
                    f"{est.t + st.time_origin:.2f} s, {fits.sigma_flown:.2f} log sd), not "
                    f"{before!r} flown before" + (f", {CALM_AIR_CAVEAT}" if self.calm_air else "")
                )
                check = self.canopy_check(est, wind)
        self._checked = (est.t, wind, check)

    def _stage_source(self) -> str:
        """``stage_source``: ``rules`` (the stage the trigger rules open) or ``stream``
        (the stream measured it: a stage held or opened by :meth:`_follow`)."""
        tr = self.stages
        if tr is None or (tr.held is None and not tr.current.measured):
            return "rules"
        return "stream"

    def canopy_check(self, est: Estimate, wind) -> CanopyCheck:
        """The stream's drag area against the stage flown (``predict/canopy_check.py``),
        from the last ``canopy_window`` seconds once that stage is fully open for them
        (the first stage: its filling from line stretch at the first estimate's airspeed);
        ``wind`` is :meth:`wind`'s (its settled axes; the prior's mean and spread on the
        others)."""
        st = self.settings
        flown, t_open = 0, self._first_open
        if self.stages is not None and self.stages.index > 0:
            opening = self.stages.current
            flown, t_open = opening.index, opening.t + opening.fill_time
        start = est.t - st.canopy_window
        first = bisect.bisect_right(self._t, start - 1e-9)  # the window: the history's tail
        if start < t_open - 1e-9 or len(self._t) - first < 3 or not math.isfinite(st.canopy_sigmas):
            return CanopyCheck.unchecked(self.canopy_areas[flown], flown)
        mean, cov = self._prior_wind.copy(), self.prior_wind_cov.copy()
        if wind[0] is not None:  # the settled axes of the estimate, the prior's otherwise
            for i, axis in enumerate((0, 2)):
                if wind[2][i]:
                    mean[axis] = wind[0][axis]
                    cov[i, :] = cov[:, i] = 0.0
                    cov[i, i] = wind[1][i, i]
        p = self._check_params
        rho = air_density(self._check_env, float(est.position[1]))
        area, sigma = measure_drag_area(
            np.array(self._t[first:]), np.array(self._v[first:]), float(p[L.P_M_TOTAL]),
            float(p[L.P_GRAVITY]), float(rho), mean, cov, self._check_gust,
        )  # fmt: skip
        return judge(area, sigma, self.canopy_areas, flown, st.canopy_sigmas)

    # ------------------------------------------------------------- canopy stages
    def params(self, members: np.ndarray, t: float) -> tuple[np.ndarray, np.ndarray]:
        """The pool ``members``' parameters under the stream's canopy stage at ``t``,
        and the seconds of that stage's filling each has left (``predict/stages.py``):
        each member's own parameters of the stage (``models.stages.stage_params`` of its
        sample scenario: its draws of the stage's own fields and of ``[parachute]``), its
        filling from the stage's trigger at the member's own airspeed then (against its
        prior wind); the pool's parameters without stages."""
        return self.params_under(members, None if self.stages is None else self.stages.current, t)

    def params_under(self, members: np.ndarray, opening, t: float):
        """:meth:`params` under the stage ``opening`` (a ``StageOpening``, None: the
        first stage) at ``t``."""
        if opening is None or opening.index == 0:
            return self.pool.params[members], np.zeros(len(members))
        out, left = np.empty((len(members), self.pool.params.shape[1])), np.empty(len(members))
        for a, m in enumerate(members):
            key = (int(m), opening.index, opening.t)
            if key not in self._stage_params:
                wind = wind_velocity(
                    sample_environment(self.pool.envs, int(m)), opening.t, opening.height
                )
                v = self._v[_at_or_after(self._t, opening.t)]
                p, t_f, _ = opened_stage_params(
                    self.pool.scenarios[m], opening.index, opening.t,
                    float(np.linalg.norm(v - wind)),
                )  # fmt: skip
                if opening.measured and t_f > 0:  # filled when the stream measured it open
                    t_f = opening.fill_time
                    p[L.P_INFL_TF] = t_f  # 0: fully inflated (physics.inflation)
                self._stage_params[key] = (p, t_f)
            p, t_f = self._stage_params[key]
            out[a], left[a] = p, max(opening.t + t_f - t, 0.0)
        return out, left

    def _stage_now(self, run, fill_left: np.ndarray) -> None:
        """A run from the estimate: the stages the stream opened are behind it
        (``integrate/stage_events.py``: only later stages fire; one still filling
        finishes its inflation), with their records in its events."""
        tracker = self.stages
        k = tracker.index
        run.data["stage_opened"] = np.full(run.n, k)
        run.data["stage_t_ls"] = np.full(run.n, tracker.line_stretch_time)
        run.data["stage_t"] = np.full(run.n, tracker.current.t)
        run.data["stage_fill"] = np.asarray(fill_left, dtype=float).copy()
        if tracker.held is not None:  # the stream held this stage: no later one opens
            run.data["stage_last"] = np.full(run.n, tracker.held)
        records = [
            {"index": o.index, "name": o.name, "t": o.t, "height": o.height,
             "airspeed": o.airspeed, "fill_time": o.fill_time, "from_stream": True,
             "measured": o.measured}
            for o in tracker.openings
        ]  # fmt: skip
        for j in range(run.n):
            run.events[j]["stages"] = [dict(r) for r in records]

    def _fly(self, est: Estimate, members: np.ndarray, normals: np.ndarray, wind) -> _Flown:
        """Fly the pool ``members`` from ``est`` with their ``normals`` (one engine run)."""
        params, fill_left = self.params(members, est.t)
        starts = self.starts(est, members, normals, wind)

        def start_here(run) -> None:
            run.switch(self.spec)
            run.p[:] = params
            run.y[:] = starts.y
            run.t[:] = est.t
            run.data["p"] = params.copy()
            run.data["skip_front"] = True  # the mission's front is over
            if self.stages is not None:
                self._stage_now(run, fill_left)

        horizon = est.t + self.settings.horizon
        plan = replace(self.plan, start=start_here, phases=_watch_until(self.plan, horizon))
        scenarios = [self.pool.scenarios[k] for k in members]
        with np.errstate(all="ignore"):
            run = run_plan(plan, scenarios, self.spec.name, self.engine, envs=starts.envs)
        # undecided: still watching for the release, or for a canopy stage's trigger,
        # at the horizon
        censored = np.array(
            [run.category[j] in UNDECIDED and "ground_impact" not in run.events[j]
             for j in range(run.n)]
        )  # fmt: skip
        return _Flown(sample_rows(run, self.settings.end_point), censored, starts.wind)

    def starts(self, est: Estimate, members: np.ndarray, normals: np.ndarray, wind) -> SampleStarts:
        """The start of the pool ``members`` from ``est`` (``predict/start.py``); ``wind``
        is :meth:`wind`'s answer.  A subclass may replace it (the error budget of
        ``benchmarks/prediction_budget.py`` starts some samples from the truth).  With
        the ensemble filter: the members' analysed states and air."""
        if self.filter is not None:
            return self.filter.starts(members)
        return draw_starts(
            est, self.spec, self.params(members, est.t)[0], self.pool.envs.take(members), normals,
            self.settings, wind[0], wind[1], self.prior_wind_cov, self.gust_sigma,
            None if self.gusts is None else self.gusts.take(members), wind[2],
        )  # fmt: skip


@dataclass(frozen=True)
class _Flown:
    """The sample rows of one engine run, which were undecided, and their steady winds."""

    rows: list[dict]
    censored: np.ndarray
    wind: np.ndarray


def _at_or_after(times: list[float], t: float) -> int:
    """Index of the first of the sorted ``times`` at or after ``t`` (the last if none)."""
    return min(int(np.searchsorted(times, t)), len(times) - 1)


def _source(settled: np.ndarray | None) -> str:
    """``wind_source``: ``prior``, ``estimate`` (both axes) or ``estimate x``/``z``."""
    if settled is None:
        return "prior"
    return "estimate" if settled.all() else f"estimate {'x' if settled[0] else 'z'}"


def _watch_until(plan, horizon: float) -> tuple:
    """The plan's phases with the release watch, and the canopy stages' triggers before
    it, ending at ``horizon`` at the latest."""
    phases = []
    for ph in plan.phases:
        if ph.name == "descent" and isinstance(ph.stop, Watch | Trigger):
            first = ph.stop.horizon

            def until(run, idx, first=first):
                return np.minimum(first(run, idx), horizon)

            ph = replace(ph, stop=replace(ph.stop, horizon=until))
        phases.append(ph)
    return tuple(phases)
