"""``arterial5``: a five-intersection arterial in an evening rush, like the paper's network.

Five signals J1..J5 west to east with 5, 3, 2, 2 and 2 green phases; the half hour 17:30-18:00
(63000-64800 s) after a 5-minute warm-up; a current plan with one common ~150-s cycle. The sources
are in ``data/arterial5``; ``docs/scenario-arterial5.md`` describes network, demand and plan.
"""

from __future__ import annotations

from pathlib import Path

from tsc_env.scenarios.base import BundledScenario

NETCONVERT_ARGS = (
    "--no-turnarounds", "true",
    "--tls.discard-simple", "false",
    "--offset.disable-normalization", "true",
)

ARTERIAL5 = BundledScenario(
    name="arterial5",
    env_id="tsc/Arterial5-v0",
    description="5-signal arterial (5,3,2,2,2 greens), evening rush 17:30-18:00, 150-s plan",
    begin_s=63000,
    end_s=64800,
    warmup_s=300,
    min_green_s=10,
    max_green_s=120,
    source_dir=str(Path(__file__).parent / "data" / "arterial5"),
    node_file="arterial5.nod.xml",
    edge_file="arterial5.edg.xml",
    connection_file="arterial5.con.xml",
    tllogic_file="arterial5.tll.xml",
    route_file_names=("arterial5.rou.xml",),
    netconvert_args=NETCONVERT_ARGS,
)
