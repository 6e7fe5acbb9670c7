"""Drawing part poses with FreeCAD TechDraw for scripts/make_freecad_pairs.py: the exact hidden-line
projection (`TechDraw.projectEx`, OCC HLRBRep) of the posed solids, the camera that frames a pair's
goals, and a rasteriser of its own (not this project's renderer's style, nor benchmarks/render.py's).

The line style: visible edges (TechDraw's V sharp and VO outline sets) solid, 1.5 px wide at 224 px;
hidden ones (H, HO) dashed 4 px on, 3 px off and 1 px wide; all scaled with the image side (3 px,
2 px and 8/6 px at 448). Smooth (V1/H1: a fillet's tangent boundaries), seam (VN/HN) and iso lines
are not drawn, as in tests/data/freecad_sample. Each line is drawn anti-aliased with round ends on a
canvas 4x finer, averaged down and thresholded at 40 % ink: 1-bit black on white.
"""

from __future__ import annotations

import sys
from pathlib import Path

import cv2
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))
from render import TECHDRAW_FRAME, _import_freecad  # noqa: E402

sys.path.remove(str(ROOT / "benchmarks"))

# The standard isometric camera (docs/problem_format.md): z up, x to the lower left, y to the lower right.
VIEW_DIR = np.array([1.0, 1.0, 1.0]) / np.sqrt(3.0)
SCREEN_RIGHT = np.array([-1.0, 1.0, 0.0]) / np.sqrt(2.0)
SCREEN_UP = np.array([-1.0, -1.0, 2.0]) / np.sqrt(6.0)
AXES = np.array([SCREEN_RIGHT, SCREEN_UP, VIEW_DIR])
# Pre-rotation: TechDraw's own frame for direction (1,1,1) (benchmarks/render.py) becomes (right, up, view).
Q = np.eye(4)
Q[:3, :3] = TECHDRAW_FRAME.T @ AXES
SUPERSAMPLE = 4
INK = 0.4  # the share of a pixel a line must cover to turn it black
DEFLECTION_MM = 0.02  # the chord error of the discretised edges [mm]
STYLE = {"visible_px": 1.5, "hidden_px": 1.0, "dash_px": (4.0, 3.0), "at_px": 224}


def freecad():
    """(FreeCAD, Part, TechDraw), or SystemExit with how to install them."""
    mods = _import_freecad()
    if mods is None:
        raise SystemExit("FreeCAD 0.20 is needed (apt-get install freecad): its Python modules were not found")
    return mods


def placement(App, T: np.ndarray):
    return App.Placement(App.Matrix(*np.asarray(T, float).ravel().tolist()))


def posed(App, shape, T: np.ndarray):
    """A copy of the shape moved by T (after any placement it has: FreeCAD's translate() sets one)."""
    s = shape.copy()
    s.Placement = placement(App, T).multiply(s.Placement)
    return s


def project(mods, shapes: list, poses: list[np.ndarray]) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """The visible and hidden edges of the posed solids as drawn by TechDraw: two lists of (K, 2)
    polylines [mm] in the drawing plane, x along screen_right and y along screen_up."""
    App, Part, TechDraw = mods
    compound = Part.makeCompound([posed(App, s, Q @ T) for s, T in zip(shapes, poses)])
    V, _V1, _VN, VO, _VI, H, _H1, _HN, HO, _HI = TechDraw.projectEx(compound, App.Vector(*TECHDRAW_FRAME[2]))

    def polylines(groups) -> list[np.ndarray]:
        out = []
        for g in groups:
            for e in g.Edges:
                q = np.array([(p.x, p.y) for p in e.discretize(Deflection=DEFLECTION_MM)])
                if len(q) >= 2:
                    out.append(q)
        return out

    return polylines((V, VO)), polylines((H, HO))


def extent(polylines: list[np.ndarray]) -> np.ndarray:
    """[xmin, ymin, xmax, ymax] of the polylines [mm]."""
    pts = np.concatenate(polylines)
    return np.r_[pts.min(axis=0), pts.max(axis=0)]


