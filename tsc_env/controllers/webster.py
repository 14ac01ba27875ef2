"""Webster's method: the textbook fixed-time plan from measured flows and saturation flows.

For intersection j with phases i = 1..n, lost time L_j (its transitions) and critical flow ratios
y_i = max over the lanes served by green i of q_lane / s_lane (flow over saturation flow; a lane
that has right of way in k greens counts q / (k s) in each, so that Y counts its demand once), with
Y_j = sum_i y_i:

    C_j = (1.5 L_j + 5) / (1 - Y_j)              Webster's optimum cycle (seconds)
    g_ij = (C - L_j) * y_i / Y_j                  greens proportional to the critical ratios

In shared-cycle mode the network runs the largest C_j (the critical intersection sets the cycle),
clipped to what every intersection can run; each intersection's greens are then split by its own
ratios and projected onto its bounds. A lane counts as served by green i when one of its links has
right of way (``G``) in that phase (permissive ``g`` if it has no ``G`` anywhere). Flows come from
a calibration run of the current plan (SUMO's ``laneData`` ``entered`` + ``departed`` counts over
the window, so that vehicles inserted on an approach count too).
"""

from __future__ import annotations

import subprocess
import tempfile
import xml.etree.ElementTree as ET
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from tsc_env.network import IntersectionLayout, read_layouts
from tsc_env.plan import IntersectionProgram, SignalPlan
from tsc_env.scenarios import Scenario, get_scenario
from tsc_env.simulation import sumo_binary

SATURATION_FLOW_VPH = 1800.0
"""Default saturation flow per lane, vehicles per hour of green (textbook value)."""


def served_lanes(program: IntersectionProgram, layout: IntersectionLayout) -> list[set[str]]:
    """For each green, the incoming lanes it serves (see module docstring)."""
    out = []
    major: dict[str, set[int]] = {}
    for i, k in enumerate(program.green_indices):
        state = program.phases[k].state
        for link in layout.links:
            if link.index < len(state) and state[link.index] == "G":
                major.setdefault(link.in_lane, set()).add(i)
    for i, k in enumerate(program.green_indices):
        state = program.phases[k].state
        lanes = set()
        for link in layout.links:
            if link.index >= len(state):
                continue
            ch = state[link.index]
            if (ch == "G" and i in major.get(link.in_lane, ())) or (
                    ch == "g" and link.in_lane not in major):
                lanes.add(link.in_lane)
        out.append(lanes)
    return out


def critical_ratios(program: IntersectionProgram, layout: IntersectionLayout,
                    lane_flow_vph: Mapping[str, float],
                    saturation_vph: float = SATURATION_FLOW_VPH) -> np.ndarray:
    """y_i per green: max over its served lanes of q / s, a lane served by k greens counting
    q / (k s) in each (its demand is met over all of them, so Y counts it once)."""
    served = served_lanes(program, layout)
    k = {}
    for lanes in served:
        for ln in lanes:
            k[ln] = k.get(ln, 0) + 1
    ys = [max((lane_flow_vph.get(ln, 0.0) / (saturation_vph * k[ln]) for ln in lanes),
              default=0.0) for lanes in served]
    return np.asarray(ys, float)


def webster_cycle_s(lost_time_s: float, y_total: float, max_cycle_s: float = 180.0) -> float:
    """Webster's optimum cycle (1.5 L + 5) / (1 - Y); ``max_cycle_s`` when Y >= 1."""
    if y_total >= 1.0:
        return max_cycle_s
    return min(max_cycle_s, (1.5 * lost_time_s + 5.0) / (1.0 - y_total))


def webster_plan(base: SignalPlan, layouts: Mapping[str, IntersectionLayout],
                 lane_flow_vph: Mapping[str, float], saturation_vph: float = SATURATION_FLOW_VPH,
                 shared: bool = True, max_cycle_s: float = 180.0) -> SignalPlan:
    """Webster's plan on ``base``'s structure for the given lane flows (vehicles/hour)."""
    ratios = {p.tls_id: critical_ratios(p, layouts[p.tls_id], lane_flow_vph, saturation_vph)
              for p in base}
    cycles = {p.tls_id: webster_cycle_s(p.lost_time_s, ratios[p.tls_id].sum(), max_cycle_s)
              for p in base}
    lo, hi = base.shared_cycle_range_s
    greens = {}
    for p in base:
        c = max(cycles.values()) if shared else cycles[p.tls_id]
        c = round(float(np.clip(c, lo, hi) if shared else np.clip(c, *p.cycle_range_s)))
        y = ratios[p.tls_id]
        share = y / y.sum() if y.sum() > 0 else np.full(p.n_greens, 1.0 / p.n_greens)
        greens[p.tls_id] = p.project(share * (c - p.lost_time_s), c)
    return base.with_greens(greens)


def measure_lane_flows(scenario: str | Scenario, plan: SignalPlan | None = None,
                       seed: int = 0) -> dict[str, float]:
    """Calibration run (plain SUMO): vehicles entering each lane per hour over the window."""
    sc = get_scenario(scenario)
    plan = plan or sc.current_plan()
    files = sc.files()
    with tempfile.TemporaryDirectory(prefix="tsc-webster-") as tmp:
        tmp = Path(tmp)
        plan_add = plan.write_sumo_additional(tmp / "plan.add.xml", align_to_s=sc.begin_s)
        out = tmp / "lanes.xml"
        (tmp / "meandata.add.xml").write_text(
            f'<additional><laneData id="cal" file="{out}" begin="{sc.begin_s}" '
            f'end="{sc.end_s}" excludeEmpty="true"/></additional>')
        cmd = [sumo_binary(), "-n", files.net_file, "-r", ",".join(files.route_files),
               "-a", ",".join([*files.additional_files, str(plan_add),
                               str(tmp / "meandata.add.xml")]),
               "--begin", str(sc.start_s), "--end", str(sc.end_s), "--seed", str(seed),
               "--step-length", "1", "--no-step-log", "true", "--no-warnings", "true"]
        proc = subprocess.run(cmd, capture_output=True, text=True)
        if proc.returncode != 0:
            raise RuntimeError(f"Webster calibration run failed: {proc.stderr.strip()}")
        hours = (sc.end_s - sc.begin_s) / 3600.0
        flows = {}
        for lane in ET.parse(out).getroot().iter("lane"):
            # vehicles that drove onto the lane plus those inserted on it (source edges)
            flows[lane.get("id")] = (float(lane.get("entered", 0))
                                     + float(lane.get("departed", 0))) / hours
    return flows


def webster_for_scenario(scenario: str | Scenario, seed: int = 0,
                         saturation_vph: float = SATURATION_FLOW_VPH) -> SignalPlan:
    """Calibrate on the current plan (``seed``), then Webster's shared-cycle plan."""
    sc = get_scenario(scenario)
    base = sc.current_plan()
    flows = measure_lane_flows(sc, base, seed)
    return webster_plan(base, read_layouts(sc.files().net_file, base.tls_ids), flows,
                        saturation_vph)


__all__ = ["SATURATION_FLOW_VPH", "critical_ratios", "measure_lane_flows", "served_lanes",
           "webster_cycle_s", "webster_for_scenario", "webster_plan"]

