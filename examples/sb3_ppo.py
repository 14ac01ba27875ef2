"""Stable-Baselines3 PPO on arterial5: one policy shared by every intersection (SuperSuit).

    python examples/sb3_ppo.py --seed 0 --timesteps 3000 --out runs/sb3-ppo \\
        --results-json benchmarks/results/sb3_ppo.json --figure docs/figures/sb3_ppo_curve.png

What it does, top to bottom:

1. **The view the shared policy sees** (``SharedPolicyView``). The env's action is each
   intersection's greens in seconds (arterial5: 5, 3, 2, 2, 2 greens, each in [10, 120] s, projected
   by the env onto the shared 150-s cycle). A Gaussian policy whose mean starts at 0 would ask
   for 10-s greens everywhere, so the policy acts in [-1, 1] instead and
   ``greens = current plan's greens + delta_s * action``: it starts at today's plan and explores
   around it (the bounded action of the paper's offline method). The observation gets a one-hot
   agent id in front, so one set of weights can still act differently per intersection.
2. **SuperSuit** pads every agent to the largest spaces (``pad_observations_v0``: zeros at the
   end; ``pad_action_space_v0``: the env sees only the first ``n_j`` entries of an action, the
   padded ones are sliced away), turns the agents into the sub-envs of one vector env
   (``pettingzoo_env_to_vec_env_v1``) and makes it an SB3 ``VecEnv``
   (``concat_vec_envs_v1(..., 1, num_cpus=0, base_class="stable_baselines3")``). One copy of the
   env (more copies here would each run their episodes' libsumo in a child process of their
   own, the default backend; ``num_cpus`` > 0 spreads them over cores).
3. **PPO** (``VecMonitor`` for the raw episode returns, ``VecNormalize`` for observations and
   rewards: queues are counts, waiting times seconds, rewards about -100 to -2000). A timestep
   is one agent's decision: 5 per 150-s cycle, 60 per 30-min episode.
4. **The learning curve**: every training episode's return and mean global reward per cycle
   (minus the waiting vehicle-seconds per 5-s sampling step, network-wide) on its training SUMO
   seed (drawn by the env from ``--seed``), with the stochastic policy.
5. **Held-out evaluation** (``tsc_env.seeds.HELDOUT_SEEDS``, never trained on): the trained
   policy (deterministic: the Gaussian's mean) as a plain ``policy(observations) -> greens``
   through ``tsc_env.rollout.run_episode``, next to the current plan (``run_plan``) and the
   ``random`` controller (``run_controller``); SUMO's tripinfo metrics of each episode.

Outputs in ``--out``: ``curve.json``, ``curve.png``, ``results.json`` (curve + evaluation +
stamp), ``model.zip``, ``vecnormalize.pkl``; ``--results-json`` / ``--figure`` also write the
results and the figure where the project keeps them.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import time
from collections.abc import Mapping
from pathlib import Path

import numpy as np
import supersuit as ss
import torch
from gymnasium.spaces import Box
from pettingzoo.utils import BaseParallelWrapper
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.utils import set_random_seed
from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

from tsc_env import CycleSignalEnv
from tsc_env.rollout import run_controller, run_episode, run_plan
from tsc_env.scenarios import Scenario, get_scenario
from tsc_env.seeds import HELDOUT_SEEDS

REPO = Path(__file__).resolve().parents[1]


# -- 1. the view the shared policy sees ---------------------------------------------------------

class SharedPolicyView(BaseParallelWrapper):
    """Actions in [-1, 1] around the base plan's greens; observations with a one-hot agent id.

    ``greens_s = base greens + delta_s * clip(action, -1, 1)`` (the env then clips to the bounds
    and projects onto the shared cycle, as it does for any action). ``features`` and ``greens``
    are the two maps; the trained policy uses the same ones outside the wrapper.
    """

    def __init__(self, env: CycleSignalEnv, delta_s: float):
        super().__init__(env)
        self.delta_s = float(delta_s)
        self.base_greens_s = {p.tls_id: np.asarray(p.greens_s, np.float32) for p in env.base_plan}
        self.agent_index = {a: i for i, a in enumerate(env.possible_agents)}

    def observation_space(self, agent: str) -> Box:
        inner = self.env.observation_space(agent)
        n = len(self.agent_index)
        return Box(np.concatenate([np.zeros(n, np.float32), inner.low]),
                   np.concatenate([np.ones(n, np.float32), inner.high]), dtype=np.float32)

    def action_space(self, agent: str) -> Box:
        return Box(-1.0, 1.0, self.env.action_space(agent).shape, np.float32)

    def features(self, agent: str, observation: np.ndarray) -> np.ndarray:
        one_hot = np.zeros(len(self.agent_index), np.float32)
        one_hot[self.agent_index[agent]] = 1.0
        return np.concatenate([one_hot, np.asarray(observation, np.float32)])

    def greens(self, agent: str, action: np.ndarray) -> np.ndarray:
        a = np.clip(np.asarray(action, np.float32), -1.0, 1.0)
        return self.base_greens_s[agent] + self.delta_s * a

    def reset(self, seed: int | None = None, options: dict | None = None):
        obs, infos = self.env.reset(seed=seed, options=options)
        return {a: self.features(a, o) for a, o in obs.items()}, infos

    def step(self, actions: Mapping[str, np.ndarray]):
        obs, rewards, terms, truncs, infos = self.env.step(
            {a: self.greens(a, x) for a, x in actions.items()})
        return {a: self.features(a, o) for a, o in obs.items()}, rewards, terms, truncs, infos


def make_vec_env(scenario: Scenario, seed: int, delta_s: float) -> VecNormalize:
    """The agents of one env as the sub-envs of an SB3 vector env (padded, monitored,
    normalized)."""
    view = SharedPolicyView(CycleSignalEnv(scenario, seed=seed), delta_s)
    padded = ss.pad_action_space_v0(ss.pad_observations_v0(view))
    vec = ss.pettingzoo_env_to_vec_env_v1(padded)
    venv = ss.concat_vec_envs_v1(vec, 1, num_cpus=0, base_class="stable_baselines3")
    return VecNormalize(VecMonitor(venv), norm_obs=True, norm_reward=True, gamma=0.9)


# -- 2. the trained policy as the project's policy(observations) -> greens ---------------------

class TrainedPolicy:
    """The PPO policy's mean action for every agent, as greens in seconds: the same features,
    padding and observation normalization as in training (``vecnormalize`` frozen)."""

    def __init__(self, model: PPO, vecnormalize: VecNormalize, view: SharedPolicyView):
        self.model, self.vecnormalize, self.view = model, vecnormalize, view
        self.obs_dim = model.observation_space.shape[0]

    def inputs(self, observations: Mapping[str, np.ndarray]) -> np.ndarray:
        """The padded features of every agent, [agents, obs_dim], before normalization."""
        x = np.zeros((len(observations), self.obs_dim), np.float32)
        for i, (a, o) in enumerate(observations.items()):
            f = self.view.features(a, o)
            x[i, : f.size] = f  # pad_observations_v0: zeros at the end
        return x

    def __call__(self, observations: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
        x = self.vecnormalize.normalize_obs(self.inputs(observations))
        actions, _ = self.model.predict(x, deterministic=True)
        return {a: self.view.greens(a, actions[i, : self.view.base_greens_s[a].size])
                for i, a in enumerate(observations)}


# -- 3. the learning curve -----------------------------------------------------------------------

class CurveCallback(BaseCallback):
    """One row per finished training episode (sub-env 0 = the first agent; the global reward is
    every agent's)."""

    def __init__(self):
        super().__init__()
        self.rows: list[dict] = []
        self.start = time.perf_counter()

    def _on_step(self) -> bool:
        episode = self.locals["infos"][0].get("episode")
        if episode is not None:
            row = {"episode": len(self.rows), "timesteps": int(self.num_timesteps),
                   "cycles": int(episode["l"]), "return": float(episode["r"]),
                   "mean_reward_global": float(episode["r"]) / int(episode["l"]),
                   "wall_s": round(time.perf_counter() - self.start, 2)}
            self.rows.append(row)
            print(f"episode {row['episode']:3d}  timesteps {row['timesteps']:6d}  "
                  f"mean global reward per cycle {row['mean_reward_global']:9.2f}  "
                  f"wall {row['wall_s']:7.1f} s", flush=True)
        return True


# -- 4. evaluation -------------------------------------------------------------------------------

def evaluate(scenario: Scenario, model: PPO, vecnormalize: VecNormalize, delta_s: float,
             seeds: list[int]) -> list[dict]:
    """Rows ``{controller, seed, waiting_time_s, ..., mean_reward_global}`` on ``seeds``."""
    rows = []
    for seed in seeds:
        env = CycleSignalEnv(scenario)
        try:
            ppo = run_episode(env, TrainedPolicy(model, vecnormalize,
                                                 SharedPolicyView(env, delta_s)), seed)
        finally:
            env.close()
        for name, result in (("sb3-ppo", ppo), ("current", run_plan(scenario, None, seed)),
                             ("random", run_controller(scenario, "random", seed))):
            rows.append({"controller": name, "seed": seed, **result.to_dict(),
                         "mean_reward_global": result.mean_reward_global})
            print(f"seed {seed}  {name:>8}: waiting {result.metrics.waiting_time_s:7.2f} s  "
                  f"delay {result.metrics.delay_s:7.2f} s", flush=True)
    return rows


def summarize(rows: list[dict]) -> dict:
    """Mean and std (ddof 0) over the seeds of each controller's waiting time and delay."""
    out = {}
    for name in dict.fromkeys(r["controller"] for r in rows):
        mine = [r for r in rows if r["controller"] == name]
        out[name] = {k: {"mean": float(np.mean([r[k] for r in mine])),
                         "std": float(np.std([r[k] for r in mine]))}
                     for k in ("waiting_time_s", "delay_s", "mean_reward_global")}
    return out


def plot(curve: list[dict], summary: dict, path: Path, title: str) -> None:
    """The training curve, with the held-out mean rewards of each controller as lines."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4))
    ax.plot([r["timesteps"] for r in curve], [r["mean_reward_global"] for r in curve],
            marker=".", label="training episodes (stochastic policy, training seeds)")
    for (name, s), color in zip(summary.items(), ("C1", "C2", "C3")):
        ax.axhline(s["mean_reward_global"]["mean"], color=color, linestyle="--",
                   label=f"{name}, held-out seeds (mean)")
    ax.set_xlabel("timesteps (agent decisions)")
    ax.set_ylabel("mean global reward per cycle")
    ax.set_title(title)
    ax.legend(fontsize=8)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--seed", type=int, default=0, help="torch, PPO and training SUMO seeds")
    p.add_argument("--timesteps", type=int, default=3000,
                   help="agent decisions (5 per cycle on arterial5; rounded up to whole rollouts)")
    p.add_argument("--n-steps", type=int, default=24, help="cycles per PPO rollout")
    p.add_argument("--delta-s", type=float, default=20.0, help="action bound around the plan, s")
    p.add_argument("--window-s", type=int, default=None,
                   help="shorten the episode window to this many seconds (smoke runs)")
    p.add_argument("--warmup-s", type=int, default=None, help="override the warm-up (smoke runs)")
    p.add_argument("--eval-seeds", type=int, nargs="+", default=list(HELDOUT_SEEDS))
    p.add_argument("--out", default="runs/sb3-ppo")
    p.add_argument("--results-json", default=None, help="also write the results here")
    p.add_argument("--figure", default=None, help="also write the curve's PNG here")
    args = p.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    torch.set_num_threads(1)  # SUMO takes the other core

    scenario = get_scenario("arterial5")
    if args.window_s is not None:
        scenario = dataclasses.replace(scenario, end_s=scenario.begin_s + args.window_s)
    if args.warmup_s is not None:
        scenario = dataclasses.replace(scenario, warmup_s=args.warmup_s)

    # train. PPO(seed=...) would call venv.seed(), which SuperSuit 3.11's ConcatVecEnv lacks:
    # seed python/numpy/torch here and the env's SUMO seeds through its constructor instead.
    set_random_seed(args.seed)
    venv = make_vec_env(scenario, args.seed, args.delta_s)
    model = PPO("MlpPolicy", venv, n_steps=args.n_steps,  # a rollout: n_steps x 5 agents
                batch_size=args.n_steps * venv.num_envs // 2,
                n_epochs=10, learning_rate=3e-4, gamma=0.9, gae_lambda=0.95, clip_range=0.2,
                ent_coef=0.0, policy_kwargs={"net_arch": [64, 64], "log_std_init": -0.5},
                seed=None, device="cpu", verbose=0)
    curve_cb = CurveCallback()
    t0 = time.perf_counter()
    model.learn(total_timesteps=args.timesteps, callback=curve_cb)
    train_wall_s = time.perf_counter() - t0
    venv.training = False
    model.save(out / "model.zip")
    venv.save(str(out / "vecnormalize.pkl"))
    venv.close()  # frees libsumo for the evaluation runs
    (out / "curve.json").write_text(json.dumps(curve_cb.rows, indent=1) + "\n")

    # evaluate on held-out seeds
    t0 = time.perf_counter()
    rows = evaluate(scenario, model, venv, args.delta_s, args.eval_seeds)
    summary = summarize(rows)
    sys.path.insert(0, str(REPO / "benchmarks"))
    from common import stamp, write_json  # the benchmarks' stamp: command, UTC date, machine

    results = {**stamp(), "algorithm": "Stable-Baselines3 PPO, one policy shared by the "
               "intersections (SuperSuit padding, one-hot agent id)",
               "scenario": scenario.name, "window_s": [scenario.begin_s, scenario.end_s],
               "seed": args.seed, "timesteps": int(model.num_timesteps),
               "config": {k: getattr(args, k) for k in ("n_steps", "delta_s")},
               "train_wall_s": round(train_wall_s, 1),
               "eval_wall_s": round(time.perf_counter() - t0, 1),
               "eval_seeds": args.eval_seeds, "curve": curve_cb.rows, "evaluation": rows,
               "summary": summary}
    write_json(out / "results.json", results)
    title = f"SB3 PPO (shared) on {scenario.name}, seed {args.seed}"
    plot(curve_cb.rows, summary, out / "curve.png", title)
    if args.results_json:
        write_json(args.results_json, results)
    if args.figure:
        plot(curve_cb.rows, summary, Path(args.figure), title)
    for name, s in summary.items():
        print(f"{name:>8}: waiting {s['waiting_time_s']['mean']:.2f} ± "
              f"{s['waiting_time_s']['std']:.2f} s on seeds {args.eval_seeds}")


if __name__ == "__main__":
    main()
