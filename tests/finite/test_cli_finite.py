"""`rrg build-model` and `rrg solve` through the CLI: JSON keys, caching, graphs, bad .pomdp files."""

import json
from pathlib import Path

import pytest
import yaml

from rrg_cli.cli.app import main

DATA = Path(__file__).parent / "data"
CONFIGS = Path(__file__).resolve().parents[2] / "configs" / "finite"
BUILD_KEYS = ["abstract_states", "actions", "observations", "alpha_vectors", "lower", "upper",
              "hsvi_seconds", "stopped_on_time", "artifact"]
SOLVE_KEYS = ["states", "actions", "observations", "lower", "upper", "seconds", "alpha_vectors"]


@pytest.fixture(autouse=True)
def _cache(tmp_path, monkeypatch):
    monkeypatch.setenv("RRG_CACHE", str(tmp_path / "cache"))


def run(argv, capsys):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    out = capsys.readouterr()
    return exc.value.code, out.out, out.err


def quick_config(tmp_path) -> Path:
    """The stepped block with a 1 s solver budget (the numbers are not the point here)."""
    cfg = yaml.safe_load((CONFIGS / "stepped_block.yaml").read_text())
    cfg["solver"] = {"epsilon": 0.01, "timeout": 1.0}
    path = tmp_path / "stepped_quick.yaml"
    path.write_text(yaml.safe_dump(cfg))
    return path


def test_solve_tiger_json_keys_exactly(capsys):
    code, out, err = run(["solve", str(DATA / "tiger.pomdp"), "--timeout", "5", "--epsilon", "0.01", "--json"], capsys)
    assert code == 0
    data = json.loads(out)
    # the keys, then the seed of HSVI's trials, the CPU time, threads and whether it converged
    assert list(data) == SOLVE_KEYS + ["seed", "cpu_seconds", "threads", "converged"]
    assert data["seed"] == 0
    assert (data["states"], data["actions"], data["observations"]) == (2, 3, 2)
    assert data["lower"] <= 19.37 + 0.01 and data["upper"] >= 19.37 - 0.01
    assert data["upper"] - data["lower"] <= 0.01


def test_build_model_json_keys_cache_and_graph(tmp_path, capsys):
    cfg = quick_config(tmp_path)
    code, out, err = run(["build-model", "--config", str(cfg), "--json"], capsys)
    assert code == 0
    data = json.loads(out)
    assert list(data) == BUILD_KEYS
    assert data["abstract_states"] == 38 and data["actions"] == 5
    assert data["lower"] <= data["upper"]
    assert data["stopped_on_time"] is (data["upper"] - data["lower"] > 0.01)
    assert Path(data["artifact"]).exists() and Path(data["artifact"]).with_suffix(".pomdp").exists()
    # a second run reuses the artifact; --graph writes the policy graph
    dot = tmp_path / "g" / "policy.dot"
    code, out2, err2 = run(["build-model", "--config", str(cfg), "--graph", str(dot)], capsys)
    assert code == 0 and "up to date" in err2
    text = dot.read_text()
    assert text.startswith('digraph "stepped_block"') and "->" in text
    assert 'n0 [label="down"' in text  # the thesis's policy also starts by moving down (Fig. 2-14)


@pytest.mark.parametrize("body, line", [
    ("discount: 0.9\nstates: 2\nactions: 1\nobservations: 1\nT: 0 identity\nO: 0 : 7 : 0 1\n", 6),
    ("discount: 0.9\nstates: 2\nactions: 1\nobservations: 1\nfoo: 3\n", 5),
])
def test_malformed_pomdp_through_the_cli(tmp_path, capsys, body, line):
    bad = tmp_path / "bad.pomdp"
    bad.write_text(body)
    code, out, err = run(["solve", str(bad), "--json"], capsys)
    assert code != 0
    assert "Traceback" not in err and out == ""
    msg = " ".join(err.split())
    assert f"line {line}:" in msg and "bad.pomdp" in msg
    assert msg.count(". ") == 0 and msg.endswith(".")  # one sentence


def test_graph_file_must_be_dot(tmp_path, capsys):
    code, out, err = run(["build-model", "--config", str(quick_config(tmp_path)), "--graph", str(tmp_path / "g.png")], capsys)
    assert code != 0 and "Traceback" not in err and ".dot" in err


def test_solve_writes_the_policy_and_simulates_it(tmp_path, capsys):
    out_file = tmp_path / "tiger.policy"
    code, out, err = run(["solve", str(DATA / "tiger.pomdp"), "--timeout", "5", "--epsilon", "0.01", "--threads", "1",
                          "--policy-out", str(out_file), "--simulate", "500", "--seed", "2", "--json"], capsys)
    assert code == 0
    data = json.loads(out)
    assert data["threads"] == 1 and data["policy_out"] == str(out_file)
    assert out_file.read_text().count("<Vector action=") == data["alpha_vectors"]
    sim = data["simulation"]
    assert sim["runs"] == 500 and sim["seed"] == 2 and sim["ci95"][0] < sim["mean"] < sim["ci95"][1]
    assert sim["ci95"][0] < 19.37 < sim["ci95"][1]


@pytest.mark.parametrize("argv, words", [
    (["--policy-out", "p.txt"], ".policy (SARSOP XML) or .h5"),
    (["--threads", "0"], "--threads"),
    (["--max-memory", "0.1"], "--max-memory"),
    (["--policy-out", "{big}/p.policy"], "cannot be written"),   # under a file, not a folder
])
def test_solve_option_errors_are_one_sentence(tmp_path, capsys, argv, words):
    big = tmp_path / "big.pomdp"
    big.write_text("discount: 0.95\nstates: 3000\nactions: 2\nobservations: 2\nT: * uniform\nO: * uniform\n")
    code, out, err = run(["solve", str(big), *[a.replace("{big}", str(big)) for a in argv], "--json"], capsys)
    assert code != 0 and out == "" and "Traceback" not in err
    assert words in err and err.strip().endswith(".")
