"""Fixtures of the robot backend's tests: a small box object and driver processes."""

import pytest

from robot_drivers import start_subprocess


@pytest.fixture
def robot_box(small_box):
    """A small box (coarse grid, one top-down goal WRT) whose artifacts live in tmp_path's cache."""
    return small_box("robotbox")


@pytest.fixture
def driver_process():
    """Start driver processes (``start(args) -> address``); each is killed after the test."""
    procs = []

    def start(args):
        proc, address = start_subprocess(args)
        procs.append(proc)
        return address

    start.procs = procs
    yield start
    for p in procs:
        if p.poll() is None:
            p.kill()
        p.wait(timeout=30)
        p.stdout.close()
        p.stderr.close()
