"""A trial's key changes exactly with what determines the trial."""

import dataclasses
import json

import pytest
import yaml

from rrg_cli.experiments.config import load_experiment
from rrg_cli.experiments.trial import object_inputs, trial_key
from rrg_cli.store.keys import SCHEMA_VERSIONS


@pytest.fixture
def spec(write_experiment):
    return load_experiment(write_experiment({"objects": ["box"], "strategies": [{"strategy": "rrg-info", "horizon": 2}],
                                             "seeds": {"count": 1, "first": 3}, "backend": "geometric"})).trials[0]


INPUTS = {"object": {"name": "box", "mass": 0.3}, "mesh": "m" * 64, "omega": {"goal": "a" * 64, "info1": "b" * 64},
          "robot": "r" * 64, "hand": "h" * 64}


def _planner(spec, **search):
    p = json.loads(spec.planner)
    p["search"].update(search)
    return json.dumps(p)


@pytest.mark.parametrize("change", [
    {"strategy": "rrg-goal"}, {"horizon": 3}, {"leaf": "entropy"}, {"delta": 0.05}, {"uncertainty": "low"},
    {"backend": "pybullet"}, {"seed": 4},
])
def test_each_spec_field_changes_the_key(spec, change):
    assert trial_key(dataclasses.replace(spec, **change), INPUTS) != trial_key(spec, INPUTS)


@pytest.mark.parametrize("where, value", [
    ("object", {"name": "box", "mass": 0.31}), ("mesh", "n" * 64), ("omega", {"goal": "c" * 64, "info1": "b" * 64}),
    ("robot", "s" * 64), ("hand", "i" * 64),
])
def test_each_input_changes_the_key(spec, where, value):
    assert trial_key(spec, {**INPUTS, where: value}) != trial_key(spec, INPUTS)


def test_the_planner_config_changes_the_key_but_its_thread_count_does_not(spec):
    costlier = dataclasses.replace(spec, planner=_planner(spec, action_cost=0.02))
    assert trial_key(costlier, INPUTS) != trial_key(spec, INPUTS)
    assert trial_key(dataclasses.replace(spec, planner=_planner(spec, threads=7)), INPUTS) == trial_key(spec, INPUTS)


def test_the_experiment_name_and_path_do_not_change_the_key(spec):
    # the same trial in two experiments is the same trial
    assert trial_key(dataclasses.replace(spec, experiment="other"), INPUTS) == trial_key(spec, INPUTS)


def test_the_record_schema_version_changes_the_key(spec, monkeypatch):
    before = trial_key(spec, INPUTS)
    monkeypatch.setitem(SCHEMA_VERSIONS, "trial", SCHEMA_VERSIONS["trial"] + 1)
    assert trial_key(spec, INPUTS) != before


def test_object_inputs_follow_the_object_file_and_its_artifacts(trial_box):
    path = str(trial_box / "object.yaml")
    before = object_inputs(path, "high")
    assert object_inputs(path, "high") == before  # same inputs, same key
    assert object_inputs(path, "low")["omega"] != before["omega"]  # another grid: other Ω artifacts
    data = yaml.safe_load((trial_box / "object.yaml").read_text())
    data["friction"] = 0.7
    (trial_box / "object.yaml").write_text(yaml.safe_dump(data))
    after = object_inputs(path, "high")
    assert after["object"] != before["object"] and after["mesh"] == before["mesh"]
    data["mesh"]["recipe"]["size"] = [0.05, 0.08, 0.13]
    data["wrts"][1]["waypoints"][2]["xyz"][2] = 0.17
    (trial_box / "object.yaml").write_text(yaml.safe_dump(data))
    moved = object_inputs(path, "high")
    assert moved["mesh"] != after["mesh"]
    # a WRT edit changes that WRT's Ω key (and with the mesh, all of them)
    assert all(moved["omega"][w] != after["omega"][w] for w in ("goal", "info1"))


def test_a_new_world_version_changes_the_key(spec, monkeypatch):
    from rrg_cli.backends import geometric

    before = trial_key(spec, INPUTS)
    monkeypatch.setattr(geometric, "WORLD_VERSION", geometric.WORLD_VERSION + 1)
    assert trial_key(spec, INPUTS) != before
