"""The compiled batch RK45 (``integrate.batch``) against scipy's ``solve_ivp`` path.

Both run Dormand-Prince 5(4) with the same error norm, step-size controller and first
step, at the scenario's tolerances (rtol = atol = 1e-6): they take the same steps up
to rounding, so the impact agrees far below the 1e-6 asked here (about 1e-13 in
practice).  The impact point is compared as the horizontal (x, z) distance between
the two UAV ground-contact points divided by the impact range ``hypot(x, z)``; the
impact time relative to itself.

The first test run in a fresh environment compiles the integrator (tens of seconds).
"""

from __future__ import annotations

import numpy as np
import pytest

from airdropsim.integrate import batch
from airdropsim.integrate.simulate import integrate
from airdropsim.models import layout as L
from airdropsim.models.air import environment
from airdropsim.models.params import pack_params
from airdropsim.models.registry import DESCENT_MODELS, get_model
from airdropsim.physics.environment import stack_environments
from airdropsim.scenario.load import reference_scenario

REL = 1e-6

#: the reference and sampled variations of diameter, speed, mass (and a cross wind)
VARIATIONS = [
    [],
    ["parachute.diameter=0.8"],
    ["parachute.diameter=1.3", "deployment.horizontal_speed=30"],
    ["deployment.horizontal_speed=55", "uav.mass=4.8"],
    ["uav.mass=6.5", "parachute.diameter=1.1", "deployment.descent_rate=4"],
    ["wind.speed=6", "wind.from_heading=250", "deployment.cross_track_speed=3"],
]


def _arrays(model: str, scenarios):
    m = get_model(model)
    p = np.stack([pack_params(s) for s in scenarios])
    w = stack_environments([environment(s, 60.0) for s in scenarios])
    y0 = np.stack([m.initial_state(s, pi) for s, pi in zip(scenarios, p, strict=True)])
    return y0, p, w


def _run(model, y0, p, w, **kw):
    return batch.integrate_batch(model, y0, p, w, 0.0, 60.0, 1e-6, 1e-6, 1.0, **kw)


def _assert_same(a: batch.BatchResult, j: int, b: batch.BatchResult, k: int) -> None:
    """Sample j of a and sample k of b are identical, bit for bit."""
    assert a.status[j] == b.status[k]
    assert a.nfev[j] == b.nfev[k]
    assert a.n_steps[j] == b.n_steps[k]
    assert a.n_rejected[j] == b.n_rejected[k]
    assert a.n_out[j] == b.n_out[k]
    assert np.array_equal(a.t_final[j], b.t_final[k])
    assert np.array_equal(a.y_final[j], b.y_final[k])
    assert np.array_equal(a.y_out[j], b.y_out[k], equal_nan=True)


@pytest.fixture(scope="module")
def scenarios():
    return [reference_scenario(v) for v in VARIATIONS]


@pytest.mark.parametrize("model", DESCENT_MODELS)
def test_impact_agrees_with_solve_ivp(model, scenarios):
    res = batch.integrate_scenarios(scenarios, model)
    params = np.stack([pack_params(s) for s in scenarios])
    impact = batch.uav_positions(model, res.y_final, params)
    m = get_model(model)
    for j, sc in enumerate(scenarios):
        raw = integrate(sc, model)
        assert raw.status == "ground"
        assert res.status[j] == batch.STATUS_GROUND
        ref = m.positions(raw.y[-1:], params[j])["uav"][0]
        rng = np.hypot(ref[0], ref[2])
        miss = np.hypot(impact[j, 0] - ref[0], impact[j, 2] - ref[2])
        assert miss <= REL * rng, (VARIATIONS[j], miss / rng)
        assert abs(res.t_final[j] - raw.t[-1]) <= REL * raw.t[-1], VARIATIONS[j]
        # the UAV is at the ground in the returned state: height / descent speed, i.e. the
        # error of the event time, below 1e-10 s (Brent to ~1e-12 s on the dense output)
        u = m.uav_state(res.y_final[j], params[j])
        h, vy = u.r[1], u.v[1]
        assert abs(impact[j, 1] - h) < 1e-12
        assert abs(h / vy) < 1e-10
        # essentially the same steps as scipy
        assert abs(res.nfev[j] - raw.nfev) <= 0.01 * raw.nfev, (res.nfev[j], raw.nfev)


