"""Wall time of one NES query (a recorded fixed-plan episode) with and without SUMO's emissions
device.

What it measures: :func:`tsc_algos.data.collect.record_plan_episode`, what each NES worker runs
per query (the env with traces, every cycle written to a dataset chunk), for one plan on one
scenario, with ``emissions=True`` (the device on every vehicle, what ``tsc bench`` and the
reported evaluations use) and ``emissions=False`` (what NES queries, exploration episodes and
checkpoint evaluations use since the device only records). Each run is a fresh ``spawn`` ed
process (libsumo allows one simulation per process); the modes alternate, ``--repeats`` times
each, and the clock covers the whole query (env construction, SUMO start, warm-up, episode,
chunk write). Speeds use the fastest repeat, as ``timeit`` does: on a shared VM noise only adds.
The traffic metrics of both modes are checked equal.

How to run (repository root; on an otherwise idle machine)::

    python benchmarks/query_speed.py                       # arterial5, its NES plan artifact
    python benchmarks/query_speed.py --plan runs/pipeline-s1/nes/plan.json --repeats 7

It prints the table and writes the same, with every run's time and the command, to ``--json``
(default ``benchmarks/results/query_speed.json``, atomically).
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from common import stamp, write_json

from tsc_env.metrics import EMISSION_METRICS, METRIC_NAMES

DEFAULT_PLAN = "benchmarks/results/artifacts/arterial5-offline/plan.json"


def _query(scenario: str, plan_json: str, seed: int, emissions: bool) -> tuple[float, dict]:
    from tsc_algos.data.collect import dataset_spec_for, record_plan_episode
    from tsc_algos.data.dataset import OfflineDataset

    with tempfile.TemporaryDirectory() as root:
        OfflineDataset.create(root, dataset_spec_for(scenario), {"collection": "query_speed"})
        t0 = time.perf_counter()
        res = record_plan_episode(root, "q", scenario, plan_json, seed, 0,
                                  {"emissions": emissions})
        return time.perf_counter() - t0, res.metrics.to_dict()


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--scenario", default="arterial5")
    p.add_argument("--plan", default=DEFAULT_PLAN)
    p.add_argument("--seed", type=int, default=10000)
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument("--json", default="benchmarks/results/query_speed.json")
    args = p.parse_args(argv)
    plan_json = Path(args.plan).read_text()
    times: dict[str, list[float]] = {"emissions_on": [], "emissions_off": []}
    metrics = {}
    ctx = mp.get_context("spawn")
    for _ in range(args.repeats):
        for mode, on in (("emissions_on", True), ("emissions_off", False)):
            with ProcessPoolExecutor(1, mp_context=ctx) as pool:  # one fresh process per run
                wall, m = pool.submit(_query, args.scenario, plan_json, args.seed, on).result()
            times[mode].append(wall)
            metrics[mode] = m
    same = all(metrics["emissions_on"][k] == metrics["emissions_off"][k]
               for k in METRIC_NAMES if k not in EMISSION_METRICS)
    best = {k: min(v) for k, v in times.items()}
    out = {**stamp(), "scenario": args.scenario, "plan": args.plan, "seed": args.seed,
           "repeats": args.repeats, "wall_s": times, "best_wall_s": best,
           "speedup_off_vs_on": best["emissions_on"] / best["emissions_off"],
           "same_traffic_metrics": same,
           "waiting_time_s": metrics["emissions_off"]["waiting_time_s"]}
    print(f"{args.scenario}, one recorded query, best of {args.repeats}:")
    for k, v in best.items():
        print(f"  {k:14s} {v:6.2f} s   (all: {', '.join(f'{t:.2f}' for t in times[k])})")
    print(f"  speed-up without the device: {out['speedup_off_vs_on']:.2f}x; "
          f"same traffic metrics: {same}")
    write_json(args.json, out)
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
