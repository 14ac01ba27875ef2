"""The fixed plan a learned controller amounts to: its actors' mean greens over a dataset.

    python benchmarks/mean_plan.py --policy runs/abl16-e2/e2d10/seed2/policy.pt \\
        --dataset runs/data8-s1 \\
        --out benchmarks/results/artifacts/arterial5-diagnostic/mean-e2d10-s2.json

Every recorded state (cycle start) of the dataset goes through the policy's actors; the mean
greens per intersection, clipped to the plan's bounds and projected onto its cycle in whole
seconds, replace the base plan's. No simulator runs: the states are the training data's, never
the validation or held-out seeds'. ``tsc bench --controllers plan:OUT`` then says how much of the
controller's gain a fixed plan keeps (docs/offline.md, "Longer training, and a second round").
"""

from __future__ import annotations

import argparse
import sys

import numpy as np
import torch

from tsc_algos.data.dataset import OfflineDataset
from tsc_algos.maddpg import load_policy


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--policy", required=True, help="policy.pt of tsc train-offline / pipeline")
    p.add_argument("--dataset", required=True, help="dataset whose recorded states are used")
    p.add_argument("--out", required=True, help="plan JSON to write")
    args = p.parse_args()
    policy = load_policy(args.policy)
    transitions, _ = OfflineDataset.open(args.dataset).load()
    with torch.no_grad():
        greens = policy.actors(transitions["agents", "observation"])    # [T, N, P] seconds
    base = policy.base_plan
    mean_plan = {}
    for j, agent in enumerate(policy.agents):
        prog = base[agent]
        g = greens[:, j, :prog.n_greens]
        mean = g.mean(0).double().numpy()
        mean_plan[agent] = prog.project(np.clip(mean, prog.min_green_s, prog.max_green_s),
                                        prog.cycle_s)
        print(f"{agent}: base {list(prog.greens_s)} -> mean {np.round(mean, 2).tolist()} "
              f"(std over states {np.round(g.std(0).double().numpy(), 2).tolist()}) -> "
              f"{[int(x) for x in mean_plan[agent]]}")
    base.with_greens(mean_plan).save(args.out)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
