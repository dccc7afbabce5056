# joint acceleration: the action integrates twice into the PD target
mode: acceleration
scale: 1.0
noise: 0.0
