"""Gradient updates per second of offline MADDPG (full method and plain), on this machine.

    python benchmarks/train_speed.py --dataset runs/pipeline/nes/dataset \\
        --base-plan runs/pipeline/nes/plan.json --iterations 200

Writes ``benchmarks/results/train_speed.json`` atomically. Each configuration runs with
``--threads`` torch intra-op threads (default: 1 and 2; ``OfflineTrainer``'s ``torch_threads``
defaults to 1, ``tsc pipeline`` trains on 2). The configurations: tsc
train-offline --preset paper's full method (``bounded,ba,src,tv``, the paper's settings) and two
reductions, and the pipeline's stage 2
(every setting of ``PipelineConfig().offline_config()``, the shipped recipe: exact projection,
deviation critic input, two critics per agent, the learned cycle step, the time discount, TD3's
target smoothing and delayed actor updates), and the same without the smoothing and the delay.

**The bare-torch bound.** Right after the stage-2 row of each thread count, a plain torch loop
(:func:`bare_bound`) does the arithmetic of the same gradient updates and nothing else: no
TensorDict, no TorchRL, no replay-buffer transforms. Same layer sizes and activations as
:mod:`tsc_algos.maddpg.modules` builds for the dataset and the plan (the actors of all agents
as one stack of weights, ``[N, in, out]`` per layer, zero-padded to the largest observation
and green count: a padded weight meets a zero input or feeds a green the projection pins at 0,
so its gradient is 0 and Adam leaves it at 0; the ``N K`` critics as another stack), the same
batch size, observation and action normalization, exact projection with the learned cycle
step, target actors with TD3's clipped target noise and its projection back on the cycle,
minimum over each agent's target critics, the time discount ``gamma ** w``, each agent's
deviation input to its critics in the actor's objective, one backward, Adam (``foreach``) with
the actors' delayed updates (``policy_delay``) and the soft target update on those. Its data
is **random tensors of the dataset's shapes** (as many rows as the shipped trainer's replay
buffer, observations zero beyond each agent's own entries as recorded), sampled by random
indices; the surrogate reward (``src``) depends on the stored row only, so it is one stored
tensor here. The script prints and records, per thread count, the shipped updates/s, the bare
updates/s and their ratio (shipped seconds per update / bare seconds per update: what the
shipped update spends beyond the arithmetic), and checks that the bare networks hold as many
trainable parameters as the shipped ones.
"""

from __future__ import annotations

import argparse
import inspect
import itertools
import sys
import tempfile
import time
from collections.abc import Sequence

import torch
from common import stamp, write_json

from tsc_algos.data.spec import DatasetSpec
from tsc_algos.maddpg import OFFLINE_PRESETS, Actors, CentralCritics, OfflineConfig, OfflineTrainer
from tsc_algos.maddpg.modules import last_greens_mask, project_zero_sum_box
from tsc_algos.pipeline import PipelineConfig
from tsc_env.plan import SignalPlan

# tsc pipeline's stage-2 settings: the configuration the demo trains (every OfflineConfig field
# but those of the run itself)
RUN_FIELDS = ("components", "iterations", "eval_every", "seed", "batch_size")
STAGE2 = PipelineConfig().offline_config()
PIPELINE = {k: v for k, v in vars(STAGE2).items() if k not in RUN_FIELDS}
# the paper's settings (tsc train-offline --preset paper), for the full method and its reductions
PAPER = {k: v for k, v in vars(OFFLINE_PRESETS["paper"]).items() if k not in RUN_FIELDS}
# the same without TD3's target smoothing and delayed actor updates
PIPELINE_NO_TD3 = PIPELINE | {"target_noise_s": 0.0, "policy_delay": 1}
WARMUP = 10  # untimed updates before each measurement

# -- the bare-torch bound --------------------------------------------------------------------
# the hidden layers the trainer builds (it passes none: the modules' defaults)
ACTOR_HIDDEN: tuple[int, ...] = inspect.signature(Actors).parameters["hidden"].default
CRITIC_HIDDEN: tuple[int, ...] = inspect.signature(CentralCritics).parameters["hidden"].default


