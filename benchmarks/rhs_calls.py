"""Cost and allocations of one right-hand-side call, per descent model (docs/performance.md).

For each descent model at its ejection state in the reference scenario (in wind,
moderate turbulence and a gust, so that every branch of the air runs), prints

* the CPU time of one call on the integrator's path (``rk45.evaluate``, best of five
  loops of ``--calls`` calls from compiled code);
* numba's allocations per call (its NRT statistics) and per accepted step of a whole
  sample in the compiled integrator (two runs of one sample that differ only in their
  step budget).

CPU time (``time.process_time``) is the figure to compare on a shared machine; the load
average is printed beside it.

    python benchmarks/rhs_calls.py [--calls 20000]
"""

from __future__ import annotations

import argparse
import os
import time

import numba
import numpy as np
from numba.core.runtime import _nrt_python as nrt

from airdropsim.integrate import rk45
from airdropsim.integrate.batch import integrate_batch
from airdropsim.models.air import environment
from airdropsim.models.params import pack_params
from airdropsim.models.registry import DESCENT_MODELS, MODELS
from airdropsim.models.work import new_work
from airdropsim.scenario.load import reference_scenario


@numba.njit(nogil=True)
def _calls(model_id, t, y, p, env, dydt, work, n):
    for i in range(n):
        rk45.evaluate(model_id, t + 1e-4 * i, y, p, env, dydt, work)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--calls", type=int, default=20_000)
    args = parser.parse_args()
    s = reference_scenario(
        ["wind.speed=5.0", "wind.turbulence=moderate", "wind.gust_amplitude=3.0"]
    )
    env = environment(s, 60.0)
    p = pack_params(s)
    nrt.memsys_enable_stats()
    print(f"load average {os.getloadavg()[0]:.2f}; {args.calls} calls per loop")
    print(f"{'model':>10} {'CPU ns/call':>12} {'alloc/call':>11} {'alloc/step':>11}")
    for name in DESCENT_MODELS:
        spec = MODELS[name]
        y = spec.initial_state(s, p, env)
        d = np.empty_like(y)
        work = new_work()
        _calls(spec.model_id, 0.7, y, p, env, d, work, 10)  # compile, warm up
        best = np.inf
        for _ in range(5):
            c0 = time.process_time()
            _calls(spec.model_id, 0.7, y, p, env, d, work, args.calls)
            best = min(best, time.process_time() - c0)
        a0 = nrt.memsys_get_stats_alloc()
        _calls(spec.model_id, 0.7, y, p, env, d, work, 0)  # the call from Python alone
        a1 = nrt.memsys_get_stats_alloc()
        _calls(spec.model_id, 0.7, y, p, env, d, work, 1000)
        per_call = ((nrt.memsys_get_stats_alloc() - a1) - (a1 - a0)) / 1000
        counts = []
        for steps in (10, 40, 140):
            a0 = nrt.memsys_get_stats_alloc()
            integrate_batch(name, y[None], p, env, 0.7, 60.0, max_steps=steps, threads=1)
            counts.append((nrt.memsys_get_stats_alloc() - a0, steps))
        (a1, s1), (a2, s2) = counts[1:]
        per_step = (a2 - a1) / (s2 - s1)
        print(f"{name:>10} {1e9 * best / args.calls:12.0f} {per_call:11.2f} {per_step:11.2f}")
    print(f"load average after: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
