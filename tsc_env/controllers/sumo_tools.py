"""The plans SUMO's own tools make: the baselines a SUMO user already has.

``tools/tlsCycleAdaptation.py`` computes, per light, Webster's cycle and green splits from the
demand (its critical flows per phase over the first hour from ``--begin``), keeping the
program's phase sequence; ``tools/tlsCoordinator.py`` then sets the offsets along the main
routes of that demand (a green wave along each light pair's most used connection). Both read
``<vehicle>`` elements with their routes, so the scenario's demand (flows, trips) is routed once
first with ``duarouter`` on the given SUMO seed. This module runs the three as SUMO documents
them (their own defaults, with the scenario's window as the period) and reads the
``<tlLogic>`` they write back into a :class:`~tsc_env.plan.SignalPlan` on the scenario's
programs, so the env runs it like any fixed-time plan:

========================================= =================================================
controller spec                            what
========================================= =================================================
``cycle-adaptation``                       tlsCycleAdaptation's plan (each light on its own
                                           Webster cycle, the net's offsets)
``cycle-adaptation:unified``               the same, every light on the longest of those
                                           cycles (the tool's ``--unified-cycle``; greens
                                           projected onto it where the kept transitions
                                           make the cycles differ)
``cycle-adaptation:coordinated``           the unified plan with tlsCoordinator's offsets
========================================= =================================================

The tools' greens replace the program's; the program's transitions are kept (the env runs the
network's yellow and all-red phases as they are: tlsCycleAdaptation is given the network's most
common yellow time, ``-y``, so on maps with one yellow time, such as RESCO's, its plan is
exactly the tool's). Each green's bounds widen to hold the tool's green where it lies outside
them. A light the tools leave out (no demand through it) keeps today's program.
"""

from __future__ import annotations

import math
import subprocess
import sys
import tempfile
import xml.etree.ElementTree as ET
from collections import Counter
from dataclasses import replace
from pathlib import Path

from tsc_env.plan import Phase, SignalPlan
from tsc_env.scenarios import Scenario, get_scenario
from tsc_env.simulation import sumo_binary, sumo_home

MODES = ("own", "unified", "coordinated")
"""``cycle-adaptation``'s forms: each light's own cycle, one unified cycle, and the unified plan
with tlsCoordinator's offsets."""


def _run(args: list[str], what: str) -> None:
    """Run a SUMO tool or binary; a failure raises ``RuntimeError`` with its last output."""
    done = subprocess.run(args, capture_output=True, text=True)
    if done.returncode != 0:
        tail = (done.stderr or done.stdout).strip().splitlines()[-5:]
        raise RuntimeError(f"{what} failed (exit {done.returncode}): {' | '.join(tail)}")


def routed_demand(scenario: Scenario, out: Path, seed: int = 0) -> Path:
    """The scenario's demand in its window as ``<vehicle>`` s with routes (``duarouter`` on SUMO
    seed ``seed``: the flows' random departures are drawn as a SUMO run of that seed would)."""
    files = scenario.files()
    routed = out / "routed.rou.xml"
    _run([sumo_binary("duarouter"), "-n", files.net_file,
          "--route-files", ",".join(files.route_files), "-o", str(routed),
          "--begin", str(scenario.begin_s - scenario.warmup_s), "--end", str(scenario.end_s),
          "--seed", str(int(seed)), "--no-step-log", "--no-warnings", "--ignore-errors"],
         f"duarouter on {scenario.name}")
    return routed


def read_tl_logics(path: str | Path) -> dict[str, tuple[int, list[Phase]]]:
    """``{tls_id: (offset_s, phases)}`` of every ``<tlLogic>`` in a SUMO additional file
    (``phases`` empty for an offset-only element). A fractional offset (tlsCoordinator writes
    hundredths) is read as its floor: what SUMO runs at 1-s steps (measured on SUMO 1.28, the
    env against plain ``sumo`` with the tools' files, tests/test_sumo_tools.py)."""
    out = {}
    for tl in ET.parse(path).getroot().iter("tlLogic"):
        phases = [Phase(p.get("state"), round(float(p.get("duration"))))
                  for p in tl.iter("phase")]
        out[tl.get("id")] = (math.floor(float(tl.get("offset", "0"))), phases)
    return out


