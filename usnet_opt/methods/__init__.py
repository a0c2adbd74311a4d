"""Restoration methods, one module each, behind ``methods.base``; found by name in the registry.

Planning with any method, planner or controller, is :func:`usnet_opt.sim.planning.plan_with`.
"""

from usnet_opt.methods.base import Controller, MethodStyle, Observation, Plan, Planner, PlannerController, SolverOutcome
from usnet_opt.methods.registry import available_methods, get_method, method_style, register_method, unregister_method

__all__ = [
    "Controller",
    "MethodStyle",
    "Observation",
    "Plan",
    "Planner",
    "PlannerController",
    "SolverOutcome",
    "available_methods",
    "get_method",
    "method_style",
    "register_method",
    "unregister_method",
]
