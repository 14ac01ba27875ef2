"""CycleSignalEnv against real SUMO: API conformance, exact timing, no perturbation, bad input."""

from __future__ import annotations

import dataclasses
import subprocess
import xml.etree.ElementTree as ET

import numpy as np
import pettingzoo
import pytest
from pettingzoo.test import api_test, parallel_api_test

import tsc_env
from tsc_env import CycleSignalEnv, SumoError
from tsc_env.metrics import episode_metrics
from tsc_env.network import read_plan
from tsc_env.scenarios import FileScenario, get_scenario
from tsc_env.simulation import Simulation, sumo_binary


def run_constant(env: CycleSignalEnv, seed: int, greens=None):
    """One episode with a constant action (default: the base plan); returns (rewards, infos)."""
    env.reset(seed=seed)
    greens = greens or {a: env.base_plan[a].greens_s for a in env.possible_agents}
    rewards, last = [], None
    while env.agents:
        _, r, _, _, last = env.step({a: greens[a] for a in env.agents})
        rewards.append(r)
    return rewards, last


def plain_sumo_metrics(env: CycleSignalEnv, seed: int, tmp_path, additional=()):
    """The same net, routes, window and seed run by the plain ``sumo`` binary."""
    cfg = env.sumo_config(seed)
    cmd = [sumo_binary(), "-n", cfg.net_file, "-r", ",".join(cfg.route_files),
           "--begin", str(cfg.begin_s), "--end", str(cfg.end_s), "--step-length", "1",
           "--seed", str(seed), "--time-to-teleport", str(cfg.time_to_teleport_s),
           "--no-step-log", "true", "--tripinfo-output", str(tmp_path / "ti.xml"),
           "--tripinfo-output.write-unfinished", "true",
           "--tripinfo-output.write-undeparted", "true",
           "--statistic-output", str(tmp_path / "stats.xml"),
           "--device.emissions.probability", "1"]  # as the env runs (emission metrics)
    if additional:
        cmd += ["-a", ",".join(map(str, additional))]
    subprocess.run(cmd, check=True, capture_output=True)
    sc = env.scenario
    return episode_metrics(tmp_path / "ti.xml", sc.begin_s, sc.end_s, env.delta_s,
                           str(tmp_path / "stats.xml"))


def expected_greens(env: CycleSignalEnv, agent: str, action) -> np.ndarray:
    """What the env must execute for ``action`` (docs/env.md): clip to the action
    space's bounds, then project onto the shared cycle C."""
    space = env.action_space(agent)
    x = np.asarray(action, dtype=np.float64)
    return env.base_plan[agent].project(np.clip(x, space.low, space.high), env.cycle_s)


# -- PettingZoo conformance ------------------------------------------------------------------

def test_registry_ids():
    assert "tsc/Arterial5-v0" in tsc_env.ENV_IDS
    assert "tsc/Arterial5-v0" in pettingzoo.parallel_registry
    assert "tsc/Arterial5-v0" in pettingzoo.aec_registry


def test_parallel_api_through_registry():
    env = pettingzoo.make("parallel", "tsc/Arterial5-v0")
    try:
        assert env.possible_agents == ["J1", "J2", "J3", "J4", "J5"]
        assert [env.action_space(a).shape[0] for a in env.possible_agents] == [5, 3, 2, 2, 2]
        parallel_api_test(env, num_cycles=20)
    finally:
        env.close()


def test_aec_api_through_registry(short_arterial5):
    env = pettingzoo.make("aec", "tsc/Arterial5-v0", scenario=short_arterial5)
    try:
        api_test(env, num_cycles=10)
    finally:
        env.close()


# -- the env perturbs nothing -------------------------------------------------------------------

def test_current_plan_as_constant_action_equals_plain_sumo(tmp_path):
    """Same tripinfo metrics as plain ``sumo`` on the net's own programs (no plan file)."""
    env = CycleSignalEnv("arterial5", infos="full")
    _, info = run_constant(env, seed=3)
    plain = plain_sumo_metrics(env, 3, tmp_path)
    assert env.episode_metrics == plain
    assert info["J1"]["episode"] == plain.to_dict()
    assert plain.inserted > 1000


