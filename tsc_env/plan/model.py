"""The plan model: green durations, fixed transitions, bounds and the shared cycle.

An intersection's program is the net's phase sequence: controllable greens G1..Gn, each followed by
its fixed transition (yellow, optional all-red). A *plan* gives every green a duration in whole
seconds within per-phase bounds; the transitions never change. The cycle length of intersection j is
``C_j = sum_i g_ij + L_j`` where the lost time ``L_j`` is the sum of its transition durations. The
paper's shared cycle constraint is ``C_j = C`` for all j.

:class:`IntersectionProgram` holds one intersection, :class:`SignalPlan` the network. Both are
immutable; every change returns a new object, validated at construction, so an infeasible plan can
never exist. Durations are integer seconds because SUMO runs with ``--step-length 1``.
"""

from __future__ import annotations

import itertools
import json
import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from functools import cached_property, lru_cache
from pathlib import Path

import numpy as np

from tsc_env.plan.errors import PlanError
from tsc_env.plan.projection import project_whole_seconds
from tsc_env.plan.sumo_xml import tl_logic_additional
from tsc_env.util import atomic_write_text, short_repr

MAX_DURATION_S = 86_400
"""Longest phase duration or green bound a plan may hold (one day); anything longer is refused."""

SUMO_STATE_CHARS = frozenset("rugGyYoOs")
"""The characters SUMO 1.28 accepts in a ``<phase state=...>`` (measured: ``R``, ``U``, ``S`` and
anything else is "Illegal character")."""

PLAN_FORMAT = "tsc-plan/1"
_PLAN_KEYS = ("format", "metadata", "intersections")
_PROGRAM_KEYS = ("tls_id", "phases", "green_indices", "min_green_s", "max_green_s", "offset_s")
_OPTIONAL_PROGRAM_KEYS = ("offset_s",)
_PHASE_KEYS = ("state", "duration_s")


@dataclass(frozen=True)
class Phase:
    """One phase of a SUMO program: its signal state string and its duration in seconds."""

    state: str
    duration_s: int


