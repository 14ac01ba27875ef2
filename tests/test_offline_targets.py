"""The offline stage's targets and loss terms on hand-made tensors, expected values by hand:
Q-bar at the recorded phase-start states, each agent's own SRC+TV target, the actor's term and
the time discount."""

from __future__ import annotations

import pytest
import torch
from conftest import paper_config
from tensordict import TensorDict
from torch import nn

from tsc_algos.data.transforms import (
    SurrogateRewardClipping,
    phase_start_steps,
    truncated_value_regression_targets,
    truncated_value_targets,
)
from tsc_algos.maddpg import BoundedActors, CentralCritics, Normalizer, OfflineMADDPGLoss

N, P, D = 3, 2, 4
N_GREENS = [2, 2, 1]
BASE = torch.tensor([[30.0, 20.0], [25.0, 25.0], [40.0, 0.0]])


class StateId(nn.Module):
    """A stand-in Q-bar that returns the first entry of the state it is given: which state the
    loss evaluated Q-bar at, readable from the result."""

    def forward(self, obs, action, agent, phase):
        return obs[..., 0, 0]


def tv_loss(**kwargs):
    torch.manual_seed(0)
    norm = Normalizer(torch.zeros(N, D), torch.ones(N, D))
    actors = BoundedActors([D] * N, N_GREENS, norm, BASE, 5.0, hidden=(8,))
    critics = CentralCritics(N, D, P, norm, 120.0, hidden=(8,))
    return OfflineMADDPGLoss(actors, critics, reward_scale=2.0, truncated_values=StateId(),
                             lost_time_after_green=torch.tensor([[5.0, 5.0], [5.0, 5.0],
                                                                 [10.0, 0.0]]),
                             phase_weights=torch.tensor([[0.5, 0.5], [0.25, 0.75],
                                                         [1.0, 0.0]]),
                             base_cycle_s=torch.tensor([60.0, 60.0, 50.0]), **kwargs)


def tv_batch(B=2):
    # cycle-start state id 7 + b; phase-start state of (agent j, phase p) id 100 j + 10 p + b
    obs = torch.zeros(B, N, D)
    obs[:, 0, 0] = 7 + torch.arange(B).float()
    ps = torch.zeros(B, N, P, N, D)
    for b in range(B):
        for j in range(N):
            for p in range(P):
                ps[b, j, p, 0, 0] = 100 * j + 10 * p + b
    # the actions' own cycles (greens + lost time): 70, 60 and 50 s
    act = torch.tensor([[[45.0, 15.0], [20.0, 30.0], [40.0, 0.0]]]).expand(B, N, P).clone()
    return TensorDict({"agents": TensorDict({"observation": obs, "action": act,
                                             "phase_start_observation": ps},
                                            batch_size=[B, N]),
                       "cycle_s": torch.full((B, 1), 80.0)}, batch_size=[B])


def test_qbar_is_evaluated_at_the_phase_start_states():
    got = tv_loss().cycle_reward(tv_batch())
    # r_j = scale * sum_p w_jp * (100 j + 10 p + b), w the base shares
    want = 2.0 * torch.tensor([[0.5 * 0 + 0.5 * 10, 0.25 * 100 + 0.75 * 110, 200.0],
                               [0.5 * 1 + 0.5 * 11, 0.25 * 101 + 0.75 * 111, 201.0]])
    torch.testing.assert_close(got, want)


def one_cycle():
    """A cycle of four 5-s sampling steps, two agents, green by step: agent 0 [0, 0, 1, 1],
    agent 1 [0, 1, 1, 1]; and a cycle of three steps where neither reaches its green 1 (agent
    0's -1 is a transition step, so phase 0)."""
    green = torch.tensor([[0, 0], [0, 1], [1, 1], [1, 1],
                          [0, 0], [-1, 0], [0, 0]])
    K = green.shape[0]
    obs = torch.arange(K * 2 * 1).reshape(K, 2, 1).float()
    steps = TensorDict({
        "agents": TensorDict({"green": green, "observation": obs,
                              "reward": torch.tensor([[-1.0, -10], [-3, -20], [-5, -30],
                                                      [-7, -40], [0, 0], [0, 0], [0, 0]])},
                             batch_size=[K, 2]),
        "reward": torch.tensor([-100.0, -200, -300, -400, 0, 0, 0]),
        "duration_s": torch.full((K,), 5.0)}, batch_size=[K])
    tr = TensorDict({"trace": TensorDict({"start": torch.tensor([0, 4]),
                                          "length": torch.tensor([4, 3])}, batch_size=[2])},
                    batch_size=[2])
    return tr, steps