def plan_tensors(plan: SignalPlan, P: int, cfg: OfflineConfig) -> dict[str, torch.Tensor]:
    """The base plan as the recipe's networks and time discount use it, [N, P] padded with 0:
    ``base`` (its greens, s), ``lo`` / ``hi`` (the bounded actor's deviation bounds, s: within
    ``delta_s + cycle_step_s`` and the green bounds; 0 for padded greens), ``real`` (1 for a real
    green), ``lost_after`` (the transition after each green, s) and ``cycle_s`` ([N], s)."""
    N = len(plan)
    t = {k: torch.zeros(N, P) for k in ("base", "min", "max", "real", "lost_after")}
    for j, p in enumerate(plan):
        n = p.n_greens
        t["base"][j, :n] = torch.tensor(p.greens_s, dtype=torch.float32)
        t["min"][j, :n] = torch.tensor(p.min_green_s, dtype=torch.float32)
        t["max"][j, :n] = torch.tensor(p.max_green_s, dtype=torch.float32)
        t["real"][j, :n] = 1.0
        t["lost_after"][j, :n] = torch.tensor(
            [float(sum(ph.duration_s for ph in p.transitions_after(i))) for i in range(n)])
    reach = cfg.delta_s + cfg.cycle_step_s
    t["lo"] = torch.maximum(torch.full((N, P), -reach), t.pop("min") - t["base"])
    t["hi"] = torch.minimum(torch.full((N, P), reach), t.pop("max") - t["base"])
    t["cycle_s"] = torch.tensor([float(p.cycle_s) for p in plan])
    return t


def stacked_mlp(in_dims: Sequence[int], out_dims: Sequence[int], hidden: Sequence[int],
                gen: torch.Generator) -> tuple[list[torch.Tensor], list[torch.Tensor]]:
    """G = ``len(in_dims)`` MLPs (``in_dims[g]`` -> ``hidden`` -> ``out_dims[g]``, ReLU between)
    as stacked weights ``[W1, b1, W2, b2, ...]``, ``W`` [G, in, out] and ``b`` [G, 1, out],
    zero-padded to the largest input and output and initialized as ``nn.Linear`` is
    (U(-1/sqrt(fan_in), 1/sqrt(fan_in))); and the masks of the real (unpadded) entries."""
    G = len(in_dims)
    sizes = [list(in_dims), *([h] * G for h in hidden), list(out_dims)]
    params, masks = [], []
    for fan_in, fan_out in itertools.pairwise(sizes):
        w_mask = torch.zeros(G, max(fan_in), max(fan_out))
        b_mask = torch.zeros(G, 1, max(fan_out))
        for g in range(G):
            w_mask[g, : fan_in[g], : fan_out[g]] = 1.0
            b_mask[g, :, : fan_out[g]] = 1.0
        bound = torch.tensor(fan_in, dtype=torch.float32).rsqrt().reshape(G, 1, 1)
        for mask in (w_mask, b_mask):
            u = 2 * torch.rand(mask.shape, generator=gen) - 1
            params.append((u * bound * mask).requires_grad_())
            masks.append(mask)
    return params, masks


def run_mlp(params: Sequence[torch.Tensor], x: torch.Tensor) -> torch.Tensor:
    """The stacked MLPs on ``x`` ([G, B, in], one input each, or [B, in], the same for all):
    one batched product per layer, [G, B, out]."""
    depth = len(params) // 2
    for i in range(depth):
        w, b = params[2 * i], params[2 * i + 1]
        x = torch.baddbmm(b, x.expand(w.shape[0], *x.shape[-2:]), w)
        if i < depth - 1:
            x = torch.relu(x)
    return x


def actor_greens(actor: Sequence[torch.Tensor], shift: torch.Tensor | None, x: torch.Tensor,
                 plan: dict[str, torch.Tensor], cfg: OfflineConfig) -> torch.Tensor:
    """All agents' greens [B, N, P] (s; padded greens 0) from normalized observations ``x``
    [B, N, D]: ``base + project(delta tanh f(o))`` onto the deviations within ``lo``, ``hi``
    that sum to the learned cycle change ``cycle_step_s tanh(shift)`` (0 without ``shift``)."""
    u = cfg.delta_s * torch.tanh(run_mlp(actor, x.transpose(0, 1)))          # [N, B, P]
    total = None if shift is None else cfg.cycle_step_s * torch.tanh(shift)
    d = project_zero_sum_box(u, plan["lo"][:, None], plan["hi"][:, None], total)
    return (plan["base"][:, None] + d).transpose(0, 1)