@pytest.mark.parametrize("model", DESCENT_MODELS)
def test_output_grid_matches_solve_ivp(model):
    sc = reference_scenario(["deployment.altitude=120"])
    res = batch.integrate_scenarios([sc], model, output=True)
    raw = integrate(sc, model)
    k = int(res.n_out[0])
    assert k == len(raw.t) - 1  # scipy's last row is the event
    assert np.array_equal(res.t_out[:k], raw.t[:-1])
    assert np.all(np.isnan(res.y_out[0, k:]))
    # two 4th-order interpolants on the same steps: agree well inside the tolerance scale
    scale = 1e-6 + 1e-6 * np.abs(raw.y[:-1])
    assert np.max(np.abs(res.y_out[0, :k] - raw.y[:-1]) / scale) < 100.0


@pytest.mark.parametrize("model", ["multibody", "pointmass"])
def test_t_end_and_max_steps(model):
    sc = reference_scenario(["integrator.t_end=4"])
    res = batch.integrate_scenarios([sc], model)
    raw = integrate(sc, model)
    assert raw.status == "t_end"
    assert res.status[0] == batch.STATUS_T_END
    assert res.t_final[0] == 4.0
    assert np.allclose(res.y_final[0], raw.y[-1], rtol=1e-9, atol=1e-9)
    res = batch.integrate_scenarios([sc], model, max_steps=5)
    assert res.status[0] == batch.STATUS_MAX_STEPS
    assert res.n_steps[0] == 5


@pytest.mark.parametrize("model", ["multibody", "rigid"])
def test_batch_composition_does_not_change_a_sample(model):
    rng = np.random.default_rng(7)
    scs = [
        reference_scenario(
            [
                f"parachute.diameter={rng.uniform(0.8, 1.2):.4f}",
                f"deployment.horizontal_speed={rng.uniform(30, 50):.3f}",
                "deployment.altitude=150",
            ]
        )
        for _ in range(8)
    ]
    y0, p, w = _arrays(model, scs)
    full = _run(model, y0, p, w, output_dt=0.05)
    assert np.all(full.status == batch.STATUS_GROUND)
    for k in (0, 3, 7):
        alone = _run(model, y0[k : k + 1], p[k : k + 1], w.take(slice(k, k + 1)), output_dt=0.05)
        _assert_same(alone, 0, full, k)
    order = rng.permutation(8)
    shuffled = _run(model, y0[order], p[order], w.take(order), output_dt=0.05)
    serial = _run(model, y0[order], p[order], w.take(order), output_dt=0.05, threads=1)
    for i, k in enumerate(order):
        _assert_same(shuffled, i, full, k)
        _assert_same(serial, i, full, k)


@pytest.mark.parametrize("model", DESCENT_MODELS)
def test_failed_samples_do_not_stop_the_others(model):
    scs = [reference_scenario([f"parachute.diameter={d}"]) for d in (0.8, 1.0, 1.2, 0.9)]
    y0, p, w = _arrays(model, scs)
    p[1, L.P_CH_DIAMETER] = np.nan  # NaN right-hand side at t0
    p[2, L.P_CH_CD0] = -5.0  # negative drag: the speed runs away within a second
    res = _run(model, y0, p, w, output_dt=0.5)
    assert list(res.status) == [
        batch.STATUS_GROUND,
        batch.STATUS_FAILED,
        batch.STATUS_FAILED,
        batch.STATUS_GROUND,
    ]
    assert not res.ok[1] and not res.ok[2]
    assert res.t_final[2] < 5.0
    for k in (0, 3):  # the good samples are as if run alone
        alone = _run(model, y0[k : k + 1], p[k : k + 1], w.take(slice(k, k + 1)), output_dt=0.5)
        _assert_same(alone, 0, res, k)


