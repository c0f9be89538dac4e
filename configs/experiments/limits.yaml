# Issue 15's on/off comparisons of the thesis's named limits (§4.2, §5.2.1), RRG-Info H = 2 at
# high uncertainty in PyBullet, 20 seeds: the variable-resolution belief on the objects its
# fixed grid failed (cup, teabox), R_τ on those an unsensed shove failed (cooler, Brita, giant
# teacup), and the sampled swept path on the handle objects whose thin parts the deepest point
# misses (Brita, giant teacup, powerdrill). Each sweep shares its seeds with the default trials.
#   rrg experiment configs/experiments/limits.yaml && rrg report results/limits
description: "Issue 15: variable resolution, R_τ and the sampled swept path, on and off, RRG-Info H = 2, high uncertainty, PyBullet"
objects: [cup, teabox, cooler, brita, giant_teacup, powerdrill]
strategies: [rrg-info]
uncertainty: high
deltas: [0.1]
backend: pybullet
transition: auto
seeds: {count: 20, first: 0}
sweeps:
  - {}                                     # everything on (configs/planner.yaml)
  - objects: [cup, teabox]
    planner: {resolution: {enabled: false}}
  - objects: [cooler, brita, giant_teacup]
    planner: {search: {catastrophic: false}}
  - objects: [brita, giant_teacup, powerdrill]
    planner: {belief: {swept_path: sampled}}
