# Box flipping accelerated with DAPG on 20 scripted demos.
defaults:
  - box_npg
  - _self_

name: box_dapg
description: "D'Claw flips a box 0 -> 180 deg, DAPG with 20 scripted demos"

algorithm:
  name: dapg
  dapg:
    demos: demos/box_20.mcap
    bc_epochs: 300
    bc_lr: 1.0e-3
    bc_batch_size: 32
    lambda0: 0.1
    lambda1: 0.95
    weight: paper
    bc_log_std: init     # the box demos move one finger only: keep the initial exploration on every joint
