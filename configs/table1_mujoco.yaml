# Table I of the paper (configs/table1.yaml) on the MuJoCo plant (docs/physics.md): the
# same grid, controllers and humans, with the robot's dynamics between the controller and
# the pose: velocity servos within the Fetch's effort limits, gravity on, the human moving
# the reference only (coupling none). `uampc run configs/table1_mujoco.yaml --trials 20`
# gives paired BHU - N-BHU gaps with intervals.
robot:
  urdf: ../data/fetch.urdf
  base_model: differential_drive
  limits: ignore     # as Table I: the commands reach the servos unclipped; forces are limited
  # The defaults of robot.mujoco (model data/fetch_mujoco.xml, timestep 0.002, servo_gain
  # 1, gravity true, coupling none); with none written, --set robot.plant=kinematic runs
  # this file on the idealised plant.
  plant: mujoco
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
trials: 1
sweep:
  trajectory: [A, B, C]
  controller.Q: [10000, 5000]
  human.scale: [1, 2, 4]
output:
  directory: ../out/table1_mujoco
  reference: ../data/paper/table1.csv
