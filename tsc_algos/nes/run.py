"""A complete NES run with its outputs: what ``tsc nes`` and the pipeline call.

Writes into ``out_dir``: ``checkpoint.json`` (atomic, every generation; a rerun resumes from it,
with the CSV log rewritten to the checkpointed generations so that no row is lost or repeated),
``plan.json`` and ``plan.add.xml`` (the final plan, or with ``periods`` > 1 the time-of-day
schedule and its ``<WAUT>``; plain ``sumo -a plan.add.xml`` runs it),
``dataset/`` (every query's cycles and traces, :mod:`tsc_algos.data`), ``log/`` (TorchRL CSV
logger, TensorBoard too when installed), ``figures/`` (the paper's three:
waiting time vs queries, cycle length vs queries, phase ratios of intersection 1 against waiting
time) and ``summary.json`` (held-out evaluation of the current and the final plan, and the
``versions`` and ``machine`` it ran with, :mod:`tsc_env.versions`).
"""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path

import numpy as np

from tsc_algos.nes.cmaes import CMAESTrainer
from tsc_algos.nes.evaluators import Evaluator, make_evaluator
from tsc_algos.nes.trainer import NESConfig, NESTrainer
from tsc_env.controllers.policies import write_schedule_additional
from tsc_env.evaluation import evaluate_plan, summarize
from tsc_env.plan import SignalPlan
from tsc_env.plan.schedule import PlanSchedule
from tsc_env.scenarios import Scenario, get_scenario
from tsc_env.util import atomic_write_text
from tsc_env.versions import run_environment


def _logger(out_dir: Path):
    from torchrl.record.loggers.csv import CSVLogger

    loggers = [CSVLogger("nes", log_dir=str(out_dir / "log"))]
    try:
        from torchrl.record.loggers.tensorboard import TensorboardLogger

        loggers.append(TensorboardLogger("nes", log_dir=str(out_dir / "log")))
    except (ImportError, ModuleNotFoundError):
        pass
    return loggers


def make_trainer(base_plan: SignalPlan, evaluator: Evaluator, config: NESConfig,
                 **kwargs) -> NESTrainer | CMAESTrainer:
    """The trainer of ``config.method``: :class:`NESTrainer` ('nes') or :class:`CMAESTrainer`
    ('cmaes'); ``kwargs`` are theirs (``out_dir``, ``on_generation``, ``record``; CMA-ES's
    ``window_s`` for time-of-day periods)."""
    if config.method == "nes":
        kwargs.pop("window_s", None)  # NES searches one plan: no periods
        return NESTrainer(base_plan, evaluator, config, **kwargs)
    return CMAESTrainer(base_plan, evaluator, config, **kwargs)


def _scalars(config: NESConfig) -> tuple[str, ...]:
    f = config.fitness
    return ("queries", f"mean_{f}", f"best_{f}", "theta_cycle_s",
            "grad_norm" if config.method == "nes" else "step_size")


def _sync_csv_log(scalars_dir: Path, history: list[dict], config: NESConfig) -> None:
    """Make the CSV log hold exactly the checkpointed generations, before logging resumes.

    A run killed between writing its checkpoint and logging that generation would otherwise
    lose the row; one killed after logging but before the checkpoint would log it twice when
    the generation is rerun. The rows are what TorchRL's ``CSVLogger`` writes (``step,value``).
    """
    for key in _scalars(config):
        path = scalars_dir / f"{key}.csv"
        if history or path.exists():
            atomic_write_text(path, "".join(f"{row['generation']},{float(row[key])}\n"
                                            for row in history))


