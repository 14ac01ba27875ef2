"""Evaluators: run a generation of plans in the simulator and return their metrics.

One interface, three engines:

- :class:`SequentialEvaluator`: in this process (one libsumo run at a time).
- :class:`ProcessPoolEvaluator` (default): the project's worker pool
  (:class:`tsc_env.rollout.WorkerPool`: ``spawn``-ed processes, one SUMO each). A worker that
  dies (killed, crashed) breaks the pool; the pool is rebuilt and the queries that had not
  returned are retried, up to ``max_retries`` times, never dropped.
- :class:`RayEvaluator`: Ray tasks; ``address`` joins an existing cluster (``ray.init(address=)``),
  otherwise a local Ray with ``workers`` CPUs is started. Ray itself retries tasks whose worker
  died (``max_retries``). The results are the process pool's, bit for bit (tested on a real
  cluster, ``tests/test_ray_cluster.py``). A local Ray runs its workers at niceness 0; a cluster
  started by hand should be too (``RAY_worker_niceness=0 ray start ...``: Ray's default, 15,
  made its queries ~30% slower than the pool's on a shared 2-core machine).

A query is one full episode of one plan; every evaluator returns results in the order of the
plans, so the caller can count queries exactly.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Protocol

from tsc_env.plan import SignalPlan
from tsc_env.plan.schedule import PlanSchedule, load_plan_or_schedule
from tsc_env.rollout import EpisodeResult, WorkerPool, default_workers, run_plan
from tsc_env.scenarios import Scenario, get_scenario


class Evaluator(Protocol):
    def evaluate(self, plans: Sequence[SignalPlan | PlanSchedule], seed: int,
                 record: Sequence[tuple[str, int]] | None = None) -> list[EpisodeResult]: ...

    def close(self) -> None: ...


def _query(scenario: Scenario, plan_json: str, seed: int, env_kwargs: dict,
           record_root: str | None = None, record: tuple[str, int] | None = None
           ) -> EpisodeResult:
    """One query; with ``record`` = (chunk id, episode) its cycles and traces are written to the
    dataset at ``record_root`` (atomically; an existing chunk is kept)."""
    if record_root is not None and record is not None:
        from tsc_algos.data.collect import record_plan_episode

        return record_plan_episode(record_root, record[0], scenario, plan_json, seed, record[1],
                                   env_kwargs)
    # the fitness is never an emission metric: SUMO runs without its emissions device (~20%
    # faster, the same traffic) unless env_kwargs asks for it
    return run_plan(scenario, load_plan_or_schedule(plan_json), seed,
                    **{"emissions": False, **env_kwargs})


def _records(plans, record):
    return list(record) if record is not None else [None] * len(plans)


class SequentialEvaluator:
    """Runs each query in this process, one after the other."""

    def __init__(self, scenario: str | Scenario, record_root: str | None = None,
                 **env_kwargs):
        self.scenario = get_scenario(scenario)
        self.record_root = record_root
        self.env_kwargs = env_kwargs

    def evaluate(self, plans: Sequence[SignalPlan | PlanSchedule], seed: int,
                 record: Sequence[tuple[str, int]] | None = None) -> list[EpisodeResult]:
        return [_query(self.scenario, p.to_json(), seed, self.env_kwargs, self.record_root, r)
                for p, r in zip(plans, _records(plans, record))]

    def close(self) -> None:
        pass


class ProcessPoolEvaluator:
    """A :class:`~tsc_env.rollout.WorkerPool` kept across generations (rebuilt and retried
    when a worker dies)."""

    def __init__(self, scenario: str | Scenario, workers: int | None = None, *,
                 max_retries: int = 3, record_root: str | None = None,
                 **env_kwargs):
        self.scenario = get_scenario(scenario)
        self.record_root = record_root
        self.env_kwargs = env_kwargs
        self._pool = WorkerPool(workers, max_retries=max_retries)
        self.workers = self._pool.workers

    @property
    def restarts(self) -> int:
        """How often a dead worker broke the pool and it was rebuilt."""
        return self._pool.restarts

    def evaluate(self, plans: Sequence[SignalPlan | PlanSchedule], seed: int,
                 record: Sequence[tuple[str, int]] | None = None) -> list[EpisodeResult]:
        return self._pool.map(_query, [(self.scenario, p.to_json(), seed, self.env_kwargs,
                                        self.record_root, r)
                                       for p, r in zip(plans, _records(plans, record))])

    def close(self) -> None:
        self._pool.close()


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
                # workers at niceness 0 like the process pool's (Ray's default is 15: far
                # slower where other processes share the cores; tsc_algos.nes.ray_cluster)
                ray.init(num_cpus=workers or default_workers(), include_dashboard=False,
                         log_to_driver=False, _system_config={"worker_niceness": 0})
        self._remote = ray.remote(num_cpus=1, max_retries=max_retries)(_query)

    def evaluate(self, plans: Sequence[SignalPlan | PlanSchedule], seed: int,
                 record: Sequence[tuple[str, int]] | None = None) -> list[EpisodeResult]:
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
    rec = {"record_root": record_root}
    if kind == "sequential":
        return SequentialEvaluator(scenario, **rec, **env_kwargs)
    if kind == "process":
        return ProcessPoolEvaluator(scenario, workers, **rec, **env_kwargs)
    if kind == "ray":
        return RayEvaluator(scenario, workers, address=ray_address, **rec, **env_kwargs)
    raise ValueError(f"evaluator={kind!r}; valid: 'sequential', 'process', 'ray'")
