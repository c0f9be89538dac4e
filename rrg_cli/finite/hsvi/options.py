"""The solver's options: :class:`HSVISolver`, frozen, with every field's meaning and default."""

from __future__ import annotations

from dataclasses import dataclass

from ...core.cores import free_cores
from ...core.errors import ModelError


@dataclass(frozen=True)
class HSVISolver:
    """HSVI2 (Smith & Simmons 2005) with the extensions of :mod:`rrg_cli.finite.hsvi`; pass it to
    :func:`~rrg_cli.finite.hsvi.solve`. Every field has a default; ``HSVISolver()`` is what
    ``rrg solve`` runs.

    Stopping:
      epsilon: stop when the gap at b₀ (upper − lower) is at most this.
      timeout: wall-clock seconds for the whole solve, initial bounds included; the best bounds so
        far are returned when it passes.
      max_depth: the deepest a trial goes.
    Search:
      zeta: the share of the root gap each trial aims to leave (HSVI2's adaptive precision).
      select: "sample" draws each trial's observation with probability ∝ its child's width
        (BRTDP), "hsvi" takes the argmax of HSVI's excess width.
      seed: seeds "sample".
      self_loop: solve each upper backup for the belief's own value among its children.
      eps_support: the sawtooth also uses points whose support reaches beyond the belief's (valid,
        slower on the chapter-2 models).
    Bounds upkeep:
      prune_every: backups between passive prunings of Γ against the visited beliefs.
      sweep: corner backups of the upper vectors after a trial, while they have taken at most
        ``sweep_share`` of the time.
      sweep_share: see ``sweep``.
      batch: the share of the time spent, between trials, on batch lower backups over Γ's greedy
        belief tree from b₀ (halved after each batch that does not raise V̲(b₀)).
      batch_size: the most beliefs in that tree.
    Tree sweeps (a second thread, when ``threads`` ≥ 2):
      tree_sweeps: run them at all.
      tree_start: the share of ``timeout`` after which they start.
      corner_reach: the probability from each corner above which its greedy tree grows.
      corner_depth: that tree's depth.
      corner_lower: lower backups in the corner trees as well.
      max_sweep: the most beliefs in one tree.
    Resources:
      threads: threads for batches of backups and the tree sweeps; None: :func:`free_cores` at
        the start of the solve (1 on a loaded machine).
      max_memory: bytes the upper bound's belief points may take (None: no limit); past it the
        solve goes on without adding points (its bounds stay valid, the upper one improves more
        slowly). ``rrg solve`` gives half of ``--max-memory``.
      warm: compile or load the numba kernels (:func:`~rrg_cli.finite.hsvi.warm_up`) before the
        clock starts, so that ``timeout`` times the search only.
    """

    epsilon: float = 1e-3
    timeout: float = 10.0
    max_depth: int = 1000
    zeta: float = 0.6
    select: str = "sample"
    seed: int = 0
    self_loop: bool = True
    eps_support: bool = False
    prune_every: int = 200
    sweep: bool = True
    sweep_share: float = 0.1
    batch: float = 0.1
    batch_size: int = 1000
    tree_sweeps: bool = True
    tree_start: float = 0.2
    corner_reach: float = 1e-2
    corner_depth: int = 4
    corner_lower: bool = False
    max_sweep: int = 20_000
    threads: int | None = None
    max_memory: float | None = None
    warm: bool = True

    def __post_init__(self):
        if self.select not in ("sample", "hsvi"):
            raise ModelError(f"HSVI's observation choice is 'sample' or 'hsvi', not {self.select!r}; "
                             f"set HSVISolver(select=...) to one of them.")
        if not self.timeout > 0 or self.epsilon < 0:
            raise ModelError(f"HSVI needs timeout > 0 and epsilon ≥ 0, not {self.timeout} and {self.epsilon}; "
                             f"give a positive --timeout.")
        if self.threads is not None and self.threads < 1:
            raise ModelError(f"--threads must be at least 1, not {self.threads}; give 1 or more.")

    def thread_count(self) -> int:
        return free_cores() if self.threads is None else int(self.threads)
