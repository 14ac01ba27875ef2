"""NES against CMA-ES and random search at the same budget, on a map (arterial5), held-out seeds.

All of them search the same constrained parametrization: a vector of greens mapped onto the shared
cycle by :meth:`PlanGeometry.feasible_point` (the mean implied cycle, clipped to what every
intersection can run, then the exact per-intersection projection) and rounded to whole seconds.
Each uses common random numbers within a generation (one SUMO seed per generation, a new seed each
generation, never a held-out seed); a query is one full episode. The result of each run is
evaluated on the held-out seeds. ``cmaes-offsets`` searches the offsets too (one per
intersection after the first, circular; ``tsc nes --method cmaes --offsets``); ``nes-pairs20``
is the NES candidate of docs/nes.md with twice the pairs per generation; ``cmaes-tod-warm``
searches a time-of-day schedule (``--periods`` equal periods, one plan each, in the same budget;
``tsc search --periods K``: half the budget on one plan for every period, then the periods
apart), ``cmaes-tod`` the same with every period apart from the first query
(``--period-warmup 0``), ``cmaes-tod-offsets`` the two-stage search with the offsets.

    python benchmarks/plan_search.py --methods nes cmaes cmaes-offsets random --seeds 0 1 2
    python benchmarks/plan_search.py --methods nes-pairs20 --seeds 0
    python benchmarks/plan_search.py --methods nes --fitness objective --seeds 0
    python benchmarks/plan_search.py --methods cmaes-tod-warm --seeds 0 1 2 --periods 3

Writes ``benchmarks/results/plan_search.json`` (atomically) and prints a markdown table. Runs
are resumable: a finished (method, seed) is read back from the JSON instead of rerun. The JSON
also holds runs of two NES variants whose options are removed (``nes-snes``: ``--sigma-lr``,
``nes-adam``: ``--optimizer adam``); the table lists them as such, and they rerun at commit
1b72e47.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np
from common import stamp, write_json

from tsc_algos.nes import (
    CMAESTrainer,
    NESConfig,
    NESTrainer,
    PlanGeometry,
    integer_members,
    make_evaluator,
)
from tsc_algos.nes.trainer import FITNESS_METRICS
from tsc_env.controllers.policies import write_schedule_additional
from tsc_env.evaluation import evaluate_plan, summarize
from tsc_env.plan import Period, PlanSchedule, SignalPlan
from tsc_env.scenarios import get_scenario
from tsc_env.seeds import HELDOUT_SEEDS as HELDOUT


def _versus(value: float, reference: float) -> str:
    """``"38.8% lower"`` / ``"10.1% higher"``: ``value`` against ``reference``."""
    change = 100 * (value / reference - 1)
    return f"{abs(change):.1f}% {'lower' if change <= 0 else 'higher'}"


def to_plan(base: SignalPlan, geom: PlanGeometry, x: np.ndarray) -> SignalPlan:
    return base.with_vector(integer_members(geom, [geom.feasible_point(np.asarray(x, float))])[0])


def run_nes(base, evaluator, budget, seed, args, **overrides):
    """The library's NES (``NESTrainer``, what ``tsc nes`` runs), NESConfig's other defaults
    (``overrides``: the candidate variants below)."""
    cfg = NESConfig(**{"budget": budget, "seed": seed, "sigma": args.sigma, "lr": args.lr,
                       "fitness": args.fitness, **overrides})
    trainer = NESTrainer(base, evaluator, cfg)
    plan = trainer.run()
    curve = [(r["queries"], r[f"mean_{cfg.fitness}"]) for r in trainer.state.history]
    return plan, curve


def run_nes_pairs20(base, evaluator, budget, seed, args):
    """Twice the pairs (40 queries a generation, 15 generations), alpha doubled to 30 so the
    distance stepped per query is NES's (``tsc nes --pairs 20 --lr 30``)."""
    return run_nes(base, evaluator, budget, seed, args, pairs=20, lr=2 * args.lr)


def run_cmaes(base, evaluator, budget, seed, args, offsets=False, periods=1,
              period_warmup=NESConfig.period_warmup):
    """The library's CMA-ES (``CMAESTrainer``, ``tsc nes --method cmaes``): pycma from 2 sigma,
    bit for bit the loop this script ran before the library had it (tests/test_cmaes.py)."""
    cfg = NESConfig(method="cmaes", budget=budget, seed=seed, sigma=args.sigma, offsets=offsets,
                    periods=periods, period_warmup=period_warmup, fitness=args.fitness)
    sc = evaluator.scenario
    trainer = CMAESTrainer(base, evaluator, cfg, window_s=(sc.begin_s, sc.end_s))
    plan = trainer.run()
    curve = [(r["queries"], r[f"mean_{cfg.fitness}"]) for r in trainer.state.history]
    return plan, curve


