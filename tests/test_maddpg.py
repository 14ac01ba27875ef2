"""Offline MADDPG: loss targets and gradients on a hand-made batch, the bounded actor, training
without any simulator, the exported policy and its fixed-time fallback."""

from __future__ import annotations

import dataclasses
import sys

import numpy as np
import pytest
import torch
from conftest import paper_config
from tensordict import TensorDict

from tsc_algos.data import PlanSource, collect
from tsc_algos.maddpg import (
    BoundedActors,
    CentralCritics,
    Normalizer,
    OfflineMADDPGLoss,
    OfflineTrainer,
    load_policy,
)

N, P, D = 3, 2, 4
OBS_DIMS, N_GREENS = [4, 3, 4], [2, 2, 1]


def make_loss(delta=5.0, gamma=0.9, scale=10.0, **loss_kwargs):
    torch.manual_seed(0)
    norm = Normalizer(torch.zeros(N, D), torch.ones(N, D))
    base = torch.tensor([[30.0, 20.0], [25.0, 25.0], [40.0, 0.0]])
    actors = BoundedActors(OBS_DIMS, N_GREENS, norm, base, delta, hidden=(8,))
    critics = CentralCritics(N, D, P, norm, 120.0, hidden=(16,))
    return OfflineMADDPGLoss(actors, critics, gamma=gamma, reward_scale=scale, **loss_kwargs)


def batch(B=6):
    g = torch.Generator().manual_seed(1)
    return TensorDict({
        "agents": TensorDict({"observation": torch.randn(B, N, D, generator=g),
                              "action": 20 + 10 * torch.rand(B, N, P, generator=g)},
                             batch_size=[B, N]),
        "next": TensorDict({"agents": TensorDict({
            "observation": torch.randn(B, N, D, generator=g),
            "reward": -100 * torch.rand(B, N, 1, generator=g)}, batch_size=[B, N]),
            "done": torch.tensor([[False], [True], [False], [False], [True], [False]])[:B]},
            batch_size=[B]),
        "cycle_s": torch.full((B, 1), 100.0),
    }, batch_size=[B])


def test_targets_and_value_loss_match_a_direct_computation():
    loss, td = make_loss(), batch()
    # make the targets differ from the online networks, as after some training
    with torch.no_grad():
        for p in loss.target_value_network_params.values(True, True):
            p.add_(0.1)
    out = loss(td)
    nxt = td["next", "agents", "observation"]
    with loss.target_actor_network_params.to_module(loss.actor_network):
        a_next = loss.actor_network.module(nxt)
    with loss.target_value_network_params.to_module(loss.value_network):
        q_next = loss.value_network.module(nxt, a_next)
    done = td["next", "done"].float()
    y = td["next", "agents", "reward"].squeeze(-1) / 10.0 + 0.9 * (1 - done) * q_next
    torch.testing.assert_close(loss.targets(td), y)
    with loss.value_network_params.to_module(loss.value_network):
        q = loss.value_network.module(td["agents", "observation"], td["agents", "action"])
    torch.testing.assert_close(out["loss_value"], ((q - y) ** 2).mean())


def test_actor_gradient_of_agent_i_flows_only_through_its_own_action():
    loss, td = make_loss(), batch()
    out = loss(td)
    out["loss_actor"].backward()
    obs, act = td["agents", "observation"], td["agents", "action"]
    grads = {k: v.grad.clone() for k, v in loss.actor_network_params.items(True, True)
             if v.grad is not None}
    assert any(k[:2] == ("module", "nets") for k in grads)
    assert all(v.grad is None or v.grad.abs().sum() == 0
               for v in loss.value_network_params.values(True, True))  # critics untouched
    for i in range(N):
        params = loss.actor_network_params.detach().clone().requires_grad_(True)
        with params.to_module(loss.actor_network):
            mine = loss.actor_network.agent_action(obs, i)
        a_i = act.clone()
        a_i[:, i, :] = mine
        with loss.value_network_params.detach().to_module(loss.value_network):
            term = -loss.value_network.agent(obs, a_i, i).mean() / N
        term.backward()
        # the full loss's gradient on actor i equals term i's alone: no other agent's term
        # reaches actor i, and term i reaches no other actor
        for key, g in params.items(True, True):
            if key[:2] != ("module", "nets"):  # the loss wraps the actors in a TensorDictModule
                continue
            if key[2] == str(i):
                torch.testing.assert_close(grads[key], g.grad)
            else:
                assert g.grad is None or g.grad.abs().sum() == 0


