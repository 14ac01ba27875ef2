"""NES over fixed-time plans: generations of antithetic pairs, rank shaping, a torch optimizer.

Read top to bottom, one generation is:

1. draw ``pairs`` constraint-keeping antithetic pairs around theta (perturbation.py);
2. round every member to what SUMO runs (whole seconds, shared whole-second cycle);
3. evaluate all members on the *same* SUMO seed (common random numbers; a new seed per
   generation), counting one query per member;
4. fitness = minus the chosen metric (mean waiting time per vehicle by default), centered ranks;
5. ``NESLoss`` on the applied perturbations, ``optimizer.step()`` (SGD with lr alpha is the
   paper's eq. ES_update), then theta is projected back onto the shared-cycle feasible set;
6. log a row and write an atomic checkpoint, from which an interrupted run resumes.

The budget is counted in queries (full simulations of a plan); the final plan is evaluated on
held-out seeds that no generation used.
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
import torch
from tensordict import TensorDict

from tsc_algos.config_cli import refuse_removed
from tsc_algos.nes.evaluators import Evaluator
from tsc_algos.nes.loss import NESLoss, PlanParameters, centered_ranks
from tsc_algos.nes.perturbation import (
    SAMPLERS,
    PerturbationSampler,
    PlanGeometry,
    integer_members,
)
from tsc_env.plan import SignalPlan
from tsc_env.seeds import HELDOUT_SEEDS
from tsc_env.util import atomic_write_text, short_repr

FITNESS_METRICS = ("waiting_time_s", "delay_s", "objective", "travel_time_s")
METHODS = ("nes", "cmaes")
CYCLES = ("auto", "shared", "own")
# what a checkpoint written before a field existed ran with
LEGACY_CONFIG = {"method": "nes", "offsets": False, "offset_sigma_s": 15.0, "cycle": "auto",
                 "periods": 1, "period_warmup": 0.0}
# fields of earlier versions that this one removed, with the behaviour it keeps: a checkpoint
# of another value cannot be resumed here (tsc at commit 1b72e47 resumes it)
REMOVED_FIELDS = {"sigma_lr": 0.0, "optimizer": "sgd", "record_jitter_s": 0.0}


@dataclass
class NESConfig:
    """Hyper-parameters of a run (seconds for sigma; lr is alpha of eq. ES_update).

    The defaults are those of ``tsc nes`` (its options are generated from these fields, each
    docstring the option's help; :mod:`tsc_algos.config_cli`).
    """

    method: str = field(default="nes", metadata={"choices": METHODS})
    """plan search: 'nes' (the paper's NES, every option below as the paper has it) or 'cmaes'
    (pycma's CMA-ES from 2 sigma, the same shared cycle, bounds, rounding and recording;
    tsc_algos.nes.cmaes; docs/nes.md compares them)"""
    budget: int = 600
    """simulator queries"""
    pairs: int = 10
    """antithetic pairs per generation"""
    sigma: float = 3.0
    """perturbation scale, seconds"""
    lr: float = 15.0
    """alpha of the NES update"""
    sampler: str = field(default="least_phases", metadata={"choices": SAMPLERS})
    """perturbation sampler (tsc_algos.nes.perturbation)"""
    other_scale: str = "n"
    """for the conditioned sampler, the non-anchor scale: 'n' (sigma / n_k, the paper's) or
    'sqrt' (sigma / sqrt(n_k))"""
    fitness: str = "waiting_time_s"
    """metric minimized: waiting_time_s, delay_s, objective or travel_time_s"""
    offsets: bool = False
    """search the offsets too (cmaes only): one per intersection after the first, seconds,
    circular (run modulo the cycle), starting from the base plan's"""
    offset_sigma_s: float = 15.0
    """with offsets: their initial CMA-ES step size, seconds"""
    cycle: str = field(default="auto", metadata={"choices": CYCLES})
    """cycles of the searched plans: 'shared' (one cycle for all, the paper's constraint),
    'own' (cmaes only: each intersection's cycle is its greens plus lost time, as on real maps
    with mixed cycles) or 'auto' (NES: shared; cmaes: own when the base plan's cycles differ)"""
    periods: int = 1
    """time-of-day plans (cmaes only): the episode window cut into this many equal periods,
    one plan each, all searched together in the same budget and exported as SUMO programs
    switched by a <WAUT> (tsc_env.plan.schedule); 1 = one plan. A schedule's queries are not
    recorded into a dataset"""
    period_warmup: float = 0.5
    """with periods > 1: the fraction of the budget spent first on one plan for every period
    (a single-plan CMA-ES), before the periods are searched apart from its result, each
    green's step size carried over (tsc_algos.nes.cmaes); 0 = every period's greens from the
    first query (three times the parameters in the same budget)"""
    seed: int = 0
    """seed of the perturbations and of the generations' SUMO seeds"""
    eval_seeds: tuple[int, ...] = HELDOUT_SEEDS
    """held-out SUMO seeds the final plan is evaluated on (no generation uses them)"""

    def __post_init__(self) -> None:
        if self.fitness not in FITNESS_METRICS:
            raise ValueError(f"fitness={self.fitness!r}; valid: {list(FITNESS_METRICS)}")
        if self.method not in METHODS:
            raise ValueError(f"method={self.method!r}; valid: {list(METHODS)}")
        if self.offsets and self.method != "cmaes":
            raise ValueError("offsets=True: offsets are searched by method='cmaes' only (the "
                             "paper's NES searches the greens)")
        if self.cycle not in CYCLES:
            raise ValueError(f"cycle={self.cycle!r}; valid: {list(CYCLES)}")
        if self.cycle == "own" and self.method != "cmaes":
            raise ValueError("cycle='own': only method='cmaes' searches own cycles (the paper's "
                             "NES holds all intersections to one shared cycle)")
        if not (isinstance(self.periods, int) and not isinstance(self.periods, bool)
                and self.periods >= 1):
            raise ValueError(f"periods={self.periods!r}; expected a whole number >= 1")
        if self.periods > 1 and self.method != "cmaes":
            raise ValueError(f"periods={self.periods}: time-of-day plans are searched by "
                             "method='cmaes' only (the paper's NES searches one plan)")
        if not (0.0 <= self.period_warmup < 1.0):
            raise ValueError(f"period_warmup={self.period_warmup!r}; expected a fraction of "
                             "the budget in [0, 1)")
        if not self.offset_sigma_s > 0:
            raise ValueError(f"offset_sigma_s={self.offset_sigma_s!r}; expected > 0 seconds")
        if self.method == "nes" and (self.pairs < 1 or self.budget < 2 * self.pairs):
            raise ValueError(f"budget={self.budget} must allow at least one generation of "
                             f"{self.pairs} pairs ({2 * self.pairs} queries)")
        self.eval_seeds = tuple(self.eval_seeds)

    def generation_seed(self, generation: int) -> int:
        """The SUMO seed shared by every member of a generation (never an eval seed):
        ``1e6 (seed + 1) + generation`` for NES, ``2e6 (seed + 1) + generation`` for CMA-ES (as
        ``benchmarks/plan_search.py`` has always drawn them)."""
        return (1_000_000 if self.method == "nes" else 2_000_000) * (self.seed + 1) + generation


@dataclass
class NESState:
    """Everything a resumed run needs."""

    theta: list[float]
    generation: int = 0
    queries: int = 0
    optimizer_state: dict | None = None
    history: list[dict] = field(default_factory=list)
    sigma: float | None = None
    """the perturbation scale, seconds (None: the config's)"""


class NESTrainer:
    """Runs NES on a base plan with an evaluator; see the module docstring."""

    def __init__(self, base_plan: SignalPlan, evaluator: Evaluator, config: NESConfig,
                 out_dir: str | os.PathLike | None = None,
                 on_generation: Callable[[dict], None] | None = None,
                 record: bool = False):
        if config.method != "nes":
            raise ValueError(f"NESTrainer runs method='nes', got {config.method!r} (see "
                             "tsc_algos.nes.make_trainer)")
        self.base_plan = base_plan
        self.evaluator = evaluator
        self.config = config
        self.out_dir = Path(out_dir) if out_dir else None
        self.on_generation = on_generation
        self.record = record
        self.geometry = PlanGeometry.from_plan(base_plan)
        self.sampler = PerturbationSampler(self.geometry, config.sigma, config.sampler,
                                           config.other_scale)
        theta0 = self.geometry.feasible_point(base_plan.to_vector())
        self.params = PlanParameters(torch.as_tensor(theta0))
        self.loss = NESLoss(self.params, config.sigma)
        self.optimizer = torch.optim.SGD(self.params.parameters(), lr=config.lr)  # eq. ES_update
        self.state = NESState(theta=theta0.tolist(), sigma=float(config.sigma))
        self._logger = None
        if self.out_dir is not None:
            self._resume()

    # -- checkpointing -----------------------------------------------------------------------
    @property
    def checkpoint_path(self) -> Path | None:
        return self.out_dir / "checkpoint.json" if self.out_dir else None

    def _resume(self) -> None:
        path = self.checkpoint_path
        if not path.exists():
            return
        data = checked_resume_config(path, self.config, self.base_plan,
                                     sum(self.geometry.n_greens))
        st = data["state"]
        self.state = NESState(st["theta"], st["generation"], st["queries"], None, st["history"],
                              st.get("sigma"))
        with torch.no_grad():
            self.params.theta.copy_(torch.tensor(st["theta"], dtype=torch.float64))
        if st.get("optimizer_state") is not None:
            self.optimizer.load_state_dict(_optimizer_from_json(st["optimizer_state"]))

    def _checkpoint(self) -> None:
        if self.checkpoint_path is None:
            return
        st = asdict(self.state)
        st["optimizer_state"] = _optimizer_to_json(self.optimizer.state_dict())
        write_checkpoint(self.checkpoint_path, self.config, st, self.base_plan)

    # -- the loop ----------------------------------------------------------------------------
    @property
    def sigma(self) -> float:
        """The perturbation scale of the generations, seconds."""
        return self.config.sigma if self.state.sigma is None else float(self.state.sigma)

    @property
    def theta(self) -> np.ndarray:
        return self.params.theta.detach().cpu().numpy().copy()

    def plan(self, theta: np.ndarray | None = None) -> SignalPlan:
        """theta (default: the current mean) as an executable plan."""
        x = self.theta if theta is None else np.asarray(theta, float)
        return self.base_plan.with_vector(integer_members(self.geometry, [x])[0])

    def generation(self) -> dict:
        cfg, gen = self.config, self.state.generation
        theta = self.theta
        rng = np.random.default_rng([cfg.seed, gen])
        members = integer_members(self.geometry, self.sampler.population(theta, cfg.pairs, rng))
        plans = [self.base_plan.with_vector(x) for x in members]
        sim_seed = cfg.generation_seed(gen)
        metric = evaluate_generation(self.evaluator, plans, gen, sim_seed, cfg.fitness,
                                     self.record)
        shaped = centered_ranks(torch.as_tensor(-metric))
        batch = TensorDict({"perturbation": torch.as_tensor(members - theta),
                            "shaped_fitness": shaped}, batch_size=[len(plans)])
        sigma = self.sigma
        self.optimizer.zero_grad()
        out = self.loss(batch)
        out["loss_nes"].backward()
        self.optimizer.step()
        with torch.no_grad():
            projected = self.geometry.feasible_point(self.theta)
            self.params.theta.copy_(torch.as_tensor(projected))
        self.state.generation += 1
        self.state.queries += len(plans)
        self.state.theta = self.theta.tolist()
        row = {
            "generation": gen, "queries": self.state.queries, "sumo_seed": sim_seed,
            f"mean_{cfg.fitness}": float(metric.mean()), f"best_{cfg.fitness}": float(metric.min()),
            "theta_cycle_s": float(self.geometry.cycles(self.theta)[0]),
            "grad_norm": float(out["grad_norm_estimate"]), "sigma": sigma,
            "members": [{"greens": m.tolist(), "cycle_s": float(self.geometry.cycles(m)[0]),
                         cfg.fitness: float(v)} for m, v in zip(members, metric)],
        }
        return finish_generation(self, row)

    def run(self) -> SignalPlan:
        """Generations until the budget is spent (resuming where a checkpoint left off)."""
        cfg = self.config
        while self.state.queries + 2 * cfg.pairs <= cfg.budget:
            self.generation()
        return self.plan()


def jsonable(obj):
    return json.loads(json.dumps(obj))


def evaluate_generation(evaluator: Evaluator, plans: list[SignalPlan], generation: int,
                        sim_seed: int, fitness: str, record: bool) -> np.ndarray:
    """The ``fitness`` metric of every plan of a generation, all on SUMO seed ``sim_seed``; with
    ``record`` each query is written to the dataset as chunk ``g<gen>-m<i>``, episode
    ``gen * 1000 + i`` (both searches record the same way)."""
    ids = ([(f"g{generation:04d}-m{i:02d}", generation * 1000 + i) for i in range(len(plans))]
           if record else None)
    runs = evaluator.evaluate(plans, sim_seed, ids)
    if len(runs) != len(plans):
        raise RuntimeError(f"generation {generation}: {len(runs)} results for {len(plans)} "
                           "queries")
    return np.array([getattr(r.metrics, fitness) for r in runs])


def finish_generation(search: NESTrainer, row: dict) -> dict:
    """Keep a generation's row in the search's history, checkpoint, tell the caller
    (``on_generation``); NES and CMA-ES end every generation so."""
    search.state.history.append(row)
    search._checkpoint()
    if search.on_generation:
        search.on_generation(row)
    return row


def write_checkpoint(path: Path, config: NESConfig, state: dict, base_plan: SignalPlan) -> None:
    """A plan search's checkpoint (what :func:`checked_resume_config` reads), atomically."""
    atomic_write_text(path, json.dumps({"config": jsonable(asdict(config)), "state": state,
                                        "base_plan": base_plan.to_dict()["intersections"]}))


def checked_resume_config(path: Path, config: NESConfig, base_plan: SignalPlan,
                          theta_size: int) -> dict:
    """A plan search's checkpoint, read and checked against this run's settings and base plan
    (``theta_size``: the length of its search vector).

    A larger budget extends a run; any other difference is refused (with the fields that
    differ), as is an unreadable file. Fields a checkpoint predates count as
    :data:`LEGACY_CONFIG` (what it ran with)."""
    try:
        data = json.loads(path.read_text())
        saved = dict(data["config"])
        st = data["state"]
        int(st["generation"]), int(st["queries"]), list(st["history"])
        theta = np.asarray(st["theta"], dtype=float)
    except (json.JSONDecodeError, UnicodeDecodeError, KeyError, TypeError,
            ValueError) as err:
        raise ValueError(f"checkpoint {path} is unreadable ({err!r}); move it away to start "
                         "afresh") from None
    if theta.shape != (theta_size,) or not np.all(np.isfinite(theta)):
        raise ValueError(f"checkpoint {path}: field 'theta' must hold {theta_size} finite "
                         f"values for this base plan, got {short_repr(st['theta'])}")
    if data.get("base_plan") is not None and data["base_plan"] != jsonable(
            base_plan.to_dict()["intersections"]):
        raise ValueError(f"{path} was written for another base plan; use a new --out or the "
                         "same --plan")
    saved = LEGACY_CONFIG | saved
    refuse_removed(saved, REMOVED_FIELDS, path)
    for k in REMOVED_FIELDS:
        saved.pop(k, None)
    ours = jsonable(asdict(config))
    saved.pop("budget", None)
    ours.pop("budget")  # a larger budget extends a run
    for cfg in (saved, ours):  # one plan: the warm-up of a schedule search does not apply
        if cfg.get("periods") == 1:
            cfg.pop("period_warmup", None)
    if saved != ours:
        diff = sorted(k for k in ours if saved.get(k) != ours[k])
        raise ValueError(f"{path} was written with other settings ({diff}); use a new --out "
                         "or the same settings")
    return data


def _optimizer_to_json(sd: dict) -> dict:
    def conv(v):
        if isinstance(v, torch.Tensor):
            return {"__tensor__": v.tolist(), "dtype": str(v.dtype).replace("torch.", "")}
        if isinstance(v, dict):
            return {str(k): conv(x) for k, x in v.items()}
        if isinstance(v, (list, tuple)):
            return [conv(x) for x in v]
        return v
    return conv(sd)


def _optimizer_from_json(data: dict) -> dict:
    def conv(v):
        if isinstance(v, dict) and "__tensor__" in v:
            return torch.tensor(v["__tensor__"], dtype=getattr(torch, v["dtype"]))
        if isinstance(v, dict):
            return {k: conv(x) for k, x in v.items()}
        if isinstance(v, list):
            return [conv(x) for x in v]
        return v
    sd = conv(data)
    sd["state"] = {int(k): v for k, v in sd["state"].items()}
    return sd
