"""NES pieces without the simulator: samplers keep the constraint, mirrors, shaping, the loss."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st
from tensordict import TensorDict

from tsc_algos.nes import (
    NESLoss,
    PerturbationSampler,
    PlanGeometry,
    PlanParameters,
    centered_ranks,
    integer_members,
)
from tsc_algos.nes.perturbation import apply_perturbation
from tsc_env.plan import IntersectionProgram, Phase, SignalPlan


def make_plan(greens_per_tls, min_s=10, max_s=120, yellow=3):
    progs = []
    for k, greens in enumerate(greens_per_tls):
        phases = []
        for g in greens:
            phases += [Phase("G" * 2, int(g)), Phase("y" * 2, yellow)]
        idx = tuple(range(0, 2 * len(greens), 2))
        progs.append(IntersectionProgram(f"T{k}", tuple(phases), idx, (min_s,) * len(greens),
                                         (max_s,) * len(greens)))
    return SignalPlan(tuple(progs))


ARTERIAL_LIKE = make_plan([[12, 14, 56, 32, 14], [66, 18, 56], [82, 53], [80, 55], [70, 65]])


def assert_feasible(geom: PlanGeometry, x: np.ndarray, atol=1e-6):
    cycles = geom.cycles(x)
    assert np.allclose(cycles, cycles[0], atol=atol), cycles
    assert np.all(x >= geom.lower - atol) and np.all(x <= geom.upper + atol)


@settings(derandomize=True, max_examples=100, deadline=None)
@given(seed=st.integers(0, 10_000), sigma=st.floats(0.5, 40.0),
       kind=st.sampled_from(["least_phases", "conditioned"]),
       scale=st.sampled_from(["n", "sqrt"]))
def test_every_sampled_plan_meets_cycle_and_bounds(seed, sigma, kind, scale):
    """Real-valued members and their whole-second versions are all feasible, exactly."""
    plan = make_plan([[12, 14, 56, 32, 14], [66, 18, 56], [10, 129 - 10 - 3 * 2 + 2]])
    plan = plan.project(plan.cycles_s["T0"])
    geom = PlanGeometry.from_plan(plan)
    sampler = PerturbationSampler(geom, sigma, kind, scale)
    members = sampler.population(plan.to_vector(), 10, np.random.default_rng(seed))
    for x in members:
        assert_feasible(geom, x)
    ints = integer_members(geom, members)
    for x in ints:
        assert np.all(x == np.round(x))
        assert len(set(geom.cycles(x))) == 1
        plan.with_vector(x)  # a valid SignalPlan


def test_least_phases_anchor_is_the_fewest_greens_and_sets_delta_c():
    geom = PlanGeometry.from_plan(ARTERIAL_LIKE)
    sampler = PerturbationSampler(geom, 3.0, "least_phases")
    theta = ARTERIAL_LIKE.to_vector()
    delta, delta_c = sampler.raw(theta, np.random.default_rng(0))
    sums = [delta[s].sum() for s in geom.slices]
    assert np.allclose(sums, delta_c)
    assert delta_c == pytest.approx(delta[geom.slices[2]].sum())  # T2: the first 2-green one


def test_mirror_follows_the_papers_example():
    """12 s with eps = +4 gives 16 s; the mirror 8 s is clipped to the 10-s bound."""
    plan = make_plan([[12, 40]])
    geom = PlanGeometry.from_plan(plan)
    theta = plan.to_vector()
    delta = np.array([4.0, -4.0])
    plus = apply_perturbation(geom, theta, delta, 0.0)
    minus = apply_perturbation(geom, theta, -delta, 0.0)
    np.testing.assert_allclose(plus, [16, 36])
    np.testing.assert_allclose(minus, [10, 42])


def test_conditioned_scales():
    """Anchor deltas ~ N(0, sigma/sqrt(n)), others ~ N(0, sigma/n): check the empirical spread."""
    geom = PlanGeometry.from_plan(make_plan([[60, 60, 60, 60], [60, 60, 60, 60]], max_s=600))
    sampler = PerturbationSampler(geom, 8.0, "conditioned", "n")
    theta = np.full(8, 60.0)
    rng = np.random.default_rng(1)
    firsts = np.array([sampler.raw(theta, rng)[0][[0, 4]] for _ in range(4000)])
    # each first delta is the anchor's (sd 8/2 = 4) half the time, the other's (sd 8/4 = 2) else
    assert firsts.std() == pytest.approx(np.sqrt((16 + 4) / 2), rel=0.05)


def test_centered_ranks():
    f = torch.tensor([3.0, -1.0, 10.0, 0.5])
    r = centered_ranks(f)
    assert r.sum().item() == pytest.approx(0.0)
    assert r.max().item() == pytest.approx(0.5) and r.min().item() == pytest.approx(-0.5)
    assert torch.argmax(r).item() == 2 and torch.argmin(r).item() == 1
    tied = centered_ranks(torch.tensor([1.0, 1.0, 2.0]))
    assert tied[0] == tied[1] and tied.sum().item() == pytest.approx(0.0)


def fixed_batch():
    gen = torch.Generator().manual_seed(0)
    delta = torch.randn(20, 6, generator=gen, dtype=torch.float64) * 2.5
    fit = centered_ranks(torch.randn(20, generator=gen))
    return TensorDict({"perturbation": delta, "shaped_fitness": fit}, batch_size=[20])


def test_nes_loss_gradient_is_minus_the_closed_form_estimate():
    sigma = 2.5
    theta0 = torch.arange(6, dtype=torch.float64) + 10
    loss = NESLoss(PlanParameters(theta0), sigma)
    batch = fixed_batch()
    out = loss(batch)
    out["loss_nes"].backward()
    eps = batch["perturbation"] / sigma
    expected = (batch["shaped_fitness"][:, None] * eps).sum(0) / (20 * sigma)
    torch.testing.assert_close(loss.theta.grad, -expected)
    assert set(out.keys()) >= {"loss_nes", "grad_norm_estimate"}


def test_one_sgd_step_reproduces_the_papers_update():
    """theta_{t+1} = theta_t + alpha / (n sigma) sum_i F_i eps_i (eq. ES_update)."""
    sigma, alpha = 2.5, 7.0
    theta0 = torch.arange(6, dtype=torch.float64) + 10
    loss = NESLoss(PlanParameters(theta0), sigma)
    opt = torch.optim.SGD(loss.parameters(), lr=alpha)
    batch = fixed_batch()
    opt.zero_grad()
    loss(batch)["loss_nes"].backward()
    opt.step()
    eps = batch["perturbation"] / sigma
    expected = theta0 + alpha / (20 * sigma) * (batch["shaped_fitness"][:, None] * eps).sum(0)
    torch.testing.assert_close(loss.theta.detach(), expected)


def test_loss_keys_are_configurable():
    loss = NESLoss(PlanParameters(torch.zeros(6, dtype=torch.float64)), 1.0)
    loss.set_keys(perturbation="delta", shaped_fitness="F")
    batch = fixed_batch().rename_key_("perturbation", "delta").rename_key_("shaped_fitness", "F")
    assert torch.isfinite(loss(batch)["loss_nes"])


def test_sampler_bad_arguments():
    geom = PlanGeometry.from_plan(ARTERIAL_LIKE)
    with pytest.raises(ValueError, match="sampler kind='x'"):
        PerturbationSampler(geom, 1.0, "x")
    with pytest.raises(ValueError, match="sigma"):
        PerturbationSampler(geom, 0.0)


def test_a_checkpoint_of_a_removed_option_is_refused_by_name(tmp_path):
    """A search checkpoint written by an earlier version with an option this one removed
    (sigma adaptation, Adam, recorded jitter) is not resumed with other behaviour; the same
    checkpoint at the removed fields' kept values (what that version wrote by default) is."""
    import json

    from tsc_algos.nes.trainer import NESConfig, checked_resume_config, write_checkpoint
    from tsc_env.scenarios import get_scenario

    plan = get_scenario("arterial5").current_plan()
    n = len(plan.to_vector())
    state = {"theta": plan.to_vector().tolist(), "generation": 1, "queries": 20, "history": []}
    path = tmp_path / "checkpoint.json"
    cfg = NESConfig()
    for removed, ok in (({"sigma_lr": 0.0, "optimizer": "sgd", "record_jitter_s": 0.0}, True),
                        ({"sigma_lr": 0.3}, False), ({"optimizer": "adam"}, False)):
        write_checkpoint(path, cfg, state, plan)
        data = json.loads(path.read_text())
        data["config"].update(removed)
        path.write_text(json.dumps(data))
        if ok:
            assert checked_resume_config(path, cfg, plan, n)["state"]["queries"] == 20
        else:
            with pytest.raises(ValueError, match=r"removed options .*1b72e47"):
                checked_resume_config(path, cfg, plan, n)
