# Reading `physical_limits`: the Fetch's limits, and the constrained MPC in both roles.
# Departs from the paper in: an equation.
# Changes: robot.limits: enforce (the plant clips every input to its velocity or wheel
# limit and stops joints at their position limits) and both controllers are ua_mpc_box,
# which plans within those limits (BHU with the model's belief, N-BHU with none);
# configs/table1_limits.yaml with 200 trials.
# Supported by: section IV's "we use real physics to update the robot's states" and the
# Fetch model of Fig. 2, whose joints have limits.
# Contradicted by: eq. 6, an unconstrained problem solved in closed form by the ua-DARE.
#
# Grid of Table I (trajectories A, B, C x Q in {10000, 5000} I6 x q in {1, 2, 4}; R = I9,
# H = 5, tau = 0.1 s, T = 400), 200 human realisations per grid point shared by both
# controllers (common random numbers; the same seed in every reading, so readings that
# only rescale the noise see the same standard-normal draws). scripts/readings.sh runs
# every file of this folder and writes docs/readings.md.
robot:
  urdf: ../../data/fetch.urdf
  base_model: differential_drive
  limits: enforce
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
  bhu:  {kind: ua_mpc_box, belief: model}
  nbhu: {kind: ua_mpc_box, belief: none}
baseline: nbhu
output:
  directory: ../../out/readings/physical_limits
  reference: ../../data/paper/table1.csv
  per_step: false
