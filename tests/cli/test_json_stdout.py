"""``--json`` means exactly one JSON object on stdout, even with PyBullet's C banners."""

import json
import os
import subprocess
import sys

import pytest


@pytest.mark.slow
def test_pybullet_execute_json_is_the_only_thing_on_stdout(tmp_path):
    env = dict(os.environ, RRG_CACHE=str(tmp_path / "cache"))
    proc = subprocess.run(
        [sys.executable, "-m", "rrg_cli", "execute", "--object", "box", "--backend", "pybullet",
         "--strategy", "open-loop", "--seed", "1", "--out", str(tmp_path / "run"), "--json"],
        capture_output=True, text=True, env=env, timeout=600,
    )
    assert proc.returncode == 0, proc.stderr
    payload = json.loads(proc.stdout)  # fails if anything else was printed
    assert payload["actions"] == 1 and payload["seed"] == 1
