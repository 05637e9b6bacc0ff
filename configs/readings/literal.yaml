# Reading `literal`: the paper as written, with model.md's corrections and decisions.
# Departs from the paper in: nothing.
# Changes nothing: it is configs/table1.yaml with 200 trials per point.
# Supported by: eq. 1 and 6-13 (the random-walk human, the ua-DARE, corrected as in
# model.md), section IV (mu = (0.0052, 0.0047, 0.0021) m; Sigma = diag(0.014, 0.025, 0.010)
# "(meters)", read as standard deviations, decision 2; H = 5, R = I9, Q, tau, T = 400), and
# the 9 inputs u = [v_a, v_b, dq2..dq8] of section II-C (a base that drives, decision 3).
# Contradicted by: nothing in the text; but its q-slopes are about 5x the paper's: the
# BHU cost grows with q by about Q T tr(Sigma) per unit q under any causal controller, and
# the paper's own table implies a tr(Sigma) 4.7x smaller (scripts/fit_noise.py).
# The robot has no limits, as in the paper (robot.limits: ignore).
#
# Grid of Table I (trajectories A, B, C x Q in {10000, 5000} I6 x q in {1, 2, 4}; R = I9,
# H = 5, tau = 0.1 s, T = 400), 200 human realisations per grid point shared by both
# controllers (common random numbers; the same seed in every reading, so readings that
# only rescale the noise see the same standard-normal draws). scripts/readings.sh runs
# every file of this folder and writes docs/readings.md.
robot:
  urdf: ../../data/fetch.urdf
  base_model: differential_drive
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
  A: ../../data/trajectories/A.csv
  B: ../../data/trajectories/B.csv
  C: ../../data/trajectories/C.csv
trajectory: A
seed: 1
trials: 200
sweep:
  trajectory: [A, B, C]
  controller.Q: [10000, 5000]
  human.scale: [1, 2, 4]
output:
  directory: ../../out/readings/literal
  reference: ../../data/paper/table1.csv
  per_step: false
