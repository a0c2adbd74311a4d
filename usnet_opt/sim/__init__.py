"""UED models, the monitoring mechanism, the time-stepped simulator and its metrics, and
:func:`~usnet_opt.sim.planning.plan_with`, which plans with any method (a controller is flown)."""

from usnet_opt.sim.planning import ControllerPlanner, as_planner, plan_with
from usnet_opt.sim.simulator import SimulationResult, simulate
from usnet_opt.sim.ued import (
    DestructionEvent,
    Scenario,
    destroy_breaking,
    destroy_random,
    destroy_region,
    load_scenario_file,
    load_scenarios,
    scenario_by_name,
)

__all__ = [
    "SimulationResult",
    "simulate",
    "ControllerPlanner",
    "as_planner",
    "plan_with",
    "DestructionEvent",
    "Scenario",
    "destroy_breaking",
    "destroy_random",
    "destroy_region",
    "load_scenario_file",
    "load_scenarios",
    "scenario_by_name",
]
