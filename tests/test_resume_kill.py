"""Runs killed with SIGKILL resume from their last checkpoint to the uninterrupted result.

Each test starts the real work in a subprocess (NES with a process pool, data collection with a
process pool, offline MADDPG training), kills it with SIGKILL mid-run (the whole process group,
workers included, as a killed job or a lost machine would be), reruns it, and compares everything
it wrote with an uninterrupted run of the same seed: the same plan, the same dataset (chunk ids,
contents, episode count, nothing twice), the same log rows, the same training curve.
The reruns and the references run in this process (torch with one thread, as in the
subprocesses, so that the numbers are bit for bit comparable).
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest
import torch
from conftest import paper_config

from tsc_algos.data import OfflineDataset, PlanSource, collect
from tsc_algos.maddpg import OfflineTrainer
from tsc_algos.nes import NESConfig
from tsc_algos.nes.run import run_nes
from tsc_env.plan import SignalPlan

REPO = Path(__file__).resolve().parents[1]

_PRELUDE = """
import dataclasses, json, os, signal, sys
import torch
torch.set_num_threads(1)
from tsc_env.scenarios import get_scenario
end, warmup = int(sys.argv[1]), int(sys.argv[2])
sc = dataclasses.replace(get_scenario("arterial5"), end_s=end, warmup_s=warmup)
"""


@pytest.fixture(scope="module")
def tiny(arterial5):
    """arterial5, two 150-s cycles after a 30-s warm-up."""
    return dataclasses.replace(arterial5, end_s=arterial5.begin_s + 300, warmup_s=30)


@contextlib.contextmanager
def one_thread():
    n = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        yield
    finally:
        torch.set_num_threads(n)


# A fixed kill point for runs with worker pools (spawned interpreters, which a patch made in the
# parent would not reach): this sitecustomize, put on the child's PYTHONPATH (so every worker
# loads it too), SIGKILLs the whole process group right after the dataset chunk whose id starts
# with $TSC_TEST_KILL_AFTER_CHUNK has been written, whichever process wrote it.
_KILL_HOOK = """
import os, signal
_prefix = os.environ.get("TSC_TEST_KILL_AFTER_CHUNK")
if _prefix:
    from tsc_algos.data import dataset as _ds
    _real = _ds.OfflineDataset.write_chunk

    def _write_chunk(self, chunk_id, *args, **kwargs):
        out = _real(self, chunk_id, *args, **kwargs)
        if chunk_id.startswith(_prefix):
            os.killpg(os.getpgid(0), signal.SIGKILL)
        return out

    _ds.OfflineDataset.write_chunk = _write_chunk
