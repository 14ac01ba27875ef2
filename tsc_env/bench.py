"""``tsc bench``: controllers and third-party agents on scenarios x seeds, on the same terms.

Each (scenario, controller, seed) episode runs in a worker process (spawn; libsumo allows one
simulation per process). Fixed-time controllers' plans (current, Webster, ``plan:PATH``) are made
once per scenario in the parent and sent to the workers. Results are written after every episode
(``results.json``, atomically), so an interrupted bench resumes where it stopped; a worker that dies
is replaced and its episodes retried. Outputs: ``table.md``, ``table.csv``, ``results.json``
(mean and std per metric) and ``waiting_time.png``.
"""

from __future__ import annotations

import csv
import io
import json
import multiprocessing as mp
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path

import numpy as np

from tsc_env.controllers.policies import FixedTimePolicy, get_controller
from tsc_env.evaluation import default_workers
from tsc_env.metrics import METRIC_NAMES
from tsc_env.plan import SignalPlan, atomic_write_text
from tsc_env.scenarios import get_scenario


def run_episode(scenario: str, controller: str, seed: int, plan_json: str | None = None) -> dict:
    """One episode of ``controller`` on ``scenario`` (in this process); its metrics."""
    from tsc_env.env import CycleSignalEnv

    sc = get_scenario(scenario)
    ctrl = get_controller(controller)
    if ctrl.outside_env is not None:
        return ctrl.outside_env(sc, seed).to_dict()
    plan = SignalPlan.from_json(plan_json) if plan_json else None
    env = CycleSignalEnv(sc, plan=plan, **dict(ctrl.env_kwargs))
    try:
        policy = ctrl.make_policy(env) if ctrl.make_policy is not None else FixedTimePolicy(
            env.base_plan)
        if hasattr(policy, "reset"):
            policy.reset()
        obs, _ = env.reset(seed=seed)
        while env.agents:
            obs, _, _, _, _ = env.step(policy(obs))
        return env.episode_metrics.to_dict()
    finally:
        env.close()


def _key(scenario: str, controller: str, seed: int) -> str:
    return f"{scenario}|{controller}|{seed}"


def run_bench(scenarios: Sequence[str], controllers: Sequence[str], seeds: Sequence[int],
              out_dir: str | Path, workers: int | None = None, max_retries: int = 3,
              progress: Callable[[str], None] | None = None) -> dict:
    """Run every episode not yet in ``out_dir/results.json``; write the tables; return them."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    path = out / "results.json"
    done: dict[str, dict] = json.loads(path.read_text())["episodes"] if path.exists() else {}
    plans: dict[tuple[str, str], str | None] = {}
    for sc_name in scenarios:
        sc = get_scenario(sc_name)
        for c in controllers:
            ctrl = get_controller(c)
            if ctrl.plan is not None and any(_key(sc_name, c, s) not in done for s in seeds):
                plans[sc_name, c] = ctrl.plan(sc).to_json()
    todo = [(sc, c, s) for sc in scenarios for c in controllers for s in seeds
            if _key(sc, c, s) not in done]

    def record(task, metrics):
        done[_key(*task)] = {"scenario": task[0], "controller": task[1], "seed": task[2],
                             **metrics}
        atomic_write_text(path, json.dumps({"episodes": done}, indent=1))
        if progress:
            progress(_key(*task))

    attempts = 0
    while todo:
        pool = ProcessPoolExecutor(min(workers or default_workers(), len(todo)),
                                   mp_context=mp.get_context("spawn"))
        futures = {pool.submit(run_episode, sc, c, s, plans.get((sc, c))): (sc, c, s)
                   for sc, c, s in todo}
        broken = False
        try:
            pending = set(futures)
            while pending:
                finished, pending = wait(pending, return_when=FIRST_COMPLETED)
                for fut in finished:
                    try:
                        record(futures[fut], fut.result())
                    except BrokenProcessPool:
                        broken = True
        finally:
            pool.shutdown(wait=not broken, cancel_futures=True)
        todo = [t for t in todo if _key(*t) not in done]
        if todo:
            attempts += 1
            if attempts > max_retries:
                raise RuntimeError(f"workers died {attempts} times; episodes not run: {todo}")
    return write_tables(done, scenarios, controllers, seeds, out)


def summarize_episodes(done: dict, scenarios, controllers, seeds) -> list[dict]:
    rows = []
    for sc in scenarios:
        for c in controllers:
            eps = [done[_key(sc, c, s)] for s in seeds if _key(sc, c, s) in done]
            if not eps:
                continue
            row = {"scenario": sc, "controller": c, "seeds": [e["seed"] for e in eps]}
            for m in METRIC_NAMES:
                v = np.array([e[m] for e in eps], float)
                row[m] = {"mean": float(v.mean()), "std": float(v.std())}
            rows.append(row)
    return rows


def write_tables(done, scenarios, controllers, seeds, out: Path) -> dict:
    rows = summarize_episodes(done, scenarios, controllers, seeds)
    shown = ("waiting_time_s", "delay_s", "travel_time_s", "arrived", "teleports")
    md = [f"Seeds {list(seeds)}; mean ± std over seeds (std with ddof=0).", "",
          "| scenario | controller | " + " | ".join(shown) + " |",
          "|---|---|" + "---|" * len(shown)]
    for r in rows:
        md.append(f"| {r['scenario']} | {r['controller']} | " + " | ".join(
            f"{r[m]['mean']:.2f} ± {r[m]['std']:.2f}" for m in shown) + " |")
    atomic_write_text(out / "table.md", "\n".join(md) + "\n")
    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(["scenario", "controller", "seeds",
                *[f"{m}_{s}" for m in METRIC_NAMES for s in ("mean", "std")]])
    for r in rows:
        w.writerow([r["scenario"], r["controller"], " ".join(map(str, r["seeds"])),
                    *[r[m][s] for m in METRIC_NAMES for s in ("mean", "std")]])
    atomic_write_text(out / "table.csv", buf.getvalue())
    summary = {"seeds": list(seeds), "rows": rows}
    atomic_write_text(out / "summary.json", json.dumps(summary, indent=1))
    plot_bars(rows, out / "waiting_time.png")
    return summary


def plot_bars(rows: list[dict], path: Path, metric: str = "waiting_time_s") -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    scenarios = list(dict.fromkeys(r["scenario"] for r in rows))
    controllers = list(dict.fromkeys(r["controller"] for r in rows))
    width = 0.8 / max(len(controllers), 1)
    fig, ax = plt.subplots(figsize=(max(6, 1.6 * len(scenarios) * len(controllers) / 2), 4))
    for j, c in enumerate(controllers):
        xs, ys, es = [], [], []
        for i, sc in enumerate(scenarios):
            for r in rows:
                if r["scenario"] == sc and r["controller"] == c:
                    xs.append(i + j * width)
                    ys.append(r[metric]["mean"])
                    es.append(r[metric]["std"])
        ax.bar(xs, ys, width, yerr=es, label=c, capsize=2)
    ax.set_xticks([i + 0.4 - width / 2 for i in range(len(scenarios))], scenarios)
    ax.set_ylabel(f"{metric} (mean over seeds)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
