"""The robot backend's usage errors: one sentence naming the option and the fix, exit ≠ 0."""

import pytest

from robot_drivers import one_sentence
from rrg_cli.cli.app import main


def run(argv, capsys):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    out = capsys.readouterr()
    return exc.value.code, out.out, out.err


@pytest.mark.parametrize("command", ["execute", "grasp"])
@pytest.mark.parametrize("argv, words", [
    (["--backend", "robot"], "the robot backend needs its driver's address; add --connect"),
    (["--backend", "geometric", "--connect", "127.0.0.1:7000"], "--connect is the address of a robot driver and needs --backend robot"),
    (["--backend", "robot", "--connect", "nowhere"], "--connect 'nowhere' is not HOST:PORT"),
])
def test_connect_and_backend_go_together(robot_box, capsys, command, argv, words):
    code, out, err = run([command, "--object", str(robot_box), *argv], capsys)
    assert code != 0 and out == ""
    assert words in one_sentence(err)


def test_no_driver_at_the_address_is_one_sentence(robot_box, capsys):
    code, out, err = run(["execute", "--object", str(robot_box), "--backend", "robot", "--connect", "127.0.0.1:1"], capsys)
    assert code != 0 and "no robot driver answers at 127.0.0.1:1" in one_sentence(err)


@pytest.mark.parametrize("argv, words", [
    (["--sim", "mujoco"], "--sim 'mujoco' is not a simulator"),
    (["--sim", "geometric", "--seed", "1", "--true-pose", "0,0,0"], "--true-pose and --seed both place the object"),
    (["--sim", "geometric", "--listen", "here"], "--listen 'here' is not HOST:PORT"),
])
def test_driver_serve_refuses_bad_options(robot_box, capsys, argv, words):
    code, out, err = run(["driver", "serve", "--object", str(robot_box), *argv], capsys)
    assert code != 0 and out == "" and words in one_sentence(err)
