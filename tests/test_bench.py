"""A user's own model (built here with netgenerate + randomTrips) through evaluate and bench;
baseline policies; third-party agents as module:callable."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import assert_run_environment

from tsc_algos.cli import main
from tsc_env import CycleSignalEnv
from tsc_env.controllers import MaxPressurePolicy, RandomPolicy, get_controller
from tsc_env.rollout import run_controller, run_plan
from tsc_env.scenarios import FileScenario, get_scenario


def test_sumocfg_scenario_runs_in_the_env(user_model):
    sc = get_scenario(str(user_model))
    assert isinstance(sc, FileScenario) and (sc.begin_s, sc.end_s) == (0, 600)
    env = CycleSignalEnv(sc, infos="full")
    env.reset(seed=0)
    assert {"A0", "A1", "B0", "B1"} <= set(env.possible_agents)
    while env.agents:
        _, _, _, _, infos = env.step({a: env.action_space(a).sample() for a in env.agents})
    assert next(iter(infos.values()))["episode"]["inserted"] > 50
    env.close()


def test_sumocfg_through_evaluate_and_bench(user_model, short_user_model, tmp_path, capsys):
    # evaluate gets the 600-s file cut to 300 s by the name's window key, bench the 300-s file:
    # the same episode
    windowed = f"{user_model}:end=300"
    user_model = short_user_model  # its first 300 s: the same checks, half the time
    assert main(["evaluate", "--scenario", windowed, "--seeds", "0", "--json"]) == 0
    ev = json.loads(capsys.readouterr().out)
    out = tmp_path / "bench"
    assert main(["bench", "--scenarios", str(user_model), "--controllers", "current", "random",
                 "max-pressure", "--seeds", "0", "1", "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    rows = {r["controller"]: r for r in summary["rows"]}
    assert set(rows) == {"current", "random", "max-pressure"}
    assert rows["current"]["seeds"] == [0, 1]
    assert_run_environment(summary)
    # bench's current plan on seed 0 is the same episode as evaluate's
    episodes = json.loads((out / "results.json").read_text())["episodes"]
    seed0 = episodes[f"{user_model}|current|0"]
    assert seed0["waiting_time_s"] == ev["runs"][0]["waiting_time_s"]
    for name in ("table.md", "table.csv", "waiting_time.png"):
        assert (out / name).exists()
    # resuming: nothing left to run, same table
    before = (out / "table.md").read_text()
    assert main(["bench", "--scenarios", str(user_model), "--controllers", "current", "random",
                 "max-pressure", "--seeds", "0", "1", "--out", str(out)]) == 0
    assert (out / "table.md").read_text() == before


def numpy_agent(env):
    """A third-party agent for the test: equal splits of the shared cycle."""
    def policy(obs):
        return {a: np.full(env.action_space(a).shape,
                           (env.cycle_s - env.base_plan[a].lost_time_s) / env.specs[a].n_greens)
                for a in obs}
    return policy


def test_third_party_agent_by_module_callable(short_arterial5):
    sys.path.insert(0, str(Path(__file__).parent))
    try:
        ctrl = get_controller("test_bench:numpy_agent")
        assert ctrl.name == "test_bench:numpy_agent"  # its policy is checked by what ran below
        # bench's episode of the agent (what a bench worker runs) really runs it: equal splits of
        # the 150-s cycle, not arterial5's current plan
        got = run_controller(short_arterial5, "test_bench:numpy_agent", 0).to_dict()
    finally:
        sys.path.remove(str(Path(__file__).parent))
    env = CycleSignalEnv(short_arterial5)
    policy = ctrl.make_policy(env)
    obs, _ = env.reset(seed=0)
    greens = {}
    while env.agents:
        obs, _, _, _, infos = env.step(policy(obs))
        for a, info in infos.items():
            greens.setdefault(a, set()).add(tuple(info["greens"].tolist()))
    # by hand: (150 - L) / n at every step, rounded keeping the sum: J1 128 / 5 = 25.6, J2 136 / 3,
    # J3-J5 139 / 2 (the current plan: J1 12/14/56/32/14, J2 66/18/52, J3-J5 80/59)
    assert {a: sorted(next(iter(g))) for a, g in greens.items() if len(g) == 1} == {
        "J1": [25, 25, 26, 26, 26], "J2": [45, 45, 46], "J3": [69, 70], "J4": [69, 70],
        "J5": [69, 70]}
    assert got == env.episode_metrics.to_dict()
    env.close()
    current = run_controller(short_arterial5, "current", 0).to_dict()
    assert got["waiting_time_s"] != current["waiting_time_s"] and got != current
    with pytest.raises(ValueError, match="cannot load 'nope'"):
        get_controller("tsc_env:nope")
    with pytest.raises(ValueError, match="unknown controller 'fancy'"):
        get_controller("fancy")


def test_max_pressure_gives_the_higher_pressure_phase_more_green(short_arterial5):
    env = CycleSignalEnv(short_arterial5, observation="pressure")
    policy = MaxPressurePolicy(env)
    n = env.specs["J3"].n_greens
    obs = np.zeros(env.observation_space("J3").shape, np.float32)
    obs[:n] = [30.0, 10.0]
    g = policy({"J3": obs})["J3"]
    assert g[0] > g[1]
    assert g.sum() + env.base_plan["J3"].lost_time_s == pytest.approx(env.cycle_s)
    obs[:n] = [5.0, 40.0]
    g2 = policy({"J3": obs})["J3"]
    assert g2[1] > g2[0]


def test_random_policy_is_seeded_and_in_bounds(short_arterial5):
    env = CycleSignalEnv(short_arterial5)
    p = RandomPolicy(env, seed=3)
    a1 = p({a: None for a in env.possible_agents})
    p.reset()
    a2 = p({a: None for a in env.possible_agents})
    for a in env.possible_agents:
        np.testing.assert_array_equal(a1[a], a2[a])
        assert env.action_space(a).contains(a1[a])


def test_run_episode_runs_a_plan_controller_around_its_own_plan(user_model, tmp_path):
    sc = get_scenario(str(user_model))
    plan = sc.current_plan()
    other = plan.project(plan.shared_cycle_s + 20 if plan.shared_cycle_s else 90)
    path = tmp_path / "plan.json"
    other.save(path)
    # no plan_json: the controller's own plan
    got = run_controller(str(user_model), f"plan:{path}", 0).to_dict()
    want = run_plan(sc, other, 0).metrics.to_dict()
    assert got["waiting_time_s"] == want["waiting_time_s"]
    assert got != run_controller(str(user_model), "current", 0).to_dict()


def test_bench_runs_the_scenario_object_it_is_given(short_arterial5, tmp_path):
    """A Scenario passed to the bench runs as it is (here: arterial5 cut to 600 s), not as the
    scenario its name resolves to (the whole 30 minutes); its rows carry that name."""
    from tsc_env.bench import run_bench
    from tsc_env.rollout import run_controller

    got = run_bench([short_arterial5], ["current"], [0], tmp_path / "b", workers=1)
    (row,) = got["rows"]
    assert row["scenario"] == "arterial5"
    want = run_controller(short_arterial5, "current", 0).metrics.to_dict()
    assert row["waiting_time_s"]["mean"] == pytest.approx(want["waiting_time_s"])
    full = run_controller("arterial5", "current", 0).metrics.to_dict()
    assert want["arrived"] < full["arrived"]
