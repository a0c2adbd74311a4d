"""The catalogue finds the experiments from their own modules' declarations (issue 31): nothing else
lists them, and a declaration says everything the report and the manifest read."""

from __future__ import annotations

import ast
from dataclasses import fields
from pathlib import Path

import numpy as np
import pytest

import validation.experiments as package
from usnet_opt.errors import InvalidParameterError
from usnet_opt.hashing import indices_sha256, positions_sha256
from validation.experiments import comparison_experiments, declaration_of, declarations, experiment_names
from validation.experiments.base import INSTANCE_KIND_CHOICES, Experiment, InstanceHashes
from validation.experiments.one_off import EXPERIMENT as ONE_OFF
from validation.experiments.one_off import Record as OneOffRecord


def _modules_declaring_an_experiment() -> list[str]:
    """The package's modules with a top-level ``EXPERIMENT = ...``, read from their source."""
    found = []
    for path in sorted(Path(package.__file__).parent.glob("*.py")):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        if any(isinstance(node, ast.Assign) and any(getattr(t, "id", None) == "EXPERIMENT" for t in node.targets)
               for node in tree.body):
            found.append(f"validation.experiments.{path.stem}")
    return found


def test_every_module_that_declares_an_experiment_is_found_in_its_order():
    found = declarations()
    assert sorted(declaration.specs[0].function.split(":")[0] for declaration in found) == _modules_declaring_an_experiment()
    assert [declaration.order for declaration in found] == sorted(declaration.order for declaration in found)
    assert experiment_names() == [name for declaration in found for name in declaration.names]
    assert all(declaration.instance_kind in INSTANCE_KIND_CHOICES for declaration in found)


def test_declarations_name_what_the_report_and_the_manifest_read():
    assert declaration_of("fig11") is ONE_OFF and ONE_OFF.figures == ("reports.one_off_figures:FIGURE_11",)
    assert declaration_of("limits") is declaration_of("morphica")
    assert comparison_experiments() == ("fig11", "fig12", "fig15_16", "gaps", "morphica")
    assert declaration_of("gaps").items == ("rows", "planner") and declaration_of("fig12").items == ("traces", "label")
    assert {d.section.key for d in declarations() if d.section} == {"scale", "mdsg", "morphica"}


def test_a_declaration_refuses_what_it_cannot_mean():
    with pytest.raises(InvalidParameterError, match="instance_kind"):
        Experiment(ONE_OFF.specs, ONE_OFF.build_trials, order=1, instance_kind="rebuilt")
    with pytest.raises(InvalidParameterError, match="specs"):
        Experiment((), ONE_OFF.build_trials, order=1)
    with pytest.raises(InvalidParameterError, match="compares_methods"):
        Experiment(ONE_OFF.specs, ONE_OFF.build_trials, order=1, compares_methods=("fig12",))


def test_instance_hashes_are_the_toolkits_encodings_and_round_trip_in_a_record():
    rng = np.random.default_rng(3)
    swarm = rng.uniform(0, 500, (6, 3))
    hashes = InstanceHashes.of(swarm, np.array([4, 1]), swarm[[0, 2, 3, 5]])
    assert hashes == InstanceHashes(positions_sha256(swarm), positions_sha256(swarm[[0, 2, 3, 5]]), indices_sha256([1, 4]), 2)
    assert InstanceHashes.from_dict(hashes.to_dict()) == hashes
    # nested in an experiment's record, it comes back typed from the stored dict
    stored = {item.name: None for item in fields(OneOffRecord)}
    record = OneOffRecord.from_dict({**stored, "instance": hashes.to_dict()})
    assert record.instance == hashes
