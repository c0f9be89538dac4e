import numpy as np
import pytest

from rrg_cli.robot.wam import Robot


@pytest.fixture(scope="session")
def robot() -> Robot:
    return Robot.load()


@pytest.fixture
def rng():
    return np.random.default_rng(7)