def frame(seated: np.ndarray, union: np.ndarray, seated_fill: float = 0.70, union_fill: float = 0.94) -> dict:
    """The camera block at 224 px for a pair: the seated assembly's drawing spans `seated_fill` of the
    image, unless the union of all its goals would then span more than `union_fill`; centred on the union.
    `seated`, `union`: [xmin, ymin, xmax, ymax] in the drawing plane [mm]."""
    need = max(np.ptp(seated.reshape(2, 2), axis=0).max() / seated_fill, np.ptp(union.reshape(2, 2), axis=0).max() / union_fill)
    upp = float(np.ceil(need / 224 / 0.005) * 0.005)
    cx, cy = np.round((union[:2] + union[2:]) / 2, 3)
    return {
        "projection": "orthographic",
        "view_dir": VIEW_DIR.tolist(),
        "screen_right": SCREEN_RIGHT.tolist(),
        "screen_up": SCREEN_UP.tolist(),
        "units_per_px": upp,
        "image_size": [224, 224],
        "center_world": (cx * SCREEN_RIGHT + cy * SCREEN_UP).tolist(),
    }


def resized(camera: dict, size: int) -> dict:
    k = camera["image_size"][0] / size
    return {**camera, "units_per_px": camera["units_per_px"] * k, "image_size": [size, size]}


def to_px(polylines: list[np.ndarray], camera: dict) -> list[np.ndarray]:
    """Drawing-plane polylines [mm] to continuous pixel coordinates (col, row) of the camera."""
    c = np.asarray(camera["center_world"], float)
    c2 = np.array([c @ SCREEN_RIGHT, c @ SCREEN_UP])
    w, h = camera["image_size"]
    upp = camera["units_per_px"]
    return [np.c_[w / 2 + (q[:, 0] - c2[0]) / upp, h / 2 - (q[:, 1] - c2[1]) / upp] for q in polylines]


def dashes(polylines: list[np.ndarray], on: float, off: float) -> list[np.ndarray]:
    """The dashes of each polyline [px]: `on` drawn, `off` left, from its start along its length."""
    out = []
    for q in polylines:
        seg = np.hypot(*np.diff(q, axis=0).T)
        s = np.r_[0.0, np.cumsum(seg)]
        for a in np.arange(0.0, s[-1], on + off):
            b = min(a + on, s[-1])
            t = np.r_[a, s[(s > a) & (s < b)], b]
            out.append(np.c_[np.interp(t, s, q[:, 0]), np.interp(t, s, q[:, 1])])
    return out


def ink(polylines: list[np.ndarray], size: int, width: float) -> np.ndarray:
    """(size, size) float: the share of each pixel the polylines cover, drawn `width` px wide."""
    k = SUPERSAMPLE
    canvas = np.zeros((size * k, size * k), np.uint8)
    shift = 4  # sub-pixel bits of cv2's fixed-point coordinates
    pts = [np.round((q * k - 0.5) * (1 << shift)).astype(np.int32) for q in polylines if len(q) >= 2]
    if pts:
        cv2.polylines(canvas, pts, False, 255, thickness=max(1, round(width * k)), lineType=cv2.LINE_AA, shift=shift)
    return cv2.resize(canvas, (size, size), interpolation=cv2.INTER_AREA).astype(float) / 255.0


def draw(visible: list[np.ndarray], hidden: list[np.ndarray], camera: dict, with_hidden: bool) -> np.ndarray:
    """(H, W) bool, True = ink: the projected edges [mm] drawn in this module's style."""
    size = camera["image_size"][0]
    k = size / STYLE["at_px"]
    cover = ink(to_px(visible, camera), size, STYLE["visible_px"] * k)
    if with_hidden:
        on, off = (d * k for d in STYLE["dash_px"])
        cover = np.maximum(cover, ink(dashes(to_px(hidden, camera), on, off), size, STYLE["hidden_px"] * k))
    return cover >= INK


def write_png(lines: np.ndarray, path: Path) -> None:
    """A 1-bit PNG, black lines on white."""
    from PIL import Image

    path.parent.mkdir(parents=True, exist_ok=True)
    Image.fromarray(~lines).save(path, optimize=True)
