"""Scenarios the package knows, by name. Each gets a PettingZoo id (``tsc/<Name>-v0``)."""

from __future__ import annotations

from tsc_env.scenarios.arterial5 import ARTERIAL5
from tsc_env.scenarios.base import BundledScenario, Scenario, ScenarioFiles, cache_dir

SCENARIOS: dict[str, Scenario] = {s.name: s for s in (ARTERIAL5,)}


def get_scenario(name: str | Scenario) -> Scenario:
    """A scenario by name (or the scenario itself)."""
    if isinstance(name, Scenario):
        return name
    try:
        return SCENARIOS[name]
    except KeyError:
        raise ValueError(f"unknown scenario {name!r}; known: {sorted(SCENARIOS)}") from None


def list_scenarios() -> list[Scenario]:
    return list(SCENARIOS.values())


__all__ = ["SCENARIOS", "BundledScenario", "Scenario", "ScenarioFiles", "cache_dir",
           "get_scenario", "list_scenarios"]
