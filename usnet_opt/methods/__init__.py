"""Restoration methods, one module each, behind ``methods.base``; found by name in the registry."""

from usnet_opt.methods.base import Controller, Observation, Plan, Planner, PlannerController
from usnet_opt.methods.registry import available_methods, get_method, register_method

__all__ = [
    "Controller",
    "Observation",
    "Plan",
    "Planner",
    "PlannerController",
    "available_methods",
    "get_method",
    "register_method",
]
