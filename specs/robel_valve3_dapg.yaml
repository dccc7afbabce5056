# Issue #25's sensitivity check with DAPG: valve_dapg (behaviour cloning on 20 scripted demos, then the augmented
# NPG gradient) on the valve of ROBEL's valve3 dimensions (specs/robel_valve3_npg.yaml, specs/assets/robel_valve3.xml).
defaults:
  - robel_valve3_npg
  - _self_

name: robel_valve3_dapg
description: "D'Claw rotates a valve of ROBEL's valve3 dimensions (MJCF file) 0 -> 180 deg, DAPG with 20 scripted demos"

algorithm:
  name: dapg
  dapg:
    demos: demos/robel_valve3_20.mcap
    bc_epochs: 100
    bc_lr: 1.0e-3
    bc_batch_size: 32
    lambda0: 0.1
    lambda1: 0.95
    weight: paper