def test_exported_plan_reproduces_env_metrics(tmp_path):
    """A plan exported to an additional file and run by plain ``sumo -a`` gives the env's
    numbers."""
    current = read_plan(CycleSignalEnv("arterial5").files.net_file, min_green_s=10)
    theta = current.to_vector() * np.linspace(0.6, 1.2, current.to_vector().size)
    plan = current.with_vector(theta, cycle_s=120)
    env = CycleSignalEnv("arterial5", plan=plan)
    assert env.cycle_s == 120
    run_constant(env, seed=1)
    add = plan.write_sumo_additional(tmp_path / "plan.add.xml", align_to_s=env.scenario.begin_s)
    plain = plain_sumo_metrics(env, 1, tmp_path, additional=[add])
    assert env.episode_metrics == plain


def _offset(add_file, tls_id: str) -> int:
    root = ET.parse(add_file).getroot()
    return int(next(e for e in root.iter("tlLogic") if e.get("id") == tls_id).get("offset"))


def test_plan_whose_cycle_does_not_divide_begin_equals_plain_sumo(short_arterial5, tmp_path):
    """A 130-s plan: 63000 mod 130 = 80, so the exported programs carry a non-zero offset; the
    env running the plan as a constant action gives plain ``sumo -a``'s tripinfo metrics."""
    plan = short_arterial5.current_plan().project(130)
    env = CycleSignalEnv(short_arterial5, plan=plan, infos="full")
    assert env.cycle_s == 130 and short_arterial5.begin_s % 130 == 80
    _, info = run_constant(env, seed=2)
    add = plan.write_sumo_additional(tmp_path / "plan.add.xml",
                                     align_to_s=short_arterial5.begin_s)
    assert {_offset(add, a) for a in env.possible_agents} == {80}
    plain = plain_sumo_metrics(env, 2, tmp_path, additional=[add])
    assert env.episode_metrics == plain
    assert info["J1"]["episode"] == plain.to_dict()
    # the offset matters: the same plan aligned to time 0 is another run
    add0 = plan.write_sumo_additional(tmp_path / "plan0.add.xml", align_to_s=0)
    assert plain_sumo_metrics(env, 2, tmp_path, additional=[add0]) != plain
    env.close()


def test_grid_current_plan_equals_plain_sumo(tmp_path):
    """grid:2x2 (90-s cycle, begin 300 not a multiple of it) under its current plan as a constant
    action: today's plan keeps the net's own phase at begin (plan offset -300 mod 90 = 60, so the
    exported programs carry the net's own SUMO offset 0)."""
    sc = get_scenario("grid:2x2:duration=600")
    env = CycleSignalEnv(sc, infos="full")
    assert (sc.begin_s, sc.end_s, env.cycle_s) == (300, 900, 90)
    _, info = run_constant(env, seed=4)
    plan = sc.current_plan()
    assert {p.offset_s for p in plan} == {60}
    add = plan.write_sumo_additional(tmp_path / "plan.add.xml", align_to_s=sc.begin_s)
    assert {_offset(add, a) for a in env.possible_agents} == {0}
    plain = plain_sumo_metrics(env, 4, tmp_path, additional=[add])
    assert env.episode_metrics == plain
    assert next(iter(info.values()))["episode"] == plain.to_dict()
    assert plain.inserted > 100
    env.close()


