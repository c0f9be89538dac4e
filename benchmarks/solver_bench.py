"""`rrg solve` on the standard benchmark models, side by side with SARSOP's figures (issue 18).

    .venv/bin/python benchmarks/solver_bench.py [--out DIR] [--timeout 60] [--threads N]
        [--models tiger,tagavoid,rs44,rs55,rs57,rs78]

Writes the models to DIR (default /tmp/solver_bench): Tiger from tests/finite/data, TagAvoid
(:func:`tag_avoid`) and RockSample[n, k] in ZMDP's variant (:func:`rrg_cli.finite.rocksample.rocksample`).
Each model is solved in its own process (one at a time), which reports the parse time, the
bounds after each trial, wall and CPU seconds and its peak memory (ru_maxrss); the table gives
the time to 99 % of SARSOP's 60-s lower bound from the issue's table, and how far the solve ran
past its --timeout. Only RockSample[4,4] is known to be SARSOP's very file (it converges to
SARSOP's 17.9245); the other layouts, and this Tag, are from the published definitions and may
differ from the files SARSOP was run on, so their times to SARSOP's figure compare different
models. Hallway and Hallway2 are not here: their maps are not available offline.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
# SARSOP's lower bound after 60 s and its time to 99 % of it (the table)
SARSOP = {"tiger": (19.371, 0.01), "tagavoid": (-6.317, 8.0), "rs44": (17.9245, 0.04), "rs55": (19.237, 1.2),
          "rs57": (23.918, 9.0), "rs78": (20.35, None)}
ZMDP_ROCKS = {"rs44": (4, ((3, 1), (2, 1), (1, 3), (1, 0)), None),
              "rs55": (5, ((2, 4), (0, 4), (3, 3), (2, 2), (4, 1)), 20.0),
              "rs57": (5, ((1, 0), (2, 1), (1, 2), (2, 2), (4, 2), (0, 3), (3, 4)), 20.0),
              "rs78": (7, ((2, 0), (0, 1), (3, 1), (6, 3), (2, 4), (3, 4), (5, 5), (1, 6)), 20.0)}


def tag_avoid():
    """Tag (Pineau, Gordon & Thrun 2003) with the avoiding opponent: 29 cells (a 10 × 2 hall and a
    3 × 3 room above columns 5–7), states robot × opponent cell plus one absorbing 'tagged' (842);
    actions north, south, east, west, tag (−1 a step; tag +10 on the opponent's cell, else −10);
    the opponent moves away from the robot (0.8, shared by the away moves that are open) or stays
    (0.2); the robot reads its own cell, or 'same' on the opponent's (30 observations)."""
    import scipy.sparse as sp

    from rrg_cli.finite.pomdp import POMDP

    cells = [(x, y) for y in range(2) for x in range(10)] + [(x, y) for y in range(2, 5) for x in range(5, 8)]
    at = {c: i for i, c in enumerate(cells)}
    C = len(cells)
    S, tagged = C * C + 1, C * C
    moves = [(0, 1), (0, -1), (1, 0), (-1, 0)]

    def step(c, d):
        n = (c[0] + d[0], c[1] + d[1])
        return n if n in at else c

    rows, cols, vals = [[] for _ in range(5)], [[] for _ in range(5)], [[] for _ in range(5)]
    R = np.full((5, S), -1.0)
    for r in range(C):
        for o in range(C):
            s, rc, oc = r * C + o, cells[r], cells[o]
            away = [d for d in moves if (d[0] and d[0] * (oc[0] - rc[0]) >= 0) or (d[1] and d[1] * (oc[1] - rc[1]) >= 0)]
            dist = {o: 0.2}
            for d in away:
                n = at[step(oc, d)]
                dist[n] = dist.get(n, 0.0) + 0.8 / len(away)
            for a in range(5):
                if a == 4 and r == o:
                    succ, R[a, s] = {tagged: 1.0}, 10.0
                else:
                    nr = r if a == 4 else at[step(rc, moves[a])]
                    succ = {nr * C + no: p for no, p in dist.items()}
                    if a == 4:
                        R[a, s] = -10.0
                for t, p in succ.items():
                    rows[a].append(s), cols[a].append(t), vals[a].append(p)
    for a in range(5):
        rows[a].append(tagged), cols[a].append(tagged), vals[a].append(1.0)
    R[:, tagged] = 0.0
    Ts = [sp.csr_matrix((vals[a], (rows[a], cols[a])), shape=(S, S)) for a in range(5)]
    obs = np.array([C if r == o else r for r in range(C) for o in range(C)] + [C])
    O = sp.csr_matrix((np.ones(S), (np.arange(S), obs)), shape=(S, C + 1))
    start = np.r_[np.full(C * C, 1.0 / (C * C)), 0.0]
    names = [f"r{r}o{o}" for r in range(C) for o in range(C)] + ["tagged"]
    return POMDP(tuple(names), ("north", "south", "east", "west", "tag"), tuple(f"c{i}" for i in range(C)) + ("same",),
                 Ts, [O] * 5, R, 0.95, start).validate("tagavoid")


def write_models(out: Path, wanted: list[str]) -> dict[str, Path]:
    from rrg_cli.finite.pomdp_format import write_pomdp
    from rrg_cli.finite.rocksample import rocksample

    out.mkdir(parents=True, exist_ok=True)
    files = {}
    for name in wanted:
        path = out / f"{name}.pomdp"
        if name == "tiger":
            path.write_text((ROOT / "tests" / "finite" / "data" / "tiger.pomdp").read_text())
        elif name == "tagavoid":
            write_pomdp(tag_avoid(), path)
        else:
            n, rocks, d0 = ZMDP_ROCKS[name]
            write_pomdp(rocksample(n, rocks, start=(0, n // 2), d0=d0, variant="zmdp"), path)
        files[name] = path
    return files


def worker(path: str, timeout: float, threads: int | None) -> None:
    """One model in this process: parse, warm up, solve; one JSON line on stdout."""
    from rrg_cli.finite.hsvi import HSVISolver, solve_info, warm_up
    from rrg_cli.finite.pomdp_format import read_pomdp

    warm_up()
    t = time.perf_counter()
    m = read_pomdp(path, max_bytes=int(16e9))
    parse = time.perf_counter() - t
    _, r = solve_info(HSVISolver(timeout=timeout, epsilon=1e-3, threads=threads), m)
    print(json.dumps({"parse": parse, "states": m.shape[0], "lower": r.lower, "upper": r.upper, "seconds": r.seconds,
                      "cpu": r.cpu_seconds, "threads": r.threads, "history": r.history,
                      "maxrss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}))


def time_to(history, target: float) -> float | None:
    """The first time the lower bound reached 99 % of target (within 1 % of |target| below it)."""
    goal = target - 0.01 * abs(target)
    return next((t for t, lo, _ in history if lo >= goal), None)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("/tmp/solver_bench"))
    ap.add_argument("--timeout", type=float, default=60.0)
    ap.add_argument("--threads", type=int, default=None)
    ap.add_argument("--models", default="tiger,tagavoid,rs44,rs55,rs57,rs78")
    ap.add_argument("--worker", nargs=2, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.worker:
        return worker(args.worker[0], float(args.worker[1]), args.threads)
    files = write_models(args.out, [w.strip() for w in args.models.split(",") if w.strip()])
    print(f"load average before: {os.getloadavg()}")
    print("| model | states | parse s | rrg [lower, upper] | wall s (timeout) | CPU s | peak MB | "
          "to 99 % of SARSOP's lower: SARSOP / rrg |")
    print("|---|---|---|---|---|---|---|---|")
    for name, path in files.items():
        cmd = [sys.executable, __file__, "--worker", str(path), str(args.timeout)]
        if args.threads:
            cmd += ["--threads", str(args.threads)]
        res = subprocess.run(cmd, capture_output=True, text=True, env={**os.environ, "PYTHONPATH": str(ROOT)})
        if res.returncode:
            print(f"| {name} | failed: {res.stderr.strip().splitlines()[-1]} |")
            continue
        d = json.loads(res.stdout.strip().splitlines()[-1])
        target, sarsop_t = SARSOP[name]
        t = time_to(d["history"], target)
        print(f"| {name} | {d['states']} | {d['parse']:.3f} | [{d['lower']:.4f}, {d['upper']:.4f}] | "
              f"{d['seconds']:.2f} ({args.timeout:g}) | {d['cpu']:.1f} | {d['maxrss_mb']:.0f} | "
              f"{sarsop_t if sarsop_t is not None else '–'} / {'never' if t is None else f'{t:.2f}'} |")
    print(f"load average after: {os.getloadavg()}")


if __name__ == "__main__":
    main()
