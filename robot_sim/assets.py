"""Where the robot files live, and the few numbers other modules read from them."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from functools import cache
from pathlib import Path

import numpy as np

from robot_sim.errors import RobotModelError

ROBOTS_DIR = Path(__file__).resolve().parent.parent / "assets" / "robots"
UR5E_DIR = ROBOTS_DIR / "ur5e"
ARM_XML = UR5E_DIR / "ur5e.xml"  # the arm + gripper alone: Pinocchio reads this file
SCENE_XML = UR5E_DIR / "scene.xml"  # includes ARM_XML, adds the table, lights and cameras

ARM_JOINTS = (
    "shoulder_pan_joint",
    "shoulder_lift_joint",
    "elbow_joint",
    "wrist_1_joint",
    "wrist_2_joint",
    "wrist_3_joint",
)
ARM_ACTUATORS = ("shoulder_pan", "shoulder_lift", "elbow", "wrist_1", "wrist_2", "wrist_3")
FINGER_JOINTS = ("left_finger_joint", "right_finger_joint")
FINGER_ACTUATORS = ("left_finger", "right_finger")
TCP_SITE = "tcp"
GRIPPER_BODY = "gripper"
ARM_ROOT_BODY = "shoulder_link"  # every moving arm body is in this subtree (the base is static)
FINGER_OPENING_MAX = 0.1  # distance between the finger pads fully open [m]
TCP_TO_FINGERTIP = 0.006  # the tcp sits this far above the fingertips, mid-pad [m]
PAD_HALF_HEIGHT = 0.006  # half the pad height along the tool axis [m]
FINGER_THICKNESS = 0.012  # along the closing axis [m]
FINGER_HALF_WIDTH = 0.011  # half the finger's size across the closing axis [m]
PALM_ABOVE_TCP = 0.054  # height of the palm's underside above the tcp (tool pointing down) [m]
PALM_HALF = (0.03, 0.068)  # palm half sizes across / along the closing axis [m]
# (tests/robot_sim/test_arm.py checks these against ur5e.xml)


def _require(path: Path) -> Path:
    if not path.is_file():
        raise RobotModelError(f"robot file not found: {path} (expected the bundled assets/robots/ur5e files)")
    return path


@cache
def home_q(scene_xml: Path = SCENE_XML) -> np.ndarray:
    """The arm joints [rad] of the scene's `home` keyframe (the six arm joints, in ARM_JOINTS order)."""
    root = ET.parse(_require(scene_xml)).getroot()
    for key in root.iter("key"):
        if key.get("name") == "home":
            q = np.array(key.get("qpos", "").split(), float)
            if len(q) < len(ARM_JOINTS):
                raise RobotModelError(f"keyframe 'home' of {scene_xml} has {len(q)} qpos values, expected >= {len(ARM_JOINTS)}")
            q = q[: len(ARM_JOINTS)]
            q.setflags(write=False)
            return q
    raise RobotModelError(f"{scene_xml} has no keyframe named 'home'")
