"""``bounded-pressure``: the base plan nudged each cycle by its greens' pressures.

A ten-line adaptive rule, the floor a learned controller around the same plan has to beat::

    greens_g = base_g + delta * tanh((p_g - mean_g p) / scale)

``p_g`` is green g's pressure (vehicles: sum over its movements of vehicles in - vehicles out,
the ``pressure`` observation), ``base`` the env's base plan, ``delta`` (seconds) bounds each
change and ``scale`` (vehicles) sets how much pressure difference saturates it. The env then
clips and projects the request like any action (in shared mode onto the shared cycle, so the
deviations end up zero-sum). Spec: ``bounded-pressure`` (around the scenario's current plan) or
``bounded-pressure:plan=PATH,delta=5,scale=5,cycle=auto`` (any of the keys; ``cycle`` is the
env's: ``auto`` shared where the plan's cycles agree, else own). ``cycle=own`` runs
the env's own-cycle mode: each request is kept within the green bounds but not projected, so each
intersection's cycle moves with its greens (the paper's bounded action without a zero-sum rule).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from tsc_env.controllers.registry import Controller
from tsc_env.plan import SignalPlan

DEFAULT_DELTA_S = 5.0
"""Largest change of a green per cycle (seconds)."""
DEFAULT_SCALE_VEH = 5.0
"""Pressure difference (vehicles) at which tanh reaches 0.76 of ``delta``."""


class BoundedPressurePolicy:
    """``base + delta tanh((p - mean p) / scale)`` per green (see the module docstring)."""

    def __init__(self, env, delta_s: float = DEFAULT_DELTA_S,
                 scale_veh: float = DEFAULT_SCALE_VEH):
        if not (np.isfinite(delta_s) and delta_s >= 0):
            raise ValueError(f"bounded-pressure: delta={delta_s!r}; expected seconds >= 0")
        if not (np.isfinite(scale_veh) and scale_veh > 0):
            raise ValueError(f"bounded-pressure: scale={scale_veh!r}; expected vehicles > 0")
        self.base = {p.tls_id: np.asarray(p.greens_s, float) for p in env.base_plan}
        self.delta_s, self.scale_veh = float(delta_s), float(scale_veh)

    def __call__(self, observations: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
        actions = {}
        for a, obs in observations.items():
            base = self.base[a]
            p = np.asarray(obs[:base.size], float)
            actions[a] = (base + self.delta_s * np.tanh((p - p.mean()) / self.scale_veh)
                          ).astype(np.float32)
        return actions


_KEYS = ("plan", "delta", "scale", "cycle")
_CYCLES = ("auto", "shared", "own")


def bounded_pressure_controller(arg: str | None) -> Controller:
    """The registry's factory for ``bounded-pressure[:plan=PATH,delta=S,scale=V,cycle=C]``."""
    opts: dict[str, str] = {}
    for item in (arg or "").split(","):
        if not item:
            continue
        key, sep, value = item.partition("=")
        if not sep or key not in _KEYS or not value:
            raise ValueError(f"controller 'bounded-pressure:{arg}': {item!r} is not KEY=VALUE "
                             f"with KEY one of {list(_KEYS)}")
        opts[key] = value
    try:
        delta, scale = (float(opts.get("delta", DEFAULT_DELTA_S)),
                        float(opts.get("scale", DEFAULT_SCALE_VEH)))
    except ValueError:
        raise ValueError(f"controller 'bounded-pressure:{arg}': delta and scale must be "
                         "numbers") from None
    path = opts.get("plan")
    cycle = opts.get("cycle", "auto")
    if cycle not in _CYCLES:
        raise ValueError(f"controller 'bounded-pressure:{arg}': cycle={cycle!r}; valid: "
                         f"{list(_CYCLES)}")

    def make_policy(env):
        return BoundedPressurePolicy(env, delta, scale)

    name = "bounded-pressure" + (f":{arg}" if arg else "")
    return Controller(name, make_policy=make_policy,
                      env_kwargs={"observation": "pressure", "cycle": cycle},
                      plan=(lambda sc: SignalPlan.load(path)) if path else None)


bounded_pressure_controller.usage = "bounded-pressure[:plan=PATH,delta=S,scale=V,cycle=C]"