def smoothed(greens: torch.Tensor, plan: dict[str, torch.Tensor], cfg: OfflineConfig,
             gen: torch.Generator) -> torch.Tensor:
    """TD3's target smoothing: ``greens`` [B, N, P] (s) plus N(0, sigma^2) noise clipped to
    2.5 sigma on the real greens, projected back within the bounds on each agent's own cycle."""
    sigma = cfg.target_noise_s
    noise = (sigma * torch.randn(greens.shape, generator=gen)).clamp(-2.5 * sigma, 2.5 * sigma)
    dev = greens - plan["base"]
    return plan["base"] + project_zero_sum_box(dev + noise * plan["real"], plan["lo"],
                                               plan["hi"], dev.sum(-1, keepdim=True))


def critic_input(x: torch.Tensor, greens: torch.Tensor, plan: dict[str, torch.Tensor],
                 cfg: OfflineConfig) -> torch.Tensor:
    """The critics' input [..., B, N (D + P)]: normalized observations ``x`` [B, N, D] and the
    greens' deviations ``(a - base) / delta`` ([..., B, N, P], leading dimensions allowed)."""
    a = ((greens - plan["base"]) / cfg.delta_s * plan["real"]).flatten(-2)
    o = x.flatten(-2)
    return torch.cat([o.expand(*a.shape[:-1], o.shape[-1]), a], dim=-1)


def bare_losses(batch: dict[str, torch.Tensor], net: dict, plan: dict[str, torch.Tensor],
                cfg: OfflineConfig, reward_scale: float, gen: torch.Generator,
                actor_step: bool) -> tuple[torch.Tensor, torch.Tensor | None]:
    """``loss_value`` and (on an actor step, else ``None``) ``loss_actor`` of one minibatch,
    as :class:`~tsc_algos.maddpg.loss.OfflineMADDPGLoss` computes them. ``batch``: normalized
    ``obs`` / ``next_obs`` [B, N, D], ``action`` [B, N, P] (s), ``reward`` [B, N] (the
    surrogate, reward units), ``done`` [B]; ``net``: the stacked weights (``actor``,
    ``shift``, ``critic`` and their ``target_`` copies)."""
    x, a = batch["obs"], batch["action"]
    N, K = a.shape[1], cfg.critic_ensemble
    with torch.no_grad():  # y_i = w r_i / scale + gamma ** w (1 - done) min_k Q'_ik(s', a')
        a_next = actor_greens(net["target_actor"], net["target_shift"], batch["next_obs"],
                              plan, cfg)
        if cfg.target_noise_s > 0:
            a_next = smoothed(a_next, plan, cfg, gen)
        q_next = run_mlp(net["target_critic"], critic_input(batch["next_obs"], a_next, plan, cfg))
        q_next = q_next.reshape(N, K, -1).amin(1).T                              # [B, N]
        r, not_done = batch["reward"] / reward_scale, 1 - batch["done"][:, None]
        if cfg.discount == "time":  # w: the executed cycle over the base plan's
            w = ((a + plan["lost_after"]) * (a > 0)).sum(-1) / plan["cycle_s"]
            y = w * r + torch.pow(cfg.gamma, w) * not_done * q_next
        else:
            y = r + cfg.gamma * not_done * q_next
    q = run_mlp(net["critic"], critic_input(x, a, plan, cfg)).reshape(N, K, -1)  # [N, K, B]
    loss_value = ((q - y.T[:, None]) ** 2).mean()
    if not actor_step:
        return loss_value, None
    # agent i's joint action: its own greens from its actor, the others' from the data; agent
    # i's members on it, with the critics' weights detached (the actor loss moves actors only)
    greens = actor_greens(net["actor"], net["shift"], x, plan, cfg)             # [B, N, P]
    own = torch.eye(N, dtype=torch.bool)[:, None, :, None]                      # [N, 1, N, 1]
    joint = torch.where(own, greens, a)                                         # [N, B, N, P]
    xi = critic_input(x, joint, plan, cfg)                                      # [N, B, F]
    xi = xi[:, None].expand(N, K, *xi.shape[1:]).reshape(N * K, *xi.shape[1:])
    q_dev = run_mlp([p.detach() for p in net["critic"]], xi).reshape(N, K, -1).amin(1)
    return loss_value, -q_dev.mean()


