"""Stage 2 on plans with offsets: what it reads and writes is what the env ran.

With offsets, an intersection's greens start at its own next cycle start, ``switch_s``, after the
decision; until then it finishes its running cycle. Batch augmentation, the recorded data and the
exported policy must follow that: these tests record real arterial5 episodes of offset plans and
check every augmented row against the env's own record of what it executed.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import torch

from tsc_algos.data import DatasetSpec
from tsc_algos.data.tables import episode_to_tensordicts
from tsc_algos.data.transforms import BatchAugmentation
from tsc_env.env import CycleSignalEnv
from tsc_env.rollout import controller_env, run_episode

# J1 the reference (offset 0: greens start at the decision). "tails": J2 starts 3 s after the
# decision (it runs its previous cycle's last 3 s first), J3-J5 long after it, still in their
# previous cycle's first green at the decision. "late": every intersection but J1 starts long
# after the decision, each in its previous cycle's first green then (the rows a rule that
# shortens every first green from the decision on would get wrong).
OFFSETS = {"tails": {"J1": 0, "J2": 3, "J3": 140, "J4": 100, "J5": 120},
           "late": {"J1": 0, "J2": 100, "J3": 140, "J4": 100, "J5": 120}}


@pytest.fixture(scope="module", params=sorted(OFFSETS))
def offset_episode(request, short_arterial5):
    """One recorded episode (4 cycles) of the current plan with the offsets above and 2-s
    zero-sum noise per cycle: the env's per-step infos (with traces) and the tables."""
    sc = short_arterial5
    plan = sc.current_plan().with_offsets(OFFSETS[request.param])
    env = CycleSignalEnv(sc, plan=plan, record_trace=True, emissions=False)
    rng = np.random.default_rng(0)
    try:
        obs, _ = env.reset(seed=3)
        cycles = []
        while env.agents:
            actions = {}
            for a in env.agents:
                g = np.asarray(plan[a].greens_s, float)
                noise = rng.normal(0.0, 2.0, g.size)
                actions[a] = g + noise - noise.mean()
            next_obs, _, _, truncs, infos = env.step(actions)
            cycles.append({"obs": obs, "infos": infos, "next_obs": next_obs,
                           "truncated": all(truncs.values())})
            obs = next_obs
        spec = DatasetSpec.from_env(env)
    finally:
        env.close()
    tr, st = episode_to_tensordicts(spec, cycles, plan.greens, 0)
    return request.param, plan, spec, cycles, tr, st


def test_the_tables_record_when_each_agents_greens_start(offset_episode):
    _, plan, spec, cycles, tr, _ = offset_episode
    for t, c in enumerate(cycles):
        for j, a in enumerate(spec.agents):
            info = c["infos"][a]
            assert int(tr["agents", "switch_delay_s"][t, j]) == info["switch_s"] - info["time_s"]
            # the env's switch is the agent's own cycle start: decision + offset (J1's is 0)
            assert info["switch_s"] - info["time_s"] == plan[a].offset_s


def test_every_augmented_row_is_what_the_env_ran_from_that_state(offset_episode):
    """Each row BA adds (cycle t, shift k) against the env's infos of cycle t: the state is the
    trace's at the decision + k delta; an agent whose greens start at or after that second keeps
    its executed greens (it still runs its previous cycle's tail); one whose greens started is in
    their first green then (the trace's phase) and keeps what remains of it,
    ``switch_s + green_1 - now``; the rewards are the cycle's from step k on."""
    name, plan, spec, cycles, tr, st = offset_episode
    d = spec.delta_s
    out = BatchAugmentation(d).expand(tr, st)
    T = tr.batch_size[0]
    rows = out[T:]
    assert rows.batch_size[0] > 0, "the offset plan's cycles have shifts to augment"
    seen = {"waiting": 0, "started late": 0, "started at the decision": 0}
    for r in range(rows.batch_size[0]):
        t, k = int(rows["cycle_index"][r]), int(rows["augment_k"][r])
        now = cycles[t]["infos"][spec.agents[0]]["time_s"] + k * d
        for j, a in enumerate(spec.agents):
            info, n = cycles[t]["infos"][a], plan[a].n_greens
            trace = info["trace"]
            executed = np.asarray(info["greens"], np.float64)
            action = rows["agents", "action"][r, j, :n].double().numpy()
            np.testing.assert_array_equal(rows["agents", "observation"][r, j, :trace[
                "observation"].shape[1]].numpy(), trace["observation"][k])
            if now <= info["switch_s"]:
                seen["waiting"] += 1
                np.testing.assert_array_equal(action, executed)
            else:
                seen["started late" if info["switch_s"] > info["time_s"] else
                     "started at the decision"] += 1
                assert trace["phase_index"][k] == plan[a].green_indices[0]
                remaining = info["switch_s"] + executed[0] - now
                assert remaining > 0
                np.testing.assert_array_equal(action, np.r_[remaining, executed[1:]])
        trace = cycles[t]["infos"][spec.agents[0]]["trace"]
        rest_s = trace["duration_s"][k:].sum()
        assert float(rows["cycle_s"][r]) == rest_s
        assert float(rows["next", "reward"][r]) == pytest.approx(
            float(trace["reward_global"][k:].astype(np.float64).sum() / (rest_s / d)))
    assert seen["waiting"] and seen["started at the decision"]
    if name == "tails":
        assert seen["started late"]


