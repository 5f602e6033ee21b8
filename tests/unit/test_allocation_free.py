"""The right-hand sides and the integrator's steps allocate nothing.

numba's runtime counts every array it allocates (its NRT statistics).  After a warm-up
(compilation or the cache load), a call of a model's right-hand side on the path the
compiled integrator takes (``rk45.evaluate``) must allocate nothing, for every model of
the registry: its small arrays are views of the scratch vector ``models/work.py``,
which the integrator allocates once per sample.  And a sample's accepted steps must
allocate nothing either (stages, oscillator tables, events, output rows and monitors):
two runs of one sample that differ only in their step budget allocate the same.

These are exact counts, not timings: an allocation put back on the hot path fails them.
"""

from __future__ import annotations

import contextlib

import numba
import numpy as np
import pytest
from numba.core.runtime import _nrt_python as nrt

from airdropsim.integrate import rk45
from airdropsim.integrate.batch import STATUS_MAX_STEPS, integrate_batch
from airdropsim.integrate.events import EVENT_CRITERIA, EVENT_LINE_STRETCH, EVENT_NONE
from airdropsim.integrate.handoffs import free_uav_params
from airdropsim.models import criteria
from airdropsim.models import flight as F
from airdropsim.models import flight_params as FP
from airdropsim.models import layout as L
from airdropsim.models.air import environment
from airdropsim.models.params import pack_params
from airdropsim.models.registry import MODELS
from airdropsim.models.work import new_work
from airdropsim.scenario.load import reference_scenario
from airdropsim.scenario.schema import Scenario

#: Wind, turbulence and a gust, so that every branch of the air runs.
AIR = [
    "wind.speed=5.0",
    "wind.turbulence=moderate",
    "wind.gust_amplitude=3.0",
    "wind.gust_start=0.5",
    "wind.gust_duration=2.0",
]


@contextlib.contextmanager
def _counting():
    """numba's allocation statistics on for the block; yields a reader of the count."""
    was_on = nrt.memsys_stats_enabled()
    nrt.memsys_enable_stats()
    try:
        yield nrt.memsys_get_stats_alloc
    finally:
        if not was_on:
            nrt.memsys_disable_stats()


def _cases():
    """One state of every registered model: ``(y, p, env, t, event, criteria_row)``."""
    s = reference_scenario(AIR)
    env = environment(s, 60.0)
    p = pack_params(s)
    cases = {}
    for name in ("multibody", "rigid", "pointmass"):
        cases[name] = (MODELS[name].initial_state(s, p, env), p, env, 0.7, EVENT_NONE, None)
    y_rigid = MODELS["rigid"].initial_state(s, p, env)
    y_pack = np.concatenate([y_rigid, y_rigid[0:3] + [0.3, 0.1, 0.0], np.zeros(3)])
    p_pack = free_uav_params(p)
    p_pack[L.P_L_ADDED] = 1.0e6  # lines that never come taut: the event is only watched
    cases["pack"] = (y_pack, p_pack, env, 0.7, EVENT_LINE_STRETCH, None)
    y = np.zeros(F.FLIGHT_STATE_SIZE)
    y[F.F_Q] = 1.0
    y[F.F_R + 1] = 200.0
    y[F.F_V] = 20.0
    y[F.F_V + 1] = -3.0
    never = criteria.level_set(5.0, 10.0, 1.0e6, 1.0)  # control engages at t = 1e6 s
    fp = FP.pack_flight_params(Scenario(), trim=False)
    cases["flight"] = (y, fp, env, 0.7, EVENT_CRITERIA, never)
    return cases


CASES = _cases()


def test_every_registered_model_has_a_case():
    assert set(CASES) == set(MODELS)


@numba.njit(nogil=True)
def _calls(model_id, times, y, p, env, dydt, work):
    """The right-hand side at each of ``times``, called from compiled code as the
    integrator calls it (a call from Python also counts the arguments' conversion)."""
    for t in times:
        rk45.evaluate(model_id, t, y, p, env, dydt, work)


@pytest.mark.parametrize("name", sorted(MODELS))
def test_a_right_hand_side_call_allocates_nothing(name):
    spec = MODELS[name]
    y, p, env, t, _, _ = CASES[name]
    d = np.empty_like(y)
    work = new_work()
    times = t + np.linspace(0.0, 3.0, 25)  # wings deploying, gust on and off, turbulence
    _calls(spec.model_id, times[:1], y, p, env, d, work)  # compile, warm up
    with _counting() as allocated:
        before = allocated()
        _calls(spec.model_id, times[:1], y, p, env, d, work)
        one = allocated() - before  # the call from Python and one right-hand side
        before = allocated()
        _calls(spec.model_id, times, y, p, env, d, work)
        many = allocated() - before
    assert np.all(np.isfinite(d))
    per_call = (many - one) / (len(times) - 1)
    assert many == one, f"{name}: {per_call:.1f} allocations per right-hand-side call"


@pytest.mark.parametrize("name", sorted(MODELS))
def test_the_integrator_allocates_once_per_sample_not_per_step(name):
    y, p, env, t, event, crit = CASES[name]
    kw = dict(output_dt=0.01, monitor=True, threads=1, event=event, criteria_rows=crit)

    def run(steps):
        return integrate_batch(name, y[None], p, env, t, t + 30.0, max_steps=steps, **kw)

    run(10)  # warm-up
    counts = []
    with _counting() as allocated:
        for steps in (30, 130):
            before = allocated()
            res = run(steps)
            counts.append(allocated() - before)
            assert res.status[0] == STATUS_MAX_STEPS and res.n_steps[0] == steps
            assert res.n_out[0] > 0  # output rows were written by dense output
    assert counts[1] == counts[0], f"{name}: {(counts[1] - counts[0]) / 100:.2f} per step"
