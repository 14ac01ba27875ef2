"""The offline dataset (format, integrity, collection, resume) and its transforms (surrogate reward
clipping, batch augmentation, truncated value targets), on a real 2-cycle SUMO recording.

One small dataset (2 sources x 2 seeds = 4 episodes of 2 cycles) is recorded once per module;
tests that damage a dataset work on a copy of it.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import shutil
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest
import torch
from tensordict import TensorDict

from tsc_algos.data import DatasetError, DatasetSpec, OfflineDataset, PlanSource, collect
from tsc_algos.data.transforms import (
    BatchAugmentation,
    SurrogateRewardClipping,
    truncated_value_targets,
)
from tsc_env.env import CycleSignalEnv

PLAN_CHUNK = "s000-seed0"    # the base plan, SUMO seed 0 (episode id 0)
NOISY_CHUNK = "s001-seed1"   # the noisy plan, SUMO seed 1


# -- fixtures -------------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def scenario(short_arterial5):
    """arterial5, 2 cycles of 150 s after the 60-s warm-up."""
    return dataclasses.replace(short_arterial5, end_s=short_arterial5.begin_s + 300)


@pytest.fixture(scope="module")
def plan(scenario):
    return scenario.current_plan()


def _sources(plan):
    return [PlanSource(plan.to_json()), PlanSource(plan.to_json(), 4.0, "noisy")]


@pytest.fixture(scope="module")
def recorded(tmp_path_factory, scenario, plan):
    root = tmp_path_factory.mktemp("dataset")
    collect(str(root), scenario, _sources(plan), seeds=[0, 1], workers=1)
    return root


@pytest.fixture(scope="module")
def loaded(recorded):
    ds = OfflineDataset.open(recorded)
    tr, st = ds.load()
    return ds, tr, st


@pytest.fixture
def damaged(recorded, tmp_path):
    """A private copy of the recorded dataset, to break."""
    root = tmp_path / "copy"
    shutil.copytree(recorded, root)
    return root


def _chunk_rows(ds: OfflineDataset, tr: TensorDict, chunk_id: str) -> torch.Tensor:
    """Rows of the loaded transitions from a chunk (episodes are renumbered in chunk order)."""
    return torch.nonzero(tr["episode"] == ds.chunk_ids().index(chunk_id)).flatten()


# -- 1. round trip --------------------------------------------------------------------------------

def test_dataset_layout_and_chunk_provenance(loaded, scenario):
    ds, tr, st = loaded
    assert ds.chunk_ids() == ["s000-seed0", "s000-seed1", "s001-seed0", "s001-seed1"]
    n_cycles = (scenario.end_s - scenario.begin_s) // 150
    assert n_cycles == 2
    assert tr.batch_size == torch.Size([4 * n_cycles]) and len(ds) == 4 * n_cycles
    assert st.batch_size[0] == int(tr["trace", "length"].sum())
    info = ds.chunk_info(NOISY_CHUNK)
    assert (info["id"], info["source"], info["noise_s"], info["seed"]) == (
        NOISY_CHUNK, "noisy", 4.0, 1)
    assert info["transitions"] == n_cycles
    assert ds.chunk_info(PLAN_CHUNK)["source"] == "plan"
    # episodes renumbered in chunk order, trace starts re-based onto the concatenated steps
    assert tr["episode"].tolist() == [0, 0, 1, 1, 2, 2, 3, 3]
    assert tr["cycle_index"].tolist() == [0, 1] * 4
    ends = (tr["trace", "start"] + tr["trace", "length"]).tolist()
    assert tr["trace", "start"].tolist() == [0, *ends[:-1]]
    # the noisy source really explored; the fixed plan did not
    plan_rows = _chunk_rows(ds, tr, PLAN_CHUNK)
    noisy_rows = _chunk_rows(ds, tr, NOISY_CHUNK)
    assert torch.equal(tr["agents", "action"][plan_rows], tr["agents", "base_action"][plan_rows])
    assert not torch.equal(tr["agents", "action"][noisy_rows],
                           tr["agents", "base_action"][noisy_rows])


def test_reload_is_identical(recorded):
    a_tr, a_st = OfflineDataset.open(recorded).load()
    b_tr, b_st = OfflineDataset.open(recorded).load()
    assert (a_tr == b_tr).all() and (a_st == b_st).all()
    assert set(a_tr.keys(True, True)) == set(b_tr.keys(True, True))
    for key in a_tr.keys(True, True):
        assert a_tr[key].dtype == b_tr[key].dtype


def test_round_trip_equals_an_independent_env_run(loaded, scenario, plan):
    """Chunk s000-seed0 equals the same episode re-run here through the env, trace on."""
    ds, tr, st = loaded
    env = CycleSignalEnv(scenario, plan=plan, record_trace=True)
    meta = json.loads((ds.root / "metadata.json").read_text())
    A = env.possible_agents
    assert meta["scenario"] == env.scenario.name == scenario.name
    assert meta["agents"] == A
    assert meta["n_greens"] == [env.specs[a].n_greens for a in A]
    assert meta["obs_dims"] == [int(env.observation_space(a).shape[0]) for a in A]
    assert meta["delta_s"] == env.delta_s
    assert ds.spec == DatasetSpec.from_env(env)

    greens = {a: np.asarray(env.base_plan[a].greens_s, np.float32) for a in A}
    rows = _chunk_rows(ds, tr, PLAN_CHUNK)
    D, P = ds.spec.max_obs, ds.spec.max_greens
    try:
        obs, _ = env.reset(seed=0)
        t = 0
        while env.agents:
            next_obs, _, terms, truncs, infos = env.step(greens)
            assert not any(terms.values())
            row = int(rows[t])
            start, length = int(tr["trace", "start"][row]), int(tr["trace", "length"][row])
            C = infos[A[0]]["cycle_s"]
            assert tr["cycle_s"][row].item() == C
            assert tr["next", "truncated"][row].item() == all(truncs.values())
            assert tr["next", "done"][row].item() == all(truncs.values())
            assert not tr["next", "terminated"][row].item()
            assert tr["next", "reward"][row].item() == np.float32(infos[A[0]]["reward_global"])
            for i, a in enumerate(A):
                n_obs, n_g = ds.spec.obs_dims[i], ds.spec.n_greens[i]
                info, trace = infos[a], infos[a]["trace"]
                assert tr["next", "agents", "reward"][row, i, 0].item() == \
                    np.float32(info["reward_local"])
                assert np.array_equal(tr["agents", "action"][row, i, :n_g].numpy(),
                                      info["greens"])
                assert np.array_equal(tr["agents", "base_action"][row, i, :n_g].numpy(),
                                      greens[a])
                assert not tr["agents", "action"][row, i, n_g:].any()
                assert tr["agents", "phase_mask"][row, i].tolist() == \
                    [True] * n_g + [False] * (P - n_g)
                assert np.array_equal(tr["agents", "observation"][row, i, :n_obs].numpy(),
                                      obs[a])
                assert np.array_equal(tr["next", "agents", "observation"][row, i, :n_obs].numpy(),
                                      next_obs[a])
                assert not tr["agents", "observation"][row, i, n_obs:].any()
                assert tr["agents", "observation_mask"][row, i].tolist() == \
                    [True] * n_obs + [False] * (D - n_obs)
                # the steps table is the env's trace
                assert length == len(trace["duration_s"])
                seg = slice(start, start + length)
                assert np.array_equal(st["agents", "observation"][seg, i, :n_obs].numpy(),
                                      trace["observation"])
                assert np.array_equal(st["agents", "green"][seg, i].numpy(), trace["green"])
                assert np.array_equal(st["agents", "reward"][seg, i].numpy(),
                                      trace["reward_local"])
                assert np.array_equal(st["reward"][seg].numpy(), trace["reward_global"])
                assert np.array_equal(st["duration_s"][seg].numpy(), trace["duration_s"])
                assert np.array_equal(st["time_s"][seg].numpy(), trace["time_s"])
                # and the cycle reward is the trace's mean per-step reward (ell = C / delta_s)
                ell = C / env.delta_s
                assert math.isclose(float(st["agents", "reward"][seg, i].double().sum()) / ell,
                                    info["reward_local"], rel_tol=1e-5, abs_tol=1e-3)
            assert math.isclose(float(st["reward"][seg].double().sum()) / ell,
                                infos[A[0]]["reward_global"], rel_tol=1e-5, abs_tol=1e-3)
            obs = next_obs
            t += 1
        assert t == len(rows)
    finally:
        env.close()


# -- 2. truncated / corrupted datasets ------------------------------------------------------------

def test_missing_dataset_is_a_dataset_error(tmp_path):
    with pytest.raises(DatasetError, match=r"metadata\.json"):
        OfflineDataset.open(tmp_path / "nowhere")


@pytest.mark.parametrize("text, field", [
    ("", r"metadata\.json"),
    ('{"format": "tsc-dataset/1", "scen', r"metadata\.json"),
    ('{"format": "tsc-dataset/0", "scenario": "arterial5"}', "format"),
    ('{"format": "tsc-dataset/1", "agents": ["J1"], "n_greens": [5], "obs_dims": [46], '
     '"delta_s": 5}', "scenario"),
    ('{"format": "tsc-dataset/1", "scenario": "arterial5", "agents": ["J1"], "n_greens": [5], '
     '"obs_dims": [46], "delta_s": "five"}', "five"),
])
def test_corrupted_metadata_is_a_dataset_error(damaged, text, field):
    (damaged / "metadata.json").write_text(text)
    with pytest.raises(DatasetError, match=field):
        OfflineDataset.open(damaged).load()


def test_binary_garbage_metadata_is_a_dataset_error(damaged):
    (damaged / "metadata.json").write_bytes(b"\xff\xfe\x00\x01garbage")
    with pytest.raises(DatasetError, match="metadata"):
        OfflineDataset.open(damaged)


@pytest.mark.parametrize("text", ["[1, 2]", "null"])
def test_non_object_metadata_is_a_dataset_error(damaged, text):
    (damaged / "metadata.json").write_text(text)
    with pytest.raises(DatasetError, match="metadata"):
        OfflineDataset.open(damaged)


@pytest.mark.parametrize("changes", [{"n_greens": [5, 3, 2, 2]}, {"obs_dims": [46]},
                                     {"agents": [], "n_greens": [], "obs_dims": []}])
def test_inconsistent_metadata_lists_are_a_dataset_error(damaged, changes):
    meta = json.loads((damaged / "metadata.json").read_text())
    meta.update(changes)
    (damaged / "metadata.json").write_text(json.dumps(meta))
    with pytest.raises(DatasetError):
        OfflineDataset.open(damaged).load()


@pytest.mark.parametrize("key, delta", [("transitions", 1), ("steps", -1)])
def test_chunk_json_sizes_that_disagree_are_a_dataset_error(damaged, key, delta):
    path = damaged / "chunks" / NOISY_CHUNK / "chunk.json"
    info = json.loads(path.read_text())
    info[key] += delta
    path.write_text(json.dumps(info))
    with pytest.raises(DatasetError, match=NOISY_CHUNK):
        OfflineDataset.open(damaged).load()


@pytest.mark.parametrize("rel", ["chunk.json", "transitions/meta.json", "steps/agents/meta.json"])
def test_deleted_chunk_bookkeeping_is_a_dataset_error(damaged, rel):
    (damaged / "chunks" / NOISY_CHUNK / rel).unlink()
    with pytest.raises(DatasetError, match=NOISY_CHUNK):
        OfflineDataset.open(damaged).load()


def test_corrupted_chunk_json_is_a_dataset_error(damaged):
    (damaged / "chunks" / NOISY_CHUNK / "chunk.json").write_text('{"id": "s00')
    with pytest.raises(DatasetError, match=NOISY_CHUNK):
        OfflineDataset.open(damaged).load()


@pytest.mark.parametrize("rel", ["transitions/agents/observation.memmap", "steps/reward.memmap"])
def test_deleted_memmap_is_a_dataset_error(damaged, rel):
    (damaged / "chunks" / NOISY_CHUNK / rel).unlink()
    with pytest.raises(DatasetError, match=NOISY_CHUNK):
        OfflineDataset.open(damaged).load()


@pytest.mark.parametrize("rel, size", [("transitions/agents/observation.memmap", "half"),
                                       ("transitions/next/agents/reward.memmap", "minus4"),
                                       ("steps/reward.memmap", "empty")])
def test_truncated_memmap_is_a_dataset_error(damaged, rel, size):
    path = damaged / "chunks" / NOISY_CHUNK / rel
    full = path.stat().st_size
    os.truncate(path, {"half": full // 2, "minus4": full - 4, "empty": 0}[size])
    with pytest.raises(DatasetError, match=NOISY_CHUNK):
        OfflineDataset.open(damaged).load()


def test_create_with_another_spec_is_a_dataset_error(recorded):
    spec = OfflineDataset.open(recorded).spec
    assert OfflineDataset.create(recorded, spec).spec == spec  # same spec: reopened
    for other in (dataclasses.replace(spec, scenario="grid4x4"),
                  dataclasses.replace(spec, delta_s=10),
                  dataclasses.replace(spec, obs_dims=(4,) * len(spec.agents))):
        with pytest.raises(DatasetError, match="another"):
            OfflineDataset.create(recorded, other)


def test_collect_into_a_dataset_of_another_spec_is_a_dataset_error(damaged, scenario, plan):
    with pytest.raises(DatasetError):
        collect(str(damaged), scenario, _sources(plan), seeds=[0], workers=1,
                env_kwargs={"delta_s": 10})


def test_chunk_with_wrong_shapes_is_a_dataset_error(damaged):
    meta = json.loads((damaged / "metadata.json").read_text())
    meta["obs_dims"] = [d + 1 for d in meta["obs_dims"]]
    (damaged / "metadata.json").write_text(json.dumps(meta))
    with pytest.raises(DatasetError, match="s000-seed0"):
        OfflineDataset.open(damaged).load()


def test_empty_dataset_is_a_dataset_error(tmp_path, recorded):
    ds = OfflineDataset.create(tmp_path / "empty", OfflineDataset.open(recorded).spec)
    assert ds.chunk_ids() == [] and len(ds) == 0
    with pytest.raises(DatasetError, match="no transitions"):
        ds.load()


# -- 3. interrupted collection --------------------------------------------------------------------

_KILLED_COLLECT = textwrap.dedent("""
    import dataclasses, os, sys, time
    import tsc_algos.data.dataset as dataset
    from tsc_algos.data import PlanSource, collect
    from tsc_env.scenarios import get_scenario

    root, begin, end, warmup = sys.argv[1], *map(int, sys.argv[2:5])
    sc = dataclasses.replace(get_scenario("arterial5"), begin_s=begin, end_s=end, warmup_s=warmup)
    plan = sc.current_plan()

    class SlowRename:  # the second chunk hangs between writing its files and the rename
        calls = 0
        def __getattr__(self, name):
            return getattr(os, name)
        def replace(self, src, dst):
            SlowRename.calls += 1
            if SlowRename.calls >= 2:
                print("IN FLIGHT", flush=True)
                time.sleep(120)
            os.replace(src, dst)

    dataset.os = SlowRename()
    collect(root, sc, [PlanSource(plan.to_json()), PlanSource(plan.to_json(), 4.0, "noisy")],
            seeds=[0, 1, 2, 3], workers=1)
