# joint torques directly, no PD
mode: torque
scale: 1.0
noise: 0.0
