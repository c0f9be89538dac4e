"""Bad .pomdp files, chapter-2 configs (configs/finite/*.yaml) and command-line options, each
through the installed ``rrg``: (id, how to build the input and arguments, words the error
sentence must hold). Append to CASES to add one.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import pytest
import yaml
from harness import DELETE, assert_error, assert_nothing_lost, edited, rrg, snapshot, write_yaml

NAN, INF = float("nan"), float("inf")


@dataclass(frozen=True)
class Case:
    id: str
    make: Callable  # (world, case folder) -> (argv, extra env)
    needles: tuple


HEAD = "discount: 0.9\nstates: 2\nactions: 1\nobservations: 1\n"
OK_TO = "T: 0 identity\nO: 0 uniform\n"


def pomdp(id, text, *needles, args=("--timeout", "2")):
    def make(world, d):
        path = d / "m.pomdp"
        path.write_bytes(text if isinstance(text, bytes) else text.encode())
        return ["solve", path, *args], {}
    return Case(id, make, ("m.pomdp", *needles))


def finite(id, path, value, *needles):
    def make(world, d):
        data = edited(yaml.safe_load(world.finite.read_text()), path, value)
        return ["build-model", "--config", write_yaml(d / "f.yaml", data), "--json"], {}
    return Case(id, make, ("f.yaml", *needles))


def cli(id, args, *needles, setup=None, env=None):
    """``args`` with '{case}' replaced by this case's folder; ``setup(world, folder)`` prepares files."""
    def make(world, d):
        if setup:
            setup(world, d)
        return [a.replace("{case}", str(d)) if isinstance(a, str) else a for a in args], dict(env or {})
    return Case(id, make, needles)


def _finished_run(world, d):
    (d / "run").mkdir()
    (d / "run" / "run.jsonl").write_text('{"type": "step", "index": 1}\n{"type": "outcome", "outcome": "success"}\n')


def _interrupted_run(world, d):
    (d / "run").mkdir()
    (d / "run" / "run.jsonl").write_text('{"type": "step", "index": 1}\n{"type": "step", "index": 2}\n{"type": "st')


def _pictures_only(world, d):
    (d / "run").mkdir()
    (d / "run" / "step01.png").write_bytes(b"\x89PNG")


def _gif_folder(world, d):
    (d / "rec.gif").mkdir()


def _cache_is_a_file(world, d):
    (d / "cache").write_text("not a folder")


def _big_uniform(states: int) -> str:
    return (f"# the issue's model: {states:,} states, uniform matrices\ndiscount: 0.95\nvalues: reward\n"
            f"states: {states}\nactions: 2\nobservations: 2\nstart: uniform\n"
            "T: 0 uniform\nO: 0 uniform\nR: 0 : * : * : * 1\nT: 1 uniform\nO: 1 uniform\nR: 1 : * : * : * 0\n")


EX = ["execute", "--object", "tiny", "--backend", "geometric"]

