"""Observation functions: what each agent sees of its own intersection at a cycle boundary.

The framework is state-agnostic (paper, section "Proposed Method"): pick a named function or pass
your own. Every function sees only one agent's :class:`Reading` (its own incoming lanes, its own
last greens), so observations stay decentralized.

Named functions:

=========== ======================================================================= ===========
name        per agent vector (in order)                                               size
=========== ======================================================================= ===========
``default`` per incoming lane: queue (halting vehicles), vehicles, mean speed / speed  4 L + n + 1
            limit, mean accumulated waiting (s); then last greens / C; then time
            fraction of the episode
``queue``   per incoming lane: queue; then last greens / C; then time fraction         L + n + 1
``pressure`` per green: sum over its movements of vehicles in - vehicles out; then      2 n + 1
            last greens / C; then time fraction (max-pressure control reads it)
=========== ======================================================================= ===========

A custom observation is any callable ``f(reading, spec) -> np.ndarray``; its space is a ``Box``
of unbounded floats whose shape comes from calling it once on an empty reading. For exact bounds,
subclass :class:`ObservationFunction` and implement :meth:`~ObservationFunction.space`.

The env asks for every agent's observation at once (:meth:`ObservationFunction.observe_batch`,
from a :class:`ReadingBatch`: each lane quantity of all agents in one array). By default that is
one ``f(reading, spec)`` call per agent; ``default`` and ``queue`` compute it in one numpy pass
over all lanes instead, with the same float32 operations, so the values are the same bit for bit.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from gymnasium import spaces

MAX_SPEED_RATIO = 3.0
"""Upper bound of the normalized mean speed (vehicles may exceed the limit by their speedFactor)."""


@dataclass(frozen=True)
class AgentSpec:
    """Static facts of one agent's intersection."""

    tls_id: str
    incoming_lanes: tuple[str, ...]
    lane_speed_mps: np.ndarray
    n_greens: int
    min_green_s: np.ndarray
    max_green_s: np.ndarray
    outgoing_lanes: tuple[str, ...] = ()
    green_links: tuple[tuple[tuple[int, int], ...], ...] = ()
    """Per green, the (incoming lane index, outgoing lane index) of each movement it serves."""


@dataclass
class Reading:
    """One agent's measurements at one instant (arrays are per incoming lane).

    Attributes:
        queue: halting vehicles (speed < 0.1 m/s).
        vehicles: vehicles on the lane.
        mean_speed_mps: SUMO's mean speed (the speed limit on an empty lane).
        waiting_s: sum of the vehicles' current waiting times, seconds.
        last_greens_s: the greens of the cycle that just ended (the base plan before the first).
        cycle_s: the cycle length the greens belong to.
        time_fraction: (t - begin) / (end - begin), in [0, 1].
        missing: the agent's camera is down and the camera data is a fill (set by
            :class:`tsc_env.sensors.Sensors`; the fault process is tsc_env.faults).
    """

    queue: np.ndarray
    vehicles: np.ndarray
    mean_speed_mps: np.ndarray
    waiting_s: np.ndarray
    last_greens_s: np.ndarray
    cycle_s: float
    time_fraction: float
    missing: bool = False
    out_vehicles: np.ndarray | None = None
    """Vehicles per outgoing lane (read only for observations with ``needs_outgoing``)."""

    @classmethod
    def empty(cls, spec: AgentSpec) -> Reading:
        n = len(spec.incoming_lanes)
        zeros = np.zeros(n, dtype=np.float32)
        greens = (spec.min_green_s + spec.max_green_s) / 2
        return cls(zeros, zeros, spec.lane_speed_mps.astype(np.float32), zeros, greens,
                   float(greens.sum()), 0.0,
                   out_vehicles=np.zeros(len(spec.outgoing_lanes), np.float32))


