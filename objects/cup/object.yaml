# Plastic tumbler without a handle (7.2 cm across the rim, 9.5 cm tall).
name: cup
description: open cup; goal = enveloping side grasp
mesh:
  recipe: {kind: cup, top_radius: 0.036, bottom_radius: 0.028, height: 0.095, wall: 0.003, bottom: 0.004}
# mass: a 3 mm polypropylene wall of 62 cm³ × 0.9–1.05 g/cm³ = 56–65 g
mass: 0.06
friction: 0.5  # against the fingers (the table: half of it); polypropylene 0.3–0.5 (dry, engineering friction tables)
resting_pose: [0.1, 0, 0]
goal:                          # Fig. 4-5
  x_tol: 0.01
  y_tol: 0.01
  theta_tol: null
  contacts: []
wrts:
  # Enveloping grasp from above-behind (rpy 0, π/2 + 0.3, 0: palm pitched 17° down, thumb +y), cup
  # axis 4.5 cm ahead of the palm; the pitch keeps the WAM's elbow off the table.
  - name: goal
    kind: goal
    waypoints:
      - {xyz: [-0.0621, 0, 0.2492], rpy: [0.0, 1.8708, 0.0]}
      - {xyz: [-0.0621, 0, 0.0792], rpy: [0.0, 1.8708, 0.0]}
      - {xyz: [-0.043, 0, 0.0733], rpy: [0.0, 1.8708, 0.0]}
    spread: 0.0
    close: true
    open_angle: -0.3
  # Top-down into the cup: fingertips dip in (or land on the rim); closing presses them on the
  # inner wall (localises x and y).
  - name: info1
    kind: info
    waypoints:
      - {xyz: [0, 0, 0.27], rpy: [3.1416, 0.0, 0.0]}
      - {xyz: [0, 0, 0.2], rpy: [3.1416, 0.0, 0.0]}
      - {xyz: [0, 0, 0.15], rpy: [3.1416, 0.0, 0.0]}
    spread: 0.0
    close: true
  # Squeeze across the body from above-behind at 45° (found by 'rrg wrts suggest --object cup':
  # faces 6.7 cm apart, F3 on the +y side): the three tips close on the outside wall, or one
  # lands on the rim when the cup is 2 cm off; the rim pinch above sees x and y where info1's
  # tips inside the cup mostly do not (rrg check: info1 alone pins nothing). RRG-Info in
  # PyBullet, seeds 0–39, successes · declared · held: high 29 · 22 · 20 → 33 · 32 · 30, low
  # 39 · 40 · 39 → 38 · 40 · 38.
  - name: info2
    kind: info
    waypoints:
      - {xyz: [-0.1136, -0.0655, 0.2759], rpy: [-3.0232, -0.7819, 0.3582]}
      - {xyz: [-0.1136, -0.0655, 0.1959], rpy: [-3.0232, -0.7819, 0.3582]}
      - {xyz: [-0.0327, -0.0186, 0.1031], rpy: [-3.0232, -0.7819, 0.3582]}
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
