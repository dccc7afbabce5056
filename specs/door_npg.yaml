# D'Claw on an arm opens a door by its flexible handle: approach, grip, pull (paper, door opening), TNPG.
defaults:
  - reward: door
  - action: position
  - _self_

name: door_npg
seed: 0
backend: sim
description: "D'Claw on an arm opens a door with a flexible handle, TNPG"

robot:
  type: sawyer_dclaw
  control_rate: 10Hz

object:
  type: door
  initial_angle: [0deg, 3deg]    # closed against the frame stop, within the reset servo's tolerance

goal:
  angle: 45deg              # the open target that d_theta is measured to (see reward/door.yaml)

observation:
  terms: [joint_angles, arm_position, object_angle, handle_position, last_action]

success:
  signal: object_opening     # theta_door - theta_closed
  criterion: any_above
  threshold: 30deg           # success if at any point d_theta > 30 deg

algorithm:
  name: npg
  policy: {hidden_sizes: [64, 64], init_log_std: -0.5}
  step_size: 0.1
  trajectories_per_iter: 150
  horizon: 50
  iterations: 200

evaluation:
  rollouts: 10
  every: 1
