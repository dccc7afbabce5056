# D'Claw turns the plugin's knob (examples/plugin_object: `pip install examples/plugin_object` first) by 90 deg.
name: knob_npg
seed: 0
backend: sim
description: "D'Claw turns a knob from the dexspec-example-knob plugin 0 -> 90 deg, TNPG from scratch"

robot:
  type: dclaw
  control_rate: 10Hz

object:
  type: knob                      # the plugin's type: its generator builds it from params
  params: {radius: 4cm, height: 5cm, damping: 0.02}
  initial_angle: [-3deg, 3deg]

goal:
  angle: 90deg

observation:
  terms: [joint_angles, object_angle, goal_distance, last_action]

action:
  mode: position

reward:
  angle_error: {term: object_angle_error, weight: -1.0}
  near_bonus: {term: object_angle_within, weight: 10.0, params: {threshold: 0.1}}

success:
  signal: object_angle_error
  criterion: fraction_below
  threshold: 20deg
  min_fraction: 0.2

algorithm:
  name: npg
  trajectories_per_iter: 150
  horizon: 40
  iterations: 100
