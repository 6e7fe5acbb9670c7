"""The MuJoCo model of the cell: scene.xml plus one free body per part, its collision pieces, the
fastening welds, the wrist sensor and the fixture.

Parts arrive as sketch2pose Parts in mm or m; the cell works in metres. Each part becomes a body
with a free joint whose frame is the part's mesh file frame, so the joint's qpos is T_world_part
of that frame. MuJoCo moves a mesh's vertices to the mesh's own inertial frame when it compiles
and gives the geom the opposite offset, so the drawn mesh stays where the file's coordinates say
(Cell.world_vertices checks it). The body's mass and inertia come from trimesh (PART_DENSITY),
given explicitly, so the body frame is never moved to the centre of mass.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import trimesh
from scipy.spatial.transform import Rotation

from robot_sim.assets import GRIPPER_BODY, SCENE_XML
from robot_sim.collision import Collision, collision_geometry
from robot_sim.errors import RobotModelError
from robot_sim.fixture import Vise
from sketch2pose.cad.parts import Part, unit_scale
from sketch2pose.drawing.gl import ensure_backend
from sketch2pose.geometry.symmetry import Symmetry

ensure_backend()
import mujoco  # noqa: E402  (MUJOCO_GL must be set first)

PART_DENSITY = 1200.0  # of a plastic part [kg/m^3]
PART_RGBA = (0.85, 0.55, 0.20, 1.0)
PART_CONTYPE, PART_CONAFFINITY = 2, 7  # touch the table (1), other parts (2) and the arm (4)
CONTACT_SOLREF = (0.002, 1.0)  # time constant [s] (2 timesteps of 1 ms), damping ratio [-]
CONTACT_SOLIMP = (0.998, 0.999, 0.001, 0.5, 2.0)  # near-hard contacts: ~10 um at rest under 10 N on 3 g
PART_FRICTION = (0.8, 0.005, 0.0001)  # sliding, torsional, rolling [-]
WELD_SOLREF = (0.004, 1.0)  # fastening welds: time constant [s], damping ratio [-]
WELD_SOLIMP = (0.95, 0.99, 0.001, 0.5, 2.0)
WRIST_SITE = "wrist_ft"


def body_name(part: str) -> str:
    return f"part_{part}"


def geom_name(part: str) -> str:
    """The part's visual mesh geom (no contacts)."""
    return f"part_{part}_geom"


def collision_prefix(part: str) -> str:
    """Names of the part's collision geoms start with this."""
    return f"part_{part}_col"


@dataclass(frozen=True, eq=False)
class CellPart:
    """A part in the cell.

    Attributes:
        name: the part's name.
        mesh: its mesh in its file frame [m].
        units: the units it came in ("mm" or "m").
        to_m: factor from its units to metres.
        mass: [kg].
        collision: its collision pieces [m] (robot_sim.collision).
        symmetry: its rotational symmetry, origin in metres (a pose is judged up to it).
    """

    name: str
    mesh: trimesh.Trimesh
    units: str
    to_m: float
    mass: float
    collision: Collision
    symmetry: Symmetry = field(default_factory=Symmetry)


def quat_wxyz(R: np.ndarray) -> np.ndarray:
    return Rotation.from_matrix(R).as_quat(scalar_first=True)


def pose_matrix(pos: np.ndarray, quat_wxyz: np.ndarray) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = Rotation.from_quat(np.asarray(quat_wxyz, float), scalar_first=True).as_matrix()
    T[:3, 3] = pos
    return T


def metric_part(part: Part, density: float = PART_DENSITY) -> CellPart:
    """The part's mesh in metres (scaled about the file origin) and its mass."""
    s = unit_scale(part.units, "m")
    mesh = part.mesh.copy()
    mesh.apply_scale(s)
    volume = float(mesh.volume) if mesh.is_watertight else 0.0
    if volume <= 0.0:
        volume = float(np.prod(np.maximum(mesh.extents, 1e-4)))
    sym = part.symmetry
    sym_m = Symmetry(sym.kind, sym.axis, tuple(float(v) * s for v in sym.origin), sym.n)
    return CellPart(part.name, mesh, part.units, s, density * volume, collision_geometry(mesh), sym_m)


def _inertia(mesh: trimesh.Trimesh, mass: float) -> tuple[np.ndarray, np.ndarray]:
    """Centre of mass [m] and full inertia (Ixx, Iyy, Izz, Ixy, Ixz, Iyz) about it [kg m^2] in the file frame."""
    if mesh.is_watertight and mesh.volume > 0:
        m = mesh.copy()
        m.density = mass / float(m.volume)
        com, inertia = np.asarray(m.center_mass, float), np.asarray(m.moment_inertia, float)
    else:  # a solid box of the bounding box: for a mesh that is not a closed solid
        com = mesh.bounds.mean(axis=0)
        e = np.maximum(mesh.extents, 1e-4)
        inertia = np.diag(mass / 12.0 * np.array([e[1] ** 2 + e[2] ** 2, e[0] ** 2 + e[2] ** 2, e[0] ** 2 + e[1] ** 2]))
    i = inertia
    return com, np.array([i[0, 0], i[1, 1], i[2, 2], i[0, 1], i[0, 2], i[1, 2]])


