# Reading `offset_process`: the human as i.i.d. offsets, h(t) = w(t), instead of a walk.
# Departs from the paper in: an equation.
# Changes: human.process: offset. The controllers are unchanged: BHU still predicts the
# walk's h + k mu over its window.
# Supported by: eq. 2-4, which estimate mu and Sigma from the offsets r~(t) - r(t)
# themselves ("the positional difference is defined as w(t) = D(r~(t) - r(t))"), i.e. the
# offset is the random variable.
# Contradicted by: eq. 1 and 6 (r~(k) = r(k) + D(h + sum w): the offset accumulates) and
# the ua-DARE of eq. 9-13, which is derived for the accumulating walk.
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
  process: offset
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
  directory: ../../out/readings/offset_process
  reference: ../../data/paper/table1.csv
  per_step: false
