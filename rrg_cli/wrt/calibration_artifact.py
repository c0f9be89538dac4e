"""The calibration artifact of one (object, world): paired write/read (stage "calibration").

Located by what the calibration is *of* — the object (config and mesh), the hand, the robot
and the world's fingerprint — so the planner finds it whatever settings made it; the settings
(preset, trial counts, seed, starting parameters) are stored with it, and a rerun with the same
ones does no work.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..core.planner_config import TransitionParams
from ..store import names
from ..store.h5 import CacheMissWarning, artifact_path, open_artifact, read_json_attr, write_array, write_artifact, \
    write_json_attr
from ..store.keys import cache_key
from .calibration import Calibration, GoalSample, Move

STAGE = "calibration"


@dataclass(frozen=True)
class CalibrationRecord:
    """What the planner and the report read back."""

    path: Path
    key: str
    settings: dict
    params: TransitionParams
    goal_scale: tuple[float, float, float]
    result: dict
    per_wrt: dict  # WRT -> its own TransitionParams
    moves: list[Move]
    goal: list[GoalSample]


def calibration_location(inputs: dict, stem: str) -> tuple[Path, str]:
    key = cache_key(STAGE, inputs)
    return artifact_path(STAGE, key, stem), key


def result_summary(cal: Calibration) -> dict:
    return {
        "params": cal.params.model_dump(mode="json"),
        "loglik_default": cal.loglik_default,
        "loglik_fitted": cal.loglik_fitted,
        "candidates": cal.candidates,
        "goal_scale": list(cal.goal_scale),
        "goal_agreement_nominal": cal.goal_agreement_nominal,
        "goal_agreement": cal.goal_agreement,
        "goal_reliability": cal.goal_reliability,
        "unsensed_moves": cal.unsensed_moves,
        "per_wrt": {w: {"params": p.model_dump(mode="json"), "loglik": ll} for w, (p, ll) in cal.per_wrt.items()},
        "moves": len(cal.moves),
        "moves_pushed": sum(1 for m in cal.moves if m.pushed),
        "goal_samples": len(cal.goal),
        "seconds": cal.seconds,
    }


def write_calibration(path: Path, key: str, cal: Calibration, settings: dict, config: dict) -> None:
    with write_artifact(path, STAGE, key, config) as f:
        write_json_attr(f, names.CAL_SETTINGS, settings)
        write_json_attr(f, names.CAL_RESULT, result_summary(cal))
        g = f.create_group(names.CAL_MOVES)
        n = len(cal.moves)
        g.create_dataset(names.CAL_MOVE_WRT, data=np.array([m.wrt for m in cal.moves], dtype="S"))
        write_array(g, names.CAL_MOVE_BEFORE, np.array([m.before for m in cal.moves], float).reshape(n, 3))
        write_array(g, names.CAL_MOVE_AFTER, np.array([m.after for m in cal.moves], float).reshape(n, 3))
        counts = [len(m.push_pos) for m in cal.moves]
        cat = lambda parts, shape: np.concatenate(parts) if parts else np.zeros(shape)
        write_array(g, names.CAL_PUSH_POS, cat([np.reshape(m.push_pos, (-1, 3)) for m in cal.moves], (0, 3)))
        write_array(g, names.CAL_PUSH_NRM, cat([np.reshape(m.push_nrm, (-1, 3)) for m in cal.moves], (0, 3)))
        write_array(g, names.CAL_PUSH_STAGE, cat([np.asarray(m.push_stage, int) for m in cal.moves], (0,)).astype(int))
        write_array(g, names.CAL_PUSH_OFFSETS, np.cumsum([0] + counts).astype(np.int64))
        h = f.create_group(names.CAL_GOAL)
        write_array(h, names.CAL_GOAL_REL, np.array([s.rel for s in cal.goal], float).reshape(-1, 3))
        write_array(h, names.CAL_GOAL_WORLD, np.array([s.world for s in cal.goal], bool))
        h.create_dataset(names.CAL_GOAL_OUTCOME, data=np.array([s.outcome for s in cal.goal], dtype="S"))
        write_array(h, names.CAL_GOAL_CONTACTS, np.array([s.contacts_ok for s in cal.goal], bool))
        write_array(h, names.CAL_GOAL_SQUEEZED, np.array([s.squeezed for s in cal.goal], bool))
        write_array(h, names.CAL_GOAL_AFTER, np.array([np.full(3, np.nan) if s.after is None else s.after
                                                       for s in cal.goal], float).reshape(-1, 3))


def read_calibration(path: Path, key: str) -> CalibrationRecord | None:
    """The artifact at ``path`` if complete and made for ``key``; else None (a warned miss)."""
    f = open_artifact(path, STAGE, key)
    if f is None:
        return None
    try:
        with f:
            settings = read_json_attr(f, names.CAL_SETTINGS)
            result = read_json_attr(f, names.CAL_RESULT)
            g, h = f[names.CAL_MOVES], f[names.CAL_GOAL]
            wrts = [w.decode() for w in g[names.CAL_MOVE_WRT][()]]
            before, after = g[names.CAL_MOVE_BEFORE][()], g[names.CAL_MOVE_AFTER][()]
            pos, nrm = g[names.CAL_PUSH_POS][()], g[names.CAL_PUSH_NRM][()]
            stage, off = g[names.CAL_PUSH_STAGE][()], g[names.CAL_PUSH_OFFSETS][()]
            if len(off) != len(wrts) + 1 or off[-1] != len(pos):
                raise ValueError(f"{len(wrts)} moves but push offsets {off.shape}")
            moves = [Move(w, before[i], after[i], pos[off[i]:off[i + 1]], nrm[off[i]:off[i + 1]],
                          stage[off[i]:off[i + 1]]) for i, w in enumerate(wrts)]
            outcomes = [o.decode() for o in h[names.CAL_GOAL_OUTCOME][()]]
            goal = [GoalSample(r, bool(w), o, bool(c), bool(q), None if np.isnan(a).any() else a)
                    for r, w, o, c, q, a in zip(h[names.CAL_GOAL_REL][()], h[names.CAL_GOAL_WORLD][()], outcomes,
                                                h[names.CAL_GOAL_CONTACTS][()], h[names.CAL_GOAL_SQUEEZED][()],
                                                h[names.CAL_GOAL_AFTER][()])]
            params = TransitionParams.model_validate(result["params"])
            per_wrt = {w: TransitionParams.model_validate(v["params"]) for w, v in result.get("per_wrt", {}).items()}
            scale = tuple(float(v) for v in result["goal_scale"])
    except (KeyError, ValueError, OSError, TypeError) as exc:
        warnings.warn(f"{path}: cache file not usable ({exc}); recomputing it.", CacheMissWarning, stacklevel=2)
        return None
    return CalibrationRecord(Path(path), key, settings, params, scale, result, per_wrt, moves, goal)
