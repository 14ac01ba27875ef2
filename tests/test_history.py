"""Runs after other runs in the same process (docs/robustness.md, "Runs that depend on the
process's history").

libsumo keeps state across runs: on cologne1 a run after any earlier ``start`` in the process
can take another course than the same run in a fresh process. The traci backend runs SUMO in a
new process every time, so its episodes are plain ``sumo``'s whatever the process ran before.
"""

from __future__ import annotations

from conftest import plain_sumo, require

from tsc_env import CycleSignalEnv

require("sumo_rl", "resco", allow_module_level=True)  # the RESCO maps' files (looked up only)


def _episode(env: CycleSignalEnv, seed: int):
    """Today's plan as every action; the episode's metrics."""
    env.reset(seed=seed)
    while env.agents:
        env.step({a: env.base_plan[a].greens_s for a in env.agents})
    return env.episode_metrics


def test_traci_episodes_equal_plain_sumo_after_libsumo_runs(tmp_path):
    # history: libsumo runs of another map and of cologne1 itself, in this process
    for name in ("cologne3", "cologne1"):
        env = CycleSignalEnv(name, backend="libsumo")
        env.reset(seed=1)
        env.step({a: env.base_plan[a].greens_s for a in env.agents})
        assert env.backend_used == "libsumo"
        env.close()
    env = CycleSignalEnv("cologne1", backend="traci")
    try:
        fresh = plain_sumo(env, 5, tmp_path)  # plain sumo, a new process
        for _ in range(2):
            metrics = _episode(env, 5)
            assert env.backend_used == "traci"
            assert metrics.to_dict() == fresh.to_dict()
    finally:
        env.close()
