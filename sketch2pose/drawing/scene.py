"""A MuJoCo scene of parts at poses, seen by the orthographic camera; depth and segmentation.

MuJoCo re-centres mesh vertices on their centroid and shifts the geom to compensate, so a
body placed at T_world_part draws the mesh exactly where its file coordinates say. The scene is
built in scaled units (one view height = 1 MuJoCo unit) because orthographic views wider than
about 180 units misbehave; poses and depths going in and out are in the parts' own units.
"""

from __future__ import annotations

import atexit
import contextlib
import ctypes
import functools
import weakref
from collections.abc import Mapping, Sequence
from dataclasses import replace

import numpy as np

from sketch2pose.cad.parts import Part
from sketch2pose.drawing.gl import ensure_backend, make_context
from sketch2pose.errors import CameraError, MeshError, ProblemError, UnitsError, choices_message
from sketch2pose.geometry.camera import CameraSpec
from sketch2pose.geometry.poses import as_pose

ensure_backend()
import mujoco  # noqa: E402  (MUJOCO_GL must be set first)

_OPEN_SCENES: weakref.WeakSet = weakref.WeakSet()


@functools.cache
def _malloc_trim():
    """glibc's malloc_trim, or None off glibc."""
    try:
        return ctypes.CDLL("libc.so.6").malloc_trim
    except (OSError, AttributeError):
        return None


def release_freed_memory() -> None:
    """Hand memory freed on the C heap back to the OS (glibc only; elsewhere a no-op).

    A closed scene frees its compiled model, MjvScene and GL buffers, but glibc keeps the freed
    pages, fragmented, in its arenas: an environment that keeps closing and re-creating scenes
    grew 543 -> 616 MB over 40k steps (30 procedural tasks, 24 scenes open, 2000 episodes), and
    519 -> 521 MB with this trim in `Scene.close` (/proc/self/statm).
    """
    trim = _malloc_trim()
    if trim is not None:
        trim(0)


@atexit.register
def _close_open_scenes() -> None:
    # GL contexts must go before the interpreter tears down the GL bindings, or their
    # finalisers print errors at exit.
    for scene in list(_OPEN_SCENES):
        with contextlib.suppress(Exception):
            scene.close()


_CAMERA_DISTANCE = 50.0  # camera offset from the view centre along view_dir [view heights]
_ZFAR = 100.0  # far clipping distance [view heights]
_ZNEAR = 0.01


def _quat_wxyz(R: np.ndarray) -> np.ndarray:
    q = np.empty(4)
    mujoco.mju_mat2Quat(q, np.ascontiguousarray(R, float).ravel())
    return q


RENDER_MAX_FACES = 50_000  # triangles of a part's depth-buffer mesh (software GL renders ~7 M/s here)


def build_spec(parts: Sequence[Part], camera: CameraSpec, scale: float) -> mujoco.MjSpec:
    """The MjSpec: one mocap body per part holding its drawing mesh, plus the named camera."""
    spec = mujoco.MjSpec()
    spec.modelname = "sketch2pose_scene"
    w, h = camera.image_size
    spec.visual.global_.offwidth = max(int(w), 64)
    spec.visual.global_.offheight = max(int(h), 64)
    spec.visual.quality.shadowsize = 0
    # One depth sample a pixel: multisampling quadruples software GL's fill and resolve cost, and
    # visibility reads depth at pixel centres only.
    spec.visual.quality.offsamples = 0
    spec.visual.map.znear = _ZNEAR
    spec.visual.map.zfar = _ZFAR
    spec.stat.extent = 1.0
    spec.compiler.inertiafromgeom = mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_FALSE
    for i, part in enumerate(parts):
        # The surfaces only decide which line samples are hidden (within a pixel's tolerance), so a
        # vendor mesh is rendered decimated: its lines still come from the full mesh.
        mesh = part.physics_mesh(RENDER_MAX_FACES)
        v = np.asarray(mesh.vertices, float) * scale
        spec.add_mesh(name=f"mesh{i}", uservert=v.ravel().tolist(), userface=np.asarray(mesh.faces).ravel().tolist())
        body = spec.worldbody.add_body(name=f"part{i}", mocap=True, mass=1.0, inertia=[1.0, 1.0, 1.0])
        body.add_geom(
            name=f"geom{i}",
            type=mujoco.mjtGeom.mjGEOM_MESH,
            meshname=f"mesh{i}",
            contype=0,
            conaffinity=0,
            group=0,
            rgba=[0.8, 0.8, 0.8, 1.0],
        )
    axes = camera.axes  # rows: right, up, view_dir == the camera frame's x, y, z in world
    centre = np.asarray(camera.center_world) * scale
    spec.worldbody.add_camera(
        name="iso",
        pos=(centre + axes[2] * _CAMERA_DISTANCE).tolist(),
        quat=_quat_wxyz(axes.T).tolist(),
        proj=mujoco.mjtProjection.mjPROJ_ORTHOGRAPHIC,
        fovy=float(h * camera.units_per_px * scale),
    )
    return spec