@dataclass(frozen=True)
class IntersectionProgram:
    """The program of one signalized intersection with the green durations of one plan.

    Attributes:
        tls_id: SUMO traffic-light id (the agent's name in the environment).
        phases: the whole phase sequence in SUMO order, starting with green 1; green phases carry
            this plan's durations, transition phases their fixed durations.
        green_indices: positions in ``phases`` of the controllable greens, in cycle order.
        min_green_s / max_green_s: per-green bounds in seconds (same order as the greens).
        offset_s: the intersection's offset, whole seconds in ``[0, cycle_s)``: green 1 starts
            at ``t0 + offset_s + k * cycle_s`` for every integer k, where ``t0`` is the time the
            plan is aligned to (the scenario's ``begin``: see
            :meth:`SignalPlan.to_sumo_additional`). Default 0: every intersection starts green 1
            at ``t0``.
    """

    tls_id: str
    phases: tuple[Phase, ...]
    green_indices: tuple[int, ...]
    min_green_s: tuple[int, ...]
    max_green_s: tuple[int, ...]
    offset_s: int = 0

    def __post_init__(self) -> None:
        n = len(self.green_indices)
        if not isinstance(self.tls_id, str) or not self.tls_id:
            raise PlanError(f"intersection id (tls_id) must be a non-empty string, got "
                            f"{self.tls_id!r}")
        where = f"intersection {self.tls_id!r}"
        if n == 0:
            raise PlanError(f"{where}: the program has no green phase")
        if len(self.min_green_s) != n or len(self.max_green_s) != n:
            raise PlanError(
                f"{where}: {n} greens but {len(self.min_green_s)} min and "
                f"{len(self.max_green_s)} max bounds"
            )
        if sorted(set(self.green_indices)) != list(self.green_indices) or not all(
            0 <= i < len(self.phases) for i in self.green_indices
        ):
            raise PlanError(f"{where}: green indices {self.green_indices} must be increasing "
                            f"positions in a program of {len(self.phases)} phases")
        if self.green_indices[0] != 0:
            raise PlanError(f"{where}: the program must start with a green phase")
        greens = set(self.green_indices)
        for k, p in enumerate(self.phases):
            if not isinstance(p.state, str) or not _is_signal_state(p.state):
                raise PlanError(f"{where}: phase {k} state {short_repr(p.state)} must be a "
                                "non-empty string of SUMO signal characters "
                                f"{''.join(sorted(SUMO_STATE_CHARS))!r}")
            if not _is_whole(p.duration_s) or p.duration_s < (1 if k in greens else 0):
                raise PlanError(f"{where}: phase {k} has duration {short_repr(p.duration_s)}; "
                                "durations are whole seconds, greens at least 1 s")
            if p.duration_s > MAX_DURATION_S:
                raise PlanError(f"{where}: phase {k} has duration {short_repr(p.duration_s)} s; at "
                                f"most {MAX_DURATION_S} s")
        lengths = [len(p.state) for p in self.phases]
        if len(set(lengths)) > 1:
            raise PlanError(f"{where}: phase states have different lengths {lengths}; every "
                            "phase gives one character per signal link")
        for i, (lo, hi, g) in enumerate(zip(self.min_green_s, self.max_green_s, self.greens_s)):
            if not (_is_whole(lo) and _is_whole(hi)) or not 1 <= lo <= hi <= MAX_DURATION_S:
                raise PlanError(f"{where}: green {i} bounds [{short_repr(lo)}, {short_repr(hi)}] "
                                f"s must be whole seconds with 1 <= min <= max <= "
                                f"{MAX_DURATION_S}")
            if not lo <= g <= hi:
                raise PlanError(f"{where}: green {i} lasts {g} s, outside its bounds "
                                f"[{lo}, {hi}] s")
        if not _is_whole(self.offset_s) or not 0 <= self.offset_s < self.cycle_s:
            raise PlanError(f"{where}: offset_s={short_repr(self.offset_s)} must be whole "
                            f"seconds in [0, {self.cycle_s}) (its cycle is {self.cycle_s} s); "
                            "with_offset() reduces any offset modulo the cycle")
        if not isinstance(self.offset_s, int) or isinstance(self.offset_s, bool):
            object.__setattr__(self, "offset_s", int(self.offset_s))

    def __getstate__(self) -> dict:
        """The fields only: the cached derived values (:data:`_DERIVED`) are recomputed on first
        use, so a pickle holds exactly what it held before they were cached."""
        return {k: v for k, v in self.__dict__.items() if k not in _DERIVED}

    # -- derived quantities ------------------------------------------------------------------
    # Cached (functools.cached_property writes the instance __dict__, which a frozen dataclass
    # without __slots__ allows): the env reads them every step and trace sample. Equality, hash,
    # repr, replace() and JSON use the fields only, and __getstate__ leaves the caches out.
    @property
    def n_greens(self) -> int:
        """Number of controllable green phases."""
        return len(self.green_indices)

    @cached_property
    def greens_s(self) -> tuple[int, ...]:
        """Green durations of this plan, seconds, in cycle order."""
        return tuple(self.phases[i].duration_s for i in self.green_indices)

    @cached_property
    def lost_time_s(self) -> int:
        """Sum of the fixed transition durations (yellow, all-red), seconds."""
        greens = set(self.green_indices)
        return sum(p.duration_s for k, p in enumerate(self.phases) if k not in greens)

    @cached_property
    def cycle_s(self) -> int:
        """Cycle length: greens plus lost time, seconds."""
        return sum(self.greens_s) + self.lost_time_s

    @cached_property
    def phase_ends_s(self) -> tuple[int, ...]:
        """Where each phase ends within the cycle, seconds from the start of green 1 (the running
        sum of the durations; the last is :attr:`cycle_s`)."""
        return tuple(itertools.accumulate(p.duration_s for p in self.phases))

    @property
    def cycle_range_s(self) -> tuple[int, int]:
        """The cycle lengths this intersection can run within its green bounds, seconds."""
        return (sum(self.min_green_s) + self.lost_time_s, sum(self.max_green_s) + self.lost_time_s)

    def transitions_after(self, green: int) -> tuple[Phase, ...]:
        """The fixed transition phases that follow green number ``green``."""
        start = self.green_indices[green] + 1
        stop = (self.green_indices[green + 1] if green + 1 < self.n_greens else len(self.phases))
        return self.phases[start:stop]

    # -- changing greens ---------------------------------------------------------------------
    def with_offset(self, offset_s: int) -> IntersectionProgram:
        """The same program with another offset (whole seconds), reduced modulo the cycle."""
        if not _is_whole(offset_s):
            raise PlanError(f"intersection {self.tls_id!r}: offset_s={short_repr(offset_s)} "
                            "must be whole seconds")
        return replace(self, offset_s=int(offset_s) % self.cycle_s)

    def with_greens(self, greens_s: Sequence[float]) -> IntersectionProgram:
        """The same program with new green durations (whole seconds, within bounds).

        The offset is kept, reduced modulo the new cycle (unchanged when it is shorter)."""
        greens = np.asarray(greens_s, dtype=float).reshape(-1)
        if greens.shape != (self.n_greens,):
            raise PlanError(f"intersection {self.tls_id!r}: expected {self.n_greens} greens, "
                            f"got {greens.size}")
        values = greens.tolist()  # plain floats: a handful of greens, numpy's calls cost more
        if not all(math.isfinite(g) and g.is_integer() for g in values):
            raise PlanError(f"intersection {self.tls_id!r}: greens {values} must be "
                            "whole seconds")
        phases = list(self.phases)
        for idx, g in zip(self.green_indices, values):
            phases[idx] = Phase(phases[idx].state, int(g))
        cycle = sum(p.duration_s for p in phases)
        return replace(self, phases=tuple(phases),
                       offset_s=self.offset_s % cycle if cycle > 0 else self.offset_s)

    def project(self, greens_s: Sequence[float], cycle_s: int | None = None) -> np.ndarray:
        """Closest feasible integer greens to a request, for the given cycle length.

        The Euclidean projection onto ``{sum g = cycle_s - L, min <= g <= max}`` (a capped simplex,
        solved exactly for the common shift), then rounded to whole seconds by largest remainder
        so that the sum and the bounds still hold exactly
        (:func:`~tsc_env.plan.projection.project_whole_seconds`). Without ``cycle_s`` the
        greens are only clipped to their bounds and rounded (each intersection its own cycle).
        """
        x = np.asarray(greens_s, dtype=float).reshape(-1)
        lo = np.asarray(self.min_green_s, dtype=float)
        hi = np.asarray(self.max_green_s, dtype=float)
        if x.shape != lo.shape:
            raise PlanError(f"intersection {self.tls_id!r}: expected {self.n_greens} greens, "
                            f"got {x.size}")
        if not np.all(np.isfinite(x)):
            raise PlanError(f"intersection {self.tls_id!r}: greens must be finite, got "
                            f"{x.tolist()}")
        if cycle_s is None:
            return np.clip(np.round(x), lo, hi)
        if not _is_whole(cycle_s):
            raise PlanError(f"intersection {self.tls_id!r}: cycle_s={cycle_s!r} must be a whole "
                            "number of seconds")
        total = cycle_s - self.lost_time_s
        lo_c, hi_c = self.cycle_range_s
        if not lo_c <= cycle_s <= hi_c:
            raise PlanError(f"intersection {self.tls_id!r}: cycle {cycle_s} s is infeasible; its "
                            f"greens allow cycles in [{lo_c}, {hi_c}] s")
        return project_whole_seconds(x, lo, hi, total)

    # -- serialization -----------------------------------------------------------------------
    def to_dict(self) -> dict:
        """The JSON object; ``offset_s`` is written only when it is not 0, so a plan without
        offsets has exactly the form it had before offsets existed."""
        out = {
            "tls_id": self.tls_id,
            "phases": [{"state": p.state, "duration_s": p.duration_s} for p in self.phases],
            "green_indices": list(self.green_indices),
            "min_green_s": list(self.min_green_s),
            "max_green_s": list(self.max_green_s),
        }
        if self.offset_s:
            out["offset_s"] = self.offset_s
        return out

    @classmethod
    def from_dict(cls, data: Mapping) -> IntersectionProgram:
        """A program from its JSON object; every malformed field is a :class:`PlanError` that
        names the intersection, the field and the value."""
        if not isinstance(data, Mapping):
            raise PlanError(f"each entry of 'intersections' must be an object, got "
                            f"{short_repr(data)}")
        tls_id = data.get("tls_id", "?")
        where = f"intersection {short_repr(tls_id)}"
        _check_keys(data, _PROGRAM_KEYS, where, optional=_OPTIONAL_PROGRAM_KEYS)
        if not isinstance(tls_id, str) or not tls_id:
            raise PlanError(f"{where}: field 'tls_id' must be a non-empty string, got "
                            f"{short_repr(tls_id)}")
        for key in _PROGRAM_KEYS[1:5]:
            if not isinstance(data[key], list):
                raise PlanError(f"{where}: field {key!r} must be a list, got "
                                f"{short_repr(data[key])}")
        phases = []
        for k, p in enumerate(data["phases"]):
            if not isinstance(p, Mapping):
                raise PlanError(f"{where}: phases[{k}] must be an object with 'state' and "
                                f"'duration_s', got {short_repr(p)}")
            _check_keys(p, _PHASE_KEYS, f"{where} phases[{k}]")
            if not isinstance(p["state"], str):
                raise PlanError(f"{where}: phase {k} field 'state' must be a string, got "
                                f"{short_repr(p['state'])}")
            phases.append(Phase(p["state"], _whole(p["duration_s"], f"{where} phase {k} "
                                                                    "duration_s")))
        return cls(
            tls_id=tls_id,
            phases=tuple(phases),
            green_indices=tuple(_whole(i, f"{where} green_indices")
                                for i in data["green_indices"]),
            min_green_s=tuple(_whole(v, f"{where} min_green_s") for v in data["min_green_s"]),
            max_green_s=tuple(_whole(v, f"{where} max_green_s") for v in data["max_green_s"]),
            offset_s=_whole(data.get("offset_s", 0), f"{where} offset_s"),
        )


