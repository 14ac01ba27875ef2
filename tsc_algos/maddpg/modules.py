"""Actors, critics and the phase-coded truncated value network of offline MADDPG.

Actors are decentralized: agent j's actor sees only its own observation (the first ``D_j``
entries of the padded vector) and outputs its greens. Critics are centralized: all observations
and all actions. Inputs are normalized with statistics fitted on the dataset (buffers, so a saved
policy carries them).

- :class:`Actors`: the base class (one network per agent on its own observation).
- :class:`BoundedActors` (the paper's bounded action): ``greens = base + d`` with ``|d| <= delta``
  and, per intersection, ``sum d = 0``, so the cycle stays the base plan's: either the exact
  projection onto that set within the plan's green bounds (``projection="exact"``, what the env
  runs unchanged) or the earlier centered tanh (``"centered"``, freedom ``delta (n-1)/n``);
  with ``cycle_step_s`` the exact form moves every intersection's cycle by one learned change
  (``sum d = c`` for all), the shared cycle kept shared.
- :class:`UnboundedActors` (ablation): ``greens = lo + (hi - lo) * sigmoid(f(o))`` over the bounds.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import torch
from torch import nn


def mlp(n_in: int, n_out: int, hidden: Sequence[int] = (128, 128)) -> nn.Sequential:
    layers, d = [], n_in
    for h in hidden:
        layers += [nn.Linear(d, h), nn.ReLU()]
        d = h
    layers.append(nn.Linear(d, n_out))
    return nn.Sequential(*layers)


class Normalizer(nn.Module):
    """``mask * (x - mean) / std`` with statistics as buffers (fitted on the dataset).

    ``mask`` (same shape, 1 = keep, 0 = drop) removes features from every network's input; the
    trainer drops the observation's *last greens* with it (see :func:`last_greens_mask`).
    """

    def __init__(self, mean: torch.Tensor, std: torch.Tensor, mask: torch.Tensor | None = None):
        super().__init__()
        self.register_buffer("mean", torch.as_tensor(mean, dtype=torch.float32))
        self.register_buffer("std", torch.as_tensor(std, dtype=torch.float32).clamp_min(1e-3))
        mask = torch.ones_like(self.mean) if mask is None else torch.as_tensor(
            mask, dtype=torch.float32)
        self.register_buffer("mask", mask.expand_as(self.mean).clone())

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return (x - self.mean) / self.std * self.mask

    def _load_from_state_dict(self, state_dict, prefix, *args, **kwargs):
        # policies saved before the mask existed kept every feature
        state_dict.setdefault(prefix + "mask", torch.ones_like(state_dict[prefix + "mean"]))
        super()._load_from_state_dict(state_dict, prefix, *args, **kwargs)


def last_greens_mask(obs_dims: Sequence[int], n_greens: Sequence[int], max_obs: int,
                     observation: str) -> torch.Tensor:
    """[N, D] mask that drops each agent's *last greens* from a named observation layout.

    In data recorded under fixed-time plans (NES queries) the last greens equal the cycle's
    action on every transition, so a critic that sees both cannot tell the action's effect from
    the observation's, and an actor that deviates from its last greens leaves the data entirely.
    The named layouts (``default``, ``queue``, ``pressure``) end with ``n`` last greens / C, then
    the time fraction. For a custom observation nothing is dropped.
    """
    mask = torch.ones(len(obs_dims), max_obs)
    if observation in ("default", "queue", "pressure"):
        for j, (d, n) in enumerate(zip(obs_dims, n_greens)):
            mask[j, d - n - 1: d - 1] = 0.0
    return mask


class Actors(nn.Module):
    """The decentralized actors of all agents: the base class of every actor kind.

    One MLP per agent maps agent j's own (normalized) observation, its first ``D_j`` entries, to
    ``n_j`` raw outputs; a subclass's :meth:`squash` turns them into greens (seconds). The loss,
    the trainer and the deployed policy use only what this class defines (``raw``,
    ``agent_action``, ``forward``, ``obs_dims``, ``n_greens``, ``P``), so they accept any
    kind: :class:`BoundedActors`, :class:`UnboundedActors`.
    """

    def __init__(self, obs_dims: Sequence[int], n_greens: Sequence[int], obs_norm: Normalizer,
                 hidden: Sequence[int] = (64, 64)):
        super().__init__()
        self.obs_dims, self.n_greens = list(obs_dims), list(n_greens)
        self.obs_norm = obs_norm
        self.nets = nn.ModuleList(mlp(d, n, hidden) for d, n in zip(self.obs_dims, n_greens))
        self.P = max(n_greens)

    def raw(self, obs: torch.Tensor, j: int) -> torch.Tensor:
        """Agent j's network output from its own observation ([..., n_j])."""
        return self.nets[j](self.obs_norm(obs)[..., j, : self.obs_dims[j]])

    def squash(self, raw: torch.Tensor, j: int) -> torch.Tensor:
        """Agent j's greens [..., n_j] from its raw outputs (each actor kind defines it)."""
        raise NotImplementedError

    def agent_action(self, obs: torch.Tensor, j: int) -> torch.Tensor:
        """Agent j's greens, padded to P ([..., P])."""
        g = self.squash(self.raw(obs, j), j)
        pad = self.P - g.shape[-1]
        return nn.functional.pad(g, (0, pad)) if pad else g

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        """All agents' greens [..., N, P] from observations [..., N, D] (each its own)."""
        return torch.stack([self.agent_action(obs, j) for j in range(len(self.nets))], dim=-2)

    def nearest_feasible(self, greens: torch.Tensor, like: torch.Tensor, j: int) -> torch.Tensor:
        """Agent j's greens [..., n_j] nearest to ``greens`` within its actor's bounds, on the
        cycle of ``like`` [..., n_j] (greens the actor output): where the target policy's
        smoothing noise (TD3) lands, so a noisy target action is still one the env runs."""
        raise NotImplementedError


