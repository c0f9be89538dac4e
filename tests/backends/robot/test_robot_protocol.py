"""rrg-robot/1 without sockets: framing, the reply rules, and rrg's values through the wire."""

import json

import numpy as np
import pytest

from rrg_cli.backends.robot.address import parse_address
from rrg_cli.backends.robot.protocol import PROTOCOL, Violation, check_reply, config_hash, decode, encode
from rrg_cli.backends.robot.wire import observation_fields, observation_from, outcome_fields, outcome_from
from rrg_cli.core.backend import GraspOutcome
from rrg_cli.core.errors import ConfigError
from rrg_cli.core.observation import Contact, Observation

SENSORS = ["f1_tip", "palm_pad.0"]


def observation(rng):
    return Observation(
        stop_pose=np.vstack([rng.normal(size=(3, 4)), [0, 0, 0, 1]]),
        contacts=(Contact("f1_tip", rng.normal(size=3), rng.normal(size=3), 2),),
        swept=rng.normal(size=(40, 3)), swept_stage=rng.integers(0, 4, 40),
        finger_angles=rng.normal(size=3), finger_contact=np.array([True, False, True]), reached_end=False)


def through_wire(fields: dict) -> dict:
    return decode(encode(fields).rstrip(b"\n"), "test")


def test_an_observation_crosses_the_wire_bit_for_bit():
    obs = observation(np.random.default_rng(0))
    back = observation_from(through_wire(observation_fields(obs)), SENSORS, 3)
    np.testing.assert_array_equal(back.stop_pose, obs.stop_pose)
    np.testing.assert_array_equal(back.swept, obs.swept)
    np.testing.assert_array_equal(back.swept_stage, obs.swept_stage)
    np.testing.assert_array_equal(back.finger_angles, obs.finger_angles)
    np.testing.assert_array_equal(back.finger_contact, obs.finger_contact)
    assert back.contacts[0].sensor == "f1_tip" and back.contacts[0].stage == 2
    np.testing.assert_array_equal(back.contacts[0].position, obs.contacts[0].position)


def test_an_outcome_crosses_the_wire():
    out = GraspOutcome(True, "success", held=True, relative_pose=np.array([0.001, -0.002, 0.03]),
                       contacts=("f1_tip",), details={"max_tilt": np.float64(0.1), "nan": float("nan")})
    back = outcome_from(through_wire(outcome_fields(out)))
    assert back.success and back.held and back.contacts == ("f1_tip",)
    np.testing.assert_array_equal(back.relative_pose, out.relative_pose)
    assert back.details == {"max_tilt": 0.1, "nan": None}  # NaN is not JSON


def test_observations_naming_other_sensors_or_fingers_are_refused():
    fields = observation_fields(observation(np.random.default_rng(1)))
    with pytest.raises(Violation, match="sensor 'f1_tip'"):
        observation_from(fields, ["palm_pad.0"], 3)
    with pytest.raises(Violation, match="2 fingers"):
        observation_from({**fields, "fingers": fields["fingers"][:2]}, SENSORS, 3)


def test_a_reply_must_echo_its_id_and_hold_its_fields_with_their_types():
    good = {"id": 4, "ok": True, "trial": "t1", "true_pose": None}
    assert check_reply("reset", 4, good)["trial"] == "t1"
    with pytest.raises(Violation, match="echo the request's id 4"):
        check_reply("reset", 4, {**good, "id": 5})
    with pytest.raises(Violation, match="field 'trial' is missing"):
        check_reply("reset", 4, {"id": 4, "ok": True, "true_pose": None})
    with pytest.raises(Violation, match="field 'true_pose' must be a list of 3 numbers"):
        check_reply("reset", 4, {**good, "true_pose": [0, "1", 2]})
    refusal = check_reply("reset", 4, {"id": 4, "ok": False, "error": {"code": "estop", "message": "pressed"}})
    assert refusal["error"]["code"] == "estop"
    with pytest.raises(Violation, match="code"):
        check_reply("reset", 4, {"id": 4, "ok": False, "error": {"code": "oops", "message": ""}})


def test_lines_that_are_not_json_objects_and_nan_are_refused():
    with pytest.raises(Violation, match="not JSON"):
        decode(b"{'a': 1}", "execute")
    with pytest.raises(Violation, match="not JSON"):
        decode(b'{"a": NaN}', "execute")
    with pytest.raises(Violation, match="JSON object"):
        decode(b"[1, 2]", "execute")
    with pytest.raises(ValueError):
        encode({"a": float("nan")})


def test_the_configuration_hash_is_of_content_and_stable():
    assert config_hash() == config_hash() and len(config_hash()) == 64
    assert json.loads(encode({"protocol": PROTOCOL}))["protocol"] == "rrg-robot/1"


@pytest.mark.parametrize("text", ["localhost", "host:port", "1.2.3.4:70000", "unix:", ""])
def test_bad_addresses_are_one_sentence_naming_the_option(text):
    with pytest.raises(ConfigError, match="--connect"):
        parse_address(text)


def test_addresses_parse():
    assert str(parse_address("127.0.0.1:7000")) == "127.0.0.1:7000"
    assert parse_address("unix:/tmp/d.sock").path == "/tmp/d.sock"
    assert parse_address("[::1]:7").host == "::1"


def test_a_swept_point_that_is_not_three_numbers_is_named():
    fields = observation_fields(observation(np.random.default_rng(2)))
    reply = {"id": 1, "ok": True, "observation": fields, "true_pose": None}
    assert check_reply("execute", 1, reply) is reply
    for bad in ([0.0, True, 0.0], [0.0, 0.0], [0.0, "1", 0.0]):
        broken = {**fields, "swept": [*fields["swept"][:7], bad, *fields["swept"][8:]]}
        with pytest.raises(Violation, match="field 'swept' item 7 must be a list of 3 numbers"):
            check_reply("execute", 1, {**reply, "observation": broken})
