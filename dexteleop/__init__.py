"""dexteleop: force-aware bimanual dexterous teleoperation (DexTeleop-0) for LeRobot."""

import os

# MuJoCo picks its OpenGL backend when first imported; EGL renders headless on the CPU.
# A user's explicit choice (e.g. glfw for an on-screen viewer) is kept.
os.environ.setdefault("MUJOCO_GL", "egl")

__version__ = "0.1.0"
