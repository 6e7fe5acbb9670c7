"""Video of a run: one scene camera rendered off-screen and encoded to MP4 (H.264, imageio-ffmpeg).

OSMesa renders on the CPU, and most of a frame's cost is the pixels of the large static geoms
(floor, table). So `Video` renders the static geoms (bodies welded to the world) once, colour
and depth, and for each frame renders only the moving geoms and keeps, per pixel, the nearer of
the two. That is the image a render of everything gives, pixel for pixel
(tests/robot_sim/test_video.py checks it), as long as no pixel of a static geom depends on the
moving ones: so no shadows, no reflections, no multisampling (its blended edges would carry the
clear colour into the composite), and every geom opaque (a model with a transparent geom is
rendered whole every frame). The background is rendered again whenever the camera, a light or a
static geom moves.

Rendering and encoding run in a worker thread (MuJoCo's render calls release the GIL), so the
next frame's physics steps overlap the last frame's pixels: the caller's thread only copies the
scene (mjv_updateScene) at the frame's time, and frames are rendered and written in order.

Units: image sizes [px], frame rate [1/s].
"""

from __future__ import annotations

from concurrent.futures import Future, ThreadPoolExecutor
from pathlib import Path

import numpy as np

from robot_sim.errors import RobotError
from sketch2pose.drawing.gl import ensure_backend, make_context

ensure_backend()
import mujoco  # noqa: E402  (MUJOCO_GL must be set first)

ENCODER_PARAMS = ("-preset", "veryfast")  # the same CRF (quality) as the default preset, for ~60 % of its CPU time
_ALL = int(mujoco.mjtCatBit.mjCAT_ALL)
_STATIC = int(mujoco.mjtCatBit.mjCAT_STATIC)  # geoms of bodies welded to the world
_MOVING = int(mujoco.mjtCatBit.mjCAT_DYNAMIC) | int(mujoco.mjtCatBit.mjCAT_DECOR)
SCENES = 3  # scene copies in flight: the caller may run this many frames ahead of the renderer
_RGB = np.dtype((np.void, 3))  # one pixel as a single element, so a 2-D mask selects whole pixels


def scene_is_opaque(model: mujoco.MjModel) -> bool:
    """Every geom and every material fully opaque (alpha 1), so depth alone decides each pixel."""
    return bool(np.all(model.geom_rgba[:, 3] >= 1.0) and np.all(model.mat_rgba[:, 3] >= 1.0))


