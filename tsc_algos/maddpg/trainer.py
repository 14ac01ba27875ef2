"""Training offline MADDPG from a dataset only, top to bottom.

1. data: the dataset's transitions in a TorchRL replay buffer whose transforms are the paper's
   data components: batch augmentation (``ba``) runs when the data is written and adds the
   shorter cycles; surrogate reward clipping (``src``, ``alpha r_g + (1 - alpha) min(r_i,
   c_i)``, c_i fitted here) and, with ``tv``, the phase-start states run on every sampled
   batch; Q-bar's regression rows in a second buffer;
2. modules: actors (bounded around the base plan with ``bounded``, else over the bounds) and
   centralized critics as ``TensorDictModule`` s, and with ``tv`` the phase-coded Q-bar;
3. losses: :class:`~tsc_algos.maddpg.loss.OfflineMADDPGLoss` (and ``TruncatedValueLoss``),
   target networks by TorchRL's ``SoftUpdate``, Adam;
4. loop: gradient steps on uniform minibatches; every ``eval_every`` steps export the actors as
   a plain policy, checkpoint atomically, and (when asked) evaluate the policy in the simulator
   in a *separate* process.

No simulator is started in the training process.
"""

from __future__ import annotations

import json
import math
import numbers
import os
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass, field, fields, replace
from pathlib import Path

import numpy as np
import torch
from tensordict import TensorDict
from tensordict.nn import TensorDictModule
from torchrl.envs.transforms import Compose
from torchrl.objectives import SoftUpdate

from tsc_algos.config_cli import refuse_removed
from tsc_algos.data.dataset import OfflineDataset
from tsc_algos.data.transforms import (
    BatchAugmentation,
    PhaseStartStates,
    SurrogateRewardClipping,
    truncated_value_regression_targets,
    truncated_value_targets,
)
from tsc_algos.maddpg.loss import OfflineMADDPGLoss, TruncatedValueLoss
from tsc_algos.maddpg.modules import (
    BoundedActors,
    CentralCritics,
    Normalizer,
    TruncatedValueNet,
    UnboundedActors,
    action_normalizer,
    last_greens_mask,
)
from tsc_algos.maddpg.policy import export_policy
from tsc_env.plan import SignalPlan
from tsc_env.rollout import process_map, run_controller
from tsc_env.scenarios import Scenario
from tsc_env.seeds import VALIDATION_SEEDS
from tsc_env.util import atomic_write_text

COMPONENTS = ("bounded", "ba", "src", "tv")
PROJECTIONS = BoundedActors.PROJECTIONS
CRITIC_ACTIONS = ("deviation", "max_green")
DISCOUNTS = OfflineMADDPGLoss.DISCOUNTS
def is_count(value, least: int) -> bool:
    """Whether ``value`` is a whole number >= ``least`` (``True`` / ``False`` are not counts,
    though Python takes them for 1 and 0)."""
    return (isinstance(value, numbers.Real) and not isinstance(value, bool)
            and float(value).is_integer() and value >= least)