"""


def kill_after_chunk(tmp_path: Path, prefix: str) -> dict[str, str]:
    """Environment for :func:`start`: the child dies right after writing chunk ``prefix...``."""
    hook = tmp_path / "kill_hook"
    hook.mkdir(exist_ok=True)
    (hook / "sitecustomize.py").write_text(_KILL_HOOK)
    path = os.pathsep.join(p for p in (str(hook), os.environ.get("PYTHONPATH")) if p)
    return {"PYTHONPATH": path, "TSC_TEST_KILL_AFTER_CHUNK": prefix}


def start(script: str, sc, *args, env: dict[str, str] | None = None) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-c", textwrap.dedent(_PRELUDE + script),
                             str(sc.end_s), str(sc.warmup_s), *map(str, args)],
                            cwd=str(REPO), start_new_session=True,
                            env={**os.environ, **(env or {})},
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def kill_when(proc: subprocess.Popen, ready, timeout_s: float = 300) -> None:
    """SIGKILL the process group of ``proc`` as soon as ``ready()`` holds."""
    failure = None
    try:
        deadline = time.monotonic() + timeout_s
        while not ready():
            if proc.poll() is not None:
                failure = f"the run ended (rc {proc.returncode}) before the kill"
                break
            if time.monotonic() > deadline:
                failure = "the run never reached the kill point"
                break
            time.sleep(0.01)
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGKILL)
        _, err = proc.communicate(timeout=30)
    if failure:
        pytest.fail(f"{failure}:\n{err[-3000:]}")
    assert proc.returncode == -signal.SIGKILL, err[-3000:]


def chunk_ids(root: Path) -> list[str]:
    d = root / "chunks"
    return sorted(p.name for p in d.iterdir() if not p.name.startswith(".")) if d.exists() else []


def assert_same_dataset(got: Path, want: Path) -> None:
    a, b = OfflineDataset.open(got), OfflineDataset.open(want)
    assert a.spec == b.spec
    assert a.chunk_ids() == b.chunk_ids()
    for (tr_a, st_a, info_a), (tr_b, st_b, info_b) in zip(a.iter_chunks(), b.iter_chunks()):
        assert info_a == info_b
        assert (tr_a == tr_b).all() and (st_a == st_b).all()
    tr, _ = a.load()
    assert tr.batch_size[0] == len(a) == len(b)
    ids = [a.chunk_info(c)["episode"] for c in a.chunk_ids()]
    assert len(set(ids)) == len(ids)  # no episode twice


# -- NES ------------------------------------------------------------------------------------------

NES = NESConfig(budget=8, pairs=2, sigma=4.0, lr=20.0, seed=3, eval_seeds=(77,))

_NES_SCRIPT = """
from tsc_algos.nes import NESConfig
from tsc_algos.nes.run import run_nes
cfg = NESConfig(budget=8, pairs=2, sigma=4.0, lr=20.0, seed=3, eval_seeds=(77,))
run_nes(sc, sys.argv[3], cfg, evaluator="process", workers=2)
"""


def test_nes_killed_mid_generation_resumes_to_the_uninterrupted_run(tiny, tmp_path):
    out = tmp_path / "killed"
    # after generation 0's checkpoint, while generation 1's queries are being recorded: the
    # child kills itself (and its pool) once the first chunk of generation 1 is written
    proc = start(_NES_SCRIPT, tiny, out, env=kill_after_chunk(tmp_path, "g0001-"))
    kill_when(proc, lambda: proc.poll() is not None)
    assert any(c.startswith("g0001-") for c in chunk_ids(out / "dataset"))
    saved = json.loads((out / "checkpoint.json").read_text())["state"]
    assert saved["generation"] == 1 and saved["queries"] == 4
    assert not (out / "summary.json").exists() and not (out / "plan.json").exists()
    kept = {c: (out / "dataset" / "chunks" / c / "chunk.json").stat().st_ino
            for c in chunk_ids(out / "dataset")}

    with one_thread():
        resumed = run_nes(tiny, out, NES, evaluator="sequential")
        ref = tmp_path / "ref"
        uninterrupted = run_nes(tiny, ref, NES, evaluator="sequential")
    # the same run, apart from the machine's load when each summary was written
    assert ({k: v for k, v in resumed.items() if k != "machine"}
            == {k: v for k, v in uninterrupted.items() if k != "machine"})
    assert resumed["versions"] == uninterrupted["versions"]
    got, want = (json.loads((d / "checkpoint.json").read_text()) for d in (out, ref))
    assert got == want and got["state"]["queries"] == 8
    assert SignalPlan.load(out / "plan.json") == SignalPlan.load(ref / "plan.json")
    assert (out / "plan.add.xml").read_text() == (ref / "plan.add.xml").read_text()
    assert_same_dataset(out / "dataset", ref / "dataset")
    assert len(chunk_ids(out / "dataset")) == 8
    # chunks written before the kill were kept, not rewritten
    assert all((out / "dataset" / "chunks" / c / "chunk.json").stat().st_ino == ino
               for c, ino in kept.items())
    # the CSV log has every generation exactly once
    logs = sorted(p.relative_to(ref) for p in (ref / "log").rglob("*.csv"))
    assert logs and logs == sorted(p.relative_to(out) for p in (out / "log").rglob("*.csv"))
    for rel in logs:
        assert (out / rel).read_text() == (ref / rel).read_text()
        assert [ln.split(",")[0] for ln in (out / rel).read_text().splitlines()] == ["0", "1"]


def test_nes_resume_with_another_base_plan_is_refused(tiny, tmp_path):
    """A checkpoint records its base plan; resuming it around another plan is an error."""
    from tsc_algos.nes import NESTrainer, make_evaluator

    plan = tiny.current_plan()
    ev = make_evaluator("sequential", tiny)
    with one_thread():
        NESTrainer(plan, ev, dataclasses.replace(NES, budget=4), out_dir=tmp_path).run()
    other = plan.with_vector(plan.to_vector() + np.array([2, -2] + [0] * 12))
    with pytest.raises(ValueError, match="another base plan"):
        NESTrainer(other, ev, NES, out_dir=tmp_path)
    NESTrainer(plan, ev, NES, out_dir=tmp_path)  # the same plan resumes


# -- data collection ------------------------------------------------------------------------------

_COLLECT_SCRIPT = """
from tsc_algos.data import PlanSource, collect
plan = sc.current_plan()
collect(sys.argv[3], sc, [PlanSource(plan.to_json()), PlanSource(plan.to_json(), 4.0, "noisy")],
        seeds=[0, 1], workers=2)
