"""TorchRL's PettingZooWrapper drives the env across episode boundaries (resets, done flags)."""

from __future__ import annotations

import dataclasses

import torch
from torchrl.envs.libs.pettingzoo import PettingZooWrapper
from torchrl.envs.utils import MarlGroupMapType

from tsc_env import CycleSignalEnv


def test_rollout_across_episode_boundaries(arterial5):
    sc = dataclasses.replace(arterial5, end_s=arterial5.begin_s + 450, warmup_s=30)  # 3 cycles
    env = PettingZooWrapper(env=CycleSignalEnv(sc, infos="numeric"),
                            group_map=MarlGroupMapType.ONE_GROUP_PER_AGENT, seed=0)
    try:
        td = env.rollout(7, break_when_any_done=False)
    finally:
        env.close()
    done = td["next", "done"].squeeze(-1)
    assert done.tolist() == [False, False, True, False, False, True, False]
    for agent in ("J1", "J5"):
        trunc = td["next", agent, "truncated"].reshape(-1)
        term = td["next", agent, "terminated"].reshape(-1)
        assert trunc.tolist() == done.tolist() and not term.any()
        start = td["next", agent, "info", "time_s"].reshape(-1)
        # each executed cycle starts one cycle later; after a done step, at begin again (reset)
        assert start.tolist() == [sc.begin_s + 150 * k for k in (0, 1, 2, 0, 1, 2, 0)]
        greens = td["next", agent, "info", "greens"]
        cycle = td["next", agent, "info", "cycle_s"]
        assert torch.all(cycle == 150) and greens.shape[-1] == env.action_spec[agent,
                                                                               "action"].shape[-1]
