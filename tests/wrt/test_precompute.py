"""The precompute stage: content-keyed, cached, atomic, and a corrupt file is a warned miss."""

import json
from pathlib import Path

import pytest
import yaml

from rrg_cli.core.object_config import load_object
from rrg_cli.core.planner_config import load_planner
from rrg_cli.store.h5 import CacheMissWarning
from rrg_cli.wrt.precompute import object_model, omega_location, precompute_object

@pytest.fixture
def box_dir(small_box):
    td = small_box.top_down
    return small_box("testbox", size=(0.06, 0.10, 0.12), shape=(11, 11, 5), sigma=(0.03, 0.03, 0.3),
                     wrts=[td("goal", "goal", 0.0, 0.0, 0.15, 1.5708), td("info1", "info", -0.04, 0.0, 0.15, 0.0)])


def edit(folder: Path, change) -> None:
    data = yaml.safe_load((folder / "object.yaml").read_text())
    change(data)
    (folder / "object.yaml").write_text(yaml.safe_dump(data))


def test_second_run_does_no_work_and_editing_one_wrt_recomputes_only_it(box_dir):
    first = precompute_object(load_object(box_dir))
    assert [r.cached for r in first] == [False, False]
    assert all(r.cells == 605 and r.clusters_final >= 1 for r in first)
    again = precompute_object(load_object(box_dir))
    assert [r.cached for r in again] == [True, True]
    assert [r.path for r in again] == [r.path for r in first]

    edit(box_dir, lambda d: d["wrts"][1]["waypoints"][2]["xyz"].__setitem__(2, 0.14))
    third = precompute_object(load_object(box_dir))
    assert [r.cached for r in third] == [True, False]
    assert third[0].path == first[0].path and third[1].path != first[1].path


def test_a_corrupt_artifact_is_a_warned_miss_and_is_rebuilt(box_dir):
    first = precompute_object(load_object(box_dir), wrt_names=["goal"])
    path = Path(first[0].path)
    path.write_bytes(b"not an hdf5 file at all")
    with pytest.warns(CacheMissWarning, match="recomputing"):
        again = precompute_object(load_object(box_dir), wrt_names=["goal"])
    assert not again[0].cached
    assert precompute_object(load_object(box_dir), wrt_names=["goal"])[0].cached


def test_changing_one_input_changes_exactly_the_keys_that_depend_on_it(box_dir):
    clustering = load_planner().clustering

    def keys(level="high", params=clustering):
        cfg = load_object(box_dir)
        model = object_model(cfg)
        return {w.name: omega_location(model, w, level, params)[1] for w in cfg.wrts}

    base = keys()
    edit(box_dir, lambda d: d["wrts"][0].__setitem__("spread", 0.2))
    k = keys()
    assert k["goal"] != base["goal"] and k["info1"] == base["info1"]
    edit(box_dir, lambda d: d["wrts"][0].__setitem__("spread", 0.0))
    assert keys() == base
    edit(box_dir, lambda d: d["mesh"]["recipe"].__setitem__("size", [0.06, 0.10, 0.13]))
    k = keys()
    assert all(k[n] != base[n] for n in base)
    edit(box_dir, lambda d: d["mesh"]["recipe"].__setitem__("size", [0.06, 0.10, 0.12]))
    assert keys() == base
    assert all(a != b for a, b in zip(keys("low").values(), base.values()))
    changed = clustering.model_copy(update={"match_distance": 0.015})
    assert all(a != b for a, b in zip(keys(params=changed).values(), base.values()))
    # the object's description and mass are not read by precompute
    edit(box_dir, lambda d: d.update(description="renamed", mass=0.4))
    assert keys() == base


def test_a_scanned_mesh_precomputes(scanned_object_dir, tmp_path, monkeypatch):
    monkeypatch.setenv("RRG_CACHE", str(tmp_path / "cache"))
    records = precompute_object(load_object(scanned_object_dir))
    assert len(records) == 2
    assert all(r.cells == 24025 and r.clusters_final >= 1 for r in records)


def test_cli_json_output_has_the_issue_keys(box_dir, capsys):
    from rrg_cli.cli.app import main

    with pytest.raises(SystemExit) as exc:
        main(["precompute", "--object", str(box_dir), "--json"])
    assert exc.value.code == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out) == {"object", "uncertainty", "artifacts", "skipped_wrts", "collision"}
    assert out["skipped_wrts"] == []
    assert out["collision"]["path"] is None and out["collision"]["hulls"] == 1  # a box is convex
    assert set(out["artifacts"][0]) == {"wrt", "kind", "path", "cached", "cells", "clusters_initial",
                                        "clusters_pruned", "clusters_final", "seconds"}


def test_the_hand_point_layout_is_part_of_the_key(box_dir):
    import rrg_cli.geometry.hand as hand_mod

    cfg = load_object(box_dir)
    model = object_model(cfg)
    clustering = load_planner().clustering
    before = omega_location(model, cfg.wrts[0], "high", clustering)[1]
    moved = hand_mod.PointSpec(0, 1, 0.3, 0.0, 1, 1)
    specs = (model.hand.finger_specs[0][:-1] + (moved,),) + model.hand.finger_specs[1:]
    import dataclasses

    fields = {f.name: getattr(model.hand, f.name) for f in dataclasses.fields(model.hand)}
    moved_model = dataclasses.replace(model, hand=hand_mod.HandModel(**{**fields, "finger_specs": specs}))
    assert omega_location(moved_model, cfg.wrts[0], "high", clustering)[1] != before


