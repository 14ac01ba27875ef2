"""Take a scenario's current fixed-time plan, retime it, export it, and evaluate both.

    python examples/evaluate_plan.py --cycle 100 --seeds 0 1 --out runs/example-plan

Writes plan.json (lossless) and plan.add.xml (plain ``sumo -a plan.add.xml`` runs it).
"""

import argparse
from pathlib import Path

from tsc_env.evaluation import evaluate_plan, summarize
from tsc_env.scenarios import get_scenario

parser = argparse.ArgumentParser()
parser.add_argument("--scenario", default="arterial5")
parser.add_argument("--cycle", type=int, default=100, help="shared cycle length, seconds")
parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1])
parser.add_argument("--out", type=Path, default=Path("runs/example-plan"))
args = parser.parse_args()

scenario = get_scenario(args.scenario)
current = scenario.current_plan()
print("current plan:", current.greens, "cycle", current.shared_cycle_s, "s")

# Keep the current splits, move every intersection onto the new shared cycle (exact projection).
retimed = current.project(args.cycle)
print("retimed plan:", retimed.greens, "cycle", retimed.shared_cycle_s, "s")
retimed.save(args.out / "plan.json")
retimed.write_sumo_additional(args.out / "plan.add.xml", align_to_s=scenario.begin_s)

for name, plan in [("current", current), (f"cycle {args.cycle} s", retimed)]:
    runs = evaluate_plan(scenario, plan, args.seeds)
    w = summarize(runs)["waiting_time_s"]
    print(f"{name:>12}: mean waiting {w['mean']:.1f} ± {w['std']:.1f} s over seeds {args.seeds}")
