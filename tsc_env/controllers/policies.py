"""Baseline policies for the env, and the controller registry that ``tsc bench`` uses.

A *policy* is ``policy(observations: dict) -> actions: dict`` (greens in seconds per agent) with
an optional ``reset()``; any framework plugs in. A *controller* says how to run one: the env
arguments it needs and how to build its policy from the env (``make_policy(env)``), or, for
controllers that SUMO runs itself (actuated), how to run an episode outside the env.

========================= ====================================================================
name                      what
========================= ====================================================================
``current``               today's fixed-time plan (the scenario's, projected onto the shared cycle)
``webster``               Webster's plan from a calibration run of the current plan (seed 0)
``max-pressure``          each cycle's splits follow the greens' pressures (cycle-based)
``actuated``              SUMO's actuated control (programs switched to ``actuated``)
``random``                uniform greens within the bounds (seeded)
``plan:PATH``             a fixed-time plan JSON (e.g. the NES result)
``policy:PATH``           a trained offline-MADDPG controller (``tsc train-offline``), run around
                          its base plan (needs the ``algos`` extra); an agent whose observation
                          is missing (camera outage, ``tsc bench --faults``) gets the base plan's
                          greens
``policy-nofallback:PATH`` the same controller without that fallback: a missing agent's actor acts
                          on the env's filled observation (robustness comparisons)
``module:callable``       third-party: ``callable(env) -> policy``
========================= ====================================================================
"""

from __future__ import annotations

import importlib
import os
import sys
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

import numpy as np

from tsc_env.plan import SignalPlan


class FixedTimePolicy:
    """Always the same greens: a fixed-time plan as a policy."""

    def __init__(self, plan: SignalPlan):
        self.greens = {p.tls_id: np.asarray(p.greens_s, np.float32) for p in plan}

    def __call__(self, observations: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
        return {a: self.greens[a] for a in observations}


class RandomPolicy:
    """Uniform greens within each agent's action space, from a seeded generator."""

    def __init__(self, env, seed: int = 0):
        self.spaces = {a: env.action_space(a) for a in env.possible_agents}
        self.seed = seed
        self.reset()

    def reset(self) -> None:
        self.rng = np.random.default_rng(self.seed)

    def __call__(self, observations: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
        return {a: self.rng.uniform(self.spaces[a].low, self.spaces[a].high).astype(np.float32)
                for a in observations}


class MaxPressurePolicy:
    """Cycle-based max-pressure: the green time above the minimums goes to the greens in
    proportion to their (positive) pressures; with no positive pressure, the base plan's splits.

    Reads the ``pressure`` observation (first ``n_j`` entries are the greens' pressures).
    """

    def __init__(self, env):
        self.cycle_s = env.cycle_s
        self.base = {p.tls_id: np.asarray(p.greens_s, float) for p in env.base_plan}
        self.lost = {p.tls_id: p.lost_time_s for p in env.base_plan}
        self.min = {a: env.specs[a].min_green_s.astype(float) for a in env.possible_agents}

    def __call__(self, observations: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
        actions = {}
        for a, obs in observations.items():
            n = len(self.base[a])
            pressure = np.maximum(np.asarray(obs[:n], float), 0.0)
            spare = self.cycle_s - self.lost[a] - self.min[a].sum()
            w = pressure / pressure.sum() if pressure.sum() > 0 else self.base[a] / self.base[
                a].sum()
            actions[a] = (self.min[a] + spare * w).astype(np.float32)
        return actions


@dataclass(frozen=True)
class Controller:
    """How ``tsc bench`` runs a controller."""

    name: str
    make_policy: Callable | None = None
    """``make_policy(env) -> policy``; without it the controller is its (fixed-time) plan."""
    env_kwargs: Mapping = field(default_factory=dict)
    plan: Callable | None = None
    """``plan(scenario) -> SignalPlan``: the env's base plan (and, without make_policy, the
    fixed-time plan itself)."""
    outside_env: Callable | None = None
    """For controllers SUMO runs itself: ``outside_env(scenario, seed) -> EpisodeMetrics``."""


def _webster_plan(scenario) -> SignalPlan:
    from tsc_env.controllers.webster import webster_for_scenario

    return webster_for_scenario(scenario, seed=0)


def _actuated(scenario, seed):
    from tsc_env.controllers.actuated import run_actuated

    return run_actuated(scenario, seed)


def get_controller(spec: str) -> Controller:
    """A controller by name, ``plan:PATH`` or ``module:callable`` (see the module table)."""
    if spec == "current":
        return Controller("current", plan=lambda sc: sc.current_plan())
    if spec == "webster":
        return Controller("webster", plan=_webster_plan)
    if spec == "max-pressure":
        return Controller("max-pressure", make_policy=MaxPressurePolicy,
                          env_kwargs={"observation": "pressure"})
    if spec == "actuated":
        return Controller("actuated", outside_env=_actuated)
    if spec == "random":
        return Controller("random", make_policy=RandomPolicy)
    if spec.startswith(("policy:", "policy-nofallback:")):
        kind, _, path = spec.partition(":")
        fallback = kind == "policy"

        def load(env, _path=path, _fallback=fallback):
            from tsc_algos.maddpg.policy import load_policy

            return load_policy(_path, fallback=_fallback)

        def base(sc, _path=path):
            from tsc_algos.maddpg.policy import load_policy

            return load_policy(_path).base_plan

        return Controller(spec, make_policy=load, plan=base)
    if spec.startswith("plan:"):
        path = spec[len("plan:"):]
        return Controller(spec, plan=lambda sc: SignalPlan.load(path))
    if ":" in spec:
        module, _, attr = spec.partition(":")
        if os.getcwd() not in sys.path:  # like `python -m`: modules of the working directory
            sys.path.append(os.getcwd())
        try:
            factory = getattr(importlib.import_module(module), attr)
        except (ImportError, AttributeError) as err:
            raise ValueError(f"controller {spec!r}: cannot load {attr!r} from module "
                             f"{module!r} ({err})") from None
        if not callable(factory):
            raise ValueError(f"controller {spec!r}: {attr!r} is not callable")
        return Controller(spec, make_policy=factory)
    raise ValueError(f"unknown controller {spec!r}; valid: current, webster, max-pressure, "
                     "actuated, random, plan:PATH, policy:PATH, policy-nofallback:PATH or "
                     "module:callable")


CONTROLLERS = ("current", "webster", "max-pressure", "actuated", "random")
