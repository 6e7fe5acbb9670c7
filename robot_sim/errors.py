"""One exception family for robot_sim; every message says what was wrong and what is expected."""

from __future__ import annotations

from sketch2pose.errors import Sketch2PoseError


class RobotError(Sketch2PoseError):
    """Base class of every error robot_sim raises (a ValueError, like all of sketch2pose's)."""


class RobotModelError(RobotError):
    """A robot or scene file is missing, unreadable or lacks a named joint, site, body or camera."""


class GraspError(RobotError):
    """No grasp fits a part: too wide for the gripper, or no horizontal closing direction."""


class PlanningError(RobotError):
    """A waypoint of a part has no inverse-kinematics solution, or a path jumps between IK branches.

    Attributes:
        part: the part being planned.
        waypoint: the waypoint (or segment) that failed.
        reason: why, in words.
    """

    def __init__(self, part: str, waypoint: str, reason: str) -> None:
        self.part = part
        self.waypoint = waypoint
        self.reason = reason
        super().__init__(f"part '{part}', waypoint '{waypoint}': {reason}")
