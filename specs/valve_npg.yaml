# D'Claw turns a 3-spoke rigid valve from 0 to 180 deg, trained from scratch with TNPG (paper, Sec. IV-A / VI-A).
defaults:
  - reward: valve       # the paper's valve reward; swap with reward=r1|r2|r3
  - action: position    # position control with a low-level PD; action=velocity|acceleration|torque|torque_rate
  - _self_
  - sim2real: none      # no randomization; sim2real=A|B|C for the transfer study (applied after the spec)

name: valve_npg
seed: 0
backend: sim
description: "D'Claw rotates a rigid valve 0 -> 180 deg, TNPG from scratch"

robot:
  type: dclaw
  control_rate: 10Hz

object:
  type: valve
  initial_angle: [-3deg, 3deg]   # where the station's reset servo leaves the valve; evaluation rollouts differ

goal:
  angle: 180deg

observation:
  terms: [joint_angles, object_angle, goal_distance, last_action]
  noise: 0.0

success:
  signal: object_angle_error     # |d_theta|
  criterion: fraction_below
  threshold: 20deg
  min_fraction: 0.2              # |d_theta| < 20 deg for at least 20% of the trajectory

algorithm:
  name: npg
  policy: {hidden_sizes: [64, 64], init_log_std: -0.5}
  value: {hidden_sizes: [64, 64], epochs: 2, lr: 1.0e-3, batch_size: 64}
  gamma: 0.995
  gae_lambda: 0.97
  step_size: 0.1
  cg_iters: 10
  cg_damping: 1.0e-4
  trajectories_per_iter: 150
  horizon: 40
  iterations: 150

evaluation:
  rollouts: 10
  every: 1
  deterministic: true
  patience: 0
