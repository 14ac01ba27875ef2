"""Exploration data for the offline stage: episodes of a plan with per-cycle zero-sum noise
(the pipeline's use of it: tests/test_pipeline.py)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from tsc_algos.data import explore
from tsc_env.seeds import EXPLORATION_SEED_BASE, HELDOUT_SEEDS, VALIDATION_SEEDS


def test_exploration_varies_the_greens_every_cycle_on_the_plans_cycle(arterial5, tmp_path):
    sc = dataclasses.replace(arterial5, end_s=arterial5.begin_s + 600, warmup_s=30)
    plan = sc.current_plan()
    ds = explore(str(tmp_path / "x"), sc, plan, episodes=2, noise_s=3.0, workers=1)
    assert len(ds.chunk_ids()) == 2
    seeds = sorted(ds.chunk_info(c)["seed"] for c in ds.chunk_ids())
    assert seeds == [EXPLORATION_SEED_BASE, EXPLORATION_SEED_BASE + 1]
    assert not set(seeds) & (set(HELDOUT_SEEDS) | set(VALIDATION_SEEDS))
    tr, _ = ds.load()
    act, base = tr["agents", "action"].numpy(), tr["agents", "base_action"].numpy()
    assert act.shape[0] >= 6
    # zero-sum: every cycle's greens keep the plan's sum (its cycle), yet differ from the plan
    np.testing.assert_allclose(act.sum(-1), base.sum(-1), atol=1e-6)
    assert np.abs(act - base).max() >= 2.0
    per_cycle = {tuple(np.round(a.ravel(), 3)) for a in act}
    assert len(per_cycle) == act.shape[0]  # no two cycles ran the same greens
    # a rerun records nothing new
    again = explore(str(tmp_path / "x"), sc, plan, episodes=2, noise_s=3.0, workers=1)
    assert again.chunk_ids() == ds.chunk_ids()
    with pytest.raises(ValueError, match="noise_s"):
        explore(str(tmp_path / "y"), sc, plan, episodes=1, noise_s=-1.0)



def test_a_shift_per_episode_gives_each_episode_its_own_plan(arterial5, tmp_path):
    sc = dataclasses.replace(arterial5, end_s=arterial5.begin_s + 600, warmup_s=30)
    plan = sc.current_plan()
    ds = explore(str(tmp_path / "x"), sc, plan, episodes=2, noise_s=0.0, shift_s=4.0, workers=1)
    shifts = []
    for cid in ds.chunk_ids():
        tr, _, info = ds.load_chunk(cid)
        assert info["shift_s"] == 4.0 and info["noise_s"] == 0.0
        act, base = tr["agents", "action"].numpy(), tr["agents", "base_action"].numpy()
        # no per-cycle noise: every cycle of the episode runs the same shifted greens, on the
        # plan's cycle, and they are not the plan's
        np.testing.assert_array_equal(act, np.broadcast_to(act[:1], act.shape))
        np.testing.assert_allclose(act.sum(-1), base.sum(-1), atol=1e-6)
        assert np.abs(act[0] - base[0]).max() >= 1.0
        shifts.append(act[0] - base[0])
    assert np.abs(shifts[0] - shifts[1]).max() >= 1.0  # each episode its own plan
    # the same seeds draw the same shifts
    again = explore(str(tmp_path / "y"), sc, plan, episodes=2, noise_s=0.0, shift_s=4.0,
                    workers=1)
    for cid in ds.chunk_ids():
        np.testing.assert_array_equal(again.load_chunk(cid)[0]["agents", "action"].numpy(),
                                      ds.load_chunk(cid)[0]["agents", "action"].numpy())
    for bad in (-1.0, float("nan")):
        with pytest.raises(ValueError, match="shift_s"):
            explore(str(tmp_path / "z"), sc, plan, episodes=1, shift_s=bad)
    # first_episode: episode 1 recorded alone is the two-episode call's second run (its seed,
    # its draws), so runs of other settings on disjoint episodes can be merged
    second = explore(str(tmp_path / "w"), sc, plan, episodes=1, noise_s=0.0, shift_s=4.0,
                     workers=1, first_episode=1)
    (cid,) = second.chunk_ids()
    assert second.chunk_info(cid)["seed"] == EXPLORATION_SEED_BASE + 1
    np.testing.assert_array_equal(second.load_chunk(cid)[0]["agents", "action"].numpy(),
                                  ds.load_chunk(cid)[0]["agents", "action"].numpy())
    for bad in (-1, 0.5):
        with pytest.raises(ValueError, match="first_episode"):
            explore(str(tmp_path / "z"), sc, plan, episodes=1, first_episode=bad)
