"""The critic ensemble (``critic_ensemble`` K): every member regressed on the same targets, the
minimum over members in the targets and in the actor's objective; K = 1 is the single critic."""

from __future__ import annotations

import pytest
import torch
from conftest import paper_config
from tensordict import TensorDict
from torch import nn

from tsc_algos.maddpg import BoundedActors, CentralCritics, Normalizer, OfflineMADDPGLoss

N, P, D, K = 3, 2, 4, 3
BASE = torch.tensor([[30.0, 20.0], [25.0, 25.0], [40.0, 0.0]])


def critics(k: int = K) -> CentralCritics:
    torch.manual_seed(0)
    norm = Normalizer(torch.zeros(N, D), torch.ones(N, D))
    return CentralCritics(N, D, P, norm, 120.0, hidden=(8,), ensemble=k)


def batch(B: int = 5) -> TensorDict:
    g = torch.Generator().manual_seed(1)
    obs = torch.randn(B, N, D, generator=g)
    return TensorDict({
        "agents": TensorDict({"observation": obs,
                              "action": BASE.expand(B, N, P) + torch.randn(B, N, P, generator=g)},
                             batch_size=[B, N]),
        "next": TensorDict({"agents": TensorDict({"observation": obs.flip(0)},
                                                 batch_size=[B, N]),
                            "reward": torch.randn(B, 1, generator=g),
                            "done": torch.zeros(B, 1, dtype=torch.bool)}, batch_size=[B])},
        batch_size=[B])


def test_members_are_independent_and_the_value_is_their_minimum():
    c = critics()
    td = batch()
    obs, act = td["agents", "observation"], td["agents", "action"]
    m = c.members(obs, act)
    assert m.shape == (5, N, K)
    # independently initialized: the members disagree
    assert (m.amax(-1) - m.amin(-1)).min() > 0
    torch.testing.assert_close(c(obs, act), m.amin(-1))
    for j in range(N):
        torch.testing.assert_close(c.agent(obs, act, j), m[:, j].amin(-1))


def test_single_critic_is_unchanged():
    c = critics(1)
    td = batch()
    obs, act = td["agents", "observation"], td["agents", "action"]
    assert len(c.nets) == N
    x = c.features(obs, act)
    torch.testing.assert_close(c(obs, act), torch.cat([net(x) for net in c.nets], -1))


def test_batched_members_are_the_member_networks_and_each_agent_sees_its_own_joint_action():
    c = critics()
    td = batch()
    obs, act = td["agents", "observation"], td["agents", "action"]
    # members: one batched product per layer, the same values as each nn.Sequential on its own
    x = c.features(obs, act)
    by_net = torch.cat([net(x) for net in c.nets], -1).unflatten(-1, (N, K))
    torch.testing.assert_close(c.members(obs, act), by_net)
    # each_agent: agent i's members on joint action i only (here: agent i's greens shifted by i)
    joint = torch.stack([act + float(i) for i in range(N)])              # [N, B, N, P]
    want = torch.stack([c.agent(obs, joint[i], i) for i in range(N)], -1)
    torch.testing.assert_close(c.each_agent(obs, joint), want)
    # and not the same as every agent seeing the data action (the input matters)
    assert not torch.allclose(c.each_agent(obs, joint), c(obs, act))
    # leading dimensions: [2, B] batches give the [2, B, N] of each half
    obs2, joint2 = torch.stack([obs, obs.flip(0)]), torch.stack([joint, joint.flip(1)], 1)
    torch.testing.assert_close(c.each_agent(obs2, joint2)[1], c.each_agent(obs.flip(0),
                                                                            joint.flip(1)))


def loss_for(c: CentralCritics) -> OfflineMADDPGLoss:
    norm = Normalizer(torch.zeros(N, D), torch.ones(N, D))
    actors = BoundedActors([D] * N, [2, 2, 1], norm, BASE, 5.0, hidden=(8,))
    loss = OfflineMADDPGLoss(actors, c, gamma=0.5, reward_scale=2.0)
    loss.set_keys(reward=("next", "reward"))
    return loss


def test_targets_use_the_minimum_of_the_target_members_and_every_member_learns():
    loss = loss_for(critics())
    td = batch()
    nxt = td["next", "agents", "observation"]
    with torch.no_grad():
        a_next = loss.actions(nxt, target=True)
        with loss.target_value_network_params.to_module(loss.value_network):
            q_next = loss.value_network.module.members(nxt, a_next).amin(-1)
    want = td["next", "reward"].expand(-1, N) / 2.0 + 0.5 * q_next
    torch.testing.assert_close(loss.targets(td), want)

    out = loss(td)
    # loss_value: each member's squared error to the shared target, averaged over members
    m = loss.q_members(td["agents", "observation"], td["agents", "action"])
    torch.testing.assert_close(out["loss_value"], ((m - want.unsqueeze(-1)) ** 2).mean())
    out["loss_value"].backward()
    grads = [p.grad for k, p in loss.value_network_params.items(True, True)
             if k[-1] == "weight" and p.grad is not None]
    assert len(grads) == 2 * N * K  # two layers per member network, every member reached
    assert all(float(g.abs().sum()) > 0 for g in grads)


def test_actor_objective_is_the_minimum_over_members():
    loss = loss_for(critics())
    td = batch()
    obs, act = td["agents", "observation"], td["agents", "action"]
    out = loss(td)
    mine = loss.actions(obs).detach()
    terms = []
    for i in range(N):
        a_i = act.clone()
        a_i[:, i] = mine[:, i]
        terms.append(loss.q_members(obs, a_i)[:, i].amin(-1))
    torch.testing.assert_close(out["loss_actor"], -torch.stack(terms, -1).mean())


@pytest.mark.parametrize("bad", [0, -1, 1.5, True, "2"])
def test_bad_ensemble_size_is_refused(bad):
    with pytest.raises(ValueError, match="critic_ensemble"):
        paper_config(critic_ensemble=bad)
    if isinstance(bad, (bool, str)):
        return  # CentralCritics is the trainer's, given a checked count
    with pytest.raises(ValueError, match="ensemble"):
        CentralCritics(N, D, P, Normalizer(torch.zeros(N, D), torch.ones(N, D)), 120.0,
                       ensemble=bad)


def test_plain_module_critics_still_work():
    """A user's own critic module without ``members`` is one member."""

    class Plain(nn.Module):
        def forward(self, obs, action):
            return obs.sum(-1) + action.sum(-1)

    norm = Normalizer(torch.zeros(N, D), torch.ones(N, D))
    loss = loss_for(critics())
    td = batch()
    plain = OfflineMADDPGLoss(BoundedActors([D] * N, [2, 2, 1], norm, BASE, 5.0, hidden=(8,)),
                              Plain())
    q = plain.q_members(td["agents", "observation"], td["agents", "action"])
    assert q.shape == (5, N, 1)
    assert loss.q_members(td["agents", "observation"], td["agents", "action"]).shape[-1] == K


