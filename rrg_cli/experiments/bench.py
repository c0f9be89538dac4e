"""Timings of the hot paths, each against a reference measured in the same run."""

from __future__ import annotations

import os
import time

import numpy as np

from ..core.object_config import load_object
from ..core.planner_config import load_planner
from ..geometry import sweep
from ..geometry.hand import hand_points
from ..wrt.omega import compute_omega, grid_poses
from ..wrt.precompute import object_model
from ..core import pose


def _full_ray_set(scene: sweep.ObjectScene, hand, wrt, cells: np.ndarray) -> tuple[int, float]:
    """Cast App. C's arm rays without any pruning: every hand point's every chord for every
    cell (fingers held open). -> (rays, embree seconds). The reference a naive
    implementation pays before it even closes a finger."""
    local = hand_points(hand, wrt.spread, np.full(hand.n_fingers, wrt.open_angle))
    rays, seconds = 0, 0.0
    for ch in sweep.arm_chords(sweep.waypoint_matrices(wrt.waypoints)):
        pa = local @ ch.start[:3, :3].T + ch.start[:3, 3]
        pb = local @ ch.end[:3, :3].T + ch.end[:3, 3]
        oa = np.stack(sweep._to_cells(cells, pa), axis=-1).reshape(-1, 3)
        dv = np.stack(sweep._vec_to_cells(cells, pb - pa), axis=-1).reshape(-1, 3)
        L = np.maximum(np.linalg.norm(dv, axis=1), 1e-9).astype(np.float32)
        d = np.ascontiguousarray(dv / L[:, None], dtype=np.float32)
        t0 = time.perf_counter()
        scene._scene.run(np.ascontiguousarray(oa), d, dists=L.copy(), output=1)
        seconds += time.perf_counter() - t0
        rays += len(oa)
    return rays, seconds


def bench_precompute(object_name: str = "powerdrill", wrt_name: str | None = None, level: str = "high",
                     repeats: int = 3) -> dict:
    """Ω of one WRT over the whole grid, and embree alone casting the very same rays."""
    cfg = load_object(object_name)
    model = object_model(cfg)
    wrt = cfg.wrt(wrt_name) if wrt_name else cfg.goal_wrt
    grid = cfg.preset(level).grid
    scene = sweep.ObjectScene(model.scene.mesh)
    compute_omega(scene, model.hand, wrt, cfg.resting_pose, grid)  # warm-up
    best, best_floor, rays = np.inf, np.inf, 0
    for _ in range(repeats):
        scene.record, scene.rays_cast = [], 0
        t0 = time.perf_counter()
        compute_omega(scene, model.hand, wrt, cfg.resting_pose, grid)
        best = min(best, time.perf_counter() - t0)
        best_floor = min(best_floor, scene.replay_seconds())
        rays = scene.rays_cast
    scene.record = None
    cells = pose.rel(np.asarray(cfg.resting_pose), grid_poses(grid, cfg.resting_pose))
    full_rays, full_seconds = _full_ray_set(scene, model.hand, wrt, cells)
    return {
        "object": cfg.name,
        "wrt": wrt.name,
        "cells": grid.cells,
        "omega_seconds": best,
        "raycast_floor_seconds": best_floor,
        "rays": rays,
        "ratio": best / best_floor if best_floor > 0 else None,
        "unpruned_arm_rays": full_rays,
        "unpruned_arm_raycast_seconds": full_seconds,
    }


def bench_plan(object_name: str = "powerdrill", level: str = "high", true_offset=(0.02, -0.01, 0.1),
               threads: int | None = None, swept_path: str | None = None) -> dict:
    """First-action search time at H = 1, 2, 3 from the initial belief (cold planner caches each
    time, best of three runs for H = 1, 2; :func:`planning_model` has loaded the compiled
    kernels), and one full belief update —
    swept path, contacts, transition — with a simulated observation. ``threads``: the search's
    thread count, ``swept_path`` the update's swept-path form (default: planner.yaml's each)."""
    from ..backends.geometric import GeometricBackend
    from ..wrt.loop import initial_belief
    from ..wrt.likelihood import observation_loglik
    from ..wrt.planner import default_robot, feasibility, planning_model
    from ..wrt.search import ForwardSearch
    from ..wrt.update import update

    cfg = load_object(object_name)
    params = load_planner()
    if threads is not None:
        params = params.model_copy(update={"search": params.search.model_copy(update={"threads": threads})})
    if swept_path is not None:
        params = params.model_copy(update={"belief": params.belief.model_copy(update={"swept_path": swept_path})})
    model = planning_model(cfg, level, params)
    belief = initial_belief(cfg, model, level)
    out: dict = {"object": cfg.name, "cells": belief.cells, "wrts": len(cfg.wrts), "threads": params.search.thread_count(),
                 "cores": os.cpu_count(), "swept_path": params.belief.swept_path}
    for h, repeats in ((1, 3), (2, 3), (3, 1)):
        seconds = []
        for _ in range(repeats):  # the best of a few runs, each from cold planner caches
            model._loglik_cache.clear()
            model.feasible, model.tree_feasible = feasibility(cfg, params, default_robot())
            action, info = ForwardSearch(model, horizon=h).decide(belief)
            seconds.append(info["seconds"])
        out[f"plan_h{h}_seconds"] = min(seconds)
        out[f"plan_h{h}_action"] = action
        out[f"plan_h{h}_nodes"] = info["nodes"]
    e = belief.mls(model.params.belief)
    wrt = next(w for w in cfg.wrts if model.feasible(w, e))
    backend = GeometricBackend(cfg, seed=0)
    backend.reset(np.asarray(cfg.resting_pose) + np.asarray(true_offset))
    obs = backend.execute(wrt, e)
    cells = belief.poses().reshape(-1, 3)
    cpos = np.array([c.position for c in obs.contacts]).reshape(-1, 3)
    cnrm = np.array([c.normal for c in obs.contacts]).reshape(-1, 3)
    times = []
    for _ in range(4):  # the first run also loads the swept-path kernel: best of the other three
        t0 = time.perf_counter()
        update(belief, lambda prior: observation_loglik(model.sdf, model.hand, cells, obs, swept=True,
                                                        prior=prior.ravel(), swept_path=model.params.belief.swept_path,
                                                        grid=(belief.shape, belief.spacing)).reshape(prior.shape),
               cpos, cnrm, model.com, model.params.transition)
        times.append(time.perf_counter() - t0)
    out["belief_update_seconds"] = min(times[1:])
    out["belief_update_wrt"] = wrt.name
    out["belief_update_contacts"] = len(obs.contacts)
    out["belief_update_swept_points"] = int(len(obs.swept))
    return out
