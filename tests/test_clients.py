"""The registered env with default arguments runs in the field's clients: TorchRL's
``PettingZooWrapper`` (rollouts across resets, ``check_env_specs``), PettingZoo's own test suite
(``parallel_api_test``, ``parallel_seed_test``, ``api_test``) and SuperSuit's vector envs; and the
defaults that make it so: fixed numeric infos, ``backend="auto"`` (libsumo in a process of its own
per run: any number of live envs in one process),
copies that share nothing with the original.

Real SUMO on arterial5 with a 3-cycle window (450 s) and a 30-s warm-up: the only argument given
to ``pettingzoo.make`` is that shorter ``scenario``."""

from __future__ import annotations

import copy
import dataclasses
import pickle
import warnings

import numpy as np
import pettingzoo
import pytest
from conftest import require

import tsc_env  # noqa: F401  (registers the tsc/* ids)
from tsc_env import CycleSignalEnv
from tsc_env.simulation import BackendFallbackWarning

ENV_ID = "tsc/Arterial5-v0"
NUMERIC_KEYS = {"greens", "cycle_s", "time_s", "switch_s", "reward_local", "reward_global"}


@pytest.fixture(scope="module")
def short(arterial5):
    return dataclasses.replace(arterial5, end_s=arterial5.begin_s + 450, warmup_s=30)


def make(short, mode="parallel", **kwargs):
    return pettingzoo.make(mode, ENV_ID, scenario=short, **kwargs)


def sample(env, rng):
    return {a: rng.uniform(env.action_space(a).low, env.action_space(a).high).astype(np.float32)
            for a in env.agents}


# -- the defaults -------------------------------------------------------------------------------

def test_default_infos_have_the_same_numeric_keys_at_reset_and_every_step(short):
    env = make(short)
    assert env.infos_mode == "numeric" and env.backend == "auto"
    rng = np.random.default_rng(0)
    _, infos = env.reset(seed=1)
    seen = [infos]
    while env.agents:
        seen.append(env.step(sample(env, rng))[4])
    assert len(seen) == 4  # reset + 3 cycles, the last one truncated
    for infos in seen:
        for a in env.possible_agents:
            assert set(infos[a]) == NUMERIC_KEYS, a
            for key, value in infos[a].items():
                assert np.asarray(value).dtype.kind in "iuf", (a, key)
            assert infos[a]["greens"].shape == env.action_space(a).shape
    # the rich data stay available off the infos
    m = env.episode_metrics
    assert m is not None and m.inserted > 0
    assert env.last_traces is None  # no traces recorded
    env.close()


def test_traces_and_metrics_without_breaking_the_schema(short):
    # record_trace alone keeps the callers that read infos[a]["trace"] / ["episode"] working
    full = CycleSignalEnv(short, record_trace=True)
    assert full.infos_mode == "full"
    full.reset(seed=2)
    actions = {a: full.base_plan[a].greens_s for a in full.agents}
    while full.agents:
        *_, infos_full = full.step(actions)
    assert infos_full["J1"]["episode"] == full.episode_metrics.to_dict()
    traces_full = {a: infos_full[a]["trace"] for a in full.possible_agents}
    full.close()

    # numeric infos with traces: the traces are env.last_traces, the same arrays
    numeric = CycleSignalEnv(short, record_trace=True, infos="numeric")
    _, infos = numeric.reset(seed=2)
    assert numeric.last_traces is None
    while numeric.agents:
        *_, infos_num = numeric.step(actions)
        assert set(infos_num["J3"]) == NUMERIC_KEYS
        assert set(numeric.last_traces) == set(numeric.possible_agents)
    for a in numeric.possible_agents:
        for key, arr in traces_full[a].items():
            np.testing.assert_array_equal(numeric.last_traces[a][key], arr, err_msg=f"{a} {key}")
    assert numeric.episode_metrics.to_dict() == infos_full["J1"]["episode"]
    numeric.close()

    # infos="full" without traces: the episode dict after the last step, as before
    env = CycleSignalEnv(short, infos="full")
    env.reset(seed=2)
    while env.agents:
        *_, infos = env.step(actions)
    assert set(infos["J2"]) == NUMERIC_KEYS | {"episode"}
    env.close()


def test_two_live_envs_stepped_in_turn_give_the_numbers_of_each_alone(short):
    def run_alone(seed):  # in this process (arterial5's runs do not depend on its history)
        env = CycleSignalEnv(short, backend="libsumo")
        out = episode(env, seed)
        assert env.backend_used == "libsumo"
        env.close()
        return out

    def episode(env, seed):
        obs, _ = env.reset(seed=seed)
        rng = np.random.default_rng(seed)
        steps = [obs]
        while env.agents:
            steps.append(env.step(sample(env, rng))[:4])
        return steps, env.episode_metrics.to_dict()

    alone = {seed: run_alone(seed) for seed in (3, 4)}

    first, second = CycleSignalEnv(short), CycleSignalEnv(short)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        o1, _ = first.reset(seed=3)
        o2, _ = second.reset(seed=4)
        assert (first.backend_used, second.backend_used) == ("process", "process")
        r1, r2 = np.random.default_rng(3), np.random.default_rng(4)
        s1, s2 = [o1], [o2]
        while first.agents:  # in turn
            s1.append(first.step(sample(first, r1))[:4])
            s2.append(second.step(sample(second, r2))[:4])
        m1, m2 = first.episode_metrics.to_dict(), second.episode_metrics.to_dict()
        first.reset(seed=3)  # both live again, each its own child process
        second.reset(seed=4)
        assert second.backend_used == "process"
    assert not [w for w in caught if issubclass(w.category, BackendFallbackWarning)]
    for seed, steps, metrics in ((3, s1, m1), (4, s2, m2)):
        want_steps, want_metrics = alone[seed]
        for got, want in zip(steps, want_steps, strict=True):
            assert pickle.dumps(got) == pickle.dumps(want), seed  # bit for bit
        assert metrics == want_metrics
    first.close()
    second.close()


