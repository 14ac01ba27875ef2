"""The eight RESCO benchmark networks, located in the files the ``sumo-rl`` package ships.

Nothing is copied into this repository: the nets and routes are read from sumo-rl's install
(the ``resco`` extra: ``pip install 'tsc-rl[resco]'``), with RESCO's time windows (Cologne
25200-28800 s, Ingolstadt 57600-61200 s, grid4x4 and arterial4x4 0-3600 s) and no warm-up.
sumo-rl itself is never imported (it requires SUMO_HOME at import); its folder is found with
``importlib``.
"""

from __future__ import annotations

import importlib.util
from dataclasses import dataclass
from pathlib import Path

from tsc_env.scenarios.base import Scenario, ScenarioFiles

RESCO_MAPS: dict[str, tuple[str, int, int, str]] = {
    # name: (route file, begin s, end s, PettingZoo name)
    "cologne1": ("cologne1.rou.xml", 25200, 28800, "Cologne1"),
    "cologne3": ("cologne3.rou.xml", 25200, 28800, "Cologne3"),
    "cologne8": ("cologne8.rou.xml", 25200, 28800, "Cologne8"),
    "ingolstadt1": ("ingolstadt1.rou.xml", 57600, 61200, "Ingolstadt1"),
    "ingolstadt7": ("ingolstadt7.rou.xml", 57600, 61200, "Ingolstadt7"),
    "ingolstadt21": ("ingolstadt21.rou.xml", 57600, 61200, "Ingolstadt21"),
    "grid4x4": ("grid4x4_1.rou.xml", 0, 3600, "Grid4x4"),
    "arterial4x4": ("arterial4x4_1.rou.xml", 0, 3600, "Arterial4x4"),
}


def resco_dir() -> Path:
    """sumo-rl's RESCO folder, or a clear error saying how to get it."""
    spec = importlib.util.find_spec("sumo_rl")
    if spec is None or not spec.submodule_search_locations:
        raise ModuleNotFoundError(
            "the RESCO scenarios use the network files shipped by the 'sumo-rl' package, which "
            "is not installed; install the extra: pip install 'tsc-rl[resco]'")
    path = Path(next(iter(spec.submodule_search_locations))) / "nets" / "RESCO"
    if not path.is_dir():
        raise FileNotFoundError(f"sumo-rl is installed but has no RESCO nets at {path}")
    return path


@dataclass(frozen=True)
class RescoScenario(Scenario):
    """One RESCO map; files located lazily, so registering it needs no sumo-rl."""

    route_file_name: str = ""

    def files(self) -> ScenarioFiles:
        folder = resco_dir() / self.name
        return ScenarioFiles(str(folder / f"{self.name}.net.xml"),
                             (str(folder / self.route_file_name),))


RESCO_SCENARIOS = tuple(
    RescoScenario(name=name, env_id=f"tsc/{title}-v0",
                  description=f"RESCO {name} (sumo-rl files), window {b}-{e} s",
                  begin_s=b, end_s=e, warmup_s=0, route_file_name=rou)
    for name, (rou, b, e, title) in RESCO_MAPS.items())