_DERIVED = frozenset({"greens_s", "lost_time_s", "cycle_s", "phase_ends_s"})
"""The cached properties of :class:`IntersectionProgram` (kept out of its pickles)."""


@lru_cache(maxsize=4096)
def _is_signal_state(state: str) -> bool:
    """A non-empty string of SUMO signal characters (cached: every program rebuilt each step
    repeats the net's few state strings)."""
    return bool(state) and set(state) <= SUMO_STATE_CHARS


def _check_keys(data: Mapping, keys: Sequence[str], where: str,
                optional: Sequence[str] = ()) -> None:
    missing = [k for k in keys if k not in data and k not in optional]
    if missing:
        raise PlanError(f"{where}: missing field {missing[0]!r}")
    unknown = sorted(str(k) for k in data if k not in keys)
    if unknown:
        raise PlanError(f"{where}: unknown field(s) {unknown}; expected {list(keys)}")


def _is_whole(value: object) -> bool:
    """An int, or a finite float without fraction (never a bool; any size, no overflow)."""
    if type(value) is int:  # the common case, first (a bool's type is bool)
        return True
    if isinstance(value, (bool, np.bool_)):
        return False
    if isinstance(value, (int, np.integer)):
        return True
    if isinstance(value, (float, np.floating)):
        return math.isfinite(value) and float(value).is_integer()
    return False


