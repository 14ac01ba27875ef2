"""Collecting offline data: episodes of any source recorded into an :class:`OfflineDataset`.

Sources (all picklable specs, so episodes run in worker processes, one SUMO each):

- a fixed plan (``PlanSource(plan_json)``), optionally with exploration noise: every cycle each
  green gets ``N(0, noise_s)`` seconds added (seeded per episode; with ``zero_sum`` the
  intersection's mean noise is subtracted, so the cycle is the plan's), then the env's
  projection;
- any controller of :mod:`tsc_env.controllers` by spec (``PolicySource("max-pressure")``,
  ``PolicySource("module:callable")``);
- NES queries: the NES evaluators call :func:`record_plan_episode` for every member.

Workers write their chunk themselves (atomically); collection resumes by skipping chunks that
exist, so an interrupted collection loses at most the episodes in flight, and a rerun records
exactly the missing ones (chunk ids and episode ids depend only on the source and the seed, so
nothing is recorded twice). A worker process that dies (killed, crashed) breaks the pool; the
pool is rebuilt and the episodes without a chunk are run again, up to ``max_retries`` times.
Plans are checked against the scenario's network in the calling process, before any worker
starts.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from tsc_algos.data.dataset import OfflineDataset
from tsc_algos.data.spec import DatasetSpec
from tsc_algos.data.tables import episode_to_tensordicts
from tsc_env.controllers import FixedTimePolicy
from tsc_env.env import CycleSignalEnv
from tsc_env.plan import SignalPlan
from tsc_env.rollout import EpisodeResult, WorkerPool, controller_env, default_workers, run_episode
from tsc_env.scenarios import Scenario, get_scenario


@dataclass(frozen=True)
class PlanSource:
    """A fixed-time plan (JSON) with optional Gaussian exploration noise (seconds).

    ``noise_s``: per green and cycle; ``shift_s``: per green and *episode*, drawn once at the
    episode's start (with ``zero_sum`` its mean per intersection removed), so each episode runs
    its own shifted plan, long enough for the queues to settle in that plan's regime.
    ``cycle_shift_s``: the standard deviation of a change of the plan's shared cycle, drawn once
    per episode (:func:`episode_cycle_plan`): the episode runs the plan projected onto its own
    cycle, shift and noise around that.
    """

    plan_json: str
    noise_s: float = 0.0
    name: str = "plan"
    zero_sum: bool = False
    shift_s: float = 0.0
    cycle_shift_s: float = 0.0


@dataclass(frozen=True)
class PolicySource:
    """A controller spec understood by :func:`tsc_env.controllers.get_controller`."""

    controller: str
    name: str = ""


class _NoisyPlanPolicy:
    """A plan's greens plus ``N(0, shift_s)`` seconds per green drawn once per episode and
    ``N(0, noise_s)`` per green and cycle (both seeded per episode: the shift first, so
    ``shift_s = 0`` draws exactly the noise it drew before the shift existed); the env then
    clips and projects them like any action. With ``zero_sum`` the noisy greens
    are handed over clipped and projected onto each intersection's own cycle in the plan, in
    whole seconds keeping the sum: what a shared-cycle env does with them anyway, and what keeps
    every cycle (and so every offset) in the own-cycle mode, which only rounds each green."""

    def __init__(self, plan: SignalPlan, noise_s: float, seed: int, episode: int,
                 zero_sum: bool = False, shift_s: float = 0.0):
        self.plan = plan
        self.fixed = FixedTimePolicy(plan)
        self.noise_s, self.rng_seed, self.zero_sum = noise_s, [seed, episode, 7], zero_sum
        self.shift_s = shift_s
        self.reset()

    def reset(self) -> None:
        self.rng = np.random.default_rng(self.rng_seed)
        self.shift = {}
        if self.shift_s > 0:  # this episode's plan: the same shift every cycle
            for a in self.plan.tls_ids:
                e = self.rng.normal(0, self.shift_s, self.plan[a].n_greens)
                self.shift[a] = e - e.mean() if self.zero_sum else e

    def __call__(self, observations):
        acts = self.fixed(observations)
        if self.shift:
            acts = {a: g + self.shift[a] for a, g in acts.items()}
        if self.noise_s > 0:
            noise = {a: self.rng.normal(0, self.noise_s, g.shape) for a, g in acts.items()}
            if self.zero_sum:
                noise = {a: e - e.mean() for a, e in noise.items()}
            acts = {a: g + noise[a] for a, g in acts.items()}
        if self.zero_sum and (self.noise_s > 0 or self.shift):
            acts = {a: self._on_cycle(a, g) for a, g in acts.items()}
        return acts

    def _on_cycle(self, agent: str, greens: np.ndarray) -> np.ndarray:
        prog = self.plan[agent]
        x = np.clip(np.asarray(greens, float), prog.min_green_s, prog.max_green_s)
        return prog.project(x, prog.cycle_s)


def _shared_cycle(plan: SignalPlan, cycle_shift_s: float) -> int:
    """The plan's shared cycle (s), which a cycle shift needs."""
    if plan.shared_cycle_s is None:
        raise ValueError(f"cycle_shift_s={cycle_shift_s}: needs a plan with one shared cycle "
                         f"(this plan's cycles are {plan.cycles_s})")
    return plan.shared_cycle_s


