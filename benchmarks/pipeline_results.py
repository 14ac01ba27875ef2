"""A pipeline run's shipped artifacts, committed and re-checked with ``tsc bench`` on the held-out
seeds: the numbers the README, docs/offline.md and docs/benchmarks.md quote for ``tsc pipeline``.

    make demo                                                   # the run: runs/demo
    python benchmarks/pipeline_results.py --scenario arterial5 --run runs/demo \\
        --artifacts benchmarks/results/artifacts/arterial5-pipeline \\
        --json benchmarks/results/pipeline_arterial5.json
    python benchmarks/pipeline_results.py \\
        --artifacts benchmarks/results/artifacts/arterial5-pipeline --json runs/recheck.json

``--run`` copies the run's stage-1 plan (``plan.json``, ``plan.add.xml`` for plain ``sumo -a``),
its chosen controller (``policy.pt``) and what it shipped (``shipped.json``) into
``--artifacts``; without ``--run`` the committed artifacts are re-checked as they are. Then every
controller (today's plan, the stage-1 plan, the controller, the baselines) runs on the held-out
seeds through ``tsc bench``'s runner, and the JSON gets each one's per-seed metrics, their means,
and the ``tsc bench`` command that gives the same numbers from a clone.
"""

from __future__ import annotations

import argparse
import json
import shlex
import shutil
import sys
from pathlib import Path

import numpy as np
from common import stamp, write_json

from tsc_env.bench import run_bench
from tsc_env.seeds import HELDOUT_SEEDS

METRICS = ("waiting_time_s", "delay_s", "travel_time_s")


def _net_name(plan_json: dict) -> dict:
    """A plan's JSON whose ``metadata.source`` names the net file only (no machine's folder)."""
    source = plan_json.get("metadata", {}).get("source")
    if source:
        plan_json["metadata"]["source"] = Path(source).name
    return plan_json


def publish(run: Path, artifacts: Path) -> None:
    """Copy a pipeline run's shipped files to ``artifacts``, with no machine path inside them
    (the net named by its file name, the shipped controller by its file in ``artifacts``)."""
    import torch

    from tsc_algos.maddpg.policy import _save_payload, read_payload

    artifacts.mkdir(parents=True, exist_ok=True)
    plan = _net_name(json.loads((run / "nes" / "plan.json").read_text()))
    write_json(artifacts / "plan.json", plan)
    shutil.copyfile(run / "nes" / "plan.add.xml", artifacts / "plan.add.xml")
    payload = read_payload(run / "marl" / "chosen.pt")
    payload["base_plan"] = json.dumps(_net_name(json.loads(payload["base_plan"])), indent=1)
    _save_payload(payload, artifacts / "policy.pt")
    torch.load(artifacts / "policy.pt", weights_only=True)  # a plain policy file still
    shipped = json.loads((run / "shipped.json").read_text())
    shipped["controller"] = "policy.pt" if shipped["kind"] == "policy" else "plan.json"
    write_json(artifacts / "shipped.json", shipped)


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scenario", default="arterial5")
    p.add_argument("--run", default=None, help="a tsc pipeline output folder to publish first")
    p.add_argument("--artifacts", required=True)
    p.add_argument("--baselines", nargs="+",
                   default=["webster", "max-pressure", "cycle-adaptation:coordinated", "actuated"])
    p.add_argument("--seeds", type=int, nargs="+", default=list(HELDOUT_SEEDS))
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--out", default="runs/pipeline-results", help="tsc bench's folder")
    p.add_argument("--json", required=True)
    args = p.parse_args()
    art = Path(args.artifacts)
    if args.run:
        publish(Path(args.run), art)
    shipped = json.loads((art / "shipped.json").read_text())
    controllers = ["current", f"plan:{art / 'plan.json'}", f"policy:{art / 'policy.pt'}",
                   *args.baselines]
    bench_cmd = shlex.join(["tsc", "bench", "--scenarios", args.scenario, "--controllers",
                            *controllers, "--seeds", *map(str, args.seeds), "--out",
                            args.out])
    bench = run_bench([args.scenario], controllers, args.seeds, Path(args.out),
                      workers=args.workers)
    episodes = json.loads((Path(args.out) / "results.json").read_text())["episodes"]
    rows = {}
    for c in controllers:
        per_seed = {s: episodes[f"{args.scenario}|{c}|{s}"] for s in args.seeds}
        rows[c] = {m: {"mean": float(np.mean([r[m] for r in per_seed.values()])),
                       "per_seed": {str(s): r[m] for s, r in per_seed.items()}}
                   for m in METRICS}
    write_json(args.json, {**stamp(), "scenario": args.scenario, "seeds": args.seeds,
                           "recheck": bench_cmd, "shipped": shipped, "rows": rows,
                           "bench_rows": bench["rows"]})
    for c, r in rows.items():
        print(f"{c:>70}: " + "  ".join(f"{m} {r[m]['mean']:.2f}" for m in METRICS))
    return 0


if __name__ == "__main__":
    sys.exit(main())
