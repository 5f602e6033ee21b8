"""Live release prediction on truth flights: latency, samples per update, calibration.

Truth flights: samples 0, 1, ... of the reference scenario's dispersion in moderate
Dryden turbulence (campaign seed 1000, ``predict/calibration.py``), each turned into
10 Hz telemetry with the documented noise (noise seed 1000 + index) and replayed
estimate by estimate through one predictor per flight (seed 1, the default 200 ms
deadline with the adaptive sample count, the multibody model, folded-fall end point),
over the last ``--predict-from`` seconds before the true release (default 3 s; the
estimates before are observed, entering the history, without a prediction: a 10 Hz
replay of whole flights, up to 54 s each, does not fit a benchmark run on a shared
2-core machine).  Flights whose draw is invalid or that
never release are skipped and counted.  Prints

* the update latency (median, 99th percentile), the cost of an estimate observed
  without a prediction (the ensemble filter's step), the samples per update (median, range)
  and the fraction of updates that met the deadline, with the load average; the updates
  whose canopy check found the canopy inconsistent (false alarms: the truth flights fly
  the scenario's canopy), and the follows of the stream to another stage than the
  rules' with the updates flown under a followed stage (false follows; possible only
  with ``--staged``);
* at the update one second before each true release: the fraction of flights whose
  median predicted release time is within 0.3 s of the truth, the fraction whose 90 %
  interval contains it, and the fraction whose true end point (impact) lies inside
  the (predictive) 2-sigma ellipse.

With ``--staged`` the vehicle (truth and predictor) has a reefed stage (C_D0 S0 0.3 m^2)
disreefed 3 s after line stretch to the reference canopy, so that a false follow of the
stream (``predict/stages.py``) in turbulence would show.  With ``--failed-cutter`` the
predictor has those two stages but the truth flights keep the reefed one (their cutter
never fires): it counts the flights whose predictor followed the stream to 'reefed' by
the checkpoint, and scores the predictions against the truth under it.  In the same
run a second predictor per flight, with ``follow_canopy`` off (it keeps the rules'
stage and says ``wait`` while the canopy is inconsistent), observes the same estimates
and predicts at the same ones (so with the same seeds): its scores at the checkpoint,
and both predictors' advice at the last update up to the true release, are printed
beside each other.  Its time is not in the latency, wall and CPU figures.
``--turbulence`` sets ``wind.turbulence`` (default moderate).

    python benchmarks/prediction.py [--flights 50] [--deadline-ms 200] [--lead 1.0]
                                    [--predict-from 3.0] [--staged | --failed-cutter]
                                    [--turbulence none|light|moderate|severe]
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from airdropsim.predict import Predictor, PredictorSettings
from airdropsim.predict.calibration import truth_flight
from airdropsim.scenario.load import reference_scenario, validate

TRUTH_SEED = 1000


def staged_scenario(base, disreef: bool = True):
    """``base`` with a reefed first stage disreefed 3 s after line stretch (``--staged``),
    or (``disreef=False``) the reefed stage only: a cutter that never fires."""
    d = base.to_dict()
    d["parachute"]["stages"] = [{"name": "reefed", "drag_area": 0.3}]
    if disreef:
        d["parachute"]["stages"].append(
            {"name": "full", "trigger": "disreef", "trigger_value": 3.0, "drag_area": 0.6676}
        )
    return validate(d)


def off_the_clock(spent, fn, *args):
    """``fn(*args)``, its wall and CPU time added to ``spent`` ([wall, CPU], s): the
    not-following predictor's work, kept out of the benchmark's totals."""
    c0, w0 = time.process_time(), time.perf_counter()
    try:
        return fn(*args)
    finally:
        spent[0] += time.perf_counter() - w0
        spent[1] += time.process_time() - c0


def scores(p, f, band=0.3):
    """``(within, covered, inside)`` of prediction ``p`` against truth flight ``f``: the
    median within ``band`` s of the true release, the interval holding it, the true end
    point inside the 2-sigma ellipse."""
    return (
        abs(p.release_t - f.release_t) <= band,
        p.release_t_lo <= f.release_t <= p.release_t_hi,
        p.sigma_distance(f.end_x, f.end_z) <= 2.0,
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--flights", type=int, default=50)
    ap.add_argument("--deadline-ms", type=float, default=200.0)
    ap.add_argument("--lead", type=float, default=1.0, help="checkpoint before the release, s")
    ap.add_argument("--model", default="multibody")
    ap.add_argument("--predict-from", type=float, default=3.0, help="s before the release")
    ap.add_argument("--staged", action="store_true", help="a reefed stage disreefed at 3 s")
    ap.add_argument("--failed-cutter", action="store_true",
                    help="the predictor's stages, the truth's cutter never firing")  # fmt: skip
    ap.add_argument("--turbulence", default="moderate")
    args = ap.parse_args()
    base = reference_scenario([f"wind.turbulence={args.turbulence}"])
    truth_base = base
    if args.staged or args.failed_cutter:
        truth_base = staged_scenario(base, disreef=not args.failed_cutter)
        base = staged_scenario(base)
    reefed_at_check = []
    baseline = {k: [] for k in ("within", "covered", "inside", "advice", "same", "unfollowed")}
    baseline_time = [0.0, 0.0]  # wall, CPU of the not-following predictor (off the totals)
    advice_at_release = []
    no_follow = PredictorSettings(
        seed=1, model=args.model, deadline=args.deadline_ms / 1000, follow_canopy=False
    )
    settings = PredictorSettings(seed=1, model=args.model, deadline=args.deadline_ms / 1000)
    latency, samples, late, observe, flagged, followed = [], [], [], [], [], []
    follows, followed_flights = 0, []
    within, covered, inside, content, skipped = [], [], [], [], 0
    load0 = os.getloadavg()
    start, cpu0 = time.perf_counter(), time.process_time()
    for k in range(args.flights):
        f = truth_flight(truth_base, TRUTH_SEED, k, args.model)
        if f is None:
            skipped += 1
            continue
        pred = Predictor(base, settings)
        held = (
            off_the_clock(baseline_time, Predictor, base, no_follow) if args.failed_cutter else None
        )
        tel = f.telemetry
        stop = int(np.searchsorted(tel.t, f.release_t, side="right"))
        check = int(np.searchsorted(tel.t, f.release_t - args.lead, side="right")) - 1
        first = int(np.searchsorted(tel.t, f.release_t - args.predict_from, side="left"))
        at = last = held_at = held_last = None
        flagged_before = len(flagged)
        for i in range(stop):
            if i < min(first, check):
                t0 = time.perf_counter()
                pred.observe(tel[i])
                observe.append(time.perf_counter() - t0)
                if held is not None:
                    off_the_clock(baseline_time, held.observe, tel[i])
                continue
            if held is not None:  # the same updates, so the same seeds (predictor.py)
                held_last = off_the_clock(baseline_time, held.update, tel[i])
                held_at = held_last if i == check else held_at
            p = pred.update(tel[i])
            latency.append(p.latency)
            samples.append(p.samples)
            late.append(p.late)
            flagged.append(not p.canopy_consistent)
            followed.append(p.stage_source == "stream")
            if i == check:
                at = p
            last = p
        if pred.stages is not None:
            follows += pred.stages.revisions
            followed_flights.append(pred.stages.revisions)
        if at is None:
            skipped += 1
            continue
        n_flagged = sum(flagged[flagged_before:])
        at_followed = at.stage_source == "stream"
        reefed_at_check.append(at.stage == "reefed" and at_followed)
        if held is not None:
            b = held_at
            advice_at_release.append(last.recommendation)
            for key, value in zip(("within", "covered", "inside"), scores(b, f), strict=True):
                baseline[key].append(value)
            baseline["advice"].append(held_last.recommendation)
            baseline["same"].append(
                (b.release_t, b.samples) == (at.release_t, at.samples) and not at_followed
            )
            baseline["unfollowed"].append(not at_followed)
        for scored, value in zip((within, covered, inside), scores(at, f), strict=True):
            scored.append(value)
        content.append(at.release_t_content)
        print(
            f"flight {k:3d}: release {f.release_t:6.2f} s, predicted {at.release_t:7.2f} "
            f"[{at.release_t_lo:.2f}, {at.release_t_hi:.2f}] s with {at.samples} samples; "
            f"end point at {at.sigma_distance(f.end_x, f.end_z):.2f} sigma"
            + (f"; canopy inconsistent in {n_flagged} updates" if n_flagged else ""),
            flush=True,
        )
    wall, cpu = time.perf_counter() - start, time.process_time() - cpu0
    wall -= baseline_time[0]
    cpu -= baseline_time[1]
    lat = np.array(latency) * 1000
    n = len(within)
    print(f"\n{n} flights scored, {skipped} skipped; {len(lat)} updates in {wall:.0f} s "
          f"({cpu:.0f} s CPU)")  # fmt: skip
    load1 = os.getloadavg()[0]
    print(f"load average before {load0[0]:.2f}, after {load1:.2f} ({os.cpu_count()} cores)")
    print(f"update latency: median {np.median(lat):.0f} ms, p99 {np.percentile(lat, 99):.0f} ms")
    if observe and pred.filter is not None:
        obs = np.array(observe[1:] if len(observe) > 1 else observe) * 1000
        print(f"an estimate observed without a prediction (the ensemble filter's step, "
              f"{pred.filter.size} members): median {np.median(obs):.1f} ms, "
              f"p99 {np.percentile(obs, 99):.1f} ms")  # fmt: skip
    print(f"samples per update: median {int(np.median(samples))}, {min(samples)}..{max(samples)}")
    print(f"deadline {args.deadline_ms:g} ms met: {1 - np.mean(late):.1%} of updates")
    print(f"canopy check: inconsistent in {sum(flagged)} of {len(flagged)} updates (false "
          "alarms unless --failed-cutter: the truth flies the scenario's canopy)")  # fmt: skip
    print(f"follows of the stream to another stage: {follows}; updates flown under a "
          f"followed stage: {sum(followed)} of {len(followed)} (false unless --failed-cutter: "
          "the truth flights' stages are the rules')")  # fmt: skip
    if followed_flights:
        once = sum(r == 1 for r in followed_flights)
        more = sum(r > 1 for r in followed_flights)
        print(f"flights that followed the stream before their release: once {once}, more "
              f"than once {more}, of {len(followed_flights)}")  # fmt: skip
    if args.failed_cutter:
        print(f"failed cutter: flying 'reefed' from the stream at the checkpoint in "
              f"{sum(reefed_at_check)} of {n} flights")  # fmt: skip
        for name, adv in (("following", advice_at_release), ("not following", baseline["advice"])):
            counts = {a: adv.count(a) for a in ("cut", "wait", "abort")}
            print(f"  advice at the last update up to the true release, {name} the "
                  f"stream: {counts}")  # fmt: skip
        print("  at the checkpoint, not following the stream (same flights, estimates and "
              f"updates): within 0.3 s {np.mean(baseline['within']):.0%}, interval holds "
              f"the truth {np.mean(baseline['covered']):.0%}, end point inside 2 sigma "
              f"{np.mean(baseline['inside']):.0%}")  # fmt: skip
        print(f"  flights not yet followed at the checkpoint: {sum(baseline['unfollowed'])}; "
              f"of them, the same median and sample count in both: {sum(baseline['same'])} "
              "(each adapts its own sample count to the deadline)")  # fmt: skip
    at_floor = np.mean(np.array(samples) <= settings.min_samples)
    print(f"updates at the floor of {settings.min_samples} samples: {at_floor:.1%}")
    print(f"interval content at the checkpoint: median {np.median(content):.0%}")
    print(f"{args.lead:g} s before the release:")
    print(f"  median within 0.3 s of the truth: {np.mean(within):.0%} ({sum(within)}/{n})")
    print(f"  the release interval contains the truth: {np.mean(covered):.0%} ({sum(covered)}/{n})")
    print(f"  end point inside the 2-sigma ellipse: {np.mean(inside):.0%} ({sum(inside)}/{n})")


if __name__ == "__main__":
    main()
