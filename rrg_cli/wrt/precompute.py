"""The ``precompute`` stage (§3.8, §3.8.4, App. C): Ω and observation clusters per WRT, cached.

One artifact per (object, WRT, grid, hand, sensor model), keyed by a content hash of exactly
those inputs: editing one WRT's waypoints recomputes that WRT alone, and an unchanged input
set does no work.

A WRT other than the goal that never touches the object at any grid pose tells the belief
nothing: it is left out of planning with a :class:`SkippedWRTWarning`, and its artifact records
the miss, so a later run reads it instead of simulating the WRT again (and warns again). A goal
WRT that never touches stays an error: nothing can be grasped.
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Callable, Optional

from ..core.errors import InfeasibleError
from ..core.hand_config import HandConfig, load_hand
from ..core.object_config import ObjectConfig, WRTConfig
from ..core.planner_config import ClusteringParams, load_planner
from ..geometry import sweep
from ..geometry.hand import HandModel, hand_model
from ..geometry.mesh import load_object_mesh, mesh_digest
from ..geometry.sdf import DEFAULT_MARGIN, DEFAULT_SPACING, SDF
from ..robot.reach import check_object_reach
from ..robot.wam import Robot
from ..store.h5 import artifact_path
from ..store.keys import cache_key
from ..store.sdf_cache import load_or_build_sdf
from .artifact import STAGE, OmegaArtifact, SkippedWRT, read_omega, write_omega, write_skipped
from . import clusters
from .clusters import cluster_observations
from .likelihood import contact_loglik
from .omega import compute_omega


@dataclass(frozen=True)
class ObjectModel:
    """Everything the on-line loop needs of one object: config, mesh, scene, SDF, hand."""

    config: ObjectConfig
    mesh_digest: str
    scene: sweep.ObjectScene
    sdf: SDF
    hand: HandModel
    hand_config: HandConfig


@lru_cache(maxsize=16)
def _object_model(obj_path: str, hand_path: Optional[str], _mtime: float) -> ObjectModel:
    from ..core.object_config import load_object

    cfg = load_object(obj_path)
    # once per object and process: a pose the arm cannot reach fails here, with the reason,
    # not as "no WRT is feasible" after the precompute and the search have run
    check_object_reach(cfg, Robot.load(hand_path=hand_path))
    hand_cfg = load_hand(hand_path)
    mesh = load_object_mesh(cfg)
    digest = mesh_digest(cfg)
    sdf = load_or_build_sdf(mesh, digest, DEFAULT_SPACING, DEFAULT_MARGIN)
    return ObjectModel(cfg, digest, sweep.ObjectScene(mesh), sdf, hand_model(hand_cfg), hand_cfg)


def object_model(cfg: ObjectConfig, hand_path: str | None = None) -> ObjectModel:
    """Load (once per process) the mesh, scene and SDF of an object."""
    return _object_model(str(cfg.path), hand_path, cfg.path.stat().st_mtime)


def hand_layout(hand: HandModel) -> list:
    """The hand point model's layout (code, not config), for the keys of what it determines."""
    return [hand.palm_points.round(9).tolist(), hand.palm_sensor.tolist(),
            [[vars(p) for p in specs] for specs in hand.finger_specs]]


def omega_inputs(model: ObjectModel, wrt: WRTConfig, level: str, clustering: ClusteringParams) -> dict:
    """Exactly what one Ω artifact depends on."""
    preset = model.config.preset(level)
    return {
        "mesh": model.mesh_digest,
        "wrt": wrt.model_dump(mode="json"),
        "e0": list(model.config.resting_pose),
        "grid": preset.grid.model_dump(mode="json"),
        "sigma": list(preset.sigma),
        "hand": model.hand_config.model_dump(mode="json", exclude={"path"}),
        # the point layout itself (code, not config): a change to it must invalidate Ω
        "hand_points": hand_layout(model.hand),
        "clustering": {**clustering.model_dump(mode="json"), "version": clusters.CLUSTERING_VERSION},
        "sdf": {"spacing": DEFAULT_SPACING, "margin": DEFAULT_MARGIN},
        "simulation": {"rotation_step": sweep.ROTATION_STEP, "finger_step": sweep.FINGER_STEP,
                       "version": sweep.SIMULATION_VERSION},
    }


class SkippedWRTWarning(UserWarning):
    """A WRT never touches the object and is left out of planning."""


