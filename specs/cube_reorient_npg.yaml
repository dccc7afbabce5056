# D'Claw turns a free cube lying under it by 90 deg about the vertical: in-hand reorientation of a free object from an
# MJCF file only (specs/assets/cube.xml; docs/your_own_task.md, "Free objects"). The state is the cube's pose
# (position + orientation quaternion), the reward and success its rotation angle to the goal orientation.
defaults:
  - action: position
  - _self_

name: cube_reorient_npg
seed: 0
backend: sim
description: "D'Claw turns a free cube 90 deg about the vertical, TNPG from scratch (free MJCF object)"

robot:
  type: dclaw
  control_rate: 10Hz

object:
  type: mjcf
  file: assets/cube.xml
  joint: cube                        # a free joint: the state is the cube's pose
  pos: [0, 0, 0]
  sites: [top]
  initial_angle: [-10deg, 10deg]     # a free object's start: its file pose turned about the vertical

goal:
  euler: [0, 0, 90deg]               # or orientation: [0.7071, 0, 0, 0.7071] (w x y z)

observation:
  terms: [joint_angles, object_pose, object_orientation_error, last_action]

reward:
  error: {term: object_orientation_error, weight: -5.0}
  near: {term: object_orientation_within, weight: 5.0, params: {threshold: 20deg}}

success:
  signal: object_orientation_error  # radians of the rotation to the goal orientation
  criterion: fraction_below
  threshold: 20deg
  min_fraction: 0.3

algorithm:
  name: npg
  policy: {hidden_sizes: [64, 64], init_log_std: -0.5}
  step_size: 0.1
  trajectories_per_iter: 60
  horizon: 40
  iterations: 60

evaluation:
  rollouts: 10
  confirm_rollouts: 100
