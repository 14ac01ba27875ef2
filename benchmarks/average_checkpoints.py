"""Average a training run's exported checkpoints into one policy (stochastic weight averaging).

    python benchmarks/average_checkpoints.py --run runs/s20/abl-long80b/g80/seed0 \\
        --iterations 5000 5500 6000 --base-plan runs/pipeline-s1/nes/plan.json \\
        --out runs/s21/swa/seed0/swa-5000-6000.pt

A diagnostic for docs/offline.md ("Averaging the checkpoints"): the validation waiting of one
run moves by 0.3-0.5 s from checkpoint to checkpoint while the held-out curve is flat, so a
uniform average of the plateau's actor weights (Izmailov et al. 2018) might ship a steadier
controller than one noisy point. Every floating-point entry of the checkpoints' actor state
is averaged uniformly: the network weights, the shared-cycle parameter (``cycle_shift``, the
atanh of change / bound, so its average, not the changes' mean in seconds) and the observation
normalizer and base greens (the same in every checkpoint of a run, so unchanged); the boolean
observation mask is taken from the last. The result is written with
:func:`tsc_algos.maddpg.policy.export_policy` around the run's own base plan (``--base-plan``,
the plan it was trained around, not projected), so the cycle change is rounded and the plan
projected as for any exported policy, and ``tsc bench --controllers policy:OUT`` runs it. No
simulator runs.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import torch

from tsc_algos.data.spec import DatasetSpec
from tsc_algos.maddpg.policy import export_policy, load_policy
from tsc_env.plan import SignalPlan


def average_checkpoints(paths: list[Path], base_plan: SignalPlan, out: Path) -> Path:
    """Export the uniform average of the policies at ``paths`` (one run's checkpoints)."""
    if not paths:
        raise ValueError("no checkpoints to average: give at least one --iterations value")
    payloads = [torch.load(p, weights_only=True) for p in paths]
    for p, d in zip(paths, payloads):
        if d.get("kind") == "ensemble":
            raise ValueError(f"{p} is an ensemble of policies (tsc ensemble): average the "
                             "checkpoints of one training run, not an ensemble")
    keys = set(payloads[0]["state_dict"])
    for p, d in zip(paths, payloads):
        if set(d["state_dict"]) != keys or d["spec"] != payloads[0]["spec"]:
            raise ValueError(f"{p} is not a checkpoint of the same run as {paths[0]} "
                             "(another agent set, observation layout or actor form)")
    state = {k: (torch.stack([d["state_dict"][k] for d in payloads]).mean(0)
                 if payloads[-1]["state_dict"][k].is_floating_point()
                 else payloads[-1]["state_dict"][k])
             for k in payloads[-1]["state_dict"]}
    actors = load_policy(paths[-1]).actors
    actors.load_state_dict(state)
    info = {"averaged": [str(p) for p in paths]}
    out.parent.mkdir(parents=True, exist_ok=True)
    return export_policy(actors, base_plan, DatasetSpec.from_dict(payloads[-1]["spec"]), out,
                         info)


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--run", required=True, help="a training run folder (its policy-NNNNNN.pt)")
    p.add_argument("--iterations", type=int, nargs="+", required=True,
                   help="the checkpoints to average (numbers of updates)")
    p.add_argument("--base-plan", required=True, help="the base plan the run was trained around")
    p.add_argument("--out", required=True, help="the averaged policy file to write")
    args = p.parse_args()
    paths = [Path(args.run) / f"policy-{it:06d}.pt" for it in args.iterations]
    missing = [str(q) for q in paths if not q.is_file()]
    if missing:
        raise SystemExit(f"--iterations: no checkpoint {missing}")
    out = average_checkpoints(paths, SignalPlan.load(args.base_plan), Path(args.out))
    info = torch.load(out, weights_only=True)["info"]
    print(f"{out}: {len(paths)} checkpoints, shared cycle {info.get('cycle_s', 'unchanged')} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
