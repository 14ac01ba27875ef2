"""Offline MADDPG as TorchRL losses: ``OfflineMADDPGLoss`` and ``TruncatedValueLoss``.

The actors and critics are ``TensorDictModule`` s (plain networks are wrapped with the keys of
``_AcceptedKeys``: observation -> action, (observation, action) -> state_action_value), made
functional by ``LossModule.convert_to_functional`` with target parameters.

Critic of agent i (centralized), with target networks (TorchRL ``SoftUpdate``)::

    y_i = r_i / scale + gamma * (1 - done) * Q'_i(s', mu'(s'))
    loss_value = mean_i mean_k (Q_ik(s, a) - y_i)^2

With a critic ensemble (``CentralCritics(ensemble=K)``) every member k is regressed on y_i, and
``Q_i`` in the target and in the actor's objective is the minimum over the members (clipped
double Q for K = 2, SAC-N beyond); K = 1 is the single critic.

``r_i`` is read from a configurable key: the local or global reward, or SRC's surrogate
(``("next", "agents", "reward_src")``). With truncated values, ``r_i`` is replaced by
``sum_p w_p * Qbar(s'_p, a, i, p)``:

- ``s'_p``: the recorded state at the first sampling step of agent i's phase p (the paper's
  phase-start states, key ``("agents", "phase_start_observation")`` [B, N, P, N, D]);
- ``w_p``: the share of the cycle that phase p (green p and its transition) takes in the *base
  plan*, ``(b_p + L_p) / C_b`` (``phase_weights``, the paper's b_i / ell), which does not depend
  on the action (weights with the action in them would hand the critic an action gradient the
  reward does not have).

Actor of agent i (decentralized), deviating agent i's action only, the others' kept from the
dataset::

    loss_actor = - mean_i Q_i(s, (a_1, .., mu_i(o_i), .., a_N))

``discount="time"`` counts each cycle for the seconds it lasts (a semi-MDP over cycles of
different lengths) instead of as one step::

    y_i = w_i r_i / scale + gamma ** w_i * (1 - done) * Q'_i(s', mu'(s')),   w_i = C_i(a) / C_b,i

with ``C_i(a)`` intersection i's executed cycle (its greens plus its lost time) and ``C_b,i`` its
base plan's cycle. ``r_i`` is a mean waiting *rate* per sampling step (the env's reward), so
with ``"cycle"`` (one gamma and one rate per cycle, the paper's form) a short cycle weighs as
much as a long one and the episode's end comes after more of them: summed over a horizon, the
same traffic costs more on a shorter cycle, and critics learnt on data with varied cycles prefer
the longer ones for that alone. With ``"time"`` the target is the discounted time integral of
the waiting rate, whichever cycle it is cut into (the two agree where ``C_i(a) = C_b,i``).

Target policy smoothing (TD3, Fujimoto et al. 2018; ``target_noise_s`` = sigma > 0) evaluates
the target critics at a noisy target action, so the critics are regressed on values averaged
over a few seconds of green around it instead of a single point an actor can exploit::

    a'_j = nearest_feasible_j(mu'_j(o'_j) + clip(N(0, sigma^2), -c, c))

per green, in seconds, then put back within actor j's bounds on the target action's own cycle
(:meth:`Actors.nearest_feasible`: the zero-sum projection for bounded actors), so the noisy
action is one the env runs. ``c`` is 2.5 sigma (TD3's 0.5 for 0.2). The noise is drawn from
``noise_generator`` (the trainer's seeded one).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch
from tensordict import NestedKey, TensorDict, TensorDictBase, TensorDictParams
from tensordict.nn import TensorDictModule
from torch import nn
from torchrl.objectives import LossModule

from tsc_algos.maddpg.modules import Actors, CentralCritics, TruncatedValueNet


def _phase_seconds(greens: torch.Tensor, lost_after: torch.Tensor) -> torch.Tensor:
    """Each phase's seconds [..., N, P]: its green plus the lost time after it (0 for padded
    greens); summed over P, each intersection's executed cycle."""
    return (greens + lost_after) * (greens > 0)