def test_bounded_actor_never_leaves_its_band():
    loss = make_loss(delta=5.0)
    obs = 1e4 * torch.randn(512, N, D)
    a = loss.actions(obs)
    base = loss.actor_network.base
    for j, n in enumerate(N_GREENS):
        dev = a[:, j, :n] - base[j, :n]
        # centred tanh: at most delta (n - 1) / n from the base (2.5 s for n = 2, 0 for n = 1)
        bound = 5.0 * (n - 1) / n
        assert dev.abs().max() <= bound + 1e-5
        # the huge inputs saturate: the band is reached (a single green never moves)
        assert dev.abs().max() > 0.9 * bound if n > 1 else dev.abs().max() == 0
    assert (a[:, 2, 1:] == 0).all()  # padding stays zero


BASE4 = torch.tensor([[12.0, 14.0, 56.0, 32.0, 14.0], [66.0, 18.0, 52.0, 0.0, 0.0],
                      [80.0, 59.0, 0.0, 0.0, 0.0], [40.0, 0.0, 0.0, 0.0, 0.0]])
N_GREENS4 = [5, 3, 2, 1]


def actors_with_raw(raws, delta=5.0):
    """BoundedActors (5, 3, 2 and 1 greens) whose networks output the constant ``raws[j]``
    (last layer's weights zeroed, its bias set), whatever the observation."""
    norm = Normalizer(torch.zeros(4, 3), torch.ones(4, 3))
    actors = BoundedActors([3] * 4, N_GREENS4, norm, BASE4, delta, hidden=(8,))
    with torch.no_grad():
        for net, raw in zip(actors.nets, raws):
            net[-1].weight.zero_()
            net[-1].bias.copy_(torch.tensor(raw, dtype=torch.float32))
    return actors


SAT = 20.0  # tanh(20) == 1 in float32


def test_bounded_actor_saturates_at_the_documented_greens():
    """d = (delta / 2) (tanh(f) - mean tanh(f)), by hand with tanh = +-1 (delta = 5):
    5 greens, one up: t - mean = [1.6, -0.4 x 4] -> d = [4, -1, -1, -1, -1];
    3 greens, two up: t - mean = [2/3, 2/3, -4/3] -> d = [5/3, 5/3, -10/3];
    2 greens, one down: d = [-2.5, 2.5]. A doubled scale would give twice these."""
    actors = actors_with_raw([[SAT, -SAT, -SAT, -SAT, -SAT], [SAT, SAT, -SAT], [-SAT, SAT],
                              [0.0]])
    g = actors(torch.zeros(1, 4, 3))[0]
    torch.testing.assert_close(g[0], torch.tensor([16.0, 13.0, 55.0, 31.0, 13.0]))
    torch.testing.assert_close(g[1, :3], torch.tensor([66 + 5 / 3, 18 + 5 / 3, 52 - 10 / 3]))
    torch.testing.assert_close(g[2, :2], torch.tensor([77.5, 61.5]))
    assert (g[1, 3:] == 0).all() and (g[2, 2:] == 0).all() and (g[3, 1:] == 0).all()
    # each intersection keeps its cycle: the greens' sums are the base plan's
    torch.testing.assert_close(g[:3].sum(-1), BASE4[:3].sum(-1))
    # zero network output: exactly the base plan
    zero = actors_with_raw([[0.0] * 5, [0.0] * 3, [0.0] * 2, [0.0]])(torch.zeros(1, 4, 3))[0]
    assert torch.equal(zero, BASE4)


