"""The full two-stage pipeline: NES (recording every query) -> offline MADDPG -> evaluation.

``tsc pipeline --scenario arterial5 --out runs/pipeline`` runs, each stage resumable in its folder:

1. ``nes/``: NES on the current plan (``--budget`` queries), the dataset of all queries;
   with ``--explore-episodes K`` (default 100; 0: none) also ``explore/`` (K episodes of the
   NES plan with per-cycle zero-sum noise, std ``--explore-noise-s``, default 8 s, each
   episode's plan shifted by a zero-sum ``--explore-shift-s``, default 8 s) and
   ``data/`` (both datasets merged);
2. ``marl/``: offline MADDPG with the chosen components, from that data only, around the NES
   plan. Every checkpoint is evaluated on the *validation* seeds (in separate worker processes)
   and the best one is shipped as ``marl/chosen.pt``: the held-out seeds only ever see the one
   controller chosen without them (``--validation-seeds``). The defaults are the best
   variant measured on arterial5's validation seeds (docs/offline.md, "Wide exploration and a
   wider bound", "A critic ensemble", "Counting a cycle for its seconds" and "A shorter
   horizon and longer training"): exact zero-sum projection, the critic on deviation / delta,
   two critics per agent (their minimum), delta 15 s, a learned shared-cycle step of up to
   8 s, each cycle counted for its seconds in the critics' discount, gamma 0.8, 6000 updates;
   ``marl/mean_plan.json`` is the fixed-time plan that controller amounts to (its mean greens
   over the training data's states, :func:`tsc_algos.maddpg.mean_plan`). With ``--members K``
   (default 1) K runs are trained (``marl/member{k}``) and each checkpoint is their ensemble
   (``marl/ensemble{K}/``), chosen on the validation seeds the same way;
3. ``bench/``: current plan, NES plan, the chosen controller, its mean plan, and baselines on
   held-out seeds;
4. ``report.md``: the table and the figures, and what it ran with (``summary.json`` holds the
   same ``versions`` and ``machine``, :mod:`tsc_env.versions`).
"""

from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from tsc_algos.data import OfflineDataset, explore
from tsc_algos.maddpg.policy import export_ensemble, load_policy, mean_plan
from tsc_algos.maddpg.trainer import (
    CRITIC_ACTIONS,
    CURVE_METRICS,
    DISCOUNTS,
    PROJECTIONS,
    OfflineConfig,
    OfflineTrainer,
    is_count,
    process_evaluator,
)
from tsc_algos.nes.run import run_nes
from tsc_algos.nes.trainer import FITNESS_METRICS, METHODS, NESConfig
from tsc_env.bench import run_bench
from tsc_env.plan import SignalPlan
from tsc_env.scenarios import get_scenario
from tsc_env.seeds import HELDOUT_SEEDS, VALIDATION_SEEDS
from tsc_env.util import atomic_write_bytes, atomic_write_text
from tsc_env.versions import run_environment


