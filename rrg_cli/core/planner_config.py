"""Schema of ``configs/planner.yaml``."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Literal

from pydantic import Field

from .configio import Strict, load_model, project_root
from .cores import free_cores


class BeliefParams(Strict):
    mls_radius_cells: int = Field(2, ge=1)
    mls_variance_cells: float = Field(0.6, gt=0)
    # how the peak of the smoothed sum is found: mean-shift (the exact fixed point of a sum of
    # Gaussians, ~100x cheaper) or Nelder–Mead as the thesis's fmin (§3.4.1); same peak
    mls_method: Literal["mean-shift", "fmin"] = "mean-shift"
    # §3.8.3, §5.2.1: the swept path's P_free by the deepest penetration (the thesis's) or by
    # trajectories shifted by the proprioception error (sees a thin handle the path crosses)
    swept_path: Literal["deepest", "sampled"] = "deepest"
    # an object whose goal ignores θ and that looks the same turned about its axis: 'fold'
    # keeps its belief over x, y only (every θ on the estimate's), 'track' keeps θ as the
    # thesis did (a θ no contact can tell, spread over the whole grid)
    symmetric_theta: Literal["fold", "track"] = "fold"


class TransitionParams(Strict):
    # §3.8.5: 'spread' widens both Gaussians with the expected bump (p_b fixed); 'shrink'
    # lowers the weight of "stays" instead (see rrg_cli/wrt/transition.py)
    model: Literal["spread", "shrink"] = "spread"
    p_bump: float = Field(ge=0, le=1)
    sigma_stay: float = Field(gt=0)
    sigma_bump: float = Field(gt=0)
    spread_per_bump: float = Field(0.0, ge=0, description="σ added per metre of expected bump")
    metres_per_force: float = Field(ge=0)
    radians_per_torque: float = Field(ge=0)
    squeeze: Literal["balanced", "unit"] = "balanced"
    support: tuple[float, float]
    reorient_fail_base: float = Field(ge=0, le=1)
    reorient_fail_per_std: float = Field(ge=0)
    # Not in the thesis: fingers closing on opposite sides of a light object turn it into line
    # with the hand. With probability align_p such a squeeze leaves the object at relative angle
    # align_theta to the pose the WRT ran at (turned about its centre of mass); the rest of the
    # time the bump model above holds. 0 (the thesis's model) unless rrg calibrate measures it
    # in the goal map (wrt/calibration.py::fit_alignment).
    align_p: float = Field(0.0, ge=0, le=1)
    align_theta: float = 0.0


class ClusteringParams(Strict):
    match_distance: float = Field(gt=0)
    match_angle: float = Field(gt=0)
    prune_probability: float = Field(ge=0, lt=1)
    prune_levels: list[tuple[float, float, float]] = Field(min_length=1)
    merge_entropy_fraction: float = Field(ge=0, description="0 disables merging")
    merge_variance_ratio: float = Field(gt=1)
    merge_std_abs: float = Field(ge=0)


class SearchParams(Strict):
    horizon: int = Field(2, ge=1, le=4)
    leaf: Literal["success", "entropy"] = "success"
    action_cost: float = Field(0.01, ge=0)
    branch_cumulative: float = Field(0.5, gt=0, le=1)
    delta: float = Field(0.1, gt=0, lt=1)
    max_actions: int = Field(10, ge=1)
    # the root's branches are valued on this many threads; auto: the cores free when a planner is made
    threads: Literal["auto"] | Annotated[int, Field(ge=1, le=64)] = "auto"
    # §5.2.1 R_τ: the probability that a WRT first touches the object with an unsensed part of
    # the hand (the arm does not stop and shoves the object) counts as failure in its value
    catastrophic: bool = True
    # an object whose goal ignores θ (goal.theta_tol null: it looks the same turned about its
    # vertical axis) may have its estimate turned about that axis to the nearest angle at which
    # a WRT is feasible (a can close to the robot is grasped from the side the arm reaches);
    # false: WRTs run at the most likely state only
    turn_symmetric: bool = True

    def thread_count(self) -> int:
        """``threads`` as a number: with auto, the cores other processes leave free now."""
        return free_cores() if self.threads == "auto" else int(self.threads)


class ResolutionParams(Strict):
    """The variable-resolution belief (§4.2, §5.2.1; :mod:`rrg_cli.wrt.resolution`)."""

    enabled: bool = True
    # the fine grid: x, y at the low-uncertainty grid's 0.25 cm (±3.9 cm); θ at 0.025 rad over
    # ±0.5 rad, so that the belief can move there (less than switch_mass outside) once θ is
    # known to σ ≈ 0.08 rad, long before the low grid's ±0.12 rad would hold it
    fine_spacing: tuple[float, float, float] = (0.0025, 0.0025, 0.025)
    fine_shape: tuple[int, int, int] = (31, 31, 41)
    # the mass outside the window is dropped at the switch, so any P(G) there is off by at most
    # this (δ is 0.1); at 10⁻⁶ the calibrated transitions' tails (10⁻⁵–10⁻⁴ of the mass 3–4 cm
    # out after each push) let 4 of 20 cooler trials and no cup trial at high uncertainty switch
    switch_mass: float = Field(1e-4, gt=0, lt=1, description="move to the fine grid when at most this lies outside it")
    back_mass: float = Field(1e-3, gt=0, lt=1, description="move back when more than this lies at its border")
    border_cells: int = Field(2, ge=1)
    method: Literal["refilter", "resample"] = "refilter"


class GoalParams(Strict):
    # what a calibrated goal grasp counts as success in P_b(G) (§3.4.2): 'reliability' weighs
    # each relative pose by the calibration's fitted chance of real success
    # (rrg_cli/wrt/goal_reliability.py); 'scaled' is the tolerance box the calibration rescaled;
    # 'tolerance' is the object's own box (the thesis's). Without a calibration: 'tolerance'.
    condition: Literal["reliability", "scaled", "tolerance"] = "reliability"


class PlannerConfig(Strict):
    belief: BeliefParams
    transition: TransitionParams
    clustering: ClusteringParams
    search: SearchParams
    resolution: ResolutionParams = ResolutionParams()
    goal: GoalParams = GoalParams()


def load_planner(path: str | Path | None = None) -> PlannerConfig:
    p = Path(path) if path else project_root() / "configs" / "planner.yaml"
    return load_model(p, PlannerConfig)
