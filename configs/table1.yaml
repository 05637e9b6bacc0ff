# Table I of the paper: trajectories A, B, C x Q in {10000 I6, 5000 I6} x q in {1, 2, 4},
# R = I9, H = 5, tau = 0.1 s, T = 400, one human realisation per grid point.
# Sigma of section IV read as standard deviations (design decision 2).
robot:
  urdf: ../data/fetch.urdf
  base_model: differential_drive
  # The paper's robot has no limits: the plant integrates any input (the default, enforce,
  # clips velocities and stops joints at their limits; configs/table1_limits.yaml).
  limits: ignore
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
output:
  directory: ../out/table1
  reference: ../data/paper/table1.csv
  per_step: true     # per-step CSVs for the Fig. 3 plots (scripts/figures.py)
