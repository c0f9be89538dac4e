# Cordless power drill (§4.2.1, Fig. 4-3): stands on its battery pack; vertical ~4 cm handle;
# motor body on top pointing +x, chuck in front. Object frame: origin on the table under the
# handle axis (origin: as_is), so θ turns the drill about its handle.
name: powerdrill
description: cordless drill on its battery; goal = power grasp of the handle, trigger finger ready
mesh:
  recipe:
    kind: power_drill
    battery_size: [0.11, 0.08, 0.075]
    battery_offset: 0.02
    handle_radius: 0.02
    handle_length: 0.12        # battery top z = 0.075 to motor bottom z = 0.195
    motor_radius: 0.03         # motor axis at z = 0.225
    motor_length: 0.20
    motor_rear: 0.04           # motor body reaches 4 cm behind the handle axis
    chuck_radius: 0.02
    chuck_length: 0.05         # chuck front at x = 0.21
  origin: as_is
mass: 1.5
friction: 0.6  # against the fingers (the table: half of it); the battery's rubber feet 0.6 and up (engineering friction tables)
com: [0.04, 0.0, 0.11]
resting_pose: [0.1, 0.0, 0.0]
goal:                          # Fig. 4-5: 1 cm, 1 cm, 0.1 rad, contacts required
  x_tol: 0.01
  y_tol: 0.01
  theta_tol: 0.1
  # F3 on the +y side of the handle, F1 and F2 wrapping the -y side. "Side" is ±80° about ±y:
  # a finger wrapping the handle's far face leans only 25–65° off its side (App. C contacts
  # at 5–7.5 mm offsets), and with ±60° the planner's goal region held ±5 mm in y, half the
  # 1 cm tolerance that PyBullet's grasps meet (calibration goal map)
  contacts:
    - {sensors: [f3_prox_pad, f3_dist_pad, f3_tip], near: [0.0, 0.02, 0.135], radius: 0.04, normal: [0, 1, 0], max_angle: 1.3963}
    - {sensors: [f1_prox_pad, f1_dist_pad, f1_tip], near: [0.0, -0.02, 0.11], radius: 0.04, normal: [0, -1, 0], max_angle: 1.3963}
    - {sensors: [f2_prox_pad, f2_dist_pad, f2_tip], near: [0.0, -0.02, 0.16], radius: 0.04, normal: [0, -1, 0], max_angle: 1.3963}
wrts:
  # Power grasp from behind: palm +z along +x (rpy 0, π/2, 0: thumb +y), handle 3 cm in front
  # of the palm face. Starts 12 cm above the drill (outside the 95 % region, App. B.1.1), drops
  # 2 cm behind the motor's rear face with the fingers opened round the motor body, then moves
  # 3 cm in and closes. The 2 cm clearance keeps the goal region's x = -1 cm cells reachable:
  # with 1 cm the palm lands on the motor's rear face there and Fig. 4-5's ±1 cm is lopsided.
  # The palm runs 5 mm to the +y (F3) side of the handle's centre line: on the centre line the
  # grasp held for object offsets of -9 to +3 mm in y (PyBullet), lopsided; goal grasps at 90
  # poses inside the tolerance box (seed 7) held 88 times on this line, 61 on the centre line.
  - name: goal
    kind: goal
    waypoints:
      - {xyz: [-0.06, 0.005, 0.375], rpy: [0.0, 1.5708, 0.0]}
      - {xyz: [-0.06, 0.005, 0.135], rpy: [0.0, 1.5708, 0.0]}
      - {xyz: [-0.03, 0.005, 0.135], rpy: [0.0, 1.5708, 0.0]}
    spread: 0.0
    close: true
    open_angle: -0.5           # fingers opened out so the 4 cm handle enters between the tips
  # Both info grasps come down over the motor body with the fingers opened out (open_angle -0.5:
  # a 16 cm mouth) and end with the fingertips level with the motor axis (z = 0.228), so that
  # closing puts the three Nano17 tips (σ 0.5 cm) on the motor's two sides at points spread
  # along it: their offsets along the motor fix θ about the handle, their sides fix y. The palm
  # leans forward (+x) from vertical so that the wrist stays within the WAM's reach.
  # info1: aimed 10 cm ahead of the handle, yawed 45° and leaning 20° (rpy -2.8973, 0.2519,
  # -2.3562): F3 lands on the +y side at x ≈ 0.06, F1 and F2 on the -y side at x ≈ 0.10 and
  # 0.16, tips ~10 cm apart along the motor. The most informative about θ (and y), but this far
  # from the handle it often misses the drill under high uncertainty (§4.2.1).
  - name: info1
    kind: info
    waypoints:
      - {xyz: [0.0196, 0.0, 0.4488], rpy: [-2.8973, 0.2519, -2.3562]}
      - {xyz: [0.0436, 0.0, 0.383], rpy: [-2.8973, 0.2519, -2.3562]}
      - {xyz: [0.0607, 0.0, 0.3361], rpy: [-2.8973, 0.2519, -2.3562]}
    spread: 0.0
    close: true
    open_angle: -0.5
  # info2: across the motor just ahead of the handle, the F1-F2 axis along the motor, leaning
  # 35° (rpy π, 0.6109, π): at spread 0 F1 and F2 close side by side onto the -y side (x ≈ 0.03
  # and 0.07), F3 onto the +y side. Near the handle axis it rarely misses, and it localises y
  # and θ well enough for info1 to land: it funnels for info1 (§4.2.1).
  - name: info2
    kind: info
    waypoints:
      - {xyz: [-0.0848, 0.0, 0.4205], rpy: [3.1416, 0.6109, 3.1416]}
      - {xyz: [-0.0446, 0.0, 0.3632], rpy: [3.1416, 0.6109, 3.1416]}
      - {xyz: [-0.016, 0.0, 0.3222], rpy: [3.1416, 0.6109, 3.1416]}
    spread: 0.0
    close: true
    open_angle: -0.5
  - name: info2_reorient
    kind: reorient
    rotation: 0.5
    waypoints:
      - {xyz: [-0.0848, 0.0, 0.4205], rpy: [3.1416, 0.6109, 3.1416]}
      - {xyz: [-0.0446, 0.0, 0.3632], rpy: [3.1416, 0.6109, 3.1416]}
      - {xyz: [-0.016, 0.0, 0.3222], rpy: [3.1416, 0.6109, 3.1416]}
    spread: 0.0
    close: true
    open_angle: -0.5
  # Sweep along -y across the ±12 cm region at battery height (§3.10.4): palm leading, pitched 45°
  # down (rpy 3π/4, 0, 0) so the wrist rides above and behind the palm and both ends stay in
  # reach; fingers held closed. Starts above the +y end, clear of the 95 % region.
  - name: sweep
    kind: sweep
    waypoints:
      - {xyz: [0.0, 0.2, 0.34], rpy: [2.3562, 0.0, 0.0]}
      - {xyz: [0.0, 0.2, 0.06], rpy: [2.3562, 0.0, 0.0]}
      - {xyz: [0.0, -0.2, 0.06], rpy: [2.3562, 0.0, 0.0]}
    spread: 0.0
    close: false
    open_angle: 1.5
uncertainty:
  high: {sigma: [0.05, 0.05, 0.5236], grid: {shape: [31, 31, 25], spacing: [0.01, 0.01, 0.1]}}
  low:  {sigma: [0.01, 0.01, 0.0524], grid: {shape: [31, 31, 25], spacing: [0.0025, 0.0025, 0.01]}}
