# @package _global_
# Sim2real A: no domain randomization, previous action not observed.
randomization:
  previous_action_in_state: false
observation:
  terms: [joint_angles, object_angle, goal_distance]