"""


def _sources(sc):
    plan = sc.current_plan()
    return [PlanSource(plan.to_json()), PlanSource(plan.to_json(), 4.0, "noisy")]


def test_collection_killed_with_its_pool_resumes_to_the_uninterrupted_dataset(tiny, tmp_path):
    root = tmp_path / "killed"
    # the child kills itself and its pool right after its first chunk is written (the other
    # worker may have finished one at the same moment)
    proc = start(_COLLECT_SCRIPT, tiny, root, env=kill_after_chunk(tmp_path, "s"))
    kill_when(proc, lambda: proc.poll() is not None)
    before = chunk_ids(root)
    assert 1 <= len(before) <= 2
    OfflineDataset.open(root).load()  # what survived the kill is a valid dataset
    collect(str(root), tiny, _sources(tiny), seeds=[0, 1], workers=1)
    collect(str(tmp_path / "ref"), tiny, _sources(tiny), seeds=[0, 1], workers=1)
    assert chunk_ids(root) == sorted(f"s{i:03d}-seed{s}" for i in range(2) for s in range(2))
    assert_same_dataset(root, tmp_path / "ref")


# -- offline training -----------------------------------------------------------------------------

TRAIN = paper_config(iterations=30, eval_every=10, batch_size=32, seed=0)

_TRAIN_SCRIPT = """
import tsc_algos.maddpg.trainer as T
from tsc_algos.maddpg import OFFLINE_PRESETS, OfflineTrainer
from tsc_env.plan import SignalPlan
dataset, out, kill_at, where = sys.argv[3], sys.argv[4], int(sys.argv[5]), sys.argv[6]
real_write = T.atomic_write_text

def write(path, text):  # where == "curve": die after the checkpoint, before curve.json
    if where == "curve" and json.loads(text)[-1]["iteration"] == kill_at:
        os.kill(os.getpid(), signal.SIGKILL)
    return real_write(path, text)

def progress(it, logs):  # where == "step": die right after gradient step kill_at
    if where == "step" and it == kill_at:
        os.kill(os.getpid(), signal.SIGKILL)

T.atomic_write_text = write
cfg = dataclasses.replace(OFFLINE_PRESETS["paper"], iterations=30, eval_every=10, batch_size=32,
                          seed=0)
