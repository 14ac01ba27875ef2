"""The offline stage on a map with mixed cycles (cologne8: 72- and 90-s intersections), which the
env runs in its own-cycle mode (``cycle="own"``: each intersection's cycle is its greens plus its
lost time, and the greens are only clipped and rounded, never projected onto a cycle).

- a zero-sum bounded policy (``centered``, ``exact``) keeps every intersection on its base
  cycle there too: its greens are rounded keeping their sum, so no intersection's cycle (and
  with it its offset against the others) drifts by a rounding or a clip-back;
- the exploration episodes' zero-sum noise keeps each intersection's cycle in own mode, as its
  docstring promises.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import torch

from tests.conftest import untrained_bounded_actors
from tsc_env import CycleSignalEnv
from tsc_env.scenarios import get_scenario


@pytest.fixture(scope="module")
def short_cologne8():
    """cologne8 with a 600-s window (about seven 90-s decisions) and no warm-up."""
    sc = get_scenario("cologne8")
    return dataclasses.replace(sc, end_s=sc.begin_s + 600, warmup_s=0)


@pytest.mark.parametrize("projection", ["centered", "exact"])
def test_zero_sum_policy_keeps_every_base_cycle_in_own_mode(short_cologne8, tmp_path,
                                                             projection):
    from tsc_algos.maddpg.modules import BoundedActors
    from tsc_algos.maddpg.policy import export_policy
    from tsc_env.rollout import controller_env

    env = CycleSignalEnv(short_cologne8)
    actors, spec = untrained_bounded_actors(env, seed=3, delta_s=10.0)
    base_plan = env.base_plan
    env.close()
    assert len(set(base_plan.cycles_s.values())) > 1  # mixed cycles: own mode
    P = spec.max_greens
    lo = torch.zeros(len(spec.agents), P)
    hi = torch.zeros(len(spec.agents), P)
    for j, a in enumerate(spec.agents):
        n = base_plan[a].n_greens
        lo[j, :n] = torch.as_tensor(base_plan[a].min_green_s, dtype=torch.float32)
        hi[j, :n] = torch.as_tensor(base_plan[a].max_green_s, dtype=torch.float32)
    zero_sum = BoundedActors(spec.obs_dims, spec.n_greens, actors.obs_norm, actors.base, 10.0,
                             projection=projection, min_greens=lo, max_greens=hi)
    zero_sum.load_state_dict(actors.state_dict(), strict=False)
    path = export_policy(zero_sum, base_plan, spec, tmp_path / f"{projection}.pt")
    env, policy = controller_env(short_cologne8, f"policy:{path}")
    moved = False
    try:
        assert env.cycle_mode == "own"
        obs, _ = env.reset(seed=0)
        while env.agents:
            obs, _, _, _, infos = env.step(policy(obs))
            for a in env.possible_agents:
                prog, ran = base_plan[a], np.asarray(infos[a]["greens"])
                assert infos[a]["cycle_s"] == prog.cycle_s, (a, ran, prog.greens_s)
                assert np.all(ran >= prog.min_green_s) and np.all(ran <= prog.max_green_s)
                moved |= bool(np.any(ran != np.asarray(prog.greens_s)))
    finally:
        env.close()
    assert moved  # the policy does act (untrained, its greens differ from the plan's)


def test_exploration_noise_keeps_every_cycle_in_own_mode(short_cologne8, tmp_path):
    from tsc_algos.data import OfflineDataset, explore

    plan = short_cologne8.current_plan()
    ds = explore(str(tmp_path / "explore"), short_cologne8, plan, 1, 3.0, workers=1)
    tr, _ = OfflineDataset.open(ds.root).load()
    act, real = tr["agents", "action"], tr["agents", "phase_mask"]
    sums = (act * real).sum(-1)                                                     # [T, N]
    want = torch.tensor([float(sum(plan[a].greens_s)) for a in ds.spec.agents])
    assert bool((act != tr["agents", "base_action"]).any())  # the noise moved greens
    torch.testing.assert_close(sums, want.expand_as(sums))
