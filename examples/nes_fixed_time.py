"""NES on arterial5's fixed-time plan through the Python API (what `tsc nes` does).

    python examples/nes_fixed_time.py --budget 600 --workers 2          # ~15-20 min on 2 cores
    python examples/nes_fixed_time.py --budget 8 --pairs 2 --minutes 5  # a smoke run

The result is a plan: every green of every intersection, one shared cycle, ready for plain SUMO.
"""

import argparse
import dataclasses

from tsc_algos.nes import NESConfig, NESTrainer, make_evaluator
from tsc_env.evaluation import evaluate_plan, summarize
from tsc_env.scenarios import get_scenario


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--budget", type=int, default=600, help="simulator queries")
    p.add_argument("--pairs", type=int, default=10, help="antithetic pairs per generation")
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--minutes", type=int, default=None, help="shorten the window (smoke runs)")
    p.add_argument("--seed", type=int, default=0)
    args = p.parse_args()

    scenario = get_scenario("arterial5")
    if args.minutes:
        scenario = dataclasses.replace(scenario, end_s=scenario.begin_s + 60 * args.minutes)
    current = scenario.current_plan()

    # 1. the search: antithetic constraint-keeping pairs, centered ranks, NESLoss + SGD
    config = NESConfig(budget=args.budget, pairs=args.pairs, seed=args.seed)
    evaluator = make_evaluator("process", scenario, workers=args.workers)
    try:
        trainer = NESTrainer(current, evaluator, config, on_generation=lambda row: print(
            f"generation {row['generation']:2d}: {row['queries']:4d} queries, mean waiting "
            f"{row['mean_waiting_time_s']:.1f} s, cycle {row['theta_cycle_s']:.0f} s"))
        plan = trainer.run()
    finally:
        evaluator.close()

    # 2. held-out evaluation: seeds no generation used
    for name, p_ in (("current", current), ("NES", plan)):
        w = summarize(evaluate_plan(scenario, p_, config.eval_seeds))["waiting_time_s"]
        print(f"{name:>7}: waiting {w['mean']:.1f} ± {w['std']:.1f} s on seeds "
              f"{list(config.eval_seeds)}; greens {p_.greens}, cycle {p_.shared_cycle_s} s")


if __name__ == "__main__":
    main()
