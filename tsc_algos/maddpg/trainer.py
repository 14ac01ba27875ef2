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
from dataclasses import MISSING, asdict, dataclass, field, fields
from pathlib import Path

import numpy as np
import torch
from tensordict import TensorDict
from tensordict.nn import TensorDictModule
from torchrl.envs.transforms import Compose
from torchrl.objectives import SoftUpdate

from tsc_algos.data.dataset import OfflineDataset
from tsc_algos.data.transforms import (
    BatchAugmentation,
    PhaseStartStates,
    SurrogateRewardClipping,
    episodes_near_plan,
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
    actor_feature_mask,
    last_greens_mask,
)
from tsc_algos.maddpg.policy import export_policy
from tsc_env.network import neighbouring_signals, signal_ids
from tsc_env.plan import SignalPlan
from tsc_env.rollout import process_map, run_controller
from tsc_env.scenarios import get_scenario
from tsc_env.seeds import HELDOUT_SEEDS
from tsc_env.util import atomic_write_text

COMPONENTS = ("bounded", "ba", "src", "tv")
SRC_FITS = ("all", "near_base")
TV_STATES = ("phase_start", "cycle_start")
TV_WEIGHTS = OfflineMADDPGLoss.TV_WEIGHTS
PROJECTIONS = BoundedActors.PROJECTIONS
CRITIC_ACTIONS = ("max_green", "deviation", "standardize")
BA_MODES = BatchAugmentation.MODES
ACTOR_ROWS = OfflineMADDPGLoss.ACTOR_ROWS
ACTOR_OTHERS = OfflineMADDPGLoss.ACTOR_OTHERS
ACTOR_INPUTS = ("own", "neighbours")
ACTOR_FEATURES = ("all", "counts", "queue")
DISCOUNTS = OfflineMADDPGLoss.DISCOUNTS
# what a checkpoint written before a field existed was trained with, where that is not the
# field's default (resuming it keeps its behaviour): with tv, and always
LEGACY_CONFIG = {"tv_states": "cycle_start"}
LEGACY_CONFIG_ALWAYS = {"bounded_projection": "centered", "critic_action": "max_green"}


def is_count(value, least: int) -> bool:
    """Whether ``value`` is a whole number >= ``least`` (``True`` / ``False`` are not counts,
    though Python takes them for 1 and 0)."""
    return (isinstance(value, numbers.Real) and not isinstance(value, bool)
            and float(value).is_integer() and value >= least)


