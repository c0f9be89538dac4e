# 7-DOF Barrett WAM beside the table, with a BarrettHand BH8-280 on its flange.
# Kinematics: standard DH rows of the Barrett WAM manual (also used by the ROS wam_description
# and DQ Robotics models): T(i-1 -> i) = Rz(q + theta_offset) Tz(d) Tx(a) Rx(alpha).
# Frame 0 is the shoulder (joints 1-3 intersect there); frame 7 is the tool flange.
# Joint limits: Barrett WAM manual / wam_description URDF. Link masses: approximate WAM values.
# Lengths in metres, angles in radians, masses in kg.
name: barrett_wam_7dof
base: {xyz: [-0.65, 0.0, 0.30], rpy: [0.0, 0.0, 0.0]}   # beside the table, facing +x
joints:
  - {name: j1, a: 0.0,    alpha: -1.5707963267948966, d: 0.0,  lower: -2.6,  upper: 2.6,  mass: 10.77, effort: 60}
  - {name: j2, a: 0.0,    alpha:  1.5707963267948966, d: 0.0,  lower: -2.0,  upper: 2.0,  mass: 3.87,  effort: 60}
  - {name: j3, a: 0.045,  alpha: -1.5707963267948966, d: 0.55, lower: -2.8,  upper: 2.8,  mass: 1.80,  effort: 45}
  - {name: j4, a: -0.045, alpha:  1.5707963267948966, d: 0.0,  lower: -0.9,  upper: 3.1,  mass: 2.40,  effort: 30}
  - {name: j5, a: 0.0,    alpha: -1.5707963267948966, d: 0.3,  lower: -4.76, upper: 1.24, mass: 0.12,  effort: 10}
  - {name: j6, a: 0.0,    alpha:  1.5707963267948966, d: 0.0,  lower: -1.6,  upper: 1.6,  mass: 0.42,  effort: 10}
  - {name: j7, a: 0.0,    alpha:  0.0,                d: 0.06, lower: -3.0,  upper: 3.0,  mass: 0.07,  effort: 5}
# Palm frame of configs/hand.yaml: the palm face is 0.14 m out along the flange z (wrist
# adapter + BH8-280 palm body); palm +z = flange +z (approach), palm +y = thumb F3.
flange_to_palm: {xyz: [0.0, 0.0, 0.14], rpy: [0.0, 0.0, 0.0]}
base_mass: 20.0
palm_mass: 1.2
table: {top_z: 0.0, x: [-0.45, 0.45], y: [-0.6, 0.6], thickness: 0.05}
# Collision primitives per link, in that link's DH frame (link 0 = the fixed base).
# The hand (palm box and fingers) comes from configs/hand.yaml.
collision:
  - {kind: box,     link: 0, xyz: [0.0, 0.0, -0.20], size: [0.24, 0.24, 0.30]}   # base housing below the shoulder
  - {kind: capsule, link: 1, a: [0.0, 0.0, -0.08], b: [0.0, 0.0, 0.08], radius: 0.09}   # shoulder
  - {kind: capsule, link: 3, a: [-0.045, 0.50, 0.0], b: [-0.045, 0.02, 0.0], radius: 0.06}   # upper arm
  - {kind: capsule, link: 3, a: [0.0, 0.0, -0.05], b: [0.0, 0.0, 0.05], radius: 0.06}   # elbow housing
  - {kind: capsule, link: 4, a: [0.0, 0.0, 0.06], b: [0.0, 0.0, 0.24], radius: 0.045}   # forearm
  - {kind: capsule, link: 5, a: [0.0, 0.0, -0.04], b: [0.0, 0.0, 0.04], radius: 0.05}   # wrist
  - {kind: capsule, link: 7, a: [0.0, 0.0, -0.05], b: [0.0, 0.0, 0.055], radius: 0.045}  # wrist end + hand adapter
home: [0.0, 0.4, 0.0, 2.2, 0.0, 0.5, 0.0]
ik: {sweep_joint: 2, sweep_step: 0.2, tolerance: 1.0e-6}
trajectory:
  step: 0.02
  rot_step: 0.1
  consistency_position: 0.05
  consistency_rotation: 0.5
  candidates_per_step: 6
  start_tries: 8
  max_start_relax: 0.5
  dls_iterations: 8
  dls_damping: 0.02
  max_joint_step: 0.3
feasibility: {arm_clearance: 0.01, finger_allowance: 0.01}