def project_zero_sum_box(u: torch.Tensor, low: torch.Tensor, high: torch.Tensor,
                         total: torch.Tensor | float | None = None) -> torch.Tensor:
    """The Euclidean projection of ``u`` [..., n] onto ``{d : sum d = total, low <= d <= high}``
    (``total`` 0 unless given: zero-sum deviations; a tensor broadcast to ``[..., 1]``).

    The projection is ``clip(u - tau, low, high)`` with the scalar ``tau`` that makes the sum
    ``total``. ``s(tau) = sum clip(u - tau, low, high) - total`` is non-increasing and linear
    between its ``2 n`` breakpoints ``u - high`` and ``u - low``, so ``tau`` is found in closed
    form: ``s`` at every breakpoint, the largest breakpoint where ``s >= 0`` and the smallest
    where ``s <= 0`` (adjacent ones), and the linear interpolation between them (no iteration,
    one batched computation). The gradient is the projection's own: with the clipped
    coordinates fixed at their bounds, ``tau`` is recomputed from the free ones, so ``d`` moves
    in the sum-keeping directions of the free coordinates, and with ``total`` (a learned cycle
    change) every free coordinate by ``1 / (number free)`` of it. Needs
    ``sum low <= total <= sum high`` (the set is not empty).
    """
    total_t = torch.as_tensor(0.0 if total is None else total, dtype=u.dtype, device=u.device)
    total_t = total_t.reshape(1) if total_t.dim() == 0 else total_t
    with torch.no_grad():
        low_b, high_b = torch.broadcast_tensors(u, low, high)[1:]
        c = total_t.detach()
        t = torch.cat([u - high_b, u - low_b], dim=-1)                    # [..., 2n]
        s = torch.minimum(torch.maximum(u.unsqueeze(-2) - t.unsqueeze(-1), low_b.unsqueeze(-2)),
                          high_b.unsqueeze(-2)).sum(-1) - c               # s(t) [..., 2n]
        inf = torch.full_like(t, math.inf)
        t_a = torch.where(s >= 0, t, -inf).amax(-1, keepdim=True)  # s(min t) = sum high >= 0
        t_b = torch.where(s <= 0, t, inf).amin(-1, keepdim=True)   # s(max t) = sum low <= 0
        s_a = torch.where(t == t_a, s, -inf).amax(-1, keepdim=True)
        s_b = torch.where(t == t_b, s, inf).amin(-1, keepdim=True)
        gap = s_a - s_b
        step = torch.where(gap > 0, s_a / gap.clamp_min(1e-12), torch.zeros_like(gap))
        tau0 = torch.where(s_a > 0, t_a + step * (t_b - t_a), t_a)
        at_high = (u - tau0) >= high_b
        at_low = (u - tau0) <= low_b
        free = ~(at_high | at_low)
    k = free.sum(-1, keepdim=True)
    fixed = torch.where(at_high, high_b, torch.zeros_like(u)) + torch.where(at_low, low_b,
                                                                            torch.zeros_like(u))
    tau = ((u * free).sum(-1, keepdim=True) + fixed.sum(-1, keepdim=True) - total_t
           ) / k.clamp_min(1)
    d = torch.where(free, u - tau, fixed)
    return torch.minimum(torch.maximum(d, low_b), high_b)


