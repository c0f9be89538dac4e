"""``rrg experiment``: --json keys, reuse of finished trials, failed trials recorded and rerun."""

import json

import pytest

from rrg_cli.cli.app import main
from rrg_cli.experiments.results import ResultStore

KEYS = {"config", "trials", "ran", "reused", "failed", "results", "seconds", "summary"}
ROW_KEYS = {"object", "strategy", "uncertainty", "horizon", "leaf", "delta", "trials", "success_rate", "declared_rate",
            "declared_precision", "mean_actions", "mean_seconds"}


def run(argv, capsys):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    out = capsys.readouterr()
    assert exc.value.code == 0, out.err
    return json.loads(out.out)


@pytest.fixture
def config(trial_box, write_experiment):
    def make(count=2):
        return write_experiment({"objects": [str(trial_box)], "backend": "geometric", "seeds": {"count": count},
                                 "strategies": ["open-loop", "rrg-goal", {"strategy": "rrg-info", "horizon": 1}]})
    return make


def test_json_keys_and_a_rerun_reuses_every_finished_trial(config, tmp_path, capsys):
    results = tmp_path / "results"
    first = run(["experiment", str(config()), "--results", str(results), "--workers", "1", "--json"], capsys)
    assert set(first) == KEYS
    assert (first["trials"], first["ran"], first["reused"], first["failed"]) == (6, 6, 0, 0)
    assert first["results"] == str(results) and first["seconds"] > 0
    assert [(r["strategy"], r["horizon"]) for r in first["summary"]] == [("open-loop", None), ("rrg-goal", None),
                                                                         ("rrg-info", 1)]
    for row in first["summary"]:
        assert set(row) == ROW_KEYS and row["trials"] == 2 and row["object"] == "trialbox"
        assert 0 <= row["success_rate"] <= 1
    assert first["summary"][0]["mean_actions"] == 1.0 and first["summary"][0]["declared_rate"] == 0.0
    # each record says which transition model planned it (no calibration here: the prior)
    assert {r["transition_source"] for r in ResultStore(results).records()} == {"default"}
    again = run(["experiment", str(config()), "--results", str(results), "--workers", "1", "--json"], capsys)
    assert (again["ran"], again["reused"]) == (0, 6) and again["summary"] == first["summary"]
    # more seeds: only the new trials run
    more = run(["experiment", str(config(3)), "--results", str(results), "--workers", "1", "--json"], capsys)
    assert (more["trials"], more["ran"], more["reused"]) == (9, 3, 6)
    assert len(list(results.glob("*.parquet"))) == 9


def test_a_trial_that_raises_is_recorded_failed_and_runs_again_next_time(config, tmp_path, capsys, monkeypatch):
    import rrg_cli.experiments.trial as trial

    real = trial._run

    def flaky(spec, params):
        if spec.seed == 1:
            raise RuntimeError("the simulator fell over")
        return real(spec, params)

    monkeypatch.setattr(trial, "_run", flaky)
    results = tmp_path / "results"
    out = run(["experiment", str(config()), "--results", str(results), "--workers", "1", "--json"], capsys)
    assert (out["ran"], out["failed"]) == (6, 3)
    assert [r["trials"] for r in out["summary"]] == [1, 1, 1]  # failed trials stay out of the rates
    failed = [r for r in ResultStore(results).records() if r["status"] == "failed"]
    assert {r["seed"] for r in failed} == {1}
    assert {r["error"] for r in failed} == {"RuntimeError: the simulator fell over"}
    monkeypatch.setattr(trial, "_run", real)
    out = run(["experiment", str(config()), "--results", str(results), "--workers", "1", "--json"], capsys)
    assert (out["ran"], out["reused"], out["failed"]) == (3, 3, 0)


def test_workers_and_scheduler_together_is_one_sentence(config, capsys):
    with pytest.raises(SystemExit) as exc:
        main(["experiment", str(config()), "--workers", "2", "--scheduler", "tcp://127.0.0.1:8786"])
    err = capsys.readouterr().err
    assert exc.value.code != 0 and "--workers" in err and "--scheduler" in err and "Traceback" not in err


def test_the_default_results_folder_is_named_after_the_config(tmp_path):
    from rrg_cli.core.configio import project_root
    from rrg_cli.experiments.config import default_results

    assert default_results(tmp_path / "fig4_7.yaml") == project_root() / "results" / "fig4_7"