@dataclass
class OfflineConfig:
    """The offline stage's settings. The defaults are the shipped recipe, shared by ``tsc
    train-offline``, ``tsc pipeline`` and this API (the options are generated from these
    fields, each docstring the option's help; :mod:`tsc_algos.config_cli`);
    ``OFFLINE_PRESETS["paper"]`` is the paper's method. Each default was chosen on arterial5's
    validation seeds (docs/offline.md, "The recipe and why")."""

    components: tuple[str, ...] = ("bounded", "ba", "src")
    """the paper's components used: a comma-separated subset of bounded,ba,src,tv"""
    delta_s: float = 10.0
    """bound of the action around the base plan, seconds per green"""
    bounded_projection: str = field(default="exact", metadata={"choices": PROJECTIONS})
    """bounded actor: 'exact' (zero-sum within the green bounds), 'centered' (the paper
    preset's) or 'free' (each green on its own: own cycles)"""
    critic_action: str = field(default="deviation", metadata={"choices": CRITIC_ACTIONS})
    """the critics' greens: 'deviation' (a - base) / delta or 'max_green' a / max green"""
    critic_ensemble: int = 2
    """critics per agent, their minimum in targets and actor (clipped double Q)"""
    target_noise_s: float = 3.0
    """TD3's target smoothing: noise std per green, seconds (0: off)"""
    policy_delay: int = 2
    """critic updates per actor and target update (TD3's delay)"""
    cycle_step_s: float = 8.0
    """bound of a learned change of the shared cycle, seconds (0 on own-cycle plans and on
    plans with offsets)"""
    lr_plan_step: float = 0.003
    """Adam learning rate of the cycle step (tanh units)"""
    discount: str = field(default="time", metadata={"choices": DISCOUNTS})
    """'time' (a cycle counts for its seconds) or 'cycle' (one gamma each, the paper's)"""
    gamma: float = 0.8
    """discount factor per base-plan cycle"""
    lr_actor: float = 1e-4
    """Adam learning rate of the actors"""
    lr_critic: float = 1e-3
    """Adam learning rate of the critics and of tv's Q-bar"""
    tau: float = 0.005
    """soft update rate of the target networks"""
    batch_size: int = 256
    """transitions per gradient step"""
    iterations: int = 5000
    """gradient steps"""
    eval_every: int = 1000
    """gradient steps between checkpoints"""
    src_alpha: float = 0.5
    """weight of the global reward in src's surrogate reward"""
    src_quantile: str = "median"
    """src's clip c_i: 'median', 'q3' or a quantile in [0, 1]"""
    seed: int = 0
    """seed of the networks, the minibatches and the target noise"""

    def __post_init__(self) -> None:
        self.components = tuple(self.components)
        bad = [c for c in self.components if c not in COMPONENTS]
        if bad:
            raise ValueError(f"unknown components {bad}; valid: {list(COMPONENTS)}")
        for name, valid in (("bounded_projection", PROJECTIONS), ("critic_action",
                            CRITIC_ACTIONS), ("discount", DISCOUNTS)):
            if getattr(self, name) not in valid:
                raise ValueError(f"{name}={getattr(self, name)!r}; valid: {list(valid)}")
        if self.cycle_step_s > 0 and not (self.has("bounded")
                                          and self.bounded_projection == "exact"):
            raise ValueError(f"cycle_step_s={self.cycle_step_s} needs the bounded component "
                             f"with bounded_projection='exact' (got components="
                             f"{self.components}, bounded_projection="
                             f"{self.bounded_projection!r}); with others give cycle_step_s=0")
        if not (isinstance(self.gamma, (int, float)) and not isinstance(self.gamma, bool)
                and 0 < self.gamma <= 1):
            raise ValueError(f"gamma={self.gamma!r}; expected a discount factor in (0, 1]")
        if not is_count(self.critic_ensemble, 1):
            raise ValueError(f"critic_ensemble={self.critic_ensemble!r}; expected an integer "
                             ">= 1 (critics per agent)")
        if not is_count(self.policy_delay, 1):
            raise ValueError(f"policy_delay={self.policy_delay!r}; expected an integer >= 1 "
                             "(critic updates per actor update)")
        for name in ("delta_s", "cycle_step_s", "lr_plan_step", "target_noise_s"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and not isinstance(v, bool)
                    and math.isfinite(v) and v >= 0):
                raise ValueError(f"{name}={v!r}; expected a finite number >= 0")

    def has(self, component: str) -> bool:
        return component in self.components

    def for_plan(self, plan: SignalPlan) -> tuple[OfflineConfig, str | None]:
        """The settings for ``plan`` as base plan, and what changed (a message says so;
        ``None``: nothing changed). ``cycle_step_s`` is 0 around a plan whose intersections run
        their own cycles (there is no shared cycle to step) and around a plan coordinated by
        offsets: its offsets are timed for its cycle, and a learned cycle moves every
        intersection off them (measured on arterial5: docs/offline.md, "The recipe and why")."""
        if self.cycle_step_s > 0 and plan.shared_cycle_s is None:
            return (replace(self, cycle_step_s=0.0),
                    f"the base plan runs its own cycle per intersection ({plan.cycles_s}): no "
                    f"shared-cycle step (cycle_step_s {self.cycle_step_s:g} -> 0)")
        offsets = {k: v for k, v in plan.offsets_s.items() if v}
        if self.cycle_step_s > 0 and offsets:
            return (replace(self, cycle_step_s=0.0),
                    f"the base plan is coordinated by offsets ({offsets} s on its "
                    f"{plan.shared_cycle_s}-s cycle): no shared-cycle step (cycle_step_s "
                    f"{self.cycle_step_s:g} -> 0)")
        return self, None


