"""A worked example of the data-side transforms on one real recorded cycle of arterial5.

    python examples/data_worked_example.py --out runs/worked-example

Records one episode of the current plan (seed 0, traces on), then prints, for the first cycle:
the trace of J3 (green index and local waiting per sampling step), the batch-augmented
transitions of that cycle, SRC's clip values and rewards, and some truncated value targets.
docs/data.md quotes its output.
"""

import argparse
import dataclasses

import torch

from tsc_algos.data import PlanSource, collect
from tsc_algos.data.transforms import (
    BatchAugmentation,
    SurrogateRewardClipping,
    truncated_value_targets,
)
from tsc_env.scenarios import get_scenario


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--out", default="runs/worked-example")
    p.add_argument("--cycles", type=int, default=4)
    args = p.parse_args()

    sc = get_scenario("arterial5")
    sc = dataclasses.replace(sc, end_s=sc.begin_s + 150 * args.cycles)
    ds = collect(args.out, sc, [PlanSource(sc.current_plan().to_json(), name="current")], [0],
                 workers=1)
    tr, st = ds.load()
    d = ds.spec.delta_s
    j = ds.spec.agents.index("J3")
    start, length = int(tr["trace", "start"][0]), int(tr["trace", "length"][0])
    green = st["agents", "green"][start:start + length]
    w_j3 = -st["agents", "reward"][start:start + length, j]
    w_g = -st["reward"][start:start + length]
    print(f"cycle 0: C = {float(tr['cycle_s'][0]):.0f} s, delta_s = {d} s, ell = {length}")
    print("step k      :", list(range(length)))
    print("J3 green    :", green[:, j].tolist())
    print("J3 waiting  :", [round(x, 1) for x in w_j3.tolist()])
    r_j3 = float(tr["next", "agents", "reward"][0, j])
    print(f"r_J3 = -{w_j3.sum():.1f} / {length} = {r_j3:.2f}")
    print(f"r_g  = -{w_g.sum():.1f} / {length} = {float(tr['next', 'reward'][0]):.2f}")
    print("first greens (s):", tr["agents", "action"][0, :, 0].tolist())

    ba = BatchAugmentation(d)
    big = ba.expand(tr, st)
    first = big[(big["episode"] == 0) & (big["cycle_index"] == 0)]
    print(f"batch augmentation: factor {ba.factor:.2f} over the episode; cycle 0 gives k =",
          first["augment_k"].tolist())
    for row in first:
        k = int(row["augment_k"])
        r = float(row["next", "agents", "reward"][j])
        print(f"  k={k}: C'={float(row['cycle_s']):.0f} s, first greens "
              f"{row['agents', 'action'][:, 0].tolist()}, r_J3'={r:.2f}")

    src = SurrogateRewardClipping.fit(tr["next", "agents", "reward"], "median", alpha=0.5)
    r2 = src.surrogate(tr["next", "agents", "reward"][:1], tr["next", "reward"][:1])
    print("SRC clip c_i (median):", [round(x, 1) for x in src.clip.tolist()])
    print("SRC r'' of cycle 0   :", [round(x, 1) for x in r2.reshape(-1).tolist()])

    tv = truncated_value_targets(tr, st, ds.spec.n_greens)
    rows = tv[tv["transition"] == 0]
    print("truncated targets of J3 in cycle 0 (step: phase, mean local reward to phase end):")
    for r in rows[:: max(1, length // 6)]:
        print(f"  step {int(r['step']) - start}: phase {int(r['agents', 'phase'][j])}, "
              f"{float(r['agents', 'target_local'][j]):.2f}")
    assert torch.isfinite(tv["agents", "target_local"]).all()


if __name__ == "__main__":
    main()
