"""Deploying a trained controller: a plain ``policy(observations) -> greens`` file.

``export_policy`` saves the actors (their weights, normalization and bounds), the base plan and the
dataset spec in one ``torch.save`` file of plain data (tensors, numbers, strings, lists and dicts);
``load_policy`` reads it with ``weights_only=True``, so a policy file from someone else cannot run
code when it is loaded, and rebuilds a callable without the training code. An agent whose
observation is missing (a camera outage: the observation is ``None``, contains NaN,
``missing[agent]`` is set, or its trailing missing flag is 1) gets the base plan's greens: the
paper's fixed-time fallback.

The missing flag: an env with a fault model (``CycleSignalEnv(faults=...)``, see
:mod:`tsc_env.faults`) appends one element to every observation (1.0 = missing, 0.0 = valid). An
observation one element longer than the agent's trained observation dim is read as carrying it:
the flag is stripped before the actor sees the observation. Any other length is refused.

``load_policy(path, fallback=False)`` builds the policy without the fallback (for robustness
comparisons): a missing agent's actor is fed the env's filled observation as it is (flag
stripped); an observation that is ``None`` or not finite is then an error.

"""

from __future__ import annotations

import io
import math
import os
import pickle
from collections.abc import Mapping
from pathlib import Path

import numpy as np
import torch

from tsc_algos.data.spec import DatasetSpec
from tsc_algos.maddpg.modules import Actors, BoundedActors, Normalizer, UnboundedActors
from tsc_env.controllers import Controller
from tsc_env.plan import SignalPlan
from tsc_env.util import atomic_write_bytes

FORMAT = "tsc-policy/1"


def export_policy(actors: Actors, base_plan: SignalPlan, spec: DatasetSpec,
                  path: str | os.PathLike, info: Mapping | None = None) -> Path:
    """Write ``actors`` with ``base_plan`` to ``path`` atomically (see the module docstring).

    Bounded actors with a learned shared-cycle change (``cycle_step_s > 0``) are written with
    the change rounded to whole seconds and ``base_plan`` projected onto that cycle: the plan
    the env runs them on (its shared cycle) and the fixed-time fallback."""
    kind = "bounded" if isinstance(actors, BoundedActors) else "unbounded"
    state = actors.state_dict()
    info = dict(info or {})
    cycle_step = float(getattr(actors, "cycle_step_s", 0.0) or 0.0)
    if cycle_step > 0:
        cycle = base_plan.shared_cycle_s
        if cycle is None:
            raise ValueError("a learned cycle change needs a base plan with one shared cycle; "
                             f"this one has {base_plan.cycles_s}")
        change = round(float(actors.cycle_change_s().detach()))
        x = min(max(change / cycle_step, -1 + 1e-6), 1 - 1e-6)
        state["cycle_shift"] = torch.full_like(state["cycle_shift"], math.atanh(x))
        base_plan = base_plan.project(cycle + change)
        info.update(cycle_change_s=change, cycle_s=cycle + change)
    payload = {"format": FORMAT, "kind": kind, "state_dict": state,
               "obs_dims": list(spec.obs_dims), "n_greens": list(spec.n_greens),
               "delta_s": getattr(actors, "delta_s", None),
               "projection": getattr(actors, "projection", None),
               "cycle_step_s": cycle_step,
               "base_plan": base_plan.to_json(),
               "spec": spec.to_dict(), "info": info}
    return _save_payload(payload, path)


def _save_payload(payload: dict, path: str | os.PathLike) -> Path:
    """``torch.save`` of a policy file's plain data, written atomically."""
    buf = io.BytesIO()
    torch.save(payload, buf)
    return atomic_write_bytes(path, buf.getvalue())


