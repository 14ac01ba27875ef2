"""The full two-stage pipeline: the best fixed plan, then an offline controller around it.

``tsc pipeline --scenario arterial5 --out runs/pipeline`` runs, each stage resumable in its folder:

1. ``nes/``: stage 1, the plan search, every query recorded (``nes/dataset``). By default
   CMA-ES over the greens, the shared cycle and one offset per intersection after the first
   (on maps whose intersections run their own cycles, each its own cycle: the search's
   ``cycle='auto'``), started from the better of today's plan and SUMO's own tools' plan on
   the validation seeds (``start='best'``, ``start/``: :func:`choose_start`); ``--preset
   paper``: the paper's NES on one shared cycle. Then ``explore/`` (``--explore-episodes``,
   default 100): episodes of the stage-1 plan with per-cycle zero-sum noise, each with its own
   zero-sum plan shift and shared cycle, and ``data/`` (both datasets merged);
2. ``marl/``: offline MADDPG from that data only, around the stage-1 plan (its offsets kept:
   batch augmentation and the exported policy are exact for cycles that do not start
   together). Every checkpoint is evaluated on the *validation* seeds (worker processes), as
   is the stage-1 plan; the best checkpoint is ``marl/chosen.pt``, and it is shipped only if
   it beats the plan there: otherwise the pipeline ships the plan and says so
   (``shipped.json``). The held-out seeds only ever see controllers chosen without them.
   ``marl/mean_plan.json`` is the fixed-time plan the chosen controller amounts to (its mean
   greens over the training data's states, :func:`tsc_algos.maddpg.mean_plan`);
3. ``bench/``: the current plan, the stage-1 plan, the chosen controller, its mean plan and the
   baselines on the held-out seeds;
4. ``report.md``: the preset and every setting that differs from it, the table with the
   shipped controller marked, the checkpoints' validation curve, and what it ran with
   (``summary.json`` holds the same and ``versions`` / ``machine``, :mod:`tsc_env.versions`).

Presets (:data:`PRESETS`, ``--preset``): ``default``, the recipe above with the settings chosen on
arterial5's validation seeds (docs/offline.md); ``paper``, the paper's method as published (NES
on one shared cycle, then offline MADDPG with the paper's four components and settings, no
exploration episodes). Every option given beside ``--preset`` overrides that preset's value.
"""

from __future__ import annotations

import dataclasses
import json
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from tsc_algos.data import OfflineDataset, explore
from tsc_algos.maddpg.policy import load_policy, mean_plan
from tsc_algos.maddpg.trainer import (
    CURVE_METRICS,
    OFFLINE_PRESETS,
    OfflineConfig,
    OfflineTrainer,
    process_evaluator,
)
from tsc_algos.nes.run import run_nes
from tsc_algos.nes.trainer import FITNESS_METRICS, METHODS, NESConfig
from tsc_env.bench import run_bench
from tsc_env.controllers import fixed_time_plan
from tsc_env.plan import SignalPlan
from tsc_env.scenarios import Scenario, get_scenario
from tsc_env.seeds import HELDOUT_SEEDS, VALIDATION_SEEDS
from tsc_env.util import atomic_write_bytes, atomic_write_text
from tsc_env.versions import run_environment


