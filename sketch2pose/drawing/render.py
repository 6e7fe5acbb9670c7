"""The ISO line drawing: feature edges and silhouettes of the real meshes, visible lines solid,
hidden lines dashed, black on white.

Visibility: every edge is sampled densely in the image; a sample is visible when it is not
behind the depth buffer by more than a tolerance. The depth compared is the farthest of the
3x3 neighbourhood, since the plain value marks grazing outlines and creases hidden.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from dataclasses import dataclass, field

import cv2
import numpy as np

from sketch2pose.cad.edges import EdgeSet
from sketch2pose.cad.parts import Part
from sketch2pose.drawing.scene import Scene
from sketch2pose.errors import RenderError


@dataclass(frozen=True)
class LineStyle:
    """How lines are drawn.

    Attributes:
        visible_width_px: width of visible lines [px].
        hidden_width_px: width of hidden lines [px].
        dash_on_px: drawn length of a hidden-line dash [px].
        dash_off_px: gap between dashes [px].
        hidden: draw hidden lines at all.
        sample_spacing_px: distance between visibility samples along an edge [px].
        depth_tolerance_px: how far behind the depth buffer a sample may lie and still count
            as visible [px of the drawing scale].
    """

    visible_width_px: int = 2
    hidden_width_px: int = 1
    dash_on_px: float = 4.0
    dash_off_px: float = 3.0
    hidden: bool = True
    sample_spacing_px: float = 0.5
    depth_tolerance_px: float = 1.0

    @classmethod
    def for_image(cls, height_px: int, hidden: bool = True) -> LineStyle:
        """Widths and dashes for an image height: the 224 px style (2 px visible, 1 px dashed
        4 on / 3 off hidden) scaled, never thinner than 1 px."""
        s = height_px / 224.0
        return cls(
            visible_width_px=max(1, round(2 * s)),
            hidden_width_px=max(1, round(1 * s)),
            dash_on_px=max(2.0, 4.0 * s),
            dash_off_px=max(1.5, 3.0 * s),
            hidden=hidden,
        )


@dataclass(frozen=True, eq=False)
class Drawing:
    """A rendered line drawing.

    Attributes:
        image: (H, W) uint8, 0 = line (black), 255 = paper (white).
        visible: (H, W) bool, pixels of visible lines.
        hidden: (H, W) bool, pixels of hidden (dashed) lines.
        depth: (H, W) float64, view_dir . (P - center_world) of the nearest surface
            [scene units], -inf on paper.
        masks: (H, W) int, index of the part drawn at each pixel, -1 on paper (when asked for).
        owners: (H, W) int8, index of the part whose line covers each pixel (the part listed
            last wins where lines cross), -1 off the lines (when asked for).
        part_names: part names in the order of `masks` indices.
        timings: seconds spent in "render" (MuJoCo), "edges" (extraction), "raster".
    """

    image: np.ndarray
    visible: np.ndarray
    hidden: np.ndarray
    depth: np.ndarray
    masks: np.ndarray | None
    part_names: tuple[str, ...]
    owners: np.ndarray | None = None
    timings: dict[str, float] = field(default_factory=dict)

    @property
    def lines(self) -> np.ndarray:
        """(H, W) bool: every line pixel."""
        return self.image == 0


@dataclass
class _Segments:
    a: np.ndarray  # (E, 3) col, row, depth of the start
    b: np.ndarray  # (E, 3) of the end
    phase0: np.ndarray  # (E,) dash phase at the start [px]
    dphase: np.ndarray  # (E,) dash phase gained over the segment [px]


def silhouettes(edges: EdgeSet, R_world_part: np.ndarray, view_dir: np.ndarray) -> np.ndarray:
    """(S, 2) vertex ids of the silhouette edges at rotation R_world_part: the smooth edges whose
    two faces look opposite ways along view_dir (world)."""
    # One (2S, 3) @ (3,) product: numpy's stacked (S, 2, 3) matmul is 4x slower on 150k edges.
    n = edges.silhouette_normals.reshape(-1, 3) @ (R_world_part.T @ np.asarray(view_dir, float))
    s = np.signbit(n.reshape(-1, 2))
    return edges.silhouette_candidates[s[:, 0] != s[:, 1]]


def visible_samples(points: np.ndarray, depth: np.ndarray, tolerance: float) -> np.ndarray:
    """Which projected samples (N, 3: col, row, depth) are visible in a depth render (H, W; -inf on
    paper): inside the image and not behind the farthest surface of their 3x3 neighbourhood by more
    than `tolerance` [units] (the plain value would mark grazing outlines and creases hidden)."""
    h, w = depth.shape
    col, row = points[:, 0], points[:, 1]
    inside = (col >= 0) & (col < w) & (row >= 0) & (row < h)
    ci, ri = np.clip(col.astype(np.int64), 0, w - 1), np.clip(row.astype(np.int64), 0, h - 1)
    far = cv2.erode(np.where(np.isfinite(depth), depth, -1e30).astype(np.float32), np.ones((3, 3), np.uint8))
    return inside & (points[:, 2] >= far[ri, ci] - tolerance)


FINE_VERTICES = 20_000  # beyond, a drawing projects only the vertices of its lines


def _part_segments(part: Part, T: np.ndarray, camera_project, view_dir: np.ndarray, sil: np.ndarray | None = None) -> _Segments:
    """The drawable segments of one part at pose T, in image coordinates (sil: its silhouette
    edges at T's rotation, when known)."""
    e = part.edges
    R, t = T[:3, :3], T[:3, 3]
    sil = silhouettes(e, R, view_dir) if sil is None else sil
    if len(e.vertices) > FINE_VERTICES:
        # Only the vertices the lines use: most of a fine mesh's silhouette candidates are not lines.
        used = np.flatnonzero(np.bincount(np.concatenate([e.feature.ravel(), sil.ravel()]), minlength=len(e.vertices)))
        P = np.empty((len(e.vertices), 3))
        P[used] = camera_project(e.vertices[used] @ R.T + t)
    else:
        P = camera_project(e.vertices @ R.T + t)
    # Feature edges: the dash phase runs along each chain (cumulative projected length).
    fa, fb = P[e.feature[:, 0]], P[e.feature[:, 1]]
    L = np.hypot(*(fb[:, :2] - fa[:, :2]).T)
    cum = np.cumsum(L) - L
    starts = np.flatnonzero(e.feature_chain_start)
    chain = np.cumsum(e.feature_chain_start) - 1
    phase_f = cum - cum[starts][chain] if len(starts) else cum
    sa, sb = P[sil[:, 0]], P[sil[:, 1]]
    d = sb[:, :2] - sa[:, :2]
    Ls = np.hypot(*d.T)
    u = d / np.maximum(Ls, 1e-12)[:, None]
    flip = np.where(np.abs(u[:, 0]) >= np.abs(u[:, 1]), np.sign(u[:, 0]), np.sign(u[:, 1]))
    flip[flip == 0] = 1.0
    # Phase = position along the line's own direction: continuous across collinear pieces
    # (the subdivided outline of a cylinder), where a per-piece phase would break the dashes.
    phase_s = (sa[:, :2] * (u * flip[:, None])).sum(1)
    return _Segments(
        a=np.concatenate([fa, sa]),
        b=np.concatenate([fb, sb]),
        phase0=np.concatenate([phase_f, phase_s]),
        dphase=np.concatenate([L, Ls * flip]),
    )


def clip_to_view(
    a: np.ndarray, b: np.ndarray, phase0: np.ndarray, dphase: np.ndarray, w: int, h: int, margin: float = 2.0
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Segments (a, b: (E, 3) col, row, depth) cut to the image box grown by `margin` [px] (Liang-Barsky);
    returns the cut (a, b, phase0, dphase) and the indices of the segments kept.

    Why: samples are spaced along a segment's projected length, so a segment far outside the image
    (a part far off the view, or a units_per_px far too small) would ask for any number of them.
    Segments inside the box are returned untouched; those crossing it start and end at the box,
    their dash phase moved along; those outside are dropped.
    """
    lo = np.array([-margin, -margin])
    hi = np.array([w + margin, h + margin])
    inside = ((a[:, :2] >= lo) & (a[:, :2] <= hi) & (b[:, :2] >= lo) & (b[:, :2] <= hi)).all(1)
    if inside.all():
        return a, b, phase0, dphase, np.arange(len(a))
    d = b[:, :2] - a[:, :2]
    t0, t1 = np.zeros(len(a)), np.ones(len(a))
    with np.errstate(divide="ignore", invalid="ignore"):
        for k in range(2):
            for p, q in ((-d[:, k], a[:, k] - lo[k]), (d[:, k], hi[k] - a[:, k])):
                r = q / p
                parallel = p == 0
                t0 = np.where(~parallel & (p < 0), np.maximum(t0, r), t0)
                t1 = np.where(~parallel & (p > 0), np.minimum(t1, r), t1)
                t1 = np.where(parallel & (q < 0), -1.0, t1)  # parallel to this edge of the box and outside it
    keep = np.flatnonzero(inside | (t0 <= t1))
    t0, t1 = np.where(inside, 0.0, t0)[keep], np.where(inside, 1.0, t1)[keep]
    a, b, phase0, dphase = a[keep], b[keep], phase0[keep], dphase[keep]
    seg = b - a
    return a + t0[:, None] * seg, a + t1[:, None] * seg, phase0 + t0 * dphase, (t1 - t0) * dphase, keep


def stamp(shape: tuple[int, int], cols: np.ndarray, rows: np.ndarray, width: int) -> np.ndarray:
    """Draw points as width x width squares centred on their continuous coordinates."""
    h, w = shape
    off = (width - 1) / 2.0
    c = np.floor(cols - off).astype(np.int64)
    r = np.floor(rows - off).astype(np.int64)
    ok = (c >= -width) & (c < w) & (r >= -width) & (r < h)
    canvas = np.zeros((h + width, w + width), np.uint8)
    canvas[r[ok] + width, c[ok] + width] = 1
    if width > 1:
        kernel = np.ones((width, width), np.uint8)
        canvas = cv2.dilate(canvas, kernel, anchor=(width - 1, width - 1))
    return canvas[width:, width:].astype(bool)


def stamp_max(shape: tuple[int, int], cols: np.ndarray, rows: np.ndarray, labels: np.ndarray, width: int) -> np.ndarray:
    """`stamp` with labels (1 to 65535; 0 = no line): each pixel gets the largest label of the
    squares covering it."""
    h, w = shape
    off = (width - 1) / 2.0
    c = np.floor(cols - off).astype(np.int64)
    r = np.floor(rows - off).astype(np.int64)
    ok = (c >= -width) & (c < w) & (r >= -width) & (r < h)
    dtype = np.uint8 if len(labels) == 0 or labels.max() < 256 else np.uint16
    canvas = np.zeros((h + width) * (w + width), dtype)
    np.maximum.at(canvas, (r[ok] + width) * (w + width) + c[ok] + width, labels[ok].astype(dtype))
    canvas = canvas.reshape(h + width, w + width)
    if width > 1:  # a grey dilation: the largest label under the square
        canvas = cv2.dilate(canvas, np.ones((width, width), np.uint8), anchor=(width - 1, width - 1))
    return canvas[width:, width:]


READ_MARGIN_PX = 3  # the depth read around the lines' box [px]: the 3x3 visibility test and line widths


def _box(segs: list[_Segments]) -> tuple[int, int, int, int] | None:
    """The image box (col0, row0, col1, row1 [px]) around the segments' ends, grown by
    READ_MARGIN_PX: every line sample lies in it, and visibility reads the depth one pixel around
    a sample, so the depth read-back (most of software GL's cost) is cut to it."""
    a = np.concatenate([np.concatenate([s.a[:, :2], s.b[:, :2]]) for s in segs]) if segs else np.zeros((0, 2))
    if not len(a):
        return None
    lo = np.floor(a.min(0)) - READ_MARGIN_PX
    hi = np.ceil(a.max(0)) + READ_MARGIN_PX
    return int(max(lo[0], -1)), int(max(lo[1], -1)), int(min(hi[0], 1 << 20)), int(min(hi[1], 1 << 20))


MAX_LINE_SAMPLES = 50_000_000  # ~2.4 GB of float64 sample coordinates and their masks


class LineRenderer:
    """Draws a Scene as an ISO technical line drawing."""

    def __init__(self, scene: Scene, style: LineStyle | None = None) -> None:
        self.scene = scene
        self.style = style or LineStyle.for_image(scene.camera.image_size[1])
        self._view_dir = np.asarray(scene.camera.view_dir, float)
        # Per part index: (pose bytes, camera, segments, rotation bytes, silhouettes). Placed parts
        # keep their pose through a step, and a depth search or shift keeps the rotation.
        self._cache: dict[int, tuple[bytes, object, _Segments, bytes, np.ndarray]] = {}
        self._still_depth: dict[tuple, np.ndarray] = {}

    def _cached(self, i: int) -> bool:
        """Whether part i's lines are cached at its current pose and the current camera."""
        hit = self._cache.get(i)
        return hit is not None and hit[0] == self.scene.pose(self.scene.parts[i].name).tobytes() and hit[1] == self.camera

    def _composed_depth(self, still: list[int], moved: list[int]) -> np.ndarray:
        """The depth buffer of parts `still` (unmoved since they were last drawn: rendered once
        and kept) and `moved` (rendered now, alone): the nearest of the two at each pixel, as one
        render's depth test would give. A step's placed parts stay put through hundreds of
        drawings of the part being solved, whose own box is a fraction of the image."""
        scene = self.scene
        key = (tuple((i, self._cache[i][0]) for i in still), self.camera)
        if key not in self._still_depth:
            scene.set_visible([scene.parts[i].name for i in still])
            self._still_depth = {key: scene.render_depth(_box([self._cache[i][2] for i in still]))}
        depth = self._still_depth[key]
        if moved:
            scene.set_visible([scene.parts[i].name for i in moved])
            depth = np.maximum(depth, scene.render_depth(_box([self._cache[i][2] for i in moved])))
        scene.set_visible([scene.parts[i].name for i in sorted(still + moved)])
        return depth

    def _segments(self, i: int) -> _Segments:
        part, cam = self.scene.parts[i], self.camera
        T = self.scene.pose(part.name)
        key, R_key = T.tobytes(), T[:3, :3].tobytes()
        hit = self._cache.get(i)
        if hit is not None and hit[0] == key and hit[1] == cam:
            return hit[2]
        sil = hit[4] if hit is not None and hit[3] == R_key else silhouettes(part.edges, T[:3, :3], self._view_dir)
        segs = _part_segments(part, T, cam.project, self._view_dir, sil)
        self._cache[i] = (key, cam, segs, R_key, sil)
        return segs

    @property
    def camera(self):
        """The scene's camera (it may be re-centred between drawings)."""
        return self.scene.camera

    def draw(
        self,
        poses: Mapping[str, np.ndarray] | None = None,
        *,
        parts: list[str] | None = None,
        hidden: bool | None = None,
        masks: bool = False,
        owners: bool = False,
    ) -> Drawing:
        """Draw the scene.

        Args:
            poses: poses to set first (name -> 4x4 T_world_part), others stay where they are.
            parts: draw only these parts (default: all).
            hidden: override the style's hidden-line switch.
            masks: also return per-part masks (one more MuJoCo pass).
            owners: also return which part drew each line pixel (no extra render).
        """
        scene, cam, style = self.scene, self.camera, self.style
        draw_hidden = style.hidden if hidden is None else hidden
        if poses:
            scene.set_poses(poses)
        if parts is not None or scene.visible_parts != [p.name for p in scene.parts]:
            scene.set_visible(parts)
        t0 = time.perf_counter()
        shown = set(scene.visible_parts)
        drawn = [i for i, p in enumerate(scene.parts) if p.name in shown]
        hits = {i: self._cached(i) for i in drawn}
        segs = [self._segments(i) for i in drawn]
        a = np.concatenate([s.a for s in segs])
        b = np.concatenate([s.b for s in segs])
        phase0 = np.concatenate([s.phase0 for s in segs])
        dphase = np.concatenate([s.dphase for s in segs])
        t1 = time.perf_counter()
        still = [i for i in drawn if hits[i]]
        if masks or not still:
            box = _box(segs)
            depth = scene.render_depth(box)
            seg = scene.render_segmentation(box) if masks else None
        else:
            depth, seg = self._composed_depth(still, [i for i in drawn if not hits[i]]), None
        t2 = time.perf_counter()
        h, w = depth.shape
        a, b, phase0, dphase, kept = clip_to_view(a, b, phase0, dphase, w, h)
        length = np.hypot(*(b[:, :2] - a[:, :2]).T)
        n_samples = int(np.ceil(length / style.sample_spacing_px).sum()) + len(length)
        if n_samples > MAX_LINE_SAMPLES:
            raise RenderError(
                f"the drawing needs {n_samples:.3g} line samples, over the {MAX_LINE_SAMPLES:.0e} limit: the parts have too "
                "many edges for this image size (decimate the mesh, or draw a smaller image)"
            )
        n = np.ceil(length / style.sample_spacing_px).astype(np.int64) + 1
        seg_id = np.repeat(np.arange(len(n)), n)
        first = np.cumsum(n) - n
        t = (np.arange(len(seg_id)) - first[seg_id]) / np.maximum(n[seg_id] - 1, 1)
        pts = a[seg_id] + t[:, None] * (b[seg_id] - a[seg_id])
        col, row = pts[:, 0], pts[:, 1]
        inside = (col >= 0) & (col < w) & (row >= 0) & (row < h)
        vis = visible_samples(pts, depth, style.depth_tolerance_px * cam.units_per_px)
        visible = stamp((h, w), col[vis], row[vis], style.visible_width_px)
        if draw_hidden:
            phase = phase0[seg_id] + t * dphase[seg_id]
            period = style.dash_on_px + style.dash_off_px
            on = np.mod(phase, period) < style.dash_on_px
            hid = inside & ~vis & on
            hidden_px = stamp((h, w), col[hid], row[hid], style.hidden_width_px) & ~visible
        else:
            hidden_px = np.zeros((h, w), bool)
        image = np.where(visible | hidden_px, 0, 255).astype(np.uint8)
        owner = None
        if owners:
            # Where lines of several parts overlap, the part drawn last (the highest index) owns the pixel.
            part_of_sample = np.repeat(np.repeat(drawn, [len(s.a) for s in segs])[kept], n)
            owner = stamp_max((h, w), col[vis], row[vis], part_of_sample[vis] + 1, style.visible_width_px)
            if draw_hidden:
                hidden_owner = stamp_max((h, w), col[hid], row[hid], part_of_sample[hid] + 1, style.hidden_width_px)
                owner = np.where(hidden_px, hidden_owner, owner)
            index_type = np.int8 if len(scene.parts) < 128 else np.int16
            owner = np.where(visible | hidden_px, owner.astype(np.int32) - 1, -1).astype(index_type)
        t3 = time.perf_counter()
        return Drawing(
            image=image,
            visible=visible,
            hidden=hidden_px,
            depth=depth,
            masks=seg,
            part_names=tuple(p.name for p in scene.parts),
            owners=owner,
            timings={"render": t2 - t1, "edges": t1 - t0, "raster": t3 - t2},
        )
