# @package _global_
# Sim2real B: randomize the position controller's PID gains and friction.
randomization:
  kp: [0.5, 1.5]
  kd: [0.5, 1.5]
  friction: [0.5, 1.5]
  previous_action_in_state: false
observation:
  terms: [joint_angles, object_angle, goal_distance]