OfflineTrainer(dataset, sc.current_plan(), cfg, out).train(progress=progress)
"""


@pytest.fixture(scope="module")
def train_data(tmp_path_factory, tiny):
    root = tmp_path_factory.mktemp("train_ds")
    collect(str(root), tiny, _sources(tiny), seeds=[0, 1], workers=1)
    ref = tmp_path_factory.mktemp("train_ref")
    with one_thread():
        OfflineTrainer(root, tiny.current_plan(), TRAIN, ref).train()
    return root, ref


def _killed_training(tiny, dataset, out, kill_at, where):
    proc = start(_TRAIN_SCRIPT, tiny, dataset, out, kill_at, where)
    kill_when(proc, lambda: proc.poll() is not None)  # it kills itself at the chosen point
    with one_thread():
        trainer = OfflineTrainer(dataset, tiny.current_plan(), TRAIN, out)
        resumed_from = trainer.state.iteration
        curve = trainer.train()
    return resumed_from, curve


def _assert_same_training(out: Path, ref: Path, curve) -> None:
    want = json.loads((ref / "curve.json").read_text())
    assert [r["iteration"] for r in want] == [10, 20, 30]
    strip = [{k: v for k, v in r.items() if k != "policy"} for r in want]
    assert [{k: v for k, v in r.items() if k != "policy"} for r in curve] == strip
    assert [{k: v for k, v in r.items() if k != "policy"}
            for r in json.loads((out / "curve.json").read_text())] == strip
    a, b = (torch.load(d / "checkpoint.pt", weights_only=False) for d in (out, ref))
    assert a["iteration"] == b["iteration"] == 30
    for key, value in b["loss"].items():
        assert torch.equal(a["loss"][key], value), key
    pa, pb = (torch.load(d / "policy.pt", weights_only=False) for d in (out, ref))
    for key, value in pb["state_dict"].items():
        assert torch.equal(pa["state_dict"][key], value), key


def test_training_killed_between_checkpoints_resumes_to_the_same_curve(tiny, train_data,
                                                                       tmp_path):
    dataset, ref = train_data
    resumed_from, curve = _killed_training(tiny, dataset, tmp_path / "m", 15, "step")
    assert resumed_from == 10  # the checkpoint of iteration 10; 11..15 are redone
    _assert_same_training(tmp_path / "m", ref, curve)


def test_training_killed_after_its_last_checkpoint_keeps_the_whole_curve(tiny, train_data,
                                                                         tmp_path):
    dataset, ref = train_data
    resumed_from, curve = _killed_training(tiny, dataset, tmp_path / "m", 30, "curve")
    assert resumed_from == 30
    _assert_same_training(tmp_path / "m", ref, curve)


def test_csv_log_is_rewritten_to_the_checkpointed_generations(tmp_path):
    """Killed between a generation's checkpoint and its log row, or between the row and the
    checkpoint, the resumed run's CSV log neither misses nor repeats a generation."""
    from tsc_algos.nes import NESConfig
    from tsc_algos.nes.run import _scalars, _sync_csv_log

    history = [{"generation": g, "queries": 4 * (g + 1), "mean_waiting_time_s": 30.0 - g,
                "best_waiting_time_s": 20.5 - g, "theta_cycle_s": 150.0, "grad_norm": 0.25 * g}
               for g in range(2)]
    d = tmp_path / "log" / "nes" / "scalars"
    d.mkdir(parents=True)
    (d / "queries.csv").write_text("0,4.0\n")                      # row of generation 1 lost
    (d / "grad_norm.csv").write_text("0,0.0\n1,0.25\n2,0.5\n")     # generation 2 not saved
    config = NESConfig()
    _sync_csv_log(d, history, config)
    for key in _scalars(config):
        rows = (d / f"{key}.csv").read_text().splitlines()
        assert rows == [f"{r['generation']},{float(r[key])}" for r in history], key
    # CMA-ES logs its step size where NES logs its gradient norm
    assert "step_size" in _scalars(NESConfig(method="cmaes"))
    assert "grad_norm" not in _scalars(NESConfig(method="cmaes"))
    _sync_csv_log(tmp_path / "fresh", [], config)  # a fresh run writes nothing
    assert not (tmp_path / "fresh").exists()


def test_chunk_finished_by_another_writer_meanwhile_is_kept(train_data, tmp_path, monkeypatch):
    """A resumed collection can race a worker the killed run left behind for the same chunk:
    the writer that loses the rename keeps the winner's chunk instead of failing."""
    import shutil

    import tsc_algos.data.dataset as dataset

    src, _ = train_data
    shutil.copytree(src, tmp_path / "ds")
    ds = OfflineDataset.open(tmp_path / "ds")
    cid = ds.chunk_ids()[0]
    tr, st, info = ds.load_chunk(cid)
    tr, st = tr.clone(), st.clone()
    final = tmp_path / "ds" / "chunks" / cid
    winner = tmp_path / "winner"
    shutil.move(final, winner)
    real_replace = os.replace

    def race(src_, dst):  # the other writer renames its copy first
        if Path(dst) == final and not final.exists():
            shutil.copytree(winner, final)
        return real_replace(src_, dst)

    monkeypatch.setattr(dataset.os, "replace", race)
    ds.write_chunk(cid, tr, st, {k: v for k, v in info.items()
                                 if k not in ("id", "transitions", "steps", "files")})
    monkeypatch.undo()
    assert (final / "chunk.json").read_text() == (winner / "chunk.json").read_text()
    assert not [p for p in final.parent.iterdir() if p.name.startswith(".")]
    OfflineDataset.open(tmp_path / "ds").load()
