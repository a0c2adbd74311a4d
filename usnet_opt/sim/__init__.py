"""UED models, the monitoring mechanism, the time-stepped simulator and its metrics."""

from usnet_opt.sim.simulator import SimulationResult, controller_plan, simulate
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
    "controller_plan",
    "DestructionEvent",
    "Scenario",
    "destroy_breaking",
    "destroy_random",
    "destroy_region",
    "load_scenario_file",
    "load_scenarios",
    "scenario_by_name",
]
