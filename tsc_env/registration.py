"""Registers every known scenario in PettingZoo's registry (``tsc/<Name>-v0``).

``import tsc_env`` runs :func:`register_all`, after which other code can create the env with
``pettingzoo.make("parallel", "tsc/Arterial5-v0")`` (or ``"aec"``), passing any
:class:`~tsc_env.env.CycleSignalEnv` keyword argument through ``make``. Synthetic grids are
registered for a few sizes (``tsc/SynthGrid2x2-v0`` ... ``tsc/SynthGrid6x6-v0``); any other
``grid:RxC[:key=value...]`` goes through ``make(..., scenario="grid:5x7")`` or ``parallel_env``.
"""

from __future__ import annotations

import pettingzoo

from tsc_env.scenarios import list_scenarios


def register_all() -> list[str]:
    """Register parallel and AEC entry points for each scenario; return the ids."""
    ids = []
    for sc in list_scenarios():
        if sc.env_id in pettingzoo.parallel_registry:
            ids.append(sc.env_id)
            continue
        kwargs = {"scenario": sc.name}
        pettingzoo.register("parallel", sc.env_id, entry_point="tsc_env.env:parallel_env",
                            kwargs=kwargs)
        pettingzoo.register("aec", sc.env_id, entry_point="tsc_env.env:env", kwargs=kwargs)
        ids.append(sc.env_id)
    return ids
