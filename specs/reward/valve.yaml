# r = -|d_theta| + 10*1{|d_theta| < 0.1} + 50*1{|d_theta| < 0.05}   (paper, valve rotation and box flipping)
angle_error: {term: object_angle_error, weight: -1.0}
near_bonus: {term: object_angle_within, weight: 10.0, params: {threshold: 0.1}}
close_bonus: {term: object_angle_within, weight: 50.0, params: {threshold: 0.05}}
