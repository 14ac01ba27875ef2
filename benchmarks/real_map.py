"""Both stages on a real (RESCO) map: the searched plan and the offline controller against the
baselines and RESCO's stored values, on held-out seeds, with RESCO's delay as the metric.

The stages run before this script, as a user runs them (each command is resumable):

    tsc search --scenario cologne8 --fitness delay_s --seed 0 --workers 2 --out runs/search-cologne8
    tsc train-offline --dataset runs/search-cologne8/dataset \\
        --base-plan runs/search-cologne8/plan.json --scenario cologne8 ... --out runs/c8-marl

This script then benches every controller on the held-out seeds (``tsc bench``'s runner, one
fresh worker per episode), copies the searched plan (``plan.json``, ``plan.add.xml``) and the
controller (``policy.pt``) to ``benchmarks/results/artifacts/<map>-cmaes/``, and writes
``benchmarks/results/real_map_<map>.json`` and a markdown table:

    python benchmarks/real_map.py --scenario cologne8 --search runs/search-cologne8 \\
        --marl runs/c8-marl

RESCO's values are not ours: the mean delay per vehicle RESCO's repository stores for its own
runs (SUMO 1.9, its fixed-time plans, its per-step max pressure, its learners' best points),
transcribed in docs/benchmarks.md ("RESCO's delays beside ours"), which says how they were read.
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
from pathlib import Path

import numpy as np
from common import stamp, write_json

from tsc_env.bench import run_bench
from tsc_env.seeds import HELDOUT_SEEDS

RESCO_STORED = {  # mean delay per vehicle (s), docs/benchmarks.md "RESCO's delays beside ours"
    "cologne8": {"fixed time": 63.77, "max pressure": 47.73, "IDQN (best)": 22.06,
                 "MPLight (best)": 60.42},
    "ingolstadt7": {"fixed time": 91.31, "max pressure": 46.82, "IDQN (best)": 31.19,
                    "MPLight (best)": 48.21},
    "grid4x4": {"fixed time": None, "max pressure": 52.55, "IDQN (best)": 32.95,
                "MPLight (best)": 46.91},
    "cologne3": {"fixed time": 46.35, "max pressure": 162.28, "IDQN (best)": 23.99,
                 "MPLight (best)": 83.65},
    "ingolstadt21": {"fixed time": 133.10, "max pressure": 136.72, "IDQN (best)": 59.64,
                     "MPLight (best)": 78.16},
}


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--scenario", required=True)
    p.add_argument("--search", required=True, help="the `tsc search` output folder")
    p.add_argument("--marl", default=None, help="the `tsc train-offline` output folder")
    p.add_argument("--seeds", type=int, nargs="+", default=list(HELDOUT_SEEDS))
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--bench-out", default=None, help="default: runs/real-<map>-bench")
    p.add_argument("--json", default=None, help="default: benchmarks/results/real_map_<map>.json")
    p.add_argument("--artifacts", default="benchmarks/results/artifacts")
    args = p.parse_args()

    search = Path(args.search)
    plan = search / "plan.json"
    named = {"current": "today's plan", "webster": "Webster", "max-pressure": "max-pressure",
             "actuated": "SUMO actuated", f"plan:{plan}": "searched plan (CMA-ES)",
             f"bounded-pressure:plan={plan}": "bounded-pressure around the searched plan"}
    if args.marl:
        named[f"policy:{Path(args.marl) / 'policy.pt'}"] = "offline controller (MADDPG)"
    bench_out = Path(args.bench_out or f"runs/real-{args.scenario}-bench")
    run_bench([args.scenario], list(named), args.seeds, bench_out, workers=args.workers,
              progress=lambda key: print(key, flush=True))
    episodes = json.loads((bench_out / "results.json").read_text())["episodes"].values()

    art = Path(args.artifacts) / f"{args.scenario}-cmaes"
    art.mkdir(parents=True, exist_ok=True)
    for f in ("plan.json", "plan.add.xml"):
        shutil.copyfile(search / f, art / f)
    if args.marl:
        shutil.copyfile(Path(args.marl) / "policy.pt", art / "policy.pt")

    rows = []
    for spec, name in named.items():
        mine = sorted((e for e in episodes if e["controller"] == spec
                       and e["seed"] in args.seeds), key=lambda e: e["seed"])
        rows.append({"controller": name, "spec": spec,
                     **{m: {"per_seed": {e["seed"]: e[m] for e in mine},
                            "mean": float(np.mean([e[m] for e in mine]))}
                        for m in ("delay_s", "waiting_time_s", "travel_time_s")}})
    summary = json.loads((search / "summary.json").read_text())
    out = {**stamp(), "scenario": args.scenario, "heldout_seeds": args.seeds,
           "metric": "delay_s (RESCO's: timeLoss + departDelay, plus end - depart for vehicles "
                     "never inserted, per vehicle)",
           "search": {"dir": str(search), "config": summary.get("config"),
                      "queries": summary.get("queries")},
           "marl": str(args.marl) if args.marl else None, "rows": rows,
           "resco_stored": RESCO_STORED.get(args.scenario), "bench_tables": str(bench_out),
           "artifacts": str(art)}
    write_json(args.json or f"benchmarks/results/real_map_{args.scenario}.json", out)
    print("\n| controller | delay (s) | waiting (s) | travel (s) |\n|---|---|---|---|")
    for r in rows:
        print(f"| {r['controller']} | {r['delay_s']['mean']:.2f} | "
              f"{r['waiting_time_s']['mean']:.2f} | {r['travel_time_s']['mean']:.2f} |")
    for k, v in (RESCO_STORED.get(args.scenario) or {}).items():
        print(f"| RESCO {k} (stored, SUMO 1.9) | {'—' if v is None else f'{v:.2f}'} | | |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
