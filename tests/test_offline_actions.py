"""The bounded actor's exact zero-sum projection and the critics' action units.

- :func:`project_zero_sum_box` is the Euclidean projection (optimality conditions checked), its
  gradient keeps the sum (moves only zero-sum directions of the free greens);
- the exact actor reaches every feasible deviation (the centred tanh caps it at delta (n-1)/n)
  and never leaves the plan's green bounds, so what the env runs is the actor's output rounded
  to whole seconds (no clip-back), on every agent and step of a real episode;
- the critics see ``(a - base) / delta`` or ``a / max green`` as asked.
"""

from __future__ import annotations

import numpy as np
import pytest
import torch

from tests.conftest import paper_config, reference_tau, untrained_bounded_actors
from tsc_algos.maddpg.modules import BoundedActors, Normalizer, project_zero_sum_box
from tsc_env import CycleSignalEnv


def test_projection_is_the_euclidean_projection_onto_the_zero_sum_box():
    g = torch.Generator().manual_seed(0)
    for n in (2, 3, 5):
        u = 8 * torch.randn(200, n, generator=g, dtype=torch.float64)
        lo = -torch.rand(200, n, generator=g, dtype=torch.float64) * 5
        hi = torch.rand(200, n, generator=g, dtype=torch.float64) * 5
        d = project_zero_sum_box(u, lo, hi)
        assert torch.all(d >= lo - 1e-9) and torch.all(d <= hi + 1e-9)
        np.testing.assert_allclose(d.sum(-1).numpy(), 0.0, atol=1e-9)
        for k in range(0, 200, 17):  # KKT: d = clip(u - tau, lo, hi) for the sum's tau
            x, a, b = u[k].numpy(), lo[k].numpy(), hi[k].numpy()
            np.testing.assert_allclose(d[k].numpy(), np.clip(x - reference_tau(x, a, b), a, b),
                                       atol=1e-7)


def test_projection_edge_cases_ties_padding_and_a_degenerate_box():
    lo, hi = torch.tensor([-5.0, -5.0, -5.0]), torch.tensor([5.0, 5.0, 5.0])
    # equal inputs (every breakpoint tied): the zero deviation
    torch.testing.assert_close(project_zero_sum_box(torch.full((3,), 7.0), lo, hi),
                               torch.zeros(3))
    # a degenerate box (lo = hi = 0) admits only zero
    z = torch.zeros(3)
    torch.testing.assert_close(project_zero_sum_box(torch.tensor([3.0, -1.0, 9.0]), z, z), z)
    # a padded coordinate (lo = hi = 0, u = 0) leaves the real ones' projection unchanged
    u = torch.tensor([[6.0, -2.0, 1.0], [12.0, 0.5, -9.0]])
    pad = torch.zeros(2, 1)
    out = project_zero_sum_box(torch.cat([u, pad], -1), torch.cat([lo.expand(2, 3), pad], -1),
                               torch.cat([hi.expand(2, 3), pad], -1))
    torch.testing.assert_close(out[:, :3], project_zero_sum_box(u, lo, hi))
    assert torch.all(out[:, 3] == 0)
    # exact in float32 too: the sum is zero to rounding, the bounds hold
    d = project_zero_sum_box(u, lo, hi)
    assert float(d.sum(-1).abs().max()) < 1e-5 and torch.all(d.abs() <= 5.0)


def test_a_feasible_deviation_is_its_own_projection_and_the_gradient_keeps_the_sum():
    lo, hi = torch.full((4,), -5.0), torch.full((4,), 5.0)
    d = torch.tensor([3.0, -1.0, -4.0, 2.0])
    torch.testing.assert_close(project_zero_sum_box(d, lo, hi), d)
    u = torch.tensor([7.0, 1.0, -2.0, 0.5], requires_grad=True)
    out = project_zero_sum_box(u, lo, hi)
    assert out[0].item() == 5.0  # clipped at its bound
    grad = torch.autograd.grad(out.sum(), u)[0]
    torch.testing.assert_close(grad, torch.zeros(4))  # no direction changes the sum
    # on the free greens the Jacobian is I - 11^T / k; the clipped green does not move
    jac = torch.autograd.functional.jacobian(lambda x: project_zero_sum_box(x, lo, hi),
                                             u.detach())
    free = torch.tensor([False, True, True, True])
    want = torch.eye(3) - torch.full((3, 3), 1 / 3)
    torch.testing.assert_close(jac[free][:, free], want)
    assert torch.all(jac[0] == 0) and torch.all(jac[:, 0] == 0)


