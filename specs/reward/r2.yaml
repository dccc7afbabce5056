# r2 = r1 + 10*1{|r1| < 0.1} + 50*1{|r1| < 0.05}   (design choices, reward function 2; same as the task reward)
angle_error: {term: object_angle_error, weight: -1.0}
near_bonus: {term: object_angle_within, weight: 10.0, params: {threshold: 0.1}}
close_bonus: {term: object_angle_within, weight: 50.0, params: {threshold: 0.05}}
