# The valve task with a deformable foam valve (MuJoCo flex spokes), TNPG from scratch.
defaults:
  - valve_npg
  - _self_

name: foam_valve_npg
description: "D'Claw rotates a foam valve with deformable spokes 0 -> 180 deg, TNPG"

object:
  material: foam
