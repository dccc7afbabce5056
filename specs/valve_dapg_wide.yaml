# DAPG with 20 demos whose initial valve angles are drawn from [-45, 45] deg; training starts from one angle
# drawn from the same range (paper, "wider range of initial configurations").
defaults:
  - valve_dapg
  - _self_

name: valve_dapg_wide
description: "DAPG on the valve with demos from initial angles in [-45, 45] deg"

object:
  initial_angle: [-45deg, 45deg]

algorithm:
  dapg:
    demos: demos/valve_wide_20.mcap
