"""Sensors: what an agent's observation holds, given its camera's state (up or down).

The env measures the truth (a :class:`~tsc_env.observations.Reading` per agent); a fault model
(:mod:`tsc_env.faults`) says when an agent's camera is down. :class:`Sensors` joins the two with
the observation function, so the env asks one object for an agent's observation:

- **Missing**: whether the camera is down for the observation at (decision ``cycle_index``,
  simulation time ``time_s``): random outages by cycle, scheduled windows by time (the
  :class:`~tsc_env.faults.FaultStream` of the episode). Never, without a fault model.
- **Fill** (``fill``, one of :data:`FAULT_FILLS`): during an outage the camera data of the
  reading (queue, vehicles, mean speed, waiting, outgoing vehicles) is replaced by ``"zeros"``
  or by the agent's ``"last"`` valid reading (zeros while it has none yet in the episode). The
  agent's own last greens, the cycle and the time fraction are not camera data and stay current;
  the filled reading has ``missing=True``.
- **Remembered reading**: a valid reading observed with ``remember=True`` becomes the agent's
  ``last`` fill. The env remembers at cycle boundaries only (never trace samples), so the
  observations do not depend on whether traces are recorded. Nothing is remembered without a
  fault model (nothing could be missing).
- **Missing flag** (``missing_flag``; default: on exactly when there is a fault model): one
  trailing float32 element appended to every observation, 1.0 = missing, 0.0 = valid, and to the
  observation space with bounds [0, 1]. Without it the shapes are the observation function's.

Per episode, :meth:`Sensors.reset` draws the outages from the reset (SUMO) seed and forgets the
remembered readings.

The env asks for all agents at once (:meth:`Sensors.observe_batch`): while every camera is up the
observation function computes them together (:meth:`ObservationFunction.observe_batch`); an
instant with an agent down is observed agent by agent (:meth:`Sensors.observe`), as always.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

import numpy as np
from gymnasium import spaces

from tsc_env.faults import FaultModel, FaultStream
from tsc_env.observations import AgentSpec, ObservationFunction, Reading, ReadingBatch

FAULT_FILLS = ("zeros", "last")
"""What a missing observation's camera data holds (the env's ``fault_fill`` argument)."""


def check_fill(fill: str) -> None:
    """Refuse a fill mode that is not one of :data:`FAULT_FILLS`."""
    if fill not in FAULT_FILLS:
        raise ValueError(f"fault_fill={fill!r}; valid: {FAULT_FILLS}")


def check_missing_flag(missing_flag: bool | None) -> None:
    """Refuse a ``missing_flag`` that is not ``True``, ``False`` or ``None`` (automatic)."""
    if missing_flag is not None and not isinstance(missing_flag, bool):
        raise ValueError(f"missing_flag={missing_flag!r}; expected True, False or None "
                         "(None: only with a fault model)")


def _camera_copy(reading: Reading) -> Reading:
    """``reading`` with its camera arrays copied (the env's arrays are views of one read)."""
    return dataclasses.replace(
        reading, queue=reading.queue.copy(), vehicles=reading.vehicles.copy(),
        mean_speed_mps=reading.mean_speed_mps.copy(), waiting_s=reading.waiting_s.copy(),
        out_vehicles=None if reading.out_vehicles is None else reading.out_vehicles.copy())


def _zero_filled(reading: Reading) -> Reading:
    """``reading`` with its camera data zeroed, marked missing."""
    def zero(x: np.ndarray | None) -> np.ndarray | None:
        return None if x is None else np.zeros_like(x)

    return dataclasses.replace(
        reading, queue=zero(reading.queue), vehicles=zero(reading.vehicles),
        mean_speed_mps=zero(reading.mean_speed_mps), waiting_s=zero(reading.waiting_s),
        out_vehicles=zero(reading.out_vehicles), missing=True)


def _last_filled(reading: Reading, last: Reading) -> Reading:
    """``reading`` with its camera data taken from ``last``, marked missing."""
    return dataclasses.replace(
        reading, queue=last.queue, vehicles=last.vehicles, mean_speed_mps=last.mean_speed_mps,
        waiting_s=last.waiting_s, out_vehicles=last.out_vehicles, missing=True)


class Sensors:
    """The agents' cameras: observation function, fault model, fill mode and missing flag.

    Args:
        observation_fn: turns a (possibly filled) reading into the observation vector.
        faults: when cameras are down; ``None``: never.
        fill: ``"zeros"`` or ``"last"`` (module docstring).
        missing_flag: append the missing flag; ``None``: exactly when ``faults`` is given.
    """

    def __init__(self, observation_fn: ObservationFunction, faults: FaultModel | None = None, *,
                 fill: str = "zeros", missing_flag: bool | None = None):
        check_fill(fill)
        check_missing_flag(missing_flag)
        self._observation_fn = observation_fn
        self._faults = faults
        self._fill = fill
        self._missing_flag = faults is not None if missing_flag is None else missing_flag
        self._stream: FaultStream | None = None
        self._last_valid: dict[str, Reading] = {}

    @property
    def observation_fn(self) -> ObservationFunction:
        """The observation function applied to every reading."""
        return self._observation_fn

    @property
    def faults(self) -> FaultModel | None:
        """The fault model (``None``: cameras never fail)."""
        return self._faults

    @property
    def fill(self) -> str:
        """What a missing observation's camera data holds: ``"zeros"`` or ``"last"``."""
        return self._fill

    @property
    def missing_flag(self) -> bool:
        """Whether every observation ends with the missing flag."""
        return self._missing_flag

    def validate(self, agents: Sequence[str]) -> None:
        """Refuse a fault model naming agents that are not ``agents``."""
        if self._faults is not None:
            self._faults.validate(agents)

    def space(self, spec: AgentSpec) -> spaces.Box:
        """The observation function's Box, with the missing flag's [0, 1] appended if on."""
        box = self._observation_fn.space(spec)
        if not self._missing_flag:
            return box
        low = np.append(np.asarray(box.low, np.float32).reshape(-1), np.float32(0.0))
        high = np.append(np.asarray(box.high, np.float32).reshape(-1), np.float32(1.0))
        return spaces.Box(low, high, dtype=np.float32)

    def reset(self, agents: Sequence[str], seed: int, n_cycles: int) -> None:
        """Start an episode: draw its outages for SUMO seed ``seed`` and ``n_cycles`` decisions
        (observations at decisions ``0 .. n_cycles``), forget the remembered readings."""
        self._stream = (self._faults.stream(agents, seed, n_cycles)
                        if self._faults is not None else None)
        self._last_valid = {}

    def is_missing(self, agent: str, cycle_index: int, time_s: float) -> bool:
        """Whether ``agent``'s camera is down for the observation at decision ``cycle_index``
        (random outages) and simulation time ``time_s`` (scheduled windows)."""
        if self._faults is None:
            return False
        if self._stream is None:
            raise RuntimeError("Sensors.reset() must start an episode before observing")
        return self._stream.missing(agent, cycle_index, time_s)

    def last_valid(self, agent: str) -> Reading | None:
        """The agent's remembered reading (the ``last`` fill), ``None`` while it has none."""
        return self._last_valid.get(agent)

    def observe(self, spec: AgentSpec, reading: Reading, cycle_index: int, time_s: float, *,
                remember: bool = True) -> tuple[np.ndarray, bool]:
        """The observation of agent ``spec.tls_id`` from its true ``reading`` at (decision
        ``cycle_index``, time ``time_s``) and whether it is missing.

        Missing: the camera data is the fill. Valid and ``remember``: the reading (copied)
        becomes the agent's ``last`` fill. With the missing flag on, it ends the vector."""
        agent = spec.tls_id
        missing = self.is_missing(agent, cycle_index, time_s)
        if missing:
            last = self._last_valid.get(agent) if self._fill == "last" else None
            reading = _zero_filled(reading) if last is None else _last_filled(reading, last)
        elif remember and self._stream is not None:
            self._last_valid[agent] = _camera_copy(reading)
        obs = self._observation_fn(reading, spec)
        if self._missing_flag:
            obs = np.append(np.asarray(obs, np.float32), np.float32(missing))
        return obs, missing

    def observe_batch(self, batch: ReadingBatch, agents: Sequence[str], cycle_index: int,
                      time_s: float, *,
                      remember: bool = True) -> dict[str, tuple[np.ndarray, bool]]:
        """:meth:`observe` for each of ``agents`` (in that order) from their true readings in
        ``batch``: the same observations and missing flags.

        With every camera up, the observation function computes all of them in one go
        (:meth:`ObservationFunction.observe_batch`; valid readings are remembered as in
        :meth:`observe`); otherwise each agent is observed on its own."""
        specs = batch.layout.specs
        if any(self.is_missing(a, cycle_index, time_s) for a in agents):
            return {a: self.observe(specs[a], batch.reading(a), cycle_index, time_s,
                                    remember=remember) for a in agents}
        if remember and self._stream is not None:
            for a in agents:
                self._last_valid[a] = _camera_copy(batch.reading(a))
        observed = self._observation_fn.observe_batch(batch, agents)
        if self._missing_flag:
            return {a: (np.append(np.asarray(observed[a], np.float32), np.float32(False)), False)
                    for a in agents}
        return {a: (observed[a], False) for a in agents}
