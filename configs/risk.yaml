# Risk-sensitive control on Table I's grid (trajectory x Q x q, 1000 trials per point, as
# configs/table1_mc.yaml): N-BHU (baseline), BHU (the ua-DARE with mu and q Sigma, which is
# also leqg at theta = 0, bit for bit) and the LEQG controller at 0.25, 0.5 and 0.9 of the
# breakdown value of each plan's horizon (docs/leqg.md). Every controller runs on the same
# human realisations. Summary: python3 scripts/risk_summary.py out/risk
robot:
  urdf: ../data/fetch.urdf
  base_model: differential_drive
  # As Table I: the paper's robot has no limits. The LEQG recursion, like the ua-DARE, is
  # derived for the unconstrained linearised model, and ignoring the limits keeps the grid
  # comparable with configs/table1_mc.yaml (its heavy tail included, which is what a
  # risk-sensitive controller should act on).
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
  nbhu: {kind: ua_dare, belief: none}
  bhu: {kind: ua_dare, belief: model}
  leqg25: {kind: leqg, belief: model, auto_fraction: 0.25}
  leqg50: {kind: leqg, belief: model, auto_fraction: 0.5}
  leqg90: {kind: leqg, belief: model, auto_fraction: 0.9}
baseline: nbhu
output:
  directory: ../out/risk
  trials: true       # OUT/trials.csv, one row per trial: the quantiles and paired win fractions
