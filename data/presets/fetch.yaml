# The Fetch mobile manipulator (docs/robots.md): the robot.* values a config takes when it
# gives none of its own, i.e. `robot.preset: fetch`, the default of a config without
# robot.urdf. Paths are relative to this file. Keys as in the robot section of
# docs/config.md; a key left out here must then be given by the config or comes from the URDF.
urdf: ../fetch.urdf
root: base_link
tip: gripper_link
# The torso lift is held down: the arm chain is the seven arm joints.
locked: {torso_lift_joint: 0}
base_model: differential_drive
track_width: 0.37476     # m between the wheels
# The Fetch base controller's 1.0 m/s (its wheels' 17.4 rad/s at 0.0605 m give 1.05).
max_wheel_speed: 1.0
initial:
  # The arm reaching forward and down, tip 0.96 m ahead at 0.41 m height, level
  # (lift + elbow + wrist flex sum to zero), elbow and wrist bent away from the
  # aligned-roll singularities. Low on purpose: the paper's human drifts 0.84 m upwards
  # in a run, and with the gripper level the tip cannot rise above about 1.46 m.
  joints:
    shoulder_pan_joint: 0
    shoulder_lift_joint: 0.3
    upperarm_roll_joint: 0
    elbow_flex_joint: 0.7
    forearm_roll_joint: 0
    wrist_flex_joint: -1.0
    wrist_roll_joint: 0
mujoco:
  model: ../fetch_mujoco.xml