def test_without_fork_auto_falls_back_to_traci_for_a_second_live_env(short, monkeypatch):
    # platforms without os.fork (Windows): "auto" is libsumo here for the first live env and
    # traci for the others, said once per env
    import tsc_env.simulation

    monkeypatch.setattr(tsc_env.simulation, "FORK_AVAILABLE", False)
    first, second = CycleSignalEnv(short), CycleSignalEnv(short)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        first.reset(seed=3)
        second.reset(seed=4)
        assert (first.backend_used, second.backend_used) == ("libsumo", "traci")
        first.reset(seed=3)
        second.reset(seed=4)
    fallback = [w for w in caught if issubclass(w.category, BackendFallbackWarning)]
    assert len(fallback) == 1 and "traci" in str(fallback[0].message)
    first.close()
    second.close()


def test_a_copy_is_the_same_env_with_no_episode_and_its_own_folder(short):
    env = CycleSignalEnv(short)
    obs, _ = env.reset(seed=5)
    twin = copy.deepcopy(env)
    assert twin._sim is None and twin._workdir is None and twin.agents == []
    with pytest.raises(RuntimeError, match="before reset"):
        twin.step({a: env.base_plan[a].greens_s for a in env.possible_agents})
    env.close()  # the original's folder goes; the copy never used it
    obs2, _ = twin.reset(seed=5)
    for a in obs:
        np.testing.assert_array_equal(obs[a], obs2[a])
    assert twin._workdir is not None and twin._workdir.is_dir()
    twin.close()


# -- TorchRL ------------------------------------------------------------------------------------

@pytest.mark.requires("torchrl", "algos")
def test_torchrl_pettingzoo_wrapper_with_default_arguments(short):
    from torchrl.envs.libs.pettingzoo import PettingZooWrapper
    from torchrl.envs.utils import check_env_specs

    env = PettingZooWrapper(make(short))
    try:
        check_env_specs(env)
        td = env.rollout(7, break_when_any_done=False)
    finally:
        env.close()
    done = td["next", "done"].squeeze(-1)
    assert done.tolist() == [False, False, True, False, False, True, False]
    start = td["next", "J1", "info", "time_s"].reshape(-1)
    assert start.tolist() == [short.begin_s + 150 * k for k in (0, 1, 2, 0, 1, 2, 0)]


# -- PettingZoo's own tests ---------------------------------------------------------------------

def test_pettingzoo_parallel_api_test(short):
    from pettingzoo.test import parallel_api_test

    env = make(short)
    parallel_api_test(env, num_cycles=100)
    env.close()


def test_pettingzoo_parallel_seed_test(short):
    from pettingzoo.test import parallel_seed_test

    # it builds two envs in this process and steps them in turn: each runs its own child
    with warnings.catch_warnings():
        warnings.simplefilter("error", BackendFallbackWarning)
        parallel_seed_test(lambda: make(short), num_cycles=100)


def test_pettingzoo_aec_api_test(short):
    from pettingzoo.test import api_test

    env = make(short, "aec")
    with warnings.catch_warnings():  # api_test's advice (agent names, infinite obs bounds)
        warnings.simplefilter("ignore", UserWarning)
        api_test(env, num_cycles=100)
    env.close()


# -- SuperSuit ----------------------------------------------------------------------------------

def test_supersuit_vector_envs(short):
    require("supersuit", "dev")
    import supersuit as ss

    env = ss.pad_action_space_v0(ss.pad_observations_v0(make(short)))
    vec = ss.pettingzoo_env_to_vec_env_v1(env)
    venv = ss.concat_vec_envs_v1(vec, 2, num_cpus=0, base_class="gymnasium")
    n = 2 * len(env.possible_agents)
    try:
        with warnings.catch_warnings():  # both copies run libsumo, each in its own child
            warnings.simplefilter("error", BackendFallbackWarning)
            obs, infos = venv.reset(seed=0)
        assert obs.shape == (n, *venv.observation_space.shape) and len(infos) == n
        rng = np.random.default_rng(0)
        low, high = venv.action_space.low, venv.action_space.high
        truncs = []
        for _ in range(4):  # across the auto-reset after the third cycle
            obs, rew, term, trunc, infos = venv.step(rng.uniform(low, high, (n, *low.shape)))
            assert obs.shape[0] == n and rew.shape == (n,) and not term.any()
            truncs.append(bool(trunc.all()))
            assert all(set(NUMERIC_KEYS) <= set(i) for i in infos)
    finally:
        venv.close()
    assert truncs == [False, False, True, False]