class BoundedActors(Actors):
    """greens = base + d with ``|d_g| <= delta`` and ``sum_g d_g = 0`` per intersection: never
    more than ``delta`` seconds from the base plan, keeping the base plan's (shared) cycle.

    ``projection`` (how ``d`` is made from the network's raw output ``f(o)``):

    - ``"exact"``: ``d = project(delta tanh(f(o)))`` onto ``{sum d = 0, lo <= d <= hi}`` with
      ``lo = max(-delta, min_green - b)``, ``hi = min(delta, max_green - b)``
      (:func:`project_zero_sum_box`): every feasible deviation is reachable, and the greens are
      already what the env runs (inside the plan's bounds, on the base cycle), so the env's own
      clip and projection change nothing but the rounding to whole seconds.
    - ``"centered"`` (the earlier form): ``d = (delta / 2) (tanh f - mean tanh f)``; a green can
      move at most ``delta (n - 1) / n``, and a green near its minimum can be sent below it (the
      env then clips it back and re-projects).
    - ``"free"`` (the paper's bounded action, no zero-sum rule): ``d = clip(delta tanh f, lo,
      hi)``, each green on its own, so the intersection's cycle moves with the action; it runs
      in the env's own-cycle mode (``cycle="own"``), which an exported policy asks for.

    In shared-cycle mode the zero-sum rule matters: without it an actor can learn changes of the
    cycle that the env undoes by its projection (the NES data contains other cycles than the
    base plan's).

    ``cycle_step_s > 0`` (``"exact"`` only) moves the *shared cycle*: one learned parameter
    ``cycle_shift`` for all intersections (zero at the start), the cycle change
    ``c = cycle_step_s tanh(cycle_shift)`` seconds, and every intersection's deviations are
    projected onto ``{sum d = c}`` instead of ``{sum d = 0}``. All intersections then run the
    same cycle ``C + c`` in every cycle, so their coordination is kept (the paper's shared-cycle
    constraint, one cycle for all, at a learned length); the state-dependent part stays
    zero-sum around it. An exported policy's base plan is the base plan on that cycle
    (:func:`tsc_algos.maddpg.policy.export_policy`, the change rounded to whole seconds), which
    is the cycle the env then runs. Learning it needs data on other cycles than the base
    plan's (``tsc data explore --cycle-shift-s``).
    """

    @property
    def env_kwargs(self) -> dict:
        """What the env needs to run these greens as they are: own cycles for ``"free"``."""
        return {"cycle": "own"} if self.projection == "free" else {}

    PROJECTIONS = ("exact", "centered", "free")

    def __init__(self, obs_dims, n_greens, obs_norm, base_greens: torch.Tensor, delta_s: float,
                 hidden=(64, 64), projection: str = "centered",
                 min_greens: torch.Tensor | None = None, max_greens: torch.Tensor | None = None,
                 cycle_step_s: float = 0.0):
        super().__init__(obs_dims, n_greens, obs_norm, hidden)
        if projection not in self.PROJECTIONS:
            raise ValueError(f"projection={projection!r}; valid: {list(self.PROJECTIONS)}")
        if not (math.isfinite(cycle_step_s) and cycle_step_s >= 0):
            raise ValueError(f"cycle_step_s={cycle_step_s!r}; expected seconds >= 0 (0: off)")
        if cycle_step_s > 0 and projection != "exact":
            raise ValueError(f"cycle_step_s={cycle_step_s} needs projection='exact' (got "
                             f"{projection!r}): only the exact projection keeps the greens "
                             "feasible on a moved cycle")
        base = torch.as_tensor(base_greens, dtype=torch.float32)
        self.register_buffer("base", base)  # [N, P]
        self.delta_s = float(delta_s)
        self.cycle_step_s = float(cycle_step_s)
        self.projection = projection
        if self.cycle_step_s > 0:
            self.cycle_shift = nn.Parameter(torch.zeros(1))  # one for all, tanh units
        reach = self.delta_s + self.cycle_step_s
        lo = -reach * torch.ones_like(base)
        hi = reach * torch.ones_like(base)
        if min_greens is not None:
            lo = torch.maximum(lo, torch.as_tensor(min_greens, dtype=torch.float32) - base)
        if max_greens is not None:
            hi = torch.minimum(hi, torch.as_tensor(max_greens, dtype=torch.float32) - base)
        if bool((lo > 0).any() or (hi < 0).any()):
            raise ValueError("base_greens lie outside [min_greens, max_greens]: no feasible "
                             "deviation")
        if self.cycle_step_s > 0:
            for j, n in enumerate(self.n_greens):
                room = (abs(float(lo[j, :n].sum())), abs(float(hi[j, :n].sum())))
                if min(room) < self.cycle_step_s:
                    raise ValueError(f"cycle_step_s={self.cycle_step_s}: agent {j}'s greens can "
                                     f"shorten its cycle by {room[0]:g} s and lengthen it by "
                                     f"{room[1]:g} s within their bounds; valid: at most "
                                     f"{min(room):g} s")
        self.register_buffer("dev_low", lo)    # [N, P] seconds, <= 0
        self.register_buffer("dev_high", hi)   # [N, P] seconds, >= 0

    def cycle_change_s(self) -> torch.Tensor:
        """The learned change of the shared cycle ([1], seconds; zero without a cycle step)."""
        if self.cycle_step_s > 0:
            return self.cycle_step_s * torch.tanh(self.cycle_shift)
        return self.base.new_zeros(1)

    def squash(self, raw: torch.Tensor, j: int) -> torch.Tensor:
        n = self.n_greens[j]
        t = torch.tanh(raw)
        if self.projection == "free":
            d = self.delta_s * t
            return self.base[j, :n] + torch.minimum(torch.maximum(d, self.dev_low[j, :n]),
                                                    self.dev_high[j, :n])
        if n == 1 and self.cycle_step_s == 0:  # zero-sum: a single green has no freedom
            return self.base[j, :n] + 0.0 * t
        if self.projection == "exact":
            u = self.delta_s * t
            total = self.cycle_change_s() if self.cycle_step_s > 0 else None
            d = project_zero_sum_box(u, self.dev_low[j, :n], self.dev_high[j, :n], total)
            return self.base[j, :n] + d
        return self.base[j, :n] + 0.5 * self.delta_s * (t - t.mean(-1, keepdim=True))

    def _load_from_state_dict(self, state_dict, prefix, *args, **kwargs):
        # policies saved before the exact projection had no deviation bounds: +- delta
        for name, sign in (("dev_low", -1.0), ("dev_high", 1.0)):
            if prefix + "base" in state_dict:
                state_dict.setdefault(prefix + name,
                                      sign * self.delta_s * torch.ones_like(state_dict[prefix +
                                                                                       "base"]))
        super()._load_from_state_dict(state_dict, prefix, *args, **kwargs)

    def nearest_feasible(self, greens: torch.Tensor, like: torch.Tensor, j: int) -> torch.Tensor:
        """Within the deviation bounds; ``"free"``: each green clipped on its own, otherwise
        the projection onto the deviations that sum to ``like`` 's (the same cycle: the base
        plan's, or the learned shared cycle's)."""
        n = self.n_greens[j]
        base, lo, hi = self.base[j, :n], self.dev_low[j, :n], self.dev_high[j, :n]
        if self.projection == "free":
            return base + torch.minimum(torch.maximum(greens - base, lo), hi)
        total = (like - base).sum(-1, keepdim=True)
        return base + project_zero_sum_box(greens - base, lo, hi, total)