class Scene:
    """Parts at poses in MuJoCo, drawn by the camera of a CameraSpec.

    Use as a context manager or call close(): the GL context is freed there.
    """

    def __init__(self, parts: Sequence[Part], camera: CameraSpec, units: str | None = None) -> None:
        if not parts:
            raise ProblemError("a scene needs at least one part")
        units = units or parts[0].units
        mixed = sorted({p.units for p in parts} - {units})
        if mixed:
            raise UnitsError(f"parts in {mixed} cannot share a scene in '{units}': convert them with Part.in_units")
        names = [p.name for p in parts]
        if len(set(names)) != len(names):
            raise ProblemError(f"part names must be unique, got {names}")
        self.parts = list(parts)
        self.units = units
        self.camera = camera
        self.scale = 1.0 / camera.view_size[1]
        self.index = {p.name: i for i, p in enumerate(parts)}
        try:
            self.model = build_spec(parts, camera, self.scale).compile()
        except ValueError as exc:  # MuJoCo's compiler: e.g. "mesh volume is too small" for a speck of a part
            detail = " ".join(str(exc).split())
            named = [p.name for i, p in enumerate(parts) if f"mesh{i}" in detail.split()]
            which = f"part '{named[0]}'" if named else "a part"
            raise MeshError(f"MuJoCo cannot compile {which}: {detail[:200]}; expected a closed solid of plausible size") from None
        self.data = mujoco.MjData(self.model)
        self.model_axes = camera.axes  # the camera frame the model holds (rows: right, up, view_dir)
        self._poses = {p.name: np.eye(4) for p in parts}
        self._visible = np.ones(len(parts), bool)
        self._gl = None
        self._cam = mujoco.MjvCamera()
        self._cam.type = mujoco.mjtCamera.mjCAMERA_FIXED
        self._cam.fixedcamid = self.model.camera("iso").id
        self._opt = mujoco.MjvOption()
        self._width, self._height = camera.image_size
        self._viewport = mujoco.MjrRect(0, 0, self._width, self._height)
        self._depth_raw = np.empty((self._height, self._width), np.float32)
        self._rgb_raw = np.empty((self._height, self._width, 3), np.uint8)
        extent = self.model.stat.extent
        self._znear = self.model.vis.map.znear * extent
        self._zfar = self.model.vis.map.zfar * extent
        mujoco.mj_kinematics(self.model, self.data)

    # -- context ------------------------------------------------------------------------------
    def _ensure_gl(self) -> None:
        if self._gl is not None:
            self._gl[0].make_current()
            return
        ctx = make_context(self._width, self._height)
        mjr = mujoco.MjrContext(self.model, mujoco.mjtFontScale.mjFONTSCALE_50)
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, mjr)
        scn = mujoco.MjvScene(self.model, maxgeom=max(16, 2 * len(self.parts)))
        for flag in ("mjRND_SHADOW", "mjRND_REFLECTION", "mjRND_SKYBOX", "mjRND_FOG", "mjRND_HAZE"):
            scn.flags[getattr(mujoco.mjtRndFlag, flag)] = 0
        self._gl = (ctx, mjr, scn)
        _OPEN_SCENES.add(self)

    def close(self) -> None:
        """Free the GL context (safe to call twice)."""
        if self._gl is not None:
            ctx, mjr, _ = self._gl
            ctx.make_current()
            mjr.free()
            ctx.free()
            self._gl = None
            release_freed_memory()

    def __enter__(self) -> Scene:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __del__(self) -> None:
        if getattr(self, "_gl", None) is None:  # closed (atexit closes every open scene)
            return
        # Not contextlib.suppress: at interpreter shutdown module globals may already be None.
        try:  # noqa: SIM105
            self.close()
        except Exception:  # the GL library may be gone
            pass

    # -- poses --------------------------------------------------------------------------------
    def _id(self, name: str) -> int:
        if name not in self.index:
            raise ProblemError(choices_message("part", name, self.index))
        return self.index[name]

    def set_pose(self, name: str, T_world_part: np.ndarray) -> None:
        """Place a part: world = R @ p_file + t [scene units]."""
        i = self._id(name)
        T = as_pose(T_world_part, f"pose of part '{name}'")
        self._poses[name] = T.copy()
        self.data.mocap_pos[i] = T[:3, 3] * self.scale
        self.data.mocap_quat[i] = _quat_wxyz(T[:3, :3])

    def set_poses(self, poses: Mapping[str, np.ndarray]) -> None:
        for name, T in poses.items():
            self.set_pose(name, T)

    def pose(self, name: str) -> np.ndarray:
        return self._poses[name].copy()

    @property
    def poses(self) -> dict[str, np.ndarray]:
        return {k: v.copy() for k, v in self._poses.items()}

    def set_camera_center(self, center_world: np.ndarray) -> None:
        """Move the view box (same size and direction) to a new centre [units]."""
        c = np.asarray(center_world, float)
        if c.shape != (3,) or not np.isfinite(c).all():
            raise CameraError(f"camera centre must be 3 finite numbers, got {center_world!r}")
        self.camera = replace(self.camera, center_world=tuple(float(x) for x in c))
        cam = self.model.camera("iso").id
        self.model.cam_pos[cam] = c * self.scale + self.camera.axes[2] * _CAMERA_DISTANCE

    def set_camera(self, camera: CameraSpec) -> None:
        """Use another view box of the same view direction and image size (scale, centre and
        the screen axes' roll about view_dir change)."""
        same = np.allclose(camera.view_dir, self.camera.view_dir) and tuple(camera.image_size) == tuple(self.camera.image_size)
        if not same:
            raise CameraError("set_camera keeps the view direction and image size; build a new Scene for others")
        self.camera = camera
        cam = self.model.camera("iso").id
        if not np.allclose(camera.axes, self.model_axes):
            # A rolled camera (a scanned page turned a little): the camera frame turns about view_dir.
            self.model.cam_quat[cam] = _quat_wxyz(camera.axes.T)
            self.model_axes = camera.axes
        self.model.cam_fovy[cam] = camera.image_size[1] * camera.units_per_px * self.scale
        self.set_camera_center(camera.center_world)

    def set_visible(self, names: Sequence[str] | None) -> None:
        """Draw only the named parts (None: all)."""
        self._visible[:] = names is None
        for name in names or ():
            self._visible[self._id(name)] = True
        self.model.geom_rgba[:, 3] = self._visible.astype(float)

    @property
    def visible_parts(self) -> list[str]:
        return [p.name for p, v in zip(self.parts, self._visible) if v]

    # -- rendering ----------------------------------------------------------------------------
    def _render(self, segmentation: bool) -> None:
        self._ensure_gl()
        _, mjr, scn = self._gl
        mujoco.mj_kinematics(self.model, self.data)
        mujoco.mj_camlight(self.model, self.data)  # camera poses are not part of mj_kinematics
        mujoco.mjv_updateScene(self.model, self.data, self._opt, None, self._cam, mujoco.mjtCatBit.mjCAT_ALL, scn)
        scn.flags[mujoco.mjtRndFlag.mjRND_SEGMENT] = int(segmentation)
        scn.flags[mujoco.mjtRndFlag.mjRND_IDCOLOR] = int(segmentation)
        mujoco.mjr_render(self._viewport, scn, mjr)

    def _read_rect(self, box: tuple[int, int, int, int] | None) -> tuple[mujoco.MjrRect, slice, slice]:
        """The GL rectangle of an image box (col0, row0, col1, row1; row 0 at the top) clipped to
        the image, and the image rows and columns it fills."""
        if box is None:
            return self._viewport, slice(0, self._height), slice(0, self._width)
        c0, r0 = max(int(box[0]), 0), max(int(box[1]), 0)
        c1, r1 = min(int(box[2]), self._width), min(int(box[3]), self._height)
        c1, r1 = max(c1, c0), max(r1, r0)
        return mujoco.MjrRect(c0, self._height - r1, c1 - c0, r1 - r0), slice(r0, r1), slice(c0, c1)

    def render_depth(self, box: tuple[int, int, int, int] | None = None) -> np.ndarray:
        """(H, W) depth of the nearest surface, view_dir . (P - center_world) [scene units];
        -inf where no part is drawn. Row 0 is the top of the image.

        box: read back only this image box (col0, row0, col1, row1 [px]; -inf outside): the
        caller's promise that nothing drawn lies outside it. Software GL spends most of a
        drawing's time in the read-back, which scales with the area read.
        """
        self._render(segmentation=False)
        _, mjr, _ = self._gl
        rect, rows, cols = self._read_rect(box)
        depth = np.full((self._height, self._width), -np.inf)
        if rect.width == 0 or rect.height == 0:
            return depth
        raw_buf = np.empty((rect.height, rect.width), np.float32) if box is not None else self._depth_raw
        mujoco.mjr_readPixels(None, raw_buf, rect, mjr)
        raw = raw_buf[::-1]
        # Orthographic depth buffers are linear between the clipping planes (1 = far plane).
        dist = self._znear + raw.astype(np.float64) * (self._zfar - self._znear)
        d = (_CAMERA_DISTANCE - dist) / self.scale
        d[raw >= 1.0] = -np.inf
        depth[rows, cols] = d
        return depth

    def render_segmentation(self, box: tuple[int, int, int, int] | None = None) -> np.ndarray:
        """(H, W) index of the part drawn at each pixel (order of `parts`), -1 for none (box: as
        for render_depth)."""
        self._render(segmentation=True)
        _, mjr, scn = self._gl
        rect, rows, cols = self._read_rect(box)
        out = np.full((self._height, self._width), -1, np.int64)
        if rect.width == 0 or rect.height == 0:
            return out
        buf = np.empty((rect.height, rect.width, 3), np.uint8) if box is not None else self._rgb_raw
        mujoco.mjr_readPixels(buf, None, rect, mjr)
        rgb = buf[::-1].astype(np.int64)
        seg = rgb[..., 0] + rgb[..., 1] * 256 + rgb[..., 2] * 65536 - 1
        lut = np.full(scn.ngeom + 1, -1, np.int64)
        for k in range(scn.ngeom):
            g = scn.geoms[k]
            if g.objtype == mujoco.mjtObj.mjOBJ_GEOM:
                lut[k] = self.model.geom_bodyid[g.objid] - 1
        seg = np.where((seg >= 0) & (seg < scn.ngeom), seg, scn.ngeom)
        out[rows, cols] = lut[seg]
        return out

    def world_vertices(self, name: str) -> np.ndarray:
        """The vertices of the part's mesh as MuJoCo holds it (the part's own; its decimated copy
        over RENDER_MAX_FACES triangles), in the world as MuJoCo places them [scene units] (a check
        of the frame bookkeeping: equals T_world_part @ p_file up to float32 rounding)."""
        i = self._id(name)
        mujoco.mj_kinematics(self.model, self.data)
        g = self.model.geom(f"geom{i}").id
        m = self.model.geom_dataid[g]
        adr, n = self.model.mesh_vertadr[m], self.model.mesh_vertnum[m]
        v = self.model.mesh_vert[adr : adr + n].astype(float)
        R, p = self.data.geom_xmat[g].reshape(3, 3), self.data.geom_xpos[g]
        return (v @ R.T + p) / self.scale
