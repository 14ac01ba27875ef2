"""Episode metrics from SUMO's own outputs (tripinfo with unfinished trips, statistics).

The window is [begin, end]: vehicles that depart before ``begin`` (the warm-up) are excluded;
vehicles still driving at ``end`` are included with their values so far (SUMO's
``--tripinfo-output.write-unfinished``). Metrics:

- ``waiting_time_s``: mean ``waitingTime`` per vehicle (seconds halted, speed < 0.1 m/s).
- ``delay_s``: mean delay as RESCO defines it, ``timeLoss + departDelay`` per vehicle, and for
  vehicles that never entered by ``end`` (SUMO's ``--tripinfo-output.write-undeparted``) the time
  they waited to enter, ``end - depart``; averaged over inserted and undeparted vehicles.
- ``travel_time_s``: mean ``duration`` (for unfinished trips: time in the network so far).
- ``inserted`` / ``arrived``: vehicles departed in the window / of those, arrived by ``end``.
- ``undeparted``: vehicles due in the window still waiting to enter at ``end`` (the insertion
  backlog; they carry no ``waitingTime``, so compare plans on ``delay_s`` too when it is large).
- ``teleports``: SUMO's teleports over the whole run (a sign of gridlock).
- ``objective``: the paper's objective over the window, total waiting of the window's vehicles
  divided by the number of sampling steps (end - begin) / delta_s.

Emissions and fuel, from SUMO's emissions device (``--device.emissions.probability 1``, on for
every vehicle in the env's runs and the actuated baselines' runs): each tripinfo's
``<emissions>`` child, ``CO2_abs``, ``fuel_abs`` and ``NOx_abs``, all in mg in SUMO 1.28 (fuel in
mg since SUMO 1.14; ``--emissions.volumetric-fuel`` would give liters, which the env never sets),
over the same vehicles as ``waiting_time_s`` (the window's inserted vehicles; unfinished trips
with what they emitted so far; undeparted vehicles emitted nothing):

- ``co2_g``, ``fuel_g``, ``nox_g``: mean per vehicle, grams.
- ``co2_total_kg``, ``fuel_total_kg``, ``nox_total_kg``: the sum over those vehicles, kilograms.

A tripinfo in which some window vehicle has no ``<emissions>`` record (the device was off) gives
NaN for these six, never a silent 0.
"""

from __future__ import annotations

import math
import os
import xml.etree.ElementTree as ET
from dataclasses import asdict, dataclass, fields


@dataclass(frozen=True, eq=False)
class EpisodeMetrics:
    """One episode's metrics (module docstring). Two are equal (and hash alike) when every
    metric is, a NaN (not measured, e.g. the emissions of a run without SUMO's emissions
    device) equal to a NaN: the same run twice gives equal metrics."""

    waiting_time_s: float
    delay_s: float
    travel_time_s: float
    inserted: int
    arrived: int
    undeparted: int
    teleports: int
    objective: float
    co2_g: float = math.nan
    fuel_g: float = math.nan
    nox_g: float = math.nan
    co2_total_kg: float = math.nan
    fuel_total_kg: float = math.nan
    nox_total_kg: float = math.nan

    def to_dict(self) -> dict:
        return asdict(self)

    def _key(self) -> tuple:
        return tuple(None if isinstance(v, float) and math.isnan(v) else v
                     for v in (getattr(self, f.name) for f in fields(self)))

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, EpisodeMetrics):
            return NotImplemented
        return self._key() == other._key()

    def __hash__(self) -> int:
        return hash(self._key())


METRIC_NAMES = tuple(EpisodeMetrics.__dataclass_fields__)
"""Every metric, in order: the original eight, then the six emission metrics (appended)."""

EMISSION_METRICS = ("co2_g", "fuel_g", "nox_g", "co2_total_kg", "fuel_total_kg", "nox_total_kg")
"""The metrics from SUMO's emissions device (NaN when it was off)."""

_EMISSIONS = ("CO2_abs", "fuel_abs", "NOx_abs")
"""The tripinfo ``<emissions>`` attributes read (mg), in the order of the metrics."""


def _teleports(statistics_file: str | None) -> int:
    if not statistics_file or not os.path.exists(statistics_file):
        return 0
    for _, elem in ET.iterparse(statistics_file):
        if elem.tag == "teleports":
            return int(elem.get("total", 0))
    return 0


def episode_metrics(tripinfo_file: str | os.PathLike, begin_s: float, end_s: float,
                    delta_s: float = 5.0, statistics_file: str | None = None) -> EpisodeMetrics:
    """Read SUMO's tripinfo (and statistics) and summarize the window [begin_s, end_s]."""
    waiting = delay = travel = 0.0
    inserted = arrived = undeparted = 0
    emitted = [0.0, 0.0, 0.0]  # mg over the inserted vehicles: CO2, fuel, NOx
    with_emissions = 0
    for _, elem in ET.iterparse(os.fspath(tripinfo_file)):
        if elem.tag != "tripinfo":
            continue
        depart = float(elem.get("depart", -1))
        depart_delay = float(elem.get("departDelay", 0) or 0)
        if depart < 0:  # never entered by `end` (write-undeparted): departDelay = end - depart
            if end_s - depart_delay >= begin_s:
                undeparted += 1
                delay += depart_delay
        elif depart >= begin_s:
            inserted += 1
            waiting += float(elem.get("waitingTime", 0))
            delay += float(elem.get("timeLoss", 0)) + depart_delay
            travel += float(elem.get("duration", 0))
            if float(elem.get("arrival", -1)) >= 0:
                arrived += 1
            em = elem.find("emissions")
            if em is not None:
                with_emissions += 1
                for k, name in enumerate(_EMISSIONS):
                    emitted[k] += float(em.get(name, 0))
        elem.clear()
    n = max(inserted, 1)
    steps = (end_s - begin_s) / delta_s
    if with_emissions == inserted:
        co2, fuel, nox = emitted
    else:  # the device was off (for some vehicles): not measured
        co2 = fuel = nox = math.nan
    return EpisodeMetrics(
        waiting_time_s=waiting / n,
        delay_s=delay / max(inserted + undeparted, 1),
        travel_time_s=travel / n,
        inserted=inserted,
        arrived=arrived,
        undeparted=undeparted,
        teleports=_teleports(statistics_file),
        objective=waiting / steps if steps > 0 else math.nan,
        co2_g=co2 / 1e3 / n,
        fuel_g=fuel / 1e3 / n,
        nox_g=nox / 1e3 / n,
        co2_total_kg=co2 / 1e6,
        fuel_total_kg=fuel / 1e6,
        nox_total_kg=nox / 1e6,
    )
