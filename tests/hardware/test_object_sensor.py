"""An MJCF object on hardware: its state joint's declared sensor servo (``object.sensors``) is the one the bus reads,
resets and pings, a slide's reading scaled to metres; a spec whose object state nothing measures is refused."""

from __future__ import annotations

from hardware.hardware_helpers import hw_spec

SENSOR = "+object.sensors={slide:{dynamixel_id:60,metres_per_rad:1cm}}"


def test_the_slides_sensor_servo_resets_and_reads_it_in_metres():
    from dexspec.hardware import build_hardware_task

    task = build_hardware_task(hw_spec(SENSOR, name="slider_npg.yaml", port="emulator://mujoco?lockstep=1"))
    emu = task.emulator
    assert emu is not None  # an emulator:// port
    try:
        assert 60 in emu.servos and 50 not in emu.servos  # the declared sensor, not hardware.object_motor_id
        with emu._lock:
            emu.plant.set_object_angle(0.03)  # where the last episode left the bar, metres
        obs = task.reset(seed=0, init_angle=0.004)
        at = task.observation_names.index("theta")
        assert abs(obs[0, at] - 0.004) < 0.002  # back at the requested start, read in metres
        assert abs(obs[0, at] - emu.object_angle()) < 1e-4  # the servo's ticks scaled by metres_per_rad
        assert not emu.torque_enabled()[60]  # disengaged for the episode
    finally:
        task.close()


def test_preflight_pings_the_declared_sensor():
    from dexspec.hardware import run_preflight

    spec = hw_spec(SENSOR, name="slider_npg.yaml", port="emulator://first_order?lockstep=1&missing=60")
    problems = run_preflight(spec)
    assert any("object servo id 60" in p for p in problems), problems
