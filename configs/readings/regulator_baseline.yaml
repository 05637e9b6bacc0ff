# Reading `regulator_baseline`: N-BHU as a regulator without feed-forward of the nominal.
# Departs from the paper in: an equation.
# Changes: the baseline N-BHU plans with `preview: none`: every stage of its window holds
# r(t) + D h(t) instead of r(t + k) + D h(t), so it reacts to the nominal's motion only
# after the error appears. BHU is unchanged. Noise as `literal`.
# Supported by: section IV's remark that the cost difference "can be related to the
# trajectory itself, meaning that, while navigating complex trajectory segments, BHU is
# more cost-efficient"; with feed-forward in both controllers the gap hardly depends on
# the trajectory (docs/readings.md measures the correlation of the per-step gap with the
# nominal's speed under both baselines).
# Contradicted by: eq. 6 (the window keeps r(k) for k = 0..H, for N-BHU too: "without
# considering human uncertainty, i.e. mu = 0 and Sigma = 0, problem (6) becomes a regular
# MPC tracking problem", section II-D) and eq. 10-13, in which r(k) - r(k+1) enters p and u.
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
controllers:
  bhu:  {kind: ua_dare, belief: model}
  nbhu: {kind: ua_dare, belief: none, preview: none}
baseline: nbhu
output:
  directory: ../../out/readings/regulator_baseline
  reference: ../../data/paper/table1.csv
  per_step: false
