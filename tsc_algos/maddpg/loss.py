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

- ``s'_p`` (``qbar_at_phase_starts``): the recorded state at the first sampling step of agent i's
  phase p (the paper's phase-start states, key ``("agents", "phase_start_observation")``
  [B, N, P, N, D]); off, the cycle's start state for every phase (Q-bar is then queried with a
  state / phase-code pair it is never trained on for p > 0).
- ``w_p`` (``tv_weights``): ``"base"`` the share of the cycle that phase p (green p and its
  transition) takes in the *base plan*, ``(b_p + L_p) / C_b`` (``phase_weights``), whose weights do
  not depend on the action; ``"paper"`` the paper's eq. (ba) literally, ``(b_p + L_p) / C(a)``
  over the data action's cycle (each intersection's own: its greens plus its lost time);
  ``"action"`` the data action's own shares ``(a_p + L_p) / C(a)``
  (the exact decomposition before the paper's ``b_i >> delta t_i`` step). Both forms with the
  action in them hand the critic an action gradient the reward does not have (lengthen whichever
  phase had the lower waiting rate).

Actor of agent i (decentralized), deviating agent i's action only, the others' kept from the
dataset::

    loss_actor = - mean_i Q_i(s, (a_1, .., mu_i(o_i), .., a_N))
    loss_mean_deviation = w * sum_i sum_g (mean_batch (mu_i(o_i)_g - b_ig) / delta)^2   (w = 0: off)
    loss_deviation = lambda * mean_{batch, i, g} ((mu_i(o_i)_g - b_ig) / h_ig)^2     (0: off)
    loss_bc = beta * mean_{batch, i, g} ((mu_i(o_i)_g - a_ig) / h_ig)^2             (0: off)

``h`` is the actor's half range per green (delta for bounded actors), ``(i, g)`` the real greens.
With ``bc_weight = beta > 0`` the actor term is TD3+BC's (Fujimoto & Gu 2021):
``loss_actor = - mean Q / mean |Q|`` (the normaliser detached), so beta = 1 / alpha (their
alpha = 2.5 is beta = 0.4). :attr:`OfflineMADDPGLoss.ACTOR_LOSSES` names the terms that reach the
actors (a trainer's critic warm-up leaves them out).

Rows of per-agent batch augmentation carry ``("agents", "augment_valid")`` [B, N]: a row enters
agent i's critic, actor and behaviour-cloning terms only where it is True (the row shortens agent
i's first green; for the others it holds their remaining schedule), each mean taken over the
valid (row, agent) pairs. ``actor_rows="original"`` keeps the actor terms to the recorded
cycle-start rows (``augment_k`` = 0): the augmented rows then teach the critics only.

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
action is one the env runs. ``c`` is ``target_noise_clip_s`` (default 2.5 sigma, TD3's 0.5
for 0.2). The noise is drawn from ``noise_generator`` (the trainer's seeded one).

``actor_others="policy"`` replaces the others' data actions in the actor's objective by their
actors' own (the centralised policy gradient of FACMAC, Peng et al. 2021)::

    loss_actor = - mean_i Q_i(s, (mu_1(o_1), .., mu_N(o_N)))

so agent j's greens are pushed by every agent's critic, not only its own: with rewards that
mix in the network's (SRC), a green that helps a neighbour is learned as such, and the shared
cycle step (one parameter for all) is moved by the joint value of the cycle it sets.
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
        augment_valid: NestedKey = ("agents", "augment_valid")
        augment_k: NestedKey = "augment_k"

    default_keys = _AcceptedKeys
    tensor_keys: _AcceptedKeys
    ACTOR_LOSSES = ("loss_actor", "loss_mean_deviation", "loss_deviation", "loss_bc")
    TV_WEIGHTS = ("base", "paper", "action")
    ACTOR_ROWS = ("all", "original")
    ACTOR_OTHERS = ("data", "policy")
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
                 mean_deviation_weight: float = 0.0, tv_weights: str | None = None,
                 base_cycle_s: torch.Tensor | None = None, qbar_at_phase_starts: bool = False,
                 deviation_penalty: float = 0.0, bc_weight: float = 0.0,
                 actor_rows: str = "all", actor_others: str = "data",
                 discount: str = "cycle", target_noise_s: float = 0.0,
                 target_noise_clip_s: float | None = None,
                 noise_generator: torch.Generator | None = None):
        super().__init__()
        clip = 2.5 * target_noise_s if target_noise_clip_s is None else target_noise_clip_s
        for name, v in (("target_noise_s", target_noise_s), ("target_noise_clip_s", clip)):
            if not (isinstance(v, (int, float)) and not isinstance(v, bool)
                    and math.isfinite(v) and v >= 0):
                raise ValueError(f"{name}={v!r}; expected seconds >= 0 (0: no target smoothing)")
        if target_noise_s > 0 and clip == 0:
            raise ValueError(f"target_noise_clip_s=0 with target_noise_s={target_noise_s}: "
                             "the noise would always be 0; expected seconds > 0")
        self.target_noise_s, self.target_noise_clip_s = float(target_noise_s), float(clip)
        self.noise_generator = noise_generator
        if discount not in self.DISCOUNTS:
            raise ValueError(f"discount={discount!r}; valid: {list(self.DISCOUNTS)}")
        if discount == "time" and (lost_time_after_green is None or base_cycle_s is None):
            raise ValueError("discount='time' needs lost_time_after_green [N, P] and "
                             "base_cycle_s [N] (seconds): each cycle's length from its greens")
        self.discount = discount
        if actor_rows not in self.ACTOR_ROWS:
            raise ValueError(f"actor_rows={actor_rows!r}; valid: {list(self.ACTOR_ROWS)}")
        if actor_others not in self.ACTOR_OTHERS:
            raise ValueError(f"actor_others={actor_others!r}; valid: {list(self.ACTOR_OTHERS)}")
        self.actor_rows, self.actor_others = actor_rows, actor_others
        keys = self._AcceptedKeys()
        if not isinstance(actors, TensorDictModule):  # obs [.., N, D] -> greens [.., N, P]
            actors = TensorDictModule(actors, in_keys=[keys.observation],
                                      out_keys=[keys.action])
        if not isinstance(critics, TensorDictModule):  # (obs, greens) -> Q [.., N]
            critics = TensorDictModule(critics, in_keys=[keys.observation, keys.action],
                                       out_keys=[keys.state_action_value])
        for name, w in (("mean_deviation_weight", mean_deviation_weight),
                        ("deviation_penalty", deviation_penalty), ("bc_weight", bc_weight)):
            if w < 0:
                raise ValueError(f"{name}={w}; expected >= 0")
            if w and name != "bc_weight" and not hasattr(actors, "base"):
                raise ValueError(f"{name}={w}: needs bounded actors (a base plan to deviate "
                                 "from)")
        self.mean_deviation_weight = float(mean_deviation_weight)
        self.deviation_penalty = float(deviation_penalty)
        self.bc_weight = float(bc_weight)
        self.qbar_at_phase_starts = bool(qbar_at_phase_starts)
        # None: the weights given (phase_weights) or, without them, the action's shares
        tv_weights = tv_weights or ("base" if phase_weights is not None else "action")
        if tv_weights not in self.TV_WEIGHTS:
            raise ValueError(f"tv_weights={tv_weights!r}; valid: {list(self.TV_WEIGHTS)}")
        if tv_weights in ("base", "paper") and truncated_values is not None and (
                phase_weights is None):
            raise ValueError(f"tv_weights={tv_weights!r} needs phase_weights (the base plan's "
                             "phase shares, [N, P])")
        if tv_weights == "paper" and truncated_values is not None and base_cycle_s is None:
            raise ValueError("tv_weights='paper' needs base_cycle_s (the base plan's cycle "
                             "per intersection, [N])")
        self.tv_weights = tv_weights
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
            if lost_time_after_green is None:
                raise ValueError("truncated values need lost_time_after_green [N, P] (seconds)")
            self.register_buffer("lost_after", torch.as_tensor(lost_time_after_green,
                                                               dtype=torch.float32))
            # the paper's b_i / ell: the base plan's phase shares, fixed ([N, P]); None = the
            # sampled action's shares (a_p + L_p) / C
            self.register_buffer("phase_weights", None if phase_weights is None else
                                 torch.as_tensor(phase_weights, dtype=torch.float32))
            self.register_buffer("base_cycle_s", None if base_cycle_s is None else
                                 torch.as_tensor(base_cycle_s, dtype=torch.float32).reshape(-1))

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

    def tv_phase_weights(self, td: TensorDictBase) -> torch.Tensor:
        """w [B, N, P] of the truncated values in the critic's reward (module docstring)."""
        act = td.get(self.tensor_keys.action)
        B, N, P = act.shape
        if self.tv_weights == "base":
            return self.phase_weights.expand(B, N, P)
        # each intersection's own cycle C_j(a) = its greens + lost time (the recorded
        # ("cycle_s",) is one intersection's: on maps with mixed cycles the others' differ)
        parts = _phase_seconds(act, self.lost_after)
        cycle = parts.sum(-1, keepdim=True)                                   # [B, N, 1]
        if self.tv_weights == "paper":
            return self.phase_weights * self.base_cycle_s.reshape(N, 1) / cycle
        return parts / cycle

    def qbar_states(self, td: TensorDictBase) -> torch.Tensor:
        """The state Q-bar of (agent i, phase p) is evaluated at, [B, N, P, N, D]."""
        if self.qbar_at_phase_starts:
            return td.get(self.tensor_keys.phase_start_observation)
        obs = td.get(self.tensor_keys.observation)
        B, N = obs.shape[:2]
        P = td.get(self.tensor_keys.action).shape[-1]
        return obs[:, None, None].expand(B, N, P, *obs.shape[1:])

    def cycle_reward(self, td: TensorDictBase) -> torch.Tensor:
        """r_i per agent [B, N]: from the data, or from the truncated value net."""
        if self.truncated_values is None:
            r = td.get(self.tensor_keys.reward)
            if r.ndim == 2:  # one global reward [B, 1]: every agent's
                return r.expand(-1, td.get(self.tensor_keys.action).shape[-2])
            return r.squeeze(-1)
        act = td.get(self.tensor_keys.action)
        B, N, P = act.shape
        w = self.tv_phase_weights(td)                                         # [B, N, P]
        agent = torch.arange(N).reshape(1, N, 1).expand(B, N, P)
        phase = torch.arange(P).reshape(1, 1, P).expand(B, N, P)
        o = self.qbar_states(td)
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

    def row_masks(self, td: TensorDictBase) -> tuple[torch.Tensor | None, torch.Tensor | None]:
        """(critic mask, actor mask), each [B, N] float or None (every row, every agent): the
        per-agent validity of augmented rows, and for the actor with ``actor_rows="original"``
        only the rows with ``augment_k`` = 0."""
        valid = td.get(self.tensor_keys.augment_valid, None)
        critic = None if valid is None else valid.float()
        actor = critic
        if self.actor_rows == "original":
            k = td.get(self.tensor_keys.augment_k, None)
            if k is not None:
                orig = (k.reshape(-1, 1) == 0).float()
                n = td.get(self.tensor_keys.action).shape[-2]
                actor = orig.expand(-1, n) if critic is None else critic * orig
        return critic, actor

    @staticmethod
    def _mean(x: torch.Tensor, mask: torch.Tensor | None) -> torch.Tensor:
        """Mean of ``x`` [B, N] over the pairs where ``mask`` is 1 (all without one)."""
        if mask is None:
            return x.mean()
        return (x * mask).sum() / mask.sum().clamp_min(1.0)

    def value_losses(self, tensordict: TensorDictBase) -> TensorDict:
        """The critics' terms alone (``loss_value``, ``pred_value``, ``target_value``): what an
        update that leaves the actors out needs (a critic warm-up, a delayed actor update),
        without computing the actor's objective."""
        obs = tensordict.get(self.tensor_keys.observation)
        act = tensordict.get(self.tensor_keys.action)
        m_critic = self.row_masks(tensordict)[0]
        y = self.targets(tensordict)
        q_members = self.q_members(obs, act)                                  # [B, N, K]
        loss_value = self._mean(((q_members - y.unsqueeze(-1)) ** 2).mean(-1), m_critic)
        return TensorDict({"loss_value": loss_value,
                           "pred_value": q_members.amin(-1).detach().mean(),
                           "target_value": y.mean()}, batch_size=[])

    def forward(self, tensordict: TensorDictBase) -> TensorDict:
        obs = tensordict.get(self.tensor_keys.observation)
        act = tensordict.get(self.tensor_keys.action)
        m_actor = self.row_masks(tensordict)[1]
        value = self.value_losses(tensordict)

        # actor: agent i's own action from its policy, the others' from the dataset (or, with
        # actor_others="policy", from theirs); agent i's Q by its critic
        # (CentralCritics.each_agent: agent i's members on its joint action, all agents in
        # one batched pass)
        N = act.shape[-2]
        greens = self.actions(obs)                                            # [B, N, P]
        mine = greens.unbind(-2)
        with self.value_network_params.detach().to_module(self.value_network):
            if self.actor_others == "policy":
                q_dev = self.value_network.module(obs, greens)                # [B, N]
            else:
                own = torch.eye(N, dtype=torch.bool).reshape(N, *([1] * (act.dim() - 2)),
                                                             N, 1)
                joint = torch.where(own, greens.unsqueeze(0), act.unsqueeze(0))  # [N, B, N, P]
                q_dev = self.value_network.each_agent(obs, joint)             # [B, N]
        loss_actor = -self._mean(q_dev, m_actor)
        out = {"pred_value": value["pred_value"], "target_value": value["target_value"]}
        if self.bc_weight:  # TD3+BC: Q normalized by its batch mean magnitude (no gradient)
            loss_actor = loss_actor / self._mean(q_dev.detach().abs(), m_actor).clamp_min(1e-6)
            out["loss_bc"] = self.bc_weight * self.per_state_deviation(mine, act, m_actor)
        out.update(loss_actor=loss_actor, loss_value=value["loss_value"])
        if self.mean_deviation_weight:
            out["loss_mean_deviation"] = self.mean_deviation_weight * self.mean_deviation(mine)
        if self.deviation_penalty:
            base = self.actor_network.base.expand_as(act)
            out["loss_deviation"] = self.deviation_penalty * self.per_state_deviation(mine, base)
        return TensorDict(out, batch_size=[])

    def per_state_deviation(self, mine: list[torch.Tensor], ref: torch.Tensor,
                            mask: torch.Tensor | None = None) -> torch.Tensor:
        """``mean_{batch, (j, g)} ((mine_j[g] - ref[j, g]) / h_jg)^2`` over the real greens
        (j, g) of all agents, h the actor's half range (:meth:`Actors.half_range`); with
        ``mask`` [B, N] over the (row, agent) pairs where it is 1."""
        actors = self.actor_network
        if mask is not None:
            sq = [((a[..., :actors.n_greens[j]] - ref[..., j, :actors.n_greens[j]])
                   / actors.half_range(j)).pow(2).sum(-1) * mask[:, j]
                  for j, a in enumerate(mine)]
            weight = torch.stack([mask[:, j] * actors.n_greens[j] for j in range(len(mine))])
            return torch.stack(sq).sum() / weight.sum().clamp_min(1.0)
        sq, count = 0.0, 0
        for j, a in enumerate(mine):
            n = actors.n_greens[j]
            d = (a[..., :n] - ref[..., j, :n]) / actors.half_range(j)
            sq = sq + d.pow(2).sum(-1)
            count += n
        return (sq / count).mean()

    def mean_deviation(self, mine: list[torch.Tensor]) -> torch.Tensor:
        """Squared batch-mean deviation from the base plan, per green, in units of delta.

        The base (NES) plan is the best *fixed* plan the data supports; a deviation that is the
        same in every state is a fixed-plan change, which is where the critic extrapolates
        (measured: without this term the actor's deviations saturate at constant offsets with
        almost no state dependence). Penalizing the batch mean leaves the state-dependent part
        free: the controller adapts around the base plan instead of replacing it.
        """
        actors = self.actor_network
        terms = []
        for j, a in enumerate(mine):
            n = actors.n_greens[j]
            d = (a[..., :n] - actors.base[j, :n]) / actors.delta_s
            terms.append(d.reshape(-1, n).mean(0).pow(2).sum())
        return torch.stack(terms).sum()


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
