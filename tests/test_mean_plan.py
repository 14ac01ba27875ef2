"""The fixed plan a learned controller amounts to (:func:`tsc_algos.maddpg.mean_plan`): its
actors' mean greens over given states, on each intersection's cycle in whole seconds (the
pipeline's use of it: tests/test_pipeline.py)."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from tsc_algos.maddpg import BoundedActors, DeployedPolicy, Normalizer, mean_plan
from tsc_env.scenarios import get_scenario

D = 3


def policy_with(deviation: dict[str, list[float]]) -> DeployedPolicy:
    """Exact bounded actors (delta 5 s) whose raw output is ``atanh(d / 5)``, a fixed zero-sum
    deviation ``d`` per agent (0 where not given); hidden unit 0 is relu(first feature), which
    a test may wire to the output to make the greens depend on the state."""
    plan = get_scenario("arterial5").current_plan()
    agents = list(plan.tls_ids)
    n = [plan[a].n_greens for a in agents]
    N, P = len(agents), max(n)
    base, lo, hi = torch.zeros(N, P), torch.zeros(N, P), torch.zeros(N, P)
    for j, a in enumerate(agents):
        base[j, :n[j]] = torch.tensor(plan[a].greens_s, dtype=torch.float32)
        lo[j, :n[j]] = torch.tensor(plan[a].min_green_s, dtype=torch.float32)
        hi[j, :n[j]] = torch.tensor(plan[a].max_green_s, dtype=torch.float32)
    actors = BoundedActors([D] * N, n, Normalizer(torch.zeros(N, D), torch.ones(N, D)), base,
                           5.0, hidden=(4,), projection="exact", min_greens=lo, max_greens=hi)
    with torch.no_grad():
        for j, (a, net) in enumerate(zip(agents, actors.nets)):
            d = torch.tensor(deviation.get(a, [0.0] * n[j]), dtype=torch.float32)
            for layer in net:
                if isinstance(layer, torch.nn.Linear):
                    layer.weight.zero_()
                    layer.bias.zero_()
            net[0].weight[0, 0] = 1.0              # hidden unit 0 = relu(first feature)
            net[-1].bias.copy_(torch.atanh(d / 5.0))
    return DeployedPolicy(actors, plan, agents, D)


def test_a_state_independent_controller_is_its_own_plan():
    d = {"J1": [0.0, 3.0, -3.0, 0.0, 0.0], "J3": [2.0, -2.0]}
    policy = policy_with(d)
    obs = torch.randn(50, len(policy.agents), D, generator=torch.Generator().manual_seed(0))
    plan = mean_plan(policy, obs)
    for a in policy.agents:
        want = np.asarray(policy.base_plan[a].greens_s) + np.asarray(d.get(a, 0.0))
        np.testing.assert_array_equal(plan[a].greens_s, want)
        assert plan[a].cycle_s == policy.base_plan[a].cycle_s
    assert plan.offsets_s == policy.base_plan.offsets_s


def test_the_plan_is_the_mean_over_the_states_not_one_state():
    # J3: +4 / -4 s in states whose first feature is 0, -4 / +4 s where it is 1
    policy = policy_with({"J3": [4.0, -4.0]})
    j = policy.agents.index("J3")
    with torch.no_grad():
        flip = 2 * float(np.arctanh(0.8))
        policy.actors.nets[j][-1].weight[:, 0] = torch.tensor([-flip, flip])
    obs = torch.zeros(4, len(policy.agents), D)
    obs[2:, :, 0] = 1.0
    base, step = np.asarray(policy.base_plan["J3"].greens_s), np.array([4, -4])
    np.testing.assert_array_equal(mean_plan(policy, obs[:2])["J3"].greens_s, base + step)
    np.testing.assert_array_equal(mean_plan(policy, obs[2:])["J3"].greens_s, base - step)
    np.testing.assert_array_equal(mean_plan(policy, obs)["J3"].greens_s, base)  # the mean


@pytest.mark.parametrize("shape", [(0, 5, D), (4, 5), (4, 4, D), (4, 5, D + 1)])
def test_observations_of_another_shape_are_refused(shape):
    policy = policy_with({})
    with pytest.raises(ValueError, match=r"observations of shape .* expected \[T > 0, 5, 3\]"):
        mean_plan(policy, torch.zeros(shape))
