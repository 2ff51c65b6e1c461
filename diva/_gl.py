"""Pick a headless OpenGL backend before dm_control is imported (it reads MUJOCO_GL once)."""

import ctypes.util
import os

# With no setting dm_control tries GLFW first, which warns on a machine without a display.
# EGL renders headless; where libEGL is missing, rendering is disabled rather than failing
# at import time.
os.environ.setdefault("MUJOCO_GL", "egl" if ctypes.util.find_library("EGL") else "disable")
