"""HDF5 write/read pairs for chapter-2 models and alpha-vector policies (stage "finite")."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..store import names
from ..store.h5 import open_artifact, read_json_attr, write_array, write_artifact, write_json_attr
from .hsvi import AlphaPolicy
from .pomdp import POMDP


def save_finite(path: Path, key: str, config: dict, model: POMDP, policy: AlphaPolicy, summary: dict) -> Path:
    with write_artifact(path, "finite", key, config) as f:
        g = f.create_group(names.FINITE_MODEL)
        for n in names.FINITE_ARRAYS:
            write_array(g, n, getattr(model, {"start": "start"}.get(n, n)))
        write_json_attr(g, "states", list(model.states))
        write_json_attr(g, "actions", list(model.actions))
        write_json_attr(g, "observations", list(model.observations))
        write_json_attr(g, "meta", model.meta)
        g.attrs["discount"] = model.discount
        p = f.create_group(names.FINITE_POLICY)
        write_array(p, "vectors", policy.vectors)
        write_array(p, "actions", policy.actions)
        write_json_attr(f, names.FINITE_SUMMARY, summary)
    return Path(path)


def load_finite(path: Path, key: str):
    """(model, policy, summary) or None when the artifact is missing or unusable."""
    f = open_artifact(path, "finite", key)
    if f is None:
        return None
    with f:
        g = f[names.FINITE_MODEL]
        arrs = {n: np.asarray(g[n]) for n in names.FINITE_ARRAYS}
        model = POMDP(tuple(read_json_attr(g, "states")), tuple(read_json_attr(g, "actions")),
                      tuple(read_json_attr(g, "observations")), arrs["T"], arrs["O"], arrs["R"],
                      float(g.attrs["discount"]), arrs["start"], None, read_json_attr(g, "meta"))
        p = f[names.FINITE_POLICY]
        policy = AlphaPolicy(np.asarray(p["vectors"]), np.asarray(p["actions"]), model.actions)
        return model, policy, read_json_attr(f, names.FINITE_SUMMARY)
