"""Simulator failures against real SUMO: errors mid-episode become SumoError and a reset starts a
clean run; worker processes that are SIGKILLed are replaced and their queries retried, with no
query or episode silently missing (NES evaluator with recording, bench, data collection)."""

from __future__ import annotations

import dataclasses
import json
import os
import shutil
import signal
from pathlib import Path

import numpy as np
import pytest

from tsc_env.env import CycleSignalEnv
from tsc_env.observations import DefaultObservation
from tsc_env.scenarios import scenario_from_files
from tsc_env.simulation import SumoError

# Spawned worker processes import this module to unpickle KillOnceObservation / find
# die_once_agent: torch-based modules are imported inside the tests that need them, so that a
# bench worker does not pay for torch.


@pytest.fixture(scope="module")
def tiny(arterial5):
    """arterial5, two 150-s cycles after a 30-s warm-up."""
    return dataclasses.replace(arterial5, end_s=arterial5.begin_s + 300, warmup_s=30)


def base_actions(env):
    return {a: env.base_plan[a].greens_s for a in env.agents}


def numbers(infos) -> dict:
    """What a step returned that must be identical in two runs of the same seed."""
    return {a: (i["greens"].tolist(), i["reward_local"], i["reward_global"], i["time_s"])
            for a, i in infos.items()}


def first_cycle(env, seed):
    env.reset(seed=seed)
    return numbers(env.step(base_actions(env))[4])


# -- SUMO errors inside an env ------------------------------------------------------------------

def test_unroutable_vehicle_mid_episode_is_a_sumo_error_and_reset_is_clean(arterial5, tmp_path):
    """A vehicle on a route over unconnected edges departs in the second cycle: SUMO's error
    comes out of ``step`` as a SumoError with SUMO's words and the time; the dead run refuses
    further steps; ``reset`` starts a clean run (identical first cycle, same error again)."""
    f = arterial5.files()
    bad = tmp_path / "bad.rou.xml"
    b = arterial5.begin_s
    # the valid trip makes SUMO's route reader stop before the bad vehicle until t ~ b + 200
    bad.write_text(f'<routes><trip id="ok" depart="{b + 200}" from="W_J1W" to="J5_E"/>'
                   f'<vehicle id="bad" depart="{b + 250}"><route edges="W_J1W J5_E"/></vehicle>'
                   '</routes>')
    sc = scenario_from_files("a5_unroutable", f.net_file, (*f.route_files, str(bad)), b,
                             b + 600, 60, min_green_s=10)
    env = CycleSignalEnv(sc)
    try:
        clean = first_cycle(env, seed=0)
        with pytest.raises(SumoError, match=rf"at t={b + 250} s: Vehicle 'bad' has no valid "
                                            "route"):
            env.step(base_actions(env))
        with pytest.raises(RuntimeError, match=r"ended with an error|episode is over"):
            env.step(base_actions(env))
        assert first_cycle(env, seed=0) == clean
        with pytest.raises(SumoError, match="'bad'"):
            env.step(base_actions(env))
    finally:
        env.close()


def _sumo_children() -> list[int]:
    """Process ids of the ``sumo`` processes this process started (traci backend)."""
    me, out = os.getpid(), []
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                stat = (d / "stat").read_text()
            except OSError:
                continue
            comm, rest = stat[stat.index("(") + 1:stat.rindex(")")], stat[stat.rindex(")") + 2:]
            if int(rest.split()[1]) == me and comm.startswith("sumo"):
                out.append(int(d.name))
    return out


def test_killed_sumo_process_is_a_sumo_error_and_reset_is_clean(short_arterial5):
    """traci backend: SIGKILL the SUMO process mid-episode; the next step raises SumoError;
    reset starts a new SUMO whose episode is identical to an undisturbed one."""
    env = CycleSignalEnv(short_arterial5, backend="traci")
    try:
        clean = first_cycle(env, seed=3)
        (pid,) = _sumo_children()
        os.kill(pid, signal.SIGKILL)
        os.waitpid(pid, 0)
        with pytest.raises(SumoError, match="SUMO failed"):
            env.step(base_actions(env))
        assert first_cycle(env, seed=3) == clean
        (new_pid,) = _sumo_children()  # exactly one SUMO again, a new process
        assert new_pid != pid
        while env.agents:
            env.step(base_actions(env))
        assert env.episode_metrics.inserted > 0
    finally:
        env.close()


