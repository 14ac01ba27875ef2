"""Evaluating fixed-time plans: one episode per seed, each in its own worker process.

libsumo allows one simulation per process, so parallel evaluation uses a process pool with the
``spawn`` start method (a fresh interpreter per worker, no inherited simulator state); each worker
runs one episode at a time. A worker that dies is reported as an error naming the seed, never
silently dropped.
"""

from __future__ import annotations

import multiprocessing as mp
import os
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass

import numpy as np

from tsc_env.metrics import METRIC_NAMES, EpisodeMetrics
from tsc_env.plan import SignalPlan
from tsc_env.scenarios import Scenario, get_scenario


@dataclass(frozen=True)
class PlanRun:
    """One evaluated episode."""

    seed: int
    metrics: EpisodeMetrics
    mean_reward_global: float


def run_plan(scenario: str | Scenario, plan: SignalPlan | None, seed: int,
             **env_kwargs) -> PlanRun:
    """Run one episode with ``plan`` as a constant action (in this process)."""
    from tsc_env.env import CycleSignalEnv

    env = CycleSignalEnv(scenario, plan=plan, **env_kwargs)
    try:
        env.reset(seed=seed)
        greens = {a: env.base_plan[a].greens_s for a in env.possible_agents}
        rewards = []
        while env.agents:
            _, _, _, _, infos = env.step({a: greens[a] for a in env.agents})
            rewards.append(next(iter(infos.values()))["reward_global"])
        return PlanRun(seed, env.episode_metrics, float(np.mean(rewards)))
    finally:
        env.close()


def default_workers() -> int:
    return max(1, os.cpu_count() or 1)


def evaluate_plan(scenario: str | Scenario, plan: SignalPlan | None, seeds: Sequence[int], *,
                  workers: int | None = None, progress: Callable[[PlanRun], None] | None = None,
                  **env_kwargs) -> list[PlanRun]:
    """Evaluate ``plan`` on every seed, in parallel worker processes; results in seed order."""
    scenario = get_scenario(scenario)
    workers = min(workers or default_workers(), len(seeds))
    if workers <= 1:
        out = []
        for s in seeds:
            out.append(run_plan(scenario, plan, s, **env_kwargs))
            if progress:
                progress(out[-1])
        return out
    results: dict[int, PlanRun] = {}
    with ProcessPoolExecutor(workers, mp_context=mp.get_context("spawn")) as pool:
        futures = {pool.submit(run_plan, scenario, plan, s, **env_kwargs): s for s in seeds}
        for fut in as_completed(futures):
            seed = futures[fut]
            try:
                results[seed] = fut.result()
            except Exception as exc:
                raise RuntimeError(f"evaluation of seed {seed} failed: {exc}") from exc
            if progress:
                progress(results[seed])
    return [results[s] for s in seeds]


def summarize(runs: Iterable[PlanRun]) -> dict[str, dict[str, float]]:
    """Mean and standard deviation (ddof=0) of each metric over the runs."""
    runs = list(runs)
    out = {}
    for name in METRIC_NAMES:
        vals = np.array([getattr(r.metrics, name) for r in runs], dtype=float)
        out[name] = {"mean": float(vals.mean()), "std": float(vals.std())}
    return out
