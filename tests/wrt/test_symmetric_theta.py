"""An object whose θ no contact can tell and no goal needs keeps its belief over x, y only."""

import numpy as np
import pytest
import trimesh
import yaml

from rrg_cli.backends import make_backend
from rrg_cli.core.object_config import GridSpec, load_object
from rrg_cli.core.planner_config import load_planner
from rrg_cli.geometry.sdf import build_sdf, turn_invariant
from rrg_cli.wrt.belief import BeliefGrid
from rrg_cli.wrt.loop import folds_theta, initial_belief, run_trial
from rrg_cli.wrt.planner import planning_model


def _standing(mesh: trimesh.Trimesh, dx: float = 0.0) -> trimesh.Trimesh:
    mesh.apply_translation([dx, 0.0, -mesh.bounds[0, 2]])
    return mesh


@pytest.mark.parametrize("mesh, invariant", [
    (lambda: _standing(trimesh.creation.cylinder(radius=0.033, height=0.12, sections=64)), True),
    (lambda: _standing(trimesh.creation.annulus(r_min=0.038, r_max=0.05, height=0.05, sections=64)), True),
    (lambda: _standing(trimesh.creation.box(extents=(0.055, 0.07, 0.125))), False),
    (lambda: _standing(trimesh.creation.box(extents=(0.06, 0.06, 0.1))), False),  # alike every quarter turn only
    (lambda: _standing(trimesh.creation.cylinder(radius=0.033, height=0.12, sections=64), dx=0.02), False),
])
def test_turn_invariance_tells_a_round_shape_on_its_axis_from_any_other(mesh, invariant):
    assert turn_invariant(build_sdf(mesh(), spacing=0.004, margin=0.03)) is invariant


def test_folding_theta_keeps_the_belief_over_x_y():
    grid = GridSpec(shape=(9, 7, 11), spacing=(0.01, 0.01, 0.1))
    b = BeliefGrid.gaussian([0.1, 0.0, 0.3], [0.02, 0.01, 0.4], grid)
    f = b.folded_theta()
    assert f.probs.sum() == pytest.approx(1.0)
    np.testing.assert_allclose(f.probs.sum(axis=2), b.probs.sum(axis=2), atol=1e-15)
    layers = np.flatnonzero(f.probs.sum(axis=(0, 1)) > 0)
    assert layers.tolist() == [5]  # the middle θ cell: the grid centre's θ


def _can(tmp_path, monkeypatch, top_down) -> object:
    monkeypatch.setenv("RRG_CACHE", str(tmp_path / "cache"))
    data = {
        "name": "smallcan", "mesh": {"recipe": {"kind": "cylinder", "radius": 0.033, "height": 0.12}},
        "mass": 0.3, "friction": 0.5, "resting_pose": [0.0, 0.0, 0.0],
        "goal": {"x_tol": 0.02, "y_tol": 0.02, "theta_tol": None},
        "wrts": [top_down("goal", "goal", 0.0, 0.0, 0.14, 0.0, open_angle=-0.3),
                 top_down("edge", "info", 0.045, 0.0, 0.10, 1.5708)],
        "uncertainty": {
            "high": {"sigma": [0.02, 0.02, 0.3], "grid": {"shape": [15, 15, 9], "spacing": [0.01, 0.01, 0.1]}},
            "low": {"sigma": [0.01, 0.01, 0.05], "grid": {"shape": [15, 15, 9], "spacing": [0.0025, 0.0025, 0.01]}},
        },
    }
    folder = tmp_path / "smallcan"
    folder.mkdir()
    (folder / "object.yaml").write_text(yaml.safe_dump(data))
    return load_object(folder)


@pytest.mark.parametrize("mode", ["fold", "track"])
def test_the_loop_keeps_a_turn_invariant_object_s_belief_on_one_theta_cell(tmp_path, monkeypatch, small_box, mode):
    cfg = _can(tmp_path, monkeypatch, small_box.top_down)
    base = load_planner()
    params = base.model_copy(update={"belief": base.belief.model_copy(update={"symmetric_theta": mode})})
    model = planning_model(cfg, "high", params=params)
    assert model.turn_invariant
    assert folds_theta(model) == (mode == "fold")
    layers = [np.count_nonzero(initial_belief(cfg, model, "high").probs.sum(axis=(0, 1)) > 0)]
    run_trial(cfg, model, "rrg-info", make_backend("geometric", cfg, seed=0), np.array([0.01, -0.01, 0.7]), seed=0,
              on_step=lambda rec, belief: layers.append(np.count_nonzero(belief.probs.sum(axis=(0, 1)) > 0)))
    assert len(layers) > 1
    if mode == "fold":
        assert set(layers) == {1}
    else:  # the thesis's: θ as spread as the prior, which no contact narrows
        assert min(layers) == cfg.preset("high").grid.shape[2]