def test_phase_start_steps_by_hand():
    tr, st = one_cycle()
    got = phase_start_steps(tr, st, [2, 2])
    # cycle 0: agent 0 phase 1 starts at step 2, agent 1's at step 1
    # cycle 1 (rows 4..6): agent 0's phase 1 never starts (the -1 is phase 0's transition) and
    # agent 1 stays in phase 0: both take the trace's last step, row 6
    assert got.tolist() == [[[0, 2], [0, 1]], [[4, 6], [4, 6]]]
    # padded phases take the first step
    assert phase_start_steps(tr, st, [2, 1]).tolist() == [[[0, 2], [0, 0]], [[4, 6], [4, 4]]]


def test_each_agent_gets_its_own_src_tv_target():
    tr, st = one_cycle()
    rows = truncated_value_targets(tr[:1], st, [2, 2])
    src = SurrogateRewardClipping(torch.tensor([-3.0, -25.0]), alpha=0.5)
    got = truncated_value_regression_targets(rows, src)
    # step 0: agent 0's phase 0 = steps 0-1 (local -2, global -150), agent 1's = step 0 only
    #   (local -10, global -100): 0.5 (-150) + 0.5 min(-2, -3) and 0.5 (-100) + 0.5 min(-10, -25)
    # step 1: agent 0 (-3, -200); agent 1 phase 1 = steps 1-3 (-30, -300)
    # step 2: agent 0 phase 1 = steps 2-3 (-6, -350); agent 1 (-35, -350)
    # step 3: (-7, -400) and (-40, -400)
    want = torch.tensor([[-75 - 1.5, -50 - 12.5], [-100 - 1.5, -150 - 15],
                         [-175 - 3, -175 - 17.5], [-200 - 3.5, -200 - 20]])
    torch.testing.assert_close(got, want)
    # without SRC: each agent's global mean over its own segment
    torch.testing.assert_close(truncated_value_regression_targets(rows),
                               torch.tensor([[-150.0, -100], [-200, -300], [-350, -350],
                                             [-400, -400]]))


def near_data():
    """Three episodes (two cycles each), two agents of two greens; base plan [[30, 20], [25, 25]].
    Episode 0 stays at the base, episode 1 moves one green by 4 s in one cycle, episode 2 by 8 s."""
    a = BASE[:2].expand(6, 2, 2).clone()
    a[3, 1, 0] += 4.0
    a[4, 0, 1] -= 8.0
    rewards = torch.tensor([[-1.0, -10], [-2, -20], [-3, -30], [-4, -40], [-50, -500],
                            [-60, -600]])
    return TensorDict({"agents": TensorDict({"action": a, "phase_mask": torch.ones(6, 2, 2)},
                                            batch_size=[6, 2]),
                       "next": TensorDict({"agents": TensorDict({"reward": rewards[..., None]},
                                                                batch_size=[6, 2])},
                                          batch_size=[6]),
                       "episode": torch.tensor([0, 0, 1, 1, 2, 2])}, batch_size=[6])


def constant_actor_loss(**kwargs):
    """A loss whose bounded actors output fixed greens (delta = 5 s): tanh outputs
    [0.6, -0.2] -> d = 2.5 * [0.4, -0.4] = [1, -1] for agent 0, [0.2, -0.2] -> [0.5, -0.5] for
    agent 1, agent 2 has one green (d = 0)."""
    torch.manual_seed(0)
    norm = Normalizer(torch.zeros(N, D), torch.ones(N, D))
    actors = BoundedActors([D] * N, N_GREENS, norm, BASE, 5.0, hidden=(8,))
    with torch.no_grad():
        for net, t in zip(actors.nets, [[0.6, -0.2], [0.2, -0.2], [0.3]]):
            net[-1].weight.zero_()
            net[-1].bias.copy_(torch.atanh(torch.tensor(t)))
    critics = CentralCritics(N, D, P, norm, 120.0, hidden=(16,))
    return OfflineMADDPGLoss(actors, critics, gamma=0.9, reward_scale=10.0, **kwargs)


