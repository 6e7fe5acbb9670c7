"""sketch2pose: read the ISO line drawings of an assembly manual into part poses.

The public names below load on first use, so that `import sketch2pose` (and the command line's
--help) stays fast; `import sketch2pose.envs` registers the gymnasium environments
"sketch2pose/MatchSketch-v0" and "sketch2pose/MatchSketchDiscrete-v0" (or use
`gym.make("sketch2pose.envs:sketch2pose/MatchSketch-v0")`).
"""

from importlib import import_module
from typing import Any

from sketch2pose.drawing.gl import ensure_backend

ensure_backend()  # MUJOCO_GL must be set before anything imports mujoco

__version__ = "0.1.0"
_PUBLIC = {
    "Assembly": "sketch2pose.cad.library",
    "list_assemblies": "sketch2pose.cad.library",
    "load_assembly": "sketch2pose.cad.library",
    "Part": "sketch2pose.cad.parts",
    "load_part": "sketch2pose.cad.parts",
    "make_part": "sketch2pose.cad.parts",
    "chamfer_distance": "sketch2pose.drawing.distance",
    "line_iou": "sketch2pose.drawing.distance",
    "skeleton_chamfer": "sketch2pose.drawing.distance",
    "thesis_distance": "sketch2pose.drawing.distance",
    "Drawing": "sketch2pose.drawing.render",
    "LineRenderer": "sketch2pose.drawing.render",
    "LineStyle": "sketch2pose.drawing.render",
    "Scene": "sketch2pose.drawing.scene",
    "Sketch": "sketch2pose.drawing.sketch",
    "load_sketch": "sketch2pose.drawing.sketch",
    "CameraError": "sketch2pose.errors",
    "MeshError": "sketch2pose.errors",
    "ProblemError": "sketch2pose.errors",
    "Sketch2PoseError": "sketch2pose.errors",
    "SketchError": "sketch2pose.errors",
    "UnitsError": "sketch2pose.errors",
    "CameraSpec": "sketch2pose.geometry.camera",
    "pose_errors": "sketch2pose.geometry.poses",
    "pose_from_euler": "sketch2pose.geometry.poses",
    "Symmetry": "sketch2pose.geometry.symmetry",
    "Problem": "sketch2pose.problem",
    "load_problem": "sketch2pose.problem",
    "SolverConfig": "sketch2pose.solver.config",
    "solve": "sketch2pose.solver.solve",
}
__all__ = sorted(_PUBLIC)


def __getattr__(name: str) -> Any:
    if name in _PUBLIC:
        value = getattr(import_module(_PUBLIC[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'sketch2pose' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted([*globals(), *__all__])
