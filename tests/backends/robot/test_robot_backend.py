"""The robot backend against drivers in threads: the handshake and its refusals, a reply past
its timeout, a reply that is not JSON, a connection dropped between WRTs."""

import numpy as np
import pytest

from robot_drivers import (Forgetful, LateExecute, MissingField, OtherConfig, WrongVersion, garbage_after_hello,
                           hangs_up_after_execute, in_thread)
from rrg_cli.backends.geometric import GeometricBackend
from rrg_cli.backends.robot import RobotBackend, parse_address
from rrg_cli.backends.robot.sim_driver import SimulatorDriver
from rrg_cli.core.errors import DriverError
from rrg_cli.core.link_config import LinkConfig, LinkTimeouts, Reconnect
from rrg_cli.core.object_config import load_object
from rrg_cli.wrt.loop import run_trial
from rrg_cli.wrt.planner import planning_model

QUICK = LinkConfig(timeouts=LinkTimeouts(connect=5, hello=5, reset=30, execute=0.5, lift=30),
                   reconnect=Reconnect(attempts=1, wait=0.0))


@pytest.fixture
def cfg(robot_box):
    return load_object(robot_box)


def backend(cfg, address, link=QUICK, seed=0):
    return RobotBackend(cfg, parse_address(address), seed=seed, link=link)


def test_a_trial_through_the_backend_is_the_in_process_trial(cfg):
    model = planning_model(cfg, "high")
    truth = np.array([0.02, -0.01, 0.1])
    link = QUICK.model_copy(update={"timeouts": QUICK.timeouts.uniform(60)})
    robot = backend(cfg, in_thread(SimulatorDriver("geometric", cfg)), link, seed=4)
    a = run_trial(cfg, model, "rrg-goal", robot, truth, seed=4)
    b = run_trial(cfg, model, "rrg-goal", GeometricBackend(cfg, 4), truth, seed=4)
    assert [s.wrt for s in a.steps] == [s.wrt for s in b.steps]
    assert [s.entropy for s in a.steps] == [s.entropy for s in b.steps]  # the same numbers, not close ones
    assert (a.outcome, a.success) == (b.outcome, b.success)
    assert a.true_pose == b.true_pose  # the driver reports where it placed the object
    assert robot.link.stats.messages == 2 + len(a.steps) + 1  # hello, reset, the WRTs, lift


def test_a_driver_of_another_protocol_version_is_refused(cfg):
    with pytest.raises(DriverError, match=r"speaks 'rrg-robot/2' but rrg speaks 'rrg-robot/1'"):
        backend(cfg, in_thread(WrongVersion("geometric", cfg)))


def test_a_driver_built_for_other_robot_or_hand_configs_is_refused(cfg):
    with pytest.raises(DriverError, match="robot/hand configuration 000000000000.*configs/robot.yaml"):
        backend(cfg, in_thread(OtherConfig("geometric", cfg)))


def test_nothing_listening_is_one_sentence_naming_the_address(cfg):
    with pytest.raises(DriverError, match=r"no robot driver answers at 127\.0\.0\.1:1 .*rrg driver serve"):
        backend(cfg, "127.0.0.1:1")


def test_a_reply_past_its_timeout_ends_the_trial_naming_the_message(cfg):
    robot = backend(cfg, in_thread(LateExecute("geometric", cfg)))
    robot.reset(np.zeros(3))
    with pytest.raises(DriverError, match=r"did not answer 'execute' \(WRT 'goal', step 1\) within 0\.5 s"):
        robot.execute(cfg.goal_wrt, np.zeros(3))


def test_a_reply_that_is_not_json_is_a_broken_protocol(cfg):
    robot = backend(cfg, garbage_after_hello(SimulatorDriver("geometric", cfg)))
    robot.reset(np.zeros(3))
    with pytest.raises(DriverError, match=r"broke rrg-robot/1 in its reply to 'execute'.*not JSON"):
        robot.execute(cfg.goal_wrt, np.zeros(3))


def test_a_reply_missing_a_field_names_it(cfg):
    link = QUICK.model_copy(update={"timeouts": QUICK.timeouts.uniform(60)})
    robot = backend(cfg, in_thread(MissingField("geometric", cfg)), link)
    robot.reset(np.zeros(3))
    with pytest.raises(DriverError, match=r"field 'observation' field 'reached_end' is missing"):
        robot.execute(cfg.goal_wrt, np.zeros(3))


def test_a_connection_dropped_between_wrts_is_made_again(cfg):
    link = QUICK.model_copy(update={"timeouts": QUICK.timeouts.uniform(60)})
    address, hung_up = hangs_up_after_execute(SimulatorDriver("geometric", cfg))
    robot = backend(cfg, address, link)
    robot.reset(np.zeros(3))
    first = robot.execute(cfg.goal_wrt, np.zeros(3))
    assert hung_up.wait(30)
    second = robot.execute(cfg.goal_wrt, np.zeros(3))  # after the driver hung up
    assert first.stop_pose.shape == second.stop_pose.shape == (4, 4)
    assert robot.link.stats.reconnects == 1
    assert robot.link.stats.messages == 5  # hello, reset, execute, hello again, execute


def test_a_driver_that_lost_the_trial_on_reconnecting_is_refused(cfg):
    link = QUICK.model_copy(update={"timeouts": QUICK.timeouts.uniform(60)})
    robot = backend(cfg, in_thread(Forgetful("geometric", cfg)), link)
    robot.reset(np.zeros(3))
    robot.link.close()
    with pytest.raises(DriverError, match="without trial .* run the trial again"):
        robot.execute(cfg.goal_wrt, np.zeros(3))
