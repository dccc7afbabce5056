# The valve task of valve_npg, accelerated with DAPG: behaviour cloning on 20 demos, then the augmented NPG
# gradient with demo weight lambda0 * lambda1^k * max A (paper, Sec. V-B).
defaults:
  - valve_npg
  - _self_

name: valve_dapg
description: "D'Claw rotates a rigid valve 0 -> 180 deg, DAPG with 20 scripted demos"

algorithm:
  name: dapg
  dapg:
    demos: demos/valve_20.mcap
    bc_epochs: 100
    bc_lr: 1.0e-3
    bc_batch_size: 32
    lambda0: 0.1
    lambda1: 0.95
    weight: paper
