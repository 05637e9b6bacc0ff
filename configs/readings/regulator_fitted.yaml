# Reading `regulator_fitted`: `regulator_baseline` with the noise of `fitted_noise`.
# Departs from the paper in: an equation.
# Changes: both changes at once: N-BHU with `preview: none`, and
# human.stddev = 0.463431 x (0.014, 0.025, 0.010) m (scripts/fit_noise.py).
# Supported by: what supports each of the two (see those files): section IV's remark on
# the trajectory, and the q-slopes of the paper's own table.
# Contradicted by: eq. 6 and 10-13 (N-BHU keeps the nominal's feed-forward) and section
# IV's stated Sigma.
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
  stddev: [0.00648803, 0.0115858, 0.00463431]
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
controllers:
  bhu:  {kind: ua_dare, belief: model}
  nbhu: {kind: ua_dare, belief: none, preview: none}
baseline: nbhu
output:
  directory: ../../out/readings/regulator_fitted
  reference: ../../data/paper/table1.csv
  per_step: false