def episode_cycle_plan(plan: SignalPlan, cycle_shift_s: float, seed: int,
                       episode: int) -> SignalPlan:
    """``plan`` projected onto its shared cycle plus ``round(N(0, cycle_shift_s))`` seconds,
    drawn from the episode's own stream (``[seed, episode, 11]``, apart from the shift's and the
    noise's, so they draw what they drew without it) and clipped to the plan's feasible shared
    cycles; ``cycle_shift_s = 0`` returns ``plan`` itself.

    Every NES member and per-cycle exploration episode runs one cycle within a few seconds of
    the base plan's, so data recorded that way cannot tell the offline stage what another
    shared cycle does; episodes on their own cycle can (``OfflineConfig.cycle_step_s``).
    """
    if not cycle_shift_s:
        return plan
    cycle = _shared_cycle(plan, cycle_shift_s)
    lo, hi = plan.shared_cycle_range_s
    change = np.random.default_rng([seed, episode, 11]).normal(0.0, cycle_shift_s)
    return plan.project(int(np.clip(cycle + round(float(change)), lo, hi)))


def _source_env(sc: Scenario, source, seed: int, episode: int, env_kwargs: dict):
    """The traced env a source runs in, its policy, and its provenance for the chunk."""
    if isinstance(source, PlanSource):
        plan = episode_cycle_plan(SignalPlan.from_json(source.plan_json), source.cycle_shift_s,
                                  seed, episode)
        env = CycleSignalEnv(sc, plan=plan, record_trace=True, **env_kwargs)
        policy = _NoisyPlanPolicy(env.base_plan, source.noise_s, seed, episode, source.zero_sum,
                                  source.shift_s)
        info = {"source": source.name, "noise_s": source.noise_s,
                "zero_sum": source.zero_sum, "shift_s": source.shift_s}
        if source.cycle_shift_s:
            info.update(cycle_shift_s=source.cycle_shift_s, cycle_s=plan.shared_cycle_s)
        return env, policy, info
    env, policy = controller_env(sc, source.controller, record_trace=True, **env_kwargs)
    return env, policy, {"source": source.name or source.controller}


def record_episode(root: str, chunk_id: str, scenario: str | Scenario, source, seed: int,
                   episode: int = 0, env_kwargs: dict | None = None) -> EpisodeResult:
    """Run one episode of ``source`` with traces and write it as chunk ``chunk_id``.

    SUMO's emissions device is off unless ``env_kwargs`` turns it on: the data never use the
    emission metrics, and without the device SUMO runs ~20% faster with the same traffic."""
    sc = get_scenario(scenario)
    env, policy, info = _source_env(sc, source, seed, episode,
                                    {"emissions": False, **(env_kwargs or {})})
    try:
        cycles: list[dict] = []
        result = run_episode(env, policy, seed, on_step=lambda t: cycles.append(
            {"obs": t.observations, "infos": t.infos, "next_obs": t.next_observations,
             "truncated": t.truncated}))
        ds = OfflineDataset.open(root)
        tr, st = episode_to_tensordicts(ds.spec, cycles, env.base_plan.greens, episode)
        ds.write_chunk(chunk_id, tr, st, {**info, "seed": seed, "episode": episode,
                                          "base_plan": env.base_plan.to_dict(),
                                          "metrics": result.metrics.to_dict()})
        return result
    finally:
        env.close()


def record_plan_episode(root: str, chunk_id: str, scenario, plan_json: str, seed: int,
                        episode: int, env_kwargs: dict, source: str = "nes") -> EpisodeResult:
    """One NES query, recorded (used by the NES evaluators' workers)."""
    return record_episode(root, chunk_id, scenario, PlanSource(plan_json, 0.0, source),
                          seed, episode, env_kwargs)


def dataset_spec_for(scenario: str | Scenario, **env_kwargs) -> DatasetSpec:
    """The dataset spec of a scenario's env (no simulation is started)."""
    env = CycleSignalEnv(scenario, **env_kwargs)
    return DatasetSpec.from_env(env)


