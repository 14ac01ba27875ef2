"""Waiting time against camera-outage rate: fixed-time plans and the offline controller with and
without its fixed-time fallback (docs/robustness.md).

    python benchmarks/robustness.py                     # the shipped arterial5 controller
    python benchmarks/robustness.py --seeds 10000 10001 10002 \\
        --plan runs/pipeline-s1/nes/plan.json --out runs/robustness2 --workers 1 \\
        --policy "runs/ablation/bounded+ba+src/seed0/policy.pt"   # docs/robustness.md's table

Controllers: the scenario's current plan, the base plan the controller falls back to
(``plan:PLAN``; default: the policy's own base plan, written to ``--out``), the offline MADDPG
controller (``policy:POLICY``, default the pipeline's from today's plan,
``benchmarks/results/artifacts/arterial5-pipeline-from-current/policy.pt``; an agent whose
observation is missing gets the base plan's greens) and the same without the fallback
(``policy-nofallback:POLICY``, its actor acts on the env's filled observation). Faults:
``outage:RATE`` for each rate (random per-agent outages, geometric lengths of mean 3 cycles, see
:mod:`tsc_env.faults`), every rate its own rows, same SUMO seeds (so the same traffic demand and,
per rate, the same outages for controllers with the same cycle: the base plan and the controller
built around it; the current plan's 150-s cycle gives other cycles, which it does not read
anyway).

Episodes run through ``tsc_env.bench.run_bench`` (resumable: ``--out``/results.json); writes
``benchmarks/results/robustness.json`` (command, machine, rows, the fallback check) and
``docs/figures/robustness.png``, and prints a markdown table. The fallback check compares the
controller with fallback with the base plan per seed (paired: same demand, same outages): the
requirement (docs/robustness.md) is "never worse than its base plan by more than noise at any
rate, and equal to it at 100% outage" (equal only when ``--plan`` is the policy's own base plan:
``policy_base_plan_is_plan`` in the JSON).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np
from common import stamp, write_json

from tsc_env.bench import episode_key, fault_specs, run_bench
from tsc_env.faults import FaultModel
from tsc_env.metrics import METRIC_NAMES
from tsc_env.plan import SignalPlan
from tsc_env.seeds import HELDOUT_SEEDS

RATES = (0.0, 0.1, 0.2, 0.5, 0.8, 1.0)
SEEDS = HELDOUT_SEEDS
# the offline controller of tsc pipeline --start current
SHIPPED_POLICY = "benchmarks/results/artifacts/arterial5-pipeline-from-current/policy.pt"


def fallback_check(episodes: dict, scenario: str, policy_ctrl: str, base_ctrl: str,
                   specs: list[str], rates: list[float], seeds: list[int], fill: str) -> list[dict]:
    """Per rate: paired (same seed) waiting-time differences policy - base plan, their mean and
    standard error, and whether every metric of every seed is identical."""
    rows = []
    for rate, spec in zip(rates, specs):
        pol = [episodes[episode_key(scenario, policy_ctrl, s, spec, fill)] for s in seeds]
        base = [episodes[episode_key(scenario, base_ctrl, s, spec, fill)] for s in seeds]
        diff = np.array([p["waiting_time_s"] - b["waiting_time_s"] for p, b in zip(pol, base)])
        se = float(diff.std(ddof=1) / np.sqrt(len(diff))) if len(diff) > 1 else float("nan")
        rows.append({"rate": rate, "faults": spec, "paired_diff_s": diff.tolist(),
                     "mean_diff_s": float(diff.mean()), "se_diff_s": se,
                     "identical": all(all(p[m] == b[m] for m in METRIC_NAMES)
                                      for p, b in zip(pol, base))})
    return rows


def plot(rows: list[dict], controllers: dict[str, str], rates: list[float], path: Path,
         title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    styles = ["s--", "o--", "^-", "v:"]
    for (label, ctrl), style in zip(controllers.items(), styles):
        ms = [r["waiting_time_s"]["mean"] for r in rows if r["controller"] == ctrl]
        sd = [r["waiting_time_s"]["std"] for r in rows if r["controller"] == ctrl]
        ax.errorbar(rates, ms, yerr=sd, fmt=style, capsize=3, label=label)
    ax.set_xlabel("camera outage rate (fraction of agent-cycles down)")
    ax.set_ylabel("mean waiting time per vehicle (s)")
    ax.set_title(title, fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scenario", default="arterial5")
    ap.add_argument("--rates", type=float, nargs="+", default=list(RATES))
    ap.add_argument("--seeds", type=int, nargs="+", default=list(SEEDS))
    ap.add_argument("--plan", "--nes-plan", dest="plan", default=None,
                    help="the base plan's row and the fallback check's reference (default: the "
                         "policy's own base plan)")
    ap.add_argument("--policy", default=SHIPPED_POLICY)
    ap.add_argument("--outage-len", type=float, default=3.0,
                    help="mean outage length in cycles (geometric)")
    ap.add_argument("--fault-fill", choices=["zeros", "last"], default="zeros")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", default="runs/robustness", help="bench folder (resumable)")
    ap.add_argument("--results", default="benchmarks/results/robustness.json")
    ap.add_argument("--figure", default="docs/figures/robustness.png")
    args = ap.parse_args(argv)

    from tsc_algos.maddpg.policy import load_policy

    for path in (args.plan, args.policy):
        if path is not None and not Path(path).is_file():
            raise SystemExit(f"not found: {path} (see --plan, --policy)")
    policy_base = load_policy(args.policy).base_plan
    if args.plan is None:  # the plan the controller falls back to
        args.plan = str(Path(args.out) / "policy_base_plan.json")
        Path(args.out).mkdir(parents=True, exist_ok=True)
        policy_base.save(args.plan)
    args.rates = list(dict.fromkeys(args.rates))
    specs = fault_specs([FaultModel.outage(r, args.outage_len) for r in args.rates])
    controllers = {"current plan": "current", "base plan": f"plan:{args.plan}",
                   "offline, fallback": f"policy:{args.policy}",
                   "offline, no fallback": f"policy-nofallback:{args.policy}"}
    ctrls = list(controllers.values())

    def progress(key: str) -> None:
        print(f"  done {key}", file=sys.stderr, flush=True)

    summary = run_bench([args.scenario], ctrls, args.seeds, args.out, workers=args.workers,
                        progress=progress, faults=specs, fault_fill=args.fault_fill)
    episodes = json.loads((Path(args.out) / "results.json").read_text())["episodes"]
    rows = summary["rows"]

    base_is_plan = policy_base.to_json() == SignalPlan.load(args.plan).to_json()
    check = fallback_check(episodes, args.scenario, ctrls[2], ctrls[1], specs, args.rates,
                           args.seeds, args.fault_fill)

    md = [f"Waiting time (s, mean ± std over seeds {args.seeds}) against the outage rate; "
          f"{args.scenario}, fill {args.fault_fill!r}.", "",
          "| controller | " + " | ".join(f"{r:g}" for r in args.rates) + " |",
          "|---|" + "---|" * len(args.rates)]
    for label, c in controllers.items():
        cells = []
        for spec in specs:
            r = next(r for r in rows if r["controller"] == c and r.get("faults") == spec)
            cells.append(f"{r['waiting_time_s']['mean']:.2f} ± {r['waiting_time_s']['std']:.2f}")
        md.append(f"| {label} | " + " | ".join(cells) + " |")
    realized = [next(r for r in rows if r["controller"] == ctrls[2] and r.get("faults") == spec)
                ["missing_fraction"]["mean"] for spec in specs]
    md.append("| realized missing fraction | " + " | ".join(f"{m:.2f}" for m in realized) + " |")
    md += ["", "Fallback check (offline with fallback - base plan, paired per seed):", "",
           "| rate | per-seed difference (s) | mean ± s.e. (s) | identical episodes |",
           "|---|---|---|---|"]
    for c in check:
        md.append(f"| {c['rate']:g} | " + ", ".join(f"{d:+.2f}" for d in c["paired_diff_s"])
                  + f" | {c['mean_diff_s']:+.2f} ± {c['se_diff_s']:.2f} | "
                  f"{'yes' if c['identical'] else 'no'} |")
    table = "\n".join(md)
    print(table)

    plot(rows, controllers, args.rates, Path(args.figure),
         f"{args.scenario}, seeds {args.seeds}, outages geometric mean "
         f"{args.outage_len:g} cycles, fill {args.fault_fill}")
    result = {**stamp(), "scenario": args.scenario, "seeds": args.seeds,
              "rates": args.rates, "faults": specs, "fault_fill": args.fault_fill,
              "controllers": controllers, "policy_base_plan_is_plan": base_is_plan,
              "rows": rows, "fallback_check": check, "table_md": table}
    write_json(args.results, result)
    print(f"\nwrote {args.results}, {args.figure}; episodes in {args.out}/results.json",
          file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