CASES = [
    # --- .pomdp files (rrg solve) ---------------------------------------------------------
    pomdp("empty", "", "no statements"),
    pomdp("comments-only", "# nothing here\n# at all\n", "no statements"),
    pomdp("binary", bytes(range(256)), "UTF-8"),
    pomdp("bad-character", HEAD + "T: 0 identity ?\n", "line 5", "unexpected character"),
    pomdp("negative-probability", HEAD.replace("states: 2", "states: 2") + "T: 0 : 0 : 0 1.5\nT: 0 : 0 : 1 -0.5\n"
          "T: 0 : 1 : 1 1\nO: 0 uniform\n", "line 5", "outside [0, 1]"),
    pomdp("probability-above-one", HEAD + "T: 0 identity\nO: 0 : 0 : 0 2\n", "line 6", "outside [0, 1]"),
    pomdp("row-not-one", HEAD + "T: 0 : 0 : 0 0.5\nT: 0 : 1 : 1 1\nO: 0 uniform\n", "line 5", "sums to 0.5"),
    pomdp("row-never-given", HEAD + "T: 0 : 0 : 0 1\nO: 0 uniform\n", "never given"),
    pomdp("start-negative", HEAD + "start: 1.5 -0.5\n" + OK_TO, "line 5", "outside [0, 1]"),
    pomdp("start-long", HEAD + "start: 0.5 0.3 0.2\n" + OK_TO, "line 5", "needs 2 probabilities"),
    pomdp("discount-one", HEAD.replace("0.9", "1") + OK_TO, "line 1", "below 1", "0.95"),
    pomdp("discount-zero", HEAD.replace("0.9", "0") + OK_TO, "line 1", "(0, 1]"),
    pomdp("discount-big", HEAD.replace("0.9", "1.5") + OK_TO, "line 1", "(0, 1]"),
    pomdp("no-discount", HEAD.replace("discount: 0.9\n", "") + OK_TO, "never declares 'discount:'"),
    pomdp("no-observations", HEAD.replace("observations: 1\n", "") + "T: 0 identity\n", "never declares"),
    pomdp("huge-number", HEAD + "T: 0 identity\nO: 0 uniform\nR: 0 : * : * : * 1e999\n", "line 7", "too large"),
    pomdp("unknown-state", "discount: 0.9\nstates: a b\nactions: 1\nobservations: 1\nT: 0 : c : a 1\n", "line 5", "unknown state"),
    pomdp("index-range", HEAD + "T: 0 identity\nO: 0 : 7 : 0 1\n", "line 6", "out of range"),
    pomdp("duplicate-names", "discount: 0.9\nstates: a a\n", "line 2", "duplicate"),
    pomdp("too-few-numbers", HEAD + "T: 0\n1 0 0\nO: 0 uniform\n", "line 5", "needs 4"),
    pomdp("declared-late", HEAD + OK_TO + "states: 3\n", "line 7", "before the first"),
    # sparse models: refused at the line whose entries make the model big, 'T: 0 uniform'
    pomdp("uniform-12000", _big_uniform(12_000), "line 8", "12,000 states", "GB", "--max-memory"),
    pomdp("uniform-30000", _big_uniform(30_000), "line 8", "30,000 states", "GB"),
    pomdp("count-absurd", "discount: 0.9\nstates: 99999999999999\n", "line 2", "GB"),
    pomdp("max-memory-small", _big_uniform(2_000), "2,000 states", "0.1 GB", args=("--max-memory", "0.1")),
    # --- configs/finite/*.yaml (rrg build-model) --------------------------------------------
    finite("unknown-field", "solver.epsilom", 0.1, "solver.epsilom", "unknown field"),
    finite("discount-one", "discount", 1.0, "'discount'"),
    finite("fingers-three", "robot.fingers", 3, "robot.fingers"),
    finite("rectangle-inverted", "objects.0", [0.0, 0.0, -0.06, 0.03], "x1 > x0"),
    finite("timeout-nan", "solver.timeout", NAN, "solver.timeout", "finite"),
    finite("epsilon-zero", "solver.epsilon", 0.0, "solver.epsilon"),
    finite("width-inf", "robot.finger_width", INF, "robot.finger_width", "finite"),
    finite("p-miss-one", "noise.p_miss", 1.0, "noise.p_miss"),
    finite("name-path", "name", "../../x", "'name'", "letters, digits"),
    finite("missing-goal", "goal", DELETE, "'goal'", "missing"),
    finite("corner-no-point", "goal.point", None, "goal.point"),
    cli("finite-missing", ["build-model", "--config", "{case}/none.yaml"], "none.yaml", "not found"),
    cli("finite-syntax", ["build-model", "--config", "{case}/bad.yaml"], "bad.yaml", "line",
        setup=lambda w, d: (d / "bad.yaml").write_text("robot: {fingers: 1\n")),
    # --- command-line options -------------------------------------------------------------
    cli("no-command", ["no-such-command"], "no-such-command", "--help"),
    cli("missing-object", ["plan"], "--object", "--help"),
    cli("horizon-text", ["plan", "--object", "tiny", "--horizon", "abc"], "--horizon"),
    cli("horizon-zero", ["plan", "--object", "tiny", "--horizon", "0"], "--horizon"),
    cli("unknown-option", ["plan", "--object", "tiny", "--bogus"], "--bogus"),
    cli("uncertainty", ["plan", "--object", "tiny", "--uncertainty", "medium"], "--uncertainty", "'high' or 'low'"),
    cli("leaf", ["plan", "--object", "tiny", "--leaf", "value"], "--leaf"),
    cli("unknown-object", ["plan", "--object", "nothing"], "unknown object 'nothing'", "tiny"),
    cli("object-not-yaml", ["precompute", "--object", "/etc"], "unknown object"),
    cli("precompute-wrt", ["precompute", "--object", "tiny", "--wrt", "nope"], "no WRT 'nope'", "goal"),
    cli("seed-negative", EX + ["--seed", "-1"], "--seed"),
    cli("strategy", EX + ["--strategy", "greedy"], "--strategy", "rrg-info"),
    cli("backend-unknown", ["execute", "--object", "tiny", "--backend", "quantum"], "quantum", "geometric"),
    cli("backend-robot", ["execute", "--object", "tiny", "--backend", "robot"], "robot backend"),
    cli("true-pose-nan", EX + ["--true-pose", "nan,0,0"], "--true-pose", "finite"),
    cli("true-pose-inf", EX + ["--true-pose", "0.1,inf,0"], "--true-pose", "finite"),
    cli("true-pose-off-table", EX + ["--true-pose", "3,0,0"], "--true-pose", "off the table"),
    cli("true-pose-out-of-reach", EX + ["--true-pose", "0.44,0.59,0"], "--true-pose", "reach"),
    cli("true-pose-malformed", EX + ["--true-pose", "1,2"], "--true-pose", "x,y,theta"),
    cli("record-geometric", EX + ["--record", "{case}/a.gif"], "--record", "PyBullet"),
    cli("record-not-gif", ["execute", "--object", "tiny", "--record", "{case}/a.png"], "--record", ".gif"),
    cli("record-is-folder", ["execute", "--object", "tiny", "--record", "{case}/rec.gif"], "--record", "folder",
        setup=_gif_folder),
    cli("out-finished-run", EX + ["--out", "{case}/run"], "--out", "finished run", "new folder", setup=_finished_run),
    cli("out-interrupted-run", EX + ["--out", "{case}/run"], "--out", "unfinished run (2 step(s)", setup=_interrupted_run),
    cli("out-pictures", EX + ["--out", "{case}/run"], "--out", "pictures", setup=_pictures_only),
    cli("out-is-file", EX + ["--out", "/etc/hostname"], "--out", "is a file"),
    cli("grasp-out-finished", ["grasp", "--object", "tiny", "--backend", "geometric", "--out", "{case}/run"],
        "--out", "finished run", setup=_finished_run),
    cli("solve-missing", ["solve", "{case}/none.pomdp"], "none.pomdp", "not found"),
    cli("solve-timeout-zero", ["solve", "{case}/x.pomdp", "--timeout", "0"], "--timeout"),
    cli("solve-max-memory-zero", ["solve", "{case}/x.pomdp", "--max-memory", "0"], "--max-memory"),
    cli("build-seed", ["build-model", "--config", "{case}/x.yaml", "--seed", "-1"], "--seed"),
    cli("bench-threads", ["bench", "plan", "--object", "tiny", "--threads", "0"], "--threads"),
    cli("bench-repeats", ["bench", "precompute", "--object", "tiny", "--repeats", "0"], "--repeats"),
    cli("bench-object", ["bench", "precompute", "--object", "nothing"], "unknown object 'nothing'"),
    cli("report-trials", ["report", "finite", "--trials", "many"], "--trials"),
    cli("report-trials-zero", ["report", "finite", "--trials", "0"], "--trials"),
    cli("report-unknown", ["report", "chapter9"], "chapter9"),
    cli("cache-is-a-file", ["precompute", "--object", "tiny", "--force"], "cache", "RRG_CACHE",
        setup=_cache_is_a_file, env={"RRG_CACHE": "{case}/cache"}),
    cli("root-without-objects", ["precompute"], "no objects", setup=lambda w, d: (d / "configs").mkdir(),
        env={"RRG_ROOT": "{case}"}),
]


@pytest.mark.parametrize("case", CASES, ids=lambda c: c.id)
def test_bad_model_or_option_is_one_clear_sentence(case, world, case_dir, unchanged):
    args, env = case.make(world, case_dir)
    env = {k: v.replace("{case}", str(case_dir)) for k, v in env.items()}
    mine = snapshot(case_dir)  # e.g. an earlier run in --out: it must stay as it was
    res = rrg(args, {**world.env, **env}, cwd=case_dir)
    assert_error(res, *case.needles)
    assert res.out == ""
    assert_nothing_lost(mine, snapshot(case_dir), (case_dir,))
