"""Scenarios from files: a user's own model (``.sumocfg``, or net and route files with a window).

``FileScenario.from_sumocfg(path)`` reads the net, route and additional files and the time window
(``begin``/``end``) from a SUMO configuration; every argument can be overridden. The files are used
as they are (nothing is copied or rebuilt).

Wherever a scenario is named (the CLI's ``--scenario``, ``get_scenario``), the window can be set
after the path, like a grid's keys: ``model.sumocfg:begin=0,end=3600,warmup=300`` (keys separated
by ``,`` or ``:``, each at most once, whole seconds):

========== =============================================================================
key        meaning
========== =============================================================================
begin      the simulation's start, s (default: the file's ``<begin>``, else 0)
end        the episode's end, s (default: the file's ``<end>``; required if it has none)
warmup     seconds simulated under the net's own programs after ``begin`` before decisions
           start; vehicles departing then are not counted (default 0)
========== =============================================================================

So ``end=3600`` replaces a file's ``<end value="260000"/>`` without editing the file.

Hostile or broken inputs are refused with a ``ValueError`` (``FileNotFoundError`` for a missing
file) that names the file and the field: a configuration that is not XML or not a SUMO
configuration, a ``<begin>``/``<end>`` that is not a whole, finite, non-negative number of
seconds, more than one ``<net-file>``, a net file that is not a readable SUMO net or has no
signalized intersection. What only SUMO can judge (a route over edges that do not connect) is a
:class:`~tsc_env.simulation.SumoError` when the episode reaches it.
"""

from __future__ import annotations

import math
import os
import re
import xml.etree.ElementTree as ET
import xml.sax
from dataclasses import dataclass
from pathlib import Path

from tsc_env.plan import PlanError, SignalPlan
from tsc_env.scenarios.base import Scenario, ScenarioFiles, parse_key_values

SUMOCFG_KEYS: dict[str, str] = {
    "begin": "the simulation's start, s",
    "end": "the episode's end, s",
    "warmup": "seconds under the net's own programs before decisions start",
}
"""The window keys a ``.sumocfg`` name may carry (``model.sumocfg:begin=0,end=3600``)."""

_SUMOCFG_FORMAT = ("path.sumocfg[:key=value,...] with keys " + ", ".join(SUMOCFG_KEYS)
                   + " in whole seconds >= 0")
_SUMOCFG_NAME = re.compile(r"(?P<path>.+?\.sumocfg)(?::(?P<options>.*))?", re.DOTALL)


def is_sumocfg_name(name: str) -> bool:
    """Whether ``name`` names a ``.sumocfg`` file, with or without window keys."""
    return _SUMOCFG_NAME.fullmatch(str(name)) is not None


def _whole_seconds(key: str, raw: str) -> int:
    """A window key's value: whole, finite seconds >= 0, else ``ValueError`` naming it."""
    try:
        value = float(raw)
    except ValueError:
        raise ValueError(f"{key}={raw!r} is not a number of seconds") from None
    if not (math.isfinite(value) and value.is_integer() and value >= 0):
        raise ValueError(f"{key}={raw} is not a whole number of seconds in [0, inf) (the env "
                         "steps SUMO by 1 s)")
    return int(value)


def parse_sumocfg_name(name: str) -> tuple[str, dict[str, int]]:
    """``path.sumocfg[:key=value,...]`` -> (the path, ``{key: seconds}``); a ValueError that
    names the option and what is valid otherwise (as a grid name's keys)."""
    m = _SUMOCFG_NAME.fullmatch(str(name))
    if m is None:
        raise ValueError(f"bad scenario name {name!r}: not a .sumocfg path; valid: "
                         f"{_SUMOCFG_FORMAT}")
    options = m.group("options")
    out = parse_key_values(
        [] if options is None else re.split(r"[,:]", options),
        dict.fromkeys(SUMOCFG_KEYS, _whole_seconds),
        lambda what: ValueError(f"bad window option of {Path(m.group('path')).name}: {what}; "
                                f"valid: {_SUMOCFG_FORMAT}"))
    return m.group("path"), out


