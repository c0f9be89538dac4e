# Oversized teacup (18 cm across, 14 cm tall) with a thin ring handle (1 cm) on its -y side.
# Object frame: cup axis at the origin (origin: as_is), so the handle does not shift it.
name: giant_teacup
description: giant teacup; goal = grasp of the thin handle with F3 through the loop
mesh:
  recipe:
    kind: teacup
    top_radius: 0.09
    bottom_radius: 0.065
    height: 0.14
    wall: 0.006
    bottom: 0.008
    handle_radius: 0.045
    handle_thickness: 0.01
    handle_height: 0.07
    handle_offset: 0.03
    handle_azimuth: -1.5708
  origin: as_is
# mass: the material is not known: 498 cm³ is 0.5 kg as plastic, 1.2 kg as porcelain; 0.8 kg
# between (at 1.15 kg its handle grasp at the estimate drops it)
mass: 0.8
friction: 0.5  # against the fingers (the table: half of it); glazed ceramic 0.4–0.5 (dry, engineering friction tables)
resting_pose: [0, 0, -1.5708]   # handle towards the robot, reached from the +y side
goal:                          # Fig. 4-5
  x_tol: 0.05
  y_tol: 0.05
  theta_tol: 0.5
  contacts:
    - {sensors: [f3_prox_pad, f3_dist_pad, f3_tip], near: [0, -0.1475, 0.07], radius: 0.04}
    # F1 (the lower finger) wraps the ring's lower arc: its full-width fingertip meets the arc
    # near (0, -0.113, 0.025), so the required point sits between that and the outer arc
    - {sensors: [f1_prox_pad, f1_dist_pad, f1_tip], near: [0, -0.135, 0.035], radius: 0.04}
    - {sensors: [f2_prox_pad, f2_dist_pad, f2_tip], near: [0, -0.1575, 0.095], radius: 0.04}
wrts:
  # Handle grasp from behind, i.e. from world +y at the resting θ (rpy 0, π/2 + 0.2, 0: thumb +y,
  # palm pitched 11° down so the WAM's elbow clears the table): the palm 7.5 mm inside the
  # handle's outer arc (world 6's collision pieces, within 4 mm of the ring, not 5.5: 2.5 mm
  # inside held at 2 of 19 offsets and not at the estimate, 7.5 mm at 4 of 19 and there), F3 passes through the loop (between handle and cup), F1/F2 outside; then
  # they close on the 1 cm ring. The fingers are opened a little (open_angle -0.1: tips ±2.3 cm
  # from the palm centre, not ±1.1 cm) so that the slanted arc enters between them, and F3 runs
  # in the middle of the 7 cm loop. The drop happens 15 cm behind the handle, clear of the ring's
  # top with the fingertips pitched down; it then moves in (checked in PyBullet at the estimate).
  - name: goal
    kind: goal
    waypoints:
      - {xyz: [-0.15, -0.15, 0.31], rpy: [0.0, 1.7708, 0.0]}
      - {xyz: [-0.15, -0.15, 0.09], rpy: [0.0, 1.7708, 0.0]}
      - {xyz: [-0.025, -0.15, 0.07], rpy: [0.0, 1.7708, 0.0]}
    spread: 0.0
    close: true
    open_angle: -0.1
  # No top-down grasp into the cup (closing the fingers on its inner wall) as an info grasp: in
  # world 7 its readings moved RRG-Info's estimate a mean 2.7 cm further from the cup at low
  # uncertainty (9 of 34 uses by more than 1 cm); without it RRG-Info grasped the cup in 8 of 20
  # at high uncertainty (3 with it) and 11 of 20 at low (6).
  # Side approach to the -x side of the cup, away from the handle: starts above and behind, drops,
  # moves in; fingertips then palm meet the wall (x, and θ only through the handle if a finger
  # catches it).
  - name: info2
    kind: info
    waypoints:
      - {xyz: [-0.16, 0, 0.35], rpy: [0.0, 1.5708, 0.0]}
      - {xyz: [-0.16, 0, 0.1], rpy: [0.0, 1.5708, 0.0]}
      - {xyz: [-0.06, 0, 0.1], rpy: [0.0, 1.5708, 0.0]}
    spread: 0.0
    close: true
    open_angle: -0.3
  # Sweep along world -y (object +x at the resting θ = -π/2) across the ±12 cm region at low
  # height (§3.10.4): palm leading, pitched 45° down (rpy 3π/4, 0, π/2) so the wrist rides above
  # and behind the palm and both ends stay in reach; fingers held closed.
  - name: sweep
    kind: sweep
    waypoints:
      - {xyz: [-0.22, 0.0, 0.3], rpy: [2.3562, 0.0, 1.5708]}
      - {xyz: [-0.22, 0.0, 0.06], rpy: [2.3562, 0.0, 1.5708]}
      - {xyz: [0.22, 0.0, 0.06], rpy: [2.3562, 0.0, 1.5708]}
    spread: 0.0
    close: false
    open_angle: 1.5
uncertainty:
  high: {sigma: [0.05, 0.05, 0.5236], grid: {shape: [31, 31, 25], spacing: [0.01, 0.01, 0.1]}}
  low:  {sigma: [0.01, 0.01, 0.0524], grid: {shape: [31, 31, 25], spacing: [0.0025, 0.0025, 0.01]}}