class Video:
    """Frames of one camera into an MP4 (H.264 through imageio-ffmpeg), rendered in a worker thread.

    Args:
        model: the compiled model (its visual quality settings are changed: no shadow maps, no
            multisampling).
        path: the MP4 written.
        size: width and height [px].
        fps: frame rate [1/s] (written into the file; the caller decides when to take a frame).
        camera: the scene camera filmed.
        composite: render the static background once and only the moving geoms per frame (the
            same pixels, cheaper); False renders everything every frame.
        follow: None for the fixed `camera`; else a free camera that looks at follow(data) (a
            world point [m], from `distance` [m] at `azimuth` / `elevation` [deg]), rendered whole.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        path: Path,
        size: tuple[int, int],
        fps: int,
        camera: str,
        composite: bool = True,
        follow=None,
        distance: float = 0.16,
        azimuth: float = 135.0,
        elevation: float = -20.0,
    ):
        import imageio.v2 as imageio

        names = [model.camera(i).name for i in range(model.ncam)]
        if camera not in names:
            raise RobotError(f"scene has no camera {camera!r}; cameras: {names}")
        w, h = size
        self.model = model
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        model.vis.quality.shadowsize = 0  # shadow maps are ~30x slower on OSMesa
        model.vis.quality.offsamples = 0  # multisampling doubles the cost on OSMesa, and does not composite
        model.vis.global_.offwidth = max(model.vis.global_.offwidth, w)
        model.vis.global_.offheight = max(model.vis.global_.offheight, h)
        self.rect = mujoco.MjrRect(0, 0, w, h)
        self.option = mujoco.MjvOption()
        self.camera = mujoco.MjvCamera()
        self.follow = follow
        if follow is None:
            self.camera.type = mujoco.mjtCamera.mjCAMERA_FIXED
            self.camera.fixedcamid = model.camera(camera).id
        else:
            self.camera.type = mujoco.mjtCamera.mjCAMERA_FREE
            self.camera.distance, self.camera.azimuth, self.camera.elevation = distance, azimuth, elevation
        self.composite = composite and scene_is_opaque(model) and follow is None
        self.static_geoms = np.flatnonzero(model.body_weldid[model.geom_bodyid] == 0)
        self.bg_key: np.ndarray | None = None
        self.scenes = [mujoco.MjvScene(model, maxgeom=10000) for _ in range(SCENES)]
        for scn in self.scenes:
            scn.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = 0
            scn.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = 0
        self.pending: list[Future | None] = [None] * SCENES
        self.next_scene = 0
        # Written by the worker only, in job order.
        self.rgb = np.empty((h, w, 3), np.uint8)
        self.depth = np.empty((h, w), np.float32)
        self.out = np.empty((h, w, 3), np.uint8)
        self.bg_rgb = np.empty((h, w, 3), np.uint8)
        self.bg_depth = np.empty((h, w), np.float32)
        self.worker = ThreadPoolExecutor(max_workers=1, thread_name_prefix="robot_sim-video")
        self.closed = False
        self.frames = 0
        try:
            self.worker.submit(self._open_gl, w, h).result()  # the GL context is current in the worker thread
            self.writer = imageio.get_writer(
                str(self.path), fps=fps, codec="libx264", quality=7, macro_block_size=8, ffmpeg_params=list(ENCODER_PARAMS)
            )
        except BaseException:
            if hasattr(self, "context"):
                self.worker.submit(self._close_gl).result()
            self.worker.shutdown()
            raise

    def frame(self, data: mujoco.MjData, annotate=None) -> None:
        """Take a frame of `data` now and append it to the video (rendered and written in the
        background); annotate(image) may draw on the (h, w, 3) image before it is written."""
        if self.follow is not None:
            self.camera.lookat[:] = self.follow(data)
        self._submit(data, write=True, annotate=annotate)
        self.frames += 1

    def render(self, data: mujoco.MjData) -> np.ndarray:
        """The camera's image of `data` now, (h, w, 3) uint8, top row first (waits for it; not written)."""
        return self._submit(data, write=False).result()

    def close(self) -> None:
        """Wait for the frames in flight, finish the file and free the GL resources; raises the
        first error a frame met in the worker."""
        if self.closed:
            return
        self.closed = True
        error: BaseException | None = None
        for f in self.pending:
            if f is not None and error is None:
                error = f.exception()
        try:
            self.writer.close()
        finally:
            self.worker.submit(self._close_gl).result()
            self.worker.shutdown()
        if error is not None:
            raise error

    # -- the caller's thread -----------------------------------------------------------------
    def _submit(self, data: mujoco.MjData, write: bool, annotate=None) -> Future:
        if self.closed:
            raise RobotError(f"video {self.path} is closed")
        if not self.composite:
            return self._job(data, _ALL, self._draw_all, write, annotate)
        key = self._background_key(data)
        if self.bg_key is None or not np.array_equal(key, self.bg_key):
            self._job(data, _STATIC, self._draw_background)
            self.bg_key = key
        return self._job(data, _MOVING, self._draw_composite, write, annotate)

    def _job(self, data: mujoco.MjData, catmask: int, fn, *args) -> Future:
        """Copy `data` into the next free scene and queue fn(scene, *args) on the worker."""
        k = self.next_scene
        self.next_scene = (k + 1) % SCENES
        if self.pending[k] is not None:
            self.pending[k].result()  # the job that used this scene is done (and raises what it raised)
        scn = self.scenes[k]
        mujoco.mjv_updateScene(self.model, data, self.option, None, self.camera, catmask, scn)
        self.pending[k] = self.worker.submit(fn, scn, *args)
        return self.pending[k]

    def _background_key(self, data: mujoco.MjData) -> np.ndarray:
        """What the static background's pixels depend on: the camera's pose, the lights' poses
        and the static geoms' poses (all fixed in the cells robot_sim builds)."""
        c, g = self.camera.fixedcamid, self.static_geoms
        parts = [data.cam_xpos[c], data.cam_xmat[c], data.light_xpos.ravel(), data.light_xdir.ravel()]
        return np.concatenate([*parts, data.geom_xpos[g].ravel(), data.geom_xmat[g].ravel()])

    # -- the worker thread -------------------------------------------------------------------
    def _open_gl(self, w: int, h: int) -> None:
        self.gl = make_context(w, h)
        self.context = mujoco.MjrContext(self.model, mujoco.mjtFontScale.mjFONTSCALE_150)
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, self.context)
        self.context.readDepthMap = mujoco.mjtDepthMap.mjDEPTH_ZEROFAR  # depth 0 at the far plane: larger is nearer

    def _close_gl(self) -> None:
        self.context.free()
        self.gl.free()

    def _draw_background(self, scn: mujoco.MjvScene) -> None:
        mujoco.mjr_render(self.rect, scn, self.context)
        mujoco.mjr_readPixels(self.bg_rgb, self.bg_depth, self.rect, self.context)

    def _draw_all(self, scn: mujoco.MjvScene, write: bool, annotate=None) -> np.ndarray:
        mujoco.mjr_render(self.rect, scn, self.context)
        mujoco.mjr_readPixels(self.rgb, None, self.rect, self.context)
        return self._emit(self.rgb, write, annotate)

    def _draw_composite(self, scn: mujoco.MjvScene, write: bool, annotate=None) -> np.ndarray:
        mujoco.mjr_render(self.rect, scn, self.context)
        mujoco.mjr_readPixels(self.rgb, self.depth, self.rect, self.context)
        # A moving geom's pixel wins where it is drawn and not behind the background (ties go to
        # it, as with GL_LEQUAL when everything is drawn in one pass, static geoms first).
        mask = self.depth > 0.0
        mask &= self.depth >= self.bg_depth
        out = self.out.view(_RGB)[..., 0]
        np.copyto(out, self.bg_rgb.view(_RGB)[..., 0])
        np.copyto(out, self.rgb.view(_RGB)[..., 0], where=mask)
        return self._emit(self.out, write, annotate)

    def _emit(self, bottom_up: np.ndarray, write: bool, annotate=None) -> np.ndarray:
        image = np.ascontiguousarray(bottom_up[::-1])  # OpenGL's rows run bottom up
        if annotate is not None:
            annotate(image)
        if write:
            self.writer.append_data(image)
        return image