def test_bad_input_is_rejected():
    y0, p, w = _arrays("pointmass", [reference_scenario()])
    with pytest.raises(ValueError, match="y0s"):
        batch.integrate_batch("pointmass", y0[:, :4], p, w)
    with pytest.raises(ValueError, match="unknown model"):
        batch.integrate_batch("nope", y0, p, w)
    with pytest.raises(ValueError, match="integrator settings"):
        batch.integrate_scenarios(
            [reference_scenario(), reference_scenario(["integrator.rtol=1e-8"])], "pointmass"
        )


def test_a_body_that_reads_only_the_air_velocity_steps_across_the_turbulence_samples():
    """The folded UAV alone (the rigid model without its canopy: no apparent mass, so
    no air acceleration read) thrown from 500 m at the deployment's 40 m/s through
    moderate Dryden turbulence (it lands about 350 m on, after 9.7 s). Its right-hand
    side is smooth (C1) across the turbulence table's samples, so without the stop there
    (``knots=False``, the fall's solver) it takes fewer calls (measured 914 against
    1,352) and lands where the integration stopped at every sample lands, within the
    integrator's own error: 1e-3 m is 30 times the measured 3.3e-5 m (rtol = atol =
    1e-6) and 50 times under the engine accuracy test's 0.05 m."""
    from airdropsim.integrate.handoffs import uav_only_params

    s = reference_scenario(['wind.turbulence="moderate"', "wind.turbulence_seed=5"])
    spec = get_model("rigid")
    p = uav_only_params(pack_params(s))
    env = environment(s, 120.0)
    y0 = spec.initial_state(s, p, env)[None, :]
    stopped = batch.integrate_batch("rigid", y0, p, env, 0.0, 120.0, knots=True)
    across = batch.integrate_batch("rigid", y0, p, env, 0.0, 120.0, knots=False)
    assert stopped.status[0] == across.status[0] == batch.STATUS_GROUND
    assert across.nfev[0] < 0.9 * stopped.nfev[0]
    land = [spec.uav_state(r.y_final[0], p).r[[0, 2]] for r in (stopped, across)]
    assert np.hypot(*(land[0] - land[1])) < 1e-3
    assert abs(stopped.t_final[0] - across.t_final[0]) < 1e-4


@pytest.mark.parametrize("plan_name", ["folded_fall", "level_flight"])
def test_only_the_phases_that_read_the_air_acceleration_stop_on_the_turbulence_samples(
    plan_name, monkeypatch
):
    """The wiring, over whole plans in moderate turbulence (one sample, compiled engine):
    every engine call under a canopy with its apparent mass (the multibody descent and
    inflation, the released canopy) stops on the turbulence samples; the folded UAV
    alone (ejection, fall), the line stretch and the flying UAV do not
    (``ModelSpec.reads_air_acceleration``)."""
    from airdropsim.analysis.montecarlo import sample_scenario
    from airdropsim.integrate import engines
    from airdropsim.integrate.engines import engine_for
    from airdropsim.integrate.plans import folded_fall_plan, mission_plan
    from airdropsim.integrate.runner import run_plan

    calls = []
    real = engines._batch.integrate_batch

    def spy(model_name, y0s, params, *args, knots=True, **kwargs):
        apparent = bool(np.any(np.atleast_2d(params)[:, L.P_CH_APPARENT] > 0.5))
        calls.append((model_name, apparent, knots))
        return real(model_name, y0s, params, *args, knots=knots, **kwargs)

    monkeypatch.setattr(engines._batch, "integrate_batch", spy)
    base = reference_scenario(['wind.turbulence="moderate"'])
    sample = sample_scenario(base, 3, 0)[1]
    plan = folded_fall_plan() if plan_name == "folded_fall" else mission_plan("level_flight")
    run_plan(plan, [sample], "multibody", engine_for("batch", 1))
    models = {m for m, _, _ in calls}
    assert "multibody" in models and "rigid" in models
    if plan_name == "level_flight":
        assert {"flight", "pack"} <= models
    for model, apparent, knots in calls:
        expected = model in ("multibody", "rigid", "pointmass") and apparent
        assert knots is expected, (model, apparent, knots)
    assert any(k for _, _, k in calls) and not all(k for _, _, k in calls)
