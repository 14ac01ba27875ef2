"""The whole two-stage pipeline end to end on a tiny user model (minutes become seconds), with
exploration episodes; its table's "stage-1 plan" and "offline MADDPG" rows are independent
evaluations of what it wrote, and it ships the offline controller only where it beat the plan on
the validation seeds."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest
from conftest import assert_run_environment, paper_config

from tsc_algos.cli import main
from tsc_algos.data import OfflineDataset
from tsc_algos.maddpg import load_policy, mean_plan
from tsc_env import CycleSignalEnv, SignalPlan
from tsc_env.scenarios import get_scenario

EVAL_SEEDS = (10_000, 10_001, 10_002)  # the pipeline's held-out seeds (its default)
VALIDATION_SEEDS = (20_000, 20_001, 20_002)  # its checkpoints' seeds (its default)
STAGE1 = "stage-1 plan (CMA-ES with offsets)"  # the default preset's stage 1


def plan_episode(sc, plan, seed) -> dict:
    env = CycleSignalEnv(sc, plan=plan)
    env.reset(seed=seed)
    greens = {a: env.base_plan[a].greens_s for a in env.possible_agents}
    while env.agents:
        env.step({a: greens[a] for a in env.agents})
    out = env.episode_metrics.to_dict()
    env.close()
    return out


def policy_episode(sc, policy, seed) -> tuple[dict, set]:
    env = CycleSignalEnv(sc, plan=policy.base_plan)
    obs, _ = env.reset(seed=seed)
    raw = []
    while env.agents:
        act = policy(obs)
        raw.append(act)
        obs, _, _, _, _ = env.step(act)
    out = env.episode_metrics.to_dict()
    env.close()
    return out, raw


def test_pipeline_end_to_end(short_user_model, tmp_path, capsys):
    out = tmp_path / "pipe"
    scenario = str(short_user_model)  # the user model's first 300 s: two 90-s cycles + change
    assert main(["pipeline", "--scenario", scenario, "--budget", "20", "--iterations", "4",
                 "--eval-every", "2", "--explore-episodes", "2", "--workers", "2",
                 "--out", str(out)]) == 0
    report = (out / "report.md").read_text()
    for name in ("current plan", STAGE1, "offline MADDPG", "webster", "actuated",
                 "cycle-adaptation:coordinated"):
        assert f"| {name} " in report
    assert ("Preset: **default**, with budget=20, explore_episodes=2, iterations=4, "
            "eval_every=2." in report)
    queries = json.loads((out / "summary.json").read_text())["nes"]["queries"]
    assert 0 < queries <= 20  # whole CMA-ES generations within the budget
    # the start: the better of today's plan and SUMO's tools' on the validation seeds
    from tsc_algos.pipeline import START_CANDIDATES

    start = json.loads((out / "summary.json").read_text())["start"]
    scores = [json.loads((out / "start" / f"{k}-validation.json").read_text())
              ["metrics"]["waiting_time_s"] for k in range(len(START_CANDIDATES))]
    assert start == START_CANDIDATES[int(np.argmin(scores))]
    name = "today's plan" if start == "current" else start
    assert (f"Stage 1: CMA-ES with offsets from {name} (the better start on the validation "
            f"seeds), {queries} queries (budget 20" in report)
    assert ("Baselines: webster, max-pressure, cycle-adaptation:coordinated, actuated."
            in report)
    assert len(list((out / "nes" / "dataset" / "chunks").iterdir())) == queries
    # the offline stage trained on the stage-1 queries and the two exploration episodes
    assert len(list((out / "data" / "chunks").iterdir())) == queries + 2
    assert "2 exploration episodes (noise 8.0 s, plan shift 8.0 s, cycle shift 10.0 s)" in report
    infos = [OfflineDataset.open(out / "explore").chunk_info(c)
             for c in OfflineDataset.open(out / "explore").chunk_ids()]
    assert [i["shift_s"] for i in infos] == [8.0, 8.0]
    assert [i["cycle_shift_s"] for i in infos] == [10.0, 10.0]
    # around a plan coordinated by offsets the controller keeps its cycle (no learned step);
    # around one without, it runs the shared cycle it learned (whole seconds, within 8 s)
    stage1 = SignalPlan.load(out / "nes" / "plan.json")
    nes_cycle, coordinated = stage1.shared_cycle_s, any(stage1.offsets_s.values())
    chosen_cycle = load_policy(out / "marl" / "chosen.pt").base_plan.shared_cycle_s
    if coordinated:
        assert chosen_cycle == nes_cycle
        assert "shared cycle (the stage-1 plan's" not in report
        assert "step up to" not in report
    else:
        assert abs(chosen_cycle - nes_cycle) <= 8
        assert f"runs a {chosen_cycle} s shared cycle (the stage-1 plan's: {nes_cycle} s" in report
    curve = json.loads((out / "marl" / "curve.json").read_text())
    assert [r["iteration"] for r in curve] == [2, 4]
    assert all(r["waiting_time_s"] > 0 for r in curve)  # evaluated in separate processes
    assert all(r["delay_s"] > 0 and r["travel_time_s"] > 0 for r in curve)  # and RESCO's
    # the shipped controller is the checkpoint best on the validation seeds, a copy of it
    best = min(curve, key=lambda r: (r["waiting_time_s"], r["iteration"]))
    assert (out / "marl" / "chosen.pt").read_bytes() == Path(best["policy"]).read_bytes()
    assert f"- update {best['iteration']}: {best['waiting_time_s']:.2f} s (chosen)" in report
    assert f"validation seeds {list(VALIDATION_SEEDS)}" in report
    # shipped: the controller only if it beat the stage-1 plan on the validation seeds
    shipped = json.loads((out / "shipped.json").read_text())
    sc = get_scenario(scenario)
    plan_val = np.mean([plan_episode(sc, SignalPlan.load(out / "nes" / "plan.json"), s)
                        ["waiting_time_s"] for s in VALIDATION_SEEDS])
    assert shipped["plan_validation"] == pytest.approx(plan_val, rel=1e-9)
    assert shipped["policy_validation"] == best["waiting_time_s"]
    ships_policy = best["waiting_time_s"] < plan_val
    assert shipped["kind"] == ("policy" if ships_policy else "plan")
    marked = "offline MADDPG" if ships_policy else STAGE1
    assert f"| {marked} **(shipped)** |" in report
    assert ("no checkpoint beat the plan, so the plan is shipped" in report) != ships_policy
    assert "Pipeline report" in capsys.readouterr().out
    summary = json.loads((out / "summary.json").read_text())
    assert_run_environment(summary)
    for stage in ("nes", "bench"):  # and each stage's own summary
        assert summary[stage]["versions"] == summary["versions"]
    v = summary["versions"]
    assert (f"Ran with: python {v['python']}, sumo {v['sumo']}, tsc-rl {v['tsc-rl']}, "
            f"numpy {v['numpy']}") in report

    # the rows are the plan.json and policy.pt it wrote, evaluated here on the same seeds
    sc = get_scenario(scenario)
    episodes = json.loads((out / "bench" / "results.json").read_text())["episodes"]
    nes_plan = SignalPlan.load(out / "nes" / "plan.json")
    policy = load_policy(out / "marl" / "chosen.pt")
    assert policy.base_plan == nes_plan  # offline MADDPG is bounded around the NES plan
    # with the pipeline's defaults: the exact projection, delta 10 s
    assert policy.actors.projection == "exact" and policy.actors.delta_s == 10.0
    step = "" if coordinated else "shared-cycle step up to 8 s, "
    assert ("delta 10 s (exact projection, critic on deviation, 2 critic(s) per agent, "
            f"{step}TD3's target smoothing 3 s, an actor update every 2 "
            "updates, time discount, gamma 0.8)"
            in report)
    assert policy.actors.cycle_step_s == (0.0 if coordinated else 8.0)
    # the fixed plan the chosen controller amounts to, over the training data's states
    transitions, _ = OfflineDataset.open(out / "data").load()
    fixed = SignalPlan.load(out / "marl" / "mean_plan.json")
    assert fixed == mean_plan(policy, transitions["agents", "observation"])
    assert "| offline MADDPG's mean plan (fixed time) |" in report
    assert f"{scenario}|plan:{out / 'marl' / 'mean_plan.json'}|{EVAL_SEEDS[0]}" in episodes
    rows = {STAGE1: [], "offline MADDPG": [], "current plan": []}
    moved = False
    nes_c = f"plan:{out / 'nes' / 'plan.json'}"
    marl_c = f"policy:{out / 'marl' / 'chosen.pt'}"

    def row(controller, seed):
        return episodes[f"{scenario}|{controller}|{seed}"]

    def tagged(controller, seed, metrics):
        return {**metrics, "scenario": scenario, "controller": controller, "seed": seed}

    for seed in EVAL_SEEDS:
        want = plan_episode(sc, nes_plan, seed)
        assert row(nes_c, seed) == tagged(nes_c, seed, want)
        rows[STAGE1].append(want)
        got, raw = policy_episode(sc, policy, seed)
        assert row(marl_c, seed) == tagged(marl_c, seed, got)
        rows["offline MADDPG"].append(got)
        moved |= any(np.any(act[a] != np.asarray(nes_plan[a].greens_s, np.float32))
                     for act in raw for a in act)
        rows["current plan"].append(plan_episode(sc, None, seed))
        assert row("current", seed) == tagged("current", seed, rows["current plan"][-1])
    # the actors ran (their requests are not the NES plan's greens; after 4 iterations they
    # are within half a second of them, so the executed, rounded greens may be the plan's)
    assert moved
    # the curve's numbers are the validation seeds' (never the held-out ones)
    val = [policy_episode(sc, policy, s)[0]["waiting_time_s"] for s in VALIDATION_SEEDS]
    assert np.mean(val) == pytest.approx(best["waiting_time_s"], rel=1e-9)
    for name, runs in rows.items():
        w = np.array([r["waiting_time_s"] for r in runs])
        line = next(ln for ln in report.splitlines() if ln.startswith(f"| {name} "))
        assert line.split(" | ")[1].startswith(f"{w.mean():.2f} ± "), (line, w)


def test_checkpoint_choice_is_the_lowest_validation_mean():
    from tsc_algos.pipeline import choose_checkpoint

    curve = [{"iteration": 1000, "waiting_time_s": 48.0, "delay_s": 60.0},
             {"iteration": 2000, "waiting_time_s": 47.5, "delay_s": 61.0},
             {"iteration": 3000, "waiting_time_s": 47.5, "delay_s": 59.0},
             {"iteration": 4000, "waiting_time_s": float("nan"), "delay_s": 58.0}]
    assert choose_checkpoint(curve)["iteration"] == 2000  # the earliest of equal ones
    assert choose_checkpoint(curve, "delay_s")["iteration"] == 4000
    assert choose_checkpoint(curve, "objective")["iteration"] == 2000  # waiting for 'objective'
    with pytest.raises(ValueError, match="no checkpoint has a waiting_time_s"):
        choose_checkpoint([{"iteration": 10}])


def test_validation_seeds_must_not_overlap_the_reported_seeds():
    from tsc_algos.pipeline import PipelineConfig

    with pytest.raises(ValueError, match=r"share \[10001\] with eval_seeds"):
        PipelineConfig(validation_seeds=(20000, 10001))
    with pytest.raises(ValueError, match="validation_seeds is empty"):
        PipelineConfig(validation_seeds=())
    assert PipelineConfig().validation_seeds == VALIDATION_SEEDS


@pytest.mark.parametrize("field_,bad", [("explore_shift_s", -1.0),
                                        ("explore_noise_s", float("nan")),
                                        ("explore_cycle_shift_s", -4.0),
                                        ("cycle_step_s", float("inf")),
                                        ("explore_episodes", -3), ("explore_episodes", 2.5),
                                        ("discount", "seconds"), ("gamma", 0.0),
                                        ("gamma", 1.5)])
def test_bad_exploration_settings_are_refused_before_any_stage_runs(field_, bad, tmp_path):
    from tsc_algos.pipeline import PipelineConfig, run_pipeline

    with pytest.raises(ValueError, match=rf"{field_}={bad!r}"):
        PipelineConfig().replace(**{field_: bad})
    with pytest.raises(ValueError, match=field_):  # nothing written: NES never started
        run_pipeline("arterial5", tmp_path / "p", **{field_: bad})
    assert not (tmp_path / "p").exists()


def test_presets_are_the_shipped_recipe_and_the_papers_method():
    """``default`` is ``PipelineConfig()`` (CMA-ES with offsets, exploration, the shipped
    stage 2); ``paper`` is NES on one shared cycle and ``tsc train-offline``'s (the paper's)
    stage 2 from the NES queries alone; the report names the nearest preset and what differs."""
    from tsc_algos.pipeline import PRESETS, PipelineConfig, describe_preset, preset_config

    assert PRESETS["default"] == PipelineConfig()
    assert (PipelineConfig().method, PipelineConfig().offsets) == ("cmaes", True)
    paper = PRESETS["paper"]
    assert (paper.method, paper.offsets, paper.explore_episodes) == ("nes", False, 0)
    assert paper.offline_config() == paper_config(seed=paper.seed)
    assert describe_preset(PipelineConfig()) == ("default", {})
    assert describe_preset(preset_config("paper", delta_s=7.0)) == ("paper", {"delta_s": 7.0})
    assert describe_preset(PipelineConfig(method="nes", offsets=False)) == (
        "default", {"method": "nes", "offsets": False})
    with pytest.raises(ValueError, match=r"preset='fast'; valid: \['default', 'paper'\]"):
        preset_config("fast")


def test_cli_preset_sets_the_defaults_and_options_override_it():
    from tsc_algos.cli import parse_args, pipeline_config_from_args
    from tsc_algos.pipeline import PRESETS

    def config(*argv):
        return pipeline_config_from_args(parse_args(["pipeline", *argv]))

    assert config() == PRESETS["default"]
    assert config("--preset", "paper") == PRESETS["paper"]
    got = config("--preset", "paper", "--delta-s", "7", "--explore-episodes", "3")
    assert got == PRESETS["paper"].replace(delta_s=7.0, explore_episodes=3)
    assert got.offline.delta_s == 7.0 and got.offline.gamma == 0.9
    # today's recipe on the paper's search: NES, then the shipped stage 2
    assert config("--method", "nes", "--no-offsets") == dataclasses.replace(
        PRESETS["default"], method="nes", offsets=False)
    with pytest.raises(SystemExit):
        parse_args(["pipeline", "--preset", "fast"])


def test_stage_1_starts_from_the_plan_it_is_given(monkeypatch, tmp_path):
    """``--start`` (a plan JSON file here) is the plan stage 1's search starts from; an unknown
    start is refused before anything runs."""
    import tsc_algos.pipeline as pipeline
    from tsc_env.scenarios import get_scenario

    base = get_scenario("arterial5").current_plan()
    greens = list(base["J1"].greens_s)
    greens[0], greens[1] = greens[0] + 2, greens[1] - 2  # zero-sum: the same cycle
    start = base.with_greens({"J1": greens})
    start.save(tmp_path / "start.json")
    seen = {}

    class Stop(Exception):
        pass

    def run_nes(scenario, out, config, base_plan=None, base_name=None, **kwargs):
        seen.update(plan=base_plan, name=base_name)
        raise Stop

    monkeypatch.setattr(pipeline, "run_nes", run_nes)
    with pytest.raises(Stop):
        pipeline.run_pipeline("arterial5", tmp_path / "p", start=str(tmp_path / "start.json"))
    assert seen["plan"] == start and seen["plan"] != base
    with pytest.raises(ValueError, match="start 'nowhere': expected 'current'"):
        pipeline.run_pipeline("arterial5", tmp_path / "q", start="nowhere")
