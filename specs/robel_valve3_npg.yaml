# Issue #25's sensitivity check: valve_npg with a valve built to ROBEL's valve3 dimensions (specs/assets/
# robel_valve3.xml: three capsule spokes, radius 2.1 cm, half-length 3.5 cm, centred 3.8 cm from the axis, reaching
# 9.4 cm; hinge damping 0.1) in place of dexspec's built-in valve (thin box fins reaching 11 cm, damping 0.02),
# through the MJCF object path. Everything else is valve_npg's: robot, reward, observation, goal, success, TNPG.
# The valve is mounted where the built-in one sits (spoke axis 4 cm above the floor, spoke 0 between fingers 0 and 1).
defaults:
  - valve_npg
  - _self_

name: robel_valve3_npg
description: "D'Claw rotates a valve of ROBEL's valve3 dimensions (MJCF file, capsule spokes) 0 -> 180 deg, TNPG from scratch"

object:
  type: mjcf
  file: assets/robel_valve3.xml
  joint: hinge                       # the state joint: a hinge, so angles are radians
  pos: [0, 0, 0]                     # the station's centre, below the claw's axis, as the built-in valve
  sites: [marker]
  initial_angle: [-3deg, 3deg]       # valve_npg's