def test_sumocfg_with_additional_files_equals_plain_sumo(user_model, tmp_path):
    """A user's .sumocfg with its own additional file (a vType overriding the default one, an
    induction loop and edgeData output), a 50-s warm-up (begin 50 is not a multiple of the
    cycle): the env's metrics are plain ``sumo``'s with the same files plus the exported plan."""
    net = ET.parse(user_model.parent / "grid.net.xml").getroot()
    lane = next(ln.get("id") for e in net.iter("edge") if e.get("function") != "internal"
                for ln in e.iter("lane"))
    d = tmp_path / "cfg"
    d.mkdir()
    (d / "extra.add.xml").write_text(
        '<additional>\n'
        '  <vType id="DEFAULT_VEHTYPE" accel="1.2" decel="3.5" maxSpeed="9" sigma="0.5"/>\n'
        f'  <inductionLoop id="loop0" lane="{lane}" pos="5" period="60" file="loop.xml"/>\n'
        '  <edgeData id="ed" period="120" file="edges.xml"/>\n'
        '</additional>\n')
    cfg = d / "model.sumocfg"
    cfg.write_text(
        '<configuration><input>'
        f'<net-file value="{user_model.parent / "grid.net.xml"}"/>'
        f'<route-files value="{user_model.parent / "grid.rou.xml"}"/>'
        '<additional-files value="extra.add.xml"/></input>'
        '<time><begin value="0"/><end value="600"/></time></configuration>')
    sc = FileScenario.from_sumocfg(cfg, warmup_s=50)
    assert sc.additional_files == (str(d / "extra.add.xml"),)
    env = CycleSignalEnv(sc)
    assert sc.begin_s == 50 and 50 % env.cycle_s != 0
    run_constant(env, seed=0)
    assert (d / "loop.xml").exists() and (d / "edges.xml").exists()  # SUMO loaded the file
    (d / "loop.xml").unlink()
    plan = sc.current_plan()  # the net's own phase at begin 50: plan offset -50 mod C
    assert {p.offset_s for p in plan} == {-50 % env.cycle_s}
    add = plan.write_sumo_additional(tmp_path / "plan.add.xml", align_to_s=50)
    assert {_offset(add, a) for a in env.possible_agents} == {0}
    plain = plain_sumo_metrics(env, 0, tmp_path, additional=[*sc.additional_files, add])
    assert env.episode_metrics == plain
    assert (d / "loop.xml").exists()
    # the vType counts: without the additional file the same plan gives other numbers
    bare = CycleSignalEnv(dataclasses.replace(sc, additional_files=()))
    run_constant(bare, seed=0)
    assert bare.episode_metrics != plain
    bare.close()
    env.close()


# -- the executed timing is the requested one -----------------------------------------------------

def test_timing_audit_second_by_second(short_arterial5, monkeypatch):
    """Record every light's state each simulated second; check greens, transitions and cycles."""
    states: dict[int, dict[str, str]] = {}
    original = Simulation.accumulate_edge_halting

    def recording(self, seconds, edge_ids, out):
        for _ in range(seconds):  # one second at a time, then the state in force during it
            original(self, 1, edge_ids, out)
            t = self.time_s - 1
            states[t] = {tl: self.signal_state(tl) for tl in env.possible_agents}

    monkeypatch.setattr(Simulation, "accumulate_edge_halting", recording)
    # in this process, where the recording wrapper runs (the child of backend='process' runs
    # the same Simulation code)
    env = CycleSignalEnv(short_arterial5, cycle_s=130, backend="libsumo")
    rng = np.random.default_rng(7)
    env.reset(seed=0)
    cycles = []
    while env.agents:
        actions = {a: rng.uniform(5, 80, env.action_space(a).shape) for a in env.agents}
        _, _, _, _, infos = env.step(actions)
        cycles.append((infos, actions))
    assert len(cycles) == 600 // 130
    for infos, actions in cycles:
        lengths = set()
        for agent, info in infos.items():
            prog = env.base_plan[agent].with_greens(info["greens"])
            expected = [ph.state for ph in prog.phases for _ in range(ph.duration_s)]
            t0 = info["time_s"]
            seen = [states[t][agent] for t in range(t0, t0 + info["cycle_s"])]
            assert seen == expected, f"{agent} cycle at {t0}"
            greens = np.asarray(info["greens"])
            np.testing.assert_array_equal(greens, expected_greens(env, agent, actions[agent]))
            assert np.all(greens >= env.action_space(agent).low)
            assert np.all(greens <= env.action_space(agent).high)
            lengths.add(int(greens.sum()) + prog.lost_time_s)
        assert lengths == {130}


