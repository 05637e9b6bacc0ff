# Choosing the arm's redundant pose (docs/pose.md): does picking the configuration by the
# ua-DARE's predicted cost (with the controller's belief, so that Sigma enters through c)
# beat picking it by manipulability, and what does each buy over the fixed redundancy
# resolution of today's controllers?
#
# Table I's grid (trajectories A, B, C x Q in {10000 I6, 5000 I6} x q in {1, 2, 4}, R = I9,
# H = 5, tau = 0.1 s, T = 400) under the Fetch's physical limits, as
# configs/table1_limits.yaml: the plant clips every input and stops joints at their limits,
# and every controller is the constrained ua-MPC (ua_mpc_box), which plans within them, so
# that a pose is never judged by a limit hit the planner did not see. Candidates breaking a
# joint limit are dropped. 1000 trials per point on common human draws (paired).
#   nbhu:           N-BHU, zero belief, no pose choice (the baseline)
#   bhu:            BHU, the human model's mu and q Sigma, no pose choice
#   bhu_manip:      BHU choosing among 16 candidates every 5 steps by manipulability
#   bhu_pred:       BHU choosing by predicted cost J* (its own belief) plus the move's effort
#   nbhu_pred:      N-BHU choosing by predicted cost (its zero belief: only B matters)
# scripts/pose_summary.py reads the output (table, trials) and writes the summary and figure.
robot:
  urdf: ../data/fetch.urdf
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
controllers:
  nbhu:      {kind: ua_mpc_box, belief: none}
  bhu:       {kind: ua_mpc_box, belief: model}
  bhu_manip: {kind: ua_mpc_box, belief: model, pose: {score: manipulability, every: 5, candidates: 16, reach: 0.2}}
  bhu_pred:  {kind: ua_mpc_box, belief: model, pose: {score: predicted_cost, every: 5, candidates: 16, reach: 0.2}}
  nbhu_pred: {kind: ua_mpc_box, belief: none, pose: {score: predicted_cost, every: 5, candidates: 16, reach: 0.2}}
baseline: nbhu
output:
  directory: ../out/pose
  trials: true
  per_step: false