def run_nes(scenario: str | Scenario, out_dir: str | Path, config: NESConfig, *,
            base_plan: SignalPlan | None = None, evaluator: str = "process",
            workers: int | None = None, ray_address: str | None = None,
            on_generation: Callable[[dict], None] | None = None, record: bool = True,
            base_name: str | None = None) -> dict:
    """Run (or resume) NES; write plan, figures, logs and a held-out summary. Returns it.

    The summary's ``current`` entry is the base plan's held-out evaluation, whatever the search
    started from; ``base_plan`` names it (``base_name``, e.g. ``webster``; default ``current``
    when no ``base_plan`` is given, else ``given``)."""
    scenario = get_scenario(scenario)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    base = base_plan or scenario.current_plan()
    if base_plan is not None:  # a plan of another network is refused before any query
        base_plan.check_compatible(scenario.current_plan(), "base plan")
    loggers: list = []  # created once the trainer has resumed (see _sync_csv_log)

    def log(row: dict) -> None:
        for lg in loggers:
            for key in _scalars(config):
                lg.log_scalar(key, row[key], step=row["generation"])
        if on_generation:
            on_generation(row)

    record = record and config.periods == 1  # a schedule's queries are not recorded
    record_root = None
    if record:  # every query's cycles and traces: the offline stage's batch data
        from tsc_algos.data.collect import dataset_spec_for
        from tsc_algos.data.dataset import OfflineDataset

        record_root = str(OfflineDataset.create(
            out / "dataset", dataset_spec_for(scenario),
            {"collection": "nes", "config": vars(config) | {"eval_seeds": list(
                config.eval_seeds)}}).root)
    ev = make_evaluator(evaluator, scenario, workers, ray_address, record_root=record_root)
    try:
        trainer = make_trainer(base, ev, config, out_dir=out, on_generation=log,
                               record=record, window_s=(scenario.begin_s, scenario.end_s))
        _sync_csv_log(out / "log" / "nes" / "scalars", trainer.state.history, config)
        loggers.extend(_logger(out))
        plan = trainer.run()
    finally:
        ev.close()
    plan.save(out / "plan.json")
    if isinstance(plan, PlanSchedule):
        write_schedule_additional(out / "plan.add.xml", scenario, plan)
    else:
        plan.write_sumo_additional(out / "plan.add.xml", align_to_s=scenario.begin_s)
    history = trainer.state.history
    plot_nes(history, config.fitness, out / "figures", base.n_greens[0])

    seeds = list(config.eval_seeds)
    summary = {"scenario": scenario.name, "config": vars(config) | {"eval_seeds": seeds},
               "base_plan": base_name or ("current" if base_plan is None else "given"),
               "queries": trainer.state.queries, "generations": trainer.state.generation,
               **_final(plan),
               "heldout_seeds": seeds, **run_environment()}
    for name, p in (("current", base), ("nes", plan)):
        summary[name] = summarize(evaluate_plan(scenario, p, seeds, workers=workers))
    cur = summary["current"]["waiting_time_s"]["mean"]
    summary["waiting_reduction"] = 1.0 - summary["nes"]["waiting_time_s"]["mean"] / cur
    atomic_write_text(out / "summary.json", json.dumps(summary, indent=2))
    return summary


def _final(plan: SignalPlan | PlanSchedule) -> dict:
    """The summary's description of the searched plan (a schedule: per period):
    ``final_cycle_s`` the shared cycle (None where the cycles differ, as in own-cycle mode) and
    ``final_cycles_s`` every intersection's cycle, seconds."""
    if isinstance(plan, PlanSchedule):
        return {"final_plan": [{"start_s": p.start_s, "greens": p.plan.greens,
                                "cycles_s": p.plan.cycles_s} for p in plan.periods],
                "final_cycle_s": None, "final_cycles_s": None}
    return {"final_plan": plan.greens, "final_cycle_s": plan.shared_cycle_s,
            "final_cycles_s": plan.cycles_s}


def _save(fig, path: Path) -> Path:
    import matplotlib.pyplot as plt

    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def plot_nes(history: list[dict], fitness: str, fig_dir: Path, n_first: int) -> list[Path]:
    """The paper's three NES figures from the run's history."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig_dir.mkdir(parents=True, exist_ok=True)
    q = np.array([r["queries"] for r in history])
    mean = np.array([r[f"mean_{fitness}"] for r in history])
    best = np.array([r[f"best_{fitness}"] for r in history])
    paths = []

    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot(q, mean, label="generation mean")
    ax.plot(q, best, label="generation best", alpha=0.7)
    ax.set_xlabel("simulator queries")
    ax.set_ylabel(f"{fitness} (lower is better)")
    ax.set_title("NES learning curve")
    ax.legend()
    paths.append(_save(fig, fig_dir / "waiting_vs_queries.png"))

    fig, ax = plt.subplots(figsize=(6, 4))
    mq = [(r["queries"], m["cycle_s"]) for r in history for m in r["members"]]
    ax.scatter(*zip(*mq), s=6, alpha=0.4, label="members")
    ax.plot(q, [r["theta_cycle_s"] for r in history], color="k", label="theta")
    ax.set_xlabel("simulator queries")
    ax.set_ylabel("cycle length (s)")
    ax.set_title("Cycle length during learning")
    ax.legend()
    paths.append(_save(fig, fig_dir / "cycle_vs_queries.png"))

    members = [m for r in history for m in r["members"]]
    greens = np.array([m["greens"][:n_first] for m in members])
    first_cycle = [m.get("cycles_s", [m["cycle_s"]])[0] for m in members]  # own: J1's own
    ratio = greens / np.array(first_cycle)[:, None]
    wait = np.array([m[fitness] for m in members])
    k = min(4, n_first)
    fig, axes = plt.subplots(1, k, figsize=(3.2 * k, 3.2), sharey=True)
    for i, ax in enumerate(np.atleast_1d(axes)):
        ax.scatter(ratio[:, i], wait, s=6, alpha=0.5)
        ax.set_xlabel(f"phase {i + 1} ratio (green / cycle)")
    np.atleast_1d(axes)[0].set_ylabel(fitness)
    fig.suptitle("Intersection 1: phase ratios against waiting time")
    paths.append(_save(fig, fig_dir / "phase_ratio_intersection1.png"))
    return paths
