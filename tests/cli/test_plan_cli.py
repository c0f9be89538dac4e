"""``rrg plan --json`` carries the issue's keys; ``rrg bench`` commands print figures."""

import json

import pytest

from rrg_cli.cli.app import main

def test_plan_json_keys_and_values(small_box, capsys):
    td = small_box.top_down
    folder = small_box("planbox", goal={"x_tol": 0.015, "y_tol": 0.05, "theta_tol": 0.15},
                       wrts=[td("goal", "goal", 0.0, 0.0, 0.16, 1.5708, open_angle=-0.3),
                             td("poke", "info", -0.03, 0.07, 0.12, 0.0, close=False)])
    with pytest.raises(SystemExit) as exc:
        main(["plan", "--object", str(folder), "--horizon", "2", "--json"])
    assert exc.value.code == 0
    out = json.loads(capsys.readouterr().out)
    for key in ("action", "values", "branches", "seconds", "horizon", "nodes"):
        assert key in out
    assert out["horizon"] == 2 and out["action"] in ("goal", "poke")
    assert set(out["values"]) == set(out["branches"]) == {"goal", "poke"}
    assert out["action"] == max(out["values"], key=out["values"].get)
    assert all(0 < sum(b) <= 1 + 1e-9 for b in out["branches"].values())
    assert out["nodes"] > len(out["values"])


def test_plan_rejects_a_bad_leaf(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["plan", "--object", "box", "--leaf", "variance"])
    assert exc.value.code == 2
    assert "--leaf 'variance'" in capsys.readouterr().err