@dataclass
class PipelineConfig:
    """Settings of the two stages; the defaults are ``tsc pipeline``'s (its options are generated
    from these fields, each docstring the option's help; :mod:`tsc_algos.config_cli`).

    Every other NES and offline setting is :class:`NESConfig`'s and :class:`OfflineConfig`'s
    default. Where the pipeline's default differs from the stage's own (``iterations``,
    ``components``), the field says so; the others are read from the stage's config.
    """

    method: str = field(default="nes", metadata={"choices": METHODS})
    """stage 1's plan search: 'nes' (the paper's, the default here) or 'cmaes' (tsc nes
    --method; a better plan on arterial5, docs/nes.md)"""
    offsets: bool = False
    """stage 1 searches the offsets too (method cmaes only)"""
    fitness: str = field(default=NESConfig.fitness, metadata={"choices": FITNESS_METRICS})
    """metric stage 1 minimizes (tsc nes --fitness; RESCO maps such as cologne8: delay_s)"""
    budget: int = NESConfig.budget
    """NES simulator queries (stage 1)"""
    iterations: int = 5000
    """offline gradient steps (stage 2; tsc train-offline's default is 5000 too). With TD3's
    smoothing and delay the validation seeds are lowest at 5000 updates (docs/offline.md,
    "TD3's target smoothing and delayed actor updates"); the checkpoint shipped is chosen on
    them"""
    eval_every: int = OfflineConfig.eval_every
    """offline gradient steps between evaluated checkpoints"""
    components: tuple[str, ...] = ("bounded", "ba", "src")
    """offline components (bounded,ba,src,tv); the default is the ablation's best on arterial5,
    docs/offline.md (tsc train-offline's default is all four)"""
    mean_deviation_weight: float = OfflineConfig.mean_deviation_weight
    """weight of loss_mean_deviation (0: the paper's loss; docs/offline.md)"""
    delta_s: float = 15.0
    """bounded action's delta, seconds (tsc train-offline's default is 5; 15 s on exploration
    data with a plan shift per episode is the best measured, docs/offline.md)"""
    bounded_projection: str = field(default="exact",
                                    metadata={"choices": PROJECTIONS})
    """bounded actor's form (tsc train-offline's default is 'centered'; docs/offline.md)"""
    critic_action: str = field(default="deviation",
                               metadata={"choices": CRITIC_ACTIONS})
    """units the critics see the greens in (tsc train-offline's default is 'max_green')"""
    critic_ensemble: int = 2
    """critics per agent, their minimum in targets and actor (tsc train-offline's default is 1;
    2 is the best measured on arterial5's validation seeds, docs/offline.md)"""
    target_noise_s: float = 3.0
    """stage 2's target policy smoothing, std (s) per green (TD3's; 0: off, tsc
    train-offline's default; 3 s, 0.2 delta as TD3's 0.2, is the best measured on arterial5's
    validation seeds, docs/offline.md, "TD3's target smoothing and delayed actor updates")"""
    policy_delay: int = 2
    """critic updates per actor (and target) update in stage 2 (TD3's delay; tsc
    train-offline's default is 1)"""
    torch_threads: int = 2
    """torch intra-op threads of stage 2's training (nothing else runs then; tsc
    train-offline's default is 1, for runs side by side; 2 is 1.8x faster on 2 cores,
    docs/benchmarks.md)"""
    explore_episodes: int = 100
    """episodes of the NES plan with per-cycle zero-sum noise added to the offline data (stage
    1b; simulator runs on top of budget; 0: the NES queries only)"""
    explore_noise_s: float = 8.0
    """standard deviation of the exploration noise per green and cycle, seconds (8 s: wide
    enough for the plan steps the offline stage takes at delta 10 s, docs/offline.md)"""
    explore_shift_s: float = 8.0
    """standard deviation of a zero-sum shift per green drawn once per exploration episode
    (each episode its own plan around the NES plan), seconds; 0: none. With it the offline
    stage takes delta 15 s stably (docs/offline.md, "Exploration with a plan shift")"""
    explore_cycle_shift_s: float = 10.0
    """standard deviation of a change of the shared cycle drawn once per exploration episode
    (each episode on its own cycle), seconds; 0: every episode on the NES plan's cycle. The data
    cycle_step_s learns from (docs/offline.md, "Moving the shared cycle")"""
    cycle_step_s: float = 8.0
    """bound (s) of stage 2's learned change of the shared cycle, one for all intersections
    (0: the NES plan's cycle; tsc train-offline's default is 0; 8 s with discount 'time' is the
    best measured on the validation seeds, docs/offline.md, "Counting a cycle for its
    seconds")"""
    lr_plan_step: float = 0.003
    """Adam learning rate of the cycle step's parameter, tanh units (tsc train-offline's
    default is 0.001; 0.003 was the better of the two on the validation seeds)"""
    discount: str = field(default="time", metadata={"choices": DISCOUNTS})
    """stage 2's discount: 'time' (each cycle for its seconds, the best measured with the cycle
    step; docs/offline.md "Counting a cycle for its seconds") or 'cycle' (the paper's, one gamma
    per cycle; tsc train-offline's default)"""
    gamma: float = 0.8
    """stage 2's discount factor per base-plan cycle (tsc train-offline's default is 0.9;
    0.8 learns the controller in fewer updates on arterial5's validation seeds, docs/offline.md,
    "A shorter horizon and longer training")"""
    members: int = 1
    """offline controllers trained on the same data (training seeds seed + 1000 k, k <
    members); above 1 the shipped controller is their ensemble (each agent runs the mean of
    their greens, tsc ensemble), each checkpoint the ensemble of the members' same checkpoints,
    chosen on the validation seeds (docs/offline.md, "Ensembles of training seeds"). Stage 2
    then takes members times as long"""
    seed: int = NESConfig.seed
    """seed of both stages"""
    eval_seeds: tuple[int, ...] = HELDOUT_SEEDS
    """held-out SUMO seeds: NES's final evaluation and the report's"""
    validation_seeds: tuple[int, ...] = VALIDATION_SEEDS
    """SUMO seeds the offline checkpoints are evaluated on; the best (lowest mean of the
    fitness metric, waiting time for 'objective') is shipped and reported. Must not overlap
    eval_seeds: a choice made on the report's seeds would bias it"""
    baselines: tuple[str, ...] = ("webster", "max-pressure", "actuated")
    """controllers of the report besides the current plan, the NES plan and the offline
    controller (comma-separated; tsc bench's names)"""

    def __post_init__(self) -> None:
        self.components = tuple(self.components)
        self.eval_seeds = tuple(self.eval_seeds)
        self.validation_seeds = tuple(self.validation_seeds)
        self.baselines = tuple(self.baselines)
        for name in ("explore_noise_s", "explore_shift_s", "explore_cycle_shift_s",
                     "cycle_step_s", "lr_plan_step"):  # refused now, not after NES
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise ValueError(f"{name}={v!r}; expected a finite number >= 0 (seconds, or the "
                                 "learning rate; 0: none)")
        if not is_count(self.members, 1):
            raise ValueError(f"members={self.members!r}; expected an integer >= 1 (offline "
                             "controllers trained; above 1 their ensemble is shipped)")
        self.members = int(self.members)
        if int(self.explore_episodes) != self.explore_episodes or self.explore_episodes < 0:
            raise ValueError(f"explore_episodes={self.explore_episodes!r}; expected an integer "
                             ">= 0 (0: the NES queries only)")
        if not self.validation_seeds:
            raise ValueError("validation_seeds is empty: the checkpoints need seeds to be "
                             "chosen on")
        shared = sorted(set(self.validation_seeds) & set(self.eval_seeds))
        if shared:
            raise ValueError(f"validation_seeds {list(self.validation_seeds)} share {shared} "
                             f"with eval_seeds {list(self.eval_seeds)}: the checkpoint would be "
                             "chosen on the seeds it is reported on")
        self.offline_config()  # stage 2's settings refused now (OfflineConfig's checks)

    def offline_config(self, scenario: str = OfflineConfig.scenario) -> OfflineConfig:
        """Stage 2's :class:`OfflineConfig`: the pipeline's settings, the rest its defaults."""
        return OfflineConfig(components=tuple(self.components), iterations=self.iterations,
                             eval_every=self.eval_every, seed=self.seed,
                             eval_seeds=self.validation_seeds, scenario=str(scenario),
                             mean_deviation_weight=self.mean_deviation_weight,
                             delta_s=self.delta_s, bounded_projection=self.bounded_projection,
                             critic_action=self.critic_action,
                             critic_ensemble=self.critic_ensemble,
                             cycle_step_s=self.cycle_step_s, lr_plan_step=self.lr_plan_step,
                             discount=self.discount, gamma=self.gamma,
                             target_noise_s=self.target_noise_s,
                             policy_delay=self.policy_delay,
                             torch_threads=self.torch_threads)


