"""Deploying a trained controller: a plain ``policy(observations) -> greens`` file.

``export_policy`` saves the actors (their weights, normalization and bounds), the base plan and
the dataset spec in one ``torch.save`` file; ``load_policy`` rebuilds a callable without the
training code. An agent whose observation is missing (a camera outage: the observation is
``None``, contains NaN, or ``missing[agent]`` is set) gets the base plan's greens: the paper's
fixed-time fallback.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path

import numpy as np
import torch

from tsc_algos.data.dataset import DatasetSpec
from tsc_algos.maddpg.modules import BoundedActors, Normalizer, UnboundedActors, _Actors
from tsc_env.plan import SignalPlan

FORMAT = "tsc-policy/1"


def export_policy(actors: _Actors, base_plan: SignalPlan, spec: DatasetSpec,
                  path: str | os.PathLike, info: Mapping | None = None) -> Path:
    path = Path(path)
    kind = "bounded" if isinstance(actors, BoundedActors) else "unbounded"
    payload = {"format": FORMAT, "kind": kind, "state_dict": actors.state_dict(),
               "obs_dims": list(spec.obs_dims), "n_greens": list(spec.n_greens),
               "delta_s": getattr(actors, "delta_s", None), "base_plan": base_plan.to_json(),
               "spec": spec.to_dict(), "info": dict(info or {})}
    tmp = path.with_suffix(path.suffix + ".tmp")
    torch.save(payload, tmp)
    os.replace(tmp, path)
    return path


class DeployedPolicy:
    """The exported actors as ``policy(observations, missing=None) -> greens`` (seconds)."""

    def __init__(self, actors: _Actors, base_plan: SignalPlan, agents: list[str], max_obs: int):
        self.actors = actors.eval()
        self.base_plan = base_plan
        self.agents = agents
        self.max_obs = max_obs

    def __call__(self, observations: Mapping[str, np.ndarray],
                 missing: Mapping[str, bool] | None = None) -> dict[str, np.ndarray]:
        obs = torch.zeros(len(self.agents), self.max_obs)
        down = set()
        for j, a in enumerate(self.agents):
            o = observations.get(a)
            if o is None or (missing or {}).get(a) or not np.all(np.isfinite(o)):
                down.add(a)
                continue
            o = torch.as_tensor(np.asarray(o, np.float32))
            obs[j, : o.numel()] = o
        out = {}
        with torch.no_grad():
            for j, a in enumerate(self.agents):
                if a not in observations:
                    continue
                if a in down:
                    out[a] = np.asarray(self.base_plan[a].greens_s, np.float32)
                else:
                    n = self.base_plan[a].n_greens
                    out[a] = self.actors.agent_action(obs, j)[:n].numpy().astype(np.float32)
        return out


def load_policy(path: str | os.PathLike) -> DeployedPolicy:
    data = torch.load(Path(path), weights_only=False)
    if data.get("format") != FORMAT:
        raise ValueError(f"{path} is not a tsc policy (format {data.get('format')!r})")
    spec = DatasetSpec.from_dict(data["spec"])
    plan = SignalPlan.from_json(data["base_plan"])
    D, P, N = spec.max_obs, spec.max_greens, len(spec.agents)
    norm = Normalizer(torch.zeros(N, D), torch.ones(N, D))
    if data["kind"] == "bounded":
        actors = BoundedActors(data["obs_dims"], data["n_greens"], norm, torch.zeros(N, P),
                               data["delta_s"])
    else:
        actors = UnboundedActors(data["obs_dims"], data["n_greens"], norm, torch.zeros(N, P),
                                 torch.zeros(N, P))
    actors.load_state_dict(data["state_dict"])
    return DeployedPolicy(actors, plan, list(spec.agents), D)