@dataclass(frozen=True)
class LaneLayout:
    """Where each agent's lanes sit in the env's single read of all observed lanes (fixed for
    an env): the agents' incoming lanes concatenated in agent order, likewise the outgoing ones.

    Attributes:
        specs: each agent's :class:`AgentSpec`.
        slices / out_slices: each agent's incoming / outgoing lanes in the concatenation.
        lane_speed_mps: the speed limit of every incoming lane of the concatenation (float32).
    """

    specs: Mapping[str, AgentSpec]
    slices: Mapping[str, slice]
    out_slices: Mapping[str, slice]
    lane_speed_mps: np.ndarray

    @cached_property
    def n_lanes(self) -> int:
        """Incoming lanes of all agents together."""
        return int(self.lane_speed_mps.size)

    @cached_property
    def n_greens(self) -> int:
        """Greens of all agents together."""
        return sum(s.n_greens for s in self.specs.values())

    @cached_property
    def _gather_indices(self) -> dict[int, dict[str, np.ndarray]]:
        """:meth:`gather_index` by number of rows, filled on first use."""
        return {}

    def gather_index(self, rows: int) -> dict[str, np.ndarray]:
        """Per agent, where its named observation lies in :meth:`ReadingBatch.gather`'s table
        of ``rows`` per-lane rows: its lanes in each row (row by row), its greens, the time
        fraction. Made once per ``rows``."""
        if rows not in self._gather_indices:
            greens = _slices({a: s.n_greens for a, s in self.specs.items()})
            lanes_end = rows * self.n_lanes
            self._gather_indices[rows] = {a: np.concatenate([
                *(np.arange(s.start, s.stop) + r * self.n_lanes for r in range(rows)),
                lanes_end + np.arange(greens[a].start, greens[a].stop),
                [lanes_end + self.n_greens]]) for a, s in self.slices.items()}
        return self._gather_indices[rows]

    @classmethod
    def of(cls, specs: Mapping[str, AgentSpec]) -> LaneLayout:
        """The layout of ``specs``' lanes, in the mapping's agent order."""
        return cls(specs, _slices({a: len(s.incoming_lanes) for a, s in specs.items()}),
                   _slices({a: len(s.outgoing_lanes) for a, s in specs.items()}),
                   np.concatenate([np.zeros(0, np.float32)]
                                  + [np.asarray(s.lane_speed_mps, np.float32)
                                     for s in specs.values()]))


def _slices(counts: Mapping[str, int]) -> dict[str, slice]:
    """Consecutive slices of the given lengths, in the mapping's order."""
    out, start = {}, 0
    for key, n in counts.items():
        out[key] = slice(start, start + n)
        start += n
    return out


@dataclass(frozen=True)
class ReadingBatch:
    """Every agent's reading at one instant, as the env reads it: each lane quantity as one array
    over all agents' lanes (:class:`LaneLayout`), plus each agent's last greens and cycle and the
    time fraction. :meth:`reading` cuts out one agent's :class:`Reading` (views, no copies).

    Attributes:
        lanes: ``queue``, ``vehicles``, ``speed`` (mean speed, m/s), ``waiting`` (s) of every
            incoming lane, and ``out_vehicles`` of every outgoing lane when it was read.
        layout: the agents' positions in those arrays.
        last_greens_s / cycle_s: per agent, as in :class:`Reading`.
        time_fraction: as in :class:`Reading`, the same for all agents.
    """

    lanes: Mapping[str, np.ndarray]
    layout: LaneLayout
    last_greens_s: Mapping[str, np.ndarray]
    cycle_s: Mapping[str, float]
    time_fraction: float

    def reading(self, agent: str) -> Reading:
        """The agent's :class:`Reading`: its slice of every lane array."""
        s, lanes = self.layout.slices[agent], self.lanes
        out = lanes.get("out_vehicles")
        return Reading(lanes["queue"][s], lanes["vehicles"][s], lanes["speed"][s],
                       lanes["waiting"][s], self.last_greens_s[agent], self.cycle_s[agent],
                       self.time_fraction,
                       out_vehicles=None if out is None else out[self.layout.out_slices[agent]])

    def gather(self, rows: Sequence[np.ndarray], agents: Sequence[str]) -> dict[str, np.ndarray]:
        """Per agent of ``agents``: its slice of each per-lane row (row by row), its last greens
        / C and the time fraction, as float32; for ``rows`` (queue, ...) what the named
        observations concatenate per agent, the same values.

        One float32 table holds the rows, every agent's greens / C and the time fraction; each
        agent's vector is one fancy index into it (:meth:`LaneLayout.gather_index`)."""
        specs = self.layout.specs
        greens = np.concatenate([np.asarray(self.last_greens_s[a], dtype=np.float32)
                                 for a in specs])
        if greens.size != self.layout.n_greens:
            raise ValueError(f"last greens of {greens.size} greens for agents with "
                             f"{self.layout.n_greens}")
        cycles = np.repeat(np.asarray([self.cycle_s[a] for a in specs], dtype=np.float32),
                           [s.n_greens for s in specs.values()])
        table = np.concatenate([*rows, greens / cycles, [self.time_fraction]], dtype=np.float32)
        index = self.layout.gather_index(len(rows))
        return {a: table[index[a]] for a in agents}


