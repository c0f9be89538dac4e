"""One trial of an experiment: a :class:`TrialSpec` in, one record (a dict of
:data:`rrg_cli.experiments.results.SCHEMA`) out. The only place that builds a trial's
backend and planning model; the local pool and Dask workers both call
:func:`run_trial_spec`.

A trial depends on its spec alone, never on what its worker ran before: the Ω artifacts,
SDF and hand are loaded once per process and object, but every trial gets fresh planner
caches (the root's feasibility memo answers for the first estimate it was asked at, so a
shared one would make a trial depend on the order the worker met them).
"""

from __future__ import annotations

import contextlib
import json
import os
import socket
import sys
import threading
import time
from functools import lru_cache

import numpy as np

from ..backends import make_backend, world_fingerprint
from ..core.backend import within_goal_tolerance
from ..core.configio import project_root
from ..core.errors import RrgError
from ..core.object_config import ObjectConfig, load_object
from ..core.planner_config import load_planner
from ..store.keys import cache_key, file_hash
from ..wrt.loop import StepRecord, run_trial, sample_true_pose
from ..wrt.planner import default_robot, feasibility, planning_model, with_search
from ..wrt.precompute import object_model, omega_location
from ..wrt.search import PlanningModel
from .calibrate import calibration_key, resolve_transition
from .config import TrialSpec
from .results import RECORD_SCHEMA


def object_inputs(object_path: str, level: str) -> dict:
    """What a trial reads of its object and the world, beside its spec: the object config and
    mesh, the Ω artifacts' keys (so a recomputed Ω reruns the trials), the robot and hand."""
    cfg = load_object(object_path)
    model = object_model(cfg)
    clustering = load_planner().clustering
    configs = project_root() / "configs"
    return {
        "object": cfg.key_dump(exclude={"folder"}),
        "mesh": model.mesh_digest,
        "omega": {w.name: omega_location(model, w, level, clustering)[1] for w in cfg.wrts},
        "omega_fine": ({w.name: omega_location(model, w, "low", clustering)[1] for w in cfg.wrts}
                       if level == "high" else None),
        "robot": file_hash(configs / "robot.yaml"),
        "hand": file_hash(configs / "hand.yaml"),
        # a new calibration of a world reruns that world's trials planned with it
        "calibration": {b: calibration_key(cfg, b) for b in ("pybullet", "geometric")},
    }


def trial_key(spec: TrialSpec, inputs: dict) -> str:
    """sha256 of everything that determines the trial (``inputs``: :func:`object_inputs`), the
    world's behaviour version among it (a changed world reruns its trials).

    The planner's thread count is left out: the search's answer does not depend on it."""
    planner = json.loads(spec.planner)
    planner["search"].pop("threads", None)
    return cache_key("trial", {
        **inputs, "planner": planner, "strategy": spec.strategy, "horizon": spec.horizon, "leaf": spec.leaf,
        "delta": spec.delta, "uncertainty": spec.uncertainty, "backend": spec.backend, "seed": spec.seed,
        "transition": spec.transition, "world": world_fingerprint(spec.backend),
    })


def run_trial_spec(spec: TrialSpec, key: str, threads: int | None = None) -> dict:
    """Run one trial; a trial that raises becomes a record with status 'failed' and the
    exception's message (no traceback), so a sweep goes on. ``threads``: the planner's
    ``search.threads`` in this worker (default: the spec's)."""
    t0 = time.perf_counter()
    params = spec.planner_config()
    threads = threads or params.search.thread_count()
    try:
        return _record(spec, key, threads, *_run(spec, with_search(params, threads=threads)))
    except Exception as exc:  # noqa: BLE001 -- any failure is this trial's, not the sweep's
        message = str(exc) if isinstance(exc, RrgError) else f"{type(exc).__name__}: {exc}"
        return failed_record(spec, key, threads, message, time.perf_counter() - t0)


def failed_record(spec: TrialSpec, key: str, threads: int, message: str, seconds: float = 0.0) -> dict:
    """The record of a trial that did not finish (it raised, or its worker died)."""
    return {**_identity(spec, key, threads), "status": "failed", "error": " ".join(message.split()),
            "success": False, "declared_success": False, "outcome": "error", "actions": 0, "seconds": seconds,
            "steps": []}


@lru_cache(maxsize=4)  # a worker meets the trials sorted by object: both grids of two objects
def _base_model(object_path: str, mtime: float, level: str) -> PlanningModel:
    return planning_model(load_object(object_path), level)


def _fresh(base: PlanningModel, choice, goal, clock: "_Clock", robot, goal_tables=None) -> PlanningModel:
    """``base``'s stored Ω and field with this trial's parameters, goal and fresh caches."""
    exact, tree = feasibility(base.object, choice.params, robot, clock.timed)
    return PlanningModel(object=base.object, hand=base.hand, sdf=base.sdf, omegas=base.omegas, params=choice.params,
                         feasible=exact, tree_feasible=tree, goal=goal, goal_tables=goal_tables,
                         transitions=dict(choice.transitions), skipped=dict(base.skipped),
                         goal_reliability=choice.goal_reliability)


