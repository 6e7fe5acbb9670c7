"""robot_sim: a 6-DOF arm in MuJoCo, Pinocchio IK and the execution of solved assemblies.

from robot_sim import assemble
report = assemble(assembly.parts, assembly.assembled, video_path="out/assembly.mp4")
print(report.summary())
"""

from sketch2pose.drawing.gl import ensure_backend

ensure_backend()

from robot_sim.arm import Cell, CellPart, build_spec, metric_part  # noqa: E402
from robot_sim.assets import ARM_XML, SCENE_XML, home_q  # noqa: E402
from robot_sim.errors import GraspError, PlanningError, RobotError, RobotModelError  # noqa: E402
from robot_sim.executor import ExecutorConfig, assemble  # noqa: E402
from robot_sim.kinematics import ArmKinematics, IKConfig, IKResult  # noqa: E402
from robot_sim.layout import ASSEMBLY_SPOT, AssemblyFrame, choose_assembly_frame, start_poses  # noqa: E402
from robot_sim.planner import (  # noqa: E402
    Grasp,
    PlannerConfig,
    Segment,
    Trajectory,
    Waypoint,
    pick_waypoints,
    place_waypoints,
    plan_grasp,
    plan_trajectory,
)
from robot_sim.reports import Contact, ExecutionReport, PartReport  # noqa: E402

__all__ = [
    "ARM_XML",
    "ASSEMBLY_SPOT",
    "SCENE_XML",
    "ArmKinematics",
    "AssemblyFrame",
    "Cell",
    "CellPart",
    "Contact",
    "ExecutionReport",
    "ExecutorConfig",
    "Grasp",
    "GraspError",
    "IKConfig",
    "IKResult",
    "PartReport",
    "PlannerConfig",
    "PlanningError",
    "RobotError",
    "RobotModelError",
    "Segment",
    "Trajectory",
    "Waypoint",
    "assemble",
    "build_spec",
    "choose_assembly_frame",
    "home_q",
    "metric_part",
    "pick_waypoints",
    "place_waypoints",
    "plan_grasp",
    "plan_trajectory",
    "start_poses",
]