def test_bounded_actor_range_is_delta_times_n_minus_one_over_n():
    """The supremum of |d_i| over all network outputs is delta (n - 1) / n (one green up, the
    others down): 4 s at n = 5, 10/3 s at n = 3, 2.5 s at n = 2 (delta = 5); never beyond."""
    for delta in (5.0, 8.0):
        for j, n in enumerate(N_GREENS4[:3]):
            raws = [[0.0] * m for m in N_GREENS4]
            for i in range(n):
                raws[j] = [SAT if k == i else -SAT for k in range(n)]
                g = actors_with_raw(raws, delta)(torch.zeros(1, 4, 3))[0, j, :n]
                d = g - BASE4[j, :n]
                top = delta * (n - 1) / n
                torch.testing.assert_close(d[i], torch.tensor(top))
                torch.testing.assert_close(d[torch.arange(n) != i],
                                           torch.full((n - 1,), -delta / n))
        # random raw outputs far into saturation never exceed it
        torch.manual_seed(1)
        norm = Normalizer(torch.zeros(4, 3), torch.ones(4, 3))
        actors = BoundedActors([3] * 4, N_GREENS4, norm, BASE4, delta, hidden=(8,))
        d = actors(1e3 * torch.randn(2048, 4, 3)) - BASE4
        for j, n in enumerate(N_GREENS4[:3]):
            top = delta * (n - 1) / n
            assert d[:, j, :n].abs().max() <= top + 1e-4
            assert d[:, j, :n].abs().max() >= 0.5 * top


def test_bounded_actor_with_one_green_keeps_the_base_green():
    """Zero-sum deviations of a single green are zero: its green is the base plan's."""
    for raw in (SAT, -SAT, 0.7):
        g = actors_with_raw([[0.0] * 5, [0.0] * 3, [0.0] * 2, [raw]])(torch.zeros(1, 4, 3))
        assert g[0, 3, 0].item() == 40.0, (raw, g[0, 3, 0].item())


@pytest.fixture(scope="module")
def small_dataset(tmp_path_factory, arterial5):
    sc = dataclasses.replace(arterial5, end_s=arterial5.begin_s + 300, warmup_s=30)
    root = tmp_path_factory.mktemp("ds")
    plan = sc.current_plan()
    collect(str(root), sc, [PlanSource(plan.to_json()), PlanSource(plan.to_json(), 5.0, "noisy")],
            [0, 1], workers=1)
    return root, sc


def test_training_needs_no_simulator(small_dataset, tmp_path, monkeypatch):
    root, sc = small_dataset
    plan = sc.current_plan()
    from tsc_env import simulation
    from tsc_env.sim_process import ProcessSimulation

    def refuse(self):
        raise AssertionError("a simulator was started during training")

    monkeypatch.setattr(simulation.Simulation, "start", refuse)
    monkeypatch.setattr(ProcessSimulation, "start", refuse)
    monkeypatch.setitem(sys.modules, "libsumo", None)
    monkeypatch.setitem(sys.modules, "traci", None)
    cfg = paper_config(iterations=6, eval_every=3, batch_size=8)
    trainer = OfflineTrainer(root, plan, cfg, tmp_path / "marl")
    curve = trainer.train()
    assert [r["iteration"] for r in curve] == [3, 6]
    assert trainer.augmentation_factor > 1.0
    assert all(np.isfinite(r["loss_value"]) for r in curve)
    assert (tmp_path / "marl" / "policy.pt").exists()
    # resuming a finished run trains nothing more and keeps the curve
    again = OfflineTrainer(root, plan, cfg, tmp_path / "marl")
    assert again.state.iteration == 6 and again.train() == curve


@pytest.mark.parametrize("components", [(), ("bounded",), ("ba", "src"), ("bounded", "tv")])
def test_every_component_combination_trains(small_dataset, tmp_path, components):
    root, sc = small_dataset
    cfg = paper_config(components=components, iterations=2, eval_every=2, batch_size=8)
    curve = OfflineTrainer(root, sc.current_plan(), cfg, tmp_path / "m").train()
    assert np.isfinite(curve[-1]["loss_actor"])


def test_exported_policy_acts_and_falls_back_to_the_base_plan(small_dataset, tmp_path):
    root, sc = small_dataset
    plan = sc.current_plan()
    cfg = paper_config(iterations=2, eval_every=2, batch_size=8, delta_s=7.0)
    trainer = OfflineTrainer(root, plan, cfg, tmp_path / "m")
    trainer.train()
    policy = load_policy(tmp_path / "m" / "policy.pt")
    from tsc_env import CycleSignalEnv

    env = CycleSignalEnv(sc, plan=policy.base_plan)
    obs, _ = env.reset(seed=0)
    acts = policy(obs)
    for a in env.possible_agents:
        base = np.asarray(plan[a].greens_s)
        n = base.size
        bound = 7.0 * (n - 1) / n  # the centred tanh's range (delta_s = 7)
        assert acts[a].shape == base.shape and np.all(np.abs(acts[a] - base) <= bound + 1e-4)
        assert acts[a].sum() == pytest.approx(base.sum(), abs=1e-3)
    down = policy(obs, missing={"J2": True})
    np.testing.assert_array_equal(down["J2"], np.asarray(plan["J2"].greens_s, np.float32))
    nan_obs = dict(obs, J3=np.full_like(obs["J3"], np.nan))
    np.testing.assert_array_equal(policy(nan_obs)["J3"], np.asarray(plan["J3"].greens_s,
                                                                     np.float32))
    env.step(acts)
    env.close()