def small_batch(B=4, offset=2.0):
    g = torch.Generator().manual_seed(3)
    act = BASE.expand(B, N, P).clone() + offset
    act[..., 2, 1] = 0.0
    return TensorDict({
        "agents": TensorDict({"observation": torch.randn(B, N, D, generator=g), "action": act},
                             batch_size=[B, N]),
        "next": TensorDict({"agents": TensorDict({
            "observation": torch.randn(B, N, D, generator=g),
            "reward": -torch.rand(B, N, 1, generator=g)}, batch_size=[B, N]),
            "done": torch.zeros(B, 1, dtype=torch.bool)}, batch_size=[B]),
        "cycle_s": torch.full((B, 1), 100.0)}, batch_size=[B])


def test_constant_actors_by_hand():
    loss = constant_actor_loss()
    a = loss.actions(torch.zeros(1, N, D))[0]
    torch.testing.assert_close(a, torch.tensor([[31.0, 19.0], [25.5, 24.5], [40.0, 0.0]]))


def test_actor_term_is_minus_each_agents_q_of_its_own_deviation():
    loss = constant_actor_loss()
    td = small_batch(offset=2.0)
    out = loss(td)
    obs, act = td["agents", "observation"], td["agents", "action"]
    mine = loss.actions(obs)
    q = []
    with loss.value_network_params.to_module(loss.value_network):
        for i in range(N):  # agent i's greens from its actor, the others' from the data
            a_i = act.clone()
            a_i[:, i] = mine[:, i]
            q.append(loss.value_network(obs, a_i)[:, i])
    torch.testing.assert_close(out["loss_actor"], -torch.stack(q, -1).mean())
    assert sorted(k for k in out.keys() if k.startswith("loss_")) == ["loss_actor", "loss_value"]  # noqa: SIM118


def test_time_discount_counts_each_cycle_for_the_seconds_it_lasts():
    """discount='time': y_i = w_i r_i / scale + gamma ** w_i (1 - done) Q'_i, w_i the executed
    cycle (greens + lost time) over the base cycle; where w_i = 1 it is the per-cycle target."""
    lost = torch.tensor([[5.0, 5.0], [5.0, 5.0], [10.0, 0.0]])
    base_cycle = torch.tensor([60.0, 60.0, 50.0])

    def make(discount, **kw):
        torch.manual_seed(0)
        norm = Normalizer(torch.zeros(N, D), torch.ones(N, D))
        actors = BoundedActors([D] * N, N_GREENS, norm, BASE, 5.0, hidden=(8,))
        critics = CentralCritics(N, D, P, norm, 120.0, hidden=(8,))
        return OfflineMADDPGLoss(actors, critics, gamma=0.9, reward_scale=2.0,
                                 discount=discount, **kw)

    timed = make("time", lost_time_after_green=lost, base_cycle_s=base_cycle)
    per_cycle = make("cycle")
    B = 2
    g = torch.Generator().manual_seed(3)
    td = tv_batch(B)                      # cycles 70, 60 and 50 s: w = 7/6, 1, 1
    td.set(("next", "agents", "observation"), torch.randn(B, N, D, generator=g))
    td.set(("next", "agents", "reward"), -10 * torch.rand(B, N, 1, generator=g))
    td.set(("next", "done"), torch.tensor([[False], [True]]))
    w = torch.tensor([70 / 60, 1.0, 1.0])
    torch.testing.assert_close(timed.cycle_fraction(td), w.expand(B, N))
    nxt = td["next", "agents", "observation"]
    with torch.no_grad():
        q_next = timed.q_values(nxt, timed.actions(nxt, target=True), target=True)
    r = td["next", "agents", "reward"].squeeze(-1) / 2.0
    alive = torch.tensor([[1.0], [0.0]])
    y = timed.targets(td)
    torch.testing.assert_close(y, w * r + 0.9 ** w * alive * q_next)
    y_cycle = per_cycle.targets(td)
    torch.testing.assert_close(y[:, 1:], y_cycle[:, 1:])
    assert not torch.allclose(y[0, 0], y_cycle[0, 0])
    with pytest.raises(ValueError, match="discount='time' needs lost_time_after_green"):
        make("time")
    with pytest.raises(ValueError, match=r"discount='seconds'; valid: \['cycle', 'time'\]"):
        make("seconds")


@pytest.mark.parametrize("bad", [0.0, -0.5, 1.2, float("nan"), "0.9", True])
def test_a_discount_factor_outside_0_1_is_refused(bad):

    with pytest.raises(ValueError, match=r"gamma=.*expected a discount factor in \(0, 1\]"):
        paper_config(gamma=bad)
    assert paper_config(gamma=1.0).gamma == 1.0
