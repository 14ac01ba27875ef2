"""Ablation of offline MADDPG's components: learning curves of evaluated waiting time.

    python benchmarks/offline_ablation.py --dataset runs/nes/dataset \\
        --base-plan runs/nes/plan.json --out runs/ablation --seeds 0 1 2 \\
        --iterations 1000 --eval-every 250

Every variant (default: the eight on/off combinations of ``bounded``, ``ba`` and ``src``, plus
the full method with ``tv``) is trained from the dataset only, once per training seed, in worker
processes (one torch thread each); every checkpoint's exported policy is then evaluated in the
simulator on the evaluation seeds (separate SUMO runs, the same seeds for every variant: common
random numbers). The base (NES) plan and the current plan are evaluated on the same seeds as
reference lines.

A variant is ``NAME=COMPONENTS[;key=value...]``, components joined by ``+`` (empty for plain
MADDPG), keys from :class:`tsc_algos.maddpg.OfflineConfig`, e.g.
``full-d5=bounded+ba+src+tv;delta_s=5``; every other setting is ``--preset``'s
(:data:`tsc_algos.maddpg.OFFLINE_PRESETS`: ``paper``, the default here, the paper's settings, so
the default variants are the paper's ablation; ``default``, the shipped recipe, whose learned
cycle step needs ``cycle_step_s=0`` in an unbounded variant).

Resumable: each run's trainer resumes from its checkpoint, each evaluated (checkpoint, seed) is
stored in the run's ``evals.json``; the summary ``ablation.json`` (atomic) and the figure are
rewritten as runs finish (``--json`` and ``--figure`` copy them elsewhere, e.g.
``benchmarks/results/offline_ablation.json``). Choose settings on the validation seeds
(``--eval-seeds 20000 20001 20002``, :data:`tsc_env.seeds.VALIDATION_SEEDS`) and report on the
held-out seeds (the default).
"""

from __future__ import annotations

import argparse
import itertools
import json
import multiprocessing as mp
import sys
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import fields, replace
from pathlib import Path

import numpy as np
from common import stamp, write_json

from tsc_env.seeds import HELDOUT_SEEDS
from tsc_env.util import exit_with_parent

COMPONENT_FLAGS = ("bounded", "ba", "src")
# set by the variant's components and by the run itself, never by a variant's key=value
FIXED_KEYS = {"components", "seed", "iterations", "eval_every"}


def default_variants() -> list[str]:
    out = []
    for on in itertools.product((True, False), repeat=3):
        comps = [c for c, f in zip(COMPONENT_FLAGS, on) if f]
        out.append(f"{'+'.join(comps) or 'plain'}={'+'.join(comps)}")
    out.insert(0, "full(+tv)=bounded+ba+src+tv")
    return out


def parse_variant(text: str, preset: str = "paper") -> tuple[str, dict]:
    """``NAME=COMPONENTS[;k=v...]`` -> (name, overrides of ``OFFLINE_PRESETS[preset]``)."""
    from tsc_algos.maddpg import OFFLINE_PRESETS, OfflineConfig

    if "=" not in text:
        raise ValueError(f"variant {text!r}: expected NAME=COMPONENTS[;key=value...]")
    name, rest = text.split("=", 1)
    comps, *pairs = rest.split(";")
    overrides: dict = {"components": tuple(c for c in comps.split("+") if c)}
    valid = {f.name for f in fields(OfflineConfig)} - FIXED_KEYS
    for pair in pairs:
        k, _, v = pair.partition("=")
        if k not in valid:
            raise ValueError(f"variant {text!r}: unknown or fixed key {k!r}; valid: "
                             f"{sorted(valid)}")
        kind = type(getattr(OfflineConfig(), k))
        if kind is bool:  # bool("false") is True: spell the two values out
            if v.lower() not in ("true", "false"):
                raise ValueError(f"variant {text!r}: {k}={v!r}; expected true or false")
            overrides[k] = v.lower() == "true"
        else:
            overrides[k] = kind(v)
    replace(OFFLINE_PRESETS[preset], **overrides)  # validates the variant now, before any work
    return name, overrides


def _train_and_evaluate(dataset: str, base_plan: str, run_dir: str, preset: str,
                        overrides: dict, seed: int, iterations: int, eval_every: int,
                        eval_seeds: list[int], scenario: str) -> dict:
    """One training run, then the simulator evaluation of each of its checkpoints by the
    library's checkpoint evaluator (:func:`tsc_algos.maddpg.trainer.process_evaluator`, one
    worker process: this job's share of ``--workers``)."""
    from tsc_algos.maddpg import OFFLINE_PRESETS, OfflineTrainer, process_evaluator
    from tsc_env.plan import SignalPlan

    cfg = replace(OFFLINE_PRESETS[preset], **overrides, iterations=iterations,
                  eval_every=eval_every, seed=seed)
    out = Path(run_dir)
    curve_path = out / "curve.json"
    trained = json.loads(curve_path.read_text())[-1]["iteration"] if curve_path.exists() else 0
    if not (out / "policy.pt").exists() or trained < iterations:  # new, or extended
        OfflineTrainer(dataset, SignalPlan.load(base_plan), cfg, out, torch_threads=1).train()

    evaluate = process_evaluator(scenario, 1)
    path = out / "evals.json"
    evals = json.loads(path.read_text()) if path.exists() else {}
    seeds_key = ",".join(str(s) for s in eval_seeds)
    # the checkpoints the run wrote (an extended run may have changed its interval on the way)
    its = [c["iteration"] for c in json.loads(curve_path.read_text())
           if c["iteration"] <= iterations]
    for it in its:
        key = f"{it}|{seeds_key}"  # mean over the seeds (one seed: that seed's own key)
        if key not in evals:
            per_seed = [evals.get(f"{it}|{s}") for s in eval_seeds]  # older runs stored these
            policy = str(out / f"policy-{it:06d}.pt")
            evals[key] = (float(np.mean(per_seed)) if None not in per_seed
                          else evaluate(policy, list(eval_seeds))["waiting_time_s"])
            write_json(path, evals)
    return {"run_dir": run_dir, "seed": seed,
            "curve": {it: float(evals[f"{it}|{seeds_key}"]) for it in its}}


