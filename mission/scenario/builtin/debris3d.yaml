# The spatial mission (docs/method.md, section 10): the 6-DOF free flyer with its three-joint
# arm captures 10 pieces of debris in free space (no gravity), around 3 spherical obstacles.
# Parameters not listed take the spatial vehicle's defaults (mission/scenario/types.py,
# VEHICLE_DEFAULTS):
# workspace [-4, 4] x [-4, 4] x [-2, 2] m less the 0.45 m body radius, |F| <= 1 N and
# |tau| <= 0.1 N m per coordinate, |v| <= 0.2 m/s and rates <= 0.3 rad/s, |roll|, |pitch| <= 60 deg,
# capture at d_cap = 0.40 m from the mount p_BM = [0.20, 0, 0] within a 4 deg cone.
name: debris3d
vehicle: spatial           # planar (3-DOF air bearing) | spatial (6-DOF)
start: {position: [0.0, 0.0, 0.0], attitude: [0.0, 0.0, 0.0]}   # [m], [roll, pitch, yaw] rad; at rest
tasks:                     # debris points p_WT [m]
  - {id: 1, position: [-1.10, -2.46, -0.65]}
  - {id: 2, position: [-2.85, 2.03, -0.07]}
  - {id: 3, position: [-2.24, 1.44, -0.61]}
  - {id: 4, position: [-2.44, -2.89, -0.41]}
  - {id: 5, position: [2.87, 2.65, -0.32]}
  - {id: 6, position: [-0.38, -1.11, 0.49]}
  - {id: 7, position: [-1.53, 2.07, 0.48]}
  - {id: 8, position: [1.69, 2.57, -0.70]}
  - {id: 9, position: [1.72, 2.37, 0.52]}
  - {id: 10, position: [-2.79, -0.84, -0.67]}
obstacles:                 # sphere centre [m], radius [m]; keep-out = radius + 0.45 body + 0.05 margin
  - {center: [-1.63, 0.00, 0.16], radius: 0.40}
  - {center: [1.39, 0.22, 0.77], radius: 0.40}
  - {center: [0.84, -1.96, -0.75], radius: 0.40}
reward: {R: 100.0, alpha: 0.05}   # Phi = R exp(-alpha TOA)
planner: {order: 2, xi: 0.1, seed: 0}   # K, xi [m], GA seed
