"""Ensembles of exported policies (:func:`tsc_algos.maddpg.policy.export_ensemble`): the
members' mean greens, on the members' median cycle, projected as the env runs them; one file
that ``load_policy`` and ``tsc bench policy:`` read like a single policy."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch
from conftest import exported_untrained_policies

from tsc_algos.data.spec import DatasetSpec
from tsc_algos.maddpg import BoundedActors, mean_plan
from tsc_algos.maddpg.policy import EnsemblePolicy, export_ensemble, export_policy, load_policy
from tsc_env.rollout import controller_env, run_controller


@pytest.fixture
def members(short_arterial5, tmp_path):
    """Three exported untrained policies (different weights) around the env's base plan, the
    plan and one observation of each agent."""
    return exported_untrained_policies(short_arterial5, tmp_path, (1, 2, 3))


def test_the_ensemble_runs_the_members_mean_greens(members, tmp_path):
    paths, plan, obs = members
    ens = load_policy(export_ensemble(paths, tmp_path / "ens.pt"))
    assert isinstance(ens, EnsemblePolicy) and ens.base_plan == plan
    each = [load_policy(p)(obs) for p in paths]
    got = ens(obs)
    for a in plan.tls_ids:
        mean = np.mean([g[a].astype(np.float64) for g in each], axis=0)
        want = plan[a].project(np.clip(mean, plan[a].min_green_s, plan[a].max_green_s),
                               plan[a].cycle_s)
        np.testing.assert_array_equal(got[a], want.astype(np.float32))
        assert got[a].sum() == pytest.approx(sum(plan[a].greens_s))  # on the plan's cycle
    # the members differ, so the mean is none of them (the check can fail)
    assert any(not np.allclose(got[a], each[0][a], atol=0.5) for a in plan.tls_ids)


def test_a_missing_observation_gets_the_ensemble_plan(members, tmp_path):
    paths, plan, obs = members
    ens = load_policy(export_ensemble(paths, tmp_path / "ens.pt"))
    agent = plan.tls_ids[1]
    got = ens({**obs, agent: None})
    np.testing.assert_array_equal(got[agent], np.asarray(plan[agent].greens_s, np.float32))
    np.testing.assert_array_equal(got[plan.tls_ids[0]], ens(obs)[plan.tls_ids[0]])


def test_an_ensemble_of_copies_is_that_controller_in_the_env(members, short_arterial5,
                                                             tmp_path):
    """The env runs the ensemble's (already projected) greens as it runs the member's own."""
    paths, _, _ = members
    ens = export_ensemble([paths[0], paths[0]], tmp_path / "copies.pt")
    other = export_ensemble(paths, tmp_path / "ens.pt")
    runs = [run_controller(short_arterial5, f"policy:{p}", 0).metrics.to_dict()
            for p in (paths[0], ens, other)]
    assert runs[1] == runs[0]
    assert runs[2] != runs[0]  # another controller: the comparison can fail


def _cycle_member(env, spec, cycle_change_s: float, path, projection: str = "exact"):
    """An exact bounded policy with a learned shared-cycle change of ``cycle_change_s`` (or,
    ``projection="free"``, the free form, without one)."""
    plan = env.base_plan
    agents = list(spec.agents)
    N, P = len(agents), spec.max_greens
    base, lo, hi = (torch.zeros(N, P) for _ in range(3))
    for j, a in enumerate(agents):
        n = plan[a].n_greens
        base[j, :n] = torch.tensor(plan[a].greens_s, dtype=torch.float32)
        lo[j, :n] = torch.tensor(plan[a].min_green_s, dtype=torch.float32)
        hi[j, :n] = torch.tensor(plan[a].max_green_s, dtype=torch.float32)
    D = spec.max_obs
    from tsc_algos.maddpg import Normalizer

    actors = BoundedActors(spec.obs_dims, spec.n_greens, Normalizer(torch.zeros(N, D),
                                                                    torch.ones(N, D)),
                           base, 5.0, projection=projection, min_greens=lo,
                           max_greens=hi, cycle_step_s=4.0 if projection == "exact" else 0.0)
    if projection == "exact":
        with torch.no_grad():
            actors.cycle_shift.fill_(math.atanh(cycle_change_s / 4.0))
    return export_policy(actors, plan, spec, path)


def test_the_ensemble_runs_on_the_members_median_cycle(short_arterial5, tmp_path):
    env, _ = controller_env(short_arterial5, "current")
    obs, _ = env.reset(seed=0)
    spec = DatasetSpec.from_env(env)
    cycle = env.base_plan.shared_cycle_s
    paths = [_cycle_member(env, spec, c, tmp_path / f"c{i}.pt")
             for i, c in enumerate((3.0, -2.0, 1.0))]
    env.close()
    ens = load_policy(export_ensemble(paths, tmp_path / "ens.pt"))
    assert ens.base_plan.shared_cycle_s == cycle + 1           # the median of +3, -2, +1
    assert ens.base_plan == load_policy(paths[2]).base_plan    # that member's plan
    got = ens(obs)
    for a in ens.base_plan.tls_ids:                            # every green on that cycle
        assert got[a].sum() == pytest.approx(sum(ens.base_plan[a].greens_s))
    even = load_policy(export_ensemble(paths[:2], tmp_path / "even.pt"))
    assert even.base_plan.shared_cycle_s == cycle - 2          # the lower median


def test_the_mean_plan_of_an_ensemble_is_its_members_mean(members, tmp_path):
    paths, plan, _ = members
    ens = load_policy(export_ensemble(paths, tmp_path / "ens.pt"))
    states = torch.randn(20, len(plan.tls_ids), ens.max_obs,
                         generator=torch.Generator().manual_seed(0))
    got = mean_plan(ens, states)
    with torch.no_grad():
        each = torch.stack([load_policy(p).actors(states).double() for p in paths])
    each = each.mean(0).mean(0)
    for j, a in enumerate(plan.tls_ids):
        n = plan[a].n_greens
        want = ens.on_base_cycle(a, each[j, :n].numpy())
        np.testing.assert_array_equal(got[a].greens_s, want)


def test_bad_ensembles_are_refused(members, tmp_path):
    paths, plan, _ = members
    with pytest.raises(ValueError, match="at least 2 member policies; got 1"):
        export_ensemble(paths[:1], tmp_path / "x.pt")
    ens = export_ensemble(paths[:2], tmp_path / "ens.pt")
    with pytest.raises(ValueError, match="is an ensemble already"):
        export_ensemble([ens, paths[2]], tmp_path / "x.pt")
    data = torch.load(paths[0], weights_only=True)
    spec = DatasetSpec.from_dict(data["spec"] | {"agents": list(reversed(data["spec"]["agents"]))})
    foreign = export_policy(load_policy(paths[0]).actors, plan, spec, tmp_path / "foreign.pt")
    with pytest.raises(ValueError, match=r"foreign\.pt: agents .* differ"):
        export_ensemble([paths[0], foreign], tmp_path / "x.pt")
    assert not (tmp_path / "x.pt").exists()


def test_members_of_the_free_form_or_another_layout_are_refused(members, short_arterial5,
                                                                tmp_path):
    paths, _, _ = members
    env, _ = controller_env(short_arterial5, "current")
    spec = DatasetSpec.from_env(env)
    free = _cycle_member(env, spec, 0.0, tmp_path / "free.pt", projection="free")
    env.close()
    with pytest.raises(ValueError, match=r"free\.pt: a policy of the free bounded action"):
        export_ensemble([paths[0], free], tmp_path / "x.pt")
    data = torch.load(paths[0], weights_only=True)
    data["n_greens"] = [*data["n_greens"][:-1], data["n_greens"][-1] + 1]
    torch.save(data, tmp_path / "other.pt")
    with pytest.raises(ValueError, match=r"other\.pt: n_greens .* differ .* same intersections"):
        export_ensemble([paths[0], tmp_path / "other.pt"], tmp_path / "x.pt")
    assert not (tmp_path / "x.pt").exists()
