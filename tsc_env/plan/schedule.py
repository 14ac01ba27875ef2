"""Time-of-day plans: a schedule of fixed-time plans, one per period, and its SUMO ``<WAUT>`` form.

Traffic engineers run different fixed-time plans at different times of day (morning peak, midday,
evening peak). A :class:`PlanSchedule` is that: periods, each a start time (simulation seconds, as
SUMO counts them) and a :class:`~tsc_env.plan.SignalPlan` of the same network.

**How a schedule runs** (the env and plain SUMO alike). The env runs it as a fixed-time
controller (:class:`tsc_env.controllers.ScheduledPlanPolicy`) in ``cycle="own"`` mode: at each
decision boundary t it hands every intersection the greens of the period in force at t, and
intersection j takes them at its next cycle start, finishing its running cycle first (as a field
controller switches plans at its sync point, never in the middle of a cycle). So period k starts
at intersection j at its first cycle start after the first decision boundary at or after the
period's start. Only the first period's offsets are set: a later period's plan starts green 1
where the intersection's running cycle ends, so where the periods share one cycle length the
offsets (the coordination) carry over unchanged, and where the cycle changes every intersection
starts its new cycle at its own old cycle end (the relative offsets shift by the difference of
the cycle ends; the later periods' ``offset_s`` fields are ignored and written as such).

**SUMO export** (:meth:`PlanSchedule.to_sumo_additional`): every period's programs as static
``<tlLogic>`` (programIDs ``tod0``, ``tod1``, ...), and per intersection one ``<WAUT>`` whose
switches are the times the env switches it (:meth:`PlanSchedule.switch_times`). SUMO's default
switch procedure puts a static program at the position its ``offset`` gives at the switch time
(measured on SUMO 1.28: a program switched to at t runs as if it had been running all along), so
each switched-to program gets ``offset = switch time mod its cycle``: it starts green 1 at the
switch, exactly as the env installs it. Plain ``sumo -a schedule.add.xml`` then runs the env's
timing second for second (tested against the env's metrics).
"""

from __future__ import annotations

import itertools
import json
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np

from tsc_env.plan.errors import PlanError
from tsc_env.plan.model import SignalPlan, _check_keys, _is_whole
from tsc_env.plan.sumo_xml import additional_file, tl_logic_elements
from tsc_env.util import atomic_write_text, short_repr

SCHEDULE_FORMAT = "tsc-plan-schedule/1"
_SCHEDULE_KEYS = ("format", "metadata", "periods")
_PERIOD_KEYS = ("start_s", "plan")


@dataclass(frozen=True)
class Period:
    """One period of a schedule: from ``start_s`` (simulation seconds) on, ``plan`` is in force."""

    start_s: int
    plan: SignalPlan


