"""Fixed-time signal plans: the model, its projection math and its SUMO/JSON forms.

============================ ==================================================================
module                       what
============================ ==================================================================
:mod:`~tsc_env.plan.model`   :class:`Phase`, :class:`IntersectionProgram`, :class:`SignalPlan`
                             (greens, transitions, bounds, cycle), validated, with their lossless
                             JSON form
:mod:`~.projection`          the capped-simplex projection of one intersection's greens onto a
                             cycle and the sum-keeping rounding to whole seconds
:mod:`~.sumo_xml`            SUMO ``<tlLogic>`` additional files (static and actuated)
:mod:`~.schedule`            :class:`PlanSchedule`: time-of-day plans (one plan per period) and
                             their SUMO ``<WAUT>`` export
:mod:`~.errors`              :class:`PlanError`
============================ ==================================================================

Reading a net's own programs into a plan is :func:`tsc_env.network.read_plan` (the network
module imports this package, never the reverse).
"""

from tsc_env.plan.errors import PlanError
from tsc_env.plan.model import MAX_DURATION_S, PLAN_FORMAT, IntersectionProgram, Phase, SignalPlan
from tsc_env.plan.projection import (
    project_capped_simplex,
    project_whole_seconds,
    round_preserving_sum,
)
from tsc_env.plan.schedule import SCHEDULE_FORMAT, Period, PlanSchedule, load_plan_or_schedule
from tsc_env.plan.sumo_xml import tl_logic_additional

__all__ = [
    "MAX_DURATION_S",
    "PLAN_FORMAT",
    "SCHEDULE_FORMAT",
    "IntersectionProgram",
    "Period",
    "Phase",
    "PlanError",
    "PlanSchedule",
    "SignalPlan",
    "load_plan_or_schedule",
    "project_capped_simplex",
    "project_whole_seconds",
    "round_preserving_sum",
    "tl_logic_additional",
]