def test_bounded_actor_keeps_each_intersections_cycle():
    loss = make_loss(delta=5.0)
    obs = 10 * torch.randn(64, N, D)
    a = loss.actions(obs)
    base = loss.actor_network.base
    for j, n in enumerate(N_GREENS):
        torch.testing.assert_close(a[:, j, :n].sum(-1), base[j, :n].sum().expand(64))


def test_last_greens_are_dropped_from_every_input():
    from tsc_algos.maddpg.modules import last_greens_mask

    # layout per agent: features..., n last greens / C, time fraction
    mask = last_greens_mask([5, 4], [2, 1], 6, "default")
    np.testing.assert_array_equal(mask.numpy(), [[1, 1, 0, 0, 1, 1], [1, 1, 0, 1, 1, 1]])
    assert last_greens_mask([5], [2], 5, "my_module:obs").all()  # custom: nothing dropped
    norm = Normalizer(torch.zeros(2, 6), torch.ones(2, 6), mask)
    base = torch.tensor([[30.0, 20.0], [25.0, 0.0]])
    actors = BoundedActors([5, 4], [2, 1], norm, base, 5.0, hidden=(8,))
    obs = torch.randn(16, 2, 6)
    moved = obs.clone()
    moved[:, 0, 2:4] += 50.0   # agent 0's last greens
    moved[:, 1, 2] -= 50.0     # agent 1's last green
    torch.testing.assert_close(actors(obs), actors(moved))
    moved[:, 0, 0] += 1.0      # a lane feature still matters
    assert not torch.allclose(actors(obs)[:, 0], actors(moved)[:, 0])


def test_policies_saved_without_a_mask_still_load():
    norm = Normalizer(torch.zeros(2, 3), torch.ones(2, 3))
    state = {k: v for k, v in norm.state_dict().items() if k != "mask"}
    fresh = Normalizer(torch.zeros(2, 3), torch.ones(2, 3), torch.zeros(2, 3))
    fresh.load_state_dict(state)
    assert fresh.mask.eq(1).all()


def test_truncated_value_reward_uses_the_base_plans_phase_shares(arterial5):
    from tsc_algos.maddpg.modules import TruncatedValueNet
    from tsc_algos.maddpg.trainer import _lost_after, _phase_shares

    plan = arterial5.current_plan()
    shares = _phase_shares(plan, 5)
    for j, p in enumerate(plan):  # each intersection's shares cover its whole cycle
        torch.testing.assert_close(shares[j].sum(), torch.tensor(1.0))
        assert torch.all(shares[j, p.n_greens:] == 0)
    torch.manual_seed(0)
    Np, Pp, Dp = len(plan), 5, 4
    norm = Normalizer(torch.zeros(Np, Dp), torch.ones(Np, Dp))
    base = torch.zeros(Np, Pp)
    for j, p in enumerate(plan):
        base[j, : p.n_greens] = torch.as_tensor(p.greens_s, dtype=torch.float32)
    actors = BoundedActors([Dp] * Np, [p.n_greens for p in plan], norm, base, 5.0, hidden=(8,))
    critics = CentralCritics(Np, Dp, Pp, norm, 120.0, hidden=(8,))
    tv = TruncatedValueNet(Np, Dp, Pp, norm, 120.0, hidden=(8,))
    loss = OfflineMADDPGLoss(actors, critics, reward_scale=2.0, truncated_values=tv,
                             lost_time_after_green=_lost_after(plan, Pp), phase_weights=shares)
    B = 3
    act = base.expand(B, Np, Pp).clone()
    act[:, 0, 0] += 4.0  # a longer first green: the weights must not follow it
    starts = torch.randn(B, Np, Pp, Np, Dp)  # the phase-start states Q-bar is evaluated at
    td = TensorDict({"agents": TensorDict({"observation": torch.randn(B, Np, Dp),
                                           "action": act, "phase_start_observation": starts},
                                          batch_size=[B, Np]),
                     "cycle_s": torch.full((B, 1), float(plan.shared_cycle_s or 150))},
                    batch_size=[B])
    got = loss.cycle_reward(td)
    agent = torch.arange(Np).reshape(1, Np, 1).expand(B, Np, Pp)
    phase = torch.arange(Pp).reshape(1, 1, Pp).expand(B, Np, Pp)
    o = starts
    a = act[:, None, None].expand(B, Np, Pp, Np, Pp)
    with torch.no_grad():
        want = (shares * tv(o, a, agent, phase)).sum(-1) * 2.0
    torch.testing.assert_close(got, want)