OFFLINE_PRESETS: dict[str, OfflineConfig] = {
    "default": OfflineConfig(),
    "paper": OfflineConfig(components=COMPONENTS, delta_s=5.0, bounded_projection="centered",
                           critic_action="max_green", critic_ensemble=1, target_noise_s=0.0,
                           policy_delay=1, cycle_step_s=0.0, lr_plan_step=1e-3,
                           discount="cycle", gamma=0.9),
}
"""The offline stage's named settings (``--preset``): ``default``, the shipped recipe
(``OfflineConfig()``), and ``paper``, the paper's method as published (its four components,
delta 5 s, one critic per agent, one gamma 0.9 per cycle)."""

# fields of earlier versions that this one removed, with the behaviour it keeps: a checkpoint
# trained with another value cannot be resumed here (tsc at commit 1b72e47 resumes it)
REMOVED_FIELDS = {"ba_mode": "joint", "actor_rows": "all", "actor_others": "data",
                  "actor_inputs": "own", "actor_features": "all", "plan_step_s": 0.0,
                  "critic_layer_norm": False, "src_fit": "all", "tv_states": "phase_start",
                  "tv_weights": "base", "mean_deviation_weight": 0.0, "deviation_penalty": 0.0,
                  "bc_weight": 0.0, "critic_warmup": 0, "actor_lr_decay": 0,
                  "target_noise_clip_s": 0.0, "mask_last_greens": True}


@dataclass
class TrainState:
    iteration: int = 0
    curve: list[dict] = field(default_factory=list)


def _last(key) -> str:
    """The last name of a (nested) key."""
    return key[-1] if isinstance(key, tuple) else key


def _lost_after(plan: SignalPlan, P: int) -> torch.Tensor:
    out = torch.zeros(len(plan), P)
    for j, p in enumerate(plan):
        for i in range(p.n_greens):
            out[j, i] = sum(ph.duration_s for ph in p.transitions_after(i))
    return out


def _phase_shares(plan: SignalPlan, P: int) -> torch.Tensor:
    """[N, P]: each green's share of its intersection's cycle, its following transition
    included, in ``plan`` (the base plan): the paper's b_i / ell."""
    out = torch.zeros(len(plan), P)
    lost = _lost_after(plan, P)
    for j, p in enumerate(plan):
        g = torch.as_tensor(p.greens_s, dtype=torch.float32)
        out[j, : p.n_greens] = (g + lost[j, : p.n_greens]) / float(p.cycle_s)
    return out


def _base_cycles(plan: SignalPlan) -> torch.Tensor:
    """[N]: each intersection's cycle in ``plan`` (s)."""
    return torch.tensor([float(p.cycle_s) for p in plan])


def _padded(plan: SignalPlan, values: Callable, P: int) -> torch.Tensor:
    out = torch.zeros(len(plan), P)
    for j, p in enumerate(plan):
        v = values(p)
        out[j, : len(v)] = torch.as_tensor(v, dtype=torch.float32)
    return out


_NETWORK_PARAMS = ("actor_network_params.", "target_actor_network_params.",
                   "value_network_params.", "target_value_network_params.")


def _module_key(key: str) -> str:
    """A loss state-dict key as the TensorDictModule-wrapped networks name it: checkpoints
    written before the wrapping lack the ``module.`` level."""
    for prefix in _NETWORK_PARAMS:
        if key.startswith(prefix) and not key.startswith(prefix + "module."):
            return prefix + "module." + key[len(prefix):]
    return key