def collect(root: str, scenario: str | Scenario, sources: Sequence, seeds: Sequence[int],
            workers: int | None = None, env_kwargs: dict | None = None,
            max_retries: int = 3) -> OfflineDataset:
    """Record every (source, seed) episode not yet in the dataset, in worker processes."""
    env_kwargs = dict(env_kwargs or {})
    sc = get_scenario(scenario)
    network = sc.current_plan()
    for i, src in enumerate(sources):  # refuse a bad plan here, not in every worker
        if isinstance(src, PlanSource):
            SignalPlan.from_json(src.plan_json).check_compatible(network, f"source {i} plan")
    ds = OfflineDataset.create(root, dataset_spec_for(sc, **env_kwargs),
                               {"collection": "collect"})
    tasks = []
    for i, src in enumerate(sources):
        for seed in seeds:
            cid = f"s{i:03d}-seed{seed}"
            if not ds.has_chunk(cid):
                tasks.append((cid, src, seed, i * 100_000 + seed))
    if not tasks:
        return ds
    n = min(workers or default_workers(), len(tasks))
    # a chunk that exists is never rerun: a retry after a dead worker runs only the missing ones
    with WorkerPool(n, max_retries=max_retries, in_process=n <= 1) as pool:
        pool.map(_record_missing, [(str(ds.root), cid, sc, src, seed, ep, env_kwargs)
                                   for cid, src, seed, ep in tasks])
    return ds


def _record_missing(root: str, chunk_id: str, scenario: Scenario, source, seed: int,
                    episode: int, env_kwargs: dict) -> None:
    if not OfflineDataset.open(root).has_chunk(chunk_id):
        record_episode(root, chunk_id, scenario, source, seed, episode, env_kwargs)


def explore(root: str, scenario: str | Scenario, plan: SignalPlan, episodes: int,
            noise_s: float = 2.0, workers: int | None = None,
            env_kwargs: dict | None = None, shift_s: float = 0.0,
            cycle_shift_s: float = 0.0, first_episode: int = 0) -> OfflineDataset:
    """``episodes`` episodes of ``plan`` with per-cycle zero-sum noise of ``noise_s`` seconds per
    green, recorded into ``root``: action diversity *within* episodes for the offline stage.

    NES runs one fixed plan per episode, so in its data the action never varies with the state;
    these episodes vary the greens cycle by cycle around the plan (the mean of each
    intersection's noise removed, so the plan's cycle is kept). Episode ``k`` runs on SUMO seed
    :data:`tsc_env.seeds.EXPLORATION_SEED_BASE` ``+ k`` (apart from the held-out, validation and
    NES seeds); rerunning records only the missing episodes.

    ``shift_s`` > 0 also shifts each episode's plan by a zero-sum ``N(0, shift_s)`` per green,
    drawn once per episode: per-cycle noise alone keeps every episode in the plan's own traffic
    regime (its queues), while a lasting change of the greens, which is what the learned
    actors take, moves the queues to another one; shifted episodes record those regimes.

    ``cycle_shift_s`` > 0 runs each episode on its own shared cycle as well, the plan's plus
    ``N(0, cycle_shift_s)`` rounded (:func:`episode_cycle_plan`), the data an offline stage that
    moves the shared cycle (``OfflineConfig.cycle_step_s``) learns that move from.

    ``first_episode`` numbers the episodes ``first_episode .. first_episode + episodes - 1``
    (their SUMO seeds and draws): episode k is the same run whichever call records it, so
    datasets of different settings on disjoint episodes can be merged (``tsc data merge``).
    """
    from tsc_env.seeds import EXPLORATION_SEED_BASE

    for name, v in (("episodes", episodes), ("noise_s", noise_s), ("shift_s", shift_s),
                    ("cycle_shift_s", cycle_shift_s), ("first_episode", first_episode)):
        if not (np.isfinite(v) and v >= 0):
            raise ValueError(f"{name}={v!r}; expected a number >= 0 (episodes, seconds)")
    if cycle_shift_s:  # refused here, before any worker starts
        _shared_cycle(plan, cycle_shift_s)
    src = PlanSource(plan.to_json(), float(noise_s), "explore", zero_sum=True,
                     shift_s=float(shift_s), cycle_shift_s=float(cycle_shift_s))
    if int(first_episode) != first_episode:
        raise ValueError(f"first_episode={first_episode!r}; expected an integer >= 0")
    seeds = [EXPLORATION_SEED_BASE + int(first_episode) + k for k in range(episodes)]
    return collect(root, scenario, [src], seeds,
                   workers=workers, env_kwargs=env_kwargs)
