# Planner, belief and clustering parameters (thesis values where it gives them).
belief:
  mls_radius_cells: 2            # §3.4.1: smooth over ±2 cells around the best cell
  mls_variance_cells: 0.6        # §3.4.1: Gaussian variance, in (grid spacing)²
  swept_path: deepest            # §3.8.3: deepest (the thesis's N(d; 0, σ_p²)) | sampled (shifted trajectories; sees thin parts)
  symmetric_theta: fold          # a θ-free goal on a shape alike at every turn: fold (belief over x, y) | track (the thesis's)
transition:                      # §3.8.5; the defaults where no 'rrg calibrate' has run
  # A world-independent prior from the PyBullet calibrations of the ten objects (20 runs of each
  # WRT): most touches leave the object within a couple of millimetres, about one in five moves
  # it centimetres; a pushed object moves ~1 mm per unit push. The thesis gives no values.
  model: spread                  # p_b fixed, both Gaussians widen with the expected bump
  squeeze: balanced              # opposing fingers hold the object rather than shove it
  p_bump: 0.2                    # probability of the "bumped" outcome after a contact
  sigma_stay: 0.002              # m (≡ 0.02 rad), Gaussian about w
  sigma_bump: 0.025              # m (≡ 0.25 rad), Gaussian about w_b
  spread_per_bump: 0.3           # σ added per metre of expected bump
  metres_per_force: 0.001        # translation per unit summed contact force
  radians_per_torque: 0.2        # rotation per unit summed torque (N·m of unit forces)
  support: [0.02, 0.2]           # sample w' up to 2 cm / 0.2 rad away
  reorient_fail_base: 0.05       # §3.10.3: failure probability of a reorient at zero covariance
  reorient_fail_per_std: 2.0     # ... grows with the belief's normalised std (per metre)
  # Not in the thesis: a squeeze (fingers closing on opposite sides) that turns a light object
  # into line with the hand, with probability align_p, to the relative angle align_theta from the
  # pose the WRT ran at. 0 here (the thesis's model); 'rrg calibrate' measures it in the goal map
  align_p: 0.0
  align_theta: 0.0               # rad
clustering:                      # §3.8.4
  match_distance: 0.02           # m, contact positions on the object
  match_angle: 0.5236            # rad, contact normals (30°)
  prune_probability: 0.01        # discard clusters below this at all three levels
  prune_levels: [[1.0, 1.0, 1.0], [0.2, 0.2, 0.2], [0.005, 0.005, 0.05]]  # σ scales; last is absolute
  merge_entropy_fraction: 0.10   # |ΔH| < 10 % of the maximum grid entropy
  merge_variance_ratio: 1.2
  merge_std_abs: 0.01            # m (θ in the 1 cm ≡ 0.1 rad metric)
search:                          # §3.2, §3.11
  horizon: 2
  leaf: success                  # success | entropy
  action_cost: 0.01
  branch_cumulative: 0.5         # on-line pruning of observation branches
  delta: 0.1                     # declare success when P_b(G) > 1 - δ
  max_actions: 10
  threads: auto                  # the root's branches are valued on this many threads (1: none; auto: the cores free now)
  catastrophic: true             # §5.2.1 R_τ: a first touch by an unsensed part of the hand counts as failure
  turn_symmetric: true           # an object whose goal ignores θ: turn the estimate about its axis to where a WRT is feasible
resolution:                      # §4.2, §5.2.1: the variable-resolution belief (rrg_cli/wrt/resolution.py)
  enabled: true                  # false: the preset's fixed grid throughout (the thesis's choice)
  fine_spacing: [0.0025, 0.0025, 0.025]  # m, m, rad: x, y at the low grid's 0.25 cm
  fine_shape: [31, 31, 41]       # ±3.9 cm, ±3.9 cm, ±0.5 rad about the estimate
  switch_mass: 1.0e-4            # move to the fine grid when at most this lies outside it (P(G) off by at most this)
  back_mass: 1.0e-3              # move back when more than this lies on its border cells
  border_cells: 2
  method: refilter               # refilter: replay the observations on the fine grid | resample
goal:                            # §3.4.2: what a calibrated goal grasp counts as success (rrg_cli/wrt/goal_reliability.py)
  condition: reliability         # reliability: P(G) weighs each pose by its measured success | scaled | tolerance (the thesis's)
