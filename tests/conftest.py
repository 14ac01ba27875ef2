"""Shared fixtures: real SUMO (libsumo) on the bundled arterial5 scenario, short windows."""

from __future__ import annotations

import dataclasses
import gc
import importlib.util
import os
import subprocess
import sys
from pathlib import Path

import pytest

from tsc_env.scenarios import get_scenario
from tsc_env.simulation import sumo_binary, sumo_home

# Ray (the ray extra) never phones home from the tests, in this process or in its children.
os.environ["RAY_USAGE_STATS_ENABLED"] = "0"


def require(module: str, extra: str | None = None, *, allow_module_level: bool = False) -> None:
    """Skip the calling test when an optional extra's ``module`` is not installed, but FAIL under
    ``CI=true``: CI installs every extra, so a missing one there is a broken set-up, not a pass.
    The module is looked up, never imported (sumo-rl needs SUMO_HOME at import time)."""
    if importlib.util.find_spec(module) is not None:
        return
    why = f"the {extra or module} extra ({module}) is not installed"
    if os.environ.get("CI") == "true":
        pytest.fail(f"{why}, and CI=true: every extra must be installed", pytrace=False)
    pytest.skip(why, allow_module_level=allow_module_level)


def pytest_configure(config):
    config.addinivalue_line("markers", "requires(module, extra=None): the test needs an optional "
                                       "extra; skipped without it, failed without it under CI=true")


def pytest_runtest_setup(item):
    for mark in item.iter_markers("requires"):
        require(*mark.args, **mark.kwargs)


def reference_tau(u, lo, hi, total: float = 0.0) -> float:
    """tau with sum clip(u - tau, lo, hi) = total, by a float64 bisection written independently
    of :func:`tsc_algos.maddpg.modules.project_zero_sum_box` (numpy arrays [n])."""
    import numpy as np

    a, b = float((u - hi).min()) - 1.0, float((u - lo).max()) + 1.0
    for _ in range(200):
        m = 0.5 * (a + b)
        if np.clip(u - m, lo, hi).sum() > total:
            a = m
        else:
            b = m
    return 0.5 * (a + b)


def exact_actors_3x2(delta: float = 5.0, raw=((0.0, 0.0, 0.0), (0.0, 0.0)), **steps):
    """Exact-projection bounded actors on two hand-made intersections (base greens
    [[60, 40, 20], [80, 30, pad]], bounds [10, 90] s) whose networks output the constant
    ``raw``; ``steps``: ``cycle_step_s``."""
    import torch

    from tsc_algos.maddpg import BoundedActors, Normalizer

    norm = Normalizer(torch.zeros(2, 3), torch.ones(2, 3))
    a = BoundedActors([3, 3], [3, 2], norm, torch.tensor([[60.0, 40.0, 20.0], [80.0, 30.0, 0.0]]),
                      delta, hidden=(8,), projection="exact",
                      min_greens=torch.tensor([[10.0] * 3, [10.0, 10.0, 0.0]]),
                      max_greens=torch.tensor([[90.0] * 3, [90.0, 90.0, 0.0]]), **steps)
    with torch.no_grad():
        for net, r in zip(a.nets, raw):
            net[-1].weight.zero_()
            net[-1].bias.copy_(torch.tensor(r))
    return a


def untrained_bounded_actors(env, seed: int = 0, delta_s: float = 10.0):
    """Untrained bounded actors around ``env``'s base plan (their greens differ from it) and
    the env's dataset spec: a policy to deploy without training one."""
    import torch

    from tsc_algos.data.spec import DatasetSpec
    from tsc_algos.maddpg.modules import BoundedActors, Normalizer

    torch.manual_seed(seed)
    spec = DatasetSpec.from_env(env)
    n, d, p = len(spec.agents), spec.max_obs, spec.max_greens
    base = torch.zeros(n, p)
    for j, a in enumerate(spec.agents):
        g = env.base_plan[a].greens_s
        base[j, : len(g)] = torch.as_tensor(g, dtype=torch.float32)
    actors = BoundedActors(spec.obs_dims, spec.n_greens,
                           Normalizer(torch.zeros(n, d), 5 * torch.ones(n, d)), base, delta_s)
    return actors, spec


def exported_untrained_policies(scenario, folder, seeds, delta_s: float = 8.0):
    """Untrained bounded policies around ``scenario``'s current plan, one per seed (different
    weights, the same layout), exported as ``folder/policy-{seed}.pt``; returns their paths,
    the base plan and an observation of each agent (the env's first)."""
    from tsc_algos.maddpg.policy import export_policy
    from tsc_env.rollout import controller_env

    env, _ = controller_env(scenario, "current")
    try:
        obs, _ = env.reset(seed=0)
        paths = []
        for seed in seeds:
            actors, spec = untrained_bounded_actors(env, seed=seed, delta_s=delta_s)
            paths.append(export_policy(actors, env.base_plan, spec,
                                       Path(folder) / f"policy-{seed}.pt"))
        return paths, env.base_plan, obs
    finally:
        env.close()


def assert_run_environment(doc: dict, *, algos: bool = True) -> None:
    """``doc`` (a results file) records the versions it ran with and the machine
    (:mod:`tsc_env.versions`): those of this interpreter, this SUMO, this machine."""
    import platform

    import numpy
    import pettingzoo

    import tsc_env

    v, m = doc["versions"], doc["machine"]
    assert v["python"].endswith(platform.python_version())
    assert v["sumo"].startswith("Eclipse SUMO") and v["sumo"] != "unknown"
    assert (v["numpy"], v["pettingzoo"]) == (numpy.__version__, pettingzoo.__version__)
    assert v["tsc-rl"] == tsc_env.__version__ and v["gymnasium"]
    if algos:
        import tensordict
        import torch
        import torchrl

        assert (v["torch"], v["torchrl"], v["tensordict"]) == (
            torch.__version__, torchrl.__version__, tensordict.__version__)
    assert m["cpu_count"] == os.cpu_count() and m["platform"] == platform.platform()