class ObservationFunction:
    """Base class: ``space(spec)`` gives the Box, ``__call__(reading, spec)`` the vector;
    ``observe_batch`` gives several agents' vectors at one instant (by default, one call each)."""

    name = "custom"
    needs_outgoing = False
    """Set to True when the function reads ``reading.out_vehicles``."""

    def space(self, spec: AgentSpec) -> spaces.Box:
        shape = np.asarray(self(Reading.empty(spec), spec)).shape
        return spaces.Box(-np.inf, np.inf, shape=shape, dtype=np.float32)

    def __call__(self, reading: Reading, spec: AgentSpec) -> np.ndarray:
        raise NotImplementedError

    def observe_batch(self, batch: ReadingBatch, agents: Sequence[str]) -> dict[str, np.ndarray]:
        """The observations of ``agents`` from ``batch``, in that order: ``self(reading, spec)``
        for each. A subclass may compute them together; it must give what the calls give."""
        specs = batch.layout.specs
        return {a: self(batch.reading(a), specs[a]) for a in agents}

    def _calls_own(self, cls: type) -> bool:
        """Whether this object's ``__call__`` is ``cls``'s: a subclass that redefines it gets the
        per-agent :meth:`observe_batch`, never ``cls``'s vectorized one."""
        return type(self).__call__ is cls.__call__


def _tail(reading: Reading) -> list[np.ndarray]:
    greens = np.asarray(reading.last_greens_s, dtype=np.float32) / np.float32(reading.cycle_s)
    return [greens, np.asarray([reading.time_fraction], dtype=np.float32)]


class DefaultObservation(ObservationFunction):
    """Queue, vehicles, normalized speed and mean waiting per lane; last greens / C; time."""

    name = "default"

    def space(self, spec: AgentSpec) -> spaces.Box:
        n_lanes = len(spec.incoming_lanes)
        lane_hi = np.tile(np.array([np.inf, np.inf, MAX_SPEED_RATIO, np.inf], np.float32),
                          (n_lanes, 1)).T.reshape(-1)
        high = np.concatenate([lane_hi, np.ones(spec.n_greens + 1, np.float32)])
        return spaces.Box(np.zeros_like(high), high, dtype=np.float32)

    def __call__(self, reading: Reading, spec: AgentSpec) -> np.ndarray:
        speed = np.clip(reading.mean_speed_mps / spec.lane_speed_mps, 0.0, MAX_SPEED_RATIO)
        mean_wait = reading.waiting_s / np.maximum(reading.vehicles, 1.0)
        lanes = [reading.queue, reading.vehicles, speed, mean_wait]
        return np.concatenate([np.asarray(x, dtype=np.float32) for x in lanes]
                              + _tail(reading)).astype(np.float32)

    def observe_batch(self, batch: ReadingBatch, agents: Sequence[str]) -> dict[str, np.ndarray]:
        """:meth:`__call__` for every agent from one pass over all lanes: the per-lane rows
        (queue, vehicles, speed ratio, mean waiting), then per agent its lanes of each row and
        its tail (:meth:`ReadingBatch.gather`)."""
        if not self._calls_own(DefaultObservation):
            return super().observe_batch(batch, agents)
        lanes = batch.lanes
        speed = np.clip(lanes["speed"] / batch.layout.lane_speed_mps, 0.0, MAX_SPEED_RATIO)
        mean_wait = lanes["waiting"] / np.maximum(lanes["vehicles"], 1.0)
        return batch.gather([lanes["queue"], lanes["vehicles"], speed, mean_wait], agents)


