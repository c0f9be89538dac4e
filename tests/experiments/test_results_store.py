"""The results store: atomic one-file-per-trial Parquet records, corrupt files are misses."""

import os
import subprocess
import warnings

import pyarrow.dataset as ds
import pytest

from rrg_cli.experiments.results import RECORD_SCHEMA, ResultsMissWarning, ResultStore


def _exited_pid() -> int:
    proc = subprocess.Popen(["true"])
    proc.wait()
    return proc.pid


def record(key: str, status: str = "ok", **extra) -> dict:
    step = {"index": 1, "wrt": "goal", "kind": "goal", "e": [0.0, 0.0, 0.0], "contacts": 2,
            "sensors": ["f1_tip", "palm"],
            "entropy": 3.5, "mean": [0.0, 0.01, 0.0], "cov": [[1e-4, 0, 0], [0, 1e-4, 0], [0, 0, 1e-2]], "p_goal": 0.4,
            "plan_seconds": 0.1, "execute_seconds": 0.2, "update_seconds": 0.05, "feasibility_seconds": 0.01,
            "zero_likelihood": False, "values": {"goal": 0.3, "info1": 0.35}, "true_pose": [0.01, 0.0, 0.1],
            "mls": [0.0, 0.0, 0.0], "p_goal_truth": 0.5, "p_box": 0.45,
            "risk": 0.02, "resolution": "fine"}
    return {"key": key, "schema": RECORD_SCHEMA, "experiment": "t", "object": "box", "strategy": "rrg-info", "uncertainty": "high",
            "horizon": 2, "leaf": "success", "delta": 0.1, "backend": "geometric", "seed": 0, "threads": 1,
            "status": status, "error": None, "success": True, "declared_success": False, "outcome": "success",
            "actions": 1, "seconds": 1.0, "true_pose": [0.01, 0.0, 0.1], "final_mls": [0.0, 0.0, 0.0], "details": "{}",
            "planner": "{}", "host": "h", "finished": 0.0, "steps": [step], **extra}


def test_a_record_round_trips_with_its_steps(tmp_path):
    store = ResultStore(tmp_path / "r")
    store.write(record("a" * 64))
    (back,) = store.records()
    assert back["key"] == "a" * 64 and back["steps"][0]["sensors"] == ["f1_tip", "palm"]
    assert dict(back["steps"][0]["values"]) == {"goal": 0.3, "info1": 0.35}
    assert back["steps"][0]["cov"][2][2] == pytest.approx(1e-2)
    assert (back["steps"][0]["risk"], back["steps"][0]["resolution"]) == (0.02, "fine")
    assert store.status("a" * 64) == "ok" and store.status("b" * 64) is None


def test_one_file_per_key_and_a_rewrite_replaces_it(tmp_path):
    store = ResultStore(tmp_path / "r")
    store.write(record("a" * 64, status="failed"))
    store.write(record("a" * 64))
    assert len(list((tmp_path / "r").glob("*.parquet"))) == 1
    assert store.status("a" * 64) == "ok"


def test_a_corrupt_file_is_a_warned_miss(tmp_path):
    store = ResultStore(tmp_path / "r")
    store.write(record("c" * 64))
    store.path("c" * 64).write_bytes(b"PAR1 truncated")
    with pytest.warns(ResultsMissWarning, match="will run again"):
        assert store.status("c" * 64) is None
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ResultsMissWarning)
        assert store.records() == []


def test_a_file_whose_name_matches_but_key_differs_is_not_reused(tmp_path):
    store = ResultStore(tmp_path / "r")
    store.write(record("d" * 20 + "0" * 44))
    assert store.status("d" * 20 + "1" * 44) is None


def test_the_folder_reads_as_one_dataset_and_half_written_files_are_invisible(tmp_path):
    store = ResultStore(tmp_path / "r")
    for k in ("a", "b", "c"):
        store.write(record(k * 64, seed=ord(k)))
    store.write_manifest({"name": "t", "config": "/x/t.yaml", "keys": ["a" * 64, "b" * 64, "c" * 64]})
    # what a killed writer leaves behind: hidden, so readers (pyarrow, pandas) skip it
    gone = _exited_pid()
    half = tmp_path / "r" / f".x.{gone}.abcd.tmp"
    half.write_bytes(b"half")
    table = ds.dataset(tmp_path / "r", format="parquet").to_table(columns=["key", "seed"])
    assert sorted(table.column("seed").to_pylist()) == [97, 98, 99]
    # the next store opened there removes it (its writer is gone); a live writer's stays
    live = tmp_path / "r" / f".y.{os.getpid()}.abcd.tmp"
    live.write_bytes(b"half")
    ResultStore(tmp_path / "r")
    assert not half.exists() and live.exists()


def test_another_configs_results_folder_is_refused(tmp_path):
    from rrg_cli.core.errors import RrgError

    store = ResultStore(tmp_path / "r")
    store.write_manifest({"name": "a", "config": "/x/a.yaml", "keys": []})
    store.write_manifest({"name": "a", "config": "/x/a.yaml", "keys": ["k"]})  # the same config again: fine
    with pytest.raises(RrgError, match="--results"):
        store.write_manifest({"name": "b", "config": "/y/a.yaml", "keys": []})
