# D'Claw flips a box that spins freely about its long axis from 0 to 180 deg, TNPG from scratch.
defaults:
  - valve_npg
  - _self_

name: box_npg
description: "D'Claw flips a box about its long axis 0 -> 180 deg, TNPG"

object:
  type: box
  initial_angle: [-3deg, 3deg]   # the reset servo's tolerance: no two evaluation rollouts start alike
