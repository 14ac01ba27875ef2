"""Evaluators: run a generation of plans in the simulator and return their metrics.

One interface, three engines:

- :class:`SequentialEvaluator`: in this process (one libsumo run at a time).
- :class:`ProcessPoolEvaluator` (default): a local pool of ``spawn``-ed worker processes, each
  owning one SUMO at a time. A worker that dies (killed, crashed) breaks the pool; the pool is
  rebuilt and the queries that had not returned are retried, up to ``max_retries`` times, never
  dropped.
- :class:`RayEvaluator`: Ray tasks; ``address`` joins an existing cluster (``ray.init(address=)``),
  otherwise a local Ray with ``workers`` CPUs is started. Ray itself retries tasks whose worker
  died (``max_retries``).

A query is one full episode of one plan; every evaluator returns results in the order of the
plans, so the caller can count queries exactly.
"""

from __future__ import annotations

import multiprocessing as mp
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from typing import Protocol

from tsc_env.evaluation import PlanRun, default_workers, run_plan
from tsc_env.plan import SignalPlan
from tsc_env.scenarios import Scenario, get_scenario


class Evaluator(Protocol):
    def evaluate(self, plans: Sequence[SignalPlan], seed: int,
                 record: Sequence[tuple[str, int]] | None = None) -> list[PlanRun]: ...

    def close(self) -> None: ...


def _query(scenario: Scenario, plan_json: str, seed: int, env_kwargs: dict,
           record_root: str | None = None, record: tuple[str, int] | None = None) -> PlanRun:
    """One query; with ``record`` = (chunk id, episode) its cycles and traces are written to the
    dataset at ``record_root`` (atomically; an existing chunk is kept)."""
    if record_root is not None and record is not None:
        from tsc_algos.data.collect import record_plan_episode

        return record_plan_episode(record_root, record[0], scenario, plan_json, seed, record[1],
                                   env_kwargs)
    return run_plan(scenario, SignalPlan.from_json(plan_json), seed, **env_kwargs)


def _records(plans, record):
    return list(record) if record is not None else [None] * len(plans)


class SequentialEvaluator:
    """Runs each query in this process, one after the other."""

    def __init__(self, scenario: str | Scenario, record_root: str | None = None, **env_kwargs):
        self.scenario = get_scenario(scenario)
        self.record_root = record_root
        self.env_kwargs = env_kwargs

    def evaluate(self, plans: Sequence[SignalPlan], seed: int,
                 record: Sequence[tuple[str, int]] | None = None) -> list[PlanRun]:
        return [_query(self.scenario, p.to_json(), seed, self.env_kwargs, self.record_root, r)
                for p, r in zip(plans, _records(plans, record))]

    def close(self) -> None:
        pass


class ProcessPoolEvaluator:
    """A pool of worker processes (spawn), rebuilt and retried when a worker dies."""

    def __init__(self, scenario: str | Scenario, workers: int | None = None, *,
                 max_retries: int = 3, record_root: str | None = None, **env_kwargs):
        self.scenario = get_scenario(scenario)
        self.record_root = record_root
        self.workers = workers or default_workers()
        self.max_retries = max_retries
        self.env_kwargs = env_kwargs
        self.restarts = 0
        self._pool: ProcessPoolExecutor | None = None

    def _get_pool(self) -> ProcessPoolExecutor:
        if self._pool is None:
            self._pool = ProcessPoolExecutor(self.workers, mp_context=mp.get_context("spawn"))
        return self._pool

    def evaluate(self, plans: Sequence[SignalPlan], seed: int,
                 record: Sequence[tuple[str, int]] | None = None) -> list[PlanRun]:
        payload = [p.to_json() for p in plans]
        recs = _records(plans, record)
        results: dict[int, PlanRun] = {}
        for attempt in range(self.max_retries + 1):
            pool = self._get_pool()
            todo = [i for i in range(len(plans)) if i not in results]
            futures = {i: pool.submit(_query, self.scenario, payload[i], seed, self.env_kwargs,
                                      self.record_root, recs[i])
                       for i in todo}
            broken = False
            for i, fut in futures.items():
                try:
                    results[i] = fut.result()
                except BrokenProcessPool:
                    broken = True
            if not broken:
                break
            self._pool.shutdown(wait=False, cancel_futures=True)
            self._pool = None
            self.restarts += 1
            if attempt == self.max_retries:
                missing = [i for i in range(len(plans)) if i not in results]
                raise RuntimeError(f"worker processes died {self.restarts} times; queries "
                                   f"{missing} of this generation could not be evaluated")
        return [results[i] for i in range(len(plans))]

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None


class RayEvaluator:
    """Ray tasks, on an existing cluster (``address``) or a local Ray of ``workers`` CPUs."""

    def __init__(self, scenario: str | Scenario, workers: int | None = None, *,
                 address: str | None = None, max_retries: int = 3,
                 record_root: str | None = None, **env_kwargs):
        import ray

        self.scenario = get_scenario(scenario)
        self.record_root = record_root
        self.env_kwargs = env_kwargs
        self._started_ray = not ray.is_initialized()
        if self._started_ray:
            if address:
                ray.init(address=address, include_dashboard=False, log_to_driver=False)
            else:
                ray.init(num_cpus=workers or default_workers(), include_dashboard=False,
                         log_to_driver=False)
        self._remote = ray.remote(num_cpus=1, max_retries=max_retries)(_query)

    def evaluate(self, plans: Sequence[SignalPlan], seed: int,
                 record: Sequence[tuple[str, int]] | None = None) -> list[PlanRun]:
        import ray

        refs = [self._remote.remote(self.scenario, p.to_json(), seed, self.env_kwargs,
                                    self.record_root, r)
                for p, r in zip(plans, _records(plans, record))]
        return list(ray.get(refs))

    def close(self) -> None:
        import ray

        if self._started_ray and ray.is_initialized():
            ray.shutdown()


def make_evaluator(kind: str, scenario: str | Scenario, workers: int | None = None,
                   ray_address: str | None = None, record_root: str | None = None,
                   **env_kwargs) -> Evaluator:
    """``"sequential"``, ``"process"`` (default) or ``"ray"``; with ``record_root`` every query
    given a chunk id is recorded into that dataset."""
    if kind == "sequential":
        return SequentialEvaluator(scenario, record_root=record_root, **env_kwargs)
    if kind == "process":
        return ProcessPoolEvaluator(scenario, workers, record_root=record_root, **env_kwargs)
    if kind == "ray":
        return RayEvaluator(scenario, workers, address=ray_address, record_root=record_root,
                            **env_kwargs)
    raise ValueError(f"evaluator={kind!r}; valid: 'sequential', 'process', 'ray'")
