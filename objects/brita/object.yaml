# Brita water-filter pitcher (13 cm across, 25 cm tall) with a thin D handle on its -y side
# (§4.3.1, Fig. 4-3). Object frame: body axis at the origin (origin: as_is).
name: brita
description: Brita pitcher; goal = grasp of the handle, F3 through the loop
mesh:
  recipe:
    kind: pitcher
    radius: 0.065
    height: 0.25
    wall: 0.004
    bottom: 0.005
    handle_gap: 0.065
    handle_width: 0.018        # along x (the approach)
    handle_depth: 0.014        # along y (across the fingers): thin enough to pass between the tips
    handle_bottom: 0.08
    handle_top: 0.24
    handle_azimuth: -1.5708
  origin: as_is
# mass: empty: 527 cm³ of plastic wall ≈ 0.5 kg and a filter ≈ 0.1 kg
mass: 0.6
friction: 0.5  # against the fingers (the table: half of it); polypropylene 0.3–0.5 (dry, engineering friction tables)
resting_pose: [0, 0, -1.5708]   # handle towards the robot, reached from the +y side
goal:                          # Fig. 4-5
  x_tol: 0.05
  y_tol: 0.05
  theta_tol: 0.5
  contacts:
    - {sensors: [f3_prox_pad, f3_dist_pad, f3_tip], near: [0, -0.13, 0.16], radius: 0.04}
    - {sensors: [f1_prox_pad, f1_dist_pad, f1_tip], near: [0, -0.144, 0.135], radius: 0.04}
    - {sensors: [f2_prox_pad, f2_dist_pad, f2_tip], near: [0, -0.144, 0.185], radius: 0.04}
wrts:
  # Handle grasp from behind, i.e. from world +y at the resting θ (rpy 0, π/2, 0: thumb +y): palm
  # centred on the handle bar, F3 through the loop between bar and body, F1/F2 outside; the fingers
  # close on the 1.4 cm bar. The fingers are opened a little (open_angle -0.1: tips ±2.3 cm from
  # the palm centre): with the inward-bent tips at ±1.1 cm the bar's face stopped them on their
  # way in (PyBullet, object at the estimate). Starts above and 15.5 cm behind the handle (a start
  # far behind would sit at the WAM's shoulder; nearer, F3's tip drops onto the top strut when the
  # jug is turned), drops, then moves in. The palm runs 6 mm outside the bar's centre line (y
  # -0.143, not -0.137): with guarded moves at 5 cm/s the centred grasp sat on a knife edge (F3
  # missed at the estimate); this line held in 7 of 13 offsets of ±1 cm / ±0.1 rad, the centred
  # one in 4 (PyBullet, lift_and_check at each offset).
  - name: goal
    kind: goal
    waypoints:
      - {xyz: [-0.155, -0.143, 0.38], rpy: [0.0, 1.5708, 0.0]}
      - {xyz: [-0.155, -0.143, 0.16], rpy: [0.0, 1.5708, 0.0]}
      - {xyz: [-0.035, -0.143, 0.16], rpy: [0.0, 1.5708, 0.0]}
    spread: 0.0
    close: true
    open_angle: -0.1
  # Top-down into the open top: the fingers meet the rim or the inner wall (x and y).
  - name: info1
    kind: info
    waypoints:
      - {xyz: [0, 0, 0.42], rpy: [3.1416, 0.0, 0.0]}
      - {xyz: [0, 0, 0.34], rpy: [3.1416, 0.0, 0.0]}
      - {xyz: [0, 0, 0.27], rpy: [3.1416, 0.0, 0.0]}
    spread: 0.0
    close: true
  # Side approach to the -x side of the body: starts above and behind, drops, moves in; fingertips
  # then palm meet the wall (x).
  - name: info2
    kind: info
    waypoints:
      - {xyz: [-0.16, 0, 0.4], rpy: [0.0, 1.5708, 0.0]}
      - {xyz: [-0.16, 0, 0.12], rpy: [0.0, 1.5708, 0.0]}
      - {xyz: [-0.06, 0, 0.12], rpy: [0.0, 1.5708, 0.0]}
    spread: 0.0
    close: true
    open_angle: -0.3
  # No pure information version of the top-down rim pinch below (the thesis's infograsp 3 has
  # both): as an info grasp its readings led RRG-Info's estimate of the jug away from where it
  # stood at low uncertainty (8 of 20 grasped with it, 15 without; PyBullet, world 6).
  # Top-down pinch of the +x rim (yaw -π/2: F3 inside, F1/F2 outside), then lift and turn the
  # pitcher by +0.5 rad about +z (§3.10.3).
  - name: info3_reorient
    kind: reorient
    rotation: 0.5
    waypoints:
      - {xyz: [0.063, 0, 0.48], rpy: [3.1416, 0.0, -1.5708]}
      - {xyz: [0.063, 0, 0.4], rpy: [3.1416, 0.0, -1.5708]}
      - {xyz: [0.063, 0, 0.342], rpy: [3.1416, 0.0, -1.5708]}
    spread: 0.0
    close: true
    open_angle: -0.3
  # No top-down grasp across the handle's top strut: closing on the 1.8 cm strut of a 25 cm jug
  # shoved or tipped it 10–28 cm in 8 of 20 low-uncertainty trials (RRG-Info, PyBullet), which
  # the calibration, drawn over the high preset where it mostly misses the strut, never saw.
  # Sweep along world -y (object +x at the resting θ = -π/2) across the ±12 cm region at low
  # height (§3.10.4): palm leading, pitched 45° down (rpy 3π/4, 0, π/2) so the wrist rides above
  # and behind the palm and both ends stay in reach; fingers held closed.
  - name: sweep
    kind: sweep
    waypoints:
      - {xyz: [-0.2, 0.0, 0.38], rpy: [2.3562, 0.0, 1.5708]}
      - {xyz: [-0.2, 0.0, 0.06], rpy: [2.3562, 0.0, 1.5708]}
      - {xyz: [0.2, 0.0, 0.06], rpy: [2.3562, 0.0, 1.5708]}
    spread: 0.0
    close: false
    open_angle: 1.5
uncertainty:
  high: {sigma: [0.05, 0.05, 0.5236], grid: {shape: [31, 31, 25], spacing: [0.01, 0.01, 0.1]}}
  low:  {sigma: [0.01, 0.01, 0.0524], grid: {shape: [31, 31, 25], spacing: [0.0025, 0.0025, 0.01]}}
