"""SUMO's own plan tools as baselines (``cycle-adaptation``): the plan read back from
tlsCycleAdaptation's and tlsCoordinator's files runs in the env exactly as plain ``sumo`` runs
those files, and the reading itself (offsets, bounds, mismatched programs) by hand."""

from __future__ import annotations

import dataclasses

import pytest

from tests.conftest import plain_sumo
from tsc_env import CycleSignalEnv
from tsc_env.controllers.registry import get_controller
from tsc_env.controllers.sumo_tools import (
    cycle_adaptation_plan,
    plan_from_tl_logics,
    read_tl_logics,
    run_tools,
)
from tsc_env.plan import Phase
from tsc_env.scenarios import get_scenario


def run_constant(env: CycleSignalEnv, seed: int) -> None:
    env.reset(seed=seed)
    greens = {a: env.base_plan[a].greens_s for a in env.possible_agents}
    while env.agents:
        env.step({a: greens[a] for a in env.agents})


@pytest.fixture(scope="module")
def short_grid():
    """A 2x2 grid (one 3-s yellow everywhere, so the tools' plan is theirs exactly), 600 s."""
    sc = get_scenario("grid:2x2")
    return dataclasses.replace(sc, end_s=sc.begin_s + 600, warmup_s=60)


@pytest.mark.parametrize("mode", ["own", "coordinated"])
def test_the_tools_plan_runs_as_plain_sumo_runs_the_tools_files(short_grid, tmp_path, mode):
    files = run_tools(short_grid, mode, tmp_path / "tools")
    plan = cycle_adaptation_plan(short_grid, mode)
    base = short_grid.current_plan()
    assert plan.tls_ids == base.tls_ids and plan != base
    if mode == "coordinated":
        assert len(set(plan.offsets_s.values())) > 1  # the coordinator's offsets, kept
    env = CycleSignalEnv(short_grid, plan=plan, cycle="own")
    run_constant(env, seed=3)
    assert env.episode_metrics == plain_sumo(env, 3, tmp_path, additional=files)
    env.close()


def test_reading_the_tools_logic_by_hand(arterial5, tmp_path):
    base = arterial5.current_plan()
    j1 = base["J1"]
    durations = [ph.duration_s + (2 if k in j1.green_indices else 0)
                 for k, ph in enumerate(j1.phases)]
    durations[j1.green_indices[0]] = 2  # below J1's minimum green: the bound widens to hold it
    told = list(durations)
    assert 1 not in j1.green_indices
    told[1] += 1  # the tool's yellow: the program's is kept
    phases = "".join(f'<phase duration="{d}" state="{ph.state}"/>'
                     for d, ph in zip(told, j1.phases))
    path = tmp_path / "t.add.xml"
    path.write_text(f'<additional><tlLogic id="J1" programID="a" offset="-5">{phases}'
                    '</tlLogic><tlLogic id="J2" programID="a" offset="12.4"/></additional>')
    logics = read_tl_logics(path)
    assert logics["J2"] == (12, [])
    plan = plan_from_tl_logics(base, {"J1": logics["J1"]}, align_to_s=63000)
    got = plan["J1"]
    assert [ph.duration_s for ph in got.phases] == durations
    assert got.min_green_s[0] == 2 and got.min_green_s[1:] == j1.min_green_s[1:]
    # SUMO starts phase 0 at t = offset (mod C): (-5 - 63000) mod C from the plan's begin
    assert got.offset_s == (-5 - 63000) % got.cycle_s
    assert plan["J2"] == base["J2"]  # a light the tools left out keeps its program
    wrong = {"J1": (0, [Phase(j1.phases[0].state, 10)])}
    with pytest.raises(ValueError, match="light 'J1': the tool's phases"):
        plan_from_tl_logics(base, wrong, 63000)


def test_the_controller_spec():
    assert get_controller("cycle-adaptation:coordinated").name == "cycle-adaptation:coordinated"
    with pytest.raises(ValueError, match="cycle-adaptation:own"):
        get_controller("cycle-adaptation:own")
