"""Tiny NES runs against real SUMO: process pool, Ray (local), resume, dead workers, the CLI."""

from __future__ import annotations

import dataclasses
import functools
import json
import math
import os

import numpy as np
import pytest
from conftest import assert_run_environment

from tsc_algos.cli import main
from tsc_algos.nes import NESConfig, NESTrainer, ProcessPoolEvaluator, make_evaluator
from tsc_env.observations import DefaultObservation

TINY = NESConfig(budget=8, pairs=2, sigma=4.0, lr=20.0, seed=3, eval_seeds=(77,))


@pytest.fixture(scope="module")
def tiny_scenario(arterial5):
    """Two 150-s cycles after a 30-s warm-up: a query takes well under a second."""
    return dataclasses.replace(arterial5, end_s=arterial5.begin_s + 300, warmup_s=30)


def run(scenario, evaluator, config=TINY, out_dir=None, on_generation=None):
    trainer = NESTrainer(scenario.current_plan(), evaluator, config, out_dir=out_dir,
                         on_generation=on_generation)
    plan = trainer.run()
    return trainer, plan


def test_process_pool_and_sequential_give_the_same_run(tiny_scenario):
    pool = make_evaluator("process", tiny_scenario, workers=2)
    try:
        t_pool, plan_pool = run(tiny_scenario, pool)
    finally:
        pool.close()
    t_seq, plan_seq = run(tiny_scenario, make_evaluator("sequential", tiny_scenario))
    assert t_pool.state.queries == 8 and t_pool.state.generation == 2
    assert t_pool.state.history == t_seq.state.history
    assert plan_pool == plan_seq
    # the plan is the final theta's (rounded onto whole seconds and projected), one shared cycle
    assert plan_pool == t_pool.plan()
    assert plan_pool.shared_cycle_s == plan_pool["J3"].cycle_s
    assert {p.cycle_s for p in plan_pool} == {plan_pool.shared_cycle_s}
    # common random numbers: one SUMO seed per generation, a new one each generation
    seeds = [row["sumo_seed"] for row in t_pool.state.history]
    assert len(set(seeds)) == 2 and 77 not in seeds


@pytest.mark.requires("ray")
def test_ray_local_evaluator(tiny_scenario):
    import ray

    assert os.environ["RAY_USAGE_STATS_ENABLED"] == "0"  # set by conftest, inherited by workers
    ev = make_evaluator("ray", tiny_scenario, workers=2)
    try:
        trainer, _ = run(tiny_scenario, ev, dataclasses.replace(TINY, budget=4))
    finally:
        ev.close()
    assert not ray.is_initialized()
    seq, _ = run(tiny_scenario, make_evaluator("sequential", tiny_scenario),
                 dataclasses.replace(TINY, budget=4))
    assert trainer.state.history == seq.state.history


class Interrupt(Exception):
    pass


def test_resume_from_checkpoint_matches_uninterrupted_run(tiny_scenario, tmp_path):
    ev = make_evaluator("sequential", tiny_scenario)
    full, full_plan = run(tiny_scenario, ev)

    def stop_after_first(row):
        if row["generation"] == 0:
            raise Interrupt

    with pytest.raises(Interrupt):
        run(tiny_scenario, ev, out_dir=tmp_path, on_generation=stop_after_first)
    saved = json.loads((tmp_path / "checkpoint.json").read_text())
    assert saved["state"]["generation"] == 1 and saved["state"]["queries"] == 4
    resumed, resumed_plan = run(tiny_scenario, ev, out_dir=tmp_path)
    assert resumed.state.queries == 8
    assert resumed.state.history == full.state.history
    np.testing.assert_allclose(resumed.theta, full.theta)
    assert resumed_plan == full_plan
    with pytest.raises(ValueError, match=r"other settings \(\['sigma'\]\)"):
        NESTrainer(tiny_scenario.current_plan(), ev, dataclasses.replace(TINY, sigma=1.0),
                   out_dir=tmp_path)


def die_once(marker: str, reading, spec):
    """An observation that kills its worker process the first time it is called."""
    if not os.path.exists(marker):
        open(marker, "w").close()
        os._exit(13)
    return DefaultObservation()(reading, spec)


def test_dead_worker_is_replaced_and_its_query_retried(tiny_scenario, tmp_path):
    ev = ProcessPoolEvaluator(tiny_scenario, workers=2,
                              observation=functools.partial(die_once, str(tmp_path / "m")))
    try:
        plans = [tiny_scenario.current_plan()] * 3
        runs = ev.evaluate(plans, seed=5)
    finally:
        ev.close()
    assert ev.restarts >= 1
    # the same query three times: the same metrics (NES queries run without the emissions
    # device: NaN emission metrics, equal as "not measured")
    assert len(runs) == 3 and len({r.metrics for r in runs}) == 1
    assert math.isnan(runs[0].metrics.co2_g) and runs[0].metrics.waiting_time_s > 0


def test_cli_nes_writes_plan_figures_log_and_summary(tmp_path, capsys, short_arterial5_cfg):
    out = tmp_path / "nes"
    assert main(["nes", "--scenario", str(short_arterial5_cfg), "--budget", "4", "--pairs", "2",
                 "--eval-seeds", "5", "--workers", "2", "--out", str(out)]) == 0
    for name in ("plan.json", "plan.add.xml", "checkpoint.json", "summary.json",
                 "figures/waiting_vs_queries.png", "figures/cycle_vs_queries.png",
                 "figures/phase_ratio_intersection1.png"):
        assert (out / name).exists(), name
    assert list((out / "log").rglob("*.csv"))
    summary = json.loads((out / "summary.json").read_text())
    assert summary["queries"] == 4 and summary["heldout_seeds"] == [5]
    plan = json.loads((out / "plan.json").read_text())
    assert set(summary["final_cycles_s"]) == {i["tls_id"] for i in plan["intersections"]}
    assert set(summary["final_cycles_s"].values()) == {summary["final_cycle_s"]}  # shared
    assert_run_environment(summary)
    assert "% lower;" in capsys.readouterr().err


def test_cli_search_starts_from_websters_plan(tmp_path, capsys, short_arterial5_cfg):
    """``--plan webster``: the search's base plan (checkpoint) is Webster's calibrated plan, not
    today's; an unknown start is refused naming the choices, before any query."""
    from tsc_env.controllers.webster import webster_for_scenario
    from tsc_env.scenarios import get_scenario

    out = tmp_path / "nes"
    assert main(["nes", "--scenario", str(short_arterial5_cfg), "--plan", "webster", "--budget",
                 "4", "--pairs", "2", "--eval-seeds", "5", "--workers", "2", "--no-record",
                 "--out", str(out)]) == 0
    saved = json.loads((out / "checkpoint.json").read_text())["base_plan"]
    scenario = get_scenario(str(short_arterial5_cfg))
    webster = webster_for_scenario(scenario, seed=0)
    assert saved == json.loads(json.dumps(webster.to_dict()["intersections"]))
    assert saved != json.loads(json.dumps(scenario.current_plan().to_dict()["intersections"]))
    assert json.loads((out / "summary.json").read_text())["base_plan"] == "webster"
    capsys.readouterr()
    assert main(["nes", "--scenario", str(short_arterial5_cfg), "--plan", "nonsense", "--budget",
                 "4", "--pairs", "2", "--out", str(tmp_path / "bad")]) != 0
    assert "--plan 'nonsense'" in capsys.readouterr().err
    assert not (tmp_path / "bad").exists()


