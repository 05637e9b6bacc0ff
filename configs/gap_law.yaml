# The law behind BHU's advantage (docs/gap_law.md): the paired gap N-BHU - BHU measured
# over mu scaled by {0, 0.5, 1, 2, 4} x Q in {1000, 5000, 10000, 50000} I6 x H in
# {1, 5, 10} x q in {1, 4} x trajectories A, B, C, 200 human realisations per point
# (360 points, about 90 s of CPU: 46 s on two idle cores), against the gap the linear
# (B fixed) analysis predicts. Otherwise the literal Table I setting of
# configs/table1.yaml: no limits, differential-drive base, random-walk human, R = I9.
# Regenerate the run, the comparison CSV and docs/figures/gap_law.png with
#   bash scripts/gap_law.sh
# (= build/uampc run configs/gap_law.yaml --threads 2; python3 scripts/gap_law.py out/gap_law).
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
trajectories:
  A: ../data/trajectories/A.csv
  B: ../data/trajectories/B.csv
  C: ../data/trajectories/C.csv
trajectory: A
seed: 1
trials: 200
sweep:
  trajectory: [A, B, C]
  human.mu:    # the paper's mu times 0, 0.5, 1, 2, 4
    - [0, 0, 0]
    - [0.0026, 0.00235, 0.00105]
    - [0.0052, 0.0047, 0.0021]
    - [0.0104, 0.0094, 0.0042]
    - [0.0208, 0.0188, 0.0084]
  controller.Q: [1000, 5000, 10000, 50000]
  controller.horizon: [1, 5, 10]
  human.scale: [1, 4]
output:
  directory: ../out/gap_law
  per_step: false
  trials: true       # per-trial rows: scripts/gap_law.py also reports the trials that kept tracking