@pytest.fixture(scope="session")
def arterial5():
    return get_scenario("arterial5")


@pytest.fixture(scope="session")
def short_arterial5(arterial5):
    """arterial5 with a 4-cycle window (600 s) and a 60-s warm-up: fast but real."""
    return dataclasses.replace(arterial5, end_s=arterial5.begin_s + 600, warmup_s=60)


@pytest.fixture(scope="session")
def noisy_dataset(tmp_path_factory, arterial5):
    """A recorded dataset to train on: one 300-s arterial5 episode (30-s warm-up) of the
    current plan with 3-s per-cycle noise on its greens; ``(root, scenario)``."""
    from tsc_algos.data import PlanSource, collect

    sc = dataclasses.replace(arterial5, end_s=arterial5.begin_s + 300, warmup_s=30)
    root = tmp_path_factory.mktemp("noisy-ds")
    collect(str(root), sc, [PlanSource(sc.current_plan().to_json(), 3.0, "noisy")], [0],
            workers=1)
    return root, sc


@pytest.fixture(autouse=True)
def _release_simulations():
    """Every test leaves no live libsumo run behind (one per process)."""
    yield
    gc.collect()


@pytest.fixture(scope="session")
def user_model(tmp_path_factory) -> Path:
    """A 2x2 signalized grid with 10 minutes of seeded random trips, and its .sumocfg."""
    d = tmp_path_factory.mktemp("user_model")
    subprocess.run([sumo_binary("netgenerate"), "--grid", "--grid.number", "2",
                    "--grid.length", "200", "--grid.attach-length", "150",
                    "--default-junction-type", "traffic_light", "--tls.default-type", "static",
                    "-o", str(d / "grid.net.xml")], check=True, capture_output=True)
    subprocess.run([sys.executable, str(Path(sumo_home()) / "tools" / "randomTrips.py"),
                    "-n", str(d / "grid.net.xml"), "-o", str(d / "grid.rou.xml"), "-b", "0",
                    "-e", "600", "-p", "2.5", "--seed", "1", "--fringe-factor", "10",
                    "--validate"], check=True, capture_output=True, cwd=d)
    (d / "grid.sumocfg").write_text(
        "<configuration><input><net-file value=\"grid.net.xml\"/>"
        "<route-files value=\"grid.rou.xml\"/></input>"
        "<time><begin value=\"0\"/><end value=\"600\"/></time></configuration>")
    return d / "grid.sumocfg"


def write_sumocfg(path: Path, net: str, routes: tuple[str, ...] | list[str], begin: int,
                  end: int) -> Path:
    """A .sumocfg over existing files with its own window (for CLI runs on short windows)."""
    path.write_text(
        f"<configuration><input><net-file value=\"{net}\"/>"
        f"<route-files value=\"{','.join(routes)}\"/></input>"
        f"<time><begin value=\"{begin}\"/><end value=\"{end}\"/></time></configuration>")
    return path


@pytest.fixture(scope="session")
def short_arterial5_cfg(tmp_path_factory, arterial5) -> Path:
    """arterial5's own net and routes as a .sumocfg with a 600-s window (four 150-s cycles, no
    warm-up): what the CLI accepts as ``--scenario`` where the full 30-min episode is not needed."""
    files = arterial5.files()
    d = tmp_path_factory.mktemp("arterial5_cfg")
    return write_sumocfg(d / "arterial5_short.sumocfg", files.net_file, files.route_files,
                         arterial5.begin_s, arterial5.begin_s + 600)


@pytest.fixture(scope="session")
def short_user_model(user_model) -> Path:
    """The user model with a 300-s window (the first half of its demand)."""
    d = user_model.parent
    return write_sumocfg(d / "grid_short.sumocfg", str(d / "grid.net.xml"),
                         [str(d / "grid.rou.xml")], 0, 300)


def plain_sumo(env, seed: int, tmp_path, additional=()):
    """Plain ``sumo`` on the env's files without its base-plan file, plus ``additional``: SUMO's
    own tripinfo metrics of the env's window (what the env's run must equal)."""
    from tsc_env.metrics import episode_metrics

    cfg = env.sumo_config(seed)
    cfg = dataclasses.replace(
        cfg, additional_files=(*env.files.additional_files, *map(str, additional)),
        tripinfo_file=str(tmp_path / "plain-ti.xml"),
        statistics_file=str(tmp_path / "plain-st.xml"))
    sumo_home()
    subprocess.run(cfg.command(sumo_binary()), check=True, capture_output=True)
    sc = env.scenario
    return episode_metrics(cfg.tripinfo_file, sc.begin_s, sc.end_s, env.delta_s,
                           cfg.statistics_file)


def paper_config(**settings):
    """The paper preset's offline settings (``OFFLINE_PRESETS["paper"]``) with ``settings``
    replaced: the behaviour most offline tests pin (one critic, no TD3 options, the paper's
    discount), whatever the shipped recipe's defaults are."""
    import dataclasses

    from tsc_algos.maddpg import OFFLINE_PRESETS

    return dataclasses.replace(OFFLINE_PRESETS["paper"], **settings)