def test_out_of_range_actions_are_clipped_and_projected(short_arterial5):
    env = CycleSignalEnv(short_arterial5)
    env.reset(seed=0)
    acts = {a: np.full(env.action_space(a).shape, 1e6) for a in env.agents}
    acts["J1"] = np.array([-50.0, 0.0, 3.0, 500.0, 20.0])
    _, _, _, _, infos = env.step(acts)
    for a, info in infos.items():
        prog = env.base_plan[a]
        g = info["greens"]
        assert g.sum() + prog.lost_time_s == env.cycle_s
        assert np.all(g >= prog.min_green_s) and np.all(g <= prog.max_green_s)
        assert np.all(g == np.round(g))
        np.testing.assert_array_equal(g, expected_greens(env, a, acts[a]))
    # by hand: J1 clipped to [10, 10, 10, 120, 20] (sum 170), projected onto 150 - 22 = 128 s by
    # the shift 32: [10, 10, 10, 88, 10]
    np.testing.assert_array_equal(infos["J1"]["greens"], [10, 10, 10, 88, 10])
    # 1e6 everywhere: clipped to 120 each, equal shares of the cycle's greens (136 s / 3 at J2,
    # 139 s / 2 at J3-J5), rounded keeping the sum
    assert sorted(infos["J2"]["greens"].tolist()) == [45, 45, 46]
    for a in ("J3", "J4", "J5"):
        assert sorted(infos[a]["greens"].tolist()) == [69, 70]
    env.close()


def test_executed_greens_are_the_projection_of_the_clipped_action(short_arterial5):
    """Every agent, every step, varied random actions (in range, far out of range, around the
    base plan): what ran is exactly ``base_plan[a].project(np.clip(x, lo, hi), C)``."""
    env = CycleSignalEnv(short_arterial5, cycle_s=130)
    rng = np.random.default_rng(20)
    env.reset(seed=1)
    for i, a in enumerate(env.possible_agents):
        env.action_space(a).seed(100 + i)  # the float32 samples are reproducible too
    executed, steps = set(), 0
    while env.agents:
        kind = steps % 3
        actions = {}
        for a in env.agents:
            n = env.specs[a].n_greens
            if kind == 0:    # within and beyond the bounds
                actions[a] = rng.uniform(-60.0, 200.0, n)
            elif kind == 1:  # near the base plan, fractional seconds
                actions[a] = np.asarray(env.base_plan[a].greens_s) + rng.normal(0.0, 6.0, n)
            else:            # float32 inside the action space
                actions[a] = env.action_space(a).sample()
        _, _, _, _, infos = env.step(actions)
        assert set(infos) == set(env.possible_agents)
        for a, info in infos.items():
            want = expected_greens(env, a, actions[a])
            np.testing.assert_array_equal(info["greens"], want, err_msg=f"{a} step {steps}")
            assert info["greens"].sum() + env.base_plan[a].lost_time_s == 130
            executed.add((a, tuple(info["greens"].tolist())))
        steps += 1
    assert steps == 600 // 130
    for a in env.possible_agents:  # the three kinds of action ran three different cycles
        assert len({g for b, g in executed if b == a}) >= 3, a
    env.close()


# -- rewards, traces, observations ---------------------------------------------------------------

