# Reading `fitted_noise`: the per-step noise the paper's own table implies.
# Departs from the paper in: a stated setting.
# Changes: human.stddev = factor x (0.014, 0.025, 0.010) m with
# factor: 0.463431
# the output of scripts/fit_noise.py (its last line; a test checks this file against it).
# Why: under any causal controller the newest human step cannot be anticipated, so the
# BHU cost grows with q at about Q T tr(Sigma_step) per unit q, independent of the
# trajectory. Least squares over the paper's six BHU series (3 trajectories x 2 Q, three q
# each, one intercept per series) gives tr(Sigma_step) = 1.978e-4 m^2; every series'
# own slope is within -10.5% .. +4.9% of that law (coefficient of variation 6%), so the
# law holds well in the paper's table. The stated standard deviations give
# tr = 9.21e-4 m^2; scaling them uniformly by sqrt(1.978e-4 / 9.21e-4) = 0.4634 matches.
# Supported by: section IV's "we articulately increase the magnitude of the covariance
# matrix by a factor q" (the cost is linear in q, as the law says), and the authors' public
# code, whose noise is smaller than the stated numbers (reading `authors_noise`).
# Contradicted by: section IV's stated Sigma = diag(0.014, 0.025, 0.010) m, whether read as
# standard deviations (this scales them by 0.46) or as variances (far larger still).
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
output:
  directory: ../../out/readings/fitted_noise
  reference: ../../data/paper/table1.csv
  per_step: false