def test_a_finished_run_can_be_extended_but_not_changed(small_dataset, tmp_path):
    root, sc = small_dataset
    plan = sc.current_plan()
    cfg = paper_config(iterations=2, eval_every=2, batch_size=8)
    OfflineTrainer(root, plan, cfg, tmp_path / "m").train()
    # extended, and on another number of threads (the pipeline trains on 2, the ablation on 1)
    longer = dataclasses.replace(cfg, iterations=4)
    curve = OfflineTrainer(root, plan, longer, tmp_path / "m", torch_threads=2).train()
    assert [r["iteration"] for r in curve] == [2, 4]
    with pytest.raises(ValueError, match=r"lr_actor"):
        OfflineTrainer(root, plan, dataclasses.replace(longer, lr_actor=1.0), tmp_path / "m")


def test_trainer_feeds_qbar_the_phase_start_states(small_dataset, tmp_path):
    from tsc_algos.data import OfflineDataset
    from tsc_algos.data.transforms import (
        SurrogateRewardClipping,
        truncated_value_targets,
    )

    root, sc = small_dataset
    plan = sc.current_plan()
    cfg = paper_config(components=("bounded", "src", "tv"), iterations=1, eval_every=1,
                       batch_size=8)
    trainer = OfflineTrainer(root, plan, cfg, tmp_path / "m")
    tr, st = OfflineDataset.open(root).load()
    # phase 0 starts at the cycle's own state; phase p at the first step of green p
    ps = trainer.data["agents", "phase_start_step"]
    torch.testing.assert_close(st["agents", "observation"][ps[:, :, 0]][:, 0],
                               tr["agents", "observation"])
    for t in range(3):
        start = int(tr["trace", "start"][t])
        for j, p in enumerate(plan):
            green = st["agents", "green"][:, j]
            for g in range(1, p.n_greens):
                k = int(ps[t, j, g])
                assert green[k] == g and (green[start:k] != g).all()
    # a sampled batch carries the recorded joint state at each of those steps (the replay
    # buffer's PhaseStartStates transform), what the loss hands Q-bar
    b = trainer.replay.sample()
    torch.testing.assert_close(b["agents", "phase_start_observation"],
                               st["agents", "observation"][ps[b["index"]]])
    # c_i: each agent's median local reward over the whole dataset
    want = SurrogateRewardClipping.fit(tr["next", "agents", "reward"], "median")
    torch.testing.assert_close(trainer.src.clip, want.clip)
    # each agent's Q-bar target is its own surrogate of its own segment
    rows = truncated_value_targets(tr, st, trainer.spec.n_greens)
    own = trainer.src.surrogate(rows["agents", "target_local"][..., None],
                                rows["agents", "target_global"][..., None]).squeeze(-1)
    torch.testing.assert_close(trainer.tv_replay.storage[:]["agents", "target"], own)
    assert not torch.allclose(own[:, 1:], trainer.src.surrogate(
        rows["agents", "target_local"][..., None],
        rows["agents", "target_global"][:, :1]).squeeze(-1)[:, 1:])
    trainer.train()


