"""Baseline controllers: fixed-time plans (current, Webster) and SUMO's actuated control."""

from tsc_env.controllers.actuated import actuated_additional, run_actuated
from tsc_env.controllers.webster import webster_for_scenario, webster_plan

__all__ = ["actuated_additional", "run_actuated", "webster_for_scenario", "webster_plan"]
