"""Gradient updates per second of offline MADDPG (full method and plain), on this machine.

    python benchmarks/train_speed.py --dataset runs/pipeline/nes/dataset \\
        --base-plan runs/pipeline/nes/plan.json --iterations 200

Writes ``benchmarks/results/train_speed.json`` atomically. Each configuration runs with
``--threads`` torch intra-op threads (default: 1 and 2; ``OfflineTrainer``'s ``torch_threads``
defaults to 1, ``tsc pipeline`` trains on 2). The configurations: tsc
train-offline --preset paper's full method (``bounded,ba,src,tv``, the paper's settings) and two
reductions, and the pipeline's stage 2
(every setting of ``PipelineConfig().offline_config()``, the shipped recipe: exact projection,
deviation critic input, two critics per agent, the learned cycle step, the time discount, TD3's
target smoothing and delayed actor updates), and the same without the smoothing and the delay.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time

from common import stamp, write_json

from tsc_algos.maddpg import OFFLINE_PRESETS, OfflineConfig, OfflineTrainer
from tsc_algos.pipeline import PipelineConfig
from tsc_env.plan import SignalPlan

# tsc pipeline's stage-2 settings: the configuration the demo trains (every OfflineConfig field
# but those of the run itself)
RUN_FIELDS = ("components", "iterations", "eval_every", "seed", "batch_size")
STAGE2 = PipelineConfig().offline_config()
PIPELINE = {k: v for k, v in vars(STAGE2).items() if k not in RUN_FIELDS}
# the paper's settings (tsc train-offline --preset paper), for the full method and its reductions
PAPER = {k: v for k, v in vars(OFFLINE_PRESETS["paper"]).items() if k not in RUN_FIELDS}
# the same without TD3's target smoothing and delayed actor updates
PIPELINE_NO_TD3 = PIPELINE | {"target_noise_s": 0.0, "policy_delay": 1}


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--dataset", required=True)
    p.add_argument("--base-plan", required=True)
    p.add_argument("--iterations", type=int, default=200)
    p.add_argument("--batch-size", type=int, default=256)
    p.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    p.add_argument("--json", default="benchmarks/results/train_speed.json")
    args = p.parse_args()
    plan = SignalPlan.load(args.base_plan)
    rows = {}
    configs = [(f"full (bounded,ba,src,tv), {t} thread(s)", ("bounded", "ba", "src", "tv"), t,
                PAPER) for t in args.threads]
    configs += [(f"bounded,ba,src, {args.threads[0]} thread(s)", ("bounded", "ba", "src"),
                 args.threads[0], PAPER),
                (f"plain, {args.threads[0]} thread(s)", (), args.threads[0], PAPER)]
    configs += [(f"pipeline (bounded,ba,src, exact, 2 critics, TD3 smoothing and delay), "
                 f"{t} thread(s)", tuple(STAGE2.components), t, PIPELINE)
                for t in args.threads]
    configs += [(f"pipeline without smoothing and delay, {args.threads[-1]} thread(s)",
                 tuple(STAGE2.components), args.threads[-1], PIPELINE_NO_TD3)]
    for name, comps, threads, extra in configs:
        with tempfile.TemporaryDirectory() as tmp:
            cfg = OfflineConfig(components=comps, iterations=args.iterations + 10,
                                eval_every=10**9, batch_size=args.batch_size, **extra)
            trainer = OfflineTrainer(args.dataset, plan, cfg, tmp, torch_threads=threads)
            for _ in range(10):  # warm-up
                trainer.step()
            t0 = time.perf_counter()
            for _ in range(args.iterations):
                trainer.step()
            rows[name] = args.iterations / (time.perf_counter() - t0)
        print(f"{name:>26}: {rows[name]:.1f} gradient updates/s (batch {args.batch_size})",
              flush=True)
    facts = stamp()
    write_json(args.json, {**facts, "updates_per_s": rows, "batch_size": args.batch_size,
                           "load_average": facts["machine"]["load_average"]}, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
