"""The Dynamixel driver of a D'Claw: what runs against a robot (or an emulator on the same port).

Modules: ``bus`` + ``sdk`` (the ``dynamixel_sdk`` driver, the only code that touches the port), ``identify`` (who
is on the bus), ``safety`` + ``reset`` + ``signals`` (limits, current limiting, watchdog, scripted reset, torque off
on SIGTERM), ``timing`` (fixed-rate loop, jitter), ``connect`` (spec -> port; the one place that opens an emulator),
``task`` (the VectorTask), ``preflight`` (``dexspec validate --hardware``, robot-time estimate), ``record``
(kinesthetic demos). The driver imports the emulator (`dexspec.hardware.emulator`) only in `connect.start_port`.
"""
