"""Coordination: offsets in the plan, and the env's two cycle modes (shared, own).

Timing audits record every light's state second by second and rebuild, independently of the
env, which program each intersection runs when: the base plan with its offsets until the first
switch, then each action from its intersection's next cycle start on (section "Offsets and cycle
modes" of docs/env.md).
"""

from __future__ import annotations

import dataclasses
import json
import xml.etree.ElementTree as ET

import numpy as np
import pytest
from pettingzoo.test import parallel_api_test

from tests.conftest import plain_sumo
from tsc_env import CycleSignalEnv
from tsc_env.network import read_plan
from tsc_env.plan import PlanError, SignalPlan
from tsc_env.scenarios import get_scenario
from tsc_env.simulation import Simulation, sumo_home

OFFSETS = {"J1": 0, "J2": 37, "J3": 75, "J4": 112, "J5": 149}


@pytest.fixture(scope="module")
def current():
    return get_scenario("arterial5").current_plan()


def mixed_plan(current: SignalPlan) -> SignalPlan:
    """arterial5 with different cycles (110, 150, 131, 100, 90 s) and offsets."""
    greens = {"J1": (10, 10, 40, 18, 10), "J3": (70, 50), "J4": (45, 44), "J5": (40, 39)}
    plan = current.with_greens(greens)
    return plan.with_offsets({"J1": 0, "J2": 140, "J3": 7, "J4": 99, "J5": 45})


# -- the plan ------------------------------------------------------------------------------------

def test_offsets_are_validated_and_round_trip(current):
    plan = current.with_offsets(OFFSETS)
    assert plan.offsets_s == OFFSETS
    assert SignalPlan.from_json(plan.to_json()) == plan
    data = json.loads(plan.to_json())
    assert data["format"] == "tsc-plan/1"
    assert data["intersections"][1]["offset_s"] == 37
    assert "offset_s" not in data["intersections"][0]  # 0 is not written
    # a plan without offsets keeps exactly today's JSON and loads with offset 0
    assert all("offset_s" not in p for p in json.loads(current.to_json())["intersections"])
    assert SignalPlan.from_json(current.to_json()).offsets_s == dict.fromkeys(current.tls_ids, 0)
    for bad in (150, -1, 2.5, "7", True):
        data["intersections"][1]["offset_s"] = bad
        with pytest.raises(PlanError, match="'J2'"):
            SignalPlan.from_dict(data)
    with pytest.raises(PlanError, match=r"'J2'.*\[0, 150\)"):
        dataclasses.replace(current["J2"], offset_s=150)
    assert current["J2"].with_offset(-13).offset_s == 137  # with_offset reduces mod C


def test_greens_projection_and_vectors_keep_offsets(current):
    plan = current.with_offsets(OFFSETS)
    assert plan.project(150).offsets_s == OFFSETS
    assert plan.with_vector(plan.to_vector(), 150).offsets_s == OFFSETS
    shorter = plan.project(120)  # reduced modulo the new cycle
    assert shorter.offsets_s == {a: o % 120 for a, o in OFFSETS.items()}
    assert plan.with_greens({"J3": (60, 59)}).offsets_s["J3"] == 75


def test_sumo_offset_is_align_plus_offset_mod_cycle(current):
    plan = mixed_plan(current)
    root = ET.fromstring(plan.to_sumo_additional(align_to_s=63000))
    for tl in root.iter("tlLogic"):
        p = plan[tl.get("id")]
        assert int(tl.get("offset")) == (63000 + p.offset_s) % p.cycle_s


def rotated_net(tmp_path, net_file: str, tls: str, offset: int, rotate: int) -> str:
    """The net with ``tls``'s program rotated to start ``rotate`` phases later (so that it
    starts with a transition) and SUMO offset ``offset``."""
    tree = ET.parse(net_file)
    tl = next(t for t in tree.getroot().iter("tlLogic") if t.get("id") == tls)
    phases = tl.findall("phase")
    for ph in phases:
        tl.remove(ph)
    for ph in phases[rotate:] + phases[:rotate]:
        tl.append(ph)
    tl.set("offset", str(offset))
    out = tmp_path / "rotated.net.xml"
    tree.write(out)
    return str(out)