class QueueObservation(ObservationFunction):
    """Queue per lane; last greens / C; time fraction."""

    name = "queue"

    def space(self, spec: AgentSpec) -> spaces.Box:
        high = np.concatenate([np.full(len(spec.incoming_lanes), np.inf, np.float32),
                               np.ones(spec.n_greens + 1, np.float32)])
        return spaces.Box(np.zeros_like(high), high, dtype=np.float32)

    def __call__(self, reading: Reading, spec: AgentSpec) -> np.ndarray:
        return np.concatenate([np.asarray(reading.queue, np.float32), *_tail(reading)])

    def observe_batch(self, batch: ReadingBatch, agents: Sequence[str]) -> dict[str, np.ndarray]:
        """:meth:`__call__` for every agent: its slice of the queues and its tail."""
        if not self._calls_own(QueueObservation):
            return super().observe_batch(batch, agents)
        return batch.gather([batch.lanes["queue"]], agents)


def phase_pressures(reading: Reading, spec: AgentSpec) -> np.ndarray:
    """Max-pressure's phase pressures: per green, sum over its movements of (vehicles on the
    incoming lane - vehicles on the outgoing lane)."""
    out = reading.out_vehicles if reading.out_vehicles is not None else np.zeros(0)
    return np.array([sum(float(reading.vehicles[i]) - float(out[o]) for i, o in links)
                     for links in spec.green_links], np.float32)


class PressureObservation(ObservationFunction):
    """Pressure per green phase; last greens / C; time fraction (for max-pressure control)."""

    name = "pressure"
    needs_outgoing = True

    def space(self, spec: AgentSpec) -> spaces.Box:
        low = np.concatenate([np.full(spec.n_greens, -np.inf, np.float32),
                              np.zeros(spec.n_greens + 1, np.float32)])
        high = np.concatenate([np.full(spec.n_greens, np.inf, np.float32),
                               np.ones(spec.n_greens + 1, np.float32)])
        return spaces.Box(low, high, dtype=np.float32)

    def __call__(self, reading: Reading, spec: AgentSpec) -> np.ndarray:
        return np.concatenate([phase_pressures(reading, spec), *_tail(reading)])


class CallableObservation(ObservationFunction):
    """Wraps a user function ``f(reading, spec) -> array``."""

    def __init__(self, fn: Callable[[Reading, AgentSpec], np.ndarray]):
        self.fn = fn
        self.name = getattr(fn, "__name__", "custom")

    def __call__(self, reading: Reading, spec: AgentSpec) -> np.ndarray:
        return np.asarray(self.fn(reading, spec), dtype=np.float32)


OBSERVATIONS: dict[str, type[ObservationFunction]] = {
    "default": DefaultObservation,
    "queue": QueueObservation,
    "pressure": PressureObservation,
}


def make_observation(obs: str | ObservationFunction | Callable) -> ObservationFunction:
    """Resolve the env's ``observation`` argument."""
    if isinstance(obs, ObservationFunction):
        return obs
    if isinstance(obs, str):
        try:
            return OBSERVATIONS[obs]()
        except KeyError:
            raise ValueError(f"observation={obs!r}; valid names: {sorted(OBSERVATIONS)} "
                             "or a callable f(reading, spec) -> array") from None
    if callable(obs):
        return CallableObservation(obs)
    raise ValueError(f"observation={obs!r}; expected a name {sorted(OBSERVATIONS)}, an "
                     "ObservationFunction or a callable")
