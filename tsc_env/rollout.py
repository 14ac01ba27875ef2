"""Running episodes: the one episode loop and the one process pool.

Everything that runs episodes (``tsc bench``, plan evaluation, offline data collection, the
offline trainer's checkpoint evaluation, NES's process evaluator, the benchmarks and examples)
goes through these, so an episode means the same thing everywhere:

- :func:`run_episode` ``(env, policy, seed, on_step=None)``: reset with the seed, act until the
  episode ends, return an :class:`EpisodeResult` (SUMO's tripinfo metrics, the mean global
  reward, the realized fraction of missing observations when the env reports them). ``on_step``
  sees every :class:`Transition` (data collection records them).
- :func:`run_controller` ``(scenario, controller, seed)``: the same for a controller spec of
  :mod:`tsc_env.controllers` (its env arguments, its base plan, its policy, or SUMO running it).
- :func:`run_plan`: a fixed-time plan as a constant action.
- :class:`WorkerPool`: ``spawn``-ed worker processes, one SUMO each (libsumo allows one
  simulation per process). A worker that dies (killed, crashed) breaks the pool; the pool is
  rebuilt and the tasks that had not returned are run again, up to ``max_retries`` times, never
  dropped. Controllers registered in this process are registered in every worker too.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import threading
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import (
    FIRST_COMPLETED,
    ProcessPoolExecutor,
    ThreadPoolExecutor,
    as_completed,
    wait,
)
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from typing import Any

import numpy as np

from tsc_env.controllers import Controller, FixedTimePolicy, get_controller
from tsc_env.controllers.policies import ScheduledPlanPolicy, schedule_env_kwargs
from tsc_env.controllers.registry import install_registrations, registrations
from tsc_env.env import CycleSignalEnv, remove_work_folders
from tsc_env.metrics import EpisodeMetrics
from tsc_env.plan import SignalPlan
from tsc_env.plan.schedule import PlanSchedule
from tsc_env.scenarios import Scenario, get_scenario
from tsc_env.util import exit_with_parent

Policy = Callable[[Mapping[str, np.ndarray]], Mapping[str, Any]]
"""``policy(observations) -> actions`` (greens in seconds per agent), optionally ``reset()``."""


@dataclass(frozen=True)
class EpisodeResult:
    """One finished episode."""

    seed: int
    metrics: EpisodeMetrics
    """SUMO's tripinfo metrics of the episode window (:mod:`tsc_env.metrics`)."""
    mean_reward_global: float
    """Mean over the episode's steps of the global reward (NaN for control SUMO runs itself)."""
    missing_fraction: float | None = None
    """Fraction of agent-decisions whose observation was missing (envs with a fault model or
    the missing flag; otherwise ``None``)."""

    def to_dict(self) -> dict:
        """The metrics, plus ``missing_fraction`` where the env reported outages."""
        out = self.metrics.to_dict()
        if self.missing_fraction is not None:
            out["missing_fraction"] = self.missing_fraction
        return out


@dataclass(frozen=True)
class Transition:
    """One step as ``on_step`` sees it: the decision's observations and actions, and what the
    env returned for them."""

    observations: dict[str, np.ndarray]
    actions: Mapping[str, Any]
    next_observations: dict[str, np.ndarray]
    rewards: dict[str, float]
    truncated: bool
    infos: dict[str, dict]


def run_episode(env: CycleSignalEnv, policy: Policy, seed: int,
                on_step: Callable[[Transition], None] | None = None) -> EpisodeResult:
    """One episode of ``policy`` in ``env`` (reset with ``seed``; ``policy.reset()`` first when
    it has one). The env stays open (its owner closes it)."""
    if hasattr(policy, "reset"):
        policy.reset()
    obs, infos = env.reset(seed=seed)
    rewards_global, missing, decisions = [], 0, 0
    while env.agents:
        if any("observation_missing" in i for i in infos.values()):
            missing += sum(bool(i.get("observation_missing")) for i in infos.values())
            decisions += len(infos)
        actions = policy(obs)
        next_obs, rewards, _, truncations, infos = env.step(actions)
        rewards_global.append(next(iter(infos.values()))["reward_global"])
        if on_step is not None:
            on_step(Transition(obs, actions, next_obs, rewards, all(truncations.values()),
                               infos))
        obs = next_obs
    return EpisodeResult(int(seed), env.episode_metrics, float(np.mean(rewards_global)),
                         missing / decisions if decisions else None)