def run_cmaes_offsets(base, evaluator, budget, seed, args):
    """CMA-ES over the greens and the offsets (``--method cmaes --offsets``)."""
    return run_cmaes(base, evaluator, budget, seed, args, offsets=True)


def run_cmaes_tod(base, evaluator, budget, seed, args):
    """A time-of-day schedule: ``--periods`` equal periods, one plan each, every period's
    greens searched from the first query (``tsc search --periods K --period-warmup 0``)."""
    return run_cmaes(base, evaluator, budget, seed, args, periods=args.periods,
                     period_warmup=0.0)


def run_cmaes_tod_warm(base, evaluator, budget, seed, args):
    """A time-of-day schedule searched in two stages (``tsc search --periods K``, the
    default): half the budget on one plan for every period, then the periods apart."""
    return run_cmaes(base, evaluator, budget, seed, args, periods=args.periods)


def run_cmaes_tod_offsets(base, evaluator, budget, seed, args):
    """A time-of-day schedule with the (first period's) offsets searched too."""
    return run_cmaes(base, evaluator, budget, seed, args, offsets=True, periods=args.periods)


def run_random(base, evaluator, budget, seed, args):
    """Uniform cycles in the shared range, Dirichlet splits; the best single-seed member wins."""
    geom = PlanGeometry.from_plan(base)
    rng = np.random.default_rng(seed)
    lo, hi = geom.cycle_range()
    queries, gen, curve, best = 0, 0, [], (np.inf, None)
    batch = 20
    while queries + batch <= budget:
        xs = []
        for _ in range(batch):
            cycle = rng.uniform(lo, min(hi, 200.0))
            x = np.concatenate([rng.dirichlet(np.ones(len(range(s.start, s.stop)))) *
                                (cycle - L) for s, L in zip(geom.slices, geom.lost_time_s)])
            xs.append(geom.project(x, cycle))
        plans = [to_plan(base, geom, x) for x in xs]
        runs = evaluator.evaluate(plans, 3_000_000 * (seed + 1) + gen)
        f = [r.metrics.waiting_time_s for r in runs]
        i = int(np.argmin(f))
        if f[i] < best[0]:
            best = (f[i], plans[i])
        queries += batch
        gen += 1
        curve.append((queries, float(best[0])))
    return best[1], curve


def write_artifacts(base: SignalPlan, run: dict, root: Path, scenario) -> Path:
    """``root/<scenario>-<method>/seed<k>/plan.json`` and ``plan.add.xml`` of one finished run
    (its greens and offsets on the base plan's phases), so anyone can rerun it in plain
    ``sumo -a`` or ``tsc bench --controllers plan:PATH`` without searching again."""
    out = root / f"{scenario.name}-{run['method']}" / f"seed{run['seed']}"
    out.mkdir(parents=True, exist_ok=True)
    if "periods" in run:  # a time-of-day schedule: its programs and <WAUT>s
        sched = PlanSchedule(tuple(
            Period(p["start_s"], base.with_greens({t: list(g) for t, g in p["plan"].items()})
                   .with_offsets(p["offsets_s"])) for p in run["periods"]))
        sched.save(out / "plan.json")
        write_schedule_additional(out / "plan.add.xml", scenario, sched)
        return out
    plan = base.with_greens({t: list(g) for t, g in run["plan"].items()})
    plan = plan.with_offsets(run.get("offsets_s") or {})
    plan.save(out / "plan.json")
    plan.write_sumo_additional(out / "plan.add.xml", align_to_s=scenario.begin_s)
    return out


def describe(plan: SignalPlan | PlanSchedule) -> dict:
    """What a run's JSON keeps of its plan (a schedule: its periods; ``plan`` is the first)."""
    first = plan.first_plan if isinstance(plan, PlanSchedule) else plan
    out = {"plan": first.greens, "offsets_s": first.offsets_s, "cycle_s": first.shared_cycle_s}
    if isinstance(plan, PlanSchedule):
        out["periods"] = [{"start_s": p.start_s, "plan": p.plan.greens,
                           "offsets_s": p.plan.offsets_s, "cycle_s": p.plan.shared_cycle_s}
                          for p in plan.periods]
    return out


METHODS = {"nes": run_nes, "nes-pairs20": run_nes_pairs20, "cmaes": run_cmaes,
           "cmaes-offsets": run_cmaes_offsets,
           "cmaes-tod": run_cmaes_tod, "cmaes-tod-warm": run_cmaes_tod_warm,
           "cmaes-tod-offsets": run_cmaes_tod_offsets,
           "random": run_random}
