"""Baseline policies for the env: fixed-time (one plan or a time-of-day schedule), random and
cycle-based max-pressure.

A *policy* is ``policy(observations: dict) -> actions: dict`` (greens in seconds per agent) with
an optional ``reset()``; any framework plugs in. How ``tsc bench`` runs each one (the env
arguments, the base plan) is its controller in :mod:`tsc_env.controllers.builtin`.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from tsc_env.plan import SignalPlan
from tsc_env.plan.schedule import PlanSchedule


class FixedTimePolicy:
    """Always the same greens: a fixed-time plan as a policy."""

    def __init__(self, plan: SignalPlan):
        self.greens = {p.tls_id: np.asarray(p.greens_s, np.float32) for p in plan}

    def __call__(self, observations: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
        return {a: self.greens[a] for a in observations}


class ScheduledPlanPolicy:
    """A time-of-day schedule as a policy: at each decision, the greens of the period in force
    at the env's time (:mod:`tsc_env.plan.schedule`; run it in ``cycle="own"`` mode with the
    schedule's first plan as base plan, :func:`schedule_env_kwargs`)."""

    def __init__(self, schedule: PlanSchedule, env):
        self.schedule = schedule
        self.env = env
        self._greens = [{p.tls_id: np.asarray(p.greens_s, np.float32) for p in period.plan}
                        for period in schedule.periods]

    def __call__(self, observations: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
        greens = self._greens[self.schedule.period_index(self.env.time_s)]
        return {a: greens[a] for a in observations}


def schedule_env_kwargs(schedule: PlanSchedule) -> dict:
    """The env arguments a schedule runs with: its first plan as base plan, own cycles (a
    period may change the cycle) and, as decision interval, the longest cycle of any period
    (every intersection starts at most one cycle per decision)."""
    return {"plan": schedule.first_plan, "cycle": "own",
            "decision_s": max(c for p in schedule.periods for c in p.plan.cycles_s.values())}


def write_schedule_additional(path, scenario, schedule: PlanSchedule):
    """``schedule``'s SUMO additional file (programs and ``<WAUT>``s) for ``scenario``, with
    the switch times of the env that runs it (:meth:`PlanSchedule.to_sumo_additional`)."""
    from tsc_env.env import CycleSignalEnv  # the env module imports this package's users

    env = CycleSignalEnv(scenario, **schedule_env_kwargs(schedule))
    try:
        sc = env.scenario
        return schedule.write_sumo_additional(path, env.decision_times_s, env.decision_s,
                                              sc.begin_s, sc.end_s)
    finally:
        env.close()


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

    Reads the ``pressure`` observation (first ``n_j`` entries are the greens' pressures). The
    cycle it fills is the shared cycle C, or in ``cycle="own"`` each intersection's base cycle.
    In own mode the env only clips and rounds each green, so that rounding would move the cycle
    by a second now and then (10.5 + 20.5 + 21 -> 53); the policy therefore gives whole greens
    there, projected onto the base cycle (sum kept, largest remainder). In shared mode it gives
    the float greens, which the env projects onto C itself (the same rounding).
    """

    def __init__(self, env):
        self.own = env.cycle_s is None
        self.programs = {p.tls_id: p for p in env.base_plan}
        self.cycle_s = {p.tls_id: env.cycle_s if env.cycle_s is not None else p.cycle_s
                        for p in env.base_plan}
        self.base = {p.tls_id: np.asarray(p.greens_s, float) for p in env.base_plan}
        self.lost = {p.tls_id: p.lost_time_s for p in env.base_plan}
        self.min = {a: env.specs[a].min_green_s.astype(float) for a in env.possible_agents}

    def __call__(self, observations: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
        actions = {}
        for a, obs in observations.items():
            n = len(self.base[a])
            pressure = np.maximum(np.asarray(obs[:n], float), 0.0)
            spare = self.cycle_s[a] - self.lost[a] - self.min[a].sum()
            w = pressure / pressure.sum() if pressure.sum() > 0 else self.base[a] / self.base[
                a].sum()
            greens = self.min[a] + spare * w
            if self.own:
                greens = self.programs[a].project(greens, self.cycle_s[a])
            actions[a] = greens.astype(np.float32)
        return actions