@dataclass
class OfflineConfig:
    """Hyper-parameters; ``components`` switches the paper's parts for the ablation.

    The defaults are those of ``tsc train-offline`` (its options are generated from these
    fields, each docstring the option's help; :mod:`tsc_algos.config_cli`); ``tsc pipeline``'s
    own defaults are :class:`tsc_algos.pipeline.PipelineConfig`.
    """

    components: tuple[str, ...] = COMPONENTS
    """comma-separated subset of bounded,ba,src,tv ('' for plain MADDPG)"""
    delta_s: float = 5.0
    """action bound, seconds. 5 s was the least harmful of 3, 5 and 10 s on the validation seeds
    (tsc_env.seeds.VALIDATION_SEEDS, docs/offline.md)"""
    bounded_projection: str = field(default="centered", metadata={"choices": PROJECTIONS})
    """the bounded actor's form: 'exact' (sum d = 0, |d| <= delta, by the projection onto that
    set within the plan's green bounds: what the shared-cycle env runs, full freedom delta),
    'centered' (delta/2 (tanh - mean tanh): freedom delta (n-1)/n, may leave the green bounds) or
    'free' (the paper's: each green within delta, no zero-sum rule, so each intersection's cycle
    moves; its policy runs in the env's own-cycle mode)"""
    critic_action: str = field(default="max_green", metadata={"choices": CRITIC_ACTIONS})
    """units the critics (and Q-bar) see the greens in: 'max_green' (a / the largest maximum
    green, a 5-s deviation is a 0.04 input change), 'deviation' ((a - base) / delta bounded,
    (a - mid) / half range unbounded) or 'standardize' ((a - mean) / std over the dataset)"""
    ba_mode: str = field(default="joint", metadata={"choices": BA_MODES})
    """batch augmentation (ba): 'joint' (a shift k of the cycle's start while every intersection
    is in its first green, all first greens shortened together) or 'per_agent' (while any is: the
    row counts for each agent whose first green it shortens, the others' action is their
    recorded remaining schedule; the paper's scheme per intersection)"""
    actor_rows: str = field(default="all", metadata={"choices": ACTOR_ROWS})
    """rows the actor terms are averaged over: 'all' (every stored row, augmented ones included)
    or 'original' (the recorded cycle starts only: augmented rows then teach the critics only)"""
    actor_others: str = field(default="data", metadata={"choices": ACTOR_OTHERS})
    """the other agents' actions in each actor's objective: 'data' (the recorded ones,
    MADDPG's) or 'policy' (their actors' own, FACMAC's centralised policy gradient: every
    agent's critic pushes every actor; docs/offline.md)"""
    actor_inputs: str = field(default="own", metadata={"choices": ACTOR_INPUTS})
    """what each actor reads: 'own' (its intersection's observation, the paper's) or
    'neighbours' (its own, then each neighbouring intersection's: the lights a vehicle reaches
    it from or goes to next, from the scenario's net, tsc_env.network.neighbouring_signals;
    docs/offline.md)"""
    actor_features: str = field(default="all", metadata={"choices": ACTOR_FEATURES})
    """which lane features of the 'default' observation the actors read: 'all' (queue,
    vehicles, speed ratio, mean waiting per lane), 'counts' (queue and vehicles) or 'queue'
    (halting vehicles only); the time fraction always, the critics every feature"""
    plan_step_s: float = 0.0
    """bounded actors, exact projection: bound (s) of a learned state-independent shift of each
    green on top of the state-dependent delta, the actor's own fixed-plan step (0: off;
    docs/offline.md, "Wide exploration and a wider bound")"""
    lr_plan_step: float = 1e-3
    """Adam learning rate of the plan step's and the cycle step's parameters (tanh units; with
    plan_step_s or cycle_step_s > 0)"""
    cycle_step_s: float = 0.0
    """bounded actors, exact projection, a base plan with one shared cycle: bound (s) of a
    learned change of the shared cycle, one for all intersections (each one's deviations then
    sum to it); the exported policy's base plan is the base plan on the changed cycle (0: off,
    the base plan's cycle; docs/offline.md, "Moving the shared cycle")"""
    critic_ensemble: int = 1
    """critics per agent (K): each member is regressed on the same targets, the targets and the
    actor use their minimum (clipped double Q, SAC-N's pessimism); 1: one critic, the paper's"""
    critic_layer_norm: bool = False
    """normalize each hidden layer of the critics over its units (no learned parameters): their
    values stay bounded for actions far from the data's (off: the paper's MLP critics)"""
    gamma: float = 0.9
    """discount factor per cycle (with discount='time': per base-plan cycle of time)"""
    discount: str = field(default="cycle", metadata={"choices": DISCOUNTS})
    """'cycle': gamma and the reward (a waiting rate) once per cycle, the paper's; 'time': each
    cycle weighted by its length over the base plan's cycle, w = C(a) / C_b, the reward times w
    and gamma ** w (a semi-MDP: the discounted time integral of waiting, whatever the cycle
    length; docs/offline.md)"""
    lr_actor: float = 1e-4
    """Adam learning rate of the actors"""
    lr_critic: float = 1e-3
    """Adam learning rate of the critics (and of the truncated value net)"""
    tau: float = 0.005
    """soft update rate of the target networks"""
    batch_size: int = 256
    """transitions per gradient step"""
    iterations: int = 5000
    """gradient steps"""
    eval_every: int = 1000
    """gradient steps between checkpoints (each exported and, when asked, evaluated)"""
    src_alpha: float = 0.5
    """weight alpha of the global reward in the surrogate reward (src)"""
    src_quantile: str = "median"
    """quantile c_i of each agent's local reward that src clips at: 'median', 'q3' or a number
    in [0, 1]"""
    src_fit: str = field(default="all", metadata={"choices": SRC_FITS})
    """transitions c_i is fitted on: 'all' (the whole dataset) or 'near_base' (the episodes whose
    executed greens never left src_near_s seconds of the base plan, so the clip bites where the
    actor acts)"""
    src_near_s: float = 5.0
    """with src_fit='near_base': the largest |green - base green| (s) of an episode c_i is fitted
    on (5 s: the default delta, the bounded actor's reach)"""
    tv_states: str = field(default="phase_start", metadata={"choices": TV_STATES})
    """states Q-bar_p is evaluated at in the critic's target (tv): 'phase_start' (the recorded
    state where the agent's phase p starts, the paper's s'_p) or 'cycle_start' (the cycle's start
    state for every phase, as before this option; Q-bar is never trained on that pairing for
    p > 0)"""
    tv_weights: str = field(default="base", metadata={"choices": TV_WEIGHTS})
    """phase weights w_p of Q-bar_p in the critic's target (tv): 'base' (b_p + L_p) / C_base, the
    base plan's shares; 'paper' (b_p + L_p) / C(a), eq. (ba) over the data action's cycle;
    'action' (a_p + L_p) / C(a), the data action's shares (gives the critic a spurious action
    gradient)"""
    seed: int = 0
    """seed of the networks' initialization and of the minibatches"""
    eval_seeds: tuple[int, ...] = HELDOUT_SEEDS
    """SUMO seeds the checkpoints are evaluated on"""
    scenario: str = "arterial5"
    """scenario the checkpoints are evaluated on"""
    mean_deviation_weight: float = 0.0
    """weight of loss_mean_deviation (bounded actors): penalizes the batch-mean deviation from
    the base plan, so the controller adapts around the plan (0: the paper's loss;
    docs/offline.md)"""
    deviation_penalty: float = 0.0
    """weight lambda of loss_deviation (bounded actors): lambda * mean over states and greens of
    ((mu(s) - b) / delta)^2, a per-state pull to the base plan (0: off)"""
    bc_weight: float = 0.0
    """weight beta of loss_bc, TD3+BC's behaviour cloning: mean over states and greens of
    ((mu(s) - a_data) / h)^2 (h: delta, or half the green range unbounded), with the actor's Q
    term divided by the batch's mean |Q|; TD3+BC's alpha = 2.5 is beta = 0.4 (0: off)"""
    critic_warmup: int = 0
    """gradient steps of the critics (and Q-bar) alone before the actors start to learn (0: off)"""
    actor_lr_decay: int = 0
    """actor updates over which the actors' learning rates (the plan and cycle steps' included)
    fall from their values to 0 along a half cosine, lr * (1 + cos(pi t / T)) / 2 after t actor
    updates, after which the actors stay as they are and the critics go on (0: constant rates)"""
    target_noise_s: float = 0.0
    """TD3's target policy smoothing: std (s) of the Gaussian noise added to each green of the
    target actors' action in the critics' target, the noisy greens put back within the actor's
    bounds on the same cycle (0: off, the paper's and MADDPG's target)"""
    target_noise_clip_s: float = 0.0
    """clip (s) of that noise per green (0: 2.5 x target_noise_s, TD3's 0.5 for 0.2)"""
    policy_delay: int = 1
    """critic updates per actor update (TD3's delayed policy updates: the actors and the
    target networks are stepped every policy_delay-th update after the critic warm-up; 1:
    every update; actor_lr_decay's schedule still counts every update after the warm-up)"""
    mask_last_greens: bool = True
    """drop the observation's last greens from the networks' inputs (see last_greens_mask)"""
    torch_threads: int = 1
    """intra-op threads of the training process. One is the default: the networks are small,
    and on a 2-core machine that also runs SUMO workers two threads spin against them (measured:
    10x slower steps under load, see docs/benchmarks.md)"""

    def __post_init__(self) -> None:
        bad = [c for c in self.components if c not in COMPONENTS]
        if bad:
            raise ValueError(f"unknown components {bad}; valid: {list(COMPONENTS)}")
        for name, valid in (("src_fit", SRC_FITS), ("tv_states", TV_STATES),
                            ("tv_weights", TV_WEIGHTS), ("bounded_projection", PROJECTIONS),
                            ("critic_action", CRITIC_ACTIONS), ("ba_mode", BA_MODES),
                            ("actor_rows", ACTOR_ROWS), ("actor_others", ACTOR_OTHERS),
                            ("actor_inputs", ACTOR_INPUTS),
                            ("actor_features", ACTOR_FEATURES),
                            ("discount", DISCOUNTS)):
            if getattr(self, name) not in valid:
                raise ValueError(f"{name}={getattr(self, name)!r}; valid: {list(valid)}")
        for name in ("plan_step_s", "cycle_step_s"):
            if getattr(self, name) > 0 and not (self.has("bounded")
                                                and self.bounded_projection == "exact"):
                raise ValueError(f"{name}={getattr(self, name)} needs the bounded component "
                                 f"with bounded_projection='exact' (got components="
                                 f"{self.components}, bounded_projection="
                                 f"{self.bounded_projection!r})")
        if not (isinstance(self.gamma, (int, float)) and not isinstance(self.gamma, bool)
                and 0 < self.gamma <= 1):
            raise ValueError(f"gamma={self.gamma!r}; expected a discount factor in (0, 1]")
        for name in ("critic_layer_norm", "mask_last_greens"):
            if not isinstance(getattr(self, name), bool):
                raise ValueError(f"{name}={getattr(self, name)!r}; expected True or False")
        if not is_count(self.critic_ensemble, 1):
            raise ValueError(f"critic_ensemble={self.critic_ensemble!r}; expected an integer "
                             ">= 1 (critics per agent)")
        if not is_count(self.policy_delay, 1):
            raise ValueError(f"policy_delay={self.policy_delay!r}; expected an integer >= 1 "
                             "(critic updates per actor update)")
        if not is_count(self.actor_lr_decay, 0):
            raise ValueError(f"actor_lr_decay={self.actor_lr_decay!r}; expected an integer >= 0 "
                             "(actor updates; 0: constant learning rates)")
        for name in ("deviation_penalty", "bc_weight", "critic_warmup", "src_near_s",
                     "plan_step_s", "lr_plan_step", "cycle_step_s", "target_noise_s",
                     "target_noise_clip_s"):
            if getattr(self, name) < 0:
                raise ValueError(f"{name}={getattr(self, name)}; expected >= 0")
        self.components = tuple(self.components)
        self.eval_seeds = tuple(self.eval_seeds)

    def has(self, component: str) -> bool:
        return component in self.components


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


