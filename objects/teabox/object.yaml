# Small box of tea standing on end (5.5 x 7 x 12.5 cm).
name: teabox
description: box of tea standing upright; goal = side grasp across its 7 cm width
mesh:
  recipe: {kind: box, size: [0.055, 0.07, 0.125]}
# mass: 20 tea bags ≈ 40 g and a carton ≈ 20 g (§4.3.2: too light to touch without shoving it)
mass: 0.06
friction: 0.5  # against the fingers (the table: half of it); cardboard 0.4–0.5 (dry, engineering friction tables)
resting_pose: [0.1, 0, 0]
goal:                          # Fig. 4-5
  x_tol: 0.015
  y_tol: 0.025
  theta_tol: 0.15
  contacts:
    - {sensors: [f3_prox_pad, f3_dist_pad, f3_tip], near: [0, 0.035, 0.065], radius: 0.04}
    - {sensors: [f1_prox_pad, f1_dist_pad, f1_tip], near: [0, -0.035, 0.04], radius: 0.04}
    - {sensors: [f2_prox_pad, f2_dist_pad, f2_tip], near: [0, -0.035, 0.09], radius: 0.04}
wrts:
  # Side grasp from above-behind (rpy 0, π/2 + 0.3, 0: palm pitched 17° down): F3 on the +y face,
  # F1/F2 on the -y face, palm 1.5 cm behind the -x face; the pitch keeps the WAM's elbow off
  # the table.
  - name: goal
    kind: goal
    waypoints:
      - {xyz: [-0.0621, 0, 0.2542], rpy: [0.0, 1.8708, 0.0]}
      - {xyz: [-0.0621, 0, 0.0842], rpy: [0.0, 1.8708, 0.0]}
      - {xyz: [-0.043, 0, 0.0783], rpy: [0.0, 1.8708, 0.0]}
    spread: 0.0
    close: true
    open_angle: -0.3
  # Top-down across the -x edge (yaw π/2: F3 over the top, F1/F2 outside the -x face). In
  # PyBullet F3's tip lands on the top and F1/F2, level with it, close above the box: only that
  # one contact (rrg check: it pins no dimension alone).
  - name: info1
    kind: info
    waypoints:
      - {xyz: [-0.0475, 0, 0.295], rpy: [3.1416, 0.0, 1.5708]}
      - {xyz: [-0.0475, 0, 0.235], rpy: [3.1416, 0.0, 1.5708]}
      - {xyz: [-0.0475, 0, 0.155], rpy: [3.1416, 0.0, 1.5708]}
    spread: 0.0
    close: true
  # Top-down across the +y edge (yaw 0: F3 over the top, F1/F2 outside the +y face): as info1,
  # F3's tip on the top.
  - name: info2
    kind: info
    waypoints:
      - {xyz: [0, 0.055, 0.295], rpy: [3.1416, 0.0, 0.0]}
      - {xyz: [0, 0.055, 0.235], rpy: [3.1416, 0.0, 0.0]}
      - {xyz: [0, 0.055, 0.155], rpy: [3.1416, 0.0, 0.0]}
    spread: 0.0
    close: true
  # Top-down across the 5.5 cm thickness (yaw π/2: F3 outside the +x face, F1/F2 outside the -x
  # face, tips ±5 cm from the palm centre at open_angle -0.3) down to the fingertips 3 cm above
  # the table, then close: the three tips on the x faces (x, y from which fingers find a face,
  # θ from F1 against F2), or one landing on the top when x is 2 cm off. The one WRT here that
  # pins x, y and θ alone (rrg check; rrg wrts suggest ranks the like 'info_s2' second). The
  # squeeze turns the box towards the hand (0.1 rad: fully; 0.2–0.4: by half). Measured in
  # PyBullet, RRG-Info, seeds 0–59, successes · declared · held: high 37 · 14 · 12 → 44 · 27 · 25,
  # low 52 · 54 · 50 → 53 · 51 · 50.
  - name: info3
    kind: info
    waypoints:
      - {xyz: [0, 0, 0.33], rpy: [3.1416, 0.0, 1.5708]}
      - {xyz: [0, 0, 0.16], rpy: [3.1416, 0.0, 1.5708]}
    spread: 0.0
    close: true
    open_angle: -0.3
  # Sweep along -y across the ±12 cm region at low height (§3.10.4): palm leading, pitched 45°
  # down (rpy 3π/4, 0, 0) so the wrist rides above and behind the palm and both ends stay in
  # reach; fingers held closed. Starts high above the +y end, clear of the 95 % region.
  - name: sweep
    kind: sweep
    waypoints:
      - {xyz: [0.0, 0.2, 0.3], rpy: [2.3562, 0.0, 0.0]}
      - {xyz: [0.0, 0.2, 0.06], rpy: [2.3562, 0.0, 0.0]}
      - {xyz: [0.0, -0.2, 0.06], rpy: [2.3562, 0.0, 0.0]}
    spread: 0.0
    close: false
    open_angle: 1.5
uncertainty:
  high: {sigma: [0.05, 0.05, 0.5236], grid: {shape: [31, 31, 25], spacing: [0.01, 0.01, 0.1]}}
  low:  {sigma: [0.01, 0.01, 0.0524], grid: {shape: [31, 31, 25], spacing: [0.0025, 0.0025, 0.01]}}
