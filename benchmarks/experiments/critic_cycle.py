"""What a trained run's critics say about the shared cycle: their joint Q against the cycle change.

    python benchmarks/critic_cycle.py --run runs/abl18-cyc/c10s15/seed0 \\
        --dataset runs/data8s8c10-s1 --base-plan runs/pipeline-s1/nes/plan.json

For a run trained with a cycle step (``cycle_step_s > 0``), its checkpoint is loaded (a copy, the
run is not touched), the actors' cycle change is set to each value of ``--changes`` in turn, and
the mean over the dataset's recorded states of the sum over agents of their critics' Q is
printed, every agent's greens from its own actor (the joint action, the cycle changed for all),
next to the change the run learned. No simulator runs. A diagnostic for docs/offline.md ("Moving
the shared cycle"): the actors' MADDPG objective differs (each agent's greens from its actor,
the others' from the data).
"""

from __future__ import annotations

import argparse
import math
import shutil
import sys
import tempfile
from pathlib import Path

import torch

from tsc_algos.maddpg.trainer import OfflineConfig, OfflineTrainer
from tsc_env.plan import SignalPlan


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--run", required=True, help="a training run folder (its checkpoint.pt)")
    p.add_argument("--dataset", required=True, help="the dataset the run was trained on")
    p.add_argument("--base-plan", required=True, help="the base plan it was trained around")
    p.add_argument("--changes", type=float, nargs="+",
                   default=[-14, -10, -6, -2, 0, 2, 6, 10, 14], help="cycle changes, seconds")
    args = p.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        shutil.copy(Path(args.run) / "checkpoint.pt", Path(tmp) / "checkpoint.pt")
        ck = torch.load(Path(tmp) / "checkpoint.pt", weights_only=True)
        cfg = OfflineConfig(**{k: tuple(v) if isinstance(v, list) else v
                               for k, v in ck["config"].items()})
        if cfg.cycle_step_s <= 0:
            raise SystemExit(f"{args.run} was trained without a cycle step (cycle_step_s=0)")
        bad = [c for c in args.changes if abs(c) >= cfg.cycle_step_s]
        if bad:
            raise SystemExit(f"--changes {bad}: expected |change| < cycle_step_s = "
                             f"{cfg.cycle_step_s}")
        trainer = OfflineTrainer(args.dataset, SignalPlan.load(args.base_plan), cfg, tmp)
        obs = trainer.recorded["agents", "observation"]
        loss = trainer.loss
        with loss.actor_network_params.to_module(loss.actor_network), \
                loss.value_network_params.to_module(loss.value_network), torch.no_grad():
            actors, critics = loss.actor_network.module, loss.value_network.module
            learned = float(actors.cycle_change_s())
            rows = []
            for c in args.changes:
                actors.cycle_shift.fill_(math.atanh(c / cfg.cycle_step_s))
                rows.append((c, float(critics(obs, actors(obs)).sum(-1).mean())))
    print(f"{args.run}: learned cycle change {learned:+.2f} s")
    for c, q in rows:
        print(f"  change {c:+6.1f} s: mean joint Q {q:.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