class UnboundedActors(Actors):
    """greens = lo + (hi - lo) * sigmoid(f(o)) over the plan bounds (the ablation's actor)."""

    def __init__(self, obs_dims, n_greens, obs_norm, low: torch.Tensor, high: torch.Tensor,
                 hidden=(64, 64)):
        super().__init__(obs_dims, n_greens, obs_norm, hidden)
        self.register_buffer("low", torch.as_tensor(low, dtype=torch.float32))
        self.register_buffer("high", torch.as_tensor(high, dtype=torch.float32))

    def squash(self, raw: torch.Tensor, j: int) -> torch.Tensor:
        n = self.n_greens[j]
        return self.low[j, :n] + (self.high[j, :n] - self.low[j, :n]) * torch.sigmoid(raw)

    def nearest_feasible(self, greens: torch.Tensor, like: torch.Tensor, j: int) -> torch.Tensor:
        """Each green clipped to its range (the cycle is free here, as the actor's is)."""
        n = self.n_greens[j]
        return torch.minimum(torch.maximum(greens, self.low[j, :n]), self.high[j, :n])


def action_normalizer(n_agents: int, n_greens_max: int, action_scale_s: float | None = None,
                      mean: torch.Tensor | None = None, std: torch.Tensor | None = None
                      ) -> Normalizer:
    """How a critic sees the greens [N, P]: ``(a - mean) / std``. ``action_scale_s`` alone is
    the earlier ``a / scale`` (mean 0); the trainer's ``critic_action`` option chooses."""
    if mean is None:
        mean = torch.zeros(n_agents, n_greens_max)
        std = torch.full((n_agents, n_greens_max), float(action_scale_s))
    return Normalizer(mean, std)