class OfflineTrainer:
    """See the module docstring. ``evaluate_fn(policy_path, seeds)`` is optional: it returns the
    checkpoint's mean waiting (seconds) or a mapping of metric names to means, kept in its
    ``curve.json`` row.

    Built in three steps, each a method: :meth:`_build_data` (the replay buffers and their
    transforms), :meth:`_build_modules` (actors, critics, Q-bar as ``TensorDictModule`` s where
    the loss reads them) and :meth:`_build_losses` (losses, target updater, optimizers); then
    :meth:`train` loops over :meth:`step`.
    """

    def __init__(self, dataset: str | os.PathLike | OfflineDataset, base_plan: SignalPlan,
                 config: OfflineConfig, out_dir: str | os.PathLike,
                 evaluate_fn: Callable[[str, Sequence[int]], float | Mapping[str, float]]
                 | None = None, validation_seeds: Sequence[int] = VALIDATION_SEEDS,
                 torch_threads: int = 1):
        torch.manual_seed(config.seed)
        if torch_threads > 0:  # 1 for runs side by side with SUMO workers (docs/benchmarks.md)
            torch.set_num_threads(torch_threads)
        if config.cycle_step_s > 0 and base_plan.shared_cycle_s is None:
            raise ValueError(f"cycle_step_s={config.cycle_step_s} moves one shared cycle; the "
                             f"base plan's cycles differ ({base_plan.cycles_s}): give a plan "
                             "with one cycle, or cycle_step_s=0")
        self.config, self.base_plan = config, base_plan
        self.out = Path(out_dir)
        self.out.mkdir(parents=True, exist_ok=True)
        self.evaluate_fn = evaluate_fn
        self.validation_seeds = tuple(validation_seeds)
        ds = dataset if isinstance(dataset, OfflineDataset) else OfflineDataset.open(dataset)
        if tuple(ds.spec.agents) != tuple(base_plan.tls_ids):
            raise ValueError(f"dataset agents {ds.spec.agents} differ from the base plan's "
                             f"{base_plan.tls_ids}")
        self.spec = ds.spec
        # the minibatch draws of both buffers, in this order per step (checkpointed)
        self.gen = torch.Generator().manual_seed(config.seed)
        self._build_data(ds)
        self._build_modules()
        self._build_losses()
        self.state = TrainState()
        self._actor_logs: dict[str, float] = {}  # the last actor update's terms, for the log
        self._resume()

    # -- 1. data -----------------------------------------------------------------------------
    def _build_data(self, ds: OfflineDataset) -> None:
        """The transitions in a TorchRL replay buffer, one data path for every component:
        written through batch augmentation (``ba``: more rows) and the phase-start steps
        (``tv``), sampled through surrogate reward clipping (``src``) and the phase-start
        states; with ``tv`` a second buffer of Q-bar's regression rows."""
        cfg = self.config
        tr, st = ds.load()
        self.recorded = tr  # as recorded: c_i, action statistics and Q-bar rows are fitted here
        P = ds.spec.max_greens
        self.base_greens = _padded(self.base_plan, lambda p: p.greens_s, P)
        self.src = None
        self.reward_key = ("next", "reward")  # cooperative MADDPG: the global reward for all
        if cfg.has("src"):
            self.src = SurrogateRewardClipping.fit(tr["next", "agents", "reward"],
                                                   cfg.src_quantile, cfg.src_alpha)
            self.reward_key = self.src.out_key
        ba = BatchAugmentation(ds.spec.delta_s, steps=st) if cfg.has("ba") else None
        phase = PhaseStartStates(st, ds.spec.n_greens) if cfg.has("tv") else None
        # a Compose runs its inverse passes (on extend) right to left: augmentation first, then
        # the phase starts of every (augmented) row; its forward passes (on sample) left to right
        parts = [t for t in (self.src, phase, ba) if t is not None]
        self.replay = ds.as_replay_buffer(
            cfg.batch_size, transitions=tr, transform=Compose(*parts) if parts else None,
            generator=self.gen, storage_size=ba.count(tr) if ba else None)
        self.augmentation_factor = ba.factor if ba else 1.0
        stored = self.data
        if self.src is not None:
            rewards = self.src(stored.select(*self.src.in_keys).clone()).get(self.reward_key)
        else:  # each agent's critic learns the global reward: its statistics over [T, N]
            N = len(ds.spec.agents)
            rewards = stored.get(self.reward_key).reshape(-1, 1, 1).expand(-1, N, 1)
        self.reward_scale = float(rewards.std().clamp_min(1e-3))
        obs = torch.cat([stored["agents", "observation"], stored["next", "agents", "observation"]])
        mask = last_greens_mask(ds.spec.obs_dims, ds.spec.n_greens, ds.spec.max_obs,
                                ds.spec.observation)
        self.obs_norm = Normalizer(obs.mean(0), obs.std(0), mask)
        self.tv_replay = None
        if cfg.has("tv"):
            rows = truncated_value_targets(tr, st, ds.spec.n_greens)
            # each agent's own target (with SRC its own clipped surrogate of its segment)
            target = truncated_value_regression_targets(rows, self.src)
            M, N = rows["agents", "phase"].shape
            tv_rows = TensorDict({"agents": TensorDict({
                "observation": st["agents", "observation"][rows["step"]],
                "action": tr["agents", "action"][rows["transition"]],
                "phase": rows["agents", "phase"], "target": target}, batch_size=[M, N])},
                batch_size=[M])
            self.tv_replay = ds.as_replay_buffer(cfg.batch_size, transitions=tv_rows,
                                                 generator=self.gen)

    @property
    def data(self) -> TensorDict:
        """The transitions as stored in the replay buffer (after the write-time transforms)."""
        return self.replay.storage[:]

    @property
    def actor(self) -> TensorDictModule:
        """The actors as the loss runs them (observation -> action)."""
        return self.loss.actor_network

    # -- 2. modules --------------------------------------------------------------------------
    def _build_modules(self) -> None:
        cfg, spec, plan = self.config, self.spec, self.base_plan
        N, P, D = len(spec.agents), spec.max_greens, spec.max_obs
        n_greens = list(spec.n_greens)
        lo_g = _padded(plan, lambda p: p.min_green_s, P)
        hi_g = _padded(plan, lambda p: p.max_green_s, P)
        if cfg.has("bounded"):
            actors = BoundedActors(spec.obs_dims, n_greens, self.obs_norm, self.base_greens,
                                   cfg.delta_s, projection=cfg.bounded_projection,
                                   min_greens=lo_g, max_greens=hi_g,
                                   cycle_step_s=cfg.cycle_step_s)
        else:
            actors = UnboundedActors(spec.obs_dims, n_greens, self.obs_norm, lo_g, hi_g)
        scale = float(max(max(p.max_green_s) for p in plan))
        real = torch.zeros(N, P, dtype=torch.bool)  # the real (not padded) greens
        for j, n in enumerate(n_greens):
            real[j, :n] = True
        self.action_norm = self._action_norm(cfg, self.base_greens, lo_g, hi_g, real, scale)
        self.actors = actors  # the loss wraps both in TensorDictModules with its keys
        self.critics = CentralCritics(N, D, P, self.obs_norm, scale, action_norm=self.action_norm,
                                      ensemble=cfg.critic_ensemble)
        self.tv_net = (TruncatedValueNet(N, D, P, self.obs_norm, scale,
                                         action_norm=self.action_norm)
                       if cfg.has("tv") else None)

    # -- 3. losses ---------------------------------------------------------------------------
    def _build_losses(self) -> None:
        cfg, plan, P = self.config, self.base_plan, self.spec.max_greens
        self.loss = OfflineMADDPGLoss(self.actors, self.critics, gamma=cfg.gamma,
                                      reward_scale=self.reward_scale,
                                      truncated_values=self.tv_net,
                                      lost_time_after_green=_lost_after(plan, P),
                                      phase_weights=_phase_shares(plan, P),
                                      base_cycle_s=_base_cycles(plan),
                                      discount=cfg.discount,
                                      target_noise_s=cfg.target_noise_s,
                                      noise_generator=self.gen)
        self.loss.set_keys(reward=self.reward_key)
        self.updater = SoftUpdate(self.loss, tau=cfg.tau)
        actor_params = dict(self.loss.actor_network_params.items(True, True))
        plan_keys = [k for k in actor_params if _last(k) == "cycle_shift"]
        groups = [{"params": [v for k, v in actor_params.items() if k not in plan_keys]}]
        if plan_keys:  # the cycle step learns at its own rate (tanh units, not weights)
            groups.append({"params": [actor_params[k] for k in plan_keys],
                           "lr": cfg.lr_plan_step})
        # foreach: one fused pass over all tensors (the per-tensor loop costs ~10 ms an update)
        self.opt_actor = torch.optim.Adam(groups, lr=cfg.lr_actor, foreach=True)
        self.opt_critic = torch.optim.Adam(self.loss.value_network_params.values(True, True),
                                           lr=cfg.lr_critic, foreach=True)
        if self.tv_net is not None:
            self.tv_loss = TruncatedValueLoss(self.tv_net, self.reward_scale)
            self.opt_tv = torch.optim.Adam(self.tv_net.parameters(), lr=cfg.lr_critic,
                                           foreach=True)

    @staticmethod
    def _action_norm(config: OfflineConfig, base: torch.Tensor, lo: torch.Tensor,
                     hi: torch.Tensor, real: torch.Tensor, scale: float) -> Normalizer:
        """The critics' view of the greens (``critic_action``); padded greens are masked out."""
        N, P = base.shape
        if config.critic_action == "max_green":
            return action_normalizer(N, P, scale)
        if config.has("bounded"):  # deviation
            mean, std = base, torch.full_like(base, config.delta_s)
        else:
            mean, std = (lo + hi) / 2, ((hi - lo) / 2).clamp_min(1.0)
        return Normalizer(torch.where(real, mean, 0.0), torch.where(real, std, 1.0),
                          real.float())

    # -- checkpoints -------------------------------------------------------------------------
    def _ckpt(self) -> Path:
        return self.out / "checkpoint.pt"

    def _resume(self) -> None:
        if not self._ckpt().exists():
            return
        try:
            ck = torch.load(self._ckpt(), weights_only=True)  # plain data, never code
        except Exception as err:  # truncated or not a torch file
            raise ValueError(f"{self._ckpt()} cannot be read ({type(err).__name__}: {err}); "
                             "delete it to train from the start") from None
        # a run may be extended (more iterations, another evaluation interval); everything else
        # must be the configuration it was trained with. A field a checkpoint predates ran as
        # the paper preset has it (the defaults of that time); a removed field must hold the
        # behaviour this version keeps
        theirs = dict(ck["config"])
        if "tv_states" not in theirs and "tv" in theirs.get("components", ()):
            theirs["tv_states"] = "cycle_start"  # before the field, tv read the cycle start
        refuse_removed(theirs, REMOVED_FIELDS, self._ckpt())
        paper = asdict(OFFLINE_PRESETS["paper"])
        free = ("iterations", "eval_every")
        theirs = {f.name: theirs.get(f.name, paper[f.name]) for f in fields(OfflineConfig)
                  if f.name not in free}
        ours = {k: v for k, v in asdict(self.config).items() if k not in free}
        theirs["components"] = tuple(theirs["components"])
        if theirs != ours:
            diff = sorted(k for k in ours if theirs.get(k) != ours.get(k))
            raise ValueError(f"{self._ckpt()} was written with another configuration "
                             f"(differs in {diff}); use another --out or the same settings")
        state = {_module_key(k): v for k, v in ck["loss"].items()}
        for k, v in self.loss.state_dict().items():  # buffers a checkpoint predates: their
            if k not in state and ("action_norm" in k or ".dev_" in k):  # legacy values,
                state[k] = v                          # which the legacy config just rebuilt
        self.loss.load_state_dict(state)
        self.opt_actor.load_state_dict(ck["opt_actor"])
        self.opt_critic.load_state_dict(ck["opt_critic"])
        if self.tv_net is not None:
            self.tv_net.load_state_dict(ck["tv"])
            self.opt_tv.load_state_dict(ck["opt_tv"])
        self.gen.set_state(ck["gen"])
        self.state = TrainState(ck["iteration"], ck["curve"])

    def _save(self) -> None:
        # the removed fields at the behaviour this version keeps: what tells this checkpoint
        # from one written before them (tsc_algos.maddpg.trainer.REMOVED_FIELDS)
        ck = {"config": REMOVED_FIELDS | asdict(self.config), "loss": self.loss.state_dict(),
              "opt_actor": self.opt_actor.state_dict(), "opt_critic": self.opt_critic.state_dict(),
              "gen": self.gen.get_state(), "iteration": self.state.iteration,
              "curve": self.state.curve}
        if self.tv_net is not None:
            ck["tv"], ck["opt_tv"] = self.tv_net.state_dict(), self.opt_tv.state_dict()
        tmp = self._ckpt().with_suffix(".tmp")
        torch.save(ck, tmp)
        os.replace(tmp, self._ckpt())

    # -- training ----------------------------------------------------------------------------
    def export(self, path: str | os.PathLike) -> Path:
        with self.loss.actor_network_params.to_module(self.loss.actor_network):
            return export_policy(self.loss.actor_network.module, self.base_plan, self.spec, path,
                                 {"components": list(self.config.components),
                                  "iteration": self.state.iteration})

    def step(self) -> dict:
        cfg = self.config
        batch = self.replay.sample()        # transitions, SRC and phase-start states applied
        out = {}
        if self.tv_net is not None:
            lt = self.tv_loss(self.tv_replay.sample())["loss_truncated_value"]
            self.opt_tv.zero_grad()
            lt.backward()
            self.opt_tv.step()
            out["loss_truncated_value"] = float(lt.detach())
        # one backward for both: loss_value reaches only the critics (targets carry no
        # gradient), the actor terms only the actors (their critic parameters are detached).
        # Between delayed actor updates (policy_delay) only the critics' terms are computed
        # (the log keeps the last actor update's), and the target networks follow on the
        # actors' updates only (TD3).
        act = self.state.iteration % cfg.policy_delay == 0
        losses = self.loss(batch) if act else self.loss.value_losses(batch)
        self.opt_critic.zero_grad()
        self.opt_actor.zero_grad()
        total = sum(v for k, v in losses.items() if k.startswith("loss_")
                    and (act or k not in self.loss.ACTOR_LOSSES))
        total.backward()
        self.opt_critic.step()
        if act:
            self.opt_actor.step()
            self.updater.step()
        self.state.iteration += 1
        logs = {k: float(v.detach()) for k, v in losses.items() if k.startswith("loss_")}
        if act:
            self._actor_logs = {k: v for k, v in logs.items() if k in self.loss.ACTOR_LOSSES}
        out.update(self._actor_logs | logs)
        return out

    def train(self, progress: Callable[[int, dict], None] | None = None) -> list[dict]:
        cfg = self.config
        while self.state.iteration < cfg.iterations:
            logs = self.step()
            it = self.state.iteration
            if progress:
                progress(it, logs)
            if it % cfg.eval_every == 0 or it == cfg.iterations:
                path = self.export(self.out / f"policy-{it:06d}.pt")
                row = {"iteration": it, **logs, "policy": str(path)}
                if self.evaluate_fn is not None:
                    res = self.evaluate_fn(str(path), self.validation_seeds)
                    row.update(res if isinstance(res, Mapping) else {"waiting_time_s": res})
                self.state.curve.append(row)
                self._save()
                atomic_write_text(self.out / "curve.json", json.dumps(self.state.curve, indent=1))
        # also after a resume that had nothing left to train (killed between the last
        # checkpoint and this file), so the curve is never missing its last rows
        atomic_write_text(self.out / "curve.json", json.dumps(self.state.curve, indent=1))
        self.export(self.out / "policy.pt")
        return self.state.curve


