"""Restoration methods, one module each, behind ``methods.base``; found by name in the registry.

Planning with any method, planner or controller, is :func:`usnet_opt.sim.planning.plan_with`.
"""

from usnet_opt.methods.base import Controller, MethodStyle, Observation, Plan, Planner, PlannerController
from usnet_opt.methods.solver_result import SolverResult, Status
from usnet_opt.methods.registry import available_methods, get_method, method_style, register_method, unregister_method

__all__ = [
    "Controller",
    "MethodStyle",
    "Observation",
    "Plan",
    "Planner",
    "PlannerController",
    "SolverResult",
    "Status",
    "available_methods",
    "get_method",
    "method_style",
    "register_method",
    "unregister_method",
]


def __getattr__(name: str):
    if name == "SolverOutcome":  # the last release's name (issue 31)
        from usnet_opt.methods.base import __getattr__ as deprecated

        return deprecated(name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
