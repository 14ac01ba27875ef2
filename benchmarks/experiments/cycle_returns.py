"""The offline critics' objective against the cycle: per-cycle vs per-second discounted returns.

    python benchmarks/cycle_returns.py --dataset runs/s19/exploreq0 \\
        --base-plan runs/pipeline-s1/nes/plan.json --json benchmarks/results/cycle_returns.json

For every episode of a dataset recorded on one fixed plan per episode (exploration episodes on
their own shared cycle, ``tsc data explore --cycle-shift-s``, best without per-cycle noise), the
global reward's discounted return from each recorded cycle start is averaged over the episode's
cycle starts, as a critic's Q averages over the data's states, in the two forms of
``OfflineConfig.discount``:

- ``cycle``: ``sum_j gamma^j r_{k+j}`` (one gamma and one reward, a waiting rate, per cycle);
- ``time``: ``sum_j gamma^(w_k + .. + w_{k+j-1}) w_{k+j} r_{k+j}``, ``w = C / C_b`` (each cycle
  for its seconds, ``C_b`` the base plan's shared cycle).

Episodes are grouped by their cycle (10-s bins) next to their simulated waiting_time_s: the form
that ranks the bins as the waiting does is the one a critic can learn the cycle from. No
simulator runs. Writes the table as JSON atomically.
"""

from __future__ import annotations

import argparse
import collections
import sys

import numpy as np
from common import stamp, write_json

from tsc_algos.data import OfflineDataset
from tsc_env.plan import SignalPlan


def returns(r: np.ndarray, w: np.ndarray, gamma: float) -> tuple[float, float]:
    """(per-cycle, per-second) discounted returns from every cycle start, averaged."""
    n = len(r)
    per_cycle = [sum(gamma ** j * r[k + j] for j in range(n - k)) for k in range(n)]
    per_second = []
    for k in range(n):
        elapsed = np.concatenate([[0.0], np.cumsum(w[k:-1])])   # base cycles before cycle k + j
        per_second.append(float(np.sum(gamma ** elapsed * w[k:] * r[k:])))
    return float(np.mean(per_cycle)), float(np.mean(per_second))


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--dataset", required=True)
    p.add_argument("--base-plan", required=True, help="plan with one shared cycle (C_b)")
    p.add_argument("--gamma", type=float, default=0.9)
    p.add_argument("--bin-s", type=int, default=10)
    p.add_argument("--json", default=None)
    args = p.parse_args()
    c_base = SignalPlan.load(args.base_plan).shared_cycle_s
    if c_base is None:
        sys.exit(f"--base-plan {args.base_plan}: its intersections have different cycles")
    ds = OfflineDataset.open(args.dataset)
    bins: dict[int, list] = collections.defaultdict(list)
    for cid in ds.chunk_ids():
        tr, _, info = ds.load_chunk(cid)
        r = tr["next", "reward"].reshape(-1).numpy().astype(float)
        w = tr["cycle_s"].reshape(-1).numpy().astype(float) / c_base
        per_cycle, per_second = returns(r, w, args.gamma)
        cycle = int(info.get("cycle_s", round(float(tr["cycle_s"].reshape(-1)[0]))))
        bins[cycle // args.bin_s * args.bin_s].append(
            (info["metrics"]["waiting_time_s"], per_cycle, per_second))
    rows = []
    print(f"base cycle {c_base} s, gamma {args.gamma}")
    print("cycle (s)  episodes  waiting_time_s  per-cycle return  per-second return")
    for lo, v in sorted(bins.items()):
        a = np.array(v).mean(0)
        rows.append({"cycle_from_s": lo, "cycle_to_s": lo + args.bin_s - 1, "episodes": len(v),
                     "waiting_time_s": a[0], "return_per_cycle": a[1],
                     "return_per_second": a[2]})
        print(f"{lo:3d}-{lo + args.bin_s - 1:<3d}  {len(v):8d}  {a[0]:14.2f}  {a[1]:16.1f}  "
              f"{a[2]:17.1f}")
    if args.json:
        write_json(args.json, {**stamp(), "dataset": args.dataset, "base_cycle_s": c_base,
                               "gamma": args.gamma, "bins": rows})
    return 0


if __name__ == "__main__":
    sys.exit(main())
