# r = -(d_theta)^2 - (x_arm - x_door). The paper defines d_theta from the closed angle, which read literally rewards
# keeping the door shut; dexspec measures d_theta to the open goal (spec goal.angle) so that the reward and the
# success criterion (opening > 30 deg) agree. The literal form is reward=door_literal.
angle_error_sq: {term: object_angle_error_sq, weight: -1.0}
reach: {term: arm_handle_distance, weight: -1.0}