""")


def test_interrupted_collection_loses_nothing_and_resumes(tmp_path, scenario, plan):
    root = tmp_path / "ds"
    chunks = root / "chunks"
    proc = subprocess.Popen(
        [sys.executable, "-c", _KILLED_COLLECT, str(root), str(scenario.begin_s),
         str(scenario.end_s), str(scenario.warmup_s)],
        cwd=str(Path(__file__).resolve().parents[1]), stdout=subprocess.PIPE,
        stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 45
        while time.monotonic() < deadline and proc.poll() is None:
            names = [p.name for p in chunks.iterdir()] if chunks.exists() else []
            if "s000-seed0" in names and any(n.startswith(".s000-seed1.") for n in names):
                break
            time.sleep(0.02)
        assert proc.poll() is None, f"collection ended before the kill: {proc.communicate()}"
        proc.kill()
    finally:
        if proc.poll() is None:
            proc.kill()
        proc.wait(timeout=10)
    # what was written survives: one complete chunk, one half-written temp dir that is no chunk
    leftovers = sorted(p.name for p in chunks.iterdir())
    temps = [n for n in leftovers if n.startswith(".")]
    assert temps and all(n.startswith(".s000-seed1.") for n in temps)
    assert any((chunks / t / "transitions").exists() for t in temps)  # killed mid-chunk
    ds = OfflineDataset.open(root)
    assert ds.chunk_ids() == ["s000-seed0"]
    tr, st = ds.load()
    assert tr.batch_size[0] == len(ds) == 2
    assert st.batch_size[0] == int(tr["trace", "length"].sum())

    kept = chunks / "s000-seed0"
    memmap = kept / "transitions" / "agents" / "observation.memmap"
    before = {p: (p.stat().st_mtime_ns, p.stat().st_ino, p.read_bytes())
              for p in (kept / "chunk.json", memmap)}
    time.sleep(0.01)
    collect(str(root), scenario, _sources(plan), seeds=[0, 1, 2, 3], workers=1)
    ds = OfflineDataset.open(root)
    assert ds.chunk_ids() == sorted(f"s{i:03d}-seed{s}" for i in range(2) for s in range(4))
    after = {p: (p.stat().st_mtime_ns, p.stat().st_ino, p.read_bytes()) for p in before}
    assert after == before
    tr, _ = ds.load()
    assert tr.batch_size[0] == len(ds) == 16
    # a resumed chunk equals the one an uninterrupted collection records
    fresh = collect(str(tmp_path / "fresh"), scenario, _sources(plan), seeds=[1], workers=1)
    a = fresh.iter_chunks()
    b = {info["id"]: (t, s) for t, s, info in ds.iter_chunks()}
    for t_f, s_f, info in a:
        t_r, s_r = b[info["id"]]
        assert (t_f == t_r).all() and (s_f == s_r).all()
    # and collecting again writes nothing
    stamps = {c: (chunks / c / "chunk.json").stat().st_mtime_ns for c in ds.chunk_ids()}
    collect(str(root), scenario, _sources(plan), seeds=[0, 1, 2, 3], workers=1)
    assert stamps == {c: (chunks / c / "chunk.json").stat().st_mtime_ns for c in ds.chunk_ids()}


def test_write_chunk_never_overwrites(damaged, loaded):
    ds, tr, st = loaded
    target = OfflineDataset.open(damaged)
    path = damaged / "chunks" / PLAN_CHUNK / "chunk.json"
    text = path.read_text()
    rows = _chunk_rows(ds, tr, NOISY_CHUNK)
    target.write_chunk(PLAN_CHUNK, tr[rows].clone(), st[:3].clone(), {"source": "other"})
    assert path.read_text() == text
    assert not [p for p in (damaged / "chunks").iterdir() if p.name.startswith(".")]


# -- 4. surrogate reward clipping -----------------------------------------------------------------

def _src_batch():
    r_local = torch.tensor([[[-10.0], [-1.0], [-7.0]],
                            [[-2.0], [-9.0], [-3.0]],
                            [[-6.0], [-4.0], [-0.5]],
                            [[-8.0], [-5.0], [-12.0]]])     # [T=4, N=3, 1]
    r_global = torch.tensor([[-20.0], [-15.0], [-11.0], [-30.0]])  # [T, 1]
    td = TensorDict({"next": TensorDict({
        "agents": TensorDict({"reward": r_local}, batch_size=[4, 3]),
        "reward": r_global}, batch_size=[4])}, batch_size=[4])
    return r_local, r_global, td


def test_src_formula_exactly():
    r_local, r_global, td = _src_batch()
    clip = torch.tensor([-7.0, -4.5, -2.0])
    for alpha in (0.0, 0.25, 0.5, 0.9):
        src = SurrogateRewardClipping(clip, alpha=alpha)
        out = src(td.clone())[("next", "agents", "reward_src")]
        assert out.shape == (4, 3, 1)
        for t in range(4):
            for i in range(3):
                rl, rg, c = r_local[t, i, 0].item(), r_global[t, 0].item(), clip[i].item()
                assert out[t, i, 0].item() == pytest.approx(
                    alpha * rg + (1 - alpha) * min(rl, c), abs=1e-6)
        # an unbatched transition gives the same
        one = src.surrogate(r_local[2], r_global[2])
        assert torch.allclose(one, out[2])
    # alpha = 0: the clipped local reward; the clip is active somewhere and not everywhere
    out = SurrogateRewardClipping(clip, alpha=0.0)(td.clone())[("next", "agents", "reward_src")]
    assert (out != r_local).any() and (out == r_local).any()


@pytest.mark.parametrize("quantile, q", [("median", 0.5), ("q3", 0.75), ("third_quartile", 0.75),
                                         (0.1, 0.1)])
def test_src_fit_is_the_per_agent_quantile(quantile, q):
    r_local, _, _ = _src_batch()
    src = SurrogateRewardClipping.fit(r_local, quantile)
    by_hand = torch.stack([torch.quantile(r_local[:, i, 0], q) for i in range(3)])
    assert torch.allclose(src.clip, by_hand)
    assert torch.allclose(SurrogateRewardClipping.fit(r_local[..., 0], quantile).clip, by_hand)
    if quantile == "median":  # 4 values: midpoint of the two middle ones
        assert src.clip.tolist() == [-7.0, -4.5, -5.0]


def test_src_alpha_one_is_the_global_reward():
    r_local, r_global, td = _src_batch()
    src = SurrogateRewardClipping.fit(r_local, "q3", alpha=1.0)
    out = src(td)[("next", "agents", "reward_src")]
    assert torch.equal(out, r_global[:, None, :].expand(4, 3, 1))


def test_src_invalid_alpha_and_quantile():
    for alpha in (-0.1, 1.5, float("nan")):
        with pytest.raises(ValueError, match="alpha"):
            SurrogateRewardClipping(torch.zeros(3), alpha=alpha)
        with pytest.raises(ValueError, match="alpha"):
            SurrogateRewardClipping.fit(torch.zeros(4, 3), alpha=alpha)
    for quantile in ("q5", "mean", 1.5, -0.1):
        with pytest.raises(ValueError, match="quantile"):
            SurrogateRewardClipping.fit(torch.zeros(4, 3), quantile)


def test_src_through_the_replay_buffer(loaded):
    ds, tr, _ = loaded
    src = SurrogateRewardClipping.fit(tr["next", "agents", "reward"], "median", alpha=0.3)
    rb = ds.as_replay_buffer(6, transform=src, seed=0)
    assert len(rb) == tr.batch_size[0]
    batch = rb.sample()
    assert batch.batch_size == torch.Size([6])
    out = batch["next", "agents", "reward_src"]
    assert out.shape == (6, len(ds.spec.agents), 1)
    r_l, r_g = batch["next", "agents", "reward"], batch["next", "reward"]
    expect = 0.3 * r_g[:, None, :] + 0.7 * torch.minimum(r_l, src.clip[None, :, None])
    assert torch.allclose(out, expect)
    # the sampled rewards are the dataset's
    assert all(any(torch.equal(r_l[b], tr["next", "agents", "reward"][t]) for t in range(len(tr)))
               for b in range(6))


# -- 5. batch augmentation ------------------------------------------------------------------------

def _expected_augmentations(tr: TensorDict, d: int) -> list[int]:
    """By hand from the executed greens (not the trace): every cycle starts green 1 at each
    intersection, so sampling step k (at k*d s) is in every first green iff k*d < the shortest
    first green m; the valid starts are k = 1 .. ceil(m / d) - 1."""
    first = tr["agents", "action"][:, :, 0].min(dim=1).values.numpy()
    return [math.ceil(m / d) - 1 for m in first.tolist()]


def test_batch_augmentation_count_on_a_hand_made_trace():
    """Three cycles, two agents, 5-s sampling steps, phase index per step written by hand:
    cycle 0 leaves agent 1's green 1 at step 2 (k = 1 only), cycle 1 has agent 0 in a transition
    at step 1 (none), cycle 2 stays in both first greens for steps 0..3 (k = 1, 2, 3)."""
    green = torch.tensor([[0, 0], [0, 0], [0, -1], [1, -1],
                          [0, 0], [-1, 0], [0, 1],
                          [0, 0], [0, 0], [0, 0], [0, 0], [1, 1], [1, 1]])
    K, N, T, D = green.shape[0], 2, 3, 2
    steps = TensorDict({
        "agents": TensorDict({"green": green, "observation": torch.arange(K * N * D).reshape(
            K, N, D).float(), "reward": -torch.ones(K, N)}, batch_size=[K, N]),
        "duration_s": torch.full((K,), 5.0), "reward": -torch.arange(K).float()},
        batch_size=[K])
    tr = TensorDict({
        "agents": TensorDict({"observation": torch.zeros(T, N, D),
                              "action": torch.tensor([[[12.0, 3], [8, 3]], [[30, 3], [30, 3]],
                                                      [[24, 3], [21, 3]]])},
                             batch_size=[T, N]),
        "next": TensorDict({"reward": torch.zeros(T, 1), "agents": TensorDict(
            {"reward": torch.zeros(T, N, 1)}, batch_size=[T, N])}, batch_size=[T]),
        "trace": TensorDict({"start": torch.tensor([0, 4, 7]), "length": torch.tensor([4, 3, 6])},
                            batch_size=[T]),
        "cycle_s": torch.tensor([[20.0], [15.0], [30.0]]),
    }, batch_size=[T])
    ba = BatchAugmentation(5)
    out = ba.expand(tr, steps)
    assert out.batch_size[0] == 3 + 1 + 0 + 3 == 7
    assert ba.factor == 7 / 3
    assert out["augment_k"].tolist() == [0, 0, 0, 1, 1, 2, 3]
    assert out["trace", "start"].tolist() == [0, 4, 7, 1, 8, 9, 10]
    assert out["cycle_s"].reshape(-1).tolist() == [20, 15, 30, 15, 25, 20, 15]
    assert out["agents", "action"][3:, :, 0].tolist() == [[7, 3], [19, 16], [14, 11], [9, 6]]
    # global reward of cycle 2 from step 2 on: steps 9..12 waited 9+10+11+12 s over 4 steps
    assert out["next", "reward"][5].item() == -(9 + 10 + 11 + 12) / 4


def test_batch_augmentation_keeps_only_the_shifts_every_agent_is_in_its_first_green():
    """Three cycles of two agents whose first greens end at different steps: a shift k is kept
    while *both* are still in their first green, and shortens both first greens by k delta."""
    green = torch.tensor([[0, 0], [0, 0], [0, -1], [1, -1],
                          [0, 0], [-1, 0], [0, 1],
                          [0, 0], [0, 0], [0, 0], [0, 0], [1, 1], [1, 1]])
    K, N, T, D = green.shape[0], 2, 3, 2
    steps = TensorDict({
        "agents": TensorDict({"green": green, "observation": torch.arange(K * N * D).reshape(
            K, N, D).float(), "reward": -torch.ones(K, N)}, batch_size=[K, N]),
        "duration_s": torch.full((K,), 5.0), "reward": -torch.arange(K).float()},
        batch_size=[K])
    tr = TensorDict({
        "agents": TensorDict({"observation": torch.zeros(T, N, D),
                              "action": torch.tensor([[[12.0, 3], [8, 3]], [[30, 3], [30, 3]],
                                                      [[24, 3], [21, 3]]])},
                             batch_size=[T, N]),
        "next": TensorDict({"reward": torch.zeros(T, 1), "agents": TensorDict(
            {"reward": torch.zeros(T, N, 1)}, batch_size=[T, N])}, batch_size=[T]),
        "trace": TensorDict({"start": torch.tensor([0, 4, 7]), "length": torch.tensor([4, 3, 6])},
                            batch_size=[T]),
        "cycle_s": torch.tensor([[20.0], [15.0], [30.0]]),
    }, batch_size=[T])
    ba = BatchAugmentation(5)
    out = ba.expand(tr, steps)
    # cycle 0: both in green 0 through step 1: k = 1; cycle 1: agent 0 leaves at step 1: none;
    # cycle 2: both through step 3: k = 1, 2, 3
    assert ba.count(tr, steps) == out.batch_size[0] == 3 + 1 + 3
    assert out["augment_k"].tolist() == [0, 0, 0, 1, 1, 2, 3]
    assert out["trace", "start"].tolist() == [0, 4, 7, 1, 8, 9, 10]
    assert out["agents", "action"][3:].tolist() == [
        [[7, 3], [3, 3]], [[19, 3], [16, 3]], [[14, 3], [11, 3]], [[9, 3], [6, 3]]]
    assert out["cycle_s"].reshape(-1).tolist() == [20, 15, 30, 15, 25, 20, 15]
    assert "augment_valid" not in out["agents"]


def test_batch_augmentation(loaded):
    ds, tr, st = loaded
    d = ds.spec.delta_s
    T = tr.batch_size[0]
    ba = BatchAugmentation(d)
    out = ba.expand(tr, st)
    green = st["agents", "green"].numpy()
    expected = _expected_augmentations(tr, d)
    # the base plan's shortest first green is J1's 12 s: k = 1, 2 (2 rows) on each of its 4
    # cycles (2 seeds x 2 cycles); the noisy plan's vary
    base_rows = torch.cat([_chunk_rows(ds, tr, PLAN_CHUNK), _chunk_rows(ds, tr, "s000-seed1")])
    assert d == 5 and len(base_rows) == 4
    assert [expected[t] for t in base_rows.tolist()] == [2, 2, 2, 2]
    assert len(set(expected)) > 1  # the noisy plans differ
    assert out.batch_size[0] == T + sum(expected)
    assert ba.factor == pytest.approx(out.batch_size[0] / T)
    originals = out[:T]
    assert (originals["augment_k"] == 0).all()
    assert (originals.exclude("augment_k") == tr).all()
    aug = out[T:]
    assert (aug["augment_k"] >= 1).all()
    by_key = {(int(tr["episode"][t]), int(tr["cycle_index"][t])): t for t in range(T)}
    seen = {t: [] for t in range(T)}
    for r in range(aug.batch_size[0]):
        row = aug[r]
        k = int(row["augment_k"])
        t = by_key[(int(row["episode"]), int(row["cycle_index"]))]
        seen[t].append(k)
        start, length = int(tr["trace", "start"][t]), int(tr["trace", "length"][t])
        C = float(tr["cycle_s"][t])
        # never crossing into the second green
        assert (green[start:start + k + 1] == 0).all()
        ell = (C - k * d) / d
        r_g = st["reward"][start + k:start + length].double().numpy()
        r_l = st["agents", "reward"][start + k:start + length].double().numpy()
        assert row["next", "reward"].item() == pytest.approx(-(-r_g).sum() / ell, rel=1e-5)
        assert np.allclose(row["next", "agents", "reward"][:, 0].numpy(),
                           -(-r_l).sum(axis=0) / ell, rtol=1e-5)
        assert torch.equal(row["agents", "observation"], st["agents", "observation"][start + k])
        act, orig = row["agents", "action"], tr["agents", "action"][t]
        assert torch.equal(act[:, 0], orig[:, 0] - k * d)
        assert torch.equal(act[:, 1:], orig[:, 1:])
        assert (act[:, 0] > 0).all()
        assert row["cycle_s"].item() == C - k * d
        assert int(row["trace", "start"]) == start + k
        assert int(row["trace", "length"]) == length - k
        assert torch.equal(row["next", "agents", "observation"],
                           tr["next", "agents", "observation"][t])
        assert torch.equal(row["agents", "base_action"], tr["agents", "base_action"][t])
    for t in range(T):
        assert sorted(seen[t]) == list(range(1, expected[t] + 1))


def test_batch_augmentation_as_a_replay_transform_writes_the_expansion(loaded):
    """BA's inverse pass runs on extend: the buffer stores the originals and their shifts,
    exactly what expand() gives, count() sizes the storage, and sampling returns stored rows."""
    ds, tr, st = loaded
    ba = BatchAugmentation(ds.spec.delta_s, steps=st)
    want = BatchAugmentation(ds.spec.delta_s).expand(tr, st)
    assert ba.count(tr) == want.batch_size[0] > tr.batch_size[0]
    rb = ds.as_replay_buffer(5, transitions=tr, transform=ba, seed=0,
                             storage_size=ba.count(tr))
    assert len(rb) == want.batch_size[0] and ba.factor == want.batch_size[0] / tr.batch_size[0]
    assert (rb.storage[:].exclude("index") == want).all()
    b = rb.sample()
    assert (b.exclude("index") == want[b["index"]]).all()
    # a storage too small for what the transform writes is refused (never wrapped round)
    with pytest.raises(ValueError, match="storage_size"):
        ds.as_replay_buffer(5, transitions=tr, transform=BatchAugmentation(ds.spec.delta_s,
                                                                           steps=st))
    with pytest.raises(ValueError, match="steps table"):
        BatchAugmentation(ds.spec.delta_s).inv(tr)


def test_batch_augmentation_without_first_green_steps_is_identity(loaded):
    ds, tr, st = loaded
    st = st.clone()
    st["agents", "green"][tr["trace", "start"]] = -1  # every cycle starts outside green 0
    ba = BatchAugmentation(ds.spec.delta_s)
    out = ba.expand(tr, st)
    assert out.batch_size == tr.batch_size and ba.factor == 1.0
    assert (out["augment_k"] == 0).all()


# -- 6. truncated value targets -------------------------------------------------------------------

def _phases_by_hand(g: np.ndarray) -> np.ndarray:
    """Phase code of each step: green i, or for a transition step the green before it."""
    ph = g.copy()
    for j in range(g.shape[1]):
        current = None
        for k in range(g.shape[0]):
            if g[k, j] >= 0:
                current = g[k, j]
            assert current is not None, "a cycle that starts in a transition"
            ph[k, j] = current
    return ph


def test_truncated_value_targets(loaded):
    ds, tr, st = loaded
    vt = truncated_value_targets(tr, st, ds.spec.n_greens)
    S, N = st.batch_size[0], len(ds.spec.agents)
    assert vt.batch_size[0] == S
    assert vt["step"].tolist() == list(range(S))
    lengths = tr["trace", "length"].tolist()
    assert vt["transition"].tolist() == [t for t, n in enumerate(lengths) for _ in range(n)]
    r_loc = st["agents", "reward"].double().numpy()
    r_glob = st["reward"].double().numpy()
    green = st["agents", "green"].numpy()
    assert (green == -1).any()  # the transitions are exercised
    checked = 0
    for t in range(tr.batch_size[0]):
        start, length = int(tr["trace", "start"][t]), lengths[t]
        g = green[start:start + length]
        ph = _phases_by_hand(g)
        for k in range(length):
            m = start + k
            assert vt["agents", "phase"][m].tolist() == ph[k].tolist()
            for j in range(N):
                # the phase ends where the next green starts (or at the cycle's end)
                end = next((e for e in range(k + 1, length) if 0 <= g[e, j] != ph[k, j]), length)
                exp_l = r_loc[start + k:start + end, j].mean()
                exp_g = r_glob[start + k:start + end].mean()
                assert vt["agents", "target_local"][m, j].item() == pytest.approx(exp_l, rel=1e-5,
                                                                                  abs=1e-4)
                assert vt["agents", "target_global"][m, j].item() == pytest.approx(exp_g,
                                                                                   rel=1e-5,
                                                                                   abs=1e-4)
                checked += 1
    assert checked == S * N
    # a transition step right after green i counts in phase i: J1's first "-1" step
    j1 = green[:lengths[0], 0]
    k = int(np.nonzero(j1 == -1)[0][0])
    assert vt["agents", "phase"][k, 0].item() == j1[k - 1] >= 0


# -- 7. CLI info, merge, split --------------------------------------------------------------------

def test_cli_data_info_json(recorded, loaded, capsys):
    from tsc_algos.cli import main

    ds, tr, _ = loaded
    assert main(["data", "info", str(recorded), "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["transitions"] == tr.batch_size[0] == len(ds)
    assert info["episodes"] == len(ds.chunk_ids()) == 4
    assert info["sources"] == {"plan": 2, "noisy": 2}
    assert info["scenario"] == ds.spec.scenario
    assert info["agents"] == list(ds.spec.agents)
    assert info["n_greens"] == list(ds.spec.n_greens)
    r_g = tr["next", "reward"].double()
    assert info["reward_global"]["mean"] == pytest.approx(float(r_g.mean()))
    assert info["reward_global"]["min"] == pytest.approx(float(r_g.min()))
    assert info["cycle_s"]["min"] == info["cycle_s"]["max"] == 150.0


def test_cli_data_info_on_a_broken_dataset(damaged, capsys):
    from tsc_algos.cli import main

    path = damaged / "chunks" / NOISY_CHUNK / "chunk.json"
    info = json.loads(path.read_text())
    info["steps"] += 1
    path.write_text(json.dumps(info))
    assert main(["data", "info", str(damaged), "--json"]) == 2
    captured = capsys.readouterr()
    assert NOISY_CHUNK in captured.out + captured.err


def _chunks_by_id(ds):
    return {info["id"]: (t, s) for t, s, info in ds.iter_chunks()}


def test_split_partitions_and_merge_restores(recorded, tmp_path):
    ds = OfflineDataset.open(recorded)
    a, b = ds.split(tmp_path / "a", tmp_path / "b", fraction=0.5, seed=3)
    ids_a, ids_b = set(a.chunk_ids()), set(b.chunk_ids())
    assert len(ids_a) == len(ids_b) == 2
    assert not ids_a & ids_b and ids_a | ids_b == set(ds.chunk_ids())
    assert a.spec == b.spec == ds.spec
    assert len(a) + len(b) == len(ds)
    a2, _ = ds.split(tmp_path / "a2", tmp_path / "b2", fraction=0.5, seed=3)
    assert a2.chunk_ids() == a.chunk_ids()  # deterministic in the seed
    one, rest = ds.split(tmp_path / "one", tmp_path / "rest", fraction=0.25)
    assert (len(one.chunk_ids()), len(rest.chunk_ids())) == (1, 3)

    merged = OfflineDataset.merge(tmp_path / "m", [a, b])
    assert merged.spec == ds.spec
    assert merged.chunk_ids() == sorted([f"m0-{c}" for c in ids_a] + [f"m1-{c}" for c in ids_b])
    assert len(merged) == len(ds)
    original, copy = _chunks_by_id(ds), _chunks_by_id(merged)
    assert set(copy) == set(original)
    for cid, (t, s) in original.items():
        assert (copy[cid][0] == t).all() and (copy[cid][1] == s).all()
    tr, st = merged.load()
    assert st.batch_size[0] == int(tr["trace", "length"].sum())
    # merging a dataset with itself keeps both copies
    twice = OfflineDataset.merge(tmp_path / "twice", [ds, ds])
    assert len(twice.chunk_ids()) == 8 and len(twice) == 2 * len(ds)


def test_merge_of_different_specs_is_a_dataset_error(recorded, tmp_path):
    ds = OfflineDataset.open(recorded)
    other = OfflineDataset.create(tmp_path / "other", dataclasses.replace(ds.spec, delta_s=10))
    with pytest.raises(DatasetError, match="different specs"):
        OfflineDataset.merge(tmp_path / "m", [ds, other])
    with pytest.raises(DatasetError):
        OfflineDataset.merge(tmp_path / "none", [])
