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


def test_tsc_search_is_tsc_nes_with_cmaes_by_default():
    from tsc_algos.cli import build_parser
    from tsc_algos.config_cli import config_from_args

    search = build_parser(["search"]).parse_args(["search"])
    nes = build_parser(["nes"]).parse_args(["nes"])
    assert config_from_args(NESConfig, search).method == "cmaes"
    assert config_from_args(NESConfig, nes) == NESConfig()  # the paper's NES, unchanged
    assert search.out == "runs/search" and search.func is nes.func
    both = build_parser(["search"]).parse_args(["search", "--method", "nes", "--offsets"])
    with pytest.raises(ValueError, match="offsets"):
        config_from_args(NESConfig, both)