def controller_env(scenario: str | Scenario, controller: str | Controller, *,
                   plan: SignalPlan | None = None, **env_kwargs) -> tuple[CycleSignalEnv, Policy]:
    """The env a controller runs in and its policy.

    The env runs around ``plan`` or else the controller's own base plan (``plan(scenario)``,
    e.g. a trained policy's NES plan: its shared cycle and warm-up plan), with the controller's
    env arguments updated by ``env_kwargs``. Without ``make_policy`` the policy is the plan.
    """
    ctrl = get_controller(controller) if isinstance(controller, str) else controller
    sc = get_scenario(scenario)
    if ctrl.outside_env is not None:
        raise ValueError(f"controller {ctrl.name!r} runs outside the env (SUMO's own logic)")
    if plan is None and ctrl.plan is not None:
        plan = ctrl.plan(sc)
    env = CycleSignalEnv(sc, plan=plan, **{**dict(ctrl.env_kwargs), **env_kwargs})
    try:
        policy = (ctrl.make_policy(env) if ctrl.make_policy is not None
                  else FixedTimePolicy(env.base_plan))
    except BaseException:
        env.close()
        raise
    return env, policy


def run_controller(scenario: str | Scenario, controller: str | Controller, seed: int, *,
                   plan_json: str | None = None,
                   on_step: Callable[[Transition], None] | None = None,
                   **env_kwargs) -> EpisodeResult:
    """One episode of a controller (in this process); see :func:`controller_env`.

    ``plan_json``: the base plan as JSON (callers that run many episodes make the plan once).
    Control that SUMO runs itself (``actuated``) takes no env arguments: faults cannot apply.
    """
    ctrl = get_controller(controller) if isinstance(controller, str) else controller
    if ctrl.outside_env is not None:
        if env_kwargs.get("faults") is not None:
            raise ValueError(f"controller {ctrl.name!r} runs outside the env (SUMO's own "
                             f"detectors); faults={env_kwargs['faults']!r} cannot apply to it")
        sc = get_scenario(scenario)
        return EpisodeResult(int(seed), ctrl.outside_env(sc, seed), float("nan"))
    plan = SignalPlan.from_json(plan_json) if plan_json else None
    env, policy = controller_env(scenario, ctrl, plan=plan, **env_kwargs)
    try:
        return run_episode(env, policy, seed, on_step)
    finally:
        env.close()


def plan_env(scenario: str | Scenario, plan: SignalPlan | PlanSchedule | None,
             **env_kwargs) -> tuple[CycleSignalEnv, Policy]:
    """The env and the policy of a fixed-time plan (default: the scenario's current plan) as a
    constant action, or of a time-of-day :class:`~tsc_env.plan.schedule.PlanSchedule` as a
    fixed-time controller (:class:`~tsc_env.controllers.policies.ScheduledPlanPolicy`, own
    cycles)."""
    if isinstance(plan, PlanSchedule):
        fixed = schedule_env_kwargs(plan)
        clash = sorted(set(fixed) & set(env_kwargs))
        if clash:
            raise ValueError(f"a schedule sets the env arguments {clash} itself; got "
                             f"{ {k: env_kwargs[k] for k in clash} }")
        env = CycleSignalEnv(scenario, **fixed, **env_kwargs)
        return env, ScheduledPlanPolicy(plan, env)
    env = CycleSignalEnv(scenario, plan=plan, **env_kwargs)
    return env, FixedTimePolicy(env.base_plan)


def run_plan(scenario: str | Scenario, plan: SignalPlan | PlanSchedule | None, seed: int,
             **env_kwargs) -> EpisodeResult:
    """One episode with ``plan`` (see :func:`plan_env`)."""
    env, policy = plan_env(scenario, plan, **env_kwargs)
    try:
        return run_episode(env, policy, seed)
    finally:
        env.close()


# -- the process pool ---------------------------------------------------------------------------

def default_workers() -> int:
    """One worker per core."""
    return max(1, os.cpu_count() or 1)


def _init_worker(regs: dict) -> None:
    # a killed parent leaves no workers running its tasks, nor their envs' work folders
    exit_with_parent(cleanup=remove_work_folders)
    install_registrations(regs)


def _spawn_pool(size: int) -> ProcessPoolExecutor:
    """``size`` spawned workers, each with this process's controller registrations."""
    return ProcessPoolExecutor(size, mp_context=mp.get_context("spawn"), initializer=_init_worker,
                               initargs=(registrations(),))


