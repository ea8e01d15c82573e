# The paper's Table 1 scenario (docs/method.md, section 3.2): 10 debris capture tasks on the 6 m x 3 m
# air-bearing table, 3 obstacles (positions chosen by this project; the paper gives none).
# Every parameter not listed takes its default from mission/scenario/types.py
# (docs/method.md, section 7).
name: table1
vehicle: planar            # planar (3-DOF air bearing) | spatial (6-DOF)
start: {position: [-1.80, 0.00], attitude: 0.0}   # [m], [rad]; at rest
tasks:                     # task points [m]
  - {id: 1, position: [1.11, 0.65]}
  - {id: 2, position: [0.43, -1.05]}
  - {id: 3, position: [0.12, -0.82]}
  - {id: 4, position: [1.19, 1.16]}
  - {id: 5, position: [-1.76, -0.14]}
  - {id: 6, position: [-0.65, 0.39]}
  - {id: 7, position: [-1.53, -0.79]}
  - {id: 8, position: [-0.12, 0.06]}
  - {id: 9, position: [1.64, 0.85]}
  - {id: 10, position: [-1.77, 0.17]}
obstacles:                 # centre [m], radius [m]; keep-out = radius + 0.15 body + 0.05 margin
  - {center: [0.40, 0.60], radius: 0.15}
  - {center: [-1.05, -0.25], radius: 0.15}
  - {center: [0.75, -0.25], radius: 0.15}
reward: {R: 100.0, alpha: 0.05}   # Phi = R exp(-alpha TOA)
planner: {order: 2, xi: 0.1, seed: 0}   # K, xi [m], GA seed