def _actor(projection: str, base, delta=5.0, lo=None, hi=None) -> BoundedActors:
    base = torch.as_tensor(base, dtype=torch.float32).reshape(1, -1)
    n = base.shape[1]
    return BoundedActors([2], [n], Normalizer(torch.zeros(1, 2), torch.ones(1, 2)), base, delta,
                         hidden=(4,), projection=projection, min_greens=lo, max_greens=hi)


def test_exact_actor_reaches_every_feasible_deviation_the_centred_one_cannot():
    base = [30.0, 40.0, 20.0]
    exact, centred = _actor("exact", base), _actor("centered", base)
    d = torch.tensor([5.0, -2.5, -2.5])          # a whole delta on one green: feasible
    raw = torch.atanh(d / 5.0)
    torch.testing.assert_close(exact.squash(raw, 0), torch.tensor(base) + d)
    # the centred tanh's largest single-green move is delta (n-1)/n = 3.33 s
    big = centred.squash(torch.tensor([50.0, -50.0, -50.0]), 0) - torch.tensor(base)
    assert big[0].item() == pytest.approx(5.0 * 2 / 3, abs=1e-4)
    assert (exact.squash(torch.tensor([50.0, -50.0, -50.0]), 0)
            - torch.tensor(base))[0].item() == pytest.approx(5.0, abs=1e-4)


def test_exact_actor_keeps_the_plans_green_bounds():
    # green 0 is 2 s above its minimum: it may shorten by 2 s only; green 1 1 s below its max
    base, lo, hi = [12.0, 59.0, 30.0], [10.0, 10.0, 10.0], [60.0, 60.0, 60.0]
    exact = _actor("exact", base, lo=torch.tensor([lo]), hi=torch.tensor([hi]))
    centred = _actor("centered", base, delta=10.0)
    raws = 20 * torch.randn(500, 3, generator=torch.Generator().manual_seed(3))
    g = exact.squash(raws, 0)
    assert torch.all(g >= torch.tensor(lo) - 1e-4) and torch.all(g <= torch.tensor(hi) + 1e-4)
    torch.testing.assert_close(g.sum(-1), torch.full((500,), sum(base)))
    assert g[:, 0].min().item() == pytest.approx(10.0, abs=1e-3)  # it does reach the minimum
    assert centred.squash(raws, 0)[:, 0].min().item() < 10.0  # the old form leaves the bounds
    with pytest.raises(ValueError, match="outside"):
        _actor("exact", [5.0, 30.0], lo=torch.tensor([[10.0, 10.0]]))
    with pytest.raises(ValueError, match="projection"):
        _actor("simplex", base)


def test_the_env_runs_the_exact_actors_output_rounded_without_clip_back(short_arterial5):
    env = CycleSignalEnv(short_arterial5)
    actors, spec = untrained_bounded_actors(env, seed=4, delta_s=10.0)
    P = spec.max_greens
    lo, hi = torch.zeros(len(spec.agents), P), torch.zeros(len(spec.agents), P)
    for j, a in enumerate(spec.agents):
        n = env.base_plan[a].n_greens
        lo[j, :n] = torch.as_tensor(env.base_plan[a].min_green_s, dtype=torch.float32)
        hi[j, :n] = torch.as_tensor(env.base_plan[a].max_green_s, dtype=torch.float32)
    exact = BoundedActors(spec.obs_dims, spec.n_greens, actors.obs_norm, actors.base, 10.0,
                          projection="exact", min_greens=lo, max_greens=hi)
    exact.load_state_dict(actors.state_dict() | {"dev_low": exact.dev_low,
                                                 "dev_high": exact.dev_high})
    obs, _ = env.reset(seed=0)
    steps, moved = 0, 0.0
    while env.agents:
        x = torch.zeros(len(spec.agents), spec.max_obs)
        for j, a in enumerate(spec.agents):
            x[j, : obs[a].size] = torch.as_tensor(obs[a])
        with torch.no_grad():
            acts = {a: exact.agent_action(x, j)[: env.base_plan[a].n_greens].double().numpy()
                    for j, a in enumerate(spec.agents)}
        obs, _, _, _, infos = env.step(acts)
        for a, g in acts.items():
            space = env.action_space(a)
            np.testing.assert_array_equal(np.clip(g, space.low, space.high), g)  # no clip-back
            ran = infos[a]["greens"]
            assert np.abs(ran - g).max() < 1.0, (a, ran, g)  # only the rounding to seconds
            np.testing.assert_array_equal(ran, env.base_plan[a].project(g, env.cycle_s))
            moved = max(moved, float(np.abs(g - np.asarray(env.base_plan[a].greens_s)).max()))
        steps += 1
    assert steps >= 3 and moved > 1.0  # the untrained actor did deviate
    env.close()


