# Where BHU's advantage under physics grows or vanishes as the servos stiffen: the
# physics experiment (configs/physics.yaml: gravity, effort limits, the human coupled by the
# spring) at Q = 10^4, q = 1 and 4, with every servo's gain scaled by robot.mujoco.servo_gain
# from a quarter of the default to 16 times it. 100 trials per point.
# `uampc run configs/physics_gain.yaml` (817 s of CPU); `scripts/physics_summary.py out/physics
# out/physics_gain --figure PNG` summarises both and draws the README's figure.
robot:
  urdf: ../data/fetch.urdf
  base_model: differential_drive
  limits: ignore
  plant: mujoco
  mujoco:
    coupling: spring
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
  robot.mujoco.servo_gain: [0.25, 1, 4, 16]
  trajectory: [A, B, C]
  human.scale: [1, 4]
output:
  trials: true
