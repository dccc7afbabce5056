# rate of change of joint torques: the action integrates into the torque
mode: torque_rate
scale: 1.0
noise: 0.0