def test_net_offsets_and_rotation_are_read_as_the_net_runs_them(tmp_path, current):
    """J2's program rotated to start with its last transition (the 2-s all-red), SUMO offset
    20: green 1 starts at t = 20 + 2 = 22 (mod 150); counted from begin = 63010, 12."""
    sc = get_scenario("arterial5")
    net = rotated_net(tmp_path, sc.files().net_file, "J2", 20, -1)
    plan = read_plan(net, align_to_s=sc.begin_s, min_green_s=10)
    p = plan["J2"]
    assert p.phases == current["J2"].phases  # rotated back to start at green 1
    assert p.offset_s == 22 and sc.begin_s % 150 == 0
    assert read_plan(net, align_to_s=63010, min_green_s=10)["J2"].offset_s == 12
    assert read_plan(net, min_green_s=10)["J2"].offset_s == 22  # align_to_s = 0


def test_rotated_net_with_offset_identity(tmp_path):
    """A net whose program starts with a transition and has an offset: the env's current plan as
    a constant action gives plain SUMO's metrics on that net."""
    sc = get_scenario("arterial5")
    net = rotated_net(tmp_path, sc.files().net_file, "J2", 20, -1)
    short = dataclasses.replace(sc, end_s=sc.begin_s + 600, warmup_s=60,
                                _files=dataclasses.replace(sc.files(), net_file=net))
    short = _FixedFiles(**{f.name: getattr(short, f.name)
                           for f in dataclasses.fields(short) if f.init})
    env = CycleSignalEnv(short)
    assert env.base_plan["J2"].offset_s == 22
    run_constant(env, seed=2)
    assert env.episode_metrics == plain_sumo(env, 2, tmp_path)


@dataclasses.dataclass(frozen=True)
class _FixedFiles(type(get_scenario("arterial5"))):
    """arterial5's scenario with other files (``_files``)."""

    def files(self):
        return self._files


# -- helpers -------------------------------------------------------------------------------------

def run_constant(env: CycleSignalEnv, seed: int, greens=None):
    env.reset(seed=seed)
    greens = greens or {a: env.base_plan[a].greens_s for a in env.possible_agents}
    infos = None
    while env.agents:
        _, _, _, _, infos = env.step({a: greens[a] for a in env.agents})
    return infos


def record_states(monkeypatch, agents_of) -> dict[int, dict[str, str]]:
    """Every light's state during each second simulated inside a step."""
    states: dict[int, dict[str, str]] = {}
    original = Simulation.accumulate_edge_halting

    def recording(self, seconds, edge_ids, out):
        for _ in range(seconds):
            original(self, 1, edge_ids, out)
            t = self.time_s - 1
            states[t] = {tl: self.signal_state(tl) for tl in agents_of()}

    monkeypatch.setattr(Simulation, "accumulate_edge_halting", recording)
    return states


def state_at(segments, t: int) -> tuple[str, int]:
    """(state, phase index) at second ``t`` of the program in force: the last segment started
    at or before ``t`` (the first one, the base plan, covers everything before)."""
    start, prog = next((sg for sg in reversed(segments) if sg[0] <= t), segments[0])
    pos = (t - start) % prog.cycle_s
    k = int(np.searchsorted(np.cumsum([p.duration_s for p in prog.phases]), pos, side="right"))
    return prog.phases[k].state, k


