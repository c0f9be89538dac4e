"""PyBullet grasps of library objects whose true pose equals the estimate (issue 4)."""

import numpy as np
import pytest

from rrg_cli.backends import make_backend
from rrg_cli.core.object_config import load_object
from rrg_cli.wrt.loop import run_trial
from rrg_cli.wrt.planner import planning_model


@pytest.mark.slow
@pytest.mark.parametrize("name", ["box", "powerdrill"])
def test_grasp_at_the_true_pose_succeeds_in_one_action(name, tmp_path, monkeypatch):
    monkeypatch.setenv("RRG_CACHE", str(tmp_path / "cache"))
    cfg = load_object(name)
    model = planning_model(cfg, "high")
    backend = make_backend("pybullet", cfg, seed=0)
    try:
        result = run_trial(cfg, model, "open-loop", backend, np.asarray(cfg.resting_pose), seed=0)
    finally:
        backend.close()
    assert result.actions == 1
    assert result.outcome == "success", result.details