def references(scenario: str, base_plan: str, seeds: list[int], out: Path,
               workers: int) -> dict[str, float]:
    """Mean waiting time of the base (NES) plan and the current plan on the evaluation seeds
    (``tsc_env.bench.run_bench``, resumable in ``out``)."""
    from tsc_env.bench import run_bench

    controllers = {"base plan": f"plan:{base_plan}", "current plan": "current"}
    rows = run_bench([scenario], list(controllers.values()), seeds, out, workers=workers)["rows"]
    waiting = {r["controller"]: r["waiting_time_s"]["mean"] for r in rows}
    return {name: float(waiting[c]) for name, c in controllers.items()}


def plot(summary: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 5))
    for name, v in summary["variants"].items():
        runs = [r["curve"] for r in v["runs"]]
        if not runs:
            continue
        its = sorted(int(i) for i in runs[0])
        ys = np.array([[r[str(i)] if str(i) in r else r[i] for i in its] for r in runs])
        m, s = ys.mean(0), ys.std(0)
        line, = ax.plot(its, m, marker="o", ms=3, label=f"{name} (n={len(runs)})")
        ax.fill_between(its, m - s, m + s, color=line.get_color(), alpha=0.12)
    for ref, style in (("base plan", "k--"), ("current plan", "k:")):
        if ref in summary["references"]:
            ax.axhline(summary["references"][ref], color="k",
                       ls=style[1:], lw=1, label=f"{ref} ({summary['references'][ref]:.2f} s)")
    ax.set_xlabel("gradient updates")
    ax.set_ylabel("mean waiting time (s), evaluation seeds")
    ax.set_title("offline MADDPG ablation (mean ± std over training seeds)")
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--dataset", required=True)
    p.add_argument("--base-plan", required=True)
    p.add_argument("--out", default="runs/ablation")
    p.add_argument("--variants", nargs="+", default=None, help="NAME=COMPONENTS[;k=v...]")
    p.add_argument("--preset", choices=("paper", "default"), default="paper",
                   help="the settings a variant's key=value pairs override (default: paper)")
    p.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2], help="training seeds")
    p.add_argument("--iterations", type=int, default=1000)
    p.add_argument("--eval-every", type=int, default=250)
    p.add_argument("--eval-seeds", type=int, nargs="+", default=list(HELDOUT_SEEDS),
                   help="SUMO seeds of every evaluation (default: the held-out seeds; choose "
                        "settings on tsc_env.seeds.VALIDATION_SEEDS)")
    p.add_argument("--scenario", default="arterial5")
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--json", default=None, help="also copy the summary here")
    p.add_argument("--figure", default=None, help="also save the figure here")
    args = p.parse_args()

    variants = dict(parse_variant(v, args.preset) for v in (args.variants or default_variants()))
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    summary_path = out / "ablation.json"
    summary = {**stamp(), "preset": args.preset, "eval_seeds": args.eval_seeds,
               "training_seeds": args.seeds,
               "iterations": args.iterations, "eval_every": args.eval_every,
               "references": {}, "variants": {n: {"config": {k: list(v) if isinstance(v, tuple)
                                                            else v for k, v in o.items()},
                                                  "runs": []} for n, o in variants.items()}}

    def save() -> None:
        write_json(summary_path, summary)
        if args.json:
            write_json(args.json, summary)
        plot(summary, out / "ablation.png")
        if args.figure:
            plot(summary, Path(args.figure))

    summary["references"] = references(args.scenario, args.base_plan, args.eval_seeds,
                                       out / "references", args.workers)
    save()
    # training runs are jobs, not episodes: one spawn process each (one torch thread), the
    # checkpoints then evaluated by the library's evaluator
    # exit_with_parent: a killed ablation leaves no training runs behind on the cores
    with ProcessPoolExecutor(args.workers, mp_context=mp.get_context("spawn"),
                             initializer=exit_with_parent) as pool:
        jobs = {}
        for (name, o), seed in itertools.product(variants.items(), args.seeds):
            run_dir = str(out / name.replace("/", "_") / f"seed{seed}")
            jobs[pool.submit(_train_and_evaluate, args.dataset, args.base_plan, run_dir,
                             args.preset, o, seed, args.iterations, args.eval_every,
                             args.eval_seeds, args.scenario)] = name
        for fut in as_completed(jobs):
            res = fut.result()
            runs = summary["variants"][jobs[fut]]["runs"]
            runs.append(res)
            runs.sort(key=lambda r: r["seed"])
            last = res["curve"][max(res["curve"])]
            print(f"{jobs[fut]:>22} seed {res['seed']}: "
                  + " ".join(f"{it}:{w:.2f}" for it, w in res["curve"].items())
                  + f"  (last {last:.2f})", flush=True)
            save()
    save()
    base = summary["references"]["base plan"]
    current = summary["references"]["current plan"]
    print(f"\nreferences: base plan {base:.2f} s, current {current:.2f} s (evaluation seeds)")
    for name, v in summary["variants"].items():
        last = [r["curve"][max(r["curve"])] for r in v["runs"]]
        print(f"{name:>22}: final {np.mean(last):.2f} ± {np.std(last):.2f} s "
              f"({100 * (np.mean(last) / base - 1):+.1f}% vs base)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