class OfflineMADDPGLoss(LossModule):
    """MADDPG from a fixed dataset (no environment interaction)."""

    @dataclass
    class _AcceptedKeys:
        """Configurable keys (``loss.set_keys(reward=("next", "agents", "reward_src"))``).

        ``reward`` is per agent ([B, N, 1]) or one global reward for all ([B, 1]).
        ``observation`` / ``action`` / ``state_action_value`` are also the keys the actor and
        critic ``TensorDictModule`` s read and write when the loss wraps plain networks.
        """

        observation: NestedKey = ("agents", "observation")
        action: NestedKey = ("agents", "action")
        state_action_value: NestedKey = ("agents", "state_action_value")
        next_observation: NestedKey = ("next", "agents", "observation")
        reward: NestedKey = ("next", "agents", "reward")
        done: NestedKey = ("next", "done")
        phase_start_observation: NestedKey = ("agents", "phase_start_observation")

    default_keys = _AcceptedKeys
    tensor_keys: _AcceptedKeys
    ACTOR_LOSSES = ("loss_actor",)
    DISCOUNTS = ("cycle", "time")
    actor_network: TensorDictModule
    actor_network_params: TensorDictParams
    target_actor_network_params: TensorDictParams
    value_network: TensorDictModule
    value_network_params: TensorDictParams
    target_value_network_params: TensorDictParams

    def __init__(self, actors: Actors | TensorDictModule, critics: CentralCritics |
                 TensorDictModule, *, gamma: float = 0.9,
                 reward_scale: float = 1.0, truncated_values: TruncatedValueNet | None = None,
                 lost_time_after_green: torch.Tensor | None = None,
                 phase_weights: torch.Tensor | None = None,
                 base_cycle_s: torch.Tensor | None = None,
                 discount: str = "cycle", target_noise_s: float = 0.0,
                 noise_generator: torch.Generator | None = None):
        super().__init__()
        if not (isinstance(target_noise_s, (int, float)) and not isinstance(target_noise_s, bool)
                and math.isfinite(target_noise_s) and target_noise_s >= 0):
            raise ValueError(f"target_noise_s={target_noise_s!r}; expected seconds >= 0 (0: no "
                             "target smoothing)")
        self.target_noise_s = float(target_noise_s)
        self.target_noise_clip_s = 2.5 * self.target_noise_s  # TD3's 0.5 for 0.2
        self.noise_generator = noise_generator
        if discount not in self.DISCOUNTS:
            raise ValueError(f"discount={discount!r}; valid: {list(self.DISCOUNTS)}")
        if discount == "time" and (lost_time_after_green is None or base_cycle_s is None):
            raise ValueError("discount='time' needs lost_time_after_green [N, P] and "
                             "base_cycle_s [N] (seconds): each cycle's length from its greens")
        self.discount = discount
        keys = self._AcceptedKeys()
        if not isinstance(actors, TensorDictModule):  # obs [.., N, D] -> greens [.., N, P]
            actors = TensorDictModule(actors, in_keys=[keys.observation],
                                      out_keys=[keys.action])
        if not isinstance(critics, TensorDictModule):  # (obs, greens) -> Q [.., N]
            critics = TensorDictModule(critics, in_keys=[keys.observation, keys.action],
                                       out_keys=[keys.state_action_value])
        self.convert_to_functional(actors, "actor_network", create_target_params=True)
        self.convert_to_functional(critics, "value_network", create_target_params=True)
        self.gamma = float(gamma)
        self.reward_scale = float(reward_scale)
        self.truncated_values = truncated_values
        if discount == "time":  # not in the state dict: the trainer passes them from the plan
            self.register_buffer("time_lost_after", torch.as_tensor(
                lost_time_after_green, dtype=torch.float32), persistent=False)
            self.register_buffer("time_base_cycle_s", torch.as_tensor(
                base_cycle_s, dtype=torch.float32).reshape(-1), persistent=False)
        if truncated_values is not None:
            if lost_time_after_green is None or phase_weights is None:
                raise ValueError("truncated values need lost_time_after_green [N, P] (seconds) "
                                 "and phase_weights [N, P] (the base plan's phase shares)")
            self.register_buffer("lost_after", torch.as_tensor(lost_time_after_green,
                                                               dtype=torch.float32))
            # the paper's b_i / ell: the base plan's phase shares, fixed ([N, P])
            self.register_buffer("phase_weights", torch.as_tensor(phase_weights,
                                                                  dtype=torch.float32))

    def _forward_value_estimator_keys(self, **kwargs) -> None:
        pass

    # -- pieces (public for tests) -----------------------------------------------------------
    def actions(self, obs: torch.Tensor, target: bool = False) -> torch.Tensor:
        """All agents' greens [B, N, P] by the actor module (or its target parameters)."""
        actor = self.actor_network
        td = TensorDict({actor.in_keys[0]: obs}, batch_size=obs.shape[:-2])
        params = self.target_actor_network_params if target else self.actor_network_params
        with params.to_module(actor):
            return actor(td).get(actor.out_keys[0])

    def q_values(self, obs: torch.Tensor, action: torch.Tensor, target: bool = False):
        """Every agent's Q [B, N] by the critic module (or its target parameters)."""
        critic = self.value_network
        td = TensorDict(dict(zip(critic.in_keys, (obs, action))), batch_size=obs.shape[:-2])
        params = self.target_value_network_params if target else self.value_network_params
        with params.to_module(critic):
            return critic(td).get(critic.out_keys[0])

    def q_members(self, obs: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        """Every critic member's Q [B, N, K] (K = 1 without an ensemble): each is regressed on
        the same targets; ``q_values`` is their minimum."""
        critic = self.value_network
        with self.value_network_params.to_module(critic):
            if hasattr(critic.module, "members"):
                return critic.module.members(obs, action)
        return self.q_values(obs, action).unsqueeze(-1)

    def cycle_reward(self, td: TensorDictBase) -> torch.Tensor:
        """r_i per agent [B, N]: from the data, or from the truncated value net."""
        if self.truncated_values is None:
            r = td.get(self.tensor_keys.reward)
            if r.ndim == 2:  # one global reward [B, 1]: every agent's
                return r.expand(-1, td.get(self.tensor_keys.action).shape[-2])
            return r.squeeze(-1)
        act = td.get(self.tensor_keys.action)
        B, N, P = act.shape
        w = self.phase_weights.expand(B, N, P)
        agent = torch.arange(N).reshape(1, N, 1).expand(B, N, P)
        phase = torch.arange(P).reshape(1, 1, P).expand(B, N, P)
        o = td.get(self.tensor_keys.phase_start_observation)              # [B, N, P, N, D]
        a = act[:, None, None].expand(B, N, P, *act.shape[1:])
        with torch.no_grad():  # Q-bar is trained (by TruncatedValueLoss) in reward/scale units
            qbar = self.truncated_values(o, a, agent, phase)                  # [B, N, P]
        return (w * qbar).sum(-1) * self.reward_scale

    def cycle_fraction(self, td: TensorDictBase) -> torch.Tensor:
        """``w`` [B, N]: each intersection's executed cycle (its data greens plus its lost time)
        over its base plan's cycle (``discount="time"``)."""
        act = td.get(self.tensor_keys.action)
        return _phase_seconds(act, self.time_lost_after).sum(-1) / self.time_base_cycle_s

    def targets(self, td: TensorDictBase) -> torch.Tensor:
        """TD targets y [B, N] (no gradient)."""
        with torch.no_grad():
            nxt = td.get(self.tensor_keys.next_observation)
            a_next = self.actions(nxt, target=True)
            if self.target_noise_s > 0:
                a_next = self.smoothed(a_next)
            q_next = self.q_values(nxt, a_next, target=True)
            done = td.get(self.tensor_keys.done).float().reshape(-1, 1)
            r = self.cycle_reward(td) / self.reward_scale
            if self.discount == "time":
                w = self.cycle_fraction(td)
                return w * r + torch.pow(self.gamma, w) * (1 - done) * q_next
            return r + self.gamma * (1 - done) * q_next

    def smoothed(self, greens: torch.Tensor) -> torch.Tensor:
        """Target policy smoothing: ``greens`` [B, N, P] plus clipped Gaussian noise per real
        green, each agent's put back within its actor's bounds on its own cycle (padded greens
        stay 0)."""
        noise = torch.randn(greens.shape, generator=self.noise_generator, dtype=greens.dtype)
        noise = (noise * self.target_noise_s).clamp(-self.target_noise_clip_s,
                                                     self.target_noise_clip_s)
        actors = self.actor_network.module
        out = torch.zeros_like(greens)
        for j, n in enumerate(actors.n_greens):
            g = greens[..., j, :n]
            out[..., j, :n] = actors.nearest_feasible(g + noise[..., j, :n], g, j)
        return out

    def value_losses(self, tensordict: TensorDictBase) -> TensorDict:
        """The critics' terms alone (``loss_value``, ``pred_value``, ``target_value``): what an
        update that leaves the actors out needs (a delayed actor update), without computing
        the actor's objective."""
        obs = tensordict.get(self.tensor_keys.observation)
        act = tensordict.get(self.tensor_keys.action)
        y = self.targets(tensordict)
        q_members = self.q_members(obs, act)                                  # [B, N, K]
        loss_value = ((q_members - y.unsqueeze(-1)) ** 2).mean(-1).mean()
        return TensorDict({"loss_value": loss_value,
                           "pred_value": q_members.amin(-1).detach().mean(),
                           "target_value": y.mean()}, batch_size=[])

    def forward(self, tensordict: TensorDictBase) -> TensorDict:
        obs = tensordict.get(self.tensor_keys.observation)
        act = tensordict.get(self.tensor_keys.action)
        value = self.value_losses(tensordict)

        # actor: agent i's own action from its policy, the others' from the dataset; agent i's
        # Q by its critic (CentralCritics.each_agent: agent i's members on its joint action,
        # all agents in one batched pass)
        N = act.shape[-2]
        greens = self.actions(obs)                                            # [B, N, P]
        with self.value_network_params.detach().to_module(self.value_network):
            own = torch.eye(N, dtype=torch.bool).reshape(N, *([1] * (act.dim() - 2)), N, 1)
            joint = torch.where(own, greens.unsqueeze(0), act.unsqueeze(0))  # [N, B, N, P]
            q_dev = self.value_network.each_agent(obs, joint)                 # [B, N]
        return TensorDict({"pred_value": value["pred_value"],
                           "target_value": value["target_value"],
                           "loss_actor": -q_dev.mean(), "loss_value": value["loss_value"]},
                          batch_size=[])


class TruncatedValueLoss(LossModule):
    """Regression of the phase-coded Q-bar on the truncated value targets.

    Input rows (from :func:`tsc_algos.data.transforms.truncated_value_targets`, joined with the
    steps and transitions tables): ``("agents", "observation")`` [B, N, D] (state at the step),
    ``("agents", "action")`` [B, N, P], ``("agents", "phase")`` [B, N], and the target
    ``("agents", "target")`` [B, N] (local, global or SRC-combined, per the caller).
    """

    @dataclass
    class _AcceptedKeys:
        observation: tuple = ("agents", "observation")
        action: tuple = ("agents", "action")
        phase: tuple = ("agents", "phase")
        target: tuple = ("agents", "target")

    default_keys = _AcceptedKeys
    tensor_keys: _AcceptedKeys

    def __init__(self, net: TruncatedValueNet, reward_scale: float = 1.0):
        super().__init__()
        self.net = net
        self.reward_scale = float(reward_scale)

    def _forward_value_estimator_keys(self, **kwargs) -> None:
        pass

    def forward(self, tensordict: TensorDictBase) -> TensorDict:
        obs = tensordict.get(self.tensor_keys.observation)
        act = tensordict.get(self.tensor_keys.action)
        phase = tensordict.get(self.tensor_keys.phase)
        target = tensordict.get(self.tensor_keys.target) / self.reward_scale
        B, N = phase.shape
        agent = torch.arange(N).expand(B, N)
        o = obs[:, None].expand(B, N, *obs.shape[1:])
        a = act[:, None].expand(B, N, *act.shape[1:])
        pred = self.net(o, a, agent, phase)
        return TensorDict({"loss_truncated_value": nn.functional.mse_loss(pred, target)},
                          batch_size=[])
