# Table I under the Fetch's physical limits (setting (c) of the README): the plant clips
# every input to its velocity or wheel-speed limit and stops joints at their position
# limits, and both controllers are the constrained uncertainty-aware MPC (ua_mpc_box),
# which plans within those limits: BHU with the human model's mu and Sigma, N-BHU with a
# zero belief. Everything else is configs/table1.yaml.
#
# Table I of the paper: trajectories A, B, C x Q in {10000 I6, 5000 I6} x q in {1, 2, 4},
# R = I9, H = 5, tau = 0.1 s, T = 400, one human realisation per grid point.
# Sigma of section IV read as standard deviations (design decision 2).
robot:
  urdf: ../data/fetch.urdf
  base_model: differential_drive
  limits: enforce
simulation:
  steps: 400
  tau: 0.1
controller:
  horizon: 5
  Q: 10000
  R: 1
human:
  process: random_walk
  mu: [0.0052, 0.0047, 0.0021]
  stddev: [0.014, 0.025, 0.010]
  scale: 1
trajectories:
  A: ../data/trajectories/A.csv
  B: ../data/trajectories/B.csv
  C: ../data/trajectories/C.csv
trajectory: A
seed: 1
trials: 1
sweep:
  trajectory: [A, B, C]
  controller.Q: [10000, 5000]
  human.scale: [1, 2, 4]
controllers:
  bhu:  {kind: ua_mpc_box, belief: model}
  nbhu: {kind: ua_mpc_box, belief: none}
baseline: nbhu
output:
  directory: ../out/table1_limits
  reference: ../data/paper/table1.csv
  per_step: false
