"""The offline stage's shared-cycle step (``cycle_step_s``) and the exploration data it learns
from (``explore(cycle_shift_s=...)``).

- :func:`project_zero_sum_box` with a ``total``: the Euclidean projection onto
  ``{sum d = total, low <= d <= high}``, its gradient in ``total`` one per row;
- bounded actors with a cycle step: every intersection's greens sum to the base plan's plus the
  same learned change, the state-dependent part around it, within the green bounds;
- the exported policy carries the base plan on the changed cycle (the change rounded to whole
  seconds) and the env runs its greens on that shared cycle without clip-back;
- exploration episodes on their own cycle: one cycle per episode, different between episodes,
  reproducible, the episode's plan recorded as its base;
- bad settings are refused, naming the parameter and what is valid.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import torch
from conftest import exact_actors_3x2, paper_config, reference_tau, untrained_bounded_actors

from tsc_algos.data import explore
from tsc_algos.data.collect import episode_cycle_plan
from tsc_algos.maddpg import BoundedActors, Normalizer
from tsc_algos.maddpg.modules import project_zero_sum_box
from tsc_algos.maddpg.policy import export_policy, load_policy
from tsc_env.rollout import controller_env

BASE = torch.tensor([[60.0, 40.0, 20.0], [80.0, 30.0, 0.0]])
N_GREENS = [3, 2]


def test_projection_onto_a_given_sum_is_euclidean_and_its_gradient_moves_the_sum():
    g = torch.Generator().manual_seed(1)
    for n in (1, 2, 5):
        u = 8 * torch.randn(100, n, generator=g, dtype=torch.float64)
        lo = -torch.rand(100, n, generator=g, dtype=torch.float64) * 6
        hi = torch.rand(100, n, generator=g, dtype=torch.float64) * 6
        w = torch.rand(100, 1, generator=g, dtype=torch.float64)
        total = (lo.sum(-1, keepdim=True) * w + hi.sum(-1, keepdim=True) * (1 - w))
        total.requires_grad_(True)
        d = project_zero_sum_box(u, lo, hi, total)
        assert torch.all(d >= lo - 1e-9) and torch.all(d <= hi + 1e-9)
        np.testing.assert_allclose(d.sum(-1).detach().numpy(), total.detach()[:, 0].numpy(),
                                   atol=1e-9)
        for k in range(0, 100, 13):
            x, a, b = u[k].numpy(), lo[k].numpy(), hi[k].numpy()
            t = float(total[k, 0].detach())
            np.testing.assert_allclose(d[k].detach().numpy(),
                                       np.clip(x - reference_tau(x, a, b, t), a, b), atol=1e-7)
        (grad,) = torch.autograd.grad(d.sum(), total)
        inside = ((d > lo + 1e-6) & (d < hi - 1e-6)).any(-1)  # a free coordinate carries it
        np.testing.assert_allclose(grad[inside, 0].numpy(), 1.0, atol=1e-9)
    # a scalar total of 0 is the zero-sum projection itself
    u, lo, hi = torch.tensor([[3.0, -1.0, 9.0]]), -torch.ones(1, 3) * 4, torch.ones(1, 3) * 4
    torch.testing.assert_close(project_zero_sum_box(u, lo, hi, 0.0),
                               project_zero_sum_box(u, lo, hi))


def actors(cycle_step_s=10.0, delta=5.0, raw=((0.0, 0.0, 0.0), (0.0, 0.0))):
    return exact_actors_3x2(delta, raw, cycle_step_s=cycle_step_s)


def test_cycle_step_moves_every_intersections_cycle_by_one_learned_change():
    a = actors()
    with torch.no_grad():
        a.cycle_shift.fill_(math.atanh(-0.6))  # c = 10 tanh(.) = -6 s
    assert float(a.cycle_change_s().detach()) == pytest.approx(-6.0)
    g = a(torch.zeros(1, 2, 3))[0]
    # zero network output: the base plan on the shorter cycle, the change shared equally
    torch.testing.assert_close(g[0], torch.tensor([58.0, 38.0, 18.0]))
    torch.testing.assert_close(g[1, :2], torch.tensor([77.0, 27.0]))
    # saturated networks: still the same cycle change for both, inside the green bounds
    sat = actors(raw=((20.0, -20.0, -20.0), (-20.0, 20.0)))
    with torch.no_grad():
        sat.cycle_shift.copy_(a.cycle_shift)
    h = sat(torch.zeros(4, 2, 3))
    for j, n in enumerate(N_GREENS):
        np.testing.assert_allclose(h[:, j, :n].sum(-1).detach().numpy(),
                                   float(BASE[j, :n].sum()) - 6.0, atol=1e-4)
        assert (h[:, j, :n] >= 10.0 - 1e-4).all() and (h[:, j, :n] <= 90.0 + 1e-4).all()
    # the actor's gradient reaches the one cycle parameter
    (grad,) = torch.autograd.grad(h[:, :, :2].sum(), sat.cycle_shift)
    assert float(grad.abs()) > 0
    # off: no parameter, no change
    off = actors(cycle_step_s=0.0)
    assert not hasattr(off, "cycle_shift") and float(off.cycle_change_s().detach()) == 0.0


def test_bad_cycle_step_settings_are_refused():
    norm = Normalizer(torch.zeros(2, 3), torch.ones(2, 3))
    with pytest.raises(ValueError, match=r"cycle_step_s=5\.0 needs projection='exact'"):
        BoundedActors([3, 3], N_GREENS, norm, BASE, 5.0, cycle_step_s=5.0)
    with pytest.raises(ValueError, match=r"cycle_step_s=nan; expected seconds >= 0"):
        BoundedActors([3, 3], N_GREENS, norm, BASE, 5.0, projection="exact",
                      cycle_step_s=float("nan"))
    # agent 1's greens at their minimum cannot shorten its cycle by 5 s
    with pytest.raises(ValueError, match=r"agent 1's greens can shorten its cycle by 0 s"):
        BoundedActors([3, 3], N_GREENS, norm, BASE, 5.0, projection="exact",
                      min_greens=torch.tensor([[10.0] * 3, [80.0, 30.0, 0.0]]),
                      cycle_step_s=5.0)
    with pytest.raises(ValueError, match=r"cycle_step_s=5\.0 needs the bounded component"):
        paper_config(cycle_step_s=5.0)
    with pytest.raises(ValueError, match=r"cycle_step_s=-1\.0; expected a finite number >= 0"):
        paper_config(cycle_step_s=-1.0, bounded_projection="exact")


def test_the_exported_policy_runs_on_its_learned_shared_cycle(short_arterial5, tmp_path):
    env, _ = controller_env(short_arterial5, "current")
    plan, cycle = env.base_plan, env.cycle_s
    actors0, spec = untrained_bounded_actors(env, seed=6, delta_s=6.0)
    env.close()
    P = spec.max_greens
    lo, hi = torch.zeros(len(spec.agents), P), torch.zeros(len(spec.agents), P)
    for j, a in enumerate(spec.agents):
        n = plan[a].n_greens
        lo[j, :n] = torch.as_tensor(plan[a].min_green_s, dtype=torch.float32)
        hi[j, :n] = torch.as_tensor(plan[a].max_green_s, dtype=torch.float32)
    moving = BoundedActors(spec.obs_dims, spec.n_greens, actors0.obs_norm, actors0.base, 6.0,
                           projection="exact", min_greens=lo, max_greens=hi, cycle_step_s=20.0)
    state = actors0.state_dict() | {"dev_low": moving.dev_low, "dev_high": moving.dev_high,
                                    "cycle_shift": torch.tensor([math.atanh(-12.4 / 20.0)])}
    moving.load_state_dict(state)
    path = export_policy(moving, plan, spec, tmp_path / "cycle.pt")
    policy = load_policy(path)
    # the change rounded to whole seconds (-12), the base plan projected onto that cycle
    assert policy.base_plan.shared_cycle_s == cycle - 12
    assert policy.base_plan.greens == plan.project(cycle - 12).greens
    assert float(policy.actors.cycle_change_s().detach()) == pytest.approx(-12.0, abs=1e-3)
    env, policy = controller_env(short_arterial5, f"policy:{path}")
    assert env.cycle_s == cycle - 12
    obs, _ = env.reset(seed=0)
    steps = 0
    while env.agents:
        acts = policy(obs)
        obs, _, _, _, infos = env.step(acts)
        for a, g in acts.items():
            lost = plan[a].lost_time_s
            assert float(g.sum()) == pytest.approx(cycle - 12 - lost, abs=1e-3)
            ran = infos[a]["greens"]
            assert np.abs(ran - g).max() < 1.0, (a, ran, g)  # only the rounding to seconds
            assert float(ran.sum()) == cycle - 12 - lost
        steps += 1
    assert steps >= 3
    env.close()


def test_exploration_runs_each_episode_on_its_own_cycle(arterial5, tmp_path):
    sc = dataclasses.replace(arterial5, end_s=arterial5.begin_s + 600, warmup_s=30)
    plan = sc.current_plan()
    C = plan.shared_cycle_s
    ds = explore(str(tmp_path / "x"), sc, plan, episodes=2, noise_s=2.0, cycle_shift_s=10.0,
                 workers=1)
    cycles = []
    for cid in ds.chunk_ids():
        tr, _, info = ds.load_chunk(cid)
        assert info["cycle_shift_s"] == 10.0
        ep_plan = episode_cycle_plan(plan, 10.0, info["seed"], info["episode"])
        assert info["cycle_s"] == ep_plan.shared_cycle_s
        act, base = tr["agents", "action"].numpy(), tr["agents", "base_action"].numpy()
        lost = np.array([p.lost_time_s for p in plan])
        # every cycle of the episode on the episode's cycle, noise zero-sum around its plan
        np.testing.assert_allclose(act.sum(-1) + lost, info["cycle_s"], atol=1e-6)
        np.testing.assert_allclose(base.sum(-1) + lost, info["cycle_s"], atol=1e-6)
        cycles.append(info["cycle_s"])
    assert len(set(cycles)) == 2 and C not in cycles
    # reproducible from the episode's seed, and without a cycle shift the plan itself
    assert episode_cycle_plan(plan, 10.0, 5, 3) == episode_cycle_plan(plan, 10.0, 5, 3)
    assert episode_cycle_plan(plan, 0.0, 5, 3) is plan
    with pytest.raises(ValueError, match="cycle_shift_s"):
        explore(str(tmp_path / "y"), sc, plan, episodes=1, cycle_shift_s=-2.0)


def test_cycle_step_only_around_plans_with_one_cycle_and_no_offsets(arterial5):
    """The recipe's cycle step is kept around a plan whose intersections share one cycle and
    start it together; around offsets (timed for that cycle) or own cycles it is 0, said so."""
    from tsc_algos.maddpg.trainer import OfflineConfig

    plain = arterial5.current_plan()
    assert plain.shared_cycle_s == 150 and not any(plain.offsets_s.values())
    cfg, note = OfflineConfig().for_plan(plain)
    assert cfg.cycle_step_s == 8.0 and note is None
    coordinated = plain.with_offsets({"J2": 40, "J4": 75})
    cfg, note = OfflineConfig().for_plan(coordinated)
    assert cfg.cycle_step_s == 0.0
    assert "coordinated by offsets ({'J2': 40, 'J4': 75} s on its 150-s cycle)" in note
    assert "cycle_step_s 8 -> 0" in note
    assert cfg == OfflineConfig(cycle_step_s=0.0)  # nothing else changes
    j1 = plain["J1"].greens_s
    own = plain.with_greens({"J1": [j1[0] + 10, *j1[1:]]})  # J1's cycle 160 s, the others 150
    assert own.shared_cycle_s is None
    cfg, note = OfflineConfig().for_plan(own)
    assert cfg.cycle_step_s == 0.0 and "runs its own cycle per intersection" in note