def plan_from_tl_logics(base: SignalPlan, logics: dict[str, tuple[int, list[Phase]]],
                        align_to_s: int) -> SignalPlan:
    """``base`` with each light's greens and offset from ``logics`` (:func:`read_tl_logics`; the
    program's transitions kept). SUMO starts phase 0 at ``t = offset (mod C)``, so the plan's
    offset is ``(offset - align_to_s) mod C`` (the tools write the net's own offset where they
    set none). A light's phases must be the program's, state for state (``ValueError`` naming
    the light otherwise)."""
    programs = []
    for p in base:
        if p.tls_id not in logics:
            programs.append(p)
            continue
        offset, phases = logics[p.tls_id]
        if [ph.state for ph in phases] != [ph.state for ph in p.phases]:
            raise ValueError(f"light {p.tls_id!r}: the tool's phases "
                             f"{[ph.state for ph in phases]} are not the program's "
                             f"{[ph.state for ph in p.phases]}")
        greens = [phases[i].duration_s for i in p.green_indices]
        phases = [phases[k] if k in p.green_indices else ph for k, ph in enumerate(p.phases)]
        cycle = sum(ph.duration_s for ph in phases)
        programs.append(replace(
            p, phases=tuple(phases), offset_s=(offset - align_to_s) % cycle,
            min_green_s=tuple(min(lo, g) for lo, g in zip(p.min_green_s, greens)),
            max_green_s=tuple(max(hi, g) for hi, g in zip(p.max_green_s, greens))))
    return replace(base, programs=tuple(programs))


def yellow_s(plan: SignalPlan) -> int:
    """The most common duration of the plan's yellow phases (a ``y`` in the state), seconds
    (4, tlsCycleAdaptation's default, for a plan without one)."""
    durations = [ph.duration_s for p in plan for ph in p.phases if "y" in ph.state]
    return Counter(durations).most_common(1)[0][0] if durations else 4


def run_tools(scenario: Scenario, mode: str, out: Path, seed: int = 0) -> list[Path]:
    """Run the tools for ``mode`` into ``out``: the additional files they write, in the order
    ``sumo -a`` loads them (the programs, then tlsCoordinator's offsets)."""
    if mode not in MODES:
        raise ValueError(f"cycle-adaptation mode {mode!r}; valid: {list(MODES)}")
    tools = Path(sumo_home()) / "tools"  # SUMO_HOME exported too: the tools import sumolib
    out.mkdir(parents=True, exist_ok=True)
    routes = routed_demand(scenario, out, seed)
    net = scenario.files().net_file
    adapted = out / "cycle.add.xml"
    _run([sys.executable, str(tools / "tlsCycleAdaptation.py"), "-n", net, "-r", str(routes),
          "-b", str(scenario.begin_s), "-y", str(yellow_s(scenario.current_plan())),
          "-o", str(adapted)]
         + (["--unified-cycle"] if mode != "own" else []),
         f"tlsCycleAdaptation.py on {scenario.name} ({Path(net).name})")
    if mode != "coordinated":
        return [adapted]
    coordinated = out / "coordinated.add.xml"  # the offsets only: <tlLogic id offset/>
    _run([sys.executable, str(tools / "tlsCoordinator.py"), "-n", net, "-r", str(routes),
          "-a", str(adapted), "-o", str(coordinated)],
         f"tlsCoordinator.py on {scenario.name} ({Path(net).name})")
    return [adapted, coordinated]


def cycle_adaptation_plan(scenario: str | Scenario, mode: str = "own", seed: int = 0
                          ) -> SignalPlan:
    """The plan SUMO's tools make for ``scenario`` (module docstring), on its demand as SUMO
    seed ``seed`` draws it."""
    sc = get_scenario(scenario)
    base = sc.current_plan()
    with tempfile.TemporaryDirectory(prefix="tsc-sumo-tools-") as tmp:
        files = run_tools(sc, mode, Path(tmp), seed)
        logics = read_tl_logics(files[0])
        for path in files[1:]:  # later files set the offsets
            offsets = read_tl_logics(path)
            logics = {k: (offsets[k][0] if k in offsets else off, phases)
                      for k, (off, phases) in logics.items()}
    plan = plan_from_tl_logics(base, logics, sc.begin_s)
    if mode != "own" and plan.shared_cycle_s is None:
        # one cycle for all, as the tool meant: where the network's transitions differ from
        # the tool's uniform yellow the cycles it wrote differ by those seconds
        plan = plan.project(max(plan.cycles_s.values()))
    return replace(plan, metadata={**dict(base.metadata or {}),
                                   "source": f"SUMO tools ({mode}), demand seed {seed}"})
