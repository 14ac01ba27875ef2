"""The baselines as registered controllers (registered by :mod:`tsc_env.controllers`).

========================= ====================================================================
spec                      what
========================= ====================================================================
``current``               today's fixed-time plan (the net's own timing: offsets, cycles)
``webster``               Webster's plan from a calibration run of the current plan (seed 0)
``webster:greenwave``     the same plan with green-wave offsets along the longest corridor
``max-pressure``          each cycle's splits follow the greens' pressures (cycle-based)
``actuated``              SUMO's actuated control (programs switched to ``actuated``)
``delay-based``           SUMO's delay-based actuated control (type ``delay_based``)
``sotl``                  self-organizing traffic lights, cycle-based (``sotl:THETA[,GAIN]``)
``random``                uniform greens within the bounds (seeded)
``plan:PATH``             a fixed-time plan JSON (e.g. the NES result), or a time-of-day
                          schedule JSON (``tsc search --periods K``), run per period
``bounded-pressure``      the base plan plus ``delta tanh((p_g - mean p) / scale)`` per green
                          (``:plan=PATH,delta=S,scale=V``; :mod:`~.bounded_pressure`)
``cycle-adaptation``      SUMO's ``tlsCycleAdaptation.py`` plan from the demand (routed with
                          seed 0); ``:unified`` one cycle for all, ``:coordinated`` that with
                          ``tlsCoordinator.py``'s offsets (:mod:`~.sumo_tools`)
========================= ====================================================================

``tsc_algos`` adds ``policy:PATH`` and ``policy-nofallback:PATH`` (trained controllers) through
the ``tsc.controllers`` entry points; any ``module:callable`` is a third-party agent.
"""

from __future__ import annotations

from tsc_env.controllers.bounded_pressure import bounded_pressure_controller
from tsc_env.controllers.policies import (
    MaxPressurePolicy,
    RandomPolicy,
    ScheduledPlanPolicy,
    schedule_env_kwargs,
)
from tsc_env.controllers.registry import Controller, register_controller
from tsc_env.plan import SignalPlan
from tsc_env.plan.schedule import PlanSchedule, is_schedule_file

BASELINES = ("current", "webster", "max-pressure", "actuated", "random")
"""The baselines ``tsc bench`` runs by default."""


def _no_arg(name: str, arg: str | None) -> None:
    if arg is not None:
        raise ValueError(f"controller {name!r} takes no argument; got {name}:{arg}")


def _current(arg: str | None) -> Controller:
    _no_arg("current", arg)
    return Controller("current", plan=lambda sc: sc.current_plan())


def _webster_plan(scenario) -> SignalPlan:
    from tsc_env.controllers.webster import webster_for_scenario

    return webster_for_scenario(scenario, seed=0)


def _webster_greenwave_plan(scenario) -> SignalPlan:
    from tsc_env.controllers.webster import webster_greenwave_for_scenario

    return webster_greenwave_for_scenario(scenario, seed=0)


def _webster(arg: str | None) -> Controller:
    if arg == "greenwave":
        return Controller("webster:greenwave", plan=_webster_greenwave_plan)
    if arg is not None:
        raise ValueError(f"controller 'webster' takes no argument or 'greenwave'; got "
                         f"webster:{arg}")
    return Controller("webster", plan=_webster_plan)


_webster.usage = "webster[:greenwave]"


def _max_pressure(arg: str | None) -> Controller:
    _no_arg("max-pressure", arg)
    return Controller("max-pressure", make_policy=MaxPressurePolicy,
                      env_kwargs={"observation": "pressure"})


def _run_actuated(scenario, seed):
    from tsc_env.controllers.actuated import run_actuated

    return run_actuated(scenario, seed)


def _actuated(arg: str | None) -> Controller:
    _no_arg("actuated", arg)
    return Controller("actuated", outside_env=_run_actuated)


def _run_delay_based(scenario, seed):
    from tsc_env.controllers.actuated import run_delay_based

    return run_delay_based(scenario, seed)


def _delay_based(arg: str | None) -> Controller:
    _no_arg("delay-based", arg)
    return Controller("delay-based", outside_env=_run_delay_based)


def _sotl(arg: str | None) -> Controller:
    from functools import partial

    from tsc_env.controllers.sotl import SOTLPolicy, parse_sotl_arg

    theta, gain = parse_sotl_arg(arg)
    return Controller("sotl" if arg is None else f"sotl:{arg}",
                      make_policy=partial(SOTLPolicy, theta=theta, gain=gain),
                      env_kwargs={"observation": "default", "cycle": "own"})


_sotl.usage = "sotl[:THETA[,GAIN]]"


def _random(arg: str | None) -> Controller:
    _no_arg("random", arg)
    return Controller("random", make_policy=RandomPolicy)


def _cycle_adaptation(arg: str | None) -> Controller:
    from functools import partial

    from tsc_env.controllers.sumo_tools import MODES, cycle_adaptation_plan

    mode = arg or "own"
    if mode not in MODES[1:] and arg is not None:
        raise ValueError(f"controller 'cycle-adaptation' takes no argument, 'unified' or "
                         f"'coordinated'; got cycle-adaptation:{arg}")
    return Controller("cycle-adaptation" + (f":{arg}" if arg else ""),
                      plan=partial(cycle_adaptation_plan, mode=mode, seed=0))


_cycle_adaptation.usage = "cycle-adaptation[:unified|:coordinated]"


def _plan(path: str | None) -> Controller:
    if not path:
        raise ValueError("controller 'plan' needs a plan JSON file: plan:PATH")
    if is_schedule_file(path):  # a time-of-day schedule runs as a fixed-time controller
        schedule = PlanSchedule.load(path)
        kwargs = schedule_env_kwargs(schedule)
        return Controller(f"plan:{path}", plan=lambda sc: kwargs["plan"],
                          make_policy=lambda env: ScheduledPlanPolicy(schedule, env),
                          env_kwargs={k: v for k, v in kwargs.items() if k != "plan"})
    return Controller(f"plan:{path}", plan=lambda sc: SignalPlan.load(path))


_plan.usage = "plan:PATH"


def register_builtins() -> None:
    """Register the baselines and ``plan:PATH`` (idempotent)."""
    for name, factory in (("current", _current), ("webster", _webster),
                          ("max-pressure", _max_pressure), ("actuated", _actuated),
                          ("random", _random), ("plan", _plan),
                          ("bounded-pressure", bounded_pressure_controller),
                          ("delay-based", _delay_based), ("sotl", _sotl),
                          ("cycle-adaptation", _cycle_adaptation)):
        register_controller(name, factory, builtin=True)
