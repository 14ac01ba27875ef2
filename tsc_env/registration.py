"""Registers every known scenario in PettingZoo's registry (``tsc/<Name>-v0``), and the
single-intersection ones in Gymnasium's too.

``import tsc_env`` runs :func:`register_all`, after which other code can create the env with
``pettingzoo.make("parallel", "tsc/Arterial5-v0")`` (or ``"aec"``), passing any
:class:`~tsc_env.env.CycleSignalEnv` keyword argument through ``make``. Synthetic grids are
registered for a few sizes (``tsc/SynthGrid2x2-v0`` ... ``tsc/SynthGrid6x6-v0``); any other
``grid:RxC[:key=value...]`` goes through ``make(..., scenario="grid:5x7")`` or ``parallel_env``.

Scenarios with one controlled intersection are also Gymnasium envs
(:class:`~tsc_env.gym_env.SingleIntersectionEnv`): ``gymnasium.make("tsc/Cologne1-v0")``,
``"tsc/Ingolstadt1-v0"`` and ``"tsc/SynthGrid1x1-v0"`` (``grid:1x1``, registered for Gymnasium
only). Which scenarios have one intersection is decided from static facts
(:func:`static_agent_count`), so registering builds no network and needs no optional extra.
"""

from __future__ import annotations

import gymnasium
import pettingzoo

from tsc_env.scenarios import GridScenario, RescoScenario, Scenario, get_scenario, list_scenarios

GYM_ENTRY_POINT = "tsc_env.gym_env:SingleIntersectionEnv"

#: Controlled intersections of each RESCO map (what the env finds in sumo-rl's nets; checked by
#: tests/test_gym.py when sumo-rl is installed).
RESCO_AGENT_COUNTS: dict[str, int] = {
    "cologne1": 1, "cologne3": 3, "cologne8": 8, "ingolstadt1": 1, "ingolstadt7": 7,
    "ingolstadt21": 21, "grid4x4": 16, "arterial4x4": 16}

#: Single-intersection scenarios outside the known-scenario list, registered for Gymnasium only.
EXTRA_GYM_SCENARIOS = ("grid:1x1",)


def static_agent_count(sc: Scenario) -> int | None:
    """How many intersections the scenario controls, from static facts; ``None`` if unknown
    without reading its network (nothing is built or located).

    In order: an ``n_agents`` attribute, if a scenario has one; an explicit ``tls_ids``; a grid's
    ``rows * cols``; the RESCO table :data:`RESCO_AGENT_COUNTS`.
    """
    hint = getattr(sc, "n_agents", None)
    if isinstance(hint, int) and not isinstance(hint, bool):
        return hint
    if sc.tls_ids is not None:
        return len(sc.tls_ids)
    if isinstance(sc, GridScenario):
        return sc.rows * sc.cols
    if isinstance(sc, RescoScenario):
        return RESCO_AGENT_COUNTS.get(sc.name)
    return None


def _register_gym(sc: Scenario) -> bool:
    """Register ``sc`` with Gymnasium if it has one intersection; whether it is registered."""
    if static_agent_count(sc) != 1:
        return False
    if sc.env_id not in gymnasium.registry:
        gymnasium.register(id=sc.env_id, entry_point=GYM_ENTRY_POINT,
                           kwargs={"scenario": sc.name})
    return True


def register_all() -> list[str]:
    """Register parallel and AEC entry points for each scenario, and Gymnasium entry points for
    the single-intersection ones; return the PettingZoo ids (see :func:`gym_ids`)."""
    ids = []
    for sc in list_scenarios():
        _register_gym(sc)
        if sc.env_id in pettingzoo.parallel_registry:
            ids.append(sc.env_id)
            continue
        kwargs = {"scenario": sc.name}
        pettingzoo.register("parallel", sc.env_id, entry_point="tsc_env.env:parallel_env",
                            kwargs=kwargs)
        pettingzoo.register("aec", sc.env_id, entry_point="tsc_env.env:env", kwargs=kwargs)
        ids.append(sc.env_id)
    for name in EXTRA_GYM_SCENARIOS:
        _register_gym(get_scenario(name))
    return ids


def gym_ids() -> list[str]:
    """The ids this package registered with Gymnasium (single-intersection scenarios)."""
    return sorted(i for i, spec in gymnasium.registry.items()
                  if spec.entry_point == GYM_ENTRY_POINT)
