"""Fixtures of the backend tests."""

import pytest

from backend_objects import box_config


@pytest.fixture(scope="session")
def box_cfg():
    return box_config()