@dataclass
class PipelineConfig:
    """Settings of the two stages; the defaults are ``tsc pipeline``'s, the ``default`` preset
    (its options are generated from these fields and :class:`OfflineConfig`'s, each docstring
    the option's help; :mod:`tsc_algos.config_cli`; :data:`PRESETS` has the others).

    Stage 2's settings are ``offline``, an :class:`OfflineConfig` (its defaults: the shipped
    recipe, the same as ``tsc train-offline``'s); every other NES setting is
    :class:`NESConfig`'s default.
    """

    method: str = field(default="cmaes", metadata={"choices": METHODS})
    """stage 1's plan search: 'cmaes' (CMA-ES, the best plan measured, docs/nes.md) or 'nes'
    (the paper's NES, --preset paper)"""
    offsets: bool = True
    """stage 1 searches one offset per intersection after the first too (method cmaes only;
    --no-offsets keeps the current plan's)"""
    start: str = "best"
    """stage 1's starting plan: 'best' (of today's plan and SUMO's tools' coordinated plan,
    cycle-adaptation:coordinated, the lower mean fitness on the validation seeds), 'current'
    (today's), a plan JSON file or a fixed-time controller's plan (webster, webster:greenwave,
    cycle-adaptation[:unified|:coordinated])"""
    fitness: str = field(default=NESConfig.fitness, metadata={"choices": FITNESS_METRICS})
    """metric stage 1 minimizes and stage 2's checkpoint is chosen on (RESCO maps such as
    cologne8: delay_s)"""
    budget: int = NESConfig.budget
    """simulator queries of stage 1's search"""
    explore_episodes: int = 100
    """episodes of the stage-1 plan with per-cycle zero-sum noise added to the offline data
    (simulator runs on top of budget; 0: stage 1's queries only)"""
    explore_noise_s: float = 8.0
    """standard deviation of the exploration noise per green and cycle, seconds"""
    explore_shift_s: float = 8.0
    """standard deviation of a zero-sum shift per green drawn once per exploration episode
    (each episode its own plan around the stage-1 plan), seconds; 0: none"""
    explore_cycle_shift_s: float = 10.0
    """standard deviation of a change of the shared cycle drawn once per exploration episode
    (each episode on its own cycle), seconds; 0: every episode on the stage-1 plan's cycle (the
    data the cycle step learns from; 0 on plans whose cycles differ)"""
    torch_threads: int = 2
    """torch intra-op threads of stage 2's training (nothing else runs then; tsc
    train-offline's default is 1, for runs side by side with SUMO workers)"""
    seed: int = NESConfig.seed
    """seed of both stages"""
    eval_seeds: tuple[int, ...] = HELDOUT_SEEDS
    """held-out SUMO seeds: stage 1's final evaluation and the report's"""
    validation_seeds: tuple[int, ...] = VALIDATION_SEEDS
    """SUMO seeds the offline checkpoints and the stage-1 plan are evaluated on; the best
    checkpoint (lowest mean of the fitness metric, waiting time for 'objective') is shipped if
    it beats the plan there. Must not overlap eval_seeds"""
    baselines: tuple[str, ...] = ("webster", "max-pressure", "cycle-adaptation:coordinated",
                                  "actuated")
    """controllers of the report besides the current plan, the stage-1 plan and the offline
    controller (comma-separated; tsc bench's names; cycle-adaptation:coordinated is SUMO's own
    tlsCycleAdaptation + tlsCoordinator plan)"""
    offline: OfflineConfig = field(default_factory=OfflineConfig)
    """stage 2's settings (its options are tsc train-offline's; its seed is this seed)"""

    def __post_init__(self) -> None:
        self.eval_seeds = tuple(self.eval_seeds)
        self.validation_seeds = tuple(self.validation_seeds)
        self.baselines = tuple(self.baselines)
        if not isinstance(self.offline, OfflineConfig):
            raise ValueError(f"offline={self.offline!r}; expected an OfflineConfig")
        for name in ("explore_noise_s", "explore_shift_s", "explore_cycle_shift_s"):
            v = getattr(self, name)  # refused now, not after stage 1
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise ValueError(f"{name}={v!r}; expected a finite number >= 0 (seconds; 0: "
                                 "none)")
        if int(self.explore_episodes) != self.explore_episodes or self.explore_episodes < 0:
            raise ValueError(f"explore_episodes={self.explore_episodes!r}; expected an integer "
                             ">= 0 (0: stage 1's queries only)")
        if not self.validation_seeds:
            raise ValueError("validation_seeds is empty: the checkpoints need seeds to be "
                             "chosen on")
        shared = sorted(set(self.validation_seeds) & set(self.eval_seeds))
        if shared:
            raise ValueError(f"validation_seeds {list(self.validation_seeds)} share {shared} "
                             f"with eval_seeds {list(self.eval_seeds)}: the checkpoint would be "
                             "chosen on the seeds it is reported on")

    def offline_config(self) -> OfflineConfig:
        """Stage 2's :class:`OfflineConfig`: ``offline`` with the pipeline's seed."""
        return dataclasses.replace(self.offline, seed=self.seed)

    def flat(self) -> dict:
        """Every setting by name, stage 2's included (``offline``'s fields, less its seed)."""
        out = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)
               if f.name != "offline"}
        out |= {f.name: getattr(self.offline, f.name) for f in dataclasses.fields(OfflineConfig)
                if f.name != "seed"}
        return out

    def replace(self, **settings) -> PipelineConfig:
        """A copy with ``settings`` replaced: :class:`PipelineConfig` fields or stage 2's
        (:class:`OfflineConfig` fields, e.g. ``delta_s``)."""
        own = {f.name for f in dataclasses.fields(self)}
        stage2 = {f.name for f in dataclasses.fields(OfflineConfig)} - {"seed"}
        bad = sorted(set(settings) - own - stage2)
        if bad:
            raise ValueError(f"unknown pipeline settings {bad}; valid: {sorted(own | stage2)}")
        top = {k: v for k, v in settings.items() if k in own}
        offline = dataclasses.replace(top.pop("offline", self.offline),
                                      **{k: v for k, v in settings.items() if k not in own})
        return dataclasses.replace(self, offline=offline, **top)

