"""Static facts of a SUMO net: its signal programs, their green phases and the lanes they control.

Read once with sumolib (no simulation needed). Green phases are the controllable ones: a state with
``G``/``g`` and no ``y`` (see :func:`is_green_state`); a user may override the list per
intersection. A program that starts with a transition is rotated to start at its first green, so
that a cycle is always "green 1, its transition, green 2, ...".

Offsets: SUMO starts a static program's first phase at every time ``t = offset (mod C)``
(measured on SUMO 1.28, independent of ``--begin``). A plan's ``offset_s`` counts from the time
it is aligned to (``align_to_s``, the scenario's begin), and from green 1, so the net's own offset
is read as ``(offset + durations of the phases rotated away - align_to_s) mod C``: the current
plan then runs exactly the net's own timing.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import sumolib

from tsc_env.plan import IntersectionProgram, Phase, PlanError, SignalPlan

BoundSpec = int | Mapping[str, int | Sequence[int]]

DEFAULT_MIN_GREEN_S = 5
"""Default lower bound of every green (seconds); widened to contain the current plan."""
DEFAULT_MAX_GREEN_S = 120
"""Default upper bound of every green (seconds); widened to contain the current plan."""


def is_green_state(state: str) -> bool:
    """A controllable green: some movement has right of way (G/g) and nothing shows yellow."""
    return ("G" in state or "g" in state) and "y" not in state.lower()


@dataclass(frozen=True)
class Link:
    """One controlled movement: signal index, incoming lane and outgoing lane."""

    index: int
    in_lane: str
    out_lane: str


@dataclass(frozen=True)
class IntersectionLayout:
    """The lanes an intersection controls.

    ``incoming_lanes`` are the lanes entering the intersection (each once, in signal-index order);
    ``lane_speed_mps`` and ``lane_length_m`` their speed limits and lengths.
    """

    tls_id: str
    incoming_lanes: tuple[str, ...]
    outgoing_lanes: tuple[str, ...]
    links: tuple[Link, ...]
    lane_speed_mps: Mapping[str, float]
    lane_length_m: Mapping[str, float]


@lru_cache(maxsize=16)
def _read_net(path: str, mtime: float) -> sumolib.net.Net:
    return sumolib.net.readNet(path, withPrograms=True, withInternal=True)


def read_net(net_file: str | os.PathLike) -> sumolib.net.Net:
    """sumolib's view of the net, cached per file and modification time."""
    path = os.fspath(net_file)
    if not os.path.exists(path):
        raise FileNotFoundError(f"net file not found: {path}")
    return _read_net(path, os.path.getmtime(path))


def signal_ids(net_file: str | os.PathLike) -> list[str]:
    """Ids of every traffic light with a program in the net, sorted."""
    return sorted(t.getID() for t in read_net(net_file).getTrafficLights() if t.getPrograms())


def _bound_for(spec: BoundSpec, tls_id: str, n: int, default: int, name: str) -> list[int]:
    value = spec.get(tls_id, default) if isinstance(spec, Mapping) else spec
    if isinstance(value, (int, float)):
        return [int(value)] * n
    values = [int(v) for v in value]
    if len(values) != n:
        raise PlanError(f"intersection {tls_id!r}: {name} has {len(values)} entries, "
                        f"the program has {n} greens")
    return values


def read_programs(
    net_file: str | os.PathLike,
    tls_ids: Sequence[str] | None = None,
    green_phases: Mapping[str, Sequence[int]] | None = None,
    min_green_s: BoundSpec = DEFAULT_MIN_GREEN_S,
    max_green_s: BoundSpec = DEFAULT_MAX_GREEN_S,
    program_id: str | None = None,
    align_to_s: int = 0,
) -> list[IntersectionProgram]:
    """The net's current fixed-time programs as :class:`IntersectionProgram` objects.

    Args:
        tls_ids: which lights (default: all with a program), in this order.
        green_phases: per-light override of the green phases' indices in the net's program.
        min_green_s / max_green_s: bounds in seconds, one value, or per light a value or a list
            (one per green). Bounds are widened so the current plan always lies inside them.
        program_id: which program of each light (default: the first one in the net).
        align_to_s: the time the offsets count from (the scenario's ``begin``): each program's
            ``offset_s`` is the time of its green 1 after ``align_to_s``, modulo its cycle, as
            the net runs it (SUMO's offset, shifted by the rotation to green 1).
    """
    net = read_net(net_file)
    tls_ids = list(tls_ids) if tls_ids is not None else signal_ids(net_file)
    green_phases = green_phases or {}
    out = []
    for tid in tls_ids:
        try:
            tls = net.getTLS(tid)
        except KeyError:
            raise PlanError(f"intersection {tid!r} is not a traffic light of {net_file}") from None
        programs = tls.getPrograms()
        if not programs:
            raise PlanError(f"intersection {tid!r} has no program in {net_file}")
        prog = programs[program_id] if program_id in programs else next(iter(programs.values()))
        raw = [Phase(p.state, round(float(p.duration))) for p in prog.getPhases()]
        if tid in green_phases:
            greens = sorted(int(i) for i in green_phases[tid])
            if not greens or any(not 0 <= i < len(raw) for i in greens):
                raise PlanError(f"intersection {tid!r}: green_phases {list(green_phases[tid])} "
                                f"must index its {len(raw)} phases")
        else:
            greens = [k for k, p in enumerate(raw) if is_green_state(p.state)]
        if not greens:
            raise PlanError(f"intersection {tid!r}: no green phase in its program")
        first = greens[0]
        phases = tuple(raw[first:] + raw[:first])
        greens = tuple((k - first) % len(raw) for k in greens)
        current = [phases[k].duration_s for k in greens]
        lo = _bound_for(min_green_s, tid, len(greens), DEFAULT_MIN_GREEN_S, "min_green_s")
        hi = _bound_for(max_green_s, tid, len(greens), DEFAULT_MAX_GREEN_S, "max_green_s")
        lo = [max(1, min(a, g)) for a, g in zip(lo, current)]
        hi = [max(b, g) for b, g in zip(hi, current)]
        cycle = sum(p.duration_s for p in raw)
        green1_s = round(float(prog.getOffset() or 0)) + sum(p.duration_s for p in raw[:first])
        offset = (green1_s - int(align_to_s)) % cycle if cycle > 0 else 0
        out.append(IntersectionProgram(tid, phases, greens, tuple(lo), tuple(hi), offset))
    return out


