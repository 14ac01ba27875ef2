"""Time-of-day schedules: the model, the env running one, and plain SUMO running its WAUT export.

The judge is plain ``sumo -a schedule.add.xml`` (SUMO switching programs by ``<WAUT>``) giving
the env's tripinfo metrics exactly, with cycles that change between periods and offsets.
"""

from __future__ import annotations

import dataclasses
import json
import xml.etree.ElementTree as ET

import pytest

from tests.conftest import plain_sumo
from tsc_env import CycleSignalEnv
from tsc_env.controllers.policies import ScheduledPlanPolicy, schedule_env_kwargs
from tsc_env.plan import PlanError
from tsc_env.plan.schedule import Period, PlanSchedule, load_plan_or_schedule
from tsc_env.rollout import run_episode, run_plan
from tsc_env.scenarios import get_scenario


@pytest.fixture(scope="module")
def short():
    sc = get_scenario("arterial5")
    return dataclasses.replace(sc, end_s=sc.begin_s + 900, warmup_s=120)


@pytest.fixture(scope="module")
def current():
    return get_scenario("arterial5").current_plan()


def three_periods(current, begin):
    """Period 0 the current plan with offsets; period 1 a longer J1 and shorter J3 cycle;
    period 2 other splits on every intersection."""
    p0 = current.with_offsets({"J2": 20, "J3": 45, "J4": 70, "J5": 100})
    p1 = current.with_greens({"J1": (20, 14, 56, 32, 14), "J3": (60, 45)})
    p2 = current.with_greens({"J1": (12, 20, 50, 32, 14), "J2": (60, 24, 52),
                              "J4": (90, 49), "J5": (70, 69)})
    return PlanSchedule((Period(begin, p0), Period(begin + 250, p1), Period(begin + 560, p2)))


def test_schedule_model_round_trips_and_validates(current):
    sched = three_periods(current, 1000)
    assert PlanSchedule.from_json(sched.to_json()) == sched
    assert isinstance(load_plan_or_schedule(sched.to_json()), PlanSchedule)
    assert load_plan_or_schedule(current.to_json()) == current
    assert [sched.period_index(t) for t in (0, 1000, 1249, 1250, 1559, 1560, 10**6)] == \
        [0, 0, 0, 1, 1, 2, 2]
    assert sched.to_vector().size == 3 * sum(current.n_greens)
    with pytest.raises(PlanError, match="increase strictly"):
        PlanSchedule((Period(10, current), Period(10, current)))
    with pytest.raises(PlanError, match="start_s"):
        PlanSchedule((Period(1.5, current),))
    other = get_scenario("grid:2x2").current_plan()
    with pytest.raises(PlanError, match="period 1 plan"):
        PlanSchedule((Period(0, current), Period(10, other)))
    with pytest.raises(PlanError, match="n_periods"):
        PlanSchedule.equal_periods(current, 0, 100, 0)
    eq = PlanSchedule.equal_periods(current, 62700, 64800, 3)
    assert eq.starts_s == (62700, 63400, 64100)


def test_env_runs_the_schedule_and_sumo_runs_its_waut_export(short, current, tmp_path):
    sched = three_periods(current, short.begin_s)
    env = CycleSignalEnv(short, **schedule_env_kwargs(sched))
    steps = []
    run_episode(env, ScheduledPlanPolicy(sched, env), seed=3, on_step=lambda tr: steps.append(
        tr.infos))
    # what the env switched when, read from its infos: each step's handed greens and when they
    # start (the last step's pending plan starts before the window's end too)
    seen = {a: [] for a in env.possible_agents}
    running = {a: sched.first_plan[a].greens_s for a in env.possible_agents}
    for m, infos in enumerate(steps):
        for a, info in infos.items():
            greens = tuple(int(g) for g in info["greens"])
            until = info["time_s"] + env.decision_s if m + 1 < len(steps) else short.end_s
            if info["switch_s"] < until and greens != running[a]:
                seen[a].append((info["switch_s"], greens))
                running[a] = greens
    switches = sched.switch_times(env.decision_times_s, env.decision_s, short.begin_s,
                                  short.end_s)
    assert seen == {a: [(s, sched.periods[k].plan[a].greens_s) for s, k in sw]
                    for a, sw in switches.items()}
    assert [len(switches[a]) for a in env.possible_agents] == [2, 1, 2, 1, 1]  # J1, J3 twice
    add = sched.write_sumo_additional(tmp_path / "schedule.add.xml", env.decision_times_s,
                                      env.decision_s, short.begin_s, short.end_s)
    root = ET.parse(add).getroot()
    assert {w.get("id") for w in root.iter("WAUT")} == {f"tod-{a}" for a in switches
                                                        if switches[a]}
    assert env.episode_metrics == plain_sumo(env, 3, tmp_path, [add])
    env.close()


