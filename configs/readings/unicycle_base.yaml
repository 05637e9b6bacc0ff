# Reading `unicycle_base`: the base driven by [v, dpsi] instead of wheel speeds [v_a, v_b].
# Departs from the paper in: a stated setting.
# Changes: robot.base_model: unicycle (forward speed and turn rate weigh differently under
# R = I9 than the two wheel speeds).
# Supported by: the authors' later public code, which uses u = [v, dpsi, dq1..dq7].
# Contradicted by: section II-C, u = [v_a, v_b, ...] ("a differential signal on its
# wheels v_a and v_b").
#
# Grid of Table I (trajectories A, B, C x Q in {10000, 5000} I6 x q in {1, 2, 4}; R = I9,
# H = 5, tau = 0.1 s, T = 400), 200 human realisations per grid point shared by both
# controllers (common random numbers; the same seed in every reading, so readings that
# only rescale the noise see the same standard-normal draws). scripts/readings.sh runs
# every file of this folder and writes docs/readings.md.
robot:
  urdf: ../../data/fetch.urdf
  base_model: unicycle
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
  directory: ../../out/readings/unicycle_base
  reference: ../../data/paper/table1.csv
  per_step: false
