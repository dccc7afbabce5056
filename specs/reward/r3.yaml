# r3 = r2 - ||v||_2, v the hand's joint velocities (design choices, reward function 3: a control cost)
angle_error: {term: object_angle_error, weight: -1.0}
near_bonus: {term: object_angle_within, weight: 10.0, params: {threshold: 0.1}}
close_bonus: {term: object_angle_within, weight: 50.0, params: {threshold: 0.05}}
velocity_cost: {term: joint_velocity_norm, weight: -1.0}