def actor_inputs(kind: str, spec, scenario: str | None = None) -> list[list[int]] | None:
    """Per agent, the agents whose observations its actor reads (``None``: its own only).

    ``'neighbours'``: its own, then its neighbouring intersections' in agent order, from the
    net of the dataset's scenario, or else of ``scenario`` (the config's: a user model's
    dataset names it by its file's stem) where that net has the dataset's lights (read with
    sumolib; no simulation)."""
    if kind == "own":
        return None
    agents, tried = list(spec.agents), []
    for name in dict.fromkeys(n for n in (spec.scenario, scenario) if n):
        try:
            net_file = get_scenario(name).files().net_file
        except (KeyError, ValueError, NotImplementedError, OSError) as err:
            tried.append(f"{name!r}: {err}")
            continue
        if set(agents) <= set(signal_ids(net_file)):
            near = neighbouring_signals(net_file, agents)
            return [[j] + [agents.index(b) for b in near[a]] for j, a in enumerate(agents)]
        tried.append(f"{name!r}: its net lacks some of the lights {agents}")
    raise ValueError(f"actor_inputs={kind!r} reads the neighbours from the dataset's net; no "
                     f"net found ({'; '.join(tried)}): pass the scenario the data come from")


def _field_default(f):
    return f.default_factory() if f.default_factory is not MISSING else f.default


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
                 | None = None):
        torch.manual_seed(config.seed)
        if config.torch_threads > 0:
            torch.set_num_threads(config.torch_threads)
        if config.cycle_step_s > 0 and base_plan.shared_cycle_s is None:
            raise ValueError(f"cycle_step_s={config.cycle_step_s} moves one shared cycle; the "
                             f"base plan's cycles differ ({base_plan.cycles_s}): give a plan "
                             "with one cycle, or cycle_step_s=0")
        self.config, self.base_plan = config, base_plan
        self.out = Path(out_dir)
        self.out.mkdir(parents=True, exist_ok=True)
        self.evaluate_fn = evaluate_fn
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
            near = None
            if cfg.src_fit == "near_base":
                near, dist = episodes_near_plan(tr, self.base_greens, cfg.src_near_s)
                if not bool(near.any()):
                    raise ValueError(f"src_fit='near_base': no episode within src_near_s="
                                     f"{cfg.src_near_s} s of the base plan (nearest: "
                                     f"{float(dist.min()):.1f} s)")
            self.src_fit_rows = int(tr.batch_size[0] if near is None else near.sum())
            self.src = SurrogateRewardClipping.fit(tr["next", "agents", "reward"],
                                                   cfg.src_quantile, cfg.src_alpha, where=near)
            self.reward_key = self.src.out_key
        ba = (BatchAugmentation(ds.spec.delta_s, steps=st, mode=cfg.ba_mode)
              if cfg.has("ba") else None)
        phase = (PhaseStartStates(st, ds.spec.n_greens)
                 if cfg.has("tv") and cfg.tv_states == "phase_start" else None)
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
        mask = (last_greens_mask(ds.spec.obs_dims, ds.spec.n_greens, ds.spec.max_obs,
                                 ds.spec.observation) if cfg.mask_last_greens else None)
        self.obs_norm = Normalizer(obs.mean(0), obs.std(0), mask)
        keep = actor_feature_mask(cfg.actor_features, ds.spec)
        self.actor_obs_norm = (self.obs_norm if keep is None else  # the same statistics
                               Normalizer(self.obs_norm.mean.clone(), self.obs_norm.std.clone(),
                                          self.obs_norm.mask * keep))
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
        inputs = actor_inputs(cfg.actor_inputs, spec, cfg.scenario)
        if cfg.has("bounded"):
            actors = BoundedActors(spec.obs_dims, n_greens, self.actor_obs_norm, self.base_greens,
                                   cfg.delta_s, projection=cfg.bounded_projection,
                                   min_greens=lo_g, max_greens=hi_g,
                                   plan_step_s=cfg.plan_step_s, cycle_step_s=cfg.cycle_step_s,
                                   inputs=inputs)
        else:
            actors = UnboundedActors(spec.obs_dims, n_greens, self.actor_obs_norm, lo_g, hi_g,
                                     inputs=inputs)
        scale = float(max(max(p.max_green_s) for p in plan))
        real = torch.zeros(N, P, dtype=torch.bool)  # the real (not padded) greens
        for j, n in enumerate(n_greens):
            real[j, :n] = True
        self.action_norm = self._action_norm(cfg, self.recorded["agents", "action"],
                                             self.base_greens, lo_g, hi_g, real, scale)
        self.actors = actors  # the loss wraps both in TensorDictModules with its keys
        self.critics = CentralCritics(N, D, P, self.obs_norm, scale, action_norm=self.action_norm,
                                      ensemble=cfg.critic_ensemble,
                                      layer_norm=cfg.critic_layer_norm)
        self.tv_net = (TruncatedValueNet(N, D, P, self.obs_norm, scale,
                                         action_norm=self.action_norm)
                       if cfg.has("tv") else None)

    # -- 3. losses ---------------------------------------------------------------------------
    def _build_losses(self) -> None:
        cfg, plan, P = self.config, self.base_plan, self.spec.max_greens
        bounded = cfg.has("bounded")
        self.loss = OfflineMADDPGLoss(self.actors, self.critics, gamma=cfg.gamma,
                                      reward_scale=self.reward_scale,
                                      truncated_values=self.tv_net,
                                      lost_time_after_green=_lost_after(plan, P),
                                      phase_weights=_phase_shares(plan, P),
                                      mean_deviation_weight=(cfg.mean_deviation_weight
                                                             if bounded else 0.0),
                                      tv_weights=cfg.tv_weights,
                                      base_cycle_s=_base_cycles(plan),
                                      qbar_at_phase_starts=(cfg.has("tv") and
                                                            cfg.tv_states == "phase_start"),
                                      deviation_penalty=(cfg.deviation_penalty
                                                         if bounded else 0.0),
                                      bc_weight=cfg.bc_weight, actor_rows=cfg.actor_rows,
                                      actor_others=cfg.actor_others,
                                      discount=cfg.discount,
                                      target_noise_s=cfg.target_noise_s,
                                      target_noise_clip_s=cfg.target_noise_clip_s or None,
                                      noise_generator=self.gen)
        self.loss.set_keys(reward=self.reward_key)
        self.updater = SoftUpdate(self.loss, tau=cfg.tau)
        actor_params = dict(self.loss.actor_network_params.items(True, True))
        plan_keys = [k for k in actor_params if _last(k) in ("plan_shift", "cycle_shift")]
        groups = [{"params": [v for k, v in actor_params.items() if k not in plan_keys]}]
        if plan_keys:  # the plan step learns at its own rate (tanh units, not weights)
            groups.append({"params": [actor_params[k] for k in plan_keys],
                           "lr": cfg.lr_plan_step})
        # foreach: one fused pass over all tensors (the per-tensor loop costs ~10 ms an update)
        self.opt_actor = torch.optim.Adam(groups, lr=cfg.lr_actor, foreach=True)
        self._actor_lrs = [g["lr"] for g in self.opt_actor.param_groups]
        self.opt_critic = torch.optim.Adam(self.loss.value_network_params.values(True, True),
                                           lr=cfg.lr_critic, foreach=True)
        if self.tv_net is not None:
            self.tv_loss = TruncatedValueLoss(self.tv_net, self.reward_scale)
            self.opt_tv = torch.optim.Adam(self.tv_net.parameters(), lr=cfg.lr_critic,
                                           foreach=True)

    @staticmethod
    def _action_norm(config: OfflineConfig, actions: torch.Tensor, base: torch.Tensor,
                     lo: torch.Tensor, hi: torch.Tensor, real: torch.Tensor,
                     scale: float) -> Normalizer:
        """The critics' view of the greens (``critic_action``); padded greens are masked out."""
        N, P = base.shape
        if config.critic_action == "max_green":
            return action_normalizer(N, P, scale)
        if config.critic_action == "deviation":
            if config.has("bounded"):
                mean, std = base, torch.full_like(base, config.delta_s)
            else:
                mean, std = (lo + hi) / 2, ((hi - lo) / 2).clamp_min(1.0)
        else:  # standardize over the dataset's executed greens
            mean, std = actions.mean(0), actions.std(0).clamp_min(0.5)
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
        # a run may be extended (more iterations, another evaluation interval) or resumed on
        # another number of threads; everything else must be the configuration it was trained
        # with
        free = ("iterations", "eval_every", "torch_threads")
        # fields a checkpoint predates: what it was trained with (the legacy value where the
        # default changed and it mattered, i.e. with tv, else the default)
        legacy = dict(LEGACY_CONFIG_ALWAYS)
        if "tv" in ck["config"].get("components", ()):
            legacy |= LEGACY_CONFIG
        old = {f.name: legacy.get(f.name, _field_default(f)) for f in fields(OfflineConfig)}
        theirs = {k: v for k, v in (old | ck["config"]).items() if k not in free}
        ours = {k: v for k, v in asdict(self.config).items() if k not in free}
        if theirs != ours:
            diff = sorted(k for k in set(theirs) | set(ours) if theirs.get(k) != ours.get(k))
            raise ValueError(f"{self._ckpt()} was written with another configuration "
                             f"(differs in {diff}); use another --out or the same settings")
        inputs = self.actors.inputs
        if ck.get("actor_inputs", inputs) != inputs:  # the net's neighbours changed meanwhile
            raise ValueError(f"{self._ckpt()} was trained with the actor inputs "
                             f"{ck['actor_inputs']}; the net now gives {inputs}: use another "
                             "--out, or the net it was trained on")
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
        ck = {"config": asdict(self.config), "loss": self.loss.state_dict(),
              "opt_actor": self.opt_actor.state_dict(), "opt_critic": self.opt_critic.state_dict(),
              "gen": self.gen.get_state(), "iteration": self.state.iteration,
              "curve": self.state.curve, "actor_inputs": self.actors.inputs}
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
        # During the critic warm-up the actor terms are left out (computed, for the log) and
        # the actors not stepped. Between delayed actor updates (policy_delay) only the
        # critics' terms are computed (the log keeps the last actor update's), and the target
        # networks follow on the actors' updates only (TD3).
        t = self.state.iteration - cfg.critic_warmup
        warm = t < 0
        act = not warm and t % cfg.policy_delay == 0
        losses = self.loss(batch) if act or warm else self.loss.value_losses(batch)
        self.opt_critic.zero_grad()
        self.opt_actor.zero_grad()
        total = sum(v for k, v in losses.items() if k.startswith("loss_")
                    and (act or k not in self.loss.ACTOR_LOSSES))
        total.backward()
        self.opt_critic.step()
        if act:
            self._set_actor_lrs(t)
            self.opt_actor.step()
        if act or warm:
            self.updater.step()
        self.state.iteration += 1
        logs = {k: float(v.detach()) for k, v in losses.items() if k.startswith("loss_")}
        if act or warm:
            self._actor_logs = {k: v for k, v in logs.items() if k in self.loss.ACTOR_LOSSES}
        out.update(self._actor_logs | logs)
        return out

    def actor_lr_factor(self, t: int) -> float:
        """The factor on the actors' learning rates at their update ``t`` (0-based):
        ``actor_lr_decay``'s half cosine, 1 throughout when it is 0."""
        T = self.config.actor_lr_decay
        if T <= 0:
            return 1.0
        return 0.5 * (1.0 + math.cos(math.pi * min(t, T) / T))

    def _set_actor_lrs(self, t: int) -> None:
        # from the update count, not a scheduler's own counter: a resumed run continues the
        # same schedule with nothing more in its checkpoint
        f = self.actor_lr_factor(t)
        for group, lr in zip(self.opt_actor.param_groups, self._actor_lrs):
            group["lr"] = lr * f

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
                    res = self.evaluate_fn(str(path), cfg.eval_seeds)
                    row.update(res if isinstance(res, Mapping) else {"waiting_time_s": res})
                self.state.curve.append(row)
                self._save()
                atomic_write_text(self.out / "curve.json", json.dumps(self.state.curve, indent=1))
        # also after a resume that had nothing left to train (killed between the last
        # checkpoint and this file), so the curve is never missing its last rows
        atomic_write_text(self.out / "curve.json", json.dumps(self.state.curve, indent=1))
        self.export(self.out / "policy.pt")
        return self.state.curve


