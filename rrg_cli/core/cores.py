"""How many cores this process may use now: its affinity set minus the cores others keep busy."""

from __future__ import annotations

import os
import time

SAMPLES = 5  # reads of the run queue, SAMPLE_GAP s apart: a busy neighbour waiting on I/O for
SAMPLE_GAP = 0.01  # one read is not counted as idle. Chosen


def _loadavg_text() -> str:
    with open("/proc/loadavg") as f:
        return f.read()


def _runnable_others(text_of=_loadavg_text) -> int | None:
    """Other runnable threads now: the median over SAMPLES reads of /proc/loadavg's running
    count, less this reader. None where there is no /proc. Unlike the 1-minute load average it
    does not lag: a job that ended 10 s ago no longer counts (measured: the average still read
    0.96 then, and a solve ran on one of two idle cores)."""
    counts = []
    for i in range(SAMPLES):
        try:
            counts.append(int(text_of().split()[3].split("/")[0]) - 1)
        except (OSError, ValueError, IndexError):
            return None
        if i + 1 < SAMPLES:
            time.sleep(SAMPLE_GAP)
    return max(0, sorted(counts)[len(counts) // 2])


def free_cores(text_of=None) -> int:
    """Cores of the affinity set that other processes leave idle now, at least 1; the 1-minute
    load average stands in where /proc/loadavg cannot be read. ``text_of`` (tests) returns the
    text of /proc/loadavg."""
    try:
        cores = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):  # not on Linux
        cores = os.cpu_count() or 1
    busy = _runnable_others(text_of or _loadavg_text)
    if busy is None:
        try:
            busy = round(os.getloadavg()[0])
        except (AttributeError, OSError):
            busy = 0
    return max(1, min(cores, cores - busy))