def test_killed_child_process_is_a_sumo_error_and_reset_is_clean(short_arterial5):
    """The default backend ("process"): SIGKILL the run's child process mid-episode (as a SUMO
    crash would end it); the next step raises SumoError saying the process died, this process
    lives on, and reset starts a new child whose episode is identical to an undisturbed one."""
    env = CycleSignalEnv(short_arterial5)
    try:
        clean = first_cycle(env, seed=3)
        pid = env.simulation.pid
        os.kill(pid, signal.SIGKILL)
        with pytest.raises(SumoError, match=r"SUMO's process died during 'install_cycle'"):
            env.step(base_actions(env))
        assert env.agents == [] and env.simulation is None
        assert first_cycle(env, seed=3) == clean
        assert env.simulation.pid != pid
        while env.agents:
            env.step(base_actions(env))
        assert env.episode_metrics.inserted > 0
    finally:
        env.close()


def test_libsumo_closed_behind_the_envs_back_is_a_sumo_error(short_arterial5):
    import libsumo

    env = CycleSignalEnv(short_arterial5, backend="libsumo")
    try:
        clean = first_cycle(env, seed=2)
        libsumo.close()  # the in-process simulation is gone
        with pytest.raises(SumoError, match=r"SUMO failed installing the plan .* at t=\d+ s"):
            env.step(base_actions(env))
        assert first_cycle(env, seed=2) == clean
    finally:
        env.close()