def audit(env: CycleSignalEnv, states, steps) -> None:
    """Rebuild each intersection's schedule from the base plan, its offset and the executed
    greens, independently of the env, and compare it with the recorded states."""
    begin, T = env.scenario.begin_s, env.decision_s
    for a in env.possible_agents:
        base = env.base_plan[a]
        segments = [(begin + base.offset_s, base)]
        running = segments[0]
        for info in (s[a] for s in steps):
            t0 = info["time_s"]
            prog = base.with_greens(info["greens"])
            assert info["cycle_s"] == (env.cycle_s if env.cycle_mode == "shared"
                                       else prog.cycle_s)
            # its next own cycle start at or after the boundary
            expected = t0 + (running[0] - t0) % running[1].cycle_s
            assert info["switch_s"] == expected, (a, t0)
            if expected < t0 + T:
                running = (expected, prog)
                segments.append(running)
            seen = [states[t][a] for t in range(t0, t0 + T)]
            assert seen == [state_at(segments, t)[0] for t in range(t0, t0 + T)], (a, t0)
            if "trace" in info:
                tr = info["trace"]
                assert tr["phase_index"].tolist() == [state_at(segments, int(t))[1]
                                                      for t in tr["time_s"]]
                g1 = base.green_indices
                assert tr["green"].tolist() == [g1.index(k) if k in g1 else -1
                                                for k in tr["phase_index"]]


# -- timing audits -------------------------------------------------------------------------------

def test_shared_mode_with_offsets_timing_audit(monkeypatch, current):
    sc = get_scenario("arterial5")
    short = dataclasses.replace(sc, end_s=sc.begin_s + 600, warmup_s=60)
    env = CycleSignalEnv(short, plan=current.with_offsets(OFFSETS), record_trace=True,
                         backend="libsumo")  # in this process, where the recording runs
    states = record_states(monkeypatch, lambda: env.possible_agents)
    assert env.cycle_mode == "shared" and env.decision_s == env.cycle_s == 150
    rng = np.random.default_rng(3)
    env.reset(seed=0)
    steps = []
    while env.agents:
        _, _, _, _, infos = env.step({a: rng.uniform(5, 80, env.action_space(a).shape)
                                      for a in env.agents})
        steps.append(infos)
    assert len(steps) == 4
    for infos in steps:
        for a, info in infos.items():  # one switch per interval, at begin + offset + k C
            assert info["time_s"] <= info["switch_s"] < info["time_s"] + 150
            assert (info["switch_s"] - sc.begin_s) % 150 == OFFSETS[a]
            assert int(np.sum(info["greens"])) + env.base_plan[a].lost_time_s == 150
    audit(env, states, steps)
    env.close()


def test_own_mode_timing_audit(monkeypatch, current):
    """Own cycles, offsets and a decision interval shorter than some cycles: actions that
    have not started by the next boundary are replaced; shorter cycles repeat."""
    sc = get_scenario("arterial5")
    short = dataclasses.replace(sc, end_s=sc.begin_s + 600, warmup_s=60)
    env = CycleSignalEnv(short, plan=mixed_plan(current), cycle="own", decision_s=100,
                         record_trace=True, backend="libsumo")  # where the recording runs
    states = record_states(monkeypatch, lambda: env.possible_agents)
    assert env.cycle_mode == "own" and env.cycle_s is None and env.n_cycles == 6
    rng = np.random.default_rng(5)
    env.reset(seed=1)
    steps = []
    while env.agents:
        _, _, _, _, infos = env.step({a: rng.uniform(0, 90, env.action_space(a).shape)
                                      for a in env.agents})
        steps.append(infos)
        for info in infos.values():
            assert len(info["trace"]["time_s"]) == 20  # [t, t + T) in 5-s sampling steps
            assert info["reward_global"] == pytest.approx(
                info["trace"]["reward_global"].sum() / (100 / 5))
    started = [info["switch_s"] < info["time_s"] + 100 for s in steps for info in s.values()]
    assert any(started) and not all(started)  # both cases happen
    audit(env, states, steps)
    env.close()


# -- exported plans run by plain SUMO ------------------------------------------------------------

@pytest.mark.parametrize("mode", ["shared", "own"])
def test_exported_plan_with_offsets_reproduces_env_metrics(mode, tmp_path, current):
    sc = get_scenario("arterial5")
    short = dataclasses.replace(sc, end_s=sc.begin_s + 900, warmup_s=120)
    plan = current.with_offsets(OFFSETS) if mode == "shared" else mixed_plan(current)
    env = CycleSignalEnv(short, plan=plan)
    assert env.cycle_mode == mode and env.base_plan == plan
    run_constant(env, seed=4)
    add = plan.write_sumo_additional(tmp_path / "plan.add.xml", align_to_s=sc.begin_s)
    assert env.episode_metrics == plain_sumo(env, 4, tmp_path, additional=[add])
    env.close()