def _run(spec: TrialSpec, params):
    cfg = load_object(spec.object_path)
    mtime = cfg.path.stat().st_mtime
    choice = resolve_transition(cfg, spec.backend, spec.transition, params)
    goal = choice.goal_of(cfg)
    clock = _Clock()
    robot = default_robot()
    model = _fresh(_base_model(spec.object_path, mtime, spec.uncertainty), choice, goal, clock, robot)
    fine = None
    if spec.uncertainty == "high" and choice.params.resolution.enabled:  # the variable-resolution belief
        fine = _fresh(_base_model(spec.object_path, mtime, "low"), choice, goal, clock, robot,
                      goal_tables=model.goal_tables)
    with _native_output_muted():
        backend = make_backend(spec.backend, cfg, seed=spec.seed)
    observer = _Observer(cfg, model, backend, clock)
    try:
        result = run_trial(cfg, model, spec.strategy, backend, sample_true_pose(cfg, spec.uncertainty, spec.seed),
                           spec.seed, spec.uncertainty, spec.horizon, spec.leaf, on_step=observer, fine_model=fine)
    finally:
        close = getattr(backend, "close", None)
        if close:
            close()
    return result, observer.rows, choice.source


@contextlib.contextmanager
def _native_output_muted():
    """File descriptors 1 and 2 to /dev/null for a moment: PyBullet prints a banner on every
    world it opens, which would cut through a sweep's progress bar (and is the same each time)."""
    sys.stdout.flush()
    sys.stderr.flush()
    saved = os.dup(1), os.dup(2)
    null = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(null, 1)
        os.dup2(null, 2)
        yield
    finally:
        os.dup2(saved[0], 1)
        os.dup2(saved[1], 2)
        for fd in (*saved, null):
            os.close(fd)


class _Clock:
    """Seconds spent in F_τ, summed over the search's threads."""

    def __init__(self):
        self.seconds = 0.0
        self._lock = threading.Lock()

    def timed(self, feasible):
        def call(wrt, e):
            t = time.perf_counter()
            try:
                return feasible(wrt, e)
            finally:
                with self._lock:
                    self.seconds += time.perf_counter() - t
        return call


class _Observer:
    """The loop's ``on_step``: per step, what the belief says about the truth (the
    diagnostics of why P(G) stalls: the goal mass at the true pose, the tolerance-box mass at
    the MLS, the MLS itself) and the feasibility time since the previous step."""

    def __init__(self, cfg: ObjectConfig, model: PlanningModel, backend, clock: _Clock):
        self.model, self.backend, self.clock = model, backend, clock
        self.goal = cfg.goal_wrt.name
        self.table = model.omegas[self.goal].table
        self.box = np.nonzero(within_goal_tolerance(cfg.goal, self.table.cells).reshape(self.table.grid.shape))
        self.rows: list[dict] = []
        self._clocked = 0.0

    def __call__(self, rec: StepRecord, belief) -> None:
        truth = np.asarray(self.backend.true_pose(), float)
        mls = belief.mls(self.model.params.belief)
        spent, self._clocked = self.clock.seconds - self._clocked, self.clock.seconds
        self.rows.append({
            "true_pose": truth.tolist(), "mls": mls.tolist(), "feasibility_seconds": spent,
            "p_goal_truth": self.model.goal_probability(belief, truth, self.goal),
            "p_box": belief.shifted_probability(mls, self.table.e0, self.table.grid, self.box),
        })


def _identity(spec: TrialSpec, key: str, threads: int) -> dict:
    return {"key": key, "schema": RECORD_SCHEMA, "experiment": spec.experiment, "object": spec.object,
            "strategy": spec.strategy, "uncertainty": spec.uncertainty, "horizon": spec.horizon, "leaf": spec.leaf,
            "delta": spec.delta, "backend": spec.backend, "seed": spec.seed, "threads": threads,
            "planner": spec.planner, "host": socket.gethostname(), "finished": time.time(), "error": None}


def _record(spec: TrialSpec, key: str, threads: int, result, rows: list[dict], transition: str) -> dict:
    summary = result.summary()
    steps = [{**s, "values": {str(k): float(v) for k, v in s["values"].items()}, **row}
             for s, row in zip(summary["steps"], rows)]
    return {**_identity(spec, key, threads), "status": "ok", "success": result.success,
            "declared_success": result.declared_success, "outcome": result.outcome, "actions": result.actions,
            "seconds": result.seconds, "true_pose": result.true_pose, "final_mls": result.final_mls,
            "details": json.dumps(summary["details"], default=_plain), "steps": steps,
            "transition_source": transition}


def _plain(obj):
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, np.generic):
        return obj.item()
    return str(obj)