def add_collision(spec: mujoco.MjSpec, body, p: CellPart) -> None:
    """The part's collision pieces as geoms of `body` (hull meshes and ring boxes, group 3)."""
    common = dict(
        contype=PART_CONTYPE,
        conaffinity=PART_CONAFFINITY,
        condim=3,
        friction=list(PART_FRICTION),
        solref=list(CONTACT_SOLREF),
        solimp=list(CONTACT_SOLIMP),
        group=3,
        rgba=[0.3, 0.6, 0.9, 1.0],  # group 3: not drawn by default
    )
    prefix = collision_prefix(p.name)
    for i, h in enumerate(p.collision.hulls):
        spec.add_mesh(name=f"{prefix}_hull{i}", uservert=np.asarray(h, float).ravel().tolist())
        body.add_geom(name=f"{prefix}{i}", type=mujoco.mjtGeom.mjGEOM_MESH, meshname=f"{prefix}_hull{i}", mass=0.0, **common)
    k = 0
    for ring in p.collision.rings:
        for c, R in zip(ring.centres, ring.rotations):
            body.add_geom(
                name=f"{prefix}_ring{k}",
                type=mujoco.mjtGeom.mjGEOM_BOX,
                size=ring.half.tolist(),
                pos=np.asarray(c, float).tolist(),
                quat=quat_wxyz(R).tolist(),
                mass=0.0,
                **common,
            )
            k += 1


def build_spec(
    parts: Sequence[CellPart], T_world_start: Mapping[str, np.ndarray], scene_xml: Path = SCENE_XML, fixture: Vise | None = None
) -> mujoco.MjSpec:
    """scene.xml plus, per part, a free body at T_world_start [m] with its visual mesh, its
    collision pieces and an inactive fastening weld to the first part (the base)."""
    scene_xml = Path(scene_xml)
    if not scene_xml.is_file():
        raise RobotModelError(f"scene file not found: {scene_xml}")
    spec = mujoco.MjSpec.from_file(str(scene_xml))
    for p in parts:
        if p.name not in T_world_start:
            raise RobotModelError(f"no start pose for part '{p.name}'")
        T = np.asarray(T_world_start[p.name], float)
        mesh_name = f"part_{p.name}_mesh"
        spec.add_mesh(
            name=mesh_name,
            uservert=np.asarray(p.mesh.vertices, float).ravel().tolist(),
            userface=np.asarray(p.mesh.faces).ravel().tolist(),
        )
        body = spec.worldbody.add_body(name=body_name(p.name), pos=T[:3, 3].tolist(), quat=quat_wxyz(T[:3, :3]).tolist())
        com, full_inertia = _inertia(p.mesh, p.mass)
        body.explicitinertial = True
        body.mass = p.mass
        body.ipos = com.tolist()
        body.fullinertia = full_inertia.tolist()
        body.add_freejoint(name=f"part_{p.name}_free")
        body.add_geom(
            name=geom_name(p.name),
            type=mujoco.mjtGeom.mjGEOM_MESH,
            meshname=mesh_name,
            contype=0,
            conaffinity=0,
            rgba=list(PART_RGBA),
            group=1,
        )
        add_collision(spec, body, p)
        if p is parts[0]:
            continue
        spec.add_equality(
            name=f"fasten_{p.name}",
            type=mujoco.mjtEq.mjEQ_WELD,
            objtype=mujoco.mjtObj.mjOBJ_BODY,
            name1=body_name(parts[0].name),
            name2=body_name(p.name),
            active=False,
            solref=list(WELD_SOLREF),
            solimp=list(WELD_SOLIMP),
        )
    g = spec.body(GRIPPER_BODY)
    if g is None:
        raise RobotModelError(f"{scene_xml} has no body '{GRIPPER_BODY}'")
    g.add_site(name=WRIST_SITE, pos=[0.0, 0.0, 0.0])
    spec.add_sensor(name="wrist_force", type=mujoco.mjtSensor.mjSENS_FORCE, objtype=mujoco.mjtObj.mjOBJ_SITE, objname=WRIST_SITE)
    spec.add_sensor(
        name="wrist_torque", type=mujoco.mjtSensor.mjSENS_TORQUE, objtype=mujoco.mjtObj.mjOBJ_SITE, objname=WRIST_SITE
    )
    if fixture is not None:
        fixture.add_to(spec)
    return spec
