# A 7-joint arm on a fixed base (the Franka Panda's kinematics, data/robots/panda_arm.urdf):
# the paper's BHU against N-BHU on a short transport within the arm's reach (docs/robots.md).
# u = the seven joint rates (robot.base_model: fixed: no heading, no base inputs), so R is
# 7 x 7 and the per-step files have u1..u7.
robot:
  urdf: ../../data/robots/panda_arm.urdf
  root: panda_link0
  tip: tcp
  locked: {}
  base_model: fixed
  limits: ignore
  initial:
    joints: [0, -0.3, 0, -2.2, 0, 1.9, 0.785]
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
  transport: ../../data/robots/panda_transport.csv
trajectory: transport
seed: 1
trials: 20
sweep:
  controller.Q: [10000, 5000]
  human.scale: [1, 2, 4]
output:
  directory: ../../out/robots_panda
