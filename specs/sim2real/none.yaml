# @package _global_
# No randomization (the default for training directly on the robot); the spec's observation is left as it is.
randomization:
  previous_action_in_state: false