def _whole(value: object, what: str) -> int:
    if not _is_whole(value):
        raise PlanError(f"{what}: {short_repr(value)} is not a whole number")
    return int(value)


@dataclass(frozen=True)
class SignalPlan:
    """A fixed-time plan for a whole network: one :class:`IntersectionProgram` per signal.

    Build it from a net (:func:`tsc_env.network.read_plan`, the *current plan*), from JSON
    (:meth:`from_json`, :meth:`load`) or from a flat vector of greens (:meth:`with_vector`);
    export it as JSON (:meth:`save`) or as a SUMO additional file (:meth:`write_sumo_additional`).
    """

    programs: tuple[IntersectionProgram, ...]
    metadata: Mapping[str, object] = field(default_factory=dict, compare=False)

    def __post_init__(self) -> None:
        ids = [p.tls_id for p in self.programs]
        if not ids:
            raise PlanError("a plan needs at least one intersection")
        if len(set(ids)) != len(ids):
            raise PlanError(f"duplicate intersection ids in plan: {ids}")

    # -- construction ------------------------------------------------------------------------
    @classmethod
    def from_dict(cls, data: Mapping) -> SignalPlan:
        if not isinstance(data, Mapping):
            raise PlanError(f"a plan must be a JSON object, got {type(data).__name__}")
        if data.get("format") != PLAN_FORMAT:
            raise PlanError(f"field 'format' is {short_repr(data.get('format'))}; expected "
                            f"{PLAN_FORMAT!r}")
        _check_keys(data, _PLAN_KEYS, "plan", optional=("metadata",))
        progs = data.get("intersections")
        if not isinstance(progs, list):
            raise PlanError("field 'intersections' must be a list of programs")
        metadata = data.get("metadata", {})
        if not isinstance(metadata, Mapping):
            raise PlanError(f"field 'metadata' must be an object, got {metadata!r}")
        return cls(tuple(IntersectionProgram.from_dict(p) for p in progs), dict(metadata))

    @classmethod
    def from_json(cls, text: str) -> SignalPlan:
        try:
            data = json.loads(text)
        except (ValueError, RecursionError) as err:  # ValueError: also 5000-digit numbers
            raise PlanError(f"plan JSON is malformed: {err}") from None
        return cls.from_dict(data)

    @classmethod
    def load(cls, path: str | os.PathLike) -> SignalPlan:
        """A plan from a JSON file; a file that is no plan is a :class:`PlanError` naming it."""
        try:
            text = Path(path).read_text()
        except UnicodeDecodeError as err:
            raise PlanError(f"{path}: not a plan JSON file (not UTF-8 text: {err})") from None
        try:
            return cls.from_json(text)
        except PlanError as err:
            raise PlanError(f"{path}: {err}") from None

    # -- views -------------------------------------------------------------------------------
    @property
    def tls_ids(self) -> tuple[str, ...]:
        return tuple(p.tls_id for p in self.programs)

    def __getitem__(self, tls_id: str) -> IntersectionProgram:
        for p in self.programs:
            if p.tls_id == tls_id:
                return p
        raise KeyError(f"no intersection {tls_id!r} in plan; known: {list(self.tls_ids)}")

    def __iter__(self):
        return iter(self.programs)

    def __len__(self) -> int:
        return len(self.programs)

    @property
    def greens(self) -> dict[str, tuple[int, ...]]:
        """Green durations per intersection, seconds."""
        return {p.tls_id: p.greens_s for p in self.programs}

    @property
    def cycles_s(self) -> dict[str, int]:
        return {p.tls_id: p.cycle_s for p in self.programs}

    @property
    def offsets_s(self) -> dict[str, int]:
        """Offset per intersection, seconds (green 1 of j starts at ``t0 + offset_s + k C_j``)."""
        return {p.tls_id: p.offset_s for p in self.programs}

    def with_offsets(self, offsets_s: Mapping[str, int]) -> SignalPlan:
        """A plan with some intersections' offsets replaced (each reduced modulo its cycle)."""
        unknown = set(offsets_s) - set(self.tls_ids)
        if unknown:
            raise PlanError(f"unknown intersections {sorted(unknown)}; known: {list(self.tls_ids)}")
        return replace(self, programs=tuple(
            p.with_offset(offsets_s[p.tls_id]) if p.tls_id in offsets_s else p
            for p in self.programs))

    @property
    def shared_cycle_s(self) -> int | None:
        """The common cycle length if every intersection runs the same one, else ``None``."""
        cycles = set(self.cycles_s.values())
        return cycles.pop() if len(cycles) == 1 else None

    @property
    def shared_cycle_range_s(self) -> tuple[int, int]:
        """Cycle lengths that every intersection can run (empty if lo > hi)."""
        ranges = [p.cycle_range_s for p in self.programs]
        return max(r[0] for r in ranges), min(r[1] for r in ranges)

    @property
    def n_greens(self) -> tuple[int, ...]:
        return tuple(p.n_greens for p in self.programs)

    # -- vectors (NES) -----------------------------------------------------------------------
    def to_vector(self) -> np.ndarray:
        """theta: all greens of all intersections, concatenated in plan order (seconds)."""
        return np.concatenate([np.asarray(p.greens_s, dtype=float) for p in self.programs])

    def bounds_vector(self) -> tuple[np.ndarray, np.ndarray]:
        lo = np.concatenate([np.asarray(p.min_green_s, dtype=float) for p in self.programs])
        hi = np.concatenate([np.asarray(p.max_green_s, dtype=float) for p in self.programs])
        return lo, hi

    def split_vector(self, theta: Sequence[float]) -> dict[str, np.ndarray]:
        """Cut a flat vector into per-intersection green vectors."""
        theta = np.asarray(theta, dtype=float).reshape(-1)
        total = sum(self.n_greens)
        if theta.size != total:
            raise PlanError(f"plan vector has {theta.size} entries; this plan has {total} greens "
                            f"({dict(zip(self.tls_ids, self.n_greens))})")
        out, k = {}, 0
        for p in self.programs:
            out[p.tls_id] = theta[k:k + p.n_greens]
            k += p.n_greens
        return out

    def with_vector(self, theta: Sequence[float], cycle_s: int | None = None) -> SignalPlan:
        """A plan from a flat vector of greens, projected onto ``cycle_s`` when given.

        Without ``cycle_s`` the entries must already be whole seconds within bounds.
        """
        parts = self.split_vector(theta)
        if cycle_s is None:
            return self.with_greens(parts)
        return self.with_greens({k: self[k].project(v, cycle_s) for k, v in parts.items()})

    def with_greens(self, greens: Mapping[str, Sequence[float]]) -> SignalPlan:
        """A plan with some intersections' greens replaced (validated)."""
        unknown = set(greens) - set(self.tls_ids)
        if unknown:
            raise PlanError(f"unknown intersections {sorted(unknown)}; known: {list(self.tls_ids)}")
        return replace(self, programs=tuple(
            p.with_greens(greens[p.tls_id]) if p.tls_id in greens else p for p in self.programs))

    def project(self, cycle_s: int | None = None) -> SignalPlan:
        """This plan moved onto one shared cycle (default: the plan's own, if shared).

        Each intersection's greens are projected onto its own feasible set for ``cycle_s``; the
        rule networks with different cycles use to enter shared-cycle mode. Offsets are kept
        (reduced modulo ``cycle_s``).
        """
        if cycle_s is None:
            cycle_s = self.shared_cycle_s
            if cycle_s is None:
                raise PlanError(f"the plan's cycles differ ({self.cycles_s}); give cycle_s")
        return self.with_greens({p.tls_id: p.project(p.greens_s, cycle_s) for p in self.programs})

    def check_compatible(self, reference: SignalPlan, what: str = "plan") -> None:
        """Refuse (:class:`PlanError`) a plan that is not a plan of ``reference``'s network.

        ``reference`` is the network's own plan (``scenario.current_plan()``). The intersections
        must be the same, and each one's phase sequence (states, which phases are greens, the
        transition durations) must be the network's; greens and bounds may differ. A plan of
        another scenario, or for the same ids but other signal programs, is refused here, before
        SUMO would reject or, worse, silently run it.
        """
        ours, theirs = set(self.tls_ids), set(reference.tls_ids)
        if ours != theirs:
            raise PlanError(f"{what} is for intersections {sorted(ours)}, the network has "
                            f"{sorted(theirs)} (missing {sorted(theirs - ours)}, unknown "
                            f"{sorted(ours - theirs)})")
        for ref in reference:
            p, where = self[ref.tls_id], f"{what}, intersection {ref.tls_id!r}"
            if len(p.phases) != len(ref.phases):
                raise PlanError(f"{where}: {len(p.phases)} phases; the network's program has "
                                f"{len(ref.phases)}")
            for k, (a, b) in enumerate(zip(p.phases, ref.phases)):
                if a.state != b.state:
                    raise PlanError(f"{where}: phase {k} state {a.state!r} differs from the "
                                    f"network's {b.state!r}")
            if p.green_indices != ref.green_indices:
                raise PlanError(f"{where}: green phases {list(p.green_indices)} differ from the "
                                f"network's {list(ref.green_indices)}")
            for k, (a, b) in enumerate(zip(p.phases, ref.phases)):
                if k not in ref.green_indices and a.duration_s != b.duration_s:
                    raise PlanError(f"{where}: transition phase {k} lasts {a.duration_s} s; the "
                                    f"network's lasts {b.duration_s} s (transitions are fixed)")

    # -- export ------------------------------------------------------------------------------
    def to_dict(self) -> dict:
        return {"format": PLAN_FORMAT, "metadata": dict(self.metadata),
                "intersections": [p.to_dict() for p in self.programs]}

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), indent=2)

    def save(self, path: str | os.PathLike) -> Path:
        """Write the plan as JSON, atomically."""
        return atomic_write_text(path, self.to_json() + "\n")

    def to_sumo_additional(self, program_id: str = "tsc", align_to_s: int = 0) -> str:
        """The plan as a SUMO additional file with one static ``<tlLogic>`` per intersection.

        ``align_to_s``: the time the plan's offsets count from (the env's first decision, the
        scenario's begin): intersection j starts green 1 at ``align_to_s + offset_s + k C_j``.
        SUMO runs a static program so that its first phase starts at every simulation time
        ``t = offset (mod C)``, whatever ``--begin`` is (measured on SUMO 1.28), so SUMO's
        ``offset`` is ``(align_to_s + offset_s) mod C_j``; plain ``sumo -a`` then runs the
        env's timing second for second.
        """
        return tl_logic_additional(self, program_id,
                                   {p.tls_id: (align_to_s + p.offset_s) % p.cycle_s
                                    for p in self.programs})

    def write_sumo_additional(self, path: str | os.PathLike, program_id: str = "tsc",
                              align_to_s: int = 0) -> Path:
        """Write :meth:`to_sumo_additional` to ``path`` atomically."""
        return atomic_write_text(path, self.to_sumo_additional(program_id, align_to_s))
