"""Heuristic Search Value Iteration (Smith & Simmons 2004, 2005) over sparse models (§2.3, ref. [51]).

Two bounds on the optimal value V*: a lower bound Γ of alpha vectors (:mod:`.lower`), initialised
by the blind policies and grown by point-based backups, and an upper bound of FIB Q vectors plus
belief points read by a sawtooth (:mod:`.upper`, kernels in :mod:`.sawtooth`); initial bounds in
:mod:`.bounds`, backups in :mod:`.backups`, the search in :mod:`.search`, the policy and its
files in :mod:`.policy`, options in :mod:`.options` and the entry points in :mod:`.solver`::

    from rrg_cli.finite.hsvi import HSVISolver, solve
    policy = solve(HSVISolver(timeout=5, epsilon=0.01), model)
"""

from .backups import Backups, CornerSweep
from .bounds import blind_lower, fib_upper, qmdp_upper, worst_lower
from .lower import LowerBound
from .options import HSVISolver, free_cores
from .policy import AlphaPolicy, read_policy, simulate, write_policy
from .search import HSVIResult
from .solver import solve, solve_hsvi, solve_info, warm_up
from .upper import UpperBound

__all__ = ["AlphaPolicy", "Backups", "CornerSweep", "HSVIResult", "HSVISolver", "LowerBound", "UpperBound",
           "blind_lower", "fib_upper", "free_cores", "qmdp_upper", "read_policy", "simulate", "solve",
           "solve_hsvi", "solve_info", "warm_up", "worst_lower", "write_policy"]