PRESETS: dict[str, PipelineConfig] = {
    "default": PipelineConfig(),
    "paper": PipelineConfig(method="nes", offsets=False, start="current", explore_episodes=0,
                            offline=OFFLINE_PRESETS["paper"]),
}
"""The pipeline's named settings (``tsc pipeline --preset NAME``): ``default`` (the shipped
recipe, ``PipelineConfig()``) and ``paper`` (the paper's method: its NES on one shared cycle,
then offline MADDPG with ``OFFLINE_PRESETS["paper"]`` from the NES queries alone)."""


def preset_config(name: str, **settings) -> PipelineConfig:
    """The preset ``name`` with ``settings`` replaced (:meth:`PipelineConfig.replace`)."""
    if name not in PRESETS:
        raise ValueError(f"preset={name!r}; valid: {sorted(PRESETS)}")
    return PRESETS[name].replace(**settings)


def describe_preset(cfg: PipelineConfig) -> tuple[str, dict]:
    """The preset ``cfg`` is closest to (fewest differing settings; ``default`` on a tie) and
    the settings where it differs, ``{name: value}``: what the report names the settings by."""
    mine = cfg.flat()

    def diff(preset: PipelineConfig) -> dict:
        theirs = preset.flat()
        return {k: v for k, v in mine.items() if v != theirs[k]}
    name = min(PRESETS, key=lambda n: (len(diff(PRESETS[n])), n != "default"))
    return name, diff(PRESETS[name])


class _Eta:
    """Rate and time left of a stage, from the work done since its first report (a resumed
    stage counts only what it does now)."""

    def __init__(self, total: float):
        self.total, self.start, self.done0 = float(total), None, 0.0

    def __call__(self, done: float) -> str:
        now = time.monotonic()
        if self.start is None:
            self.start, self.done0 = now, float(done)
            return "ETA after the next step"
        rate = (done - self.done0) / max(now - self.start, 1e-9)
        if rate <= 0:
            return "ETA unknown"
        return f"ETA {_minutes((self.total - done) / rate)}"


def _minutes(seconds: float) -> str:
    seconds = max(0, round(seconds))
    return f"{seconds // 60} min {seconds % 60:02d} s"


def stage1_name(cfg: PipelineConfig | NESConfig) -> str:
    """What stage 1 is, for the progress lines and the report."""
    if cfg.method == "nes":
        return "NES (the paper's)"
    return "CMA-ES with offsets" if cfg.offsets else "CMA-ES"


def validate_plan(scenario: str | Scenario, plan_path: str | Path, seeds: tuple[int, ...],
                  out: Path, workers: int = 2) -> dict[str, float]:
    """The plan's mean of each curve metric on ``seeds`` (worker processes), kept in ``out``
    (a JSON file; reused when it holds the same plan and seeds)."""
    text = Path(plan_path).read_text()
    if out.exists():
        done = json.loads(out.read_text())
        if done.get("plan") == json.loads(text) and done.get("seeds") == list(seeds):
            return done["metrics"]
    metrics = process_evaluator(scenario, workers, kind="plan")(str(plan_path), seeds)
    out.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out, json.dumps({"plan": json.loads(text), "seeds": list(seeds),
                                       "metrics": metrics}, indent=1))
    return metrics


