# The paper's door formula read literally: r = -(theta_door - theta_closed)^2 - (x_arm - x_door).
opening_sq: {term: object_opening_sq, weight: -1.0}
reach: {term: arm_handle_distance, weight: -1.0}
