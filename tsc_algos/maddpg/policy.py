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

Ensembles (:func:`export_ensemble`, ``tsc ensemble``): one file with the payloads of several
exported policies trained for the same intersections (other training seeds, say), read by
``load_policy`` like a single policy (:class:`EnsemblePolicy`), so ``tsc bench policy:ENS.pt``
runs it. Each agent runs the members' mean greens, clipped to the plan's bounds and projected
onto its cycle in whole seconds (what the env runs as it is). Members with a learned
shared-cycle change may end on different cycles: the ensemble runs on their median cycle (the
lower median for an even count), whose member's base plan is its plan and its fixed-time
fallback. Offline training ends at another controller for every seed of the initialization and
minibatches (each member's critics extrapolate differently where the data are thin); the mean
keeps what they agree on. Averaging the *weights* of one run's checkpoints is another thing
(``benchmarks/average_checkpoints.py``). What it gains on arterial5: docs/offline.md,
"Ensembles of training seeds".
"""

from __future__ import annotations

import io
import math
import os
import pickle
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
import torch

from tsc_algos.data.spec import DatasetSpec
from tsc_algos.maddpg.modules import Actors, BoundedActors, Normalizer, UnboundedActors
from tsc_env.controllers import Controller
from tsc_env.plan import SignalPlan
from tsc_env.util import atomic_write_bytes

FORMAT = "tsc-policy/1"
ENSEMBLE_KIND = "ensemble"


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
               "plan_step_s": getattr(actors, "plan_step_s", 0.0),
               "cycle_step_s": cycle_step,
               "actor_inputs": actors.inputs,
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
    """The exported policy at ``path`` (one policy, or an ensemble of them:
    :func:`export_ensemble`); ``fallback=False``: no fixed-time fallback (see the
    module docstring)."""
    data = read_payload(path)
    if data["kind"] == ENSEMBLE_KIND:
        return ensemble_from_payload(data, fallback=fallback)
    return policy_from_payload(data, fallback=fallback)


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
                               plan_step_s=float(data.get("plan_step_s") or 0.0),
                               cycle_step_s=float(data.get("cycle_step_s") or 0.0),
                               inputs=data.get("actor_inputs"))
    else:
        actors = UnboundedActors(data["obs_dims"], data["n_greens"], norm, torch.zeros(N, P),
                                 torch.zeros(N, P), inputs=data.get("actor_inputs"))
    actors.load_state_dict(data["state_dict"])
    return DeployedPolicy(actors, plan, list(spec.agents), D, fallback=fallback)


# -- ensembles ----------------------------------------------------------------------------
def _median_member(cycles: Sequence[float | None]) -> int:
    """Index of a member with the median cycle (the lower median for an even count; members
    with equal cycles have the same plan); members without one shared cycle count as 0."""
    order = sorted(range(len(cycles)), key=lambda i: (cycles[i] or 0.0, i))
    return order[(len(order) - 1) // 2]


def export_ensemble(member_paths: Sequence[str | os.PathLike], path: str | os.PathLike,
                    info: Mapping | None = None) -> Path:
    """Write the ensemble of the exported policies at ``member_paths`` to ``path`` atomically.

    Refused (``ValueError``) with fewer than two members, a member that is itself an ensemble,
    or members trained for other intersections or observations than the first's."""
    paths = [Path(p) for p in member_paths]
    if len(paths) < 2:
        raise ValueError(f"an ensemble needs at least 2 member policies; got {len(paths)}")
    payloads = [read_payload(p) for p in paths]
    first = payloads[0]
    for p, data in zip(paths, payloads):
        if data["kind"] == ENSEMBLE_KIND:
            raise ValueError(f"{p} is an ensemble already; give its members instead")
        for key in ("obs_dims", "n_greens"):
            if data[key] != first[key]:
                raise ValueError(f"{p}: {key} {data[key]} differ from {paths[0]}'s "
                                 f"{first[key]}: members must be trained for the same "
                                 "intersections")
        if data.get("projection") == "free":
            raise ValueError(f"{p}: a policy of the free bounded action (each intersection on "
                             "its own cycle) cannot join an ensemble, which runs the mean "
                             "greens on the plan's cycles; valid members: the exact, centered "
                             "or unbounded forms")
        if data["spec"]["agents"] != first["spec"]["agents"]:
            raise ValueError(f"{p}: agents {data['spec']['agents']} differ from {paths[0]}'s "
                             f"{first['spec']['agents']}")
    cycles = [SignalPlan.from_json(d["base_plan"]).shared_cycle_s for d in payloads]
    chosen = _median_member(cycles)
    payload = {"format": FORMAT, "kind": ENSEMBLE_KIND, "members": payloads,
               "base_plan": payloads[chosen]["base_plan"], "spec": first["spec"],
               "info": {**dict(info or {}), "members": [str(p) for p in paths],
                        "member_cycles_s": cycles, "cycle_member": chosen}}
    return _save_payload(payload, path)


class EnsemblePolicy(DeployedPolicy):
    """``policy(observations, missing=None) -> greens``: the members' mean greens on the
    ensemble's base plan (module docstring). ``fallback`` as :class:`DeployedPolicy`'s."""

    def __init__(self, members: Sequence[DeployedPolicy], base_plan: SignalPlan,
                 fallback: bool = True):
        first = members[0]
        super().__init__(first.actors, base_plan, first.agents, first.max_obs, fallback)
        self.members = list(members)

    def agent_greens(self, obs: torch.Tensor, j: int) -> np.ndarray:
        """The mean of the members' greens of agent ``j`` on the ensemble's plan."""
        agent = self.agents[j]
        n = self.base_plan[agent].n_greens
        greens = np.mean([m.actors.agent_action(obs, j)[:n].double().numpy()
                          for m in self.members], axis=0)
        return self.on_base_cycle(agent, greens)

    def batch_greens(self, observations: torch.Tensor) -> torch.Tensor:
        """The members' mean greens [T, N, P] over padded observations [T, N, D] (before the
        projection onto the ensemble's cycle: :func:`~tsc_algos.maddpg.mean_plan` applies it to
        the mean)."""
        with torch.no_grad():
            return torch.stack([m.actors(observations).double() for m in self.members]).mean(0)


def ensemble_from_payload(data: Mapping, fallback: bool = True) -> EnsemblePolicy:
    """The :class:`EnsemblePolicy` of a payload written by :func:`export_ensemble`."""
    members = [policy_from_payload(m, fallback=False) for m in data["members"]]
    return EnsemblePolicy(members, SignalPlan.from_json(data["base_plan"]), fallback=fallback)


def mean_plan(policy: DeployedPolicy, observations: torch.Tensor) -> SignalPlan:
    """The fixed plan a controller amounts to: its actors' mean greens over ``observations``
    ([T, N, D], padded like a dataset's ``("agents", "observation")``: give it the training
    data's recorded states, never evaluation seeds'), clipped to each program's green bounds and
    projected onto its cycle in whole seconds (largest remainder); offsets and every other
    field are the base plan's.

    On arterial5 this plan kept the whole gain over the NES plan of the delta-10 controllers
    (docs/offline.md, "the controller's own fixed plan") but not of every controller (the
    cycle-step controller of ``make demo``: its mean plan is 4% above the NES plan): what an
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
