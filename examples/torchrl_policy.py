"""Drive the env from TorchRL: ``PettingZooWrapper``, one group per intersection, torch policies.

    python examples/torchrl_policy.py --cycles 24

Each intersection has its own small deterministic policy (a TensorDictModule: observation ->
greens, squashed into the action bounds); ``env.rollout`` runs across episode boundaries and resets
by itself. ``infos="numeric"`` gives the fixed info schema TorchRL builds its specs from.
"""

import argparse

import torch
from tensordict.nn import TensorDictModule, TensorDictSequential
from torch import nn
from torchrl.envs.libs.pettingzoo import PettingZooWrapper
from torchrl.envs.utils import MarlGroupMapType

from tsc_env import CycleSignalEnv

parser = argparse.ArgumentParser()
parser.add_argument("--cycles", type=int, default=24, help="env steps (12 per arterial5 episode)")
parser.add_argument("--seed", type=int, default=0)
args = parser.parse_args()
torch.manual_seed(args.seed)

env = PettingZooWrapper(env=CycleSignalEnv("arterial5", infos="numeric"),
                        group_map=MarlGroupMapType.ONE_GROUP_PER_AGENT, seed=args.seed)


class Greens(nn.Module):
    """observation -> greens in [low, high] seconds (sigmoid-squashed linear map)."""

    def __init__(self, obs_dim: int, low: torch.Tensor, high: torch.Tensor):
        super().__init__()
        self.net = nn.Sequential(nn.Linear(obs_dim, 32), nn.Tanh(), nn.Linear(32, low.numel()))
        self.register_buffer("low", low)
        self.register_buffer("high", high)

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        return self.low + (self.high - self.low) * torch.sigmoid(self.net(obs))


modules = []
for group in env.group_map:
    spec = env.full_action_spec[group, "action"]
    obs_dim = env.observation_spec[group, "observation"].shape[-1]
    modules.append(TensorDictModule(Greens(obs_dim, spec.space.low, spec.space.high),
                                    in_keys=[(group, "observation")], out_keys=[(group, "action")]))
policy = TensorDictSequential(*modules)

with torch.no_grad():
    rollout = env.rollout(args.cycles, policy=policy, break_when_any_done=False)
done = rollout["next", "done"].squeeze(-1)
print("cycles:", rollout.batch_size[0], "episode ends at steps:",
      done.nonzero().squeeze(-1).tolist())
print("mean global reward per cycle:", rollout["next", "J1", "reward"].mean().item())
env.close()
