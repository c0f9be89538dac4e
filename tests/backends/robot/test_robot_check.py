"""``rrg driver check``: a conforming driver passes; drivers breaking one rule each fail,
naming the message and the rule, with a non-zero exit and one JSON object on stdout."""

import json

import pytest

from robot_drivers import Forgetful, LateHello, MissingField, WrongVersion, garbage_after_hello, in_thread, one_sentence
from rrg_cli.backends.robot.sim_driver import SimulatorDriver
from rrg_cli.cli.app import main
from rrg_cli.core.object_config import load_object


def check(address, obj, capsys, *more):
    with pytest.raises(SystemExit) as exc:
        main(["driver", "check", address, "--object", str(obj), "--json", *more])
    out = capsys.readouterr()
    return exc.value.code, json.loads(out.out), out.err


def test_the_reference_driver_conforms(robot_box, capsys):
    code, result, err = check(in_thread(SimulatorDriver("geometric", load_object(robot_box))), robot_box, capsys)
    assert code == 0, err
    assert result["conforms"] and result["failed"] is None
    checked = {f["message"] for f in result["findings"]}
    assert {"hello", "reset", "execute", "lift", "unknown type", "malformed line"} <= checked


def test_the_reference_driver_process_conforms_over_a_unix_socket(robot_box, driver_process, capsys):
    import tempfile

    with tempfile.TemporaryDirectory(dir="/tmp") as folder:  # a short path: Unix socket paths have a limit
        path = f"{folder}/d.sock"
        address = driver_process(["-m", "rrg_cli", "driver", "serve", "--sim", "geometric", "--object", str(robot_box),
                                  "--listen", f"unix:{path}", "--json"])
        assert address == f"unix:{path}"
        code, result, err = check(address, robot_box, capsys)
    assert code == 0 and result["conforms"], err


@pytest.mark.parametrize("make, message, rule", [
    (lambda cfg: in_thread(WrongVersion("geometric", cfg)), "hello", "protocol is 'rrg-robot/1'"),
    (lambda cfg: in_thread(MissingField("geometric", cfg)), "execute", "the reply's fields and types"),
    (lambda cfg: in_thread(LateHello("geometric", cfg)), "hello", "a reply within 0.5 s"),  # it sleeps 3 s
    (lambda cfg: garbage_after_hello(SimulatorDriver("geometric", cfg)), "execute", "one JSON object per line"),
    (lambda cfg: in_thread(Forgetful("geometric", cfg)), "hello", "a trial outlives its connection"),
])
def test_a_driver_breaking_a_rule_fails_naming_the_message_and_the_rule(robot_box, capsys, make, message, rule):
    address = make(load_object(robot_box))
    # a short timeout only where lateness is the rule under test: a loaded machine must not fail the others
    more = ["--timeout", "0.5"] if "within" in rule else []
    code, result, err = check(address, robot_box, capsys, *more)
    assert code != 0 and not result["conforms"]
    assert result["failed"]["message"] == message and result["failed"]["rule"].startswith(rule)
    assert f"message '{message}' breaks the rule \"{rule}" in one_sentence(err)
