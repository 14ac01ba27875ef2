"""What the actors read: their neighbouring intersections' observations (``actor_inputs``)
and which lane features of their own (``actor_features``).

- :func:`neighbouring_signals` on real nets: arterial5's chain J1-J2-J3-J4-J5 (through the turn
  pockets' uncontrolled edges), a 2x2 grid's four corners, symmetric;
- an actor with neighbour inputs moves with its neighbours' observations and never with any
  other agent's; an actor with its own inputs only moves with nobody else's;
- the trainer builds them from the dataset's scenario, the exported policy carries them, and the
  deployed policy gives the trainer's greens; a neighbour that is down or absent reads as the
  dataset's mean observation (0 once normalized), not as zeros;
- malformed inputs and an unknown ``actor_inputs`` are refused, naming what is valid;
- ``actor_features`` keeps the named rows of the ``default`` layout for the actors only (the
  critics still read every feature), and the exported policy keeps the mask.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import torch

from tsc_algos.maddpg import BoundedActors, Normalizer, OfflineConfig, OfflineTrainer
from tsc_algos.maddpg.modules import actor_feature_mask, check_actor_inputs
from tsc_algos.maddpg.policy import load_policy
from tsc_env.network import neighbouring_signals
from tsc_env.scenarios import get_scenario


def test_neighbours_of_real_nets(arterial5):
    tls = [p.tls_id for p in arterial5.current_plan()]
    assert neighbouring_signals(arterial5.files().net_file, tls) == {
        "J1": ("J2",), "J2": ("J1", "J3"), "J3": ("J2", "J4"), "J4": ("J3", "J5"), "J5": ("J4",)}
    # of J2 and J4 alone, J3's edges are uncontrolled ones the walk goes on through
    near = neighbouring_signals(arterial5.files().net_file, ["J2", "J4"])
    assert near == {"J2": ("J4",), "J4": ("J2",)}
    grid = get_scenario("grid:2x2")
    ids = [p.tls_id for p in grid.current_plan()]
    near = neighbouring_signals(grid.files().net_file, ids)
    assert all(len(v) == 2 for v in near.values())
    assert all(a in near[b] for a in ids for b in near[a])  # symmetric
    assert all(a not in near[a] for a in ids)


def _actors(inputs):
    torch.manual_seed(0)
    base = torch.tensor([[30.0, 30.0], [30.0, 30.0], [30.0, 30.0]])
    norm = Normalizer(torch.zeros(3, 4), torch.ones(3, 4))
    return BoundedActors([4, 4, 3], [2, 2, 2], norm, base, 5.0, projection="exact",
                         inputs=inputs)


def test_an_actor_moves_with_its_neighbours_observations_only():
    a = _actors([[0, 1], [1, 0, 2], [2, 1]])
    assert [net[0].in_features for net in a.nets] == [8, 11, 7]
    obs = torch.randn(16, 3, 4)
    g = a(obs)
    for who, moved in ((0, {0, 1}), (1, {0, 1, 2}), (2, {1, 2})):
        other = obs.clone()
        other[:, who, :3] += 3.0
        changed = {j for j in range(3) if not torch.allclose(a(other)[:, j], g[:, j])}
        assert changed == moved, (who, changed)
    # agent 2's observation has 3 entries: its padding is read by nobody
    other = obs.clone()
    other[:, 2, 3] += 100.0
    torch.testing.assert_close(a(other), g)
    own = _actors(None)
    assert own.inputs == [[0], [1], [2]]
    other = obs.clone()
    other[:, 1] += 3.0
    torch.testing.assert_close(own(other)[:, [0, 2]], own(obs)[:, [0, 2]])


@pytest.mark.parametrize("bad", [[[0], [1]], [[1, 0], [1], [2]], [[0, 0], [1], [2]],
                                 [[0, 3], [1], [2]], [[0], [], [2]]])
def test_malformed_inputs_are_refused(bad):
    with pytest.raises(ValueError, match="actor inputs"):
        check_actor_inputs(bad, 3)


def test_unknown_actor_inputs_is_refused():
    valid = r"actor_inputs='everyone'; valid: \['own', 'neighbours'\]"
    with pytest.raises(ValueError, match=valid):
        OfflineConfig(actor_inputs="everyone")


def short_training(sc, iterations: int, **settings) -> OfflineConfig:
    """A few updates of exact bounded actors on ``sc``'s data, one checkpoint at the end."""
    return OfflineConfig(iterations=iterations, eval_every=iterations, batch_size=8,
                         bounded_projection="exact", scenario=sc.name, **settings)