START_CANDIDATES = ("current", "cycle-adaptation:coordinated")
"""The plans ``start='best'`` chooses stage 1's start from: today's and SUMO's own tools'
(tlsCycleAdaptation then tlsCoordinator, :mod:`tsc_env.controllers.sumo_tools`)."""


def choose_start(scenario: Scenario, candidates: tuple[str, ...], seeds: tuple[int, ...],
                 fitness: str, out: Path, workers: int = 2,
                 say: Callable[[str], None] = lambda msg: None) -> tuple[str, SignalPlan]:
    """The candidate plan with the lowest mean fitness on ``seeds`` (the validation seeds:
    never the held-out ones), ``(name, plan)``; each is evaluated once and kept in ``out``
    (``<k>.json`` and ``<k>-validation.json``; a candidate a tool cannot make for this map is
    skipped, with a message)."""
    metric = _choice_metric(fitness)
    scores, plans = {}, {}
    for k, name in enumerate(candidates):
        try:
            plan = fixed_time_plan(name, scenario)
        except (RuntimeError, ValueError) as err:
            say(f"  start candidate {name} skipped: {err}")
            continue
        path = out / f"{k}.json"
        out.mkdir(parents=True, exist_ok=True)
        plan.save(path)
        plans[name] = plan
        scores[name] = validate_plan(scenario, path, seeds, out / f"{k}-validation.json",
                                     workers)[metric]
    best = min(scores, key=lambda n: (scores[n], candidates.index(n)))
    say("  start: " + ", ".join(f"{n} {v:.2f}" for n, v in scores.items())
        + f" ({metric} on the validation seeds {list(seeds)}): {best}")
    return best, plans[best]


