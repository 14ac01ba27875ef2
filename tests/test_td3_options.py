"""TD3's two further tricks as options of the offline stage: target policy smoothing
(``target_noise_s``) and delayed actor updates (``policy_delay``).

The smoothed target action must stay one the env runs (within the actor's bounds, on the target
action's own cycle); with a delay the actors and the target networks move on every d-th update
only, and the defaults leave training exactly as it was."""

from __future__ import annotations

import re

import numpy as np
import pytest
import torch
from conftest import exact_actors_3x2, paper_config, reference_tau
from tensordict import TensorDict

from tsc_algos.maddpg import (
    BoundedActors,
    CentralCritics,
    Normalizer,
    OfflineMADDPGLoss,
    OfflineTrainer,
    UnboundedActors,
)

BASE = torch.tensor([[60.0, 40.0, 20.0], [80.0, 30.0, 0.0]])


def test_nearest_feasible_keeps_the_cycle_and_the_bounds_of_exact_actors():
    actors = exact_actors_3x2(delta=5.0, cycle_step_s=3.0)
    like = torch.tensor([[62.0, 41.0, 19.0]])       # deviations (2, 1, -1): the cycle + 2 s
    wild = like + torch.tensor([[9.0, -2.0, 0.5]])
    got = actors.nearest_feasible(wild, like, 0)
    d = got - BASE[0]
    assert float(d.sum()) == pytest.approx(2.0)      # the target action's cycle, not the base's
    reach = 5.0 + 3.0
    assert bool((d.abs() <= reach + 1e-5).all())
    # it is the Euclidean projection: tau with clip(u - tau) summing to 2 s
    u = (wild - BASE[0]).numpy()[0]
    tau = reference_tau(u, -reach * np.ones(3), reach * np.ones(3), total=2.0)
    np.testing.assert_allclose(d.numpy()[0], np.clip(u - tau, -reach, reach), atol=1e-4)
    # a feasible point is its own nearest
    torch.testing.assert_close(actors.nearest_feasible(like, like, 0), like)
    # agent 1 has two greens: its padded third is not part of it
    g1 = actors.nearest_feasible(torch.tensor([[95.0, 20.0]]), torch.tensor([[80.0, 30.0]]), 1)
    assert float((g1 - BASE[1, :2]).sum()) == pytest.approx(0.0)
    assert float(g1[0, 0]) <= 80.0 + reach + 1e-5


def test_nearest_feasible_of_free_and_unbounded_actors_clips_each_green():
    norm = Normalizer(torch.zeros(2, 3), torch.ones(2, 3))
    free = BoundedActors([3, 3], [3, 2], norm, BASE, 5.0, hidden=(8,), projection="free",
                         min_greens=torch.tensor([[10.0] * 3, [10.0, 10.0, 0.0]]),
                         max_greens=torch.tensor([[90.0] * 3, [90.0, 90.0, 0.0]]))
    got = free.nearest_feasible(torch.tensor([[70.0, 38.0, 10.0]]), BASE[:1], 0)
    torch.testing.assert_close(got, torch.tensor([[65.0, 38.0, 15.0]]))
    unb = UnboundedActors([3, 3], [3, 2], norm, torch.full((2, 3), 10.0),
                          torch.full((2, 3), 90.0), hidden=(8,))
    got = unb.nearest_feasible(torch.tensor([[95.0, 5.0, 50.0]]), BASE[:1], 0)
    torch.testing.assert_close(got, torch.tensor([[90.0, 10.0, 50.0]]))


def smoothing_loss(noise_s: float, seed: int = 0):
    actors = exact_actors_3x2(delta=5.0, raw=((0.5, -0.3, 0.1), (0.2, -0.2)))
    critics = CentralCritics(2, 3, 3, Normalizer(torch.zeros(2, 3), torch.ones(2, 3)), 120.0,
                             hidden=(8,))
    gen = torch.Generator().manual_seed(seed)
    return OfflineMADDPGLoss(actors, critics, target_noise_s=noise_s, noise_generator=gen)


def test_smoothed_target_actions_are_feasible_noisy_and_seeded():
    loss = smoothing_loss(3.0)
    obs = torch.zeros(64, 2, 3)
    clean = loss.actions(obs, target=True)
    noisy = loss.smoothed(clean)
    assert not torch.allclose(noisy, clean)
    actors = loss.actor_network.module
    for j, n in enumerate(actors.n_greens):
        d_noisy = noisy[:, j, :n] - actors.base[j, :n]
        d_clean = clean[:, j, :n] - actors.base[j, :n]
        # same cycle as the target action, every deviation within delta
        torch.testing.assert_close(d_noisy.sum(-1), d_clean.sum(-1), atol=1e-4, rtol=0)
        assert bool((d_noisy.abs() <= 5.0 + 1e-4).all())
    assert bool((noisy[:, 1, 2] == 0).all())          # the padded green stays 0
    # the noise is clipped at 2.5 sigma (TD3's 0.5 for 0.2): with a huge sigma no green moves
    # by more than twice that (before the projection, which only brings it closer to the
    # clean action's set), and with a small one by more than 2 x 2.5 x 0.2 s
    tight = smoothing_loss(0.2).smoothed(clean)
    assert float((tight - clean).abs().max()) <= 2 * 2.5 * 0.2 + 1e-4
    assert smoothing_loss(0.2).target_noise_clip_s == 0.5
    # the same generator seed, the same noise
    torch.testing.assert_close(smoothing_loss(3.0).smoothed(clean), noisy)