def _evaluate_file(scenario: str, kind: str, path: str, seed: int) -> dict[str, float]:
    """The metrics of one episode of ``kind:PATH`` (an exported policy, run around its base plan,
    or a plan file), as ``tsc bench`` runs it (without SUMO's emissions device: the curve has no
    emission metrics, and SUMO runs ~20% faster)."""
    return run_controller(scenario, f"{kind}:{path}", seed, emissions=False).metrics.to_dict()


CURVE_METRICS = ("waiting_time_s", "delay_s", "travel_time_s")
"""What ``tsc train-offline --evaluate`` and ``tsc pipeline`` record per checkpoint: the env's
waiting, and RESCO's delay (which also counts the wait to enter the network) and travel time,
so a checkpoint can be chosen on either metric."""


def process_evaluator(scenario: str, workers: int = 2, metrics: Sequence[str] = CURVE_METRICS,
                      kind: str = "policy") -> Callable[[str, Sequence[int]], dict[str, float]]:
    """Evaluate exported policies (``kind="plan"``: plan files) in fresh worker processes (never
    in the training process): each of ``metrics`` averaged over the seeds."""
    def evaluate(path: str, seeds: Sequence[int]) -> dict[str, float]:
        runs = process_map(_evaluate_file, [(scenario, kind, path, s) for s in seeds],
                           min(workers, len(seeds)))
        return {m: float(np.mean([r[m] for r in runs])) for m in metrics}
    return evaluate
