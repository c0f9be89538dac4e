# Roll of masking tape lying flat (7.6 cm core, 1.2 cm of tape, 4.8 cm wide).
name: taperoll
description: roll of tape lying flat; goal = pinch of the ring wall, thumb in the hole
mesh:
  recipe: {kind: tube, outer_radius: 0.05, inner_radius: 0.038, height: 0.048}
mass: 0.15
friction: 0.6  # against the fingers (the table: half of it); paper-faced tape 0.5–0.7 (engineering friction tables)
resting_pose: [0, 0, 0]
goal:                          # Fig. 4-5
  x_tol: 0.02
  y_tol: 0.02
  theta_tol: null
  contacts: []
wrts:
  # Top-down over the +y side of the wall (yaw 0): F3 goes down into the hole, F1/F2 outside;
  # closing pinches the wall between them. The palm runs 1.1 cm outside the wall's centre line
  # (y 0.055, not 0.044): there F3's distal link cleared the hole's edge by only 6 mm (open, at
  # the wall's top) while F1/F2 cleared the outer wall by 3.6 cm, so a roll 6 mm off landed F3
  # on the wall's top. Measured, goal grasps at 90 poses inside the tolerance box (seed 7):
  # 66 held on this line, 46 on the centre line.
  - name: goal
    kind: goal
    waypoints:
      - {xyz: [0, 0.055, 0.23], rpy: [3.1416, 0.0, 0.0]}
      - {xyz: [0, 0.055, 0.17], rpy: [3.1416, 0.0, 0.0]}
      - {xyz: [0, 0.055, 0.13], rpy: [3.1416, 0.0, 0.0]}
    spread: 0.0
    close: true
    open_angle: -0.3
  # Top-down into the hole: the fingertips go in and closing presses them on the inner wall
  # (localises x and y).
  - name: info1
    kind: info
    waypoints:
      - {xyz: [0, 0, 0.23], rpy: [3.1416, 0.0, 0.0]}
      - {xyz: [0, 0, 0.17], rpy: [3.1416, 0.0, 0.0]}
      - {xyz: [0, 0, 0.125], rpy: [3.1416, 0.0, 0.0]}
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
