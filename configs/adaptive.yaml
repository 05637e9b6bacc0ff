# Learning the human online (docs/online_belief.md, README "Learning the human online"):
# N-BHU, BHU with the true belief, BHU with a wrong belief (mu of the wrong sign) and the
# online belief with and without forgetting, on two humans: the paper's stationary one,
# and one who reverses his mean halfway (steps 201..400 draw w ~ N(-mu, Sigma): he lifts
# the board, then lowers it). 1000 trials per human on trajectory A, otherwise the
# literal Table I setting of configs/table1.yaml. For the changed human "true belief"
# is the model of the first half (belief: model is the human at step 0).
# Regenerate the run, the summary and docs/figures/adaptive.png with
#   build/uampc run configs/adaptive.yaml --threads 2
#   build/uampc run configs/adaptive.yaml --threads 2 --set trials=20 \
#       --set output.per_step=true --set output.directory=out/adaptive_steps
#   python3 scripts/adaptive_summary.py out/adaptive out/adaptive_steps
robot:
  urdf: ../data/fetch.urdf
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
controllers:
  nbhu: {kind: ua_dare, belief: none}
  bhu: {kind: ua_dare, belief: model}
  bhu_wrong: {kind: ua_dare, belief: {mu: [-0.0052, -0.0047, -0.0021], stddev: [0.014, 0.025, 0.010]}}
  online: {kind: ua_dare, belief: online}    # prior none, strength 1, no forgetting
  online_forget: {kind: ua_dare, belief: {online: {prior: none, strength: 1, forgetting: 0.99}}}
baseline: nbhu
trajectories:
  A: ../data/trajectories/A.csv
trajectory: A
seed: 1
trials: 1000
sweep:
  human.segments:
    - []                                                          # stationary
    - [{from_step: 201, mu: [-0.0052, -0.0047, -0.0021]}]         # mean reversed halfway
output:
  directory: ../out/adaptive
  per_step: false
  trials: true