def test_critics_see_deviations_in_the_chosen_units(tmp_path, request):
    small = request.getfixturevalue("noisy_dataset")
    from tsc_algos.maddpg import OfflineTrainer

    root, sc = small
    plan = sc.current_plan()
    seen = {}
    for mode in ("max_green", "deviation"):
        cfg = paper_config(components=("bounded",), iterations=2, eval_every=2, batch_size=8,
                            critic_action=mode, bounded_projection="exact")
        t = OfflineTrainer(root, plan, cfg, tmp_path / mode)
        assert np.isfinite(t.train()[-1]["loss_value"])
        base = t.actor.base
        seen[mode] = t.action_norm(base + 5.0 * (base > 0))  # every real green + 5 s
    real = (seen["deviation"] != 0)
    torch.testing.assert_close(seen["deviation"][real], torch.ones(int(real.sum())))
    scale = max(max(p.max_green_s) for p in plan)  # a / the largest maximum green
    torch.testing.assert_close(seen["max_green"][real] * scale, (t.actor.base + 5.0)[real])
    with pytest.raises(ValueError, match="critic_action"):
        paper_config(critic_action="seconds")


def test_free_actor_moves_each_cycle_and_its_policy_runs_in_own_cycle_mode(short_arterial5,
                                                                          tmp_path):
    """The paper's bounded action (no zero-sum rule): each green within delta of the base, the
    cycle moving with the action; the exported policy runs in own-cycle mode and what ran is
    its output rounded to whole seconds."""
    from tsc_algos.maddpg.policy import export_policy, load_policy
    from tsc_env.rollout import controller_env

    free = _actor("free", [30.0, 40.0, 20.0], lo=torch.tensor([[10.0, 10.0, 10.0]]),
                  hi=torch.tensor([[60.0, 60.0, 42.0]]))
    g = free.squash(torch.tensor([[50.0, 50.0, 50.0], [0.0, 0.0, 0.0]]), 0)
    torch.testing.assert_close(g, torch.tensor([[35.0, 45.0, 25.0], [30.0, 40.0, 20.0]]))
    assert _actor("free", [30.0], lo=torch.tensor([[10.0]])).squash(
        torch.tensor([-50.0]), 0).item() == pytest.approx(25.0)  # one green moves too
    assert free.env_kwargs == {"cycle": "own"} and _actor("exact", [1.0, 2.0]).env_kwargs == {}

    env = CycleSignalEnv(short_arterial5)
    actors, spec = untrained_bounded_actors(env, seed=5, delta_s=8.0)
    env.close()
    moving = BoundedActors(spec.obs_dims, spec.n_greens, actors.obs_norm, actors.base, 8.0,
                           projection="free")
    moving.load_state_dict(actors.state_dict())
    path = export_policy(moving, env.base_plan, spec, tmp_path / "free.pt")
    assert load_policy(path).env_kwargs == {"cycle": "own"}
    env, policy = controller_env(short_arterial5, f"policy:{path}")
    assert env.cycle_mode == "own"
    obs, _ = env.reset(seed=0)
    cycles = set()
    while env.agents:
        acts = policy(obs)
        obs, _, _, _, infos = env.step(acts)
        for a, g in acts.items():
            ran = infos[a]["greens"]
            assert np.abs(ran - g).max() <= 0.5 + 1e-6, (a, ran, g)
            cycles.add(round(float(ran.sum())))
    assert len(cycles) > 1  # the intersections' cycles moved with the action
    env.close()
