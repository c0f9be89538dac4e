"""JSON values of rrg's results: numpy scalars and arrays as plain numbers and lists, and
non-finite floats as null (NaN is not JSON). One converter for the CLI's ``--json`` output and
the robot protocol's messages."""

from __future__ import annotations

import math

import numpy as np


def plain(obj):
    """numpy values as JSON values (non-finite floats as null: NaN is not JSON)."""
    if isinstance(obj, dict):
        return {str(k): plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [plain(v) for v in obj]
    if isinstance(obj, np.ndarray):
        if obj.dtype.kind == "f" and np.isfinite(obj).all():
            return obj.tolist()  # already plain floats: the swept path needs no walk through its numbers
        return plain(obj.tolist())
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        return float(obj) if math.isfinite(obj) else None
    return obj
