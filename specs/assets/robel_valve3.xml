<!-- A three-spoke valve built to the dimensions of ROBEL's valve3 (google-research/robel-scenes,
     dclaw_stations/assets/valve3.xml), written for dexspec's `object: {type: mjcf}` (specs/robel_valve3_npg.yaml):
     the sensitivity check of issue #25, ROBEL's fat capsule spokes in place of dexspec's built-in thin box fins.
     Our own file, from measured facts only (/work/shared/reference/robel_dclaw_sim_facts.md), no copied XML.

     From ROBEL's valve3:
       - three capsule spokes, radius 0.021 m, half-length 0.035 m, centred 0.038 m from the hinge axis (the
         capsule segment runs 0.003 -> 0.073 m, the rounded end reaches 0.094 m), 120 deg apart, horizontal;
       - a hub cylinder, radius 0.02 m, half-height 0.0275 m;
       - hinge damping 0.1 N m s/rad;
       - mass: left to MuJoCo's default density (1000 kg/m^3) over these geoms, which gives 0.48 kg, the mass ROBEL's
         valve body gets from its mesh.
     From dexspec's built-in valve (dexspec's valve station, so everything but the valve's shape stays equal):
       - the spokes' axis 0.04 m above the floor, the built-in fins' centre height: the capsules span 0.019 -> 0.061 m,
         the fins 0.02 -> 0.06 m, so the D'Claw's tips meet them as they meet the fins (ROBEL's own station puts the
         spoke axis 4 mm below its straight fingertips; dexspec's claw hangs lower, tips 0.03 m above the floor);
       - spoke 0 at azimuth 60 deg, between the first two fingers (a reset starts free of contact), counter-clockwise
         positive angles seen from above;
       - the hinge's frictionloss 0.004 N m and armature 5e-4 kg m^2 (ROBEL's hinge has none given here); unlimited,
         as the built-in (ROBEL limits it to +-6.28 rad, which a 0 -> 180 deg turn never reaches);
       - contact: condim 3, friction 0.9 0.01 0.0005; the hub and post do not collide;
       - colours: spoke 0 red, the others blue, a red marker site on the hub's top.
     The frame's origin is the hinge axis on the floor, mounted at the station's centre below the claw's axis. -->
<mujoco model="robel_valve3">
  <compiler angle="radian"/>
  <worldbody>
    <geom name="post" type="cylinder" size="0.03 0.008" pos="0 0 0.008" rgba="0.35 0.35 0.35 1"
          contype="0" conaffinity="0"/>
    <body name="rotor" pos="0 0 0.04">
      <joint name="hinge" type="hinge" axis="0 0 1" limited="false"
             damping="0.1" frictionloss="0.004" armature="0.0005"/>
      <geom name="hub" type="cylinder" size="0.02 0.0275" rgba="0.8 0.8 0.8 1" contype="0" conaffinity="0"/>
      <!-- spoke k at azimuth 60 + 120 k deg: fromto = (0.003, 0.073) m along it, at the rotor's height -->
      <geom name="spoke0" type="capsule" size="0.021" condim="3" friction="0.9 0.01 0.0005"
            fromto="0.0015 0.002598 0  0.0365 0.063220 0" rgba="0.9 0.2 0.2 1"/>
      <geom name="spoke1" type="capsule" size="0.021" condim="3" friction="0.9 0.01 0.0005"
            fromto="-0.003 0 0  -0.073 0 0" rgba="0.1 0.5 0.9 1"/>
      <geom name="spoke2" type="capsule" size="0.021" condim="3" friction="0.9 0.01 0.0005"
            fromto="0.0015 -0.002598 0  0.0365 -0.063220 0" rgba="0.1 0.5 0.9 1"/>
      <site name="marker" pos="0.02 0 0.0275" size="0.005" rgba="1 0 0 1"/>
    </body>
  </worldbody>
</mujoco>
