"""The orthographic camera of PROBLEM.md: the spec, the pixel mapping and fitting a view box.

A world point P is drawn at continuous pixel coordinates
    col = W/2 + screen_right . (P - center_world) / units_per_px
    row = H/2 - screen_up    . (P - center_world) / units_per_px
with (0, 0) the top-left image corner; pixel (r, c) covers [c, c+1) x [r, r+1).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from sketch2pose import schema
from sketch2pose.errors import CameraError

ISO_VIEW_DIR = np.array([1.0, 1.0, 1.0]) / np.sqrt(3.0)
ISO_SCREEN_RIGHT = np.array([-1.0, 1.0, 0.0]) / np.sqrt(2.0)
ISO_SCREEN_UP = np.array([-1.0, -1.0, 2.0]) / np.sqrt(6.0)
MIN_SIZE_PX, MAX_SIZE_PX = 8, 4096  # image_size bounds [px]: 4096^2 px drawings take ~0.3 GB of buffers
AXES = ("view_dir", "screen_right", "screen_up")
_REQUIRED = ("view_dir", "screen_right", "screen_up", "units_per_px", "image_size", "center_world")


def _size(value: object, i: int) -> int:
    return schema.integer(value, f"camera.image_size[{i}]", CameraError, lo=MIN_SIZE_PX, hi=MAX_SIZE_PX)


@dataclass(frozen=True)
class CameraSpec:
    """An orthographic drawing camera.

    Attributes:
        view_dir: unit vector from the scene towards the camera (world frame).
        screen_right: unit vector drawn to the right (world frame).
        screen_up: unit vector drawn upwards (world frame); view_dir = screen_right x screen_up.
        units_per_px: size of one pixel [scene units per px].
        image_size: (width, height) [px].
        center_world: world point drawn at the image centre [scene units].
    """

    view_dir: tuple[float, float, float] = tuple(ISO_VIEW_DIR)
    screen_right: tuple[float, float, float] = tuple(ISO_SCREEN_RIGHT)
    screen_up: tuple[float, float, float] = tuple(ISO_SCREEN_UP)
    units_per_px: float = 1.0
    image_size: tuple[int, int] = (224, 224)
    center_world: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        v, r, u = (np.asarray(x, float) for x in (self.view_dir, self.screen_right, self.screen_up))
        for name, x in (("view_dir", v), ("screen_right", r), ("screen_up", u)):
            if abs(np.linalg.norm(x) - 1.0) > 1e-3:
                raise CameraError(f"camera '{name}' must be a unit vector, |{name}| = {np.linalg.norm(x):.4f}")
        if abs(r @ u) > 1e-3 or abs(r @ v) > 1e-3 or abs(u @ v) > 1e-3:
            raise CameraError("camera view_dir, screen_right and screen_up must be mutually orthogonal")
        if np.linalg.norm(np.cross(r, u) - v) > 1e-3:
            raise CameraError(
                "camera axes are left-handed: expected view_dir = screen_right x screen_up "
                "(view_dir points from the scene towards the camera)"
            )
        if not np.isfinite(self.units_per_px) or self.units_per_px <= 0:
            raise CameraError(f"camera 'units_per_px' must be > 0, got {self.units_per_px!r}")
        w, h = self.image_size
        if int(w) != w or int(h) != h or not (MIN_SIZE_PX <= w <= MAX_SIZE_PX and MIN_SIZE_PX <= h <= MAX_SIZE_PX):
            raise CameraError(f"camera 'image_size' must be two integers in [8, 4096], got {self.image_size!r}")

    # -- construction -------------------------------------------------------------------------
    @classmethod
    def from_dict(cls, spec: dict) -> CameraSpec:
        """Read the camera block of a problem file (keys of docs/problem_format.md)."""
        spec = schema.mapping(spec, "camera", CameraError, required=_REQUIRED, optional=("projection",))
        projection = spec.get("projection", "orthographic")
        if projection != "orthographic":
            raise CameraError(f"camera projection {projection!r} is not supported; valid choices: 'orthographic'")
        size = spec["image_size"]
        if not isinstance(size, (list, tuple)) or len(size) != 2:
            raise CameraError(f"camera 'image_size' must be [width, height], got {size!r}")
        w, h = (
            schema.integer(x, f"camera.image_size[{i}]", CameraError, lo=MIN_SIZE_PX, hi=MAX_SIZE_PX) for i, x in enumerate(size)
        )
        axes = {
            k: schema.vector(spec[k], f"camera.{k}", CameraError, max_abs=10.0) for k in ("view_dir", "screen_right", "screen_up")
        }
        return cls(
            **axes,
            units_per_px=schema.number(spec["units_per_px"], "camera.units_per_px", CameraError, lo=0.0, lo_open=True),
            image_size=(w, h),
            center_world=schema.vector(spec["center_world"], "camera.center_world", CameraError),
        )

    def to_dict(self) -> dict:
        return {
            "projection": "orthographic",
            "view_dir": list(self.view_dir),
            "screen_right": list(self.screen_right),
            "screen_up": list(self.screen_up),
            "units_per_px": float(self.units_per_px),
            "image_size": [int(self.image_size[0]), int(self.image_size[1])],
            "center_world": list(self.center_world),
        }

    @classmethod
    def fit(
        cls,
        points: np.ndarray,
        image_size: tuple[int, int] = (224, 224),
        margin: float = 0.1,
        pad: float = 0.0,
    ) -> CameraSpec:
        """The isometric camera whose view box holds `points` (N,3).

        Args:
            points: world points to keep in view [scene units].
            image_size: (width, height) [px].
            margin: extra fraction of the view box on every side.
            pad: extra distance around every point [scene units], e.g. the range a part may move.
        """
        pts = np.asarray(points, float).reshape(-1, 3)
        if len(pts) == 0 or not np.isfinite(pts).all():
            raise CameraError("cannot fit a view box to no points (or to non-finite points)")
        x, y = pts @ ISO_SCREEN_RIGHT, pts @ ISO_SCREEN_UP
        cx, cy = (x.max() + x.min()) / 2, (y.max() + y.min()) / 2
        half_w = (x.max() - x.min()) / 2 + pad
        half_h = (y.max() - y.min()) / 2 + pad
        w, h = image_size
        upp = max(2 * half_w / w, 2 * half_h / h, 1e-9) * (1.0 + 2.0 * margin)
        # The centre is placed on the plane through the points' mean depth (depth is not drawn).
        depth = float((pts @ ISO_VIEW_DIR).mean())
        center = cx * ISO_SCREEN_RIGHT + cy * ISO_SCREEN_UP + depth * ISO_VIEW_DIR
        return cls(units_per_px=float(upp), image_size=(int(w), int(h)), center_world=tuple(center))

    def resized(self, image_size: tuple[int, int] | int) -> CameraSpec:
        """The same view box drawn at another image size (units_per_px scaled)."""
        if isinstance(image_size, int):
            image_size = (image_size, image_size)
        s = self.image_size[1] / image_size[1]
        return replace(self, image_size=(int(image_size[0]), int(image_size[1])), units_per_px=self.units_per_px * s)

    # -- the mapping --------------------------------------------------------------------------
    @property
    def axes(self) -> np.ndarray:
        """Rows: screen_right, screen_up, view_dir (world frame)."""
        return np.array([self.screen_right, self.screen_up, self.view_dir], dtype=float)

    @property
    def view_size(self) -> tuple[float, float]:
        """(width, height) of the view box [scene units]."""
        return (self.image_size[0] * self.units_per_px, self.image_size[1] * self.units_per_px)

    def project(self, points: np.ndarray) -> np.ndarray:
        """World points (..., 3) -> (..., 3) of (col, row, depth); depth = view_dir . (P - c)."""
        q = (np.asarray(points, float) - np.asarray(self.center_world)) @ self.axes.T
        w, h = self.image_size
        out = np.empty_like(q)
        out[..., 0] = w / 2 + q[..., 0] / self.units_per_px
        out[..., 1] = h / 2 - q[..., 1] / self.units_per_px
        out[..., 2] = q[..., 2]
        return out

    def in_view(self, points: np.ndarray, border_px: float = 0.0) -> np.ndarray:
        """Whether each point is drawn inside the image (with a border [px])."""
        p = self.project(points)
        w, h = self.image_size
        return (p[..., 0] >= border_px) & (p[..., 0] <= w - border_px) & (p[..., 1] >= border_px) & (p[..., 1] <= h - border_px)