def test_net_file_broken_between_episodes(short_arterial5, tmp_path):
    """The net file is truncated on disk after an episode: reset raises SumoError naming the
    file; once it is restored, reset runs the same episode as before."""
    f = short_arterial5.files()
    net = tmp_path / "a5.net.xml"
    shutil.copy(f.net_file, net)
    sc = scenario_from_files("a5_copy", str(net), f.route_files, short_arterial5.begin_s,
                             short_arterial5.end_s, short_arterial5.warmup_s, min_green_s=10)
    env = CycleSignalEnv(sc)
    try:
        clean = first_cycle(env, seed=1)
        good = net.read_bytes()
        net.write_bytes(good[: len(good) // 2])
        with pytest.raises(SumoError, match=r"a5\.net\.xml"):
            env.reset(seed=1)
        with pytest.raises(RuntimeError):
            env.step(base_actions(env))
        net.write_bytes(good)
        assert first_cycle(env, seed=1) == clean
    finally:
        env.close()


# -- worker processes killed with SIGKILL -------------------------------------------------------

class KillOnceObservation(DefaultObservation):
    """The default observation, except that the first worker process to observe after the
    first cycle (``time_fraction > 0``) SIGKILLs itself: a worker dying mid-episode. The marker
    file is created atomically, so exactly one worker dies, once."""

    def __init__(self, marker: str):
        self.marker = marker
        self.parent = os.getpid()

    def __call__(self, reading, spec):
        if os.getpid() != self.parent and reading.time_fraction > 0:
            try:
                os.close(os.open(self.marker, os.O_CREAT | os.O_EXCL | os.O_WRONLY))
            except FileExistsError:
                pass
            else:
                os.kill(os.getpid(), signal.SIGKILL)
        return super().__call__(reading, spec)


def _chunks(root) -> dict[str, tuple]:
    from tsc_algos.data import OfflineDataset

    ds = OfflineDataset.open(root)
    return {info["id"]: (tr, st, info["seed"], info["episode"])
            for tr, st, info in ds.iter_chunks()}


def test_nes_pool_retries_a_sigkilled_worker_and_records_every_query(tiny, tmp_path):
    from tsc_algos.data import OfflineDataset
    from tsc_algos.data.collect import dataset_spec_for
    from tsc_algos.nes import ProcessPoolEvaluator, make_evaluator

    marker = tmp_path / "killed"
    plans = [tiny.current_plan(), tiny.current_plan().with_vector(
        tiny.current_plan().to_vector() + np.array([4, -4] + [0] * 12), tiny.current_plan()
        .shared_cycle_s)]
    record = [("g0000-m00", 0), ("g0000-m01", 1)]
    pooled, seq = tmp_path / "pooled", tmp_path / "seq"
    for root in (pooled, seq):
        OfflineDataset.create(root, dataset_spec_for(tiny))
    ev = ProcessPoolEvaluator(tiny, workers=2, record_root=str(pooled),
                              observation=KillOnceObservation(str(marker)))
    try:
        runs = ev.evaluate(plans, seed=5, record=record)
    finally:
        ev.close()
    assert marker.exists() and ev.restarts >= 1
    expected = make_evaluator("sequential", tiny, record_root=str(seq)).evaluate(plans, 5, record)
    assert [r.metrics for r in runs] == [r.metrics for r in expected]
    got, want = _chunks(pooled), _chunks(seq)
    assert sorted(got) == ["g0000-m00", "g0000-m01"] == sorted(want)
    for cid, (tr, st, seed, ep) in want.items():
        assert (got[cid][0] == tr).all() and (got[cid][1] == st).all()
        assert got[cid][2:] == (seed, ep)
    assert not [p for p in (pooled / "chunks").iterdir() if p.name.startswith(".")]


def die_once_agent(env):
    """A third-party agent (``module:callable``) whose worker SIGKILLs itself the first time
    it is built; afterwards the base plan (so its metrics equal the current plan's)."""
    marker = os.environ["TSC_TEST_DIE_MARKER"]
    try:
        os.close(os.open(marker, os.O_CREAT | os.O_EXCL | os.O_WRONLY))
    except FileExistsError:
        pass
    else:
        os.kill(os.getpid(), signal.SIGKILL)
    return lambda obs: {a: env.base_plan[a].greens_s for a in obs}


def test_bench_retries_a_sigkilled_worker_and_misses_no_episode(user_model, tmp_path,
                                                                monkeypatch):
    from tsc_env.bench import run_bench

    marker = tmp_path / "killed"
    monkeypatch.setenv("TSC_TEST_DIE_MARKER", str(marker))  # inherited by spawned workers
    out = tmp_path / "bench"
    cfg = str(user_model)
    summary = run_bench([cfg], ["current", f"{__name__}:die_once_agent"], [0, 1], out,
                        workers=2)
    assert marker.exists()
    episodes = json.loads((out / "results.json").read_text())["episodes"]
    assert sorted(episodes) == sorted(f"{cfg}|{c}|{s}" for c in
                                      ("current", f"{__name__}:die_once_agent") for s in (0, 1))
    for s in (0, 1):
        a, b = episodes[f"{cfg}|current|{s}"], episodes[f"{cfg}|{__name__}:die_once_agent|{s}"]
        assert {k: v for k, v in a.items() if k != "controller"} == \
            {k: v for k, v in b.items() if k != "controller"}
    assert [r["seeds"] for r in summary["rows"]] == [[0, 1], [0, 1]]


def test_collect_retries_a_sigkilled_worker_and_records_every_episode(tiny, tmp_path):
    from tsc_algos.data import PlanSource, collect

    marker = tmp_path / "killed"
    plan = tiny.current_plan()
    sources = [PlanSource(plan.to_json()), PlanSource(plan.to_json(), 4.0, "noisy")]
    collect(str(tmp_path / "pooled"), tiny, sources, seeds=[0], workers=2,
            env_kwargs={"observation": KillOnceObservation(str(marker))})
    assert marker.exists()
    collect(str(tmp_path / "seq"), tiny, sources, seeds=[0], workers=1)
    got, want = _chunks(tmp_path / "pooled"), _chunks(tmp_path / "seq")
    assert sorted(got) == sorted(want) == ["s000-seed0", "s001-seed0"]
    for cid, (tr, st, seed, ep) in want.items():
        assert (got[cid][0] == tr).all() and (got[cid][1] == st).all()
        assert got[cid][2:] == (seed, ep)
