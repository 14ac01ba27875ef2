"""The bounded-pressure baseline: base plan + delta tanh((p - mean p) / scale), projected."""

from __future__ import annotations

import numpy as np
import pytest

from tsc_env import CycleSignalEnv
from tsc_env.controllers import get_controller
from tsc_env.controllers.bounded_pressure import BoundedPressurePolicy
from tsc_env.rollout import run_controller


def test_the_rule_by_hand(short_arterial5):
    env = CycleSignalEnv(short_arterial5, observation="pressure")
    try:
        policy = BoundedPressurePolicy(env, delta_s=5.0, scale_veh=5.0)
        # J3 (greens 80/59 in the current plan) with pressures 10 and 0 vehicles: mean 5, so
        # +5 tanh(1) and -5 tanh(1) = 80 + 3.808 and 59 - 3.808
        obs = {"J3": np.array([10.0, 0.0, 0.0, 0.0, 0.5], np.float32)}
        np.testing.assert_allclose(policy(obs)["J3"], [80 + 5 * np.tanh(1), 59 - 5 * np.tanh(1)],
                                   rtol=1e-6)
        obs, _ = env.reset(seed=0)
        acts = policy(obs)
        _, _, _, _, infos = env.step(acts)
        for a, x in acts.items():
            base = np.asarray(env.base_plan[a].greens_s, float)
            p = obs[a][:base.size].astype(float)
            np.testing.assert_allclose(x, base + 5 * np.tanh((p - p.mean()) / 5), rtol=1e-6)
            want = env.base_plan[a].project(np.clip(x, env.specs[a].min_green_s,
                                                    env.specs[a].max_green_s), env.cycle_s)
            np.testing.assert_array_equal(infos[a]["greens"], want)
    finally:
        env.close()


def test_it_adapts_and_differs_from_the_plan(short_arterial5, tmp_path):
    current = run_controller(short_arterial5, "current", 0).to_dict()
    bp = run_controller(short_arterial5, "bounded-pressure", 0).to_dict()
    assert bp["waiting_time_s"] != current["waiting_time_s"]
    plan = short_arterial5.current_plan().project(130)
    plan.save(tmp_path / "plan.json")
    around = run_controller(short_arterial5, f"bounded-pressure:plan={tmp_path / 'plan.json'}"
                            ",delta=0", 0).to_dict()
    # delta 0: exactly the base plan, whichever plan that is
    assert around == run_controller(short_arterial5, f"plan:{tmp_path / 'plan.json'}",
                                    0).to_dict()


def test_bad_specs_name_the_problem():
    with pytest.raises(ValueError, match="not KEY=VALUE"):
        get_controller("bounded-pressure:delta")
    with pytest.raises(ValueError, match="not KEY=VALUE"):
        get_controller("bounded-pressure:speed=3")
    with pytest.raises(ValueError, match="must be numbers"):
        get_controller("bounded-pressure:delta=x")
    ctrl = get_controller("bounded-pressure:delta=3,scale=2")
    assert ctrl.name == "bounded-pressure:delta=3,scale=2"
    assert dict(ctrl.env_kwargs) == {"observation": "pressure", "cycle": "auto"}
    with pytest.raises(ValueError, match="cycle='free'"):
        get_controller("bounded-pressure:cycle=free")


def test_own_cycle_mode_runs_the_requests_unprojected(short_arterial5):
    from tsc_env.rollout import controller_env

    env, policy = controller_env(short_arterial5, "bounded-pressure:delta=8,scale=2,cycle=own")
    try:
        assert env.cycle_mode == "own"
        obs, _ = env.reset(seed=0)
        acts = policy(obs)
        _, _, _, _, infos = env.step(acts)
        sums = set()
        for a, x in acts.items():
            spec = env.specs[a]
            # whole seconds within the green bounds, no zero-sum projection onto a shared cycle
            want = np.clip(np.rint(x), spec.min_green_s, spec.max_green_s)
            np.testing.assert_array_equal(infos[a]["greens"], want)
            sums.add(float(np.sum(infos[a]["greens"]) - np.sum(env.base_plan[a].greens_s)))
        assert len(sums) > 1  # the intersections' cycles moved by different amounts
    finally:
        env.close()