def test_checkpoints_older_than_the_new_fields_resume_as_they_were_trained(small_dataset,
                                                                          tmp_path):
    root, sc = small_dataset
    plan = sc.current_plan()
    new = ("bounded_projection", "critic_action", "critic_ensemble", "target_noise_s",
           "policy_delay", "cycle_step_s", "discount")

    def age(out, drop=(), **removed):  # a checkpoint written before the new fields (and
        ck = torch.load(out / "checkpoint.pt", weights_only=True)  # buffers) and ``drop``, by
        ck["config"] = {k: v for k, v in ck["config"].items()      # a version with ``removed``
                        if k not in new + tuple(drop)} | removed
        # and the networks' names before the loss wrapped them in TensorDictModules
        ck["loss"] = {k.replace("_params.module.", "_params."): v for k, v in ck["loss"].items()
                      if "action_norm" not in k and ".dev_" not in k}
        assert not any(".module." in k for k in ck["loss"])
        torch.save(ck, out / "checkpoint.pt")

    # what runs before the new fields were trained with (the paper preset's values)
    cfg = paper_config(components=("bounded",), iterations=1, eval_every=1, batch_size=8)
    OfflineTrainer(root, plan, cfg, tmp_path / "a").train()
    age(tmp_path / "a", eval_seeds=[1, 2], scenario="arterial5", torch_threads=1,
        ba_mode="joint", mask_last_greens=True)  # removed fields at the behaviour kept
    for field_, value in (("bounded_projection", "exact"), ("critic_action", "deviation"),
                          ("critic_ensemble", 2)):
        with pytest.raises(ValueError, match=field_):
            OfflineTrainer(root, plan, dataclasses.replace(cfg, **{field_: value}),
                           tmp_path / "a")
    assert OfflineTrainer(root, plan, dataclasses.replace(cfg, iterations=2),
                          tmp_path / "a").train()[-1]["iteration"] == 2
    # a run of a removed option is refused, named, not resumed with other behaviour
    OfflineTrainer(root, plan, cfg, tmp_path / "b").train()
    age(tmp_path / "b", bc_weight=0.4)
    with pytest.raises(ValueError, match=r"removed options \{'bc_weight': 0.4\}.*1b72e47"):
        OfflineTrainer(root, plan, cfg, tmp_path / "b")
    # a tv run of that time evaluated Q-bar at the cycle start: refused too
    tv = dataclasses.replace(cfg, components=("bounded", "tv"))
    OfflineTrainer(root, plan, tv, tmp_path / "c").train()
    age(tmp_path / "c", drop=("tv_states",))
    with pytest.raises(ValueError, match="tv_states"):
        OfflineTrainer(root, plan, tv, tmp_path / "c")


def test_trainer_learns_the_cycle_step_and_the_policy_runs_it_rounded(small_dataset, tmp_path):
    root, sc = small_dataset
    plan = sc.current_plan()
    cfg = paper_config(iterations=20, eval_every=20, batch_size=8, bounded_projection="exact",
                        critic_action="deviation", cycle_step_s=12.0, lr_plan_step=0.05)
    trainer = OfflineTrainer(root, plan, cfg, tmp_path / "m")
    trainer.train()
    change = float(trainer.actors.cycle_change_s().detach())
    assert abs(change) > 0.1  # moved at its own rate (lr_actor alone: <= 20 * 1e-4 tanh units)
    policy = load_policy(tmp_path / "m" / "policy.pt")
    assert policy.actors.cycle_step_s == 12.0
    # the policy file: the change rounded to whole seconds, the base plan on that cycle
    assert float(policy.actors.cycle_change_s().detach()) == pytest.approx(round(change),
                                                                          abs=1e-3)
    assert policy.base_plan.shared_cycle_s == plan.shared_cycle_s + round(change)
    obs = torch.randn(4, *trainer.data["agents", "observation"].shape[1:])
    with torch.no_grad():
        sums = policy.actors(obs).sum(-1)
    lost = torch.tensor([float(p.lost_time_s) for p in plan])
    torch.testing.assert_close(sums + lost, torch.full_like(sums, policy.base_plan.shared_cycle_s),
                               atol=1e-3, rtol=0)
    # a base plan with mixed cycles has no one cycle to move
    mixed = plan.with_greens({plan.tls_ids[0]: [g + 1 for g in plan[plan.tls_ids[0]].greens_s]})
    with pytest.raises(ValueError, match=r"cycle_step_s=12\.0 moves one shared cycle"):
        OfflineTrainer(root, mixed, cfg, tmp_path / "n")