@dataclass(frozen=True)
class PlanSchedule:
    """Fixed-time plans by time of day; see the module docstring.

    ``periods`` in order of their (strictly increasing, whole-second) start times; the first
    period is also in force before its start. Every plan must be a plan of the first plan's
    network (same intersections, phase sequences and transitions).
    """

    periods: tuple[Period, ...]
    metadata: Mapping[str, object] = field(default_factory=dict, compare=False)

    def __post_init__(self) -> None:
        if not self.periods:
            raise PlanError("a schedule needs at least one period")
        starts = []
        for k, p in enumerate(self.periods):
            if not isinstance(p, Period) or not isinstance(p.plan, SignalPlan):
                raise PlanError(f"period {k}: expected a Period with a SignalPlan, got "
                                f"{short_repr(p)}")
            if not _is_whole(p.start_s):
                raise PlanError(f"period {k}: start_s={short_repr(p.start_s)}; expected whole "
                                "seconds")
            starts.append(int(p.start_s))
        if any(b <= a for a, b in itertools.pairwise(starts)):
            raise PlanError(f"period start times {starts} must increase strictly")
        first = self.periods[0].plan
        for k, p in enumerate(self.periods[1:], start=1):
            p.plan.check_compatible(first, f"period {k} plan")

    # -- construction ------------------------------------------------------------------------
    @classmethod
    def equal_periods(cls, plan: SignalPlan, begin_s: int, end_s: int,
                      n_periods: int) -> PlanSchedule:
        """``n_periods`` periods of (nearly) equal length over ``[begin_s, end_s)``, each
        running ``plan`` (the start point of a time-of-day search)."""
        if not (isinstance(n_periods, (int, np.integer)) and 1 <= n_periods <= end_s - begin_s):
            raise PlanError(f"n_periods={short_repr(n_periods)}; expected a whole number from 1 "
                            f"to the window's {end_s - begin_s} seconds")
        starts = np.linspace(begin_s, end_s, int(n_periods) + 1)[:-1].round().astype(int)
        return cls(tuple(Period(int(s), plan) for s in starts))

    @classmethod
    def from_dict(cls, data: Mapping) -> PlanSchedule:
        if not isinstance(data, Mapping):
            raise PlanError(f"a schedule must be a JSON object, got {type(data).__name__}")
        if data.get("format") != SCHEDULE_FORMAT:
            raise PlanError(f"field 'format' is {short_repr(data.get('format'))}; expected "
                            f"{SCHEDULE_FORMAT!r}")
        _check_keys(data, _SCHEDULE_KEYS, "schedule", optional=("metadata",))
        periods = data["periods"]
        if not isinstance(periods, list) or not periods:
            raise PlanError("field 'periods' must be a non-empty list of {start_s, plan}")
        out = []
        for k, p in enumerate(periods):
            if not isinstance(p, Mapping):
                raise PlanError(f"period {k}: expected an object {{start_s, plan}}, got "
                                f"{short_repr(p)}")
            _check_keys(p, _PERIOD_KEYS, f"period {k}")
            try:
                plan = SignalPlan.from_dict(p["plan"])
            except PlanError as err:
                raise PlanError(f"period {k}: {err}") from None
            out.append(Period(p["start_s"], plan))
        metadata = data.get("metadata", {})
        if not isinstance(metadata, Mapping):
            raise PlanError(f"field 'metadata' must be an object, got {short_repr(metadata)}")
        return cls(tuple(out), dict(metadata))

    @classmethod
    def from_json(cls, text: str) -> PlanSchedule:
        try:
            data = json.loads(text)
        except (ValueError, RecursionError) as err:
            raise PlanError(f"schedule JSON is malformed: {err}") from None
        return cls.from_dict(data)

    @classmethod
    def load(cls, path: str | os.PathLike) -> PlanSchedule:
        try:
            return cls.from_json(Path(path).read_text())
        except UnicodeDecodeError as err:
            raise PlanError(f"{path}: not a schedule JSON file (not UTF-8: {err})") from None
        except PlanError as err:
            raise PlanError(f"{path}: {err}") from None

    # -- views -------------------------------------------------------------------------------
    def __len__(self) -> int:
        return len(self.periods)

    @property
    def first_plan(self) -> SignalPlan:
        """The first period's plan: the env's base plan (warm-up, offsets, decision interval)."""
        return self.periods[0].plan

    @property
    def starts_s(self) -> tuple[int, ...]:
        return tuple(int(p.start_s) for p in self.periods)

    def period_index(self, time_s: float) -> int:
        """The period in force at ``time_s`` (the first one before its start)."""
        return max(0, int(np.searchsorted(self.starts_s, time_s, side="right")) - 1)

    def plan_at(self, time_s: float) -> SignalPlan:
        return self.periods[self.period_index(time_s)].plan

    def to_vector(self) -> np.ndarray:
        """Every period's greens, concatenated in period order (seconds)."""
        return np.concatenate([p.plan.to_vector() for p in self.periods])

    # -- what runs when ----------------------------------------------------------------------
    def switch_times(self, decision_times_s: Sequence[int], decision_s: int, begin_s: int,
                     end_s: int) -> dict[str, list[tuple[int, int]]]:
        """Per intersection, ``(time_s, period)`` for each time it starts another period's plan
        (one with other greens than the running one's).

        The env's semantics replayed without a simulation: ``decision_times_s`` are the env's
        decision boundaries (``env.decision_times_s``), each lasting ``decision_s`` (the last
        one lasts to ``end_s``, the remaining seconds running what was handed last); the first
        plan's cycles start at ``begin_s + offset_s + k C_j``.
        """
        out: dict[str, list[tuple[int, int]]] = {}
        times = [int(t) for t in decision_times_s]
        for first in self.first_plan:
            j = first.tls_id
            start, running, switches = begin_s + first.offset_s, first, []
            for m, t in enumerate(times):
                k = self.period_index(t)
                s = t + (start - t) % running.cycle_s  # the running program's next cycle start
                until = times[m] + decision_s if m + 1 < len(times) else end_s
                if s < until:  # the handed plan starts in this interval
                    handed = self.periods[k].plan[j]
                    if handed.phases != running.phases:  # another timing (not only offset)
                        switches.append((int(s), k))
                        running = handed
                    start = s
            out[j] = switches
        return out

    # -- export ------------------------------------------------------------------------------
    def to_dict(self) -> dict:
        return {"format": SCHEDULE_FORMAT, "metadata": dict(self.metadata),
                "periods": [{"start_s": int(p.start_s), "plan": p.plan.to_dict()}
                            for p in self.periods]}

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), indent=2)

    def save(self, path: str | os.PathLike) -> Path:
        """Write the schedule as JSON, atomically."""
        return atomic_write_text(path, self.to_json() + "\n")

    def to_sumo_additional(self, decision_times_s: Sequence[int], decision_s: int,
                           begin_s: int, end_s: int) -> str:
        """Every period's static programs and one ``<WAUT>`` per intersection switching them
        when the env does (arguments as :meth:`switch_times`); see the module docstring."""
        switches = self.switch_times(decision_times_s, decision_s, begin_s, end_s)
        first = self.first_plan
        lines = [f"    <!-- time-of-day schedule: {len(self)} periods from "
                 f"{list(self.starts_s)} s; programs tod0..tod{len(self) - 1} -->"]
        # the later periods first: the program loaded last (tod0) is the one running at start
        for k in range(len(self) - 1, 0, -1):
            used = [(j, s) for j, sw in switches.items() for s, kk in sw if kk == k]
            if used:
                plan = self.periods[k].plan
                # offsets: each intersection's switch time (green 1 starts there); a period an
                # intersection starts twice cannot happen (periods run in order)
                lines += tl_logic_elements([plan[j] for j, _ in used], f"tod{k}",
                                           {j: s % plan[j].cycle_s for j, s in used})
        lines += tl_logic_elements(first, "tod0", {p.tls_id: (begin_s + p.offset_s) % p.cycle_s
                                                   for p in first})
        for j, sw in switches.items():
            if not sw:
                continue
            wid = quoteattr(f"tod-{j}")
            lines.append(f"    <WAUT id={wid} refTime=\"0\" startProg=\"tod0\">")
            lines += [f"        <wautSwitch time=\"{s}\" to=\"tod{k}\"/>" for s, k in sw]
            lines.append("    </WAUT>")
            lines.append(f"    <wautJunction wautID={wid} junctionID={quoteattr(j)}/>")
        return additional_file(lines)

    def write_sumo_additional(self, path: str | os.PathLike, decision_times_s: Sequence[int],
                              decision_s: int, begin_s: int, end_s: int) -> Path:
        """Write :meth:`to_sumo_additional` to ``path`` atomically."""
        return atomic_write_text(path, self.to_sumo_additional(decision_times_s, decision_s,
                                                               begin_s, end_s))


def is_schedule_file(path: str | os.PathLike) -> bool:
    """Whether ``path`` holds a schedule's JSON (by its ``format``); an unreadable file is no
    schedule (:meth:`SignalPlan.load` then says what is wrong with it)."""
    try:
        data = json.loads(Path(path).read_text())
    except (OSError, ValueError, UnicodeDecodeError, RecursionError):
        return False
    return isinstance(data, dict) and data.get("format") == SCHEDULE_FORMAT


def load_plan_or_schedule(text: str) -> SignalPlan | PlanSchedule:
    """A plan or a schedule from JSON text, by its ``format`` field."""
    try:
        fmt = json.loads(text).get("format") if text.lstrip().startswith("{") else None
    except (ValueError, RecursionError, AttributeError):
        fmt = None
    return PlanSchedule.from_json(text) if fmt == SCHEDULE_FORMAT else SignalPlan.from_json(text)
