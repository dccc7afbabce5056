# joint velocity targets: the action integrates into the PD target
mode: velocity
scale: 1.0
noise: 0.0
