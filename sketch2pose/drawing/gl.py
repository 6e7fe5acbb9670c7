"""The off-screen OpenGL backend: MUJOCO_GL must be set before mujoco is imported."""

from __future__ import annotations

import os
import sys

from sketch2pose.errors import Sketch2PoseError, choices_message

BACKENDS = ("osmesa", "egl", "glfw")


def ensure_backend() -> str:
    """Pick MUJOCO_GL (default osmesa) before mujoco is first imported; return it."""
    if "MUJOCO_GL" not in os.environ and "mujoco" in sys.modules:
        raise Sketch2PoseError(
            "mujoco was imported before sketch2pose without MUJOCO_GL set, so it chose an on-screen "
            "backend; set MUJOCO_GL=osmesa (CPU) or MUJOCO_GL=egl (GPU), or import sketch2pose first"
        )
    backend = os.environ.setdefault("MUJOCO_GL", "osmesa")
    if backend not in BACKENDS:
        raise Sketch2PoseError(choices_message("MUJOCO_GL backend", backend, BACKENDS))
    if backend == "osmesa":
        os.environ.setdefault("PYOPENGL_PLATFORM", "osmesa")
    elif backend == "egl":
        os.environ.setdefault("PYOPENGL_PLATFORM", "egl")
    return backend


def make_context(width: int, height: int):
    """An off-screen GL context of at least width x height, made current."""
    backend = ensure_backend()
    import mujoco

    try:
        ctx = mujoco.GLContext(width, height)
        ctx.make_current()
    except Exception as exc:
        hint = {
            "osmesa": "install OSMesa (apt-get install libosmesa6)",
            "egl": "a GPU with EGL drivers is needed",
            "glfw": "a display is needed",
        }[backend]
        raise Sketch2PoseError(f"could not create an off-screen OpenGL context with MUJOCO_GL={backend}: {exc}; {hint}") from None
    return ctx
