"""CMA-ES over fixed-time plans (pycma), with the same constraint, recording and checkpoints as NES.

The paper's NES (:mod:`tsc_algos.nes.trainer`) is kept exactly; this is the plan search a user who
wants the best plan picks (``tsc nes --method cmaes``, measured in ``docs/nes.md``). One
generation:

1. pycma's ``ask()``: ``popsize`` real vectors (Hansen's default ``4 + 3 ln D``), the greens
   within their bounds (pycma's ``BoundTransform``) and, with ``offsets``, one offset per
   intersection after the first (seconds, unbounded: an offset is circular, the plan runs it
   modulo the cycle);
2. each vector becomes what SUMO runs exactly as a NES member does: the greens onto the shared
   cycle (:meth:`PlanGeometry.feasible_point`, the mean implied cycle clipped to what every
   intersection can run, then the exact per-intersection projection), whole seconds keeping
   every sum, the offsets rounded and reduced modulo that cycle. With ``cycle="own"`` (the
   default where the base plan's cycles differ, as on real maps) each green is rounded and
   kept within its bounds instead, and each intersection's cycle is its greens plus lost time;
3. all members on one SUMO seed (common random numbers, a new seed each generation, never a
   held-out one), one query each, recorded into the dataset like NES's queries;
4. ``tell()`` with the chosen metric (lower is better, no shaping: CMA-ES ranks itself).

The result is the distribution mean (``xfavorite``) made executable the same way.

**Time-of-day plans** (``periods`` > 1): the result holds one set of greens per period (the
episode window cut into equal periods), searched within the same budget; a member is a
:class:`~tsc_env.plan.schedule.PlanSchedule`, run by the env as a fixed-time controller and
exported with one ``<WAUT>`` per intersection. Its queries are not recorded. The search runs in
two stages (``period_warmup``, default half the budget): first one plan for every period (a
single-plan CMA-ES, each member a schedule of equal periods), then a second CMA-ES over every
period's greens, started from the first's mean copied into each period, with the first's
per-coordinate step sizes (``sigma sqrt(diag C)``) and a new seed. Searched apart from the
first query (``period_warmup=0``), K times the parameters share the budget and the schedule
ends far worse than a single plan (measured in ``docs/nes.md``); with the first stage it starts
where a single plan search is half-way and refines it per period.

**Resuming without pickles.** pycma samples from NumPy's global generator. The search keeps its
own copy of that generator's state (seeded once, as pycma seeds it) and swaps it in only around
``ask()``, so other code using ``np.random`` neither disturbs the search nor is disturbed by it.
The checkpoint (JSON, atomic, every generation) holds every generation's asked vectors and
fitness; a resumed run rebuilds the strategy by replaying ``ask``/``tell`` on them, checks that
each replayed ``ask()`` gives back the recorded vectors, and goes on bit for bit.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import asdict
from pathlib import Path

import numpy as np

from tsc_algos.nes.evaluators import Evaluator
from tsc_algos.nes.perturbation import PlanGeometry, integer_members
from tsc_algos.nes.trainer import (
    NESConfig,
    NESState,
    checked_resume_config,
    evaluate_generation,
    finish_generation,
    write_checkpoint,
)
from tsc_env.plan import SignalPlan
from tsc_env.plan.schedule import Period, PlanSchedule


class CMAESTrainer:
    """CMA-ES on a base plan with an evaluator; the interface of :class:`NESTrainer`.

    ``config.sigma`` sets the initial step size, ``2 sigma`` seconds for the greens (as in
    ``benchmarks/plan_search.py``); ``config.offset_sigma_s`` that of the offsets.
    """

    def __init__(self, base_plan: SignalPlan, evaluator: Evaluator, config: NESConfig,
                 out_dir: str | os.PathLike | None = None,
                 on_generation: Callable[[dict], None] | None = None,
                 record: bool = False, window_s: tuple[int, int] | None = None):
        if config.method != "cmaes":
            raise ValueError(f"CMAESTrainer needs method='cmaes', got {config.method!r}")
        self.base_plan = base_plan
        self.evaluator = evaluator
        self.config = config
        self.out_dir = Path(out_dir) if out_dir else None
        self.on_generation = on_generation
        self.record = record
        self.geometry = PlanGeometry.from_plan(base_plan)
        self.n_greens = sum(self.geometry.n_greens)
        self.shared = (config.cycle == "shared" or
                       (config.cycle == "auto" and base_plan.shared_cycle_s is not None))
        self.offset_ids = list(base_plan.tls_ids[1:]) if config.offsets else []
        self.period_starts_s: tuple[int, ...] = ()
        if config.periods > 1:
            if window_s is None:
                raise ValueError(f"periods={config.periods}: the search needs the episode "
                                 "window to cut into periods (window_s=(begin, end))")
            if record:
                raise ValueError(f"periods={config.periods}: a schedule's queries cannot be "
                                 "recorded (the offline dataset holds one plan per episode)")
            self.period_starts_s = PlanSchedule.equal_periods(base_plan, *window_s,
                                                              config.periods).starts_s
        n_periods = config.periods
        self.n_search_greens = n_periods * self.n_greens
        offsets0 = [float(base_plan[t].offset_s) for t in self.offset_ids]
        x0 = np.concatenate([np.tile(base_plan.to_vector(), n_periods), offsets0])
        # stage 1 searches one plan for every period when warming up, else the whole vector
        self.warmup_queries = (round(config.period_warmup * config.budget)
                               if n_periods > 1 else 0)
        self.stage = 1 if self.warmup_queries > 0 else 2
        first_x0 = (np.concatenate([base_plan.to_vector(), offsets0]) if self.stage == 1
                    else x0)
        sigma0 = 2.0 * config.sigma
        stds = None
        if self.offset_ids:  # the offsets' own initial step size
            stds = np.ones(first_x0.size)
            stds[first_x0.size - len(self.offset_ids):] = config.offset_sigma_s / sigma0
        self.es = self._new_es(first_x0, sigma0, stds, config.seed + 1)
        if self.stage == 1:
            pop1, pop2 = self.popsize, _cma_popsize(x0.size)
            switch_at = (self.warmup_queries // pop1) * pop1
            if self.warmup_queries < pop1 or config.budget - switch_at < pop2:
                raise ValueError(
                    f"budget={config.budget}, period_warmup={config.period_warmup}: the first "
                    f"stage needs at least one generation of {pop1} members (one plan, "
                    f"{first_x0.size} parameters) and the second at least one of {pop2} "
                    f"({x0.size} parameters); give a larger budget or period_warmup=0")
        elif config.budget < self.popsize:
            raise ValueError(f"budget={config.budget} must allow at least one generation of "
                             f"CMA-ES's {self.popsize} members ({x0.size} parameters)")
        self.state = NESState(theta=x0.tolist())
        if self.out_dir is not None:
            self._resume()

    # -- the search's own random stream ------------------------------------------------------
    def _new_es(self, x0: np.ndarray, sigma0: float, stds: np.ndarray | None, seed: int):
        """A pycma strategy within the greens' bounds (offsets free); pycma seeds NumPy's
        global generator with ``seed``, so that state becomes the search's own and the
        caller's is kept."""
        import cma

        n_free = len(self.offset_ids)
        reps = (x0.size - n_free) // self.n_greens
        bounds = [np.tile(self.geometry.lower, reps).tolist() + [None] * n_free,
                  np.tile(self.geometry.upper, reps).tolist() + [None] * n_free]
        outer = np.random.get_state()
        try:
            es = cma.CMAEvolutionStrategy(x0, sigma0, {
                "seed": seed, "verbose": -9, "bounds": bounds,
                **({"CMA_stds": stds.tolist()} if stds is not None else {})})
            self._rng_state = np.random.get_state()
        finally:
            np.random.set_state(outer)
        return es

    def _switch_if_due(self, queries: int) -> None:
        """From one plan for every period to every period's own greens, once the next
        generation would pass the first stage's share of the budget: the new strategy starts
        at the first's mean in every period, with its step sizes per coordinate."""
        if self.stage != 1 or queries + self.popsize <= self.warmup_queries:
            return
        k, n = self.config.periods, self.n_greens
        mean = np.asarray(self.es.result.xfavorite, float)
        sigma = float(self.es.sigma)
        scale = np.asarray(self.es.result.stds, float) / sigma  # sqrt(diag C)
        x0 = np.concatenate([np.tile(mean[:n], k), mean[n:]])
        stds = np.concatenate([np.tile(scale[:n], k), scale[n:]])
        self.stage = 2
        self.es = self._new_es(x0, sigma, stds, self.config.seed + 2)

    def _full(self, x: np.ndarray) -> np.ndarray:
        """A stage-1 vector (one plan) as the schedule's vector (that plan in every period)."""
        if x.size == self.n_search_greens + len(self.offset_ids):
            return x
        n = self.n_greens
        return np.concatenate([np.tile(x[:n], self.config.periods), x[n:]])

    def _ask(self) -> list[np.ndarray]:
        outer = np.random.get_state()
        try:
            np.random.set_state(self._rng_state)
            xs = [np.asarray(x, float) for x in self.es.ask()]
            self._rng_state = np.random.get_state()
        finally:
            np.random.set_state(outer)
        return xs

    # -- vectors to plans --------------------------------------------------------------------
    def plan(self, x: np.ndarray | None = None) -> SignalPlan | PlanSchedule:
        """A search vector (default: the distribution mean) as the plan SUMO runs; with
        ``periods`` > 1 the time-of-day schedule (every period's plan made executable alike,
        the offsets those of the first period, which a schedule runs with)."""
        x = self._full(np.asarray(self.es.result.xfavorite if x is None else x, float))
        n = self.n_greens
        plans = [self._one_plan(x[k:k + n], x[self.n_search_greens:])
                 for k in range(0, self.n_search_greens, n)]
        if not self.period_starts_s:
            return plans[0]
        return PlanSchedule(tuple(Period(s, p) for s, p in zip(self.period_starts_s, plans)))

    def _one_plan(self, x_greens: np.ndarray, x_offsets: np.ndarray) -> SignalPlan:
        if self.shared:
            greens = integer_members(self.geometry, [self.geometry.feasible_point(x_greens)])[0]
        else:  # each intersection its own cycle: every green within its bounds, whole seconds
            greens = np.clip(np.rint(x_greens), self.geometry.lower, self.geometry.upper)
        plan = self.base_plan.with_vector(greens)
        if self.offset_ids:
            plan = plan.with_offsets({t: int(np.rint(o)) for t, o in
                                      zip(self.offset_ids, x_offsets)})
        return plan

    # -- checkpointing -----------------------------------------------------------------------
    @property
    def checkpoint_path(self) -> Path | None:
        return self.out_dir / "checkpoint.json" if self.out_dir else None

    def _resume(self) -> None:
        path = self.checkpoint_path
        if not path.exists():
            return
        data = checked_resume_config(path, self.config, self.base_plan, len(self.state.theta))
        st = data["state"]
        queries = 0
        for gen, row in enumerate(st["history"]):
            self._switch_if_due(queries)
            if row.get("stage", 2) != self.stage:
                raise ValueError(f"checkpoint {path}: generation {gen} ran in stage "
                                 f"{row.get('stage', 2)} of the time-of-day search, this one "
                                 f"in stage {self.stage}; use a new --out")
            xs = self._ask()
            asked = np.asarray(row["asked"], float)
            if asked.shape != np.shape(xs) or not np.array_equal(asked, np.asarray(xs)):
                raise ValueError(f"checkpoint {path}: generation {gen} does not replay (its "
                                 "recorded vectors differ from what the search asks for: "
                                 "another pycma or NumPy version?); use a new --out")
            self.es.tell(xs, [float(m[self.config.fitness]) for m in row["members"]])
            queries += len(xs)
        self.state = NESState(st["theta"], st["generation"], st["queries"], None, st["history"])

    def _checkpoint(self) -> None:
        if self.checkpoint_path is None:
            return
        write_checkpoint(self.checkpoint_path, self.config, asdict(self.state), self.base_plan)

    # -- the loop ----------------------------------------------------------------------------
    @property
    def popsize(self) -> int:
        return int(self.es.popsize)

    def generation(self) -> dict:
        cfg, gen = self.config, self.state.generation
        self._switch_if_due(self.state.queries)
        xs = self._ask()
        plans = [self.plan(x) for x in xs]
        sim_seed = cfg.generation_seed(gen)
        metric = evaluate_generation(self.evaluator, plans, gen, sim_seed, cfg.fitness,
                                     self.record)
        self.es.tell(xs, metric.tolist())
        self.state.generation += 1
        self.state.queries += len(plans)
        mean = self._full(np.asarray(self.es.result.xfavorite, float))
        self.state.theta = mean.tolist()
        row = {
            "generation": gen, "queries": self.state.queries, "sumo_seed": sim_seed,
            **({"stage": self.stage} if cfg.periods > 1 else {}),
            f"mean_{cfg.fitness}": float(metric.mean()), f"best_{cfg.fitness}": float(metric.min()),
            "theta_cycle_s": float(np.mean(_cycles(self.plan(mean)))),
            "step_size": float(self.es.sigma),
            "asked": [x.tolist() for x in xs],
            "members": [{"greens": p.to_vector().tolist(),
                         "cycle_s": float(np.mean(_cycles(p))),
                         "cycles_s": _cycles(p),
                         "offsets_s": [_first(p)[t].offset_s for t in self.offset_ids],
                         cfg.fitness: float(v)} for p, v in zip(plans, metric)],
        }
        return finish_generation(self, row)

    def run(self) -> SignalPlan:
        """Generations until the budget is spent (resuming where a checkpoint left off)."""
        while True:
            self._switch_if_due(self.state.queries)
            if self.state.queries + self.popsize > self.config.budget:
                return self.plan()
            self.generation()


def _cma_popsize(dimension: int) -> int:
    """pycma's default population size, ``4 + 3 ln D`` (whole members)."""
    return int(4 + 3 * np.log(dimension))


def _first(plan: SignalPlan | PlanSchedule) -> SignalPlan:
    return plan.first_plan if isinstance(plan, PlanSchedule) else plan


def _cycles(plan: SignalPlan | PlanSchedule) -> list[int]:
    """Every intersection's cycle, seconds (a schedule: period after period)."""
    plans = [p.plan for p in plan.periods] if isinstance(plan, PlanSchedule) else [plan]
    return [q.cycle_s for p in plans for q in p]
