# A small experiment: BHU against N-BHU on two shipped trajectories, at two levels of
# human uncertainty. Every key is described in docs/config.md; keys left out take their
# defaults (`uampc validate configs/example.yaml` prints them all, marked "# default").
# Relative paths are relative to this file.

robot:
  urdf: ../data/fetch.urdf      # the shipped kinematics-only Fetch description
  base_model: differential_drive  # u = [v_a, v_b, dq1..dq7]: wheel speeds, then joint rates
  initial:
    heading: 0.0                # psi, rad
    base: [0.0, 0.0]            # x_b, y_b, m

simulation:
  steps: 400                    # T; each trajectory file holds r(0..T), 401 rows
  tau: 0.1                      # seconds per control step

controller:
  horizon: 5                    # H, steps of the MPC horizon
  Q: 10000                      # tracking weight: 10000 I6
  R: 1                          # input weight: I9

human:
  process: random_walk          # h(t+1) = h(t) + w, w ~ N(mu, q Sigma)
  mu: [0.0052, 0.0047, 0.0021]  # mean step, m
  stddev: [0.014, 0.025, 0.010] # per-axis standard deviation of a step, m
  scale: 1                      # q

trajectories:
  A: ../data/trajectories/A.csv
  B: ../data/trajectories/B.csv

seed: 1
trials: 1

# Grid: trajectory (outer) x human.scale (inner), 4 points.
sweep:
  trajectory: [A, B]
  human.scale: [1, 4]

output:
  directory: ../out/example
  per_step: false
