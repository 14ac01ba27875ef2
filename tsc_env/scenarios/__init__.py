"""Scenarios the package knows, by name. Each gets a PettingZoo id (``tsc/<Name>-v0``).

Besides the named ones, any ``grid:RxC[:key=value...]`` name is a synthetic grid
(:mod:`tsc_env.scenarios.grid`); a few sizes are listed and registered (``tsc/SynthGrid3x3-v0``).
"""

from __future__ import annotations

from tsc_env.scenarios.arterial5 import ARTERIAL5
from tsc_env.scenarios.base import BundledScenario, Scenario, ScenarioFiles, cache_dir
from tsc_env.scenarios.files import FileScenario, is_sumocfg_name, scenario_from_files
from tsc_env.scenarios.grid import GRID_PREFIX, GRID_SCENARIOS, GridScenario, grid_scenario
from tsc_env.scenarios.resco import RESCO_SCENARIOS, RescoScenario

SCENARIOS: dict[str, Scenario] = {s.name: s for s in (ARTERIAL5, *RESCO_SCENARIOS, *GRID_SCENARIOS)}


def get_scenario(name: str | Scenario) -> Scenario:
    """A scenario by name, ``grid:RxC[:key=value...]``, a ``.sumocfg`` path (with optional window
    keys, ``model.sumocfg:end=3600``), or the scenario."""
    if isinstance(name, Scenario):
        return name
    if name in SCENARIOS:
        return SCENARIOS[name]
    if str(name).startswith(GRID_PREFIX):
        return grid_scenario(str(name))
    if is_sumocfg_name(str(name)):
        return FileScenario.from_name(str(name))
    raise ValueError(f"unknown scenario {name!r}; known: {sorted(SCENARIOS)}, "
                     "grid:RxC[:key=value...] or a path to a .sumocfg[:begin=..,end=..,warmup=..]")


def list_scenarios() -> list[Scenario]:
    return list(SCENARIOS.values())


__all__ = ["SCENARIOS", "BundledScenario", "FileScenario", "GridScenario", "RescoScenario",
           "Scenario", "ScenarioFiles", "cache_dir", "get_scenario", "grid_scenario",
           "list_scenarios", "scenario_from_files"]