def _evaluate_file(scenario: str | Scenario, kind: str, path: str, seed: int) -> dict[str, float]:
    """The metrics of one episode of ``kind:PATH`` (an exported policy, run around its base plan,
    or a plan file), as ``tsc bench`` runs it (without SUMO's emissions device: the curve has no
    emission metrics, and SUMO runs ~20% faster)."""
    return run_controller(scenario, f"{kind}:{path}", seed, emissions=False).metrics.to_dict()


CURVE_METRICS = ("waiting_time_s", "delay_s", "travel_time_s")
"""What ``tsc train-offline --evaluate`` and ``tsc pipeline`` record per checkpoint: the env's
waiting, and RESCO's delay (which also counts the wait to enter the network) and travel time,
so a checkpoint can be chosen on either metric."""


def process_evaluator(scenario: str | Scenario, workers: int = 2,
                      metrics: Sequence[str] = CURVE_METRICS, kind: str = "policy"
                      ) -> Callable[[str, Sequence[int]], dict[str, float]]:
    """Evaluate exported policies (``kind="plan"``: plan files) in fresh worker processes (never
    in the training process): each of ``metrics`` averaged over the seeds."""
    def evaluate(path: str, seeds: Sequence[int]) -> dict[str, float]:
        runs = process_map(_evaluate_file, [(scenario, kind, path, s) for s in seeds],
                           min(workers, len(seeds)))
        return {m: float(np.mean([r[m] for r in runs])) for m in metrics}
    return evaluate
