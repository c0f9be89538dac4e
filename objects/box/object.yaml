# Tall cardboard box standing on end (5 x 8 x 21 cm).
name: box
description: tall box standing upright; goal = top-down grasp across its 5 cm thickness
mesh:
  recipe: {kind: box, size: [0.05, 0.08, 0.21]}
mass: 0.3
friction: 0.5  # against the fingers (the table: half of it); cardboard 0.4–0.5 (dry, engineering friction tables)
resting_pose: [0.1, 0, 0]
goal:                          # Fig. 4-5
  x_tol: 0.015
  y_tol: 0.015
  theta_tol: 0.1
  # F3 on the +x face, F1 and F2 side by side on the -x face, each near where the goal grasp
  # puts its fingertip at the nominal pose (measured: z 0.10–0.11; at z 0.15 the tips were
  # 4.6 cm from the points, so a 1 cm offset in y failed grasps that held)
  contacts:
    - {sensors: [f3_prox_pad, f3_dist_pad, f3_tip], near: [0.025, 0, 0.105], radius: 0.05, normal: [1, 0, 0]}
    - {sensors: [f1_prox_pad, f1_dist_pad, f1_tip], near: [-0.025, 0.025, 0.105], radius: 0.05, normal: [-1, 0, 0]}
    - {sensors: [f2_prox_pad, f2_dist_pad, f2_tip], near: [-0.025, -0.025, 0.105], radius: 0.05, normal: [-1, 0, 0]}
wrts:
  # Top-down over the box's top (yaw π/2: F3 on the +x face, F1/F2 on the -x face): the
  # fingers straddle the 5 cm thickness with 1.5 cm to spare on each side (across the 8 cm
  # width the BarrettHand's 8 cm knuckle gap leaves none). Like the box of §3.9 it pins x and
  # θ but says little about y along the 8 cm face.
  - name: goal
    kind: goal
    waypoints:
      - {xyz: [0.0, 0, 0.45], rpy: [3.1416, 0.0, 1.5708]}
      - {xyz: [0.0, 0, 0.32], rpy: [3.1416, 0.0, 1.5708]}
      - {xyz: [0.0, 0, 0.22], rpy: [3.1416, 0.0, 1.5708]}
    spread: 0.0
    close: true
    open_angle: -0.3
  # Top-down across the -x edge (yaw π/2: F3 over the top, F1/F2 outside the -x face):
  # F3 lands on the top, then F1/F2 close onto the -x face: localises x and θ.
  - name: info1
    kind: info
    waypoints:
      - {xyz: [-0.045, 0, 0.38], rpy: [3.1416, 0.0, 1.5708]}
      - {xyz: [-0.045, 0, 0.32], rpy: [3.1416, 0.0, 1.5708]}
      - {xyz: [-0.045, 0, 0.24], rpy: [3.1416, 0.0, 1.5708]}
    spread: 0.0
    close: true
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
