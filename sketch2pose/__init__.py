"""sketch2pose: read the ISO line drawings of an assembly manual into part poses."""

from sketch2pose.drawing.gl import ensure_backend

ensure_backend()

import gymnasium as _gym  # noqa: E402

from sketch2pose.cad.library import Assembly, list_assemblies, load_assembly  # noqa: E402
from sketch2pose.cad.parts import Part, load_part, make_part  # noqa: E402
from sketch2pose.drawing.distance import chamfer_distance, line_iou, skeleton_chamfer, thesis_distance  # noqa: E402
from sketch2pose.drawing.render import Drawing, LineRenderer, LineStyle  # noqa: E402
from sketch2pose.drawing.scene import Scene  # noqa: E402
from sketch2pose.drawing.sketch import Sketch, load_sketch  # noqa: E402
from sketch2pose.errors import (  # noqa: E402
    CameraError,
    MeshError,
    ProblemError,
    Sketch2PoseError,
    SketchError,
    UnitsError,
)
from sketch2pose.geometry.camera import CameraSpec  # noqa: E402
from sketch2pose.geometry.poses import pose_errors, pose_from_euler  # noqa: E402
from sketch2pose.geometry.symmetry import Symmetry  # noqa: E402
from sketch2pose.problem import Problem, load_problem  # noqa: E402

for _id, _kwargs in (
    ("sketch2pose/MatchSketch-v0", {}),
    ("sketch2pose/MatchSketchDiscrete-v0", {"action_type": "discrete"}),
):
    if _id not in _gym.registry:
        _gym.register(_id, entry_point="sketch2pose.envs.match_sketch:MatchSketchEnv", kwargs=_kwargs)

__version__ = "0.1.0"
__all__ = [
    "Assembly",
    "CameraError",
    "CameraSpec",
    "Drawing",
    "LineRenderer",
    "LineStyle",
    "MeshError",
    "Part",
    "Problem",
    "ProblemError",
    "Scene",
    "Sketch",
    "Sketch2PoseError",
    "SketchError",
    "Symmetry",
    "UnitsError",
    "chamfer_distance",
    "line_iou",
    "list_assemblies",
    "load_assembly",
    "load_part",
    "load_problem",
    "load_sketch",
    "make_part",
    "pose_errors",
    "pose_from_euler",
    "skeleton_chamfer",
    "thesis_distance",
]
