# The same valve task and algorithm with the 16-DoF Allegro hand (paper, "different hardware").
defaults:
  - valve_npg
  - _self_

name: allegro_valve_npg
description: "Allegro hand rotates a rigid valve 0 -> 180 deg, TNPG with the D'Claw's hyperparameters"

robot:
  type: allegro
