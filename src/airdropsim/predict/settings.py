"""The settings of a live release predictor (``airdropsim predict``; docs/prediction.md)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["MIN_SAMPLES", "PredictorSettings", "PredictorSettingsError"]

#: The least floor of the sample count: an end-point covariance of two dimensions needs
#: more than two points for its predictive ellipse (``predict/prediction.py``).
MIN_SAMPLES = 3
#: Fewest ensemble-filter members: the localisation keeps a covariance only when its
#: correlation passes 2 / sqrt(n - 1), which is 0.52 at 16 members and above 1 below 6.
MIN_ENSEMBLE = 16


class PredictorSettingsError(ValueError):
    """A bad predictor setting (one line naming the setting and the rule; exit 2)."""


@dataclass(frozen=True)
class PredictorSettings:
    """What a :class:`~airdropsim.predict.predictor.Predictor` is asked to do.

    Attributes
    ----------
    seed : int
        Seed of every draw; update ``u``'s sample ``k`` depends only on ``(seed, u, k)``
        and, with the ensemble filter, on the stream before it.
    model : str
        Descent model of the samples (a registry name).
    end_point : str
        ``"folded_fall"`` (impact of the folded UAV) or ``"level_flight"``.
    deadline : float
        Wall time an update may take, s (default 0.2).
    min_samples, max_samples : int
        Range of the sample count: the floor ``min_samples`` is always flown (in one
        engine call), then batches of ``batch`` samples while the next fits the
        deadline, up to ``max_samples``; equal values fix the count (reproducible on
        any machine).
    batch : int or None
        Samples per batch after the floor (None: one per engine thread).
    floor_height : float or None
        Height above ground the release must come above, m (None: the scenario's
        ``flight.pullup.min_height``).
    abort_probability : float
        Below this probability of a release above the floor the advice is ``abort``.
    cut_lead : float
        ``cut`` when at least half of the samples release within this many seconds of
        the estimate (one update period at 10 Hz), s.
    wind_window : float
        Length of the history window of the wind estimate, s.
    min_wind_window : float
        A history shorter than ``wind_window`` but at least this long is used whole, s.
    settled_drift : float
        A horizontal axis of the wind window is settled when its drift (second half's
        mean minus the first's) is at most this, m/s; only settled axes are used.
    air_sigma : float
        Allowance for the air-relative velocity's direction when the canopy's direction
        is estimated from the airflow, m/s: the gust and the swing, which the wind
        estimate does not resolve (``telemetry.canopy_estimate``).
    condition_gusts : bool
        With a settled wind estimate, condition each sample's gust of now on it (the
        gust persists: ``predict/gust.py``); False (the default): each sample keeps its
        own draw.  Off because in short descents the window is not settled in time and
        its lagging mean made the predictions worse (docs/prediction_limit.md, the error budget).
    assimilate : bool
        Fly the sample pool along the stream as an ensemble and estimate the canopy's
        state and the air from the history through the model (``predict/assimilate.py``;
        the default); False: each update starts its samples from the estimate with the
        canopy taut along the riser and the window-mean wind (``predict/start.py``).
    ensemble_size : int
        Members of the ensemble filter (the first of the sample pool, which then holds
        at least this many; at least :data:`MIN_ENSEMBLE`); an update flies at most this
        many samples when the filter is on.  Every member is flown along the stream at
        each estimate, so the filter's cost per estimate grows with it.
    correlated_sigma_factor : float
        The filter's attitude and rate sigmas are the estimate's times this factor: their
        errors are correlated in time (Gauss-Markov attitude, a constant gyro bias), while
        the filter takes each estimate's error as new.
    horizon : float
        The release watch ends this long after the estimate at the latest, s (a later
        release is reported as beyond the horizon).
    position_sigma, velocity_sigma, attitude_sigma, rate_sigma : tuple of float
        1-sigma used when an estimate does not state its own (ground axes; m, m/s, rad
        about the ground axes, rad/s about the body axes): the stated figures of the
        telemetry noise model (docs/telemetry.md, The noise model).
    time_origin : float
        The scenario's t = 0 (the ``[deployment]`` state, or the ejection of a mission)
        on the stream's clock, s.  The predictor works on the scenario's clock, ``t -
        time_origin`` (the inflation schedule, the turbulence tables and the run's time
        limit ``integrator.t_end`` are on it), and reports its times on the stream's.
        0 for the simulator's telemetry; a flight controller's clock (time since boot)
        needs the logged time of the deployment.
    line_stretch_time : float
        Line stretch (the first canopy stage's opening) on the scenario's clock, s: the
        origin of ``time`` stage triggers (``predict/stages.py``).  0 for a descent from
        the deployment; the line stretch's time for a mission from the ejection.
    canopy_window : float
        Window of the canopy check, s (``predict/canopy_check.py``): the drag area
        measured from the last this many seconds, once the stage flown is fully open
        for the whole window.
    canopy_sigmas : float
        The canopy is inconsistent with the stream beyond this many standard deviations
        of the measured ln(C_D S) under the stage flown
        (``predict/canopy_check.stage_sigmas``); ``inf``: never.
    follow_canopy : bool
        When the stage of the rules is inconsistent and another stage is consistent
        with the stream (within ``canopy_sigmas``), fly that stage (the default;
        ``predict/stages.py``, the stage the stream measures); False: keep the stage of
        the rules and only advise ``wait``.
    threads : int or None
        Threads of the compiled engine (None: numba's default, all cores).
    """

    seed: int = 0
    model: str = "multibody"
    end_point: str = "folded_fall"
    deadline: float = 0.2
    min_samples: int = 4
    max_samples: int = 256
    batch: int | None = None
    floor_height: float | None = None
    abort_probability: float = 0.5
    cut_lead: float = 0.1
    wind_window: float = 5.0
    min_wind_window: float = 1.0
    horizon: float = 10.0
    condition_gusts: bool = False
    assimilate: bool = True
    ensemble_size: int = 64
    correlated_sigma_factor: float = 3.0
    settled_drift: float = 1.0
    air_sigma: float = 1.0
    position_sigma: tuple[float, float, float] = (2.1, 3.5, 2.1)
    velocity_sigma: tuple[float, float, float] = (0.1, 0.1, 0.1)
    attitude_sigma: tuple[float, float, float] = (
        math.radians(0.5),
        math.radians(2.0),
        math.radians(0.5),
    )
    rate_sigma: tuple[float, float, float] = (math.radians(0.14),) * 3
    time_origin: float = 0.0
    line_stretch_time: float = 0.0
    canopy_window: float = 1.0
    canopy_sigmas: float = 3.0
    follow_canopy: bool = True
    threads: int | None = None

    def __post_init__(self) -> None:
        def bad(name: str, rule: str, value) -> PredictorSettingsError:
            return PredictorSettingsError(f"{name}: {rule}, got {value!r}")

        if not isinstance(self.seed, int) or self.seed < 0:
            raise bad("seed", "must be a non-negative integer", self.seed)
        if not (math.isfinite(self.deadline) and self.deadline > 0):
            raise bad("deadline", "must be a positive number of seconds", self.deadline)
        if self.min_samples < MIN_SAMPLES:
            raise bad("min_samples", f"must be at least {MIN_SAMPLES}", self.min_samples)
        if self.max_samples < self.min_samples:
            raise bad("max_samples", f"must be at least min_samples = {self.min_samples}",
                      self.max_samples)  # fmt: skip
        if self.batch is not None and (not isinstance(self.batch, int) or self.batch < 1):
            raise bad("batch", "must be a positive integer", self.batch)
        if self.floor_height is not None and not math.isfinite(self.floor_height):
            raise bad("floor_height", "must be a finite height in m", self.floor_height)
        if not 0.0 <= self.abort_probability <= 1.0:
            raise bad("abort_probability", "must be in [0, 1]", self.abort_probability)
        if not (math.isfinite(self.cut_lead) and self.cut_lead >= 0):
            raise bad("cut_lead", "must be a non-negative number of seconds", self.cut_lead)
        if not (math.isfinite(self.wind_window) and self.wind_window > 0):
            raise bad("wind_window", "must be a positive number of seconds", self.wind_window)
        w = self.min_wind_window
        if not (math.isfinite(w) and 0 < w <= self.wind_window):
            raise bad("min_wind_window", "must be in (0, wind_window]", self.min_wind_window)
        if not isinstance(self.ensemble_size, int) or self.ensemble_size < MIN_ENSEMBLE:
            raise bad("ensemble_size", f"must be an integer >= {MIN_ENSEMBLE}", self.ensemble_size)
        f = self.correlated_sigma_factor
        if not (math.isfinite(f) and f >= 1.0):
            raise bad("correlated_sigma_factor", "must be a finite number >= 1", f)
        if not (math.isfinite(self.horizon) and self.horizon > 0):
            raise bad("horizon", "must be a positive number of seconds", self.horizon)
        if not math.isfinite(self.time_origin):
            raise bad("time_origin", "must be a finite time in s", self.time_origin)
        if not math.isfinite(self.line_stretch_time):
            raise bad("line_stretch_time", "must be a finite time in s", self.line_stretch_time)
        if not (math.isfinite(self.canopy_window) and self.canopy_window > 0):
            raise bad("canopy_window", "must be a positive number of seconds", self.canopy_window)
        if not (self.canopy_sigmas > 0):  # inf allowed: no check
            raise bad("canopy_sigmas", "must be a positive number (inf: no check)",
                      self.canopy_sigmas)  # fmt: skip
        if not isinstance(self.follow_canopy, bool | np.bool_):
            raise bad("follow_canopy", "must be true or false", self.follow_canopy)
        if self.threads is not None:
            if not isinstance(self.threads, int) or self.threads < 1:
                raise bad("threads", "must be a positive integer (unset: all cores)", self.threads)
            if self.threads > 1:
                import numba  # the compiled engine's pool: numba's thread count is its limit

                most = numba.config.NUMBA_NUM_THREADS
                if self.threads > most:
                    raise bad("threads", f"must be at most {most} (this machine's)", self.threads)
        for name in ("position_sigma", "velocity_sigma", "attitude_sigma", "rate_sigma"):
            v = np.asarray(getattr(self, name), dtype=float)
            if v.shape != (3,) or not np.all(np.isfinite(v)) or np.any(v < 0):
                raise bad(name, "must be three finite non-negative numbers", getattr(self, name))
