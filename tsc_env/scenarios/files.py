"""Scenarios from files: a user's own model (``.sumocfg``, or net and route files with a window).

``FileScenario.from_sumocfg(path)`` reads the net, route and additional files and the time window
(``begin``/``end``) from a SUMO configuration; every argument can be overridden. The files are used
as they are (nothing is copied or rebuilt).
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

from tsc_env.scenarios.base import Scenario, ScenarioFiles


@dataclass(frozen=True)
class FileScenario(Scenario):
    """A scenario over existing SUMO files."""

    net_file: str = ""
    route_files: tuple[str, ...] = ()
    additional_files: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        super().__post_init__()
        for f in (self.net_file, *self.route_files, *self.additional_files):
            if not f or not os.path.exists(f):
                raise FileNotFoundError(f"scenario {self.name!r}: SUMO file not found: {f!r}")

    def files(self) -> ScenarioFiles:
        return ScenarioFiles(self.net_file, self.route_files, self.additional_files)

    @classmethod
    def from_sumocfg(cls, path: str | os.PathLike, *, name: str | None = None,
                     begin_s: int | None = None, end_s: int | None = None, warmup_s: int = 0,
                     env_id: str | None = None, description: str = "",
                     **kwargs) -> FileScenario:
        """Read ``<input>`` files and ``<time>`` window from a ``.sumocfg``."""
        path = Path(path)
        if not path.exists():
            raise FileNotFoundError(f"sumocfg not found: {path}")
        try:
            root = ET.parse(path).getroot()
        except ET.ParseError as err:
            raise ValueError(f"{path} is not a readable SUMO configuration: {err}") from None

        def value(tag: str) -> str | None:
            el = root.find(f".//{tag}")
            return el.get("value") if el is not None else None

        def files(tag: str) -> tuple[str, ...]:
            v = value(tag)
            return tuple(str((path.parent / f.strip()).resolve())
                         for f in (v or "").split(",") if f.strip())

        net = files("net-file")
        if not net:
            raise ValueError(f"{path}: no <net-file> in <input>")
        begin = begin_s if begin_s is not None else int(float(value("begin") or 0))
        end = end_s if end_s is not None else (int(float(value("end"))) if value("end") else None)
        if end is None:
            raise ValueError(f"{path}: no <end> time; pass end_s")
        name = name or path.stem
        return cls(name=name, env_id=env_id or f"tsc/{name}-v0",
                   description=description or f"user model {path.name}",
                   begin_s=begin + warmup_s, end_s=end, warmup_s=warmup_s, net_file=net[0],
                   route_files=files("route-files"), additional_files=files("additional-files"),
                   **kwargs)


def scenario_from_files(name: str, net_file: str, route_files: tuple[str, ...] | list[str],
                        begin_s: int, end_s: int, warmup_s: int = 0, **kwargs) -> FileScenario:
    """A scenario from a net, route files and a window (simulation seconds)."""
    return FileScenario(name=name, env_id=kwargs.pop("env_id", f"tsc/{name}-v0"),
                        description=kwargs.pop("description", f"user model {name}"),
                        begin_s=begin_s, end_s=end_s, warmup_s=warmup_s,
                        net_file=str(Path(net_file).resolve()),
                        route_files=tuple(str(Path(r).resolve()) for r in route_files), **kwargs)