def test_smoothing_changes_the_target_only_when_asked():
    obs = torch.randn(16, 2, 3, generator=torch.Generator().manual_seed(1))
    act = torch.tensor([[61.0, 39.0, 20.0], [82.0, 28.0, 0.0]]).expand(16, 2, 3)
    td = TensorDict({"agents": TensorDict({"observation": obs, "action": act},
                                          batch_size=[16, 2]),
                     "next": TensorDict({"agents": TensorDict(
                         {"observation": obs.flip(0), "reward": -torch.ones(16, 2, 1)},
                         batch_size=[16, 2]), "done": torch.zeros(16, 1, dtype=torch.bool)},
                         batch_size=[16])}, batch_size=[16])
    torch.manual_seed(0)
    plain = smoothing_loss(0.0)
    torch.manual_seed(0)
    smooth = smoothing_loss(3.0)
    smooth.load_state_dict(plain.state_dict())
    y0, y1 = plain.targets(td), smooth.targets(td)
    assert y0.shape == y1.shape == (16, 2)
    assert not torch.allclose(y0, y1)


@pytest.mark.parametrize("kwargs, match", [
    ({"target_noise_s": -1.0}, "target_noise_s=-1.0; expected seconds >= 0"),
    ({"target_noise_s": float("nan")}, "target_noise_s=nan"),
])
def test_bad_smoothing_settings_are_refused(kwargs, match):
    with pytest.raises(ValueError, match=re.escape(match)):
        smoothing_loss(kwargs["target_noise_s"])


@pytest.mark.parametrize("value", [0, 1.5, True, -2])
def test_bad_policy_delay_is_refused(value):
    want = f"policy_delay={value!r}; expected an integer >= 1"
    with pytest.raises(ValueError, match=re.escape(want)):
        paper_config(policy_delay=value)


def test_negative_target_noise_in_the_config_is_refused():
    with pytest.raises(ValueError, match=re.escape("target_noise_s=-0.5; expected a finite")):
        paper_config(target_noise_s=-0.5)


def snapshot(params):
    return [p.detach().clone() for p in params.values(True, True)]


def same(a, b) -> bool:
    return all(torch.equal(x, y) for x, y in zip(a, b))


def test_delayed_actor_updates_move_actors_and_targets_every_dth_step(noisy_dataset, tmp_path):
    root, sc = noisy_dataset
    cfg = paper_config(components=("bounded", "ba", "src"), iterations=6, eval_every=6,
                        batch_size=8, bounded_projection="exact",
                        policy_delay=2, target_noise_s=2.0)
    trainer = OfflineTrainer(root, sc.current_plan(), cfg, tmp_path / "m")
    loss = trainer.loss
    moved = []
    for _ in range(5):  # actor updates at 0, 2, 4
        actor, target_actor, critic = (snapshot(loss.actor_network_params),
                                       snapshot(loss.target_actor_network_params),
                                       snapshot(loss.value_network_params))
        trainer.step()
        assert not same(critic, snapshot(loss.value_network_params))  # critics every update
        moved.append((not same(actor, snapshot(loss.actor_network_params)),
                      not same(target_actor, snapshot(loss.target_actor_network_params))))
    # actors and targets move together every second update
    assert [m[0] for m in moved] == [True, False, True, False, True]
    assert [m[1] for m in moved] == [True, False, True, False, True]


def test_default_td3_options_draw_no_noise_and_step_every_update(noisy_dataset, tmp_path,
                                                                  monkeypatch):
    """policy_delay=1 and target_noise_s=0 (the paper preset's): no smoothing is computed (the
    sampling generator's stream is the one runs before the options had), and the actors and
    their targets move on every update."""
    root, sc = noisy_dataset
    cfg = paper_config(components=("bounded", "ba", "src"), iterations=3, eval_every=3,
                        batch_size=8, bounded_projection="exact")
    trainer = OfflineTrainer(root, sc.current_plan(), cfg, tmp_path / "a")

    def refuse(greens):
        raise AssertionError("target smoothing ran with target_noise_s=0")

    monkeypatch.setattr(trainer.loss, "smoothed", refuse)
    loss = trainer.loss
    for _ in range(3):
        actor, target = (snapshot(loss.actor_network_params),
                         snapshot(loss.target_actor_network_params))
        trainer.step()
        assert not same(actor, snapshot(loss.actor_network_params))
        assert not same(target, snapshot(loss.target_actor_network_params))


def test_value_losses_are_the_full_losses_critic_terms(noisy_dataset, tmp_path):
    """A delayed update computes ``value_losses`` only: the same critic terms as the full loss
    on the same batch (and the same noise), without the actor's."""
    root, sc = noisy_dataset
    cfg = paper_config(components=("bounded", "ba", "src"), iterations=2, eval_every=2,
                        batch_size=8, bounded_projection="exact", target_noise_s=2.0)
    trainer = OfflineTrainer(root, sc.current_plan(), cfg, tmp_path / "m")
    batch = trainer.replay.sample()
    state = trainer.gen.get_state()
    full = trainer.loss(batch)
    trainer.gen.set_state(state)
    value = trainer.loss.value_losses(batch)
    terms = ("loss_value", "pred_value", "target_value")
    assert set(value.keys()) == set(terms)
    for k in terms:
        torch.testing.assert_close(value[k], full[k], rtol=0, atol=0)
    trainer.gen.set_state(state)
    trainer.loss.target_noise_s = 0.0
    assert not torch.equal(trainer.loss.value_losses(batch)["target_value"],
                           full["target_value"])
