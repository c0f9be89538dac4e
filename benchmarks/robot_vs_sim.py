"""``--backend robot`` against ``rrg driver serve --sim SIM --seed S`` versus ``--backend SIM
--seed S``, per seed: the same actions and outcome? and what the protocol cost. Prints one
JSON object on stdout, a line per seed on stderr.

    PYTHONPATH=. .venv/bin/python benchmarks/robot_vs_sim.py --object powerdrill --sim pybullet \\
        --seeds 0-9 --out /tmp/robot-vs-sim [--reference '/tmp/pb{seed}.json']

``--reference`` reads the in-process runs' ``--json`` output instead of running them again.
The overhead is the time between sending each request and reading its reply, less the time
the driver says it worked (``busy_seconds``): sockets and JSON on both sides, as a fraction
of the trial's wall time (``seconds``).
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path


def rrg(*args: str) -> list[str]:
    return [sys.executable, "-m", "rrg_cli", *args]


def grasp(object_name: str, backend: list[str], seed: int, out: Path) -> dict:
    proc = subprocess.run(rrg("grasp", "--object", object_name, *backend, "--seed", str(seed), "--out", str(out),
                              "--json"), capture_output=True, text=True)
    if proc.returncode != 0:
        raise SystemExit(f"seed {seed}: {' '.join(backend)} failed: {proc.stderr.strip().splitlines()[-1]}")
    return json.loads(proc.stdout)


def over_driver(object_name: str, sim: str, seed: int, out: Path) -> dict:
    driver = subprocess.Popen(rrg("driver", "serve", "--sim", sim, "--object", object_name, "--seed", str(seed),
                                  "--listen", "127.0.0.1:0", "--json"), stdout=subprocess.PIPE,
                              stderr=subprocess.DEVNULL, text=True)
    try:
        ready = json.loads(driver.stdout.readline())
        return grasp(object_name, ["--backend", "robot", "--connect", ready["listening"]], seed, out)
    finally:
        driver.terminate()
        driver.wait(timeout=60)


def seeds_of(text: str) -> list[int]:
    lo, _, hi = text.partition("-")
    return list(range(int(lo), int(hi or lo) + 1))


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--object", default="powerdrill")
    ap.add_argument("--sim", default="pybullet", choices=("pybullet", "geometric"))
    ap.add_argument("--seeds", default="0-9")
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--reference", help="in-process --json outputs, e.g. '/tmp/pb{seed}.json'")
    args = ap.parse_args()
    rows = []
    for seed in seeds_of(args.seeds):
        if args.reference:
            ref = json.loads(Path(args.reference.format(seed=seed)).read_text())
        else:
            ref = grasp(args.object, ["--backend", args.sim], seed, args.out / f"{args.sim}-s{seed}")
        got = over_driver(args.object, args.sim, seed, args.out / f"robot-s{seed}")
        link = got["driver"]
        row = {"seed": seed, "match": [s["wrt"] for s in got["steps"]] == [s["wrt"] for s in ref["steps"]]
               and got["outcome"] == ref["outcome"] and got["success"] == ref["success"],
               "actions": [s["wrt"] for s in got["steps"]], "reference_actions": [s["wrt"] for s in ref["steps"]],
               "outcome": got["outcome"], "reference_outcome": ref["outcome"],
               "same_entropies": [s["entropy"] for s in got["steps"]] == [s["entropy"] for s in ref["steps"]],
               # both must plan with one calibration: a calibration rewritten between the two runs
               # (another process calibrating into the same cache) changes the plans, not the protocol
               "transition": got["transition"], "same_transition": got["transition"] == ref["transition"],
               "trial_seconds": got["seconds"], "overhead_seconds": link["overhead_seconds"],
               "overhead_fraction": link["overhead_seconds"] / got["seconds"], "messages": link["messages"],
               "bytes": link["bytes_sent"] + link["bytes_received"]}
        rows.append(row)
        print(f"seed {seed}: {'same' if row['match'] else 'DIFFERENT'} {row['outcome']} after {len(row['actions'])} "
              f"action(s); protocol {row['overhead_seconds']:.3f} s of {row['trial_seconds']:.1f} s "
              f"({100 * row['overhead_fraction']:.2f} %)", file=sys.stderr)
    fractions = [r["overhead_fraction"] for r in rows]
    print(json.dumps({"object": args.object, "sim": args.sim, "all_match": all(r["match"] for r in rows),
                      "max_overhead_fraction": max(fractions), "mean_overhead_fraction": sum(fractions) / len(fractions),
                      "seeds": rows}))


if __name__ == "__main__":
    main()
