"""The ``tsc`` command. One home for the CLI.

Commands that only need the environment (``scenarios``, ``evaluate``) import no torch, so they work
on the base install; algorithm commands import their modules when they run.

    tsc scenarios
    tsc evaluate --scenario arterial5 --plan current --seeds 0 1 2 [--json] [--workers N]
    tsc nes --scenario arterial5 --budget 600 --workers 2 --out runs/nes
    tsc bench --scenarios arterial5 cologne8 --controllers current webster --seeds 0 1 2
    tsc bench --controllers current policy:runs/marl/policy.pt --faults outage:0.2 outage:0.5
    tsc data info runs/nes/dataset
    tsc train-offline --dataset runs/nes/dataset --base-plan runs/nes/plan.json --out runs/marl
    tsc pipeline --scenario arterial5 --out runs/pipeline
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path

from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TimeElapsedColumn
from rich.table import Table

console = Console(stderr=True)


def _load_plan(spec: str, scenario):
    from tsc_env.plan import SignalPlan

    if spec == "current":
        return scenario.current_plan()
    return SignalPlan.load(spec)


def cmd_scenarios(args: argparse.Namespace) -> int:
    from tsc_env.scenarios import list_scenarios

    rows = [{"name": s.name, "env_id": s.env_id, "window_s": [s.begin_s, s.end_s],
             "warmup_s": s.warmup_s, "description": s.description} for s in list_scenarios()]
    if args.json:
        print(json.dumps(rows, indent=2))
        return 0
    table = Table(title="tsc scenarios")
    for col in ("name", "PettingZoo id", "window (s)", "warm-up (s)", "description"):
        table.add_column(col)
    for r in rows:
        table.add_row(r["name"], r["env_id"], f"{r['window_s'][0]}-{r['window_s'][1]}",
                      str(r["warmup_s"]), r["description"])
    Console().print(table)
    return 0


def cmd_evaluate(args: argparse.Namespace) -> int:
    from tsc_env.evaluation import evaluate_plan, summarize
    from tsc_env.metrics import METRIC_NAMES
    from tsc_env.scenarios import get_scenario

    scenario = get_scenario(args.scenario)
    plan = _load_plan(args.plan, scenario)
    with Progress("[progress.description]{task.description}", BarColumn(),
                  MofNCompleteColumn(), TimeElapsedColumn(), console=console,
                  disable=args.json) as bar:
        task = bar.add_task(f"{scenario.name}: {args.plan}", total=len(args.seeds))
        runs = evaluate_plan(scenario, plan, args.seeds, workers=args.workers,
                             progress=lambda _: bar.advance(task))
    summary = summarize(runs)
    if args.json:
        print(json.dumps({"scenario": scenario.name, "plan": args.plan, "seeds": args.seeds,
                          "runs": [{"seed": r.seed, **r.metrics.to_dict()} for r in runs],
                          "summary": summary}, indent=2))
        return 0
    table = Table(title=f"{scenario.name}, plan {args.plan}, seeds {args.seeds}")
    table.add_column("metric")
    for r in runs:
        table.add_column(f"seed {r.seed}", justify="right")
    table.add_column("mean ± std", justify="right")
    for name in METRIC_NAMES:
        vals = [getattr(r.metrics, name) for r in runs]
        s = summary[name]
        table.add_row(name, *[f"{v:.2f}" for v in vals], f"{s['mean']:.2f} ± {s['std']:.2f}")
    Console().print(table)
    return 0


def cmd_nes(args: argparse.Namespace) -> int:
    from tsc_algos.nes.run import run_nes
    from tsc_algos.nes.trainer import NESConfig
    from tsc_env.scenarios import get_scenario

    scenario = get_scenario(args.scenario)
    config = NESConfig(budget=args.budget, pairs=args.pairs, sigma=args.sigma, lr=args.lr,
                       optimizer=args.optimizer, sampler=args.sampler, seed=args.seed,
                       fitness=args.fitness, eval_seeds=tuple(args.eval_seeds))
    evaluator = "ray" if args.ray or args.ray_address else args.evaluator
    with Progress("[progress.description]{task.description}", BarColumn(), MofNCompleteColumn(),
                  TimeElapsedColumn(), console=console) as bar:
        task = bar.add_task(f"NES {scenario.name} (queries)", total=args.budget)

        def advance(row: dict) -> None:
            bar.update(task, completed=row["queries"],
                       description=f"NES gen {row['generation']}: mean "
                       f"{row[f'mean_{args.fitness}']:.1f}, cycle {row['theta_cycle_s']:.0f} s")

        summary = run_nes(scenario, args.out, config, base_plan=_load_plan(args.plan, scenario),
                          evaluator=evaluator, workers=args.workers,
                          ray_address=args.ray_address, on_generation=advance,
                          record=not args.no_record)
    cur, nes = summary["current"]["waiting_time_s"], summary["nes"]["waiting_time_s"]
    console.print(f"held-out seeds {summary['heldout_seeds']}: waiting {cur['mean']:.1f} s "
                  f"(base plan) -> {nes['mean']:.1f} s (NES), "
                  f"{100 * summary['waiting_reduction']:.1f}% lower; outputs in {args.out}")
    return 0


def cmd_bench(args: argparse.Namespace) -> int:
    from tsc_env.bench import fault_specs, run_bench

    specs = fault_specs(args.faults)  # a malformed spec stops here, before any episode
    total = len(args.scenarios) * len(args.controllers) * len(args.seeds) * len(specs)
    with Progress("[progress.description]{task.description}", BarColumn(), MofNCompleteColumn(),
                  TimeElapsedColumn(), console=console) as bar:
        task = bar.add_task("bench episodes", total=total)
        summary = run_bench(args.scenarios, args.controllers, args.seeds, args.out,
                            workers=args.workers,
                            progress=lambda key: bar.update(task, advance=1, description=key),
                            faults=specs, fault_fill=args.fault_fill)
    Console().print((Path(args.out) / "table.md").read_text())
    console.print(f"{len(summary['rows'])} rows; tables, JSON and plot in {args.out}")
    return 0


def cmd_data_info(args: argparse.Namespace) -> int:
    from tsc_algos.data.dataset import OfflineDataset

    summary = OfflineDataset.open(args.path).summary()
    if args.json:
        print(json.dumps(summary, indent=2))
        return 0
    table = Table(title=f"dataset {summary['root']}")
    table.add_column("field")
    table.add_column("value")
    for key in ("scenario", "agents", "n_greens", "episodes", "transitions", "sources",
                "cycle_s"):
        table.add_row(key, str(summary[key]))
    g = summary["reward_global"]
    table.add_row("reward_global", f"mean {g['mean']:.1f}, std {g['std']:.1f}, "
                                   f"median {g['median']:.1f}, [{g['min']:.1f}, {g['max']:.1f}]")
    for a, r in summary["reward_local"].items():
        table.add_row(f"reward_local {a}", f"mean {r['mean']:.1f}, median {r['median']:.1f}, "
                                           f"[{r['min']:.1f}, {r['max']:.1f}]")
    Console().print(table)
    return 0


def cmd_train_offline(args: argparse.Namespace) -> int:
    from tsc_algos.maddpg.trainer import OfflineConfig, OfflineTrainer, process_evaluator
    from tsc_env.plan import SignalPlan

    components = tuple(c for c in args.components.split(",") if c)
    cfg = OfflineConfig(components=components, iterations=args.iterations,
                        eval_every=args.eval_every, delta_s=args.delta, seed=args.seed,
                        mean_deviation_weight=args.mean_deviation_weight,
                        eval_seeds=tuple(args.eval_seeds), scenario=args.scenario)
    evaluate = process_evaluator(args.scenario, args.workers or 2) if args.evaluate else None
    trainer = OfflineTrainer(args.dataset, SignalPlan.load(args.base_plan), cfg, args.out,
                             evaluate_fn=evaluate)
    with Progress("[progress.description]{task.description}", BarColumn(), MofNCompleteColumn(),
                  TimeElapsedColumn(), console=console) as bar:
        task = bar.add_task("offline MADDPG", total=cfg.iterations,
                            completed=trainer.state.iteration)
        curve = trainer.train(progress=lambda it, logs: bar.update(task, completed=it))
    for row in curve:
        extra = f", held-out waiting {row['waiting_time_s']:.2f} s" if "waiting_time_s" in row \
            else ""
        console.print(f"iteration {row['iteration']}: loss_value {row['loss_value']:.4f}{extra}")
    console.print(f"policy: {Path(args.out) / 'policy.pt'} (use it as policy:PATH in tsc bench)")
    return 0


def cmd_pipeline(args: argparse.Namespace) -> int:
    from tsc_algos.pipeline import run_pipeline

    run_pipeline(args.scenario, args.out, budget=args.budget, iterations=args.iterations,
                 eval_every=args.eval_every, seed=args.seed, workers=args.workers,
                 mean_deviation_weight=args.mean_deviation_weight,
                 components=tuple(c for c in args.components.split(",") if c),
                 progress=lambda msg: console.print(msg))
    Console().print((Path(args.out) / "report.md").read_text())
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="tsc", description="Traffic-signal control over SUMO.")
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("scenarios", help="list the scenarios and their PettingZoo ids")
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")
    p.set_defaults(func=cmd_scenarios)

    p = sub.add_parser("evaluate", help="evaluate a fixed-time plan on seeds")
    p.add_argument("--scenario", default="arterial5")
    p.add_argument("--plan", default="current", help="'current' or a plan JSON file")
    p.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    p.add_argument("--workers", type=int, default=None, help="worker processes (default: cores)")
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")
    p.set_defaults(func=cmd_evaluate)

    p = sub.add_parser("bench", help="controllers/agents on scenarios x seeds -> tables, plot")
    p.add_argument("--scenarios", nargs="+", default=["arterial5"],
                   help="names (tsc scenarios) or .sumocfg paths")
    p.add_argument("--controllers", nargs="+", default=["current", "webster", "max-pressure",
                                                        "actuated", "random"],
                   help="current, webster, max-pressure, actuated, random, plan:PATH, "
                        "policy:PATH, policy-nofallback:PATH, "
                        "module:callable (callable(env) -> policy)")
    p.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    p.add_argument("--workers", type=int, default=None)
    p.add_argument("--faults", nargs="+", default=None, metavar="SPEC",
                   help="camera outages in every env episode, one row set per spec: "
                        "outage:RATE[:len=L|:fixed=L], schedule:AGENT@FROM-TO[,...], joined by "
                        "'+'; 'none' for a set without faults (see tsc_env.faults)")
    p.add_argument("--fault-fill", choices=["zeros", "last"], default="zeros",
                   help="what a missing observation holds (default zeros)")
    p.add_argument("--out", default="runs/bench")
    p.set_defaults(func=cmd_bench)

    p = sub.add_parser("train-offline", help="offline MADDPG from a dataset (no simulator)")
    p.add_argument("--dataset", required=True)
    p.add_argument("--base-plan", required=True, help="plan JSON the actions are bounded around")
    p.add_argument("--components", default="bounded,ba,src,tv",
                   help="comma-separated subset of bounded,ba,src,tv ('' for plain MADDPG)")
    p.add_argument("--iterations", type=int, default=5000)
    p.add_argument("--eval-every", type=int, default=1000)
    p.add_argument("--delta", type=float, default=5.0, help="action bound, seconds")
    p.add_argument("--mean-deviation-weight", type=float, default=0.0,
                   help="weight of loss_mean_deviation (0: the paper's loss; docs/offline.md)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--scenario", default="arterial5")
    p.add_argument("--evaluate", action="store_true",
                   help="evaluate checkpoints in the simulator (separate processes)")
    p.add_argument("--eval-seeds", type=int, nargs="+", default=[10_000, 10_001, 10_002])
    p.add_argument("--workers", type=int, default=None)
    p.add_argument("--out", default="runs/marl")
    p.set_defaults(func=cmd_train_offline)

    p = sub.add_parser("pipeline", help="NES -> dataset -> offline MADDPG -> evaluation report")
    p.add_argument("--scenario", default="arterial5")
    p.add_argument("--budget", type=int, default=600)
    p.add_argument("--iterations", type=int, default=3000)
    p.add_argument("--eval-every", type=int, default=1000)
    p.add_argument("--components", default="bounded,ba,src",
                   help="offline components (bounded,ba,src,tv); the default is the ablation's "
                        "best on arterial5, docs/offline.md")
    p.add_argument("--mean-deviation-weight", type=float, default=0.0,
                   help="weight of loss_mean_deviation (0: the paper's loss; docs/offline.md)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--workers", type=int, default=None)
    p.add_argument("--out", default="runs/pipeline")
    p.set_defaults(func=cmd_pipeline)

    p = sub.add_parser("data", help="offline datasets")
    data_sub = p.add_subparsers(dest="data_command", required=True)
    q = data_sub.add_parser("info", help="transitions, agents, plans, reward statistics")
    q.add_argument("path")
    q.add_argument("--json", action="store_true")
    q.set_defaults(func=cmd_data_info)

    p = sub.add_parser("nes", help="optimize the fixed-time plan with NES (resumes from --out)")
    p.add_argument("--scenario", default="arterial5")
    p.add_argument("--plan", default="current", help="starting plan: 'current' or a JSON file")
    p.add_argument("--budget", type=int, default=600, help="simulator queries")
    p.add_argument("--pairs", type=int, default=10, help="antithetic pairs per generation")
    p.add_argument("--sigma", type=float, default=3.0, help="perturbation scale, seconds")
    p.add_argument("--lr", type=float, default=15.0, help="alpha of the NES update")
    p.add_argument("--optimizer", choices=["sgd", "adam"], default="sgd")
    p.add_argument("--sampler", choices=["least_phases", "conditioned"], default="least_phases")
    p.add_argument("--fitness", default="waiting_time_s")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--eval-seeds", type=int, nargs="+", default=[10_000, 10_001, 10_002])
    p.add_argument("--evaluator", choices=["process", "sequential", "ray"], default="process")
    p.add_argument("--workers", type=int, default=None)
    p.add_argument("--ray", action="store_true", help="evaluate with a local Ray")
    p.add_argument("--ray-address", default=None, help="join an existing Ray cluster")
    p.add_argument("--no-record", action="store_true",
                   help="do not record the queries into OUT/dataset")
    p.add_argument("--out", default="runs/nes")
    p.set_defaults(func=cmd_nes)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except (ValueError, FileNotFoundError, RuntimeError, ModuleNotFoundError) as exc:
        console.print(f"[red]error:[/red] {exc}")
        return 2


if __name__ == "__main__":
    sys.exit(main())