class _ActionInput(nn.Module):
    """Shared by the critics and Q-bar: the action normalizer, with the earlier ``a / scale``
    restored for state dicts saved before it existed."""

    def _init_action_norm(self, n_agents: int, n_greens_max: int, action_scale_s: float,
                          action_norm: Normalizer | None) -> None:
        self.action_scale_s = float(action_scale_s)
        self.action_norm = action_norm or action_normalizer(n_agents, n_greens_max,
                                                            action_scale_s)

    def _load_from_state_dict(self, state_dict, prefix, *args, **kwargs):
        key = prefix + "action_norm."
        if key + "mean" not in state_dict:  # saved before: a / action_scale_s
            shape = self.action_norm.mean.shape
            state_dict[key + "mean"] = torch.zeros(shape)
            state_dict[key + "std"] = torch.full(shape, self.action_scale_s)
            state_dict[key + "mask"] = torch.ones(shape)
        super()._load_from_state_dict(state_dict, prefix, *args, **kwargs)


class CentralCritics(_ActionInput):
    """One critic per agent over all (normalized) observations and actions: Q [..., N].

    ``action_norm`` (:func:`action_normalizer`) puts the greens in the units the critic learns
    in; the default, ``a / action_scale_s``, makes a 5-s deviation a 0.04 change of its input.

    With ``ensemble`` = K > 1 each agent has K independently initialized critics: every member
    regresses on the same targets (:meth:`members`, [..., N, K]), and the value the loss uses
    for targets and for the actor (:meth:`forward`, :meth:`agent`) is their minimum, the
    pessimistic estimate of clipped double Q (TD3) and SAC-N (An et al. 2021): where the data do
    not pin Q down the members disagree and the minimum is low, so the actor is not drawn to
    the critics' extrapolation.
    """

    def __init__(self, n_agents: int, obs_dim: int, n_greens_max: int, obs_norm: Normalizer,
                 action_scale_s: float, hidden: Sequence[int] = (256, 256),
                 action_norm: Normalizer | None = None, ensemble: int = 1):
        super().__init__()
        if int(ensemble) != ensemble or ensemble < 1:
            raise ValueError(f"ensemble={ensemble}; expected an integer >= 1 (critics per agent)")
        self.obs_norm = obs_norm
        self.n_agents, self.ensemble = n_agents, int(ensemble)
        self._init_action_norm(n_agents, n_greens_max, action_scale_s, action_norm)
        d = n_agents * (obs_dim + n_greens_max)
        # agent j's members are nets[j * K : (j + 1) * K] (K = 1: nets[j], as before ensembles)
        self.nets = nn.ModuleList(mlp(d, 1, hidden) for _ in range(n_agents * self.ensemble))

    def features(self, obs: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        """The critics' input [..., N (D + P)]; ``action`` may carry leading dimensions that
        ``obs`` lacks (:meth:`each_agent`'s one joint action per agent)."""
        o = self.obs_norm(obs).flatten(-2)
        a = self.action_norm(action).flatten(-2)
        return torch.cat([o.expand(*a.shape[:-1], o.shape[-1]), a], dim=-1)

    def _run(self, x: torch.Tensor, first: int, count: int) -> torch.Tensor:
        """Networks ``nets[first : first + count]`` on ``x`` ([B, d], the same input for all,
        or [count, B, d], one each) in one batched product per layer: [count, B].

        The weights are stacked from the per-network ``nn.Linear`` s at each call (so the state
        dict, the initialization and functional parameters swapped in by the loss are the
        per-network ones), which replaces ``count`` small products per layer by one.
        """
        nets = self.nets[first:first + count]
        layers = [[m for m in net if isinstance(m, nn.Linear)] for net in nets]
        h = x
        for depth in range(len(layers[0])):
            w = torch.stack([ls[depth].weight for ls in layers])      # [count, out, in]
            b = torch.stack([ls[depth].bias for ls in layers])        # [count, out]
            h = torch.matmul(h, w.transpose(-1, -2)) + b.unsqueeze(-2)
            if depth < len(layers[0]) - 1:
                h = torch.relu(h)
        return h.squeeze(-1)

    def members(self, obs: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        """Every member's Q [..., N, K]."""
        x = self.features(obs, action)
        lead = x.shape[:-1]
        q = self._run(x.reshape(-1, x.shape[-1]), 0, len(self.nets))   # [N K, B]
        return q.transpose(0, 1).reshape(*lead, self.n_agents, self.ensemble)

    def forward(self, obs: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        """Q [..., N]: the minimum over each agent's members (K = 1: its critic)."""
        return self.members(obs, action).amin(-1)

    def agent(self, obs: torch.Tensor, action: torch.Tensor, j: int) -> torch.Tensor:
        """Agent ``j``'s Q [...] (the minimum over its members) without running the others."""
        x = self.features(obs, action)
        K = self.ensemble
        q = self._run(x.reshape(-1, x.shape[-1]), j * K, K)              # [K, B]
        return q.amin(0).reshape(x.shape[:-1])

    def each_agent(self, obs: torch.Tensor, actions: torch.Tensor) -> torch.Tensor:
        """Agent i's Q of its own joint action ``actions[i]`` for every i at once: [..., N].

        ``obs`` [..., N, D], ``actions`` [N, ..., N, P] (the actor's objective gives agent i a
        joint action with its own greens from its policy, the others' from the data); agent
        i's members see only ``actions[i]`` (one batched product per layer for all N K).
        """
        N, K = self.n_agents, self.ensemble
        x = self.features(obs, actions)                                   # [N, ..., d]
        lead = x.shape[1:-1]
        x = x.reshape(N, 1, -1, x.shape[-1]).expand(N, K, -1, x.shape[-1])
        q = self._run(x.reshape(N * K, -1, x.shape[-1]), 0, N * K)       # [N K, B]
        q = q.reshape(N, K, -1).amin(1)                                   # [N, B]
        return q.transpose(0, 1).reshape(*lead, N)


class TruncatedValueNet(_ActionInput):
    """The paper's Q-bar: one network for all agents and phases, with agent and phase codes."""

    def __init__(self, n_agents: int, obs_dim: int, n_greens_max: int, obs_norm: Normalizer,
                 action_scale_s: float, hidden: Sequence[int] = (256, 256),
                 action_norm: Normalizer | None = None):
        super().__init__()
        self.obs_norm = obs_norm
        self.n_agents, self.P = n_agents, n_greens_max
        self._init_action_norm(n_agents, n_greens_max, action_scale_s, action_norm)
        self.net = mlp(n_agents * (obs_dim + n_greens_max) + n_agents + n_greens_max, 1, hidden)

    def forward(self, obs: torch.Tensor, action: torch.Tensor, agent: torch.Tensor,
                phase: torch.Tensor) -> torch.Tensor:
        """Q-bar(s, a, agent, phase) for index tensors ``agent``, ``phase`` of shape [...]."""
        x = torch.cat([self.obs_norm(obs).flatten(-2), self.action_norm(action).flatten(-2),
                       nn.functional.one_hot(agent, self.n_agents).float(),
                       nn.functional.one_hot(phase.clamp_min(0), self.P).float()], dim=-1)
        return self.net(x).squeeze(-1)