@dataclass(frozen=True)
class PrecomputeRecord:
    wrt: str
    kind: str
    path: str
    cached: bool
    cells: int
    clusters_initial: int
    clusters_pruned: int
    clusters_final: int
    seconds: float
    skipped: str = ""  # why the WRT is left out of planning ("" when it is not)


def omega_location(model: ObjectModel, wrt: WRTConfig, level: str, clustering: ClusteringParams):
    key = cache_key(STAGE, omega_inputs(model, wrt, level, clustering))
    return artifact_path(STAGE, key, f"{model.config.name}-{wrt.name}-{level}"), key


def skip_warning(cfg: ObjectConfig, skipped: SkippedWRT, level: str) -> None:
    warnings.warn(f"{cfg.path}: {skipped.reason} ({level} uncertainty), so it is left out of planning; "
                  f"move its waypoints onto the object (see 'rrg check --object {cfg.name}').",
                  SkippedWRTWarning, stacklevel=3)


def build_omega(model: ObjectModel, wrt: WRTConfig, level: str, clustering: ClusteringParams,
                path: Path, key: str) -> OmegaArtifact | SkippedWRT:
    preset = model.config.preset(level)
    table = compute_omega(model.scene, model.hand, wrt, model.config.resting_pose, preset.grid)
    if not (table.contact_point >= 0).any():
        reason = f"WRT '{wrt.name}' never touches the object at any of the {table.n_cells:,} grid poses"
        if wrt.kind == "goal":
            raise InfeasibleError(f"{model.config.path}: goal {reason}; move its waypoints onto the object.")
        inputs = omega_inputs(model, wrt, level, clustering)
        write_skipped(path, key, wrt.name, wrt.kind, reason, table.n_cells, inputs)
        return SkippedWRT(wrt.name, wrt.kind, reason, table.n_cells, Path(path), key)
    clusters = cluster_observations(table, model.hand, model.sdf, preset.sigma, clustering, contact_loglik)
    write_omega(path, key, table, clusters, omega_inputs(model, wrt, level, clustering))
    return OmegaArtifact(table, clusters, path, key)


def precompute_object(
    cfg: ObjectConfig,
    level: str = "high",
    wrt_names: list[str] | None = None,
    force: bool = False,
    on_step: Callable[[str, str], None] | None = None,
) -> list[PrecomputeRecord]:
    """Make sure every (chosen) WRT of ``cfg`` has a valid Ω artifact; compute what is missing."""
    model = object_model(cfg)
    clustering = load_planner().clustering
    wrts = [cfg.wrt(n) for n in wrt_names] if wrt_names else list(cfg.wrts)
    out = []
    for wrt in wrts:
        t0 = time.perf_counter()
        path, key = omega_location(model, wrt, level, clustering)
        art = None if force else read_omega(path, key)
        cached = art is not None
        if on_step:
            on_step(wrt.name, "cached" if cached else "computing")
        if art is None:
            art = build_omega(model, wrt, level, clustering, path, key)
        if isinstance(art, SkippedWRT):
            skip_warning(cfg, art, level)
            out.append(PrecomputeRecord(wrt.name, wrt.kind, str(path), cached, art.cells, 0, 0, 0,
                                        time.perf_counter() - t0, skipped=art.reason))
            continue
        out.append(PrecomputeRecord(
            wrt=wrt.name,
            kind=wrt.kind,
            path=str(path),
            cached=cached,
            cells=art.table.n_cells,
            clusters_initial=art.clusters.clusters_initial,
            clusters_pruned=art.clusters.clusters_pruned,
            clusters_final=art.clusters.clusters_final,
            seconds=time.perf_counter() - t0,
        ))
    return out


def load_omegas(cfg: ObjectConfig, level: str = "high") -> tuple[dict[str, OmegaArtifact], dict[str, str]]:
    """Every WRT's Ω artifact, computing the stale ones (the on-line loop's entry point), and
    the WRTs left out of planning with why (warned). -> (artifacts by WRT, reasons by WRT)."""
    model = object_model(cfg)
    clustering = load_planner().clustering
    arts, skipped = {}, {}
    for wrt in cfg.wrts:
        path, key = omega_location(model, wrt, level, clustering)
        art = read_omega(path, key)
        art = art if art is not None else build_omega(model, wrt, level, clustering, path, key)
        if isinstance(art, SkippedWRT):
            skip_warning(cfg, art, level)
            skipped[wrt.name] = art.reason
        else:
            arts[wrt.name] = art
    return arts, skipped
