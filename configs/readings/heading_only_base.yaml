# Reading `heading_only_base`: the literal "8-DOF arm": the base turns but never moves.
# Departs from the paper in: a stated setting.
# Changes: robot.base_model: heading_only (v = 0; the two wheel inputs only turn the base).
# Supported by: the abstract and section II-C ("we treat the base's heading angle as an
# additional degree of freedom for the arm ... an 8-DOF robotic arm", J in R^(6x8)).
# Contradicted by: section II-C's 9 inputs and J in R^(6x9); and by the numbers: the mean
# human drift over a run, 400 mu = (2.1, 1.9, 0.8) m, leaves the reach of an arm whose
# base cannot follow (model.md decision 3), and the limitless arm then stretches into
# singular poses.
#
# Grid of Table I (trajectories A, B, C x Q in {10000, 5000} I6 x q in {1, 2, 4}; R = I9,
# H = 5, tau = 0.1 s, T = 400), 200 human realisations per grid point shared by both
# controllers (common random numbers; the same seed in every reading, so readings that
# only rescale the noise see the same standard-normal draws). scripts/readings.sh runs
# every file of this folder and writes docs/readings.md.
robot:
  urdf: ../../data/fetch.urdf
  base_model: heading_only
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
  directory: ../../out/readings/heading_only_base
  reference: ../../data/paper/table1.csv
  per_step: false
