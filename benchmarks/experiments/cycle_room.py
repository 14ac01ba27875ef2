"""How much a plan's shared cycle is worth: the plan moved onto other cycles, benched.

    python benchmarks/cycle_room.py --plan runs/pipeline-s1/nes/plan.json \\
        --cycles 100 107 112 116 --seeds 20000 20001 20002 --workers 2 \\
        --plans-dir benchmarks/results/artifacts/arterial5-diagnostic --name nes \\
        --out runs/cycle-room --json benchmarks/results/cycle_room_validation.json

For every cycle C two plans are written, both in whole seconds within the plan's green bounds:
``<stem>-c<C>.json``, the Euclidean projection onto C (every free green moved by the same
seconds, :meth:`tsc_env.plan.SignalPlan.project`, what the offline stage's cycle step starts
from), and ``<stem>-c<C>p.json``, the greens scaled in proportion to their length, then
projected (the splits kept). Then ``tsc bench`` runs the plan and all of them on the seeds
(validation seeds for a choice, never the held-out ones), and the summary is copied to
``--json``. A diagnostic: the direction it measures is what the offline stage's cycle step
has to find from data (docs/research/offline-log.md, "Moving the shared cycle").
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
from pathlib import Path

import numpy as np

from tsc_env.bench import run_bench
from tsc_env.plan import SignalPlan


def moved_plans(plan: SignalPlan, cycle_s: int) -> tuple[SignalPlan, SignalPlan]:
    """``plan`` on ``cycle_s``: (equal shift per free green, greens scaled then projected)."""
    shifted = plan.project(cycle_s)
    scaled = {}
    for prog in plan:
        g = np.asarray(prog.greens_s, float)
        target = g * (cycle_s - prog.lost_time_s) / g.sum()
        scaled[prog.tls_id] = [int(v) for v in prog.project(target, cycle_s)]
    return shifted, plan.with_greens(scaled)


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--plan", required=True, help="plan JSON with one shared cycle")
    p.add_argument("--cycles", type=int, nargs="+", required=True, help="cycles to try, s")
    p.add_argument("--scenario", default="arterial5")
    p.add_argument("--seeds", type=int, nargs="+", required=True)
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--plans-dir", required=True, help="folder the moved plans are written to")
    p.add_argument("--name", default=None, help="file name stem of the moved plans (default: "
                                                  "the plan file's)")
    p.add_argument("--out", required=True, help="tsc bench output folder")
    p.add_argument("--json", default=None, help="copy of the bench summary")
    args = p.parse_args()
    plan = SignalPlan.load(args.plan)
    if plan.shared_cycle_s is None:
        raise SystemExit(f"{args.plan}: the cycles differ ({plan.cycles_s}); expected one")
    stem = args.name or Path(args.plan).stem
    plans_dir = Path(args.plans_dir)
    plans_dir.mkdir(parents=True, exist_ok=True)
    controllers = [f"plan:{args.plan}"]
    for c in args.cycles:
        shifted, scaled = moved_plans(plan, c)
        for suffix, q in (("", shifted), ("p", scaled)):
            path = plans_dir / f"{stem}-c{c}{suffix}.json"
            q.save(path)
            controllers.append(f"plan:{path}")
    run_bench([args.scenario], controllers, args.seeds, args.out, workers=args.workers)
    if args.json:
        shutil.copyfile(Path(args.out) / "summary.json", args.json)
    rows = json.loads((Path(args.out) / "summary.json").read_text())["rows"]
    for r in rows:
        print(f"{r['controller']}: {r['waiting_time_s']['mean']:.2f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