class DeployedPolicy:
    """The exported actors as ``policy(observations, missing=None) -> greens`` (seconds).

    ``fallback``: an agent whose observation is missing gets the base plan's greens (default);
    without it, its actor acts on the observation it is given. Around a base plan with mixed
    cycles, a zero-sum bounded actor's greens (``centered``, ``exact``) are returned in whole
    seconds on each intersection's base cycle (:meth:`on_base_cycle`), so they keep that cycle
    in the env's own-cycle mode.
    """

    def __init__(self, actors: Actors, base_plan: SignalPlan, agents: list[str], max_obs: int,
                 fallback: bool = True):
        if not isinstance(fallback, bool):
            raise ValueError(f"fallback={fallback!r}; expected True or False")
        self.actors = actors.eval()
        self.base_plan = base_plan
        self.agents = agents
        self.max_obs = max_obs
        self.obs_dims = [int(d) for d in actors.obs_dims]
        self.fallback = fallback
        # the env the greens are meant for: own cycles for the paper's free bounded action
        self.env_kwargs = dict(getattr(actors, "env_kwargs", {}))
        # zero-sum bounded actors promise the base plan's cycles; around a plan whose cycles
        # differ (run in the env's own-cycle mode) their greens are handed over on them
        self.keeps_cycle = (getattr(actors, "projection", None) in ("centered", "exact")
                            and base_plan.shared_cycle_s is None)

    def on_base_cycle(self, agent: str, greens: np.ndarray) -> np.ndarray:
        """``greens`` clipped to the base plan's bounds and projected onto the agent's base
        cycle, in whole seconds (largest remainder, keeping the sum).

        A shared-cycle env does this itself (so a plan with one cycle gets the actor's output
        as it is); the own-cycle mode, which runs a plan with mixed cycles, only rounds each
        green, and a rounding or a clip-back there would lengthen or shorten the cycle and
        shift the intersection's offset against the others from then on."""
        prog = self.base_plan[agent]
        x = np.clip(np.asarray(greens, float), prog.min_green_s, prog.max_green_s)
        return prog.project(x, prog.cycle_s).astype(np.float32)

    def _read(self, agent: str, o, told_missing: bool) -> tuple[np.ndarray | None, bool]:
        """The observation the actor would see (flag stripped) and whether it is missing."""
        if o is None:
            return None, True
        x = np.asarray(o, np.float32).reshape(-1)
        dim = self.obs_dims[self.agents.index(agent)]
        down = bool(told_missing)
        if x.size == dim + 1:
            flag = float(x[-1])
            if np.isfinite(flag) and flag not in (0.0, 1.0):
                raise ValueError(f"agent {agent!r}: trailing missing flag is {flag!r}; "
                                 "expected 0.0 (valid) or 1.0 (missing)")
            x, down = x[:-1], down or flag != 0.0  # 1.0, or NaN: not a valid reading
        elif x.size != dim:
            raise ValueError(f"agent {agent!r}: observation has {x.size} elements; the policy "
                             f"was trained on {dim} (or {dim + 1} with the missing flag)")
        return x, down or not np.all(np.isfinite(x))

    def __call__(self, observations: Mapping[str, np.ndarray],
                 missing: Mapping[str, bool] | None = None) -> dict[str, np.ndarray]:
        # an agent absent or down reads as the dataset's mean observation (0 once normalized):
        # what a neighbour's actor sees of it (its own greens are the base plan's, or absent)
        obs = self.actors.obs_norm.mean.clone()
        down = set()
        for j, a in enumerate(self.agents):
            if a not in observations:
                continue
            x, is_down = self._read(a, observations[a], (missing or {}).get(a, False))
            if is_down and self.fallback:
                down.add(a)
                continue
            if x is None or not np.all(np.isfinite(x)):
                what = "None" if x is None else "not finite"
                raise ValueError(f"agent {a!r}: observation is {what} and the policy has no "
                                 "fallback (load_policy(..., fallback=True) gives the base "
                                 "plan's greens instead)")
            obs[j, : x.size] = torch.as_tensor(x)
        out = {}
        with torch.no_grad():
            for j, a in enumerate(self.agents):
                if a not in observations:
                    continue
                if a in down:
                    out[a] = np.asarray(self.base_plan[a].greens_s, np.float32)
                else:
                    out[a] = np.asarray(self.agent_greens(obs, j), np.float32)
        return out

    def agent_greens(self, obs: torch.Tensor, j: int) -> np.ndarray:
        """Agent ``j``'s greens (seconds, [n_j]) from the padded observations ``obs`` [N, D]."""
        agent = self.agents[j]
        greens = self.actors.agent_action(obs, j)[:self.base_plan[agent].n_greens].numpy()
        return self.on_base_cycle(agent, greens) if self.keeps_cycle else greens

    def batch_greens(self, observations: torch.Tensor) -> torch.Tensor:
        """Every agent's greens [T, N, P] (seconds, float64) over padded observations
        [T, N, D], as the actors give them (:func:`mean_plan` averages them)."""
        with torch.no_grad():
            return self.actors(observations).double()


def load_policy(path: str | os.PathLike, fallback: bool = True) -> DeployedPolicy:
    """The exported policy at ``path``; ``fallback=False``: no fixed-time fallback (see the
    module docstring)."""
    return policy_from_payload(read_payload(path), fallback=fallback)


