# Reading `authors_noise`: the per-step noise of the authors' public simulation code.
# Departs from the paper in: a stated setting.
# Changes: human.stddev = 0.4 x (0.015, 0.025, 0.015) = (0.006, 0.010, 0.006) m, mu as in
# the paper. Their code draws each step's displacement as the per-axis factors
# (0.015, 0.025, 0.015) times a normal whose standard deviation is 0.4 in one of their
# simulation files (two robots and one human; 0 in the others), and the same factors enter
# their Riccati recursion.
# Supported by: the authors' code; tr(Sigma) = 1.72e-4 m^2 is within 13% of what the
# paper's q-slopes imply (1.98e-4, reading `fitted_noise`).
# Contradicted by: section IV's stated Sigma = diag(0.014, 0.025, 0.010) m (x and z
# factors 0.015 instead of 0.014 and 0.010, and the 0.4 appears nowhere in the paper).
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
  stddev: [0.006, 0.010, 0.006]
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
  directory: ../../out/readings/authors_noise
  reference: ../../data/paper/table1.csv
  per_step: false
