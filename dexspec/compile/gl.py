"""Which OpenGL backend MuJoCo and dm_control use, chosen before either is imported.

dm_control picks a rendering backend when it is first imported, rendering or not. On a headless Linux machine its
first choice (GLFW) cannot open a window, prints a warning and falls back to EGL, the backend that works there. So
on headless Linux (no ``DISPLAY`` or ``WAYLAND_DISPLAY``) dexspec sets ``MUJOCO_GL=egl`` directly, unless the user
set one. Elsewhere (macOS and Windows, where EGL does not exist, or a desktop with a display) nothing is set and
MuJoCo's default stays.
"""

from __future__ import annotations

import os
import sys


def choose_gl_backend() -> None:
    display = os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
    if sys.platform.startswith("linux") and not display:
        os.environ.setdefault("MUJOCO_GL", "egl")