def test_one_period_schedule_is_the_plan(short, current):
    """Own mode with one shared cycle and one period is the shared-mode plan, bit for bit."""
    sched = PlanSchedule((Period(short.begin_s, current),))
    assert run_plan(short, sched, 5).metrics == run_plan(short, current, 5).metrics


def test_schedule_env_arguments_cannot_be_overridden(short, current):
    sched = PlanSchedule((Period(short.begin_s, current),))
    with pytest.raises(ValueError, match="cycle"):
        run_plan(short, sched, 0, cycle="shared")


def test_switch_times_follow_cycle_starts(current):
    """Pure arithmetic: a period handed at a boundary starts at the next cycle start."""
    p1 = current.with_greens({"J1": (22, 14, 56, 32, 14), "J2": (60, 24, 52)})  # J1: 160 s
    sched = PlanSchedule((Period(0, current.with_offsets({"J1": 30})), Period(200, p1)))
    times = list(range(0, 1500, 150))
    sw = sched.switch_times(times, 150, 0, 1500)
    # J1's cycles start at 30 + 150 k; boundary 300 is the first at or after 200 -> 330
    assert sw["J1"] == [(330, 1)]
    assert sw["J2"] == [(300, 1)]  # offset 0: the boundary itself
    assert sw["J3"] == []  # its greens do not change
    late = PlanSchedule((Period(0, current.with_offsets({"J1": 30})), Period(1340, p1)))
    # handed at the last boundary (1350), started after it, before the end: it still runs
    assert late.switch_times(times, 150, 0, 1500)["J1"] == [(1380, 1)]
    assert late.switch_times(times, 150, 0, 1380)["J1"] == []  # the window ends first


def test_cmaes_searches_a_schedule_and_writes_it_for_sumo_and_tsc_bench(short, tmp_path):
    from tsc_algos.nes import NESConfig
    from tsc_algos.nes.run import run_nes
    from tsc_env.rollout import run_controller

    pytest.importorskip("cma")
    tiny = dataclasses.replace(short, end_s=short.begin_s + 600, warmup_s=30)
    cfg = NESConfig(method="cmaes", periods=2, budget=13, sigma=6.0, seed=1, eval_seeds=(7,),
                    period_warmup=0.0)  # every period apart from the first query
    summary = run_nes(tiny, tmp_path, cfg, workers=2)  # 28 dims: one generation of 13
    sched = PlanSchedule.load(tmp_path / "plan.json")
    assert sched.starts_s == (tiny.begin_s, tiny.begin_s + 300)
    assert sched.periods[0].plan != sched.periods[1].plan  # one set of greens per period
    assert not (tmp_path / "dataset").exists()  # a schedule's queries are not recorded
    assert [p["start_s"] for p in summary["final_plan"]] == list(sched.starts_s)
    ck = json.loads((tmp_path / "checkpoint.json").read_text())
    assert len(ck["state"]["history"][0]["members"][0]["greens"]) == 28
    xml = (tmp_path / "plan.add.xml").read_text()
    assert "<WAUT" in xml and 'programID="tod0"' in xml
    # tsc bench runs the schedule file as a controller: the env's schedule run
    # (the summary's held-out number came from run_plan with the schedule, on the same seed)
    via_bench = run_controller(tiny, f"plan:{tmp_path / 'plan.json'}", 7)
    assert summary["nes"]["waiting_time_s"]["mean"] == via_bench.metrics.waiting_time_s
    assert summary["nes"]["delay_s"]["mean"] == via_bench.metrics.delay_s
    with pytest.raises(ValueError, match="periods"):
        NESConfig(periods=2)  # the paper's NES searches one plan
    with pytest.raises(ValueError, match="periods"):
        NESConfig(method="cmaes", periods=0)


def test_tsc_evaluate_takes_a_schedule_file(capsys, tmp_path, short_arterial5_cfg):
    from tsc_algos.cli import main

    sc = get_scenario(str(short_arterial5_cfg))
    cur = sc.current_plan()
    sched = PlanSchedule((Period(sc.begin_s, cur), Period(
        sc.begin_s + 300, cur.with_greens({"J3": (60, 45), "J4": (90, 49)}))))
    path = sched.save(tmp_path / "schedule.json")
    assert main(["evaluate", "--scenario", str(short_arterial5_cfg), "--plan", str(path),
                 "--seeds", "2", "--workers", "1", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["runs"][0]["waiting_time_s"] == run_plan(sc, sched, 2).metrics.waiting_time_s
    assert out["runs"][0]["waiting_time_s"] != run_plan(sc, cur, 2).metrics.waiting_time_s
