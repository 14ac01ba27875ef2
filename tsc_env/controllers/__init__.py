"""Controllers: baselines (fixed-time plans, Webster, max-pressure, SUMO actuated, random) and the
registry that resolves a spec string to one (see :mod:`tsc_env.controllers.registry`).

``get_controller("webster")``, ``get_controller("plan:runs/nes/plan.json")``,
``get_controller("mypkg.agents:make_policy")``; a package adds its own with
:func:`register_controller` or an entry point of the group ``tsc.controllers``.
"""

from tsc_env.controllers.actuated import actuated_additional, run_actuated
from tsc_env.controllers.builtin import BASELINES, register_builtins
from tsc_env.controllers.policies import FixedTimePolicy, MaxPressurePolicy, RandomPolicy
from tsc_env.controllers.registry import (
    ENTRY_POINT_GROUP,
    Controller,
    ControllerError,
    available_controllers,
    fixed_time_plan,
    get_controller,
    register_controller,
)
from tsc_env.controllers.webster import webster_for_scenario, webster_plan

register_builtins()

__all__ = [
    "BASELINES",
    "ENTRY_POINT_GROUP",
    "Controller",
    "ControllerError",
    "FixedTimePolicy",
    "MaxPressurePolicy",
    "RandomPolicy",
    "actuated_additional",
    "available_controllers",
    "fixed_time_plan",
    "get_controller",
    "register_controller",
    "run_actuated",
    "webster_for_scenario",
    "webster_plan",
]