def test_each_canonical_is_its_clusters_most_likely_member(box_dir):
    """Also after merging (§3.8.4): the stored likelihood grid belongs to the member the start
    belief finds likeliest, so the planner can use it as is. Merging everything makes the
    likeliest member lie in another phase-1 cluster than the heaviest one."""
    import numpy as np

    from rrg_cli.wrt.clusters import cluster_observations, gaussian_prior
    from rrg_cli.wrt.likelihood import contact_loglik
    from rrg_cli.wrt.precompute import load_omegas

    cfg = load_object(box_dir)
    precompute_object(cfg)
    model = object_model(cfg)
    merge_all = load_planner().clustering.model_copy(update={"merge_entropy_fraction": 1.0, "merge_std_abs": 1.0})
    sigma = cfg.preset("high").sigma
    for art in load_omegas(cfg, "high")[0].values():
        prior = gaussian_prior(art.table.grid, sigma)
        for clusters in (art.clusters, cluster_observations(art.table, model.hand, model.sdf, sigma, merge_all,
                                                            contact_loglik)):
            for c, members in enumerate(clusters.members):
                assert prior[clusters.canonical[c]] == pytest.approx(prior[members].max(), rel=1e-12)


@pytest.fixture
def missing_dir(small_box):
    """The test box with a third WRT that comes down 40 cm beside it: it never touches."""
    td = small_box.top_down
    return small_box("missbox", size=(0.06, 0.10, 0.12), shape=(11, 11, 5), sigma=(0.03, 0.03, 0.3),
                     wrts=[td("goal", "goal", 0.0, 0.0, 0.15, 1.5708), td("info1", "info", -0.04, 0.0, 0.15, 0.0),
                           td("astray", "info", 0.40, 0.0, 0.15, 0.0)])


def test_a_wrt_that_never_touches_is_warned_skipped_and_planning_uses_the_rest(missing_dir):
    from rrg_cli.wrt.planner import planning_model
    from rrg_cli.wrt.precompute import SkippedWRTWarning

    cfg = load_object(missing_dir)
    with pytest.warns(SkippedWRTWarning, match=r"'astray' never touches.*left out of planning"):
        records = precompute_object(cfg)
    assert [(r.wrt, bool(r.skipped)) for r in records] == [("goal", False), ("info1", False), ("astray", True)]
    # the miss is recorded in the cache: the next run does not simulate it again, and says so again
    with pytest.warns(SkippedWRTWarning):
        again = precompute_object(load_object(missing_dir))
    assert all(r.cached for r in again) and again[2].skipped == records[2].skipped
    with pytest.warns(SkippedWRTWarning):
        model = planning_model(cfg, "high")
    assert [w.name for w in model.object.wrts] == ["goal", "info1"]
    assert set(model.omegas) == {"goal", "info1"} and set(model.skipped) == {"astray"}
    assert {w.name for w in cfg.wrts} == {"goal", "info1", "astray"}  # the object itself is unchanged


def test_cli_precompute_reports_the_skipped_wrt_in_json_and_exits_zero(missing_dir, capsys):
    from rrg_cli.cli.app import main

    with pytest.raises(SystemExit) as exc:
        main(["precompute", "--object", str(missing_dir), "--json"])
    assert exc.value.code == 0
    captured = capsys.readouterr()
    out = json.loads(captured.out)
    assert [a["wrt"] for a in out["artifacts"]] == ["goal", "info1"]
    assert [s["wrt"] for s in out["skipped_wrts"]] == ["astray"]
    assert "never touches" in out["skipped_wrts"][0]["reason"]
    assert "warning:" in captured.err and "astray" in captured.err


def test_a_goal_wrt_that_never_touches_is_still_fatal(small_box):
    from rrg_cli.core.errors import InfeasibleError

    td = small_box.top_down
    folder = small_box("missgoal", shape=(11, 11, 5), wrts=[td("goal", "goal", 0.40, 0.0, 0.15, 1.5708)])
    with pytest.raises(InfeasibleError, match=r"goal WRT 'goal' never touches"):
        precompute_object(load_object(folder))


def test_the_loop_runs_rrg_info_with_the_remaining_wrts(missing_dir):
    import numpy as np

    from rrg_cli.backends import make_backend
    from rrg_cli.wrt.loop import run_trial
    from rrg_cli.wrt.planner import planning_model
    from rrg_cli.wrt.precompute import SkippedWRTWarning

    cfg = load_object(missing_dir)
    with pytest.warns(SkippedWRTWarning):
        model = planning_model(cfg, "high")
    result = run_trial(cfg, model, "rrg-info", make_backend("geometric", cfg, seed=0), np.array([0.02, 0.0, 0.1]),
                       seed=0, horizon=1)
    assert result.actions >= 1
    assert {s.wrt for s in result.steps} <= {"goal", "info1"}
