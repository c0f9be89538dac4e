"""Whole trials over a real socket with the driver in its own process: ``rrg execute
--backend robot`` against ``rrg driver serve`` is the in-process trial, a driver killed
mid-WRT ends the trial with one sentence and a kept record."""

import json

import pytest

from robot_drivers import one_sentence
from rrg_cli.cli.app import main
from rrg_cli.store.run_record import read_record


def rrg(argv, capsys):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    out = capsys.readouterr()
    return exc.value.code, out.out, out.err


def serve_args(sim, obj, *more):
    return ["-m", "rrg_cli", "driver", "serve", "--sim", sim, "--object", str(obj), "--listen", "127.0.0.1:0",
            "--json", *more]


def execute(capsys, obj, backend, seed, out, *more):
    code, stdout, err = rrg(["execute", "--object", str(obj), "--strategy", "rrg-goal", "--seed", str(seed),
                             "--backend", *backend, "--out", str(out), "--json", *more], capsys)
    assert code == 0, err
    return json.loads(stdout)


def same_trial(a: dict, b: dict) -> None:
    assert [s["wrt"] for s in a["steps"]] == [s["wrt"] for s in b["steps"]]
    assert [s["entropy"] for s in a["steps"]] == [s["entropy"] for s in b["steps"]]
    assert (a["outcome"], a["success"], a["actions"]) == (b["outcome"], b["success"], b["actions"])


def test_execute_over_the_socket_is_the_in_process_trial(robot_box, driver_process, tmp_path, capsys):
    # the driver serves trials in sequence: its pose and noise come from each reset's seed
    address = driver_process(serve_args("geometric", robot_box))
    for seed in (2, 5):
        local = execute(capsys, robot_box, ["geometric"], seed, tmp_path / f"g{seed}")
        remote = execute(capsys, robot_box, ["robot", "--connect", address], seed, tmp_path / f"r{seed}")
        same_trial(remote, local)
        assert set(remote) == set(local)  # the same --json keys
        assert remote["true_pose"] == local["true_pose"]  # as the simulator driver reports it
        assert (remote["success_source"], local["success_source"]) == ("driver", "simulator")
        assert remote["driver"]["world"]["backend"] == "geometric" and local["driver"] is None
        outcome = read_record(tmp_path / f"r{seed}" / "run.jsonl").outcome
        assert outcome["success_source"] == "driver"


def test_a_driver_with_its_own_seed_draws_the_pose_and_noise_of_that_seed(robot_box, driver_process, tmp_path, capsys):
    address = driver_process(serve_args("geometric", robot_box, "--seed", "7"))
    local = execute(capsys, robot_box, ["geometric"], 7, tmp_path / "g")
    remote = execute(capsys, robot_box, ["robot", "--connect", address], 0, tmp_path / "r")  # rrg's seed is overruled
    same_trial(remote, local)
    assert remote["true_pose"] == local["true_pose"]


@pytest.mark.slow
def test_a_pybullet_trial_over_the_socket_is_the_in_process_trial(robot_box, driver_process, tmp_path, capsys):
    address = driver_process(serve_args("pybullet", robot_box, "--seed", "3"))
    local = execute(capsys, robot_box, ["pybullet"], 3, tmp_path / "p")
    remote = execute(capsys, robot_box, ["robot", "--connect", address], 3, tmp_path / "r")
    same_trial(remote, local)


def test_a_driver_killed_mid_wrt_ends_the_trial_in_one_sentence_and_keeps_the_record(
        robot_box, driver_process, tmp_path, capsys):
    address = driver_process(["tests/backends/robot/robot_drivers.py", "killer", "--object", str(robot_box)])
    # an estimate far off: rrg-goal needs more than one WRT
    code, stdout, err = rrg(["execute", "--object", str(robot_box), "--strategy", "rrg-goal", "--seed", "1",
                             "--true-pose", "0.035,0.02,0.25", "--backend", "robot", "--connect", address,
                             "--out", str(tmp_path / "r"), "--json"], capsys)
    assert code != 0 and stdout == ""
    assert driver_process.procs[0].wait(timeout=30) == -9  # it really was SIGKILLed
    sentence = one_sentence(err)
    assert "went away while answering 'execute' (WRT 'goal', step 2)" in sentence
    assert "keeps the trial's 1 finished step(s)" in sentence
    record = read_record(tmp_path / "r" / "run.jsonl")
    assert record.interrupted and len(record.steps) == 1