# methods whose runs the JSON keeps but whose options are gone from the library: listed in the
# table after the others, never rerun here (they ran at commit 1b72e47)
REMOVED = {"nes-snes": "tsc nes --sigma-lr", "nes-adam": "tsc nes --optimizer adam"}


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--scenario", default="arterial5",
                   help="the map (its current plan is the start; use another --json per map)")
    p.add_argument("--methods", nargs="+", default=list(METHODS), choices=list(METHODS))
    p.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    p.add_argument("--budget", type=int, default=NESConfig.budget, help="queries per run")
    p.add_argument("--sigma", type=float, default=NESConfig.sigma,
                   help="NES perturbation scale (CMA-ES starts at twice it), seconds")
    p.add_argument("--lr", type=float, default=NESConfig.lr, help="alpha of the NES update")
    p.add_argument("--periods", type=int, default=3,
                   help="time-of-day periods of the cmaes-tod methods (equal lengths)")
    p.add_argument("--fitness", default=NESConfig.fitness, choices=FITNESS_METRICS,
                   help="metric each search minimizes (RESCO maps: delay_s, RESCO's metric); "
                        "random search always uses waiting_time_s")
    p.add_argument("--workers", type=int, default=None)
    p.add_argument("--json", default="benchmarks/results/plan_search.json")
    p.add_argument("--artifacts", default="benchmarks/results/artifacts",
                   help="where each finished run's plan.json and plan.add.xml go")
    args = p.parse_args()

    scenario = get_scenario(args.scenario)
    base = scenario.current_plan()
    path = Path(args.json)
    results = json.loads(path.read_text()) if path.exists() else {"runs": {}}
    if results.get("scenario", "arterial5") != scenario.name:
        raise SystemExit(f"{path} holds {results.get('scenario', 'arterial5')} runs; give "
                         f"{scenario.name} its own --json")
    results.update({**stamp(), "scenario": scenario.name, "heldout_seeds": list(HELDOUT)})
    if "current" not in results:
        results["current"] = summarize(evaluate_plan(scenario, base, HELDOUT,
                                                     workers=args.workers))
    evaluator = make_evaluator("process", scenario, args.workers)
    try:
        for method in args.methods:
            for seed in args.seeds:
                key = (f"{method}/{seed}/{args.budget}"
                       + (f"/p{args.periods}" if "tod" in method else "")
                       + (f"/{args.fitness}" if args.fitness != NESConfig.fitness else ""))
                if key in results["runs"]:
                    continue
                t0 = time.time()
                plan, curve = METHODS[method](base, evaluator, args.budget, seed, args)
                held = summarize(evaluate_plan(scenario, plan, HELDOUT, workers=args.workers))
                results["runs"][key] = {"method": method, "seed": seed, "budget": args.budget,
                                        "wall_s": time.time() - t0, **describe(plan),
                                        "fitness": args.fitness,
                                        "heldout": held, "curve": curve}
                write_json(path, results)
                write_artifacts(base, results["runs"][key], Path(args.artifacts), scenario)
                print(f"{key}: waiting {held['waiting_time_s']['mean']:.2f} s, cycle "
                      f"{results['runs'][key]['cycle_s']} s, {time.time() - t0:.0f} s",
                      flush=True)
    finally:
        evaluator.close()
    for run in results["runs"].values():  # also the runs read back (written before this)
        if run["budget"] == args.budget and run["method"] in args.methods:
            write_artifacts(base, run, Path(args.artifacts), scenario)

    cur = results["current"]["waiting_time_s"]["mean"]
    print(f"\n| method | seeds | held-out waiting (s), mean ± std over seeds | vs current "
          f"({cur:.1f} s) |\n|---|---|---|---|")
    groups: dict[str, list[dict]] = {}  # one row per method, fitness and periods
    for run in results["runs"].values():
        if run["budget"] != args.budget:
            continue
        label = run["method"]
        if "periods" in run:
            label += f", {len(run['periods'])} periods"
        if run.get("fitness", NESConfig.fitness) != NESConfig.fitness:
            label += f", fitness {run['fitness']}"
        if run["method"] in REMOVED:
            label += f" (`{REMOVED[run['method']]}`, removed; rerun at commit 1b72e47)"
        groups.setdefault(label, []).append(run)
    order = [*METHODS, *REMOVED]
    for label, rows in sorted(groups.items(), key=lambda kv: order.index(kv[1][0]["method"])
                              if kv[1][0]["method"] in order else len(order)):
        w = np.array([r["heldout"]["waiting_time_s"]["mean"] for r in rows])
        print(f"| {label} | {sorted(r['seed'] for r in rows)} | {w.mean():.2f} ± "
              f"{w.std():.2f} | {_versus(w.mean(), cur)} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
