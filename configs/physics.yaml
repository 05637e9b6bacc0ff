# Table I of the paper under physics (docs/physics.md): the same grid, controllers and
# humans as configs/table1.yaml, on the MuJoCo plant with gravity, velocity servos within
# the Fetch's effort limits (servo lag), and the human holding the board's far end and
# pulling the tip through a spring-damper (robot.mujoco.coupling: spring). 100 trials per
# point; trials.csv holds every trial's costs and the force the human felt.
# `uampc run configs/physics.yaml` (575 s of CPU, about 5 min on 2 cores);
# `scripts/physics_summary.py out/physics out/physics_gain --figure PNG` summarises it.
robot:
  urdf: ../data/fetch.urdf
  base_model: differential_drive
  limits: ignore     # as Table I: the commands reach the servos unclipped; forces are limited
  plant: mujoco
  mujoco:
    coupling: spring   # stiffness 300 N/m and damping 30 N s/m by default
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
trials: 100
sweep:
  trajectory: [A, B, C]
  controller.Q: [10000, 5000]
  human.scale: [1, 2, 4]
output:
  trials: true
  reference: ../data/paper/table1.csv