def test_trained_neighbour_actors_are_exported_and_deployed_as_trained(noisy_dataset, tmp_path):
    root, sc = noisy_dataset
    plan = sc.current_plan()
    cfg = short_training(sc, 4, actor_inputs="neighbours")
    trainer = OfflineTrainer(root, plan, cfg, tmp_path / "m")
    trainer.train()
    assert trainer.actors.inputs == [[0, 1], [1, 0, 2], [2, 1, 3], [3, 2, 4], [4, 3]]
    policy = load_policy(tmp_path / "m" / "policy.pt")
    assert policy.actors.inputs == trainer.actors.inputs
    obs = trainer.data["agents", "observation"][:5]
    agents = policy.agents
    for row in obs:
        observations = {a: row[j, : policy.obs_dims[j]].numpy() for j, a in enumerate(agents)}
        got = policy(observations)
        with torch.no_grad():
            want = trainer.actors(row[None])[0]
        for j, a in enumerate(agents):
            n = plan[a].n_greens
            np.testing.assert_allclose(got[a], want[j, :n].numpy(), atol=1e-5)
    # J2's camera down: J2 gets its base greens, J1 reads J2 as the dataset's mean observation
    row = obs[0]
    observations = {a: row[j, : policy.obs_dims[j]].numpy() for j, a in enumerate(agents)}
    got = policy(observations, missing={"J2": True})
    np.testing.assert_allclose(got["J2"], plan["J2"].greens_s)
    filled = row.clone()
    filled[1] = policy.actors.obs_norm.mean[1]
    with torch.no_grad():
        want = trainer.actors(filled[None])[0]
    np.testing.assert_allclose(got["J1"], want[0, : plan["J1"].n_greens].numpy(), atol=1e-5)
    assert not np.allclose(got["J1"], policy(observations)["J1"])
    # an absent neighbour reads the same way
    del observations["J2"]
    np.testing.assert_allclose(policy(observations)["J1"], got["J1"], atol=1e-6)


def test_the_neighbours_come_from_the_datasets_net_or_else_the_configs():
    from tsc_algos.data.spec import DatasetSpec
    from tsc_algos.maddpg.trainer import actor_inputs

    agents = ("J1", "J2", "J3", "J4", "J5")
    spec = DatasetSpec("arterial5", agents, (4,) * 5, (10,) * 5, 1)
    chain = [[0, 1], [1, 0, 2], [2, 1, 3], [3, 2, 4], [4, 3]]
    assert actor_inputs("neighbours", spec) == chain
    assert actor_inputs("own", spec) is None
    # a user model's dataset names it by its file's stem: the config's scenario then tells
    stem = dataclasses.replace(spec, scenario="my_model")
    assert actor_inputs("neighbours", stem, "arterial5") == chain
    with pytest.raises(ValueError, match=r"'my_model'.*pass the scenario the data come from"):
        actor_inputs("neighbours", stem)
    with pytest.raises(ValueError, match="'grid:2x2': its net lacks some of the lights"):
        actor_inputs("neighbours", stem, "grid:2x2")


def test_actor_features_mask_the_actors_lane_rows_and_leave_the_critics_all(noisy_dataset,
                                                                            tmp_path):
    root, sc = noisy_dataset
    plan = sc.current_plan()
    cfg = short_training(sc, 2, actor_features="queue")
    trainer = OfflineTrainer(root, plan, cfg, tmp_path / "q")
    spec = trainer.spec
    keep = actor_feature_mask("queue", spec)
    counts = actor_feature_mask("counts", spec)
    for j, (d, n) in enumerate(zip(spec.obs_dims, spec.n_greens)):
        lanes = (d - n - 1) // 4
        assert keep[j, :lanes].all() and not keep[j, lanes:4 * lanes].any()
        assert counts[j, :2 * lanes].all() and not counts[j, 2 * lanes:4 * lanes].any()
        assert keep[j, d - 1] == 1  # the time fraction
        assert not keep[j, d:].any()  # padding
    # the actors' mask is the critics' (last greens dropped) times the feature mask
    torch.testing.assert_close(trainer.actor_obs_norm.mask, trainer.obs_norm.mask * keep)
    assert trainer.critics.obs_norm is trainer.obs_norm
    trainer.train()
    obs = trainer.data["agents", "observation"][:16]
    moved = obs.clone()
    for j, (d, n) in enumerate(zip(spec.obs_dims, spec.n_greens)):
        lanes = (d - n - 1) // 4
        moved[:, j, lanes:4 * lanes] += 5.0  # vehicles, speed ratio, waiting
    with torch.no_grad():
        torch.testing.assert_close(trainer.actors(moved), trainer.actors(obs))
        acts = trainer.actors(obs)
        assert not torch.allclose(trainer.critics(moved, acts), trainer.critics(obs, acts))
    policy = load_policy(tmp_path / "q" / "policy.pt")
    torch.testing.assert_close(policy.actors.obs_norm.mask, trainer.actor_obs_norm.mask)
    with pytest.raises(ValueError, match=r"actor_features='speed'; valid: \['all', 'counts'"):
        OfflineConfig(actor_features="speed")
    other = dataclasses.replace(spec, observation="queue")
    with pytest.raises(ValueError, match="the dataset's is 'queue'"):
        actor_feature_mask("counts", other)


def test_a_checkpoint_resumes_only_with_the_neighbours_it_was_trained_with(noisy_dataset,
                                                                          tmp_path):
    root, sc = noisy_dataset
    plan = sc.current_plan()
    cfg = short_training(sc, 2, actor_inputs="neighbours")
    OfflineTrainer(root, plan, cfg, tmp_path / "m").train()
    longer = dataclasses.replace(cfg, iterations=4)
    assert OfflineTrainer(root, plan, longer, tmp_path / "m").state.iteration == 2
    ck_path = tmp_path / "m" / "checkpoint.pt"
    ck = torch.load(ck_path, weights_only=True)
    assert ck["actor_inputs"] == [[0, 1], [1, 0, 2], [2, 1, 3], [3, 2, 4], [4, 3]]
    ck["actor_inputs"] = [[0, 2], [1, 0, 2], [2, 1, 3], [3, 2, 4], [4, 3]]  # another net's
    torch.save(ck, ck_path)
    with pytest.raises(ValueError, match="trained with the actor inputs"):
        OfflineTrainer(root, plan, longer, tmp_path / "m")
