# Table I as a Monte Carlo experiment: the same grid as configs/table1.yaml, with 1000
# independent human realisations per grid point. BHU and N-BHU share every realisation,
# so the table reports the paired difference nbhu - bhu with its 95% confidence interval.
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
trials: 1000
sweep:
  trajectory: [A, B, C]
  controller.Q: [10000, 5000]
  human.scale: [1, 2, 4]
output:
  directory: ../out/table1_mc
  reference: ../data/paper/table1.csv
  trials: true       # OUT/trials.csv, one row per trial (for the distribution figure)
