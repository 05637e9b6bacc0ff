# A 6-joint arm on a fixed base (the UR5's kinematics, data/robots/ur5_arm.urdf):
# the paper's BHU against N-BHU on a short transport within the arm's reach (docs/robots.md).
# u = the six joint rates (robot.base_model: fixed: no heading, no base inputs), so R is
# 6 x 6 and the per-step files have u1..u6.
robot:
  urdf: ../../data/robots/ur5_arm.urdf
  root: base_link
  tip: ee_link
  locked: {}
  base_model: fixed
  limits: ignore
  initial:
    joints: [0, -1.2, 1.6, -0.4, 1.57, 0]
simulation:
  steps: 200
  tau: 0.1
controller:
  horizon: 5
  Q: 10000
  R: 1
# A human a tenth of the paper's (its 400-step drift of about 2 m would leave any arm's reach).
human:
  process: random_walk
  mu: [0.00052, 0.00047, 0.00021]
  stddev: [0.0014, 0.0025, 0.0010]
  scale: 1
trajectories:
  transport: ../../data/robots/ur5_transport.csv
trajectory: transport
seed: 1
trials: 20
sweep:
  controller.Q: [10000, 5000]
  human.scale: [1, 2, 4]
output:
  directory: ../../out/robots_ur5