def read_plan(net_file: str | os.PathLike, **kwargs) -> SignalPlan:
    """The current plan: the net's static programs as a :class:`~tsc_env.plan.SignalPlan`
    (keyword arguments as :func:`read_programs`: which lights, green-phase overrides, bounds,
    ``align_to_s`` for the offsets). Its ``metadata["source"]`` is the net file's name, never
    its folder: plans and policies written from it carry no machine's path."""
    return SignalPlan(tuple(read_programs(net_file, **kwargs)),
                      {"source": Path(net_file).name})


def read_layouts(net_file: str | os.PathLike,
                 tls_ids: Sequence[str] | None = None) -> dict[str, IntersectionLayout]:
    """The controlled lanes of each light, from the net's connections."""
    net = read_net(net_file)
    tls_ids = list(tls_ids) if tls_ids is not None else signal_ids(net_file)
    layouts = {}
    for tid in tls_ids:
        conns = sorted(net.getTLS(tid).getConnections(), key=lambda c: c[2])
        links = tuple(Link(int(i), a.getID(), b.getID()) for a, b, i in conns)
        incoming = tuple(dict.fromkeys(link.in_lane for link in links))
        outgoing = tuple(dict.fromkeys(link.out_lane for link in links))
        lanes = {ln.getID(): ln for a, b, _ in conns for ln in (a, b)}
        layouts[tid] = IntersectionLayout(
            tid, incoming, outgoing, links,
            {k: float(v.getSpeed()) for k, v in lanes.items()},
            {k: float(v.getLength()) for k, v in lanes.items()},
        )
    return layouts


def network_edges(net_file: str | os.PathLike, internal: bool = False) -> list[str]:
    """Every road edge of the net (sorted), and junction-internal edges too if ``internal``."""
    net = read_net(net_file)
    return sorted(e.getID() for e in net.getEdges(withInternal=internal))


def lane_edge(lane_id: str) -> str:
    """The edge a lane belongs to (SUMO lane ids are ``<edge>_<index>``)."""
    return lane_id.rsplit("_", 1)[0]


def green_movements(program: IntersectionProgram,
                    layout: IntersectionLayout) -> tuple[tuple[tuple[int, int], ...], ...]:
    """Per green of ``program``: (incoming lane index, outgoing lane index) of every movement
    with right of way (``G`` or ``g``) in that phase, indices into the layout's lane tuples."""
    lin = {ln: i for i, ln in enumerate(layout.incoming_lanes)}
    lout = {ln: i for i, ln in enumerate(layout.outgoing_lanes)}
    out = []
    for k in program.green_indices:
        state = program.phases[k].state
        out.append(tuple((lin[link.in_lane], lout[link.out_lane]) for link in layout.links
                         if link.index < len(state) and state[link.index] in "Gg"))
    return tuple(out)


def through_next(edge):
    """The unique edge that sumolib ``edge``'s through connections (``dir="s"``) lead to, and
    those connections; ``(None, [])`` where there is none or more than one (the corridor walk of
    the green-wave offsets and of the time-space diagram)."""
    targets = {to: conns for to, conns in edge.getOutgoing().items()
               if any(c.getDirection() == "s" for c in conns)}
    if len(targets) != 1:
        return None, []
    (to, conns), = targets.items()
    return to, [c for c in conns if c.getDirection() == "s"]