def bare_bound(spec: DatasetSpec, plan: SignalPlan, cfg: OfflineConfig, rows: int,
               iterations: int, threads: int) -> tuple[float, dict[str, int]]:
    """Gradient updates per second of the plain torch loop (the module docstring) on
    ``threads`` torch threads, after :data:`WARMUP` updates, and its trainable parameters
    (``actor`` / ``critic`` counts, padding excluded, and ``*_tensors``: how many the
    optimizers step). ``rows``: transitions stored (random, of ``spec``'s shapes)."""
    if not (cfg.has("bounded") and cfg.bounded_projection == "exact"
            and cfg.critic_action == "deviation" and not cfg.has("tv")):
        raise ValueError("the bare loop implements the shipped recipe (bounded actors, exact "
                         "projection, deviation critic input, no tv)")
    torch.set_num_threads(threads)
    gen = torch.Generator().manual_seed(cfg.seed)
    N, P, D = len(spec.agents), spec.max_greens, spec.max_obs
    K, B = cfg.critic_ensemble, cfg.batch_size
    pt = plan_tensors(plan, P, cfg)

    # data: random tensors of the dataset's shapes, each agent's observation in its first D_j
    own_obs = torch.zeros(N, D)
    for j, d in enumerate(spec.obs_dims):
        own_obs[j, :d] = 1.0
    obs = torch.randn(rows, N, D, generator=gen) * own_obs
    next_obs = torch.randn(rows, N, D, generator=gen) * own_obs
    u = torch.rand(rows, N, P, generator=gen)
    action = (pt["base"] + pt["lo"] + u * (pt["hi"] - pt["lo"])) * pt["real"]    # greens, s
    reward = -torch.rand(rows, N, generator=gen)           # the surrogate reward of each row
    done = (torch.rand(rows, generator=gen) < 0.05).float()
    both = torch.cat([obs, next_obs])
    mean, std = both.mean(0), both.std(0).clamp_min(1e-3)
    keep = last_greens_mask(spec.obs_dims, spec.n_greens, D, spec.observation)  # [N, D]
    reward_scale = float(reward.std().clamp_min(1e-3))

    # networks: the actors' stack and the N K critics' (agent j's members: j K .. j K + K - 1)
    actor, actor_mask = stacked_mlp(spec.obs_dims, spec.n_greens, ACTOR_HIDDEN, gen)
    critic, critic_mask = stacked_mlp([N * (D + P)] * (N * K), [1] * (N * K), CRITIC_HIDDEN,
                                      gen)
    shift = torch.zeros(1, requires_grad=True) if cfg.cycle_step_s > 0 else None  # tanh units
    shifts = [] if shift is None else [shift]
    target_shifts = [p.detach().clone() for p in shifts]
    net = {"actor": actor, "shift": shift, "critic": critic,
           "target_actor": [p.detach().clone() for p in actor],
           "target_shift": target_shifts[0] if target_shifts else None,
           "target_critic": [p.detach().clone() for p in critic]}
    groups = [{"params": actor}]
    if shift is not None:  # the cycle step learns at its own rate
        groups.append({"params": shifts, "lr": cfg.lr_plan_step})
    opt_actor = torch.optim.Adam(groups, lr=cfg.lr_actor, foreach=True)
    opt_critic = torch.optim.Adam(critic, lr=cfg.lr_critic, foreach=True)
    online = actor + critic + shifts
    target = net["target_actor"] + net["target_critic"] + target_shifts
    counts = {"actor": int(sum(m.sum() for m in actor_mask)) + len(shifts),
              "critic": int(sum(m.sum() for m in critic_mask)),
              "actor_tensors": len(actor) + len(shifts), "critic_tensors": len(critic),
              "actor_stored_with_padding": sum(p.numel() for p in actor) + len(shifts)}

    t0 = time.perf_counter()
    for it in range(WARMUP + iterations):
        if it == WARMUP:
            t0 = time.perf_counter()
        idx = torch.randint(rows, (B,), generator=gen)
        batch = {"obs": (obs[idx] - mean) / std * keep, "action": action[idx],
                 "next_obs": (next_obs[idx] - mean) / std * keep, "reward": reward[idx],
                 "done": done[idx]}
        actor_step = it % cfg.policy_delay == 0  # TD3's delay, as OfflineTrainer.step counts
        loss_value, loss_actor = bare_losses(batch, net, pt, cfg, reward_scale, gen, actor_step)
        opt_critic.zero_grad()
        opt_actor.zero_grad()
        (loss_value if loss_actor is None else loss_value + loss_actor).backward()
        opt_critic.step()
        if actor_step:
            opt_actor.step()
            with torch.no_grad():  # soft update: target <- (1 - tau) target + tau online
                for t, p in zip(target, online):
                    t.lerp_(p, cfg.tau)
    return iterations / (time.perf_counter() - t0), counts


