"""free_cores: the affinity set minus the others' runnable threads, read from /proc/loadavg."""

import os

from rrg_cli.core.cores import free_cores


def _cores() -> int:
    return len(os.sched_getaffinity(0))


def test_an_idle_machine_gives_every_core_however_high_the_load_average_still_reads():
    # the 1-minute average of a job that just ended (first field) must not count; running "1/…" is the reader
    assert free_cores(lambda: "9.50 4.00 2.00 1/300 4242") == _cores()


def test_busy_neighbours_take_their_cores_and_leave_at_least_one():
    assert free_cores(lambda: "0.00 0.00 0.00 2/300 4242") == max(1, _cores() - 1)
    assert free_cores(lambda: "0.00 0.00 0.00 50/300 4242") == 1


def test_a_neighbour_seen_idle_in_one_read_of_five_still_counts():
    reads = iter(["0 0 0 3/9 1", "0 0 0 1/9 1", "0 0 0 3/9 1", "0 0 0 3/9 1", "0 0 0 3/9 1"])
    assert free_cores(lambda: next(reads)) == max(1, _cores() - 2)


def test_unreadable_text_falls_back_to_the_load_average():
    n = free_cores(lambda: "")
    assert 1 <= n <= _cores()


def test_the_planner_threads_auto_is_a_free_core_count_and_a_number_stays_itself():
    from rrg_cli.core.planner_config import SearchParams

    assert 1 <= SearchParams(threads="auto").thread_count() <= _cores()
    assert SearchParams(threads=3).thread_count() == 3