def test_rewards_and_trace_are_consistent(short_arterial5):
    env = CycleSignalEnv(short_arterial5, record_trace=True, reward="local")
    obs0, _ = env.reset(seed=2)
    greens = {a: env.base_plan[a].greens_s for a in env.agents}
    _, rewards, _, _, infos = env.step(greens)
    ell = env.cycle_s / env.delta_s
    for a, info in infos.items():
        tr = info["trace"]
        k = -(-env.cycle_s // env.delta_s)
        assert tr["observation"].shape == (k, *env.observation_space(a).shape)
        np.testing.assert_array_equal(tr["observation"][0], obs0[a])
        assert tr["duration_s"].sum() == env.cycle_s
        assert rewards[a] == pytest.approx(info["reward_local"])
        assert info["reward_local"] == pytest.approx(tr["reward_local"].sum() / ell)
        assert info["reward_global"] == pytest.approx(tr["reward_global"].sum() / ell)
        assert info["reward_global"] <= info["reward_local"] <= 0
        # the first sampling steps are in green 1, transitions are marked -1
        assert tr["green"][0] == 0 and -1 in tr["green"]
        assert set(tr["green"]) <= {-1, *range(env.base_plan[a].n_greens)}
    env.close()


def test_junction_waiting_adds_internal_edges(short_arterial5):
    """Local rewards do not change; the global one adds vehicles halted inside junctions."""
    out = {}
    for flag in (False, True):
        env = CycleSignalEnv(short_arterial5, junction_waiting=flag)
        env.reset(seed=0)
        _, _, _, _, infos = env.step(good_actions(env))
        out[flag] = infos
        env.close()
    assert out[True]["J1"]["reward_global"] < out[False]["J1"]["reward_global"]
    for a in out[True]:
        assert out[True][a]["reward_local"] == out[False][a]["reward_local"]


def test_named_and_callable_observations(short_arterial5):
    env = CycleSignalEnv(short_arterial5, observation="queue")
    obs, _ = env.reset(seed=0)
    spec = env.specs["J3"]
    assert obs["J3"].shape == (len(spec.incoming_lanes) + spec.n_greens + 1,)
    assert env.observation_space("J3").contains(obs["J3"])
    env.close()

    def total_queue(reading, spec):
        return np.array([reading.queue.sum(), reading.time_fraction])

    env = CycleSignalEnv(short_arterial5, observation=total_queue)
    obs, _ = env.reset(seed=0)
    assert obs["J1"].shape == (2,) and env.observation_space("J1").shape == (2,)
    env.close()
    with pytest.raises(ValueError, match="observation='nope'"):
        CycleSignalEnv(short_arterial5, observation="nope")


# -- seeding -----------------------------------------------------------------------------------

def test_same_seed_same_numbers_other_seed_other_arrivals(short_arterial5):
    env = CycleSignalEnv(short_arterial5, infos="full")
    r1, i1 = run_constant(env, seed=5)
    r2, i2 = run_constant(env, seed=5)
    _, i3 = run_constant(env, seed=6)
    assert r1 == r2 and i1["J1"]["episode"] == i2["J1"]["episode"]
    assert i3["J1"]["episode"] != i1["J1"]["episode"]
    env.close()


# -- bad input: one test per case ----------------------------------------------------------------

@pytest.fixture()
def live_env(short_arterial5):
    env = CycleSignalEnv(short_arterial5)
    env.reset(seed=0)
    yield env
    env.close()


def good_actions(env):
    return {a: env.base_plan[a].greens_s for a in env.agents}


def assert_usable_after_reset(env):
    env.reset(seed=1)
    _, _, _, _, infos = env.step(good_actions(env))
    assert set(infos) == set(env.possible_agents)


def assert_nothing_applied(env, bad, match, exc=ValueError):
    t = env.time_s
    with pytest.raises(exc, match=match):
        env.step(bad)
    assert env.time_s == t
    # the same episode continues with a valid action, then reset also works
    env.step(good_actions(env))
    assert env.time_s == t + env.cycle_s
    assert_usable_after_reset(env)


def test_bad_action_wrong_shape(live_env):
    bad = good_actions(live_env) | {"J2": np.ones(5)}
    assert_nothing_applied(live_env, bad, r"agent 'J2': action has shape \(5,\); expected shape "
                                          r"\(3,\)")


def test_bad_action_nan(live_env):
    bad = good_actions(live_env) | {"J3": np.array([np.nan, 30.0])}
    assert_nothing_applied(live_env, bad, r"agent 'J3': .*NaN or inf; expected shape \(2,\)")


def test_bad_action_inf(live_env):
    bad = good_actions(live_env) | {"J4": np.array([20.0, np.inf])}
    assert_nothing_applied(live_env, bad, r"agent 'J4': .*NaN or inf.*within")


def test_bad_action_missing_agent(live_env):
    bad = good_actions(live_env)
    del bad["J5"]
    assert_nothing_applied(live_env, bad, r"missing \['J5'\]")


def test_bad_action_unknown_agent(live_env):
    bad = good_actions(live_env) | {"J9": np.ones(2)}
    assert_nothing_applied(live_env, bad, r"unknown \['J9'\]")


def test_bad_action_not_numeric(live_env):
    bad = good_actions(live_env) | {"J1": ["a", "b", "c", "d", "e"]}
    assert_nothing_applied(live_env, bad, r"agent 'J1': action .* is not numeric")


def test_step_before_reset(short_arterial5):
    env = CycleSignalEnv(short_arterial5)
    with pytest.raises(RuntimeError, match="before reset"):
        env.step({})
    assert_usable_after_reset(env)
    env.close()


def test_step_after_truncation(short_arterial5):
    env = CycleSignalEnv(short_arterial5, infos="full")
    _, last = run_constant(env, seed=0)
    assert "episode" in last["J1"]
    with pytest.raises(RuntimeError, match="episode is over"):
        env.step(good_actions(env) or {a: env.base_plan[a].greens_s for a in env.possible_agents})
    assert_usable_after_reset(env)
    env.close()


def test_infeasible_shared_cycle_is_refused(short_arterial5):
    with pytest.raises(ValueError, match=r"intersection 'J1': cycle 40 s is infeasible"):
        CycleSignalEnv(short_arterial5, cycle_s=40)


# -- the simulator ------------------------------------------------------------------------------

def test_second_live_libsumo_env_fails_loudly(short_arterial5):
    first = CycleSignalEnv(short_arterial5, backend="libsumo")
    first.reset(seed=0)
    second = CycleSignalEnv(short_arterial5, backend="libsumo")
    with pytest.raises(RuntimeError, match="one simulation per process"):
        second.reset(seed=0)
    first.step(good_actions(first))  # the first one is untouched
    first.close()
    second.reset(seed=0)
    second.close()


def test_traci_backend_gives_the_same_numbers(short_arterial5):
    a = CycleSignalEnv(short_arterial5, backend="libsumo", infos="full")
    ra, ia = run_constant(a, seed=4)
    a.close()
    b = CycleSignalEnv(short_arterial5, backend="traci", infos="full")
    rb, ib = run_constant(b, seed=4)
    b.close()
    assert ra == rb and ia["J1"]["episode"] == ib["J1"]["episode"]


def test_sumo_error_carries_sumos_message(short_arterial5, tmp_path):
    bad_routes = tmp_path / "bad.rou.xml"
    bad_routes.write_text('<routes><vehicle id="v" depart="63000" route="nowhere"/></routes>')
    env = CycleSignalEnv(short_arterial5)
    env.files = type(env.files)(env.files.net_file, (str(bad_routes),))
    with pytest.raises(SumoError, match="nowhere"):
        env.reset(seed=0)
    env.files = short_arterial5.files()
    assert_usable_after_reset(env)
    env.close()


def test_tripinfo_window_excludes_warmup(short_arterial5):
    env = CycleSignalEnv(short_arterial5)
    run_constant(env, seed=0)
    departs = [float(e.get("depart")) for e in ET.parse(env.sumo_config(0).tripinfo_file)
               .getroot().iter("tripinfo") if float(e.get("depart")) >= 0]
    in_window = sum(d >= short_arterial5.begin_s for d in departs)
    assert 0 < in_window < len(departs)
    assert env.episode_metrics.inserted == in_window
    env.close()
