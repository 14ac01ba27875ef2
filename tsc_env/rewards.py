"""Waiting-time rewards, the paper's objective (eq. obj), local and global.

Waiting accrued in a sampling step = the vehicle-seconds spent halted (speed < 0.1 m/s, SUMO's
halting test, counted every simulated second) during it. Per cycle of length C seconds with
sampling step delta_s there are ell(a) = C / delta_s sampling steps, and

    r = - (sum of the cycle's sampling-step waiting) / ell(a)

i.e. minus the mean waiting per sampling step. The *local* reward r_j sums over the lanes entering
intersection j, the *global* reward r_g over every lane of the network (internal lanes included).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping

RewardFn = Callable[[str, float, float, Mapping], float]
"""A custom reward: ``f(agent, reward_local, reward_global, info) -> float``."""

REWARDS = ("global", "local")


def cycle_reward(waiting_vehicle_s: float, cycle_s: float, delta_s: float) -> float:
    """-(total waiting in the cycle) / ell(a), with ell(a) = cycle_s / delta_s."""
    return -float(waiting_vehicle_s) * float(delta_s) / float(cycle_s)


def resolve_reward(reward: str | RewardFn) -> RewardFn:
    """The env's ``reward`` argument as a function of (agent, local, global, info)."""
    if reward == "global":
        return lambda agent, local, glob, info: glob
    if reward == "local":
        return lambda agent, local, glob, info: local
    if callable(reward):
        return reward
    raise ValueError(f"reward={reward!r}; valid: {list(REWARDS)} or a callable "
                     "f(agent, reward_local, reward_global, info) -> float")
