"""Every WRT of every object in objects/ is feasible at the object's resting pose (issue 2)."""

import pytest

from rrg_cli.core.object_config import list_objects, load_object
from rrg_cli.robot.feasibility import feasible

OBJECTS = list_objects()


@pytest.mark.skipif(not OBJECTS, reason="no objects/*/object.yaml yet")
@pytest.mark.parametrize("name", OBJECTS)
def test_every_wrt_is_feasible_at_the_resting_pose(robot, name):
    obj = load_object(name)
    bad = []
    for wrt in obj.wrts:
        f = feasible(robot, wrt, obj.resting_pose)
        if not f.ok:
            bad.append(f"{wrt.name}: {f.reason}")
    assert not bad, f"{name}: " + "; ".join(bad)