def run_pipeline(scenario: str | Scenario, out_dir: str | Path,
                 config: PipelineConfig | None = None, *, workers: int | None = None,
                 progress: Callable[[str], None] | None = None, **settings) -> dict:
    """Run (or resume) the pipeline into ``out_dir``; ``settings`` override ``config``
    (default: ``PipelineConfig()``, the ``default`` preset): :class:`PipelineConfig` fields
    or stage 2's :class:`OfflineConfig` fields (:meth:`PipelineConfig.replace`)."""
    cfg = (config or PipelineConfig()).replace(**settings)
    budget, baselines, seed, eval_seeds = cfg.budget, cfg.baselines, cfg.seed, cfg.eval_seeds
    say = progress or (lambda msg: None)
    out = Path(out_dir)
    sc = get_scenario(scenario)  # resolved once, passed down
    preset, changes = describe_preset(cfg)
    say(f"preset {preset}" + (f" with {_settings(changes)}" if changes else ""))
    search = stage1_name(cfg)
    say(f"stage 1: {search}, {budget} queries")
    nes_cfg = NESConfig(method=cfg.method, offsets=cfg.offsets, budget=budget, seed=seed,
                        eval_seeds=tuple(eval_seeds), fitness=cfg.fitness)
    eta = _Eta(budget)
    if cfg.start == "best":  # the tools run once: the chosen plan is the one evaluated
        start_name, start = choose_start(sc, START_CANDIDATES, cfg.validation_seeds,
                                         cfg.fitness, out / "start", workers or 2, say)
    else:
        start_name, start = cfg.start, fixed_time_plan(cfg.start, sc, name="start")
    if start_name != "current":
        say(f"  starting from {start_name} (cycles {sorted(set(start.cycles_s.values()))} s)")
    nes = run_nes(sc, out / "nes", nes_cfg, base_plan=start, base_name=start_name,
                  workers=workers,
                  on_generation=lambda r: say(f"  generation {r['generation']}: "
                                              f"{r['queries']}/{budget} queries, "
                                              f"{eta(r['queries'])}"))
    plan_path = out / "nes" / "plan.json"
    nes_plan = SignalPlan.load(plan_path)
    offline_cfg, note = cfg.offline_config().for_plan(nes_plan)
    if nes_plan.shared_cycle_s is None and cfg.explore_cycle_shift_s:
        # a map whose intersections run their own cycles (stage 1's own-cycle search) has no
        # shared cycle to move: its exploration and controller keep each one's cycle
        note = (f"the stage-1 plan runs its own cycle per intersection ({nes_plan.cycles_s}): "
                "no shared-cycle shift in exploration or step in stage 2")
        cfg = dataclasses.replace(cfg, explore_cycle_shift_s=0.0)
    if note:
        say(f"  {note}")
        cfg = dataclasses.replace(cfg, offline=offline_cfg)
    data_dir = out / "nes" / "dataset"
    if cfg.explore_episodes:
        say(f"stage 1b: {cfg.explore_episodes} exploration episodes around the stage-1 plan "
            f"(zero-sum {_exploration(cfg)})")
        t0 = time.monotonic()
        extra = explore(str(out / "explore"), sc, nes_plan, cfg.explore_episodes,
                        cfg.explore_noise_s, workers=workers, shift_s=cfg.explore_shift_s,
                        cycle_shift_s=cfg.explore_cycle_shift_s)
        data_dir = out / "data"
        OfflineDataset.merge(data_dir, [OfflineDataset.open(out / "nes" / "dataset"), extra])
        say(f"  {cfg.explore_episodes} episodes in {_minutes(time.monotonic() - t0)}")

    iterations, components = offline_cfg.iterations, offline_cfg.components
    say(f"stage 2: offline MADDPG ({','.join(components) or 'plain'}), {iterations} updates, "
        f"checkpoints every {offline_cfg.eval_every} on the validation seeds "
        f"{list(cfg.validation_seeds)}")
    evaluate = process_evaluator(sc, workers or 2)
    train_eta = _Eta(iterations)

    def on_update(done: int) -> None:
        if done % max(iterations // 10, 1) == 0:
            say(f"  update {done}/{iterations}, {train_eta(done)}")

    trainer = OfflineTrainer(data_dir, nes_plan, offline_cfg, out / "marl",
                             evaluate_fn=evaluate, validation_seeds=cfg.validation_seeds,
                             torch_threads=cfg.torch_threads)
    train_eta(trainer.state.iteration)
    curve = trainer.train(progress=lambda it, logs: on_update(it))
    chosen = choose_checkpoint(curve, cfg.fitness)
    policy_path = out / "marl" / "chosen.pt"
    atomic_write_bytes(policy_path, Path(chosen["policy"]).read_bytes())
    metric = _choice_metric(cfg.fitness)
    say(f"chosen checkpoint: update {chosen['iteration']} ({metric} "
        f"{chosen[metric]:.2f} on the validation seeds {list(cfg.validation_seeds)})")
    plan_val = validate_plan(sc, plan_path, cfg.validation_seeds,
                             out / "marl" / "plan_validation.json", workers or 2)
    ships_policy = chosen[metric] < plan_val[metric]
    shipped = {"controller": f"policy:{policy_path}" if ships_policy else f"plan:{plan_path}",
               "kind": "policy" if ships_policy else "plan", "metric": metric,
               "validation_seeds": list(cfg.validation_seeds),
               "policy_validation": chosen[metric], "plan_validation": plan_val[metric]}
    atomic_write_text(out / "shipped.json", json.dumps(shipped, indent=1))
    say(f"shipped: the {'offline controller' if ships_policy else 'stage-1 plan'} (validation "
        f"{metric}: controller {chosen[metric]:.2f}, plan {plan_val[metric]:.2f})")
    chosen_policy = load_policy(policy_path)
    chosen_cycle = chosen_policy.base_plan.shared_cycle_s
    # the fixed plan the chosen controller amounts to, over the training data's states
    transitions, _ = OfflineDataset.open(data_dir).load()
    fixed_path = out / "marl" / "mean_plan.json"
    mean_plan(chosen_policy, transitions["agents", "observation"]).save(fixed_path)

    say(f"stage 3: evaluation on the held-out seeds {list(eval_seeds)}")
    controllers = ["current", f"plan:{plan_path}", f"policy:{policy_path}",
                   f"plan:{fixed_path}", *baselines]
    bench = run_bench([scenario if isinstance(scenario, str) else sc], controllers,
                      list(eval_seeds), out / "bench", workers=workers)
    names = {controllers[0]: "current plan", controllers[1]: f"stage-1 plan ({search})",
             controllers[2]: "offline MADDPG",
             controllers[3]: "offline MADDPG's mean plan (fixed time)"}
    names[shipped["controller"]] += " **(shipped)**"
    o = offline_cfg
    start_text = "today's plan" if start_name == "current" else start_name
    if cfg.start == "best":
        start_text += " (the better start on the validation seeds)"
    lines = [f"# Pipeline report: {sc.name}", "",
             f"Preset: **{preset}**" + (f", with {_settings(changes)}" if changes else "")
             + ".", "",
             f"Stage 1: {search} from {start_text}, "
             f"{nes['queries']} queries (budget {budget}, fitness "
             f"{cfg.fitness}, seed {seed}). Stage 2: offline MADDPG, components "
             f"{list(components)}, delta {o.delta_s:g} s ({o.bounded_projection} projection, "
             f"critic on {o.critic_action}, {o.critic_ensemble} critic(s) per agent"
             + (f", shared-cycle step up to {o.cycle_step_s:g} s" if o.cycle_step_s else "")
             + (f", TD3's target smoothing {o.target_noise_s:g} s" if o.target_noise_s
                else "")
             + (f", an actor update every {o.policy_delay} updates" if o.policy_delay > 1
                else "")
             + f", {o.discount} discount, gamma {o.gamma:g}), "
             f"{iterations} updates"
             + ", dataset = stage 1's queries"
             + (f" and {cfg.explore_episodes} exploration episodes ({_exploration(cfg)})."
                if cfg.explore_episodes else " only.")
             + f" Baselines: {', '.join(baselines) or 'none'}.", "",
             f"Shipped: the **{'offline controller' if ships_policy else 'stage-1 plan'}** ("
             f"validation {metric} on seeds {list(cfg.validation_seeds)}: offline controller "
             f"{chosen[metric]:.2f} s, stage-1 plan {plan_val[metric]:.2f} s"
             + ("" if ships_policy else "; no checkpoint beat the plan, so the plan is shipped")
             + ").", "",
             f"Held-out SUMO seeds {list(eval_seeds)}; mean ± std over seeds.", "",
             "| controller | waiting time (s) | delay (s) | travel time (s) |", "|---|---|---|---|"]
    for row in bench["rows"]:
        name = names.get(row["controller"], row["controller"])
        lines.append(f"| {name} | {row['waiting_time_s']['mean']:.2f} ± "
                     f"{row['waiting_time_s']['std']:.2f} | {row['delay_s']['mean']:.2f} | "
                     f"{row['travel_time_s']['mean']:.2f} |")
    lines += ["", f"Offline MADDPG checkpoints, mean {metric} on the validation seeds "
              f"{list(cfg.validation_seeds)} (the table's row is the one marked, chosen on "
              f"these; the stage-1 plan: {plan_val[metric]:.2f} s):", ""]
    lines += [f"- update {r['iteration']}: {r.get(metric, float('nan')):.2f} s"
              + (" (chosen)" if r["iteration"] == chosen["iteration"] else "")
              for r in curve]
    if o.cycle_step_s:
        lines += ["", f"The chosen controller runs a {chosen_cycle} s shared cycle (the "
                  f"stage-1 plan's: {nes_plan.shared_cycle_s} s; learned, at most "
                  f"{o.cycle_step_s:g} s away)."]
    lines += ["", "Offline MADDPG's mean plan: the chosen controller's mean greens over the "
              "training data's states as a fixed-time plan (`marl/mean_plan.json`; "
              "docs/offline.md).", "", "Figures: `nes/figures/*.png`, `bench/waiting_time.png`."]
    env = run_environment()
    vers, mach = env["versions"], env["machine"]
    lines += ["", f"Ran with: {', '.join(f'{k} {v}' for k, v in vers.items() if v is not None)}; "
              f"machine: {mach['platform']}, {mach['cpu_count']} CPUs."]
    atomic_write_text(out / "report.md", "\n".join(lines) + "\n")
    summary = {"preset": preset, "changes": changes, "start": start_name, "nes": nes,
               "curve": curve, "chosen_checkpoint": chosen, "plan_validation": plan_val,
               "shipped": shipped, "mean_plan": str(fixed_path), "bench": bench, **env}
    atomic_write_text(out / "summary.json", json.dumps(summary, indent=1, default=str))
    return summary


def _settings(changes: dict) -> str:
    """``field=value`` list of the settings that differ from the preset."""
    def fmt(v):
        return ",".join(map(str, v)) if isinstance(v, tuple) else str(v)
    return ", ".join(f"{k}={fmt(v)}" for k, v in changes.items())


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