def run_pipeline(scenario: str, out_dir: str | Path, config: PipelineConfig | None = None, *,
                 workers: int | None = None, progress: Callable[[str], None] | None = None,
                 **settings) -> dict:
    """Run (or resume) the pipeline into ``out_dir``; ``settings`` are :class:`PipelineConfig`
    fields that override ``config`` (default: ``PipelineConfig()``)."""
    cfg = dataclasses.replace(config or PipelineConfig(), **settings)
    budget, iterations, baselines = cfg.budget, cfg.iterations, cfg.baselines
    components, seed, eval_seeds = cfg.components, cfg.seed, cfg.eval_seeds
    say = progress or (lambda msg: None)
    out = Path(out_dir)
    sc = get_scenario(scenario)
    say(f"stage 1: {'NES' if cfg.method == 'nes' else 'CMA-ES'}, {budget} queries")
    nes_cfg = NESConfig(method=cfg.method, offsets=cfg.offsets, budget=budget, seed=seed,
                        eval_seeds=tuple(eval_seeds), fitness=cfg.fitness)
    nes = run_nes(sc, out / "nes", nes_cfg, workers=workers,
                  on_generation=lambda r: say(f"NES generation {r['generation']}: "
                                              f"{r['queries']} queries"))
    nes_plan = SignalPlan.load(out / "nes" / "plan.json")
    data_dir = out / "nes" / "dataset"
    if cfg.explore_episodes:
        say(f"stage 1b: {cfg.explore_episodes} exploration episodes around the NES plan "
            f"(zero-sum {_exploration(cfg)})")
        extra = explore(str(out / "explore"), sc, nes_plan, cfg.explore_episodes,
                        cfg.explore_noise_s, workers=workers, shift_s=cfg.explore_shift_s,
                        cycle_shift_s=cfg.explore_cycle_shift_s)
        data_dir = out / "data"
        OfflineDataset.merge(data_dir, [OfflineDataset.open(out / "nes" / "dataset"), extra])

    say(f"stage 2: offline MADDPG ({','.join(components) or 'plain'}), {iterations} iterations")
    offline_cfg = cfg.offline_config(scenario)
    evaluate = process_evaluator(str(scenario), workers or 2)
    if cfg.members == 1:
        trainer = OfflineTrainer(data_dir, nes_plan, offline_cfg, out / "marl",
                                 evaluate_fn=evaluate)
        curve = trainer.train(progress=lambda it, logs: None)
    else:
        curve = _train_ensemble(data_dir, nes_plan, offline_cfg, cfg.members, out / "marl",
                                evaluate, say)
    chosen = choose_checkpoint(curve, cfg.fitness)
    policy_path = out / "marl" / "chosen.pt"
    atomic_write_bytes(policy_path, Path(chosen["policy"]).read_bytes())
    metric = _choice_metric(cfg.fitness)
    say(f"chosen checkpoint: iteration {chosen['iteration']} ({metric} "
        f"{chosen[metric]:.2f} on validation seeds {list(cfg.validation_seeds)})")
    chosen_policy = load_policy(policy_path)
    chosen_cycle = chosen_policy.base_plan.shared_cycle_s
    # the fixed plan the chosen controller amounts to, over the training data's states
    transitions, _ = OfflineDataset.open(data_dir).load()
    fixed_path = out / "marl" / "mean_plan.json"
    mean_plan(chosen_policy, transitions["agents", "observation"]).save(fixed_path)

    say("stage 3: evaluation on held-out seeds")
    controllers = ["current", f"plan:{out / 'nes' / 'plan.json'}",
                   f"policy:{policy_path}", f"plan:{fixed_path}", *baselines]
    bench = run_bench([str(scenario)], controllers, list(eval_seeds), out / "bench",
                      workers=workers)
    names = {controllers[1]: "NES plan", controllers[2]: "offline MADDPG",
             controllers[3]: "offline MADDPG's mean plan (fixed time)"}
    lines = [f"# Pipeline report: {sc.name}", "",
             f"{'NES' if cfg.method == 'nes' else 'CMA-ES'}: {nes['queries']} queries "
             f"(budget {budget}, fitness {cfg.fitness}, seed {seed}); offline MADDPG: components "
             f"{list(components)}, delta {cfg.delta_s:g} s ({cfg.bounded_projection} projection, "
             f"critic on {cfg.critic_action}, {cfg.critic_ensemble} critic(s) per agent"
             + (f", shared-cycle step up to {cfg.cycle_step_s:g} s" if cfg.cycle_step_s else "")
             + (f", TD3's target smoothing {cfg.target_noise_s:g} s" if cfg.target_noise_s
                else "")
             + (f", an actor update every {cfg.policy_delay} updates" if cfg.policy_delay > 1
                else "")
             + f", {cfg.discount} discount, gamma {cfg.gamma:g}), "
             f"{iterations} iterations"
             + (f", the ensemble of {cfg.members} members (training seeds "
                f"{[member_seed(seed, k) for k in range(cfg.members)]})"
                if cfg.members > 1 else "")
             + ", dataset = the NES queries"
             + (f" and {cfg.explore_episodes} exploration episodes ({_exploration(cfg)})."
                if cfg.explore_episodes else " only."),
             f"Held-out SUMO seeds {list(eval_seeds)}; mean ± std over seeds.", "",
             "| controller | waiting time (s) | delay (s) | travel time (s) |", "|---|---|---|---|"]
    for row in bench["rows"]:
        name = names.get(row["controller"], row["controller"])
        lines.append(f"| {name} | {row['waiting_time_s']['mean']:.2f} ± "
                     f"{row['waiting_time_s']['std']:.2f} | {row['delay_s']['mean']:.2f} | "
                     f"{row['travel_time_s']['mean']:.2f} |")
    lines += ["", f"Offline MADDPG checkpoints, mean {metric} on the validation seeds "
              f"{list(cfg.validation_seeds)} (the table's row is the one marked, chosen on "
              "these):", ""]
    lines += [f"- iteration {r['iteration']}: {r.get(metric, float('nan')):.2f} s"
              + (" (chosen)" if r["iteration"] == chosen["iteration"] else "")
              for r in curve]
    if cfg.cycle_step_s:
        lines += ["", f"The chosen controller runs a {chosen_cycle} s shared cycle (the NES "
                  f"plan's: {nes_plan.shared_cycle_s} s; learned, at most {cfg.cycle_step_s:g} s "
                  "away)."]
    lines += ["", "Offline MADDPG's mean plan: the chosen controller's mean greens over the "
              "training data's states as a fixed-time plan (`marl/mean_plan.json`; "
              "docs/offline.md).", "", "Figures: `nes/figures/*.png`, `bench/waiting_time.png`."]
    env = run_environment()
    vers, mach = env["versions"], env["machine"]
    lines += ["", f"Ran with: {', '.join(f'{k} {v}' for k, v in vers.items() if v is not None)}; "
              f"machine: {mach['platform']}, {mach['cpu_count']} CPUs."]
    atomic_write_text(out / "report.md", "\n".join(lines) + "\n")
    summary = {"nes": nes, "curve": curve, "chosen_checkpoint": chosen,
               "mean_plan": str(fixed_path), "bench": bench, **env}
    atomic_write_text(out / "summary.json", json.dumps(summary, indent=1, default=str))
    return summary


