"""Gradient updates per second of offline MADDPG (full method and plain), on this machine.

    python benchmarks/train_speed.py --dataset runs/pipeline/nes/dataset \\
        --base-plan runs/pipeline/nes/plan.json --iterations 200

Writes ``benchmarks/results/train_speed.json`` atomically. Torch uses the process's default
threads (2 on the project's machine).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import tempfile
import time

import torch

from tsc_algos.maddpg import OfflineConfig, OfflineTrainer
from tsc_env.plan import SignalPlan, atomic_write_text


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--dataset", required=True)
    p.add_argument("--base-plan", required=True)
    p.add_argument("--iterations", type=int, default=200)
    p.add_argument("--batch-size", type=int, default=256)
    p.add_argument("--json", default="benchmarks/results/train_speed.json")
    args = p.parse_args()
    plan = SignalPlan.load(args.base_plan)
    rows = {}
    for name, comps in [("full (bounded,ba,src,tv)", ("bounded", "ba", "src", "tv")),
                        ("bounded,ba,src", ("bounded", "ba", "src")), ("plain", ())]:
        with tempfile.TemporaryDirectory() as tmp:
            cfg = OfflineConfig(components=comps, iterations=args.iterations + 10,
                                eval_every=10**9, batch_size=args.batch_size)
            trainer = OfflineTrainer(args.dataset, plan, cfg, tmp)
            for _ in range(10):  # warm-up
                trainer.step()
            t0 = time.perf_counter()
            for _ in range(args.iterations):
                trainer.step()
            rows[name] = args.iterations / (time.perf_counter() - t0)
        print(f"{name:>26}: {rows[name]:.1f} gradient updates/s (batch {args.batch_size})",
              flush=True)
    atomic_write_text(args.json, json.dumps({
        "command": " ".join(["python", *sys.argv]), "updates_per_s": rows,
        "batch_size": args.batch_size, "torch_threads": torch.get_num_threads(),
        "machine": f"{platform.platform()} | {os.cpu_count()} CPUs"}, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
