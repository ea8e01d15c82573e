# A second spatial spacecraft, the inspector (docs/method.md, section 12.4): a 24 kg box-shaped hub
# with a four-joint arm (shoulder yaw and pitch, elbow and wrist pitch), loaded from its URDF as a
# user's own model would be: the scenario names the file and the parts the vehicle needs, and the
# vehicle gives the free-floating hub its six coordinates. Five pieces of debris around three
# spherical obstacles in free space. Parameters not listed take the spatial vehicle's defaults
# (mission/scenario/types.py, VEHICLE_DEFAULTS): |F| <= 1 N and |tau| <= 0.1 N m per coordinate,
# |v| <= 0.2 m/s, rates <= 0.3 rad/s, |roll|, |pitch| <= 60 deg, capture at d_cap = 0.40 m.
name: inspector4
vehicle: spatial
spacecraft:
  model: package://spacecraft_missions/inspector_spacecraft.urdf   # sdf_models/ (or a path)
  base_body: hub             # the URDF's root link: it floats free
  arm_joints: [shoulder_yaw, shoulder_pitch, elbow_pitch, wrist_pitch]   # proximal first
  tool_frame: tool           # the gripper's tool point (its +x is the gripper axis)
  mount_frame: mount         # the mount offset, 0.28 m along the hub's +x axis, is this frame's
  stowed_joints_deg: [0.0, -90.0, -90.0, 0.0]   # upper arm up, forearm and hand over the top deck
  body_radius: 0.40          # [m] the hub with the arm stowed (its farthest point: 0.377 m)
start: {position: [0.0, 0.0, 0.0], attitude: [0.0, 0.0, 0.0]}   # [m], [roll, pitch, yaw] rad
tasks:                       # debris points p_WT [m]
  - {id: 1, position: [1.90, 0.80, 0.30]}
  - {id: 2, position: [1.20, -1.60, -0.40]}
  - {id: 3, position: [-1.30, -1.50, 0.50]}
  - {id: 4, position: [-2.00, 0.70, -0.30]}
  - {id: 5, position: [-0.20, 2.00, 0.40]}
obstacles:                   # sphere centre [m], radius [m]; keep-out = radius + 0.40 + 0.05 margin
  - {center: [0.90, -0.10, 0.00], radius: 0.35}
  - {center: [-1.00, -0.30, 0.20], radius: 0.35}
  - {center: [-0.90, 1.40, -0.20], radius: 0.35}
reward: {R: 100.0, alpha: 0.05}   # Phi = R exp(-alpha TOA)
planner: {order: 2, xi: 0.1, seed: 0}   # K, xi [m], GA seed
