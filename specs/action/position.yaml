# joint angle targets for the low-level PD (the paper's choice)
mode: position
scale: 1.0
noise: 0.0
