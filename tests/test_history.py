"""Runs after other runs in the same process (docs/robustness.md, "Runs that depend on the
process's history").

In-process libsumo runs depend on the process's history: on cologne1 a run after any earlier
``start`` in the process can take another course than the same run in a fresh process. The
default backend ("process": libsumo in a child forked from the process, which never ran SUMO)
runs one map and then cologne1 twice as plain ``sumo`` runs them; the traci backend (a new
``sumo`` process) does so after in-process libsumo runs of another map and of cologne1.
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


def _history() -> None:
    """In-process libsumo runs of another map and of cologne1 itself."""
    for name in ("cologne3", "cologne1"):
        env = CycleSignalEnv(name, backend="libsumo")
        env.reset(seed=1)
        env.step({a: env.base_plan[a].greens_s for a in env.agents})
        assert env.backend_used == "libsumo"
        env.close()


def test_traci_episodes_equal_plain_sumo_after_libsumo_runs(tmp_path):
    # (after in-process libsumo runs the default backend forks from its zygote, whose runs were
    # plain sumo's in all but one zygote of the benchmark, docs/robustness.md: not asserted)
    _history()
    backend = "traci"
    env = CycleSignalEnv("cologne1", backend=backend)
    try:
        fresh = plain_sumo(env, 5, tmp_path)  # plain sumo, a new process
        for _ in range(2):
            metrics = _episode(env, 5)
            assert env.backend_used == backend
            assert metrics.to_dict() == fresh.to_dict()
    finally:
        env.close()


SCRIPT = """
import json
from tsc_env import CycleSignalEnv
from tsc_env.simulation import libsumo_started

def episode(name):
    env = CycleSignalEnv(name)
    env.reset(seed=5)
    while env.agents:
        env.step({a: env.base_plan[a].greens_s for a in env.agents})
    env.close()
    assert env.backend_used == "process"
    return env.episode_metrics.to_dict()

episode("cologne3")
runs = [episode("cologne1") for _ in range(2)]
assert not libsumo_started()  # every run forked from this process itself
print(json.dumps(runs))
"""


def test_default_backend_forked_from_a_clean_process_equals_plain_sumo(tmp_path):
    # a new process that never runs libsumo itself (a script, a pool's worker): its children
    # are forked from it directly; one map, then cologne1 twice, each plain sumo's figure
    import json
    import math
    import subprocess
    import sys

    out = subprocess.run([sys.executable, "-c", SCRIPT], capture_output=True, text=True,
                         check=True).stdout
    env = CycleSignalEnv("cologne1")
    fresh = plain_sumo(env, 5, tmp_path).to_dict()
    for run in json.loads(out.splitlines()[-1]):
        for key, want in fresh.items():  # NaN (a metric not measured) equals NaN
            assert run[key] == want or (math.isnan(run[key]) and math.isnan(want)), key