def member_seed(seed: int, k: int) -> int:
    """Training seed of the pipeline's offline member ``k`` (member 0: the pipeline's seed)."""
    return seed + 1000 * k


def _train_ensemble(data_dir: Path, plan: SignalPlan, config: OfflineConfig, members: int,
                    out: Path, evaluate: Callable, say: Callable[[str], None]) -> list[dict]:
    """Train ``members`` offline runs (``out/member{k}``, training seeds :func:`member_seed`),
    one after the other, then join their checkpoints of each iteration (those every member
    wrote) into an ensemble evaluated on ``config.eval_seeds``: the curve the checkpoint is
    chosen from, in ``out/ensemble{members}/`` (``ensemble-NNNNNN.pt``, ``curve.json``).
    Resumable: a member continues from its checkpoint, and a row already evaluated is kept
    only if it joined the same member files."""
    runs = []
    for k in range(members):
        say(f"  member {k + 1} of {members} (training seed {member_seed(config.seed, k)})")
        cfg = dataclasses.replace(config, seed=member_seed(config.seed, k))
        curve = OfflineTrainer(data_dir, plan, cfg, out / f"member{k}").train()
        runs.append({r["iteration"]: r["policy"] for r in curve})
    folder = out / f"ensemble{members}"
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / "curve.json"
    done = {r["iteration"]: r for r in json.loads(path.read_text())} if path.exists() else {}
    curve = []
    for it in sorted(set.intersection(*(set(r) for r in runs))):
        paths = [r[it] for r in runs]
        if done.get(it, {}).get("members") != paths:
            policy = export_ensemble(paths, folder / f"ensemble-{it:06d}.pt", {"iteration": it})
            done[it] = {"iteration": it, "policy": str(policy), "members": paths,
                        **evaluate(str(policy), config.eval_seeds)}
        curve.append(done[it])
        atomic_write_text(path, json.dumps(curve, indent=1))
    return curve


def _exploration(cfg: PipelineConfig) -> str:
    """What the exploration episodes add, for the progress line and the report."""
    shift = f", plan shift {cfg.explore_shift_s} s" if cfg.explore_shift_s else ""
    cycle = (f", cycle shift {cfg.explore_cycle_shift_s} s" if cfg.explore_cycle_shift_s
             else "")
    return f"noise {cfg.explore_noise_s} s{shift}{cycle}"


def _choice_metric(fitness: str) -> str:
    """The curve's metric a checkpoint is chosen on: the fitness where the curve records it."""
    return fitness if fitness in CURVE_METRICS else "waiting_time_s"


def choose_checkpoint(curve: list[dict], fitness: str = "waiting_time_s") -> dict:
    """The curve's row with the lowest validation mean of ``fitness`` (waiting time for
    'objective'); the earliest of equal ones. Rows without a finite value are never chosen."""
    metric = _choice_metric(fitness)
    rows = [r for r in curve if math.isfinite(r.get(metric, math.nan))]
    if not rows:
        raise ValueError(f"no checkpoint has a {metric} to choose on (curve of {len(curve)} "
                         "rows; were the checkpoints evaluated?)")
    return min(rows, key=lambda r: (r[metric], r["iteration"]))

