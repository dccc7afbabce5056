"""dexspec: dexterous-manipulation RL experiments as validated YAML specs."""

import os as _os

# Headless machines: render through EGL rather than letting dm_control try (and warn about) an X11 window.
if "MUJOCO_GL" not in _os.environ and not _os.environ.get("DISPLAY"):
    _os.environ["MUJOCO_GL"] = "egl"

__version__ = "0.1.0"
