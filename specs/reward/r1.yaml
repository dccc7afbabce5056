# r1 = -||theta - theta_goal||_2   (design choices, reward function 1)
angle_error: {term: object_angle_error, weight: -1.0}