class WorkerPool:
    """Tasks ``fn(*args)`` in ``spawn``-ed worker processes, retried when a worker dies.

    ``workers``: processes (default: one per core). ``in_process=True`` runs the tasks here, one
    after the other (no pool; a single evaluation needs no extra interpreter). The pool lives
    across :meth:`map` calls (NES evaluates one generation per call) until :meth:`close`.

    ``fresh_worker_per_task=True`` gives every task a new worker process (up to ``workers`` at a
    time, each a one-process pool of its own, so a dead one is retried like any): nothing a task
    leaves in its process (a third-party agent's state, an in-process libsumo run) reaches the
    next one; ``tsc bench`` uses it. The env's default backend already runs every episode's
    libsumo in a child process of its own (:mod:`tsc_env.sim_process`), so the episodes of a
    kept worker (NES and CMA-ES queries, evaluations) are fresh-process runs on every map too
    (docs/robustness.md).
    """

    def __init__(self, workers: int | None = None, *, max_retries: int = 3,
                 in_process: bool = False, fresh_worker_per_task: bool = False):
        if workers is not None and (not isinstance(workers, int) or workers < 1):
            raise ValueError(f"workers={workers!r}; expected a whole number >= 1 or None")
        self.workers = workers or default_workers()
        self.max_retries = max_retries
        self.in_process = in_process
        self.fresh_worker_per_task = fresh_worker_per_task
        self.restarts = 0
        """How often a dead worker broke the pool and it was rebuilt."""
        self._pool: ProcessPoolExecutor | None = None
        self._size = 0

    def _executor(self, n_tasks: int) -> ProcessPoolExecutor:
        size = min(self.workers, max(n_tasks, 1))
        if self._pool is not None and self._size < size:
            self._shutdown(wait=True)
        if self._pool is None:
            self._pool = _spawn_pool(size)
            self._size = size
        return self._pool

    def map(self, fn: Callable, tasks: Sequence[tuple],
            on_result: Callable[[int, Any], None] | None = None) -> list:
        """``[fn(*t) for t in tasks]``, in task order; ``on_result(i, result)`` as each task
        finishes (in completion order). An exception of a task is raised as it is, after the
        pool has stopped the others; a dead worker is replaced and its tasks retried."""
        results: dict[int, Any] = {}

        def done(i: int, value: Any) -> None:
            results[i] = value
            if on_result is not None:
                on_result(i, value)

        if self.in_process:
            for i, args in enumerate(tasks):
                done(i, fn(*args))
            return [results[i] for i in range(len(tasks))]
        if self.fresh_worker_per_task:
            return self._map_fresh(fn, tasks, done)
        for attempt in range(self.max_retries + 1):
            todo = [i for i in range(len(tasks)) if i not in results]
            if not todo:
                break
            pool = self._executor(len(todo))
            futures = {pool.submit(fn, *tasks[i]): i for i in todo}
            broken = False
            try:
                pending = set(futures)
                while pending:
                    finished, pending = wait(pending, return_when=FIRST_COMPLETED)
                    for fut in finished:
                        try:
                            value = fut.result()
                        except BrokenProcessPool:
                            broken = True
                        else:
                            done(futures[fut], value)
            except BaseException:
                self._shutdown(wait=False)
                raise
            if not broken:
                break
            self._shutdown(wait=False)
            self.restarts += 1
            if attempt == self.max_retries:
                missing = [i for i in range(len(tasks)) if i not in results]
                raise RuntimeError(f"worker processes died {self.restarts} times; tasks "
                                   f"{missing} of {len(tasks)} could not be run (rerun to "
                                   "resume where results are kept)")
        return [results[i] for i in range(len(tasks))]

    def _map_fresh(self, fn: Callable, tasks: Sequence[tuple],
                   done: Callable[[int, Any], None]) -> list:
        """Every task in a new one-process pool; ``workers`` of them at a time (threads wait on
        them, results are handed to ``done`` here, in completion order)."""
        lock = threading.Lock()

        def run(args: tuple) -> Any:
            for _ in range(self.max_retries + 1):
                with _spawn_pool(1) as pool:
                    try:
                        return pool.submit(fn, *args).result()
                    except BrokenProcessPool:
                        with lock:
                            self.restarts += 1
            raise RuntimeError(f"worker processes died {self.max_retries + 1} times running "
                               f"one task (rerun to resume where results are kept)")

        threads = ThreadPoolExecutor(min(self.workers, max(len(tasks), 1)))
        futures = {threads.submit(run, args): i for i, args in enumerate(tasks)}
        try:
            for fut in as_completed(futures):
                done(futures[fut], fut.result())
        except BaseException:
            threads.shutdown(wait=False, cancel_futures=True)
            raise
        threads.shutdown(wait=True)
        return [fut.result() for fut in sorted(futures, key=futures.get)]

    def _shutdown(self, wait: bool) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=wait, cancel_futures=True)
            self._pool = None

    def close(self) -> None:
        """Stop the worker processes (a later :meth:`map` starts new ones)."""
        self._shutdown(wait=True)

    def __enter__(self) -> WorkerPool:
        return self

    def __exit__(self, *exc) -> None:
        self._shutdown(wait=exc[0] is None)


def process_map(fn: Callable, tasks: Sequence[tuple], workers: int | None = None, *,
                max_retries: int = 3, in_process: bool = False,
                on_result: Callable[[int, Any], None] | None = None) -> list:
    """:meth:`WorkerPool.map` with a pool made for these tasks and closed after them."""
    with WorkerPool(workers, max_retries=max_retries, in_process=in_process) as pool:
        return pool.map(fn, tasks, on_result)
