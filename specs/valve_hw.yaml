# The valve task of valve_npg on the real D'Claw (Dynamixel X-series, Protocol 2.0). Check the bus first with
#   dexspec validate --hardware specs/valve_hw.yaml
# and try the whole stack without a robot against the bus emulator:
#   dexspec run specs/valve_hw.yaml hardware.port=emulator://mujoco
defaults:
  - valve_npg
  - _self_

name: valve_hw
backend: hardware
description: "D'Claw rotates the valve station 0 -> 180 deg on hardware, TNPG from scratch"

hardware:
  port: /dev/ttyUSB0
  baud: 1000000
  motor_ids: [10, 11, 12, 20, 21, 22, 30, 31, 32]   # finger servos, base -> tip, fingers 1-3
  object_motor_id: 50                               # the valve's sensing-and-reset servo
  safety:
    max_velocity: 2.094        # rad/s per joint (servo Profile Velocity): the D'Claw profile's 2pi/3, as in sim
    max_current_ma: 1200
    max_temperature_c: 70
    watchdog_timeout: 200ms    # torque off when the bus stops answering this long
    reset_tolerance: 6deg
    reset_retries: 3

evaluation:
  confirm_rollouts: 40         # robot time is precious: 40 fresh rollouts confirm "trained" (35 is the least that can
                               # reach the 0.9 Wilson lower bound; 40/40 gives 0.912, 39/40 does not confirm)
