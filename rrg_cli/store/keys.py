"""Cache keys: sha256 of a canonical JSON of everything a stage reads (DESIGN.md §5)."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np

SCHEMA_VERSIONS = {
    "omega": 1,
    "sdf": 1,
    "mesh": 1,
    "finite": 5,  # 2: HSVI trials sample observations (seeded), corner sweeps time-shared; 3: tree sweeps; 4: in a second thread; 5: records whether HSVI stopped on time
    "policy": 1,
    "collision": 1,
    "calibration": 4,  # 2: a transition fitted per WRT beside the pooled one; 3: a third of the goal map about the estimate; 4: the goal map's squeezes and poses after closing
    "trial": 3,  # an experiment's trial record (rrg_cli.experiments.results); 2: transition_source, steps' risk and resolution; 3: a goal grasp judged on the pose it met (steps' p_grasp)
}


def _canonical(obj):
    if isinstance(obj, dict):
        return {str(k): _canonical(v) for k, v in sorted(obj.items(), key=lambda kv: str(kv[0]))}
    if isinstance(obj, (list, tuple)):
        return [_canonical(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _canonical(obj.tolist())
    if isinstance(obj, (np.floating, float)):
        # 12 significant digits: stable across float formatting, far finer than any tolerance
        return float(f"{float(obj):.12g}")
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, Path):
        return str(obj)
    if hasattr(obj, "model_dump"):
        return _canonical(obj.model_dump(mode="json"))
    return obj


def canonical_json(obj) -> str:
    return json.dumps(_canonical(obj), sort_keys=True, separators=(",", ":"))


def file_hash(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def cache_key(stage: str, inputs: dict) -> str:
    """Key of an artifact of ``stage`` made from ``inputs`` (config fields, input hashes)."""
    payload = {"stage": stage, "schema": SCHEMA_VERSIONS[stage], "inputs": inputs}
    return hashlib.sha256(canonical_json(payload).encode()).hexdigest()
