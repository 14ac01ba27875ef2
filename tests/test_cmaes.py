"""CMA-ES plan search against real SUMO: pycma's own loop, resume, offsets, the run's outputs."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from tsc_algos.nes import NESConfig, NESTrainer, PlanGeometry, integer_members, make_evaluator
from tsc_algos.nes.cmaes import CMAESTrainer
from tsc_algos.nes.run import make_trainer, run_nes

pytest.importorskip("cma")

# arterial5 has 14 greens: pycma's population is 4 + 3 ln 14 -> 11 members per generation
CMA = NESConfig(method="cmaes", budget=22, sigma=3.0, seed=3, eval_seeds=(77,))


@pytest.fixture(scope="module")
def tiny_scenario(arterial5):
    """Two 150-s cycles after a 30-s warm-up: a query takes well under a second."""
    return dataclasses.replace(arterial5, end_s=arterial5.begin_s + 300, warmup_s=30)


@pytest.fixture(scope="module")
def pool(tiny_scenario):
    ev = make_evaluator("process", tiny_scenario, workers=2)
    yield ev
    ev.close()


@pytest.fixture(scope="module")
def full_run(tiny_scenario, pool):
    np.random.seed(12345)
    outer = np.random.get_state()
    trainer = CMAESTrainer(tiny_scenario.current_plan(), pool, CMA)
    plan = trainer.run()
    after = np.random.get_state()
    return trainer, plan, outer, after


def test_it_is_pycmas_own_loop_on_the_shared_cycle(tiny_scenario, pool, full_run):
    import cma

    trainer, plan, outer, after = full_run
    # what benchmarks/plan_search.py has always run: pycma straight, fitness = waiting time
    base = tiny_scenario.current_plan()
    geom = PlanGeometry.from_plan(base)
    es = cma.CMAEvolutionStrategy(base.to_vector(), 2 * CMA.sigma, {
        "seed": CMA.seed + 1, "verbose": -9,
        "bounds": [geom.lower.tolist(), geom.upper.tolist()]})
    for gen in range(2):
        xs = es.ask()
        plans = [base.with_vector(integer_members(geom, [geom.feasible_point(x)])[0])
                 for x in xs]
        row = trainer.state.history[gen]
        assert row["asked"] == [np.asarray(x, float).tolist() for x in xs]
        assert [m["greens"] for m in row["members"]] == [p.to_vector().tolist() for p in plans]
        assert row["sumo_seed"] == 2_000_000 * (CMA.seed + 1) + gen
        # the same plans on the same seed give the same runs (the evaluators' tests): tell
        # pycma what the trainer measured, checked here on the generation's first member
        if gen == 0:
            first = pool.evaluate(plans[:1], row["sumo_seed"])[0].metrics.waiting_time_s
            assert first == row["members"][0]["waiting_time_s"]
        es.tell(xs, [m["waiting_time_s"] for m in row["members"]])
    expected = base.with_vector(integer_members(geom, [geom.feasible_point(
        es.result.xfavorite)])[0])
    assert plan == expected
    assert trainer.state.queries == 22 and trainer.state.generation == 2
    # every member ran one shared whole-second cycle; one SUMO seed per generation
    for row in trainer.state.history:
        assert all(m["cycle_s"] == round(m["cycle_s"]) for m in row["members"])
    assert {p.cycle_s for p in plan} == {plan.shared_cycle_s}
    seeds = [row["sumo_seed"] for row in trainer.state.history]
    assert len(set(seeds)) == 2 and 77 not in seeds
    # the search drew from its own copy of NumPy's global generator, not the caller's
    assert outer[0] == after[0] and np.array_equal(outer[1], after[1])
    assert outer[2:] == after[2:]


def test_a_resumed_search_is_the_uninterrupted_one(tiny_scenario, pool, full_run, tmp_path):
    trainer, plan, _, _ = full_run
    base = tiny_scenario.current_plan()
    first = CMAESTrainer(base, pool, dataclasses.replace(CMA, budget=11), out_dir=tmp_path)
    first.run()
    assert first.state.generation == 1
    np.random.seed(999)  # the caller's generator must not matter
    resumed = CMAESTrainer(base, pool, CMA, out_dir=tmp_path)
    assert resumed.state.generation == 1
    assert resumed.run() == plan
    assert resumed.state.history == trainer.state.history
    # another setting is refused, naming it
    with pytest.raises(ValueError, match="sigma"):
        CMAESTrainer(base, pool, dataclasses.replace(CMA, sigma=2.0), out_dir=tmp_path)
    # a checkpoint that no longer replays is refused, not silently continued
    ck = json.loads((tmp_path / "checkpoint.json").read_text())
    ck["state"]["history"][0]["asked"][0][0] += 1.0
    (tmp_path / "checkpoint.json").write_text(json.dumps(ck))
    with pytest.raises(ValueError, match="does not replay"):
        CMAESTrainer(base, pool, CMA, out_dir=tmp_path)


def test_offsets_are_searched_and_written_for_plain_sumo(tiny_scenario, tmp_path):
    cfg = dataclasses.replace(CMA, budget=12, offsets=True)  # 18 dims: 12 members
    summary = run_nes(tiny_scenario, tmp_path, cfg, workers=2)
    ck = json.loads((tmp_path / "checkpoint.json").read_text())
    members = ck["state"]["history"][0]["members"]
    offsets = np.array([m["offsets_s"] for m in members])
    assert offsets.shape == (12, 4)  # J2..J5: J1's offset is the reference
    assert len({tuple(o) for o in offsets}) == 12
    cycles = np.array([m["cycle_s"] for m in members])
    assert np.all(offsets >= 0) and np.all(offsets < cycles[:, None])
    plan = json.loads((tmp_path / "plan.json").read_text())
    assert any(p.get("offset_s", 0) for p in plan["intersections"])
    xml = (tmp_path / "plan.add.xml").read_text()
    assert xml.count("offset=") == 5
    assert summary["config"]["method"] == "cmaes"
    assert (tmp_path / "log" / "nes" / "scalars" / "step_size.csv").exists()
    assert (tmp_path / "dataset").exists()


def test_own_cycles_keep_each_green_in_bounds_and_let_cycles_differ(tiny_scenario, pool):
    base = tiny_scenario.current_plan()
    cfg = dataclasses.replace(CMA, budget=11, cycle="own", sigma=6.0)
    trainer = CMAESTrainer(base, pool, cfg)
    row = trainer.generation()
    lo, hi = base.bounds_vector()
    cycles = np.array([m["cycles_s"] for m in row["members"]])
    assert any(len(set(c)) > 1 for c in cycles)  # intersections no longer share one cycle
    for m, x in zip(row["members"], row["asked"]):
        g = np.array(m["greens"])
        assert np.all((lo <= g) & (g <= hi)) and np.array_equal(g, np.clip(np.rint(x), lo, hi))
    # the shared default on a shared-cycle base plan ('auto')
    assert CMAESTrainer(base, pool, CMA).shared


def test_methods_and_their_options_are_checked():
    with pytest.raises(ValueError, match="method"):
        NESConfig(method="pso")
    with pytest.raises(ValueError, match="offsets"):
        NESConfig(offsets=True)  # the paper's NES searches greens only
    with pytest.raises(ValueError, match="cycle='own'"):
        NESConfig(cycle="own")
    with pytest.raises(ValueError, match="cycle="):
        NESConfig(method="cmaes", cycle="mixed")
    with pytest.raises(ValueError, match="offset_sigma_s"):
        NESConfig(method="cmaes", offsets=True, offset_sigma_s=0.0)


def test_make_trainer_picks_the_method(tiny_scenario):
    ev = make_evaluator("sequential", tiny_scenario)
    base = tiny_scenario.current_plan()
    assert isinstance(make_trainer(base, ev, CMA), CMAESTrainer)
    assert isinstance(make_trainer(base, ev, NESConfig()), NESTrainer)
    with pytest.raises(ValueError, match="method"):
        NESTrainer(base, ev, CMA)


def test_tsc_search_is_tsc_nes_with_cmaes_and_only_its_options():
    from tsc_algos.cli import NES_ONLY, build_parser
    from tsc_algos.config_cli import config_from_args

    search = build_parser(["search"]).parse_args(["search"])
    nes = build_parser(["nes"]).parse_args(["nes"])
    assert config_from_args(NESConfig, search).method == "cmaes"
    assert config_from_args(NESConfig, nes) == NESConfig()  # the paper's NES, unchanged
    assert search.out == "runs/search" and search.func is nes.func
    both = build_parser(["nes"]).parse_args(["nes", "--method", "nes", "--offsets"])
    with pytest.raises(ValueError, match="offsets"):
        config_from_args(NESConfig, both)
    for name in NES_ONLY:  # what CMA-ES does not read is not offered
        assert (not hasattr(search, name) or name == "method") and hasattr(nes, name)
        with pytest.raises(SystemExit):
            build_parser(["search"]).parse_args(["search", "--" + name.replace("_", "-"), "1"])


def test_a_schedule_search_warms_up_on_one_plan_then_splits_the_periods(tiny_scenario, pool,
                                                                        tmp_path):
    """Time-of-day search in two stages: 11 members of one plan for both periods (14 greens),
    then 13 of every period's own greens (28) from the first stage's mean and step sizes."""
    import cma

    from tsc_env.plan.schedule import PlanSchedule

    base = tiny_scenario.current_plan()
    window = (tiny_scenario.begin_s, tiny_scenario.end_s)
    cfg = dataclasses.replace(CMA, budget=24, periods=2, period_warmup=0.5)
    trainer = CMAESTrainer(base, pool, cfg, out_dir=tmp_path / "a", window_s=window)
    sched = trainer.run()
    one, two = trainer.state.history
    assert (one["stage"], len(one["asked"]), len(one["asked"][0])) == (1, 11, 14)
    assert (two["stage"], len(two["asked"]), len(two["asked"][0])) == (2, 13, 28)
    for m in one["members"]:  # stage 1: the same greens in both periods
        assert m["greens"][:14] == m["greens"][14:]
    assert any(m["greens"][:14] != m["greens"][14:] for m in two["members"])
    # the hand-off, rebuilt with pycma alone: stage 1 told its fitness, stage 2 from its mean
    geom = PlanGeometry.from_plan(base)
    es1 = cma.CMAEvolutionStrategy(base.to_vector(), 2 * cfg.sigma, {
        "seed": cfg.seed + 1, "verbose": -9,
        "bounds": [geom.lower.tolist(), geom.upper.tolist()]})
    assert [np.asarray(x, float).tolist() for x in es1.ask()] == one["asked"]
    es1.tell([np.asarray(x) for x in one["asked"]], [m["waiting_time_s"] for m in one["members"]])
    mean, scale = es1.result.xfavorite, es1.result.stds / es1.sigma
    es2 = cma.CMAEvolutionStrategy(np.tile(mean, 2), es1.sigma, {
        "seed": cfg.seed + 2, "verbose": -9, "CMA_stds": np.tile(scale, 2).tolist(),
        "bounds": [np.tile(geom.lower, 2).tolist(), np.tile(geom.upper, 2).tolist()]})
    assert [np.asarray(x, float).tolist() for x in es2.ask()] == two["asked"]
    assert isinstance(sched, PlanSchedule) and len(sched) == 2
    assert trainer.state.queries == 24
    # resumed after stage 1 (the checkpoint cut there): the same second stage, the same plan
    ck = json.loads((tmp_path / "a" / "checkpoint.json").read_text())
    ck["state"].update(history=ck["state"]["history"][:1], generation=1, queries=11)
    (tmp_path / "b").mkdir()
    (tmp_path / "b" / "checkpoint.json").write_text(json.dumps(ck))
    resumed = CMAESTrainer(base, pool, cfg, out_dir=tmp_path / "b", window_s=window)
    assert resumed.stage == 1 and resumed.state.generation == 1
    assert resumed.run() == sched
    assert resumed.state.history == trainer.state.history
    # too small a budget for both stages is refused, naming the setting
    with pytest.raises(ValueError, match="period_warmup"):
        CMAESTrainer(base, pool, dataclasses.replace(cfg, budget=20), window_s=window)
    with pytest.raises(ValueError, match="period_warmup"):
        NESConfig(method="cmaes", periods=2, period_warmup=1.0)


def test_checkpoints_from_before_the_warmup_field_resume_as_they_ran(tiny_scenario, tmp_path):
    from dataclasses import asdict

    from tsc_algos.nes.trainer import checked_resume_config, write_checkpoint

    base = tiny_scenario.current_plan()
    path = tmp_path / "checkpoint.json"
    for cfg, ok in ((CMA, True), (dataclasses.replace(CMA, periods=3), False),
                    (dataclasses.replace(CMA, periods=3, period_warmup=0.0), True)):
        old = dataclasses.replace(cfg, period_warmup=0.0)  # as the field's absence reads
        state = {"theta": [0.0] * 14, "generation": 0, "queries": 0, "history": []}
        write_checkpoint(path, old, state, base)
        data = json.loads(path.read_text())
        del data["config"]["period_warmup"]  # a checkpoint written before the field existed
        path.write_text(json.dumps(data))
        assert "period_warmup" in asdict(cfg)
        if ok:  # one plan: the field does not apply; a schedule that ran joint resumes so
            checked_resume_config(path, cfg, base, 14)
        else:  # a schedule search that ran joint is not continued as a two-stage one
            with pytest.raises(ValueError, match="period_warmup"):
                checked_resume_config(path, cfg, base, 14)