def test_tables_without_delays_augment_as_cycles_that_start_together(offset_episode):
    """Tables recorded before the delays were (no field) read as delay 0, the rule for plans
    without offsets: the rows are those of the same tables with every delay set to 0."""
    *_, tr, st = offset_episode
    zero = tr.clone()
    zero["agents", "switch_delay_s"] = torch.zeros_like(zero["agents", "switch_delay_s"])
    legacy = tr.clone()
    del legacy["agents", "switch_delay_s"]
    a = BatchAugmentation(5).expand(zero, st)
    b = BatchAugmentation(5).expand(legacy, st)
    assert torch.equal(a["agents", "action"], b["agents", "action"])
    assert torch.equal(a["augment_k"], b["augment_k"])


@pytest.mark.parametrize("cycle_step_s", [0.0, 8.0])
def test_a_policy_that_outputs_its_plan_runs_the_offset_plan_bit_for_bit(
        tmp_path, short_arterial5, cycle_step_s):
    """A bounded policy whose actors output no deviation (and no cycle change) around an offset
    plan, exported and benched as ``policy:PATH``, gives the plan's own episode (``plan:PATH``)
    metric for metric: the export keeps the offsets, the env runs them the same way."""
    from tsc_algos.maddpg.modules import BoundedActors, Normalizer
    from tsc_algos.maddpg.policy import export_policy, load_policy

    sc = short_arterial5
    plan = sc.current_plan().with_offsets(OFFSETS["tails"]).project(140)
    plan_path = tmp_path / "plan.json"
    plan.save(plan_path)
    env = CycleSignalEnv(sc, plan=plan)
    spec = DatasetSpec.from_env(env)
    env.close()
    n, dim, p = len(spec.agents), spec.max_obs, spec.max_greens
    base = torch.zeros(n, p)
    for j, a in enumerate(spec.agents):
        base[j, :plan[a].n_greens] = torch.as_tensor(plan[a].greens_s, dtype=torch.float32)
    lo = torch.zeros(n, p)
    hi = torch.zeros(n, p)
    for j, a in enumerate(spec.agents):
        lo[j, :plan[a].n_greens] = torch.as_tensor(plan[a].min_green_s, dtype=torch.float32)
        hi[j, :plan[a].n_greens] = torch.as_tensor(plan[a].max_green_s, dtype=torch.float32)
    actors = BoundedActors(spec.obs_dims, spec.n_greens,
                           Normalizer(torch.zeros(n, dim), torch.ones(n, dim)), base, 10.0,
                           projection="exact", min_greens=lo, max_greens=hi,
                           cycle_step_s=cycle_step_s)
    with torch.no_grad():
        for net in actors.nets:
            net[-1].weight.zero_()
            net[-1].bias.zero_()
    path = export_policy(actors, plan, spec, tmp_path / "policy.pt")
    assert load_policy(path).base_plan.offsets_s == plan.offsets_s
    results = {}
    for controller in (f"plan:{plan_path}", f"policy:{path}"):
        env, policy = controller_env(sc, controller, emissions=False)
        try:
            results[controller] = dataclasses.asdict(run_episode(env, policy, 7).metrics)
        finally:
            env.close()
    plan_metrics, policy_metrics = results.values()
    assert plan_metrics["arrived"] > 0
    np.testing.assert_equal(policy_metrics, plan_metrics)  # NaN (no emissions) equals NaN
