"""Subcommands of ``usnet-opt``: one module each, discovered by ``usnet_opt.cli``."""
