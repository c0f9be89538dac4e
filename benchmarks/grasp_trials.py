"""Many seeded grasp trials of one object and strategy; prints one JSON summary on stdout.

    .venv/bin/python benchmarks/grasp_trials.py --object powerdrill --strategy rrg-info --seeds 20

Each trial draws its true pose from the initial uncertainty with its seed (§4.2) and runs the
on-line loop exactly as ``rrg execute`` does. Per-trial JSON lines go to ``--out`` (default
``runs/trials-<object>-<strategy>-<backend>.jsonl``).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

from rrg_cli.backends import make_backend
from rrg_cli.core.object_config import load_object
from rrg_cli.wrt.loop import run_trial, sample_true_pose
from rrg_cli.wrt.planner import planning_model
from rrg_cli.wrt.precompute import precompute_object


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--object", default="powerdrill")
    ap.add_argument("--strategy", default="rrg-info")
    ap.add_argument("--backend", default="pybullet")
    ap.add_argument("--uncertainty", default="high")
    ap.add_argument("--horizon", type=int, default=2)
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--first-seed", type=int, default=0)
    ap.add_argument("--out", type=Path)
    a = ap.parse_args()

    cfg = load_object(a.object)
    precompute_object(cfg, a.uncertainty)
    model = planning_model(cfg, a.uncertainty)
    out = a.out or Path("runs") / f"trials-{cfg.name}-{a.strategy}-{a.backend}.jsonl"
    out.parent.mkdir(parents=True, exist_ok=True)
    rows = []
    with open(out, "w") as fh:
        for seed in range(a.first_seed, a.first_seed + a.seeds):
            backend = make_backend(a.backend, cfg, seed=seed)
            t0 = time.perf_counter()
            r = run_trial(cfg, model, a.strategy, backend, sample_true_pose(cfg, a.uncertainty, seed), seed,
                          a.uncertainty, a.horizon)
            close = getattr(backend, "close", None)
            if close:
                close()
            row = {"seed": seed, "success": r.success, "declared": r.declared_success, "outcome": r.outcome,
                   "actions": r.actions, "seconds": time.perf_counter() - t0, "true_pose": r.true_pose}
            rows.append(row)
            fh.write(json.dumps(row) + "\n")
            print(f"seed {seed:3d}: {r.outcome:16s} actions {r.actions:2d}  {row['seconds']:.1f} s", file=sys.stderr)
    outcomes: dict[str, int] = {}
    for r in rows:
        outcomes[r["outcome"]] = outcomes.get(r["outcome"], 0) + 1
    print(json.dumps({
        "object": cfg.name, "strategy": a.strategy, "backend": a.backend, "uncertainty": a.uncertainty,
        "horizon": a.horizon, "trials": len(rows),
        "success_rate": float(np.mean([r["success"] for r in rows])),
        "mean_actions": float(np.mean([r["actions"] for r in rows])),
        "mean_seconds": float(np.mean([r["seconds"] for r in rows])),
        "outcomes": outcomes, "seeds": [a.first_seed, a.first_seed + a.seeds - 1], "record": str(out),
    }))


if __name__ == "__main__":
    main()