def read_payload(path: str | os.PathLike) -> dict:
    """The plain data of the policy file at ``path`` (``ValueError`` if it is not one)."""
    try:
        # weights_only: plain containers and tensors only; a file that would run code on load
        # (a pickled object with a custom reduce) is refused instead of executed
        data = torch.load(Path(path), weights_only=True)
    except pickle.UnpicklingError as err:
        raise ValueError(f"{path} is not a plain tsc policy file: it holds objects that loading "
                         f"would have to execute ({str(err).splitlines()[0]}); only files written "
                         "by export_policy (tensors, numbers, strings, lists, dicts) are "
                         "loaded") from None
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        fmt = data.get("format") if isinstance(data, dict) else type(data).__name__
        raise ValueError(f"{path} is not a tsc policy (format {fmt!r}; expected {FORMAT!r})")
    # what earlier versions could write and this one no longer runs (tsc at commit 1b72e47 does)
    inputs = data.get("actor_inputs") or []
    if (data.get("kind") not in ("bounded", "unbounded") or float(data.get("plan_step_s") or 0)
            or any(len(ins) > 1 for ins in inputs)):
        raise ValueError(f"{path}: a policy of a removed option (kind {data.get('kind')!r}, "
                         f"plan_step_s {data.get('plan_step_s')}, actor inputs {inputs}); "
                         "valid: a bounded or unbounded policy of the actors' own observations "
                         "without a plan step (docs/offline.md, What was tried)")
    return data


def policy_from_payload(data: Mapping, fallback: bool = True) -> DeployedPolicy:
    """The :class:`DeployedPolicy` of one exported policy's plain data (:func:`read_payload`)."""
    spec = DatasetSpec.from_dict(data["spec"])
    plan = SignalPlan.from_json(data["base_plan"])
    D, P, N = spec.max_obs, spec.max_greens, len(spec.agents)
    norm = Normalizer(torch.zeros(N, D), torch.ones(N, D))
    if data["kind"] == "bounded":
        actors = BoundedActors(data["obs_dims"], data["n_greens"], norm, torch.zeros(N, P),
                               data["delta_s"],
                               projection=data.get("projection") or "centered",
                               cycle_step_s=float(data.get("cycle_step_s") or 0.0))
    else:
        actors = UnboundedActors(data["obs_dims"], data["n_greens"], norm, torch.zeros(N, P),
                                 torch.zeros(N, P))
    actors.load_state_dict(data["state_dict"])
    return DeployedPolicy(actors, plan, list(spec.agents), D, fallback=fallback)


def mean_plan(policy: DeployedPolicy, observations: torch.Tensor) -> SignalPlan:
    """The fixed plan a controller amounts to: its actors' mean greens over ``observations``
    ([T, N, D], padded like a dataset's ``("agents", "observation")``: give it the training
    data's recorded states, never evaluation seeds'), clipped to each program's green bounds and
    projected onto its cycle in whole seconds (largest remainder); offsets and every other
    field are the base plan's.

    On arterial5 this plan kept the whole gain over the NES plan of the delta-10 controllers
    (docs/research/offline-log.md, "Longer training, the controller's own fixed plan") but
    not of every controller (the cycle-step controller: its mean plan is 4% above the NES
    plan): what an
    engineer who deploys fixed time would take from the offline stage, to be benched before.
    """
    obs = torch.as_tensor(observations, dtype=torch.float32)
    n_agents = len(policy.agents)
    if obs.dim() != 3 or obs.shape[1] != n_agents or obs.shape[2] != policy.max_obs \
            or obs.shape[0] == 0:
        raise ValueError(f"observations of shape {tuple(obs.shape)}; expected [T > 0, "
                         f"{n_agents}, {policy.max_obs}] (states, agents, padded features)")
    greens = policy.batch_greens(obs).mean(0).numpy()                     # [N, P] seconds
    plan = policy.base_plan
    return plan.with_greens({a: policy.on_base_cycle(a, greens[j, :plan[a].n_greens])
                             for j, a in enumerate(policy.agents)})


def _policy_controller(kind: str, path: str | None, fallback: bool) -> Controller:
    if not path:
        raise ValueError(f"controller {kind!r} needs a policy file: {kind}:PATH")

    def make_policy(env, _path=path):
        return load_policy(_path, fallback=fallback)

    def base_plan(scenario, _path=path):
        return load_policy(_path).base_plan

    # the env the policy's greens are meant for (own cycles for the free bounded action); a
    # missing file is reported when the policy is built, as for every controller
    env_kwargs = load_policy(path).env_kwargs if Path(path).is_file() else {}
    return Controller(f"{kind}:{path}", make_policy=make_policy, plan=base_plan,
                      env_kwargs=env_kwargs)


def policy_controller(path: str | None) -> Controller:
    """``policy:PATH`` for ``tsc bench`` (entry point of the group ``tsc.controllers``): the
    trained controller, run around its base plan; an agent whose observation is missing gets
    the base plan's greens."""
    return _policy_controller("policy", path, fallback=True)


def policy_nofallback_controller(path: str | None) -> Controller:
    """``policy-nofallback:PATH``: the same controller without the fixed-time fallback (a
    missing agent's actor acts on the env's filled observation; robustness comparisons)."""
    return _policy_controller("policy-nofallback", path, fallback=False)


policy_controller.usage = "policy:PATH"
policy_nofallback_controller.usage = "policy-nofallback:PATH"
