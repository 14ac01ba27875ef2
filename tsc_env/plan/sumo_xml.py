"""SUMO ``<tlLogic>`` additional files from plans: the one writer of signal programs.

Plain ``sumo -a FILE`` loads what this writes: a fixed-time plan as ``static`` programs (the NES
result a traffic engineer takes away, the env's base plan) or the same phase sequences as
``actuated`` programs whose greens stretch between their bounds (SUMO's actuated baseline).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import Protocol
from xml.sax.saxutils import quoteattr


class _Phase(Protocol):
    state: str
    duration_s: int


class _Program(Protocol):
    tls_id: str
    phases: tuple[_Phase, ...]
    green_indices: tuple[int, ...]
    min_green_s: tuple[int, ...]
    max_green_s: tuple[int, ...]


PROGRAM_TYPES = ("static", "actuated")


def tl_logic_additional(programs: Iterable[_Program], program_id: str = "tsc",
                        offsets_s: Mapping[str, int] | None = None,
                        program_type: str = "static") -> str:
    """One ``<tlLogic>`` per program, in an ``<additional>`` file.

    Args:
        programs: the intersections' programs (a :class:`~tsc_env.plan.SignalPlan` iterates
            over them), phases in cycle order starting with green 1.
        program_id: SUMO's programID of every written program.
        offsets_s: per intersection, SUMO's ``offset`` attribute (seconds; default 0): a static
            program runs as if it had started at time ``offset``.
        program_type: ``"static"`` (fixed durations) or ``"actuated"`` (each green gets
            ``minDur``/``maxDur`` = its bounds; transitions stay fixed).
    """
    return additional_file(tl_logic_elements(programs, program_id, offsets_s, program_type))


def additional_file(elements: Iterable[str]) -> str:
    """An ``<additional>`` file holding ``elements`` (lines of XML, already indented)."""
    return "\n".join(["<?xml version=\"1.0\" encoding=\"UTF-8\"?>",
                      "<!-- Signal programs written by tsc. Load with: sumo -a FILE -->",
                      "<additional>", *elements, "</additional>"]) + "\n"


def tl_logic_elements(programs: Iterable[_Program], program_id: str = "tsc",
                      offsets_s: Mapping[str, int] | None = None,
                      program_type: str = "static") -> list[str]:
    """The ``<tlLogic>`` elements of :func:`tl_logic_additional`, as indented lines."""
    if program_type not in PROGRAM_TYPES:
        raise ValueError(f"program_type={program_type!r}; valid: {PROGRAM_TYPES}")
    offsets_s = offsets_s or {}
    lines = []
    for p in programs:
        lines.append(f"    <tlLogic id={quoteattr(p.tls_id)} programID={quoteattr(program_id)}"
                     f" type=\"{program_type}\" offset=\"{int(offsets_s.get(p.tls_id, 0))}\">")
        for k, ph in enumerate(p.phases):
            attrs = f"duration=\"{ph.duration_s}\" state={quoteattr(ph.state)}"
            comment = ""
            if k in p.green_indices:
                i = p.green_indices.index(k)
                comment = f" <!-- green {i + 1} -->"
                if program_type == "actuated":
                    attrs += f" minDur=\"{p.min_green_s[i]}\" maxDur=\"{p.max_green_s[i]}\""
            lines.append(f"        <phase {attrs}/>{comment}")
        lines.append("    </tlLogic>")
    return lines