def trainable(opt: torch.optim.Optimizer) -> tuple[int, int]:
    """Trainable parameters (count) and tensors an optimizer steps (those that need a gradient:
    the shipped optimizers also hold the modules' normalization buffers, which they skip)."""
    params = [p for g in opt.param_groups for p in g["params"] if p.requires_grad]
    return sum(p.numel() for p in params), len(params)


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--dataset", required=True)
    p.add_argument("--base-plan", required=True)
    p.add_argument("--iterations", type=int, default=200)
    p.add_argument("--batch-size", type=int, default=256)
    p.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    p.add_argument("--json", default="benchmarks/results/train_speed.json")
    args = p.parse_args()
    plan = SignalPlan.load(args.base_plan)
    rows, bound, params = {}, {}, {}
    configs = [(f"full (bounded,ba,src,tv), {t} thread(s)", ("bounded", "ba", "src", "tv"), t,
                PAPER) for t in args.threads]
    configs += [(f"bounded,ba,src, {args.threads[0]} thread(s)", ("bounded", "ba", "src"),
                 args.threads[0], PAPER),
                (f"plain, {args.threads[0]} thread(s)", (), args.threads[0], PAPER)]
    configs += [(f"pipeline (bounded,ba,src, exact, 2 critics, TD3 smoothing and delay), "
                 f"{t} thread(s)", tuple(STAGE2.components), t, PIPELINE)
                for t in args.threads]
    configs += [(f"pipeline without smoothing and delay, {args.threads[-1]} thread(s)",
                 tuple(STAGE2.components), args.threads[-1], PIPELINE_NO_TD3)]
    for name, comps, threads, extra in configs:
        with tempfile.TemporaryDirectory() as tmp:
            cfg = OfflineConfig(components=comps, iterations=args.iterations + WARMUP,
                                eval_every=10**9, batch_size=args.batch_size, **extra)
            trainer = OfflineTrainer(args.dataset, plan, cfg, tmp, torch_threads=threads)
            for _ in range(WARMUP):
                trainer.step()
            t0 = time.perf_counter()
            for _ in range(args.iterations):
                trainer.step()
            rows[name] = args.iterations / (time.perf_counter() - t0)
        print(f"{name:>26}: {rows[name]:.1f} gradient updates/s (batch {args.batch_size})",
              flush=True)
        if extra is not PIPELINE:
            continue
        # the bare-torch bound of the same updates, in the same minute
        bare, counts = bare_bound(trainer.spec, plan, cfg, len(trainer.replay),
                                  args.iterations, threads)
        bound[str(threads)] = {"shipped_updates_per_s": rows[name], "bare_updates_per_s": bare,
                               "ratio": bare / rows[name]}
        print(f"{'bare-torch bound, ' + str(threads) + ' thread(s)':>26}: {bare:.1f} gradient "
              f"updates/s; shipped/bare time per update {bare / rows[name]:.2f}", flush=True)
        if not params:
            (actor_n, actor_t), (critic_n, critic_t) = (trainable(trainer.opt_actor),
                                                        trainable(trainer.opt_critic))
            params = {"shipped": {"actor": actor_n, "critic": critic_n, "actor_tensors": actor_t,
                                  "critic_tensors": critic_t},
                      "bare": counts,
                      "equal": (actor_n, critic_n) == (counts["actor"], counts["critic"])}
            print(f"trainable parameters: shipped actors {actor_n} ({actor_t} tensors), critics "
                  f"{critic_n} ({critic_t} tensors); bare actors {counts['actor']} "
                  f"({counts['actor_tensors']} stacked tensors, "
                  f"{counts['actor_stored_with_padding']} stored with padding), critics "
                  f"{counts['critic']} ({counts['critic_tensors']} stacked tensors): "
                  f"{'equal' if params['equal'] else 'DIFFERENT'}", flush=True)
    facts = stamp()
    write_json(args.json, {**facts, "updates_per_s": rows, "batch_size": args.batch_size,
                           "load_average": facts["machine"]["load_average"],
                           "bare_torch_bound": {
                               "by_threads": bound, "parameters": params,
                               "ratio": "shipped seconds per update / bare seconds per update",
                               "data": "random tensors of the dataset's shapes"}}, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
