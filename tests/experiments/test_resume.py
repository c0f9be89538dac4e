"""A sweep killed with SIGKILL half-way and rerun: no finished trial lost, none duplicated."""

import hashlib
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pyarrow.dataset as ds
import pytest


def _children(pid: int) -> list[int]:
    out = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid:  # the field after the state is the parent's pid
            out.append(int(stat.parent.name))
    return out


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


def _digests(folder: Path) -> dict[str, str]:
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in folder.glob("*.parquet")}


def _sweep(trial_box, write_experiment, tmp_path, seeds: int) -> tuple[list[str], Path]:
    """The command of a two-worker geometric sweep (rrg-goal, rrg-info H = 1) and its folder."""
    config = write_experiment({"objects": [str(trial_box)], "backend": "geometric", "seeds": {"count": seeds},
                               "strategies": ["rrg-goal", {"strategy": "rrg-info", "horizon": 1}]})
    results = tmp_path / "results"
    return [sys.executable, "-m", "rrg_cli", "experiment", str(config), "--results", str(results), "--workers", "2",
            "--json"], results


@pytest.mark.slow
def test_sigkill_half_way_then_rerun_loses_and_duplicates_nothing(trial_box, write_experiment, tmp_path):
    cmd, results = _sweep(trial_box, write_experiment, tmp_path, seeds=8)
    env = dict(os.environ)  # RRG_CACHE points into tmp_path (small_box)
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 300
    while len(list(results.glob("*.parquet"))) < 3:
        assert proc.poll() is None, proc.stderr.read().decode()
        assert time.monotonic() < deadline, "no trial finished in 5 minutes"
        time.sleep(0.02)
    workers = _children(proc.pid)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    before = _digests(results)
    assert 3 <= len(before) < 16, "the sweep was not killed half-way"
    # the pool's workers notice their parent is gone and exit instead of running on
    deadline = time.monotonic() + 30
    while any(_alive(w) for w in workers) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not any(_alive(w) for w in workers)

    rerun = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=600)
    assert rerun.returncode == 0, rerun.stderr
    out = json.loads(rerun.stdout)
    after = _digests(results)
    assert out["trials"] == 16 and out["failed"] == 0
    # nothing finished before the kill ran again (0 lost), and every trial has exactly one record
    assert out["reused"] == len(before) and out["ran"] == 16 - len(before)
    assert all(after[name] == digest for name, digest in before.items())
    keys = ds.dataset(results, format="parquet").to_table(columns=["key"]).column("key").to_pylist()
    assert len(keys) == len(set(keys)) == 16
    assert not list(results.glob(".*.tmp"))


def _pool_workers(pid: int) -> list[int]:
    """The spawned pool workers among ``pid``'s children (not multiprocessing's resource tracker)."""
    out = []
    for child in _children(pid):
        try:
            cmd = Path(f"/proc/{child}/cmdline").read_bytes().replace(b"\0", b" ")
        except OSError:
            continue
        if b"spawn_main" in cmd and b"resource_tracker" not in cmd:
            out.append(child)
    return out


@pytest.mark.slow
def test_a_worker_killed_mid_sweep_fails_only_its_trials_and_the_sweep_goes_on(trial_box, write_experiment, tmp_path):
    cmd, results = _sweep(trial_box, write_experiment, tmp_path, seeds=6)
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 300
    while len(list(results.glob("*.parquet"))) < 2 or len(_pool_workers(proc.pid)) < 2:
        assert proc.poll() is None and time.monotonic() < deadline
        time.sleep(0.02)
    os.kill(_pool_workers(proc.pid)[0], signal.SIGKILL)  # what a segfault in a native library does
    stdout, stderr = proc.communicate(timeout=600)
    assert proc.returncode == 0, stderr
    out = json.loads(stdout)
    assert out["ran"] == out["trials"] == 12 and 1 <= out["failed"] <= 2  # the trials in flight, no more
    from rrg_cli.experiments.results import ResultStore

    failed = [r for r in ResultStore(results).records() if r["status"] == "failed"]
    assert len(failed) == out["failed"] and all("worker process died" in r["error"] for r in failed)
    again = json.loads(subprocess.run(cmd, capture_output=True, text=True, timeout=600).stdout)
    assert (again["ran"], again["failed"], again["reused"]) == (out["failed"], 0, 12 - out["failed"])
