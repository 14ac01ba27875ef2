"""The fixed plan a learned controller amounts to: its actors' mean greens over a dataset.

    python benchmarks/mean_plan.py --policy runs/abl16-e2/e2d10/seed2/policy.pt \\
        --dataset runs/data8-s1 \\
        --out benchmarks/results/artifacts/arterial5-diagnostic/mean-e2d10-s2.json

Every recorded state (cycle start) of the dataset goes through the policy's actors; the mean
greens per intersection, clipped to the plan's bounds and projected onto its cycle in whole
seconds, replace the base plan's. No simulator runs: the states are the training data's, never
the validation or held-out seeds'. ``tsc bench --controllers plan:OUT`` then says how much of the
controller's gain a fixed plan keeps (docs/research/offline-log.md, "Longer training, and a
second round").
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

from tsc_algos.data.dataset import OfflineDataset
from tsc_algos.maddpg import load_policy, mean_plan


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--policy", required=True, help="policy.pt of tsc train-offline / pipeline")
    p.add_argument("--dataset", required=True, help="dataset whose recorded states are used")
    p.add_argument("--out", required=True, help="plan JSON to write")
    args = p.parse_args()
    policy = load_policy(args.policy)
    transitions, _ = OfflineDataset.open(args.dataset).load()
    obs = transitions["agents", "observation"]
    plan = mean_plan(policy, obs)
    greens = policy.batch_greens(obs)            # [T, N, P] seconds (an ensemble: the mean)
    for j, agent in enumerate(policy.agents):
        n = plan[agent].n_greens
        g = greens[:, j, :n]
        print(f"{agent}: base {list(policy.base_plan[agent].greens_s)} -> mean "
              f"{np.round(g.mean(0).numpy(), 2).tolist()} (std over states "
              f"{np.round(g.std(0).numpy(), 2).tolist()}) -> {list(plan[agent].greens_s)}")
    plan.save(args.out)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