def _root_tag(path: str) -> str:
    """The root element's tag of an XML file, reading only its beginning."""
    try:
        for _, elem in ET.iterparse(path, events=("start",)):
            return elem.tag
    except ET.ParseError as err:
        raise ValueError(f"{path} is not readable XML: {err}") from None
    raise ValueError(f"{path} is empty")


def _seconds(text: str, tag: str, where: Path) -> int:
    """A ``<begin>``/``<end>`` value as whole seconds, or a ValueError naming the field."""
    try:
        value = float(text)
    except ValueError:
        raise ValueError(f"{where}: <{tag}> value {text!r} is not a number of seconds") from None
    if not math.isfinite(value) or not value.is_integer() or value < 0:
        raise ValueError(f"{where}: <{tag}> value {text!r} must be a whole, finite, "
                         "non-negative number of seconds (the env steps SUMO by 1 s)")
    return int(value)


@dataclass(frozen=True)
class FileScenario(Scenario):
    """A scenario over existing SUMO files."""

    net_file: str = ""
    route_files: tuple[str, ...] = ()
    additional_files: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        super().__post_init__()
        for f in (self.net_file, *self.route_files, *self.additional_files):
            if not f or not os.path.isfile(f):
                raise FileNotFoundError(f"scenario {self.name!r}: SUMO file not found (or not a "
                                        f"file): {f!r}")
        try:
            tag = _root_tag(self.net_file)
        except ValueError as err:
            raise ValueError(f"scenario {self.name!r}: net file: {err}") from None
        if tag != "net":
            raise ValueError(f"scenario {self.name!r}: net file {self.net_file} is not a SUMO "
                             f"net (its root element is <{tag}>, expected <net>)")

    def files(self) -> ScenarioFiles:
        return ScenarioFiles(self.net_file, self.route_files, self.additional_files)

    def current_plan(self) -> SignalPlan:
        """The net's static programs; a net that cannot be read or has no signal is refused."""
        try:
            return super().current_plan()
        except (xml.sax.SAXException, ET.ParseError) as err:
            raise ValueError(f"scenario {self.name!r}: net file {self.net_file} is not a "
                             f"readable SUMO net: {err}") from None
        except PlanError as err:
            if "at least one intersection" in str(err):
                raise PlanError(f"scenario {self.name!r}: net file {self.net_file} has no "
                                "signalized intersection (no traffic light with a program)"
                                ) from None
            raise PlanError(f"scenario {self.name!r}: {err}") from None

    @classmethod
    def from_name(cls, name: str) -> FileScenario:
        """The scenario of ``path.sumocfg[:begin=..,end=..,warmup=..]`` (see the module)."""
        path, window = parse_sumocfg_name(name)
        return cls.from_sumocfg(path, begin_s=window.get("begin"), end_s=window.get("end"),
                                warmup_s=window.get("warmup", 0))

    @classmethod
    def from_sumocfg(cls, path: str | os.PathLike, *, name: str | None = None,
                     begin_s: int | None = None, end_s: int | None = None, warmup_s: int = 0,
                     env_id: str | None = None, description: str = "",
                     **kwargs) -> FileScenario:
        """Read ``<input>`` files and ``<time>`` window from a ``.sumocfg``."""
        path = Path(path)
        if not path.exists():
            raise FileNotFoundError(f"sumocfg not found: {path}")
        if not path.is_file():
            raise ValueError(f"{path} is not a file (expected a .sumocfg)")
        try:
            root = ET.parse(path).getroot()
        except ET.ParseError as err:
            raise ValueError(f"{path} is not a readable SUMO configuration: {err}") from None
        if root.tag not in ("configuration", "sumoConfiguration"):
            raise ValueError(f"{path} is not a SUMO configuration (root element <{root.tag}>, "
                             "expected <configuration>)")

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
        if len(net) > 1:
            raise ValueError(f"{path}: <net-file> names {len(net)} files; SUMO runs one net")
        begin = begin_s if begin_s is not None else _seconds(value("begin") or "0", "begin", path)
        end = end_s if end_s is not None else (
            _seconds(value("end"), "end", path) if value("end") else None)
        if end is None:
            raise ValueError(f"{path}: no <end> time; pass end_s (or name the scenario "
                             f"{path}:end=SECONDS)")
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
