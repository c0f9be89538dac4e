"""Running an experiment: precompute in this process, then every trial without a finished
record on a local process pool or a Dask cluster, each record written the moment it arrives.

Both paths run :func:`rrg_cli.experiments.trial.run_trial_spec`. With more than one worker
the planner searches on one thread per worker (``search.threads = 1``): the workers already
fill the cores. One worker runs the trials in this process with the planner's own threads.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import threading
import time
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

from ..backends import precompute_collision
from ..core.errors import RrgError
from ..core.object_config import load_object
from ..wrt.precompute import precompute_object
from .config import Experiment, TrialSpec
from .results import ResultStore
from .trial import failed_record, object_inputs, run_trial_spec, trial_key

Keyed = tuple[TrialSpec, str]
WORKER_LOG = "_workers.log"  # "_": not a record to pyarrow.dataset
OnRecord = Callable[[dict], None]


@dataclass(frozen=True)
class SweepResult:
    trials: int
    ran: int
    reused: int
    failed: int
    seconds: float
    keys: list[str]


def keyed_trials(experiment: Experiment, on_precompute: Callable[[str, str], None] | None = None) -> list[Keyed]:
    """Every trial with its key. Precomputes each (object, uncertainty) here, once, so that no
    worker ever computes an Ω artifact, and reads the artifacts' keys for the trial keys."""
    inputs: dict[tuple[str, str], dict] = {}
    out = []
    for spec in experiment.trials:
        where = (spec.object_path, spec.uncertainty)
        if where not in inputs:
            if on_precompute:
                on_precompute(spec.object, spec.uncertainty)
            cfg = load_object(spec.object_path)
            precompute_object(cfg, spec.uncertainty)
            if spec.uncertainty == "high":  # the variable-resolution belief's fine grid plans on the low Ω
                precompute_object(cfg, "low")
            if spec.backend == "pybullet":  # the world's convex pieces: no worker decomposes the mesh
                precompute_collision(cfg)
            inputs[where] = object_inputs(*where)
        out.append((spec, trial_key(spec, inputs[where])))
    return out


def run_experiment(experiment: Experiment, results: Path, workers: int = 1, scheduler: str | None = None,
                   on_precompute: Callable[[str, str], None] | None = None,
                   on_start: Callable[[int], None] | None = None, on_record: OnRecord | None = None) -> SweepResult:
    """Run the trials of ``experiment`` that have no finished record in ``results``.

    A record that says 'failed' is run again. ``on_start(n)`` is told how many trials will
    run, ``on_record(record)`` sees each record once it is on disk."""
    t0 = time.perf_counter()
    store = ResultStore(results)
    keyed = keyed_trials(experiment, on_precompute)
    store.write_manifest({"name": experiment.name, "config": str(Path(experiment.path).resolve()),
                          "description": experiment.config.description,
                          "config_text": Path(experiment.path).read_text(), "keys": [k for _, k in keyed]})
    todo = [(s, k) for s, k in keyed if store.status(k) != "ok"]
    if on_start:
        on_start(len(todo))
    failed = 0

    def done(record: dict) -> None:
        nonlocal failed
        store.write(record)
        failed += record["status"] != "ok"
        if on_record:
            on_record(record)

    if scheduler and todo:
        _on_dask(todo, scheduler, done)
    elif workers > 1 and len(todo) > 1:
        _on_pool(todo, min(workers, len(todo)), done, store.folder / WORKER_LOG)
    else:
        for spec, key in todo:
            done(run_trial_spec(spec, key))
    return SweepResult(len(keyed), len(todo), len(keyed) - len(todo), failed, time.perf_counter() - t0,
                       [k for _, k in keyed])


def _on_pool(todo: list[Keyed], workers: int, done: OnRecord, log: Path) -> None:
    """At most ``workers`` trials in flight, so that the progress shows what is running and a
    worker that dies (a crash in the physics engine) takes only its own and its neighbours'
    trials with it: those are recorded as failed and the pool is started afresh. The workers'
    own output goes to ``log``."""
    pending = list(reversed(todo))
    ctx = multiprocessing.get_context("spawn")  # no fork of a process holding threads and numba state
    while pending:
        pool = ProcessPoolExecutor(workers, mp_context=ctx, initializer=_worker_start,
                                   initargs=(os.getpid(), str(log)))
        running: dict = {}
        try:
            while pending or running:
                while pending and len(running) < workers:
                    spec, key = pending.pop()
                    running[pool.submit(run_trial_spec, spec, key, 1)] = (spec, key)
                finished, _ = wait(running, return_when=FIRST_COMPLETED)
                for fut in finished:
                    record = fut.result()  # BrokenProcessPool when a worker died
                    running.pop(fut)
                    done(record)
        except BrokenProcessPool:
            for fut, (spec, key) in running.items():
                ok = fut.done() and not fut.cancelled() and fut.exception() is None
                done(fut.result() if ok else failed_record(spec, key, 1, "its worker process died while it ran "
                                                                         "(a crash in a native library?)"))
        finally:
            pool.shutdown(wait=False, cancel_futures=True)


def _worker_start(parent: int, log: str) -> None:
    """A pool worker: Ctrl-C is the parent's to handle; what C libraries print (PyBullet's
    banner at every world) goes to ``log``, not into the parent's ``--json`` stdout or its
    progress bar; and the worker exits when its parent is gone (even SIGKILLed) instead of
    running on as an orphan."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    fd = os.open(log, os.O_WRONLY | os.O_CREAT | os.O_APPEND, 0o644)
    os.dup2(fd, 1)
    os.dup2(fd, 2)
    os.close(fd)

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(0.5)
        os._exit(1)

    threading.Thread(target=watch, daemon=True, name="rrg-parent-watch").start()


def _on_dask(todo: list[Keyed], scheduler: str, done: OnRecord) -> None:
    """Every trial as one task on the cluster at ``scheduler``; records come back to this
    process and are written here (the workers need no access to the results folder)."""
    from distributed import Client, as_completed

    try:
        client = Client(scheduler, timeout="20s")
    except (OSError, TimeoutError, ValueError) as exc:
        raise RrgError(f"cannot reach the Dask scheduler at {scheduler} ({exc}); start it (e.g. 'dask scheduler') "
                       f"or drop --scheduler to run on this machine.") from None
    with client:
        futures = {client.submit(run_trial_spec, spec, key, 1, pure=False): (spec, key) for spec, key in todo}
        try:
            for fut in as_completed(futures):
                spec, key = futures[fut]
                try:
                    record = fut.result()
                except Exception as exc:  # noqa: BLE001 -- e.g. KilledWorker: this trial's failure
                    record = failed_record(spec, key, 1, f"the Dask task failed: {type(exc).__name__}: {exc}")
                done(record)
                fut.release()
        finally:
            client.cancel([f for f in futures if not f.done()])
