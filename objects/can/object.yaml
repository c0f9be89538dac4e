# 12 oz soda can (6.6 cm x 12.2 cm).
name: can
description: soda can; goal = enveloping side grasp
mesh:
  recipe: {kind: cylinder, radius: 0.033, height: 0.122}
mass: 0.39
friction: 0.5
resting_pose: [0.1, 0, 0]
goal:                          # Fig. 4-5
  x_tol: 0.03
  y_tol: 0.03
  theta_tol: null
  contacts: []
wrts:
  # Enveloping grasp from behind: palm +z along +x (rpy 0, π/2, 0: thumb +y), can axis 4.5 cm
  # in front of the palm; starts 12 cm above the can, comes down behind it with the fingers
  # opened round it, moves 2 cm in, closes.
  - name: goal
    kind: goal
    waypoints:
      - {xyz: [-0.065, 0, 0.245], rpy: [0.0, 1.5708, 0.0]}
      - {xyz: [-0.065, 0, 0.07], rpy: [0.0, 1.5708, 0.0]}
      - {xyz: [-0.045, 0, 0.07], rpy: [0.0, 1.5708, 0.0]}
    spread: 0.0
    close: true
    open_angle: -0.3
  # Top-down onto the lid: the fingertips land on it (localises x and y to the lid).
  - name: info1
    kind: info
    waypoints:
      - {xyz: [0, 0, 0.3], rpy: [3.1416, 0.0, 0.0]}
      - {xyz: [0, 0, 0.25], rpy: [3.1416, 0.0, 0.0]}
      - {xyz: [0, 0, 0.2], rpy: [3.1416, 0.0, 0.0]}
    spread: 0.0
    close: true
  # Horizontal sweep along -y across the workspace at low height, palm leading (rpy π/2, 0, 0
  # faces the palm to -y), fingers held closed (§3.10.4).
  - name: sweep
    kind: sweep
    waypoints:
      - {xyz: [0, 0.42, 0.2], rpy: [1.5708, 0.0, 0.0]}
      - {xyz: [0, 0.42, 0.06], rpy: [1.5708, 0.0, 0.0]}
      - {xyz: [0, -0.42, 0.06], rpy: [1.5708, 0.0, 0.0]}
    spread: 0.0
    close: false
    open_angle: 1.5
uncertainty:
  high: {sigma: [0.05, 0.05, 0.5236], grid: {shape: [31, 31, 25], spacing: [0.01, 0.01, 0.1]}}
  low:  {sigma: [0.01, 0.01, 0.0524], grid: {shape: [31, 31, 25], spacing: [0.0025, 0.0025, 0.01]}}