# -- modes: arguments, API -----------------------------------------------------------------------

def test_mode_arguments(current):
    sc = get_scenario("arterial5")
    assert CycleSignalEnv(sc).cycle_mode == "shared"  # one cycle: shared
    env = CycleSignalEnv(sc, plan=mixed_plan(current))
    assert env.cycle_mode == "own" and env.decision_s == 150  # auto: the longest base cycle
    assert CycleSignalEnv(sc, plan=mixed_plan(current), cycle_s=120).cycle_mode == "shared"
    forced = CycleSignalEnv(sc, plan=mixed_plan(current), cycle="shared")
    assert forced.cycle_s == 150 and forced.base_plan.shared_cycle_s == 150
    with pytest.raises(ValueError, match="cycle='own'"):
        CycleSignalEnv(sc, cycle="own", cycle_s=120)
    with pytest.raises(ValueError, match="decision_s"):
        CycleSignalEnv(sc, cycle="shared", decision_s=100)
    with pytest.raises(ValueError, match="decision_s"):
        CycleSignalEnv(sc, cycle="own", decision_s=0)
    with pytest.raises(ValueError, match="'own'"):
        CycleSignalEnv(sc, cycle="bogus")


def test_own_mode_actions_are_clipped_and_rounded(current):
    sc = get_scenario("arterial5")
    env = CycleSignalEnv(dataclasses.replace(sc, end_s=sc.begin_s + 300, warmup_s=0),
                         cycle="own")
    env.reset(seed=0)
    acts = {a: np.full(env.action_space(a).shape, 1e6) for a in env.agents}
    acts["J1"] = np.array([-50.0, 12.4, 12.6, 500.0, 20.0])
    _, _, _, _, infos = env.step(acts)
    assert infos["J1"]["greens"].tolist() == [10, 12, 13, 120, 20]
    assert infos["J1"]["cycle_s"] == 10 + 12 + 13 + 120 + 20 + current["J1"].lost_time_s
    with pytest.raises(ValueError, match=r"agent 'J2': action has shape \(2,\); expected shape "
                                         r"\(3,\)"):
        env.step({**acts, "J2": np.zeros(2)})
    env.close()


@pytest.mark.parametrize("name,cycle", [("arterial5", "shared"), ("arterial5", "own"),
                                        ("ingolstadt7", "auto"), ("ingolstadt7", "shared")])
def test_parallel_api(name, cycle):
    sumo_home()
    if name != "arterial5":
        pytest.importorskip("sumo_rl")
    sc = get_scenario(name)
    sc = dataclasses.replace(sc, end_s=sc.begin_s + 600)
    env = CycleSignalEnv(sc, cycle=cycle)
    try:
        assert env.cycle_mode == ("own" if (name, cycle) == ("ingolstadt7", "auto") else cycle)
        parallel_api_test(env, num_cycles=10)
    finally:
        env.close()


def test_first_decision_is_at_the_earliest_cycle_start():
    """grid:2x2's default plan starts its 90-s cycles 60 s after begin 300 (the net's own phase
    at begin): the first decision is there, so actions start when they are given, not a cycle
    later; with offsets 0 (arterial5) it is begin itself."""
    sc = get_scenario("grid:2x2:duration=600")
    env = CycleSignalEnv(sc)
    try:
        assert {p.offset_s for p in env.base_plan} == {60}
        assert env.first_decision_s == sc.begin_s + 60 and env.n_cycles == (600 - 60) // 90
        _, infos = env.reset(seed=0)
        assert {i["time_s"] for i in infos.values()} == {sc.begin_s + 60}
        _, _, _, _, infos = env.step({a: env.action_space(a).low for a in env.agents})
        assert {i["switch_s"] - i["time_s"] for i in infos.values()} == {0}
    finally:
        env.close()
    art = CycleSignalEnv("arterial5")
    assert art.first_decision_s == art.scenario.begin_s
    art.close()
