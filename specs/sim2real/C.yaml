# @package _global_
# Sim2real C: as B, plus the previous action in the state.
randomization:
  kp: [0.5, 1.5]
  kd: [0.5, 1.5]
  friction: [0.5, 1.5]
  previous_action_in_state: true
observation:
  terms: [joint_angles, object_angle, goal_distance, last_action]
