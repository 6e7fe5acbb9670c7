"""Distances between two line drawings (pure functions on boolean line masks, True = line).

Every function takes (H, W) bool arrays of equal shape. Pixel p = (row, col) sits at its centre;
distances are in px.
"""

from __future__ import annotations

import cv2
import numpy as np

from sketch2pose.errors import Sketch2PoseError


def _check(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    a, b = np.asarray(a, bool), np.asarray(b, bool)
    if a.shape != b.shape or a.ndim != 2:
        raise Sketch2PoseError(f"drawings must be 2-D and of equal shape, got {a.shape} and {b.shape}")
    return a, b


def _diagonal(shape: tuple[int, ...]) -> float:
    return float(np.hypot(*shape))


def _mean_pair_distance(n: np.ndarray, p: np.ndarray, method: str) -> float:
    """mean over n in N, p in P of |n - p| for pixel sets given as masks."""
    n_count, p_count = int(n.sum()), int(p.sum())
    if method == "direct":
        pn, pp = np.argwhere(n).astype(float), np.argwhere(p).astype(float)
        total = 0.0
        for i in range(0, len(pn), 2048):  # chunks keep memory at 2048 x |P| doubles
            total += np.sqrt(((pn[i : i + 2048, None, :] - pp[None]) ** 2).sum(-1)).sum()
        return total / (n_count * p_count)
    # counts[o] = #{(n, p): p - n = o} is a cross-correlation; d = sum_o counts[o] |o| / (|N||P|).
    from scipy.signal import fftconvolve  # here: scipy.signal takes seconds to import, and only this needs it

    h, w = n.shape
    counts = fftconvolve(p.astype(float), n[::-1, ::-1].astype(float), mode="full")
    rows = np.arange(-(h - 1), h)[:, None]
    cols = np.arange(-(w - 1), w)[None, :]
    return float((np.rint(counts) * np.hypot(rows, cols)).sum() / (n_count * p_count))


def thesis_distance(goal: np.ndarray, current: np.ndarray, method: str = "fft") -> float:
    """The thesis's d(G, C) (section 3.3.6) [px].

    Q = G - C on line pixels (1 = line); P = {Q = +1} (goal lines the current drawing lacks),
    N = {Q = -1} (current lines the goal lacks);
        d(G, C) = 1 / (|N| |P|) * sum_{n in N} sum_{p in P} |n - p|.
    d = 0 when both sets are empty (equal drawings). When only one is empty the thesis leaves d
    undefined; here the empty set is replaced by all line pixels of its own drawing (N by C's
    lines, P by G's), and a blank drawing gives the image diagonal.
    Exact: the pair counts per offset come from an FFT cross-correlation (rounded to integers),
    so memory is O(H W) whatever the number of pixels; method="direct" sums the pairs in chunks.
    """
    g, c = _check(goal, current)
    if method not in ("fft", "direct"):
        raise Sketch2PoseError(f"unknown method {method!r}; valid choices: 'fft', 'direct'")
    p, n = g & ~c, c & ~g
    if not p.any() and not n.any():
        return 0.0
    if not p.any():
        p = g
    if not n.any():
        n = c
    if not p.any() or not n.any():
        return _diagonal(g.shape)
    return _mean_pair_distance(n, p, method)


def distance_to_lines(lines: np.ndarray) -> np.ndarray:
    """(H, W) Euclidean distance of every pixel to the nearest line pixel [px] (inf if none)."""
    lines = np.asarray(lines, bool)
    if not lines.any():
        return np.full(lines.shape, np.inf, np.float32)
    return cv2.distanceTransform((~lines).astype(np.uint8), cv2.DIST_L2, cv2.DIST_MASK_PRECISE)


def directed_chamfer(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distances from every line pixel of `a` to the nearest line pixel of `b` [px], (|A|,)."""
    a, b = _check(a, b)
    return distance_to_lines(b)[a]


def chamfer_distance(a: np.ndarray, b: np.ndarray, percentile: float | None = None) -> float:
    """Symmetric chamfer distance [px].

    With DT_X the distance transform of drawing X's lines:
        chamfer(A, B) = 1/2 (mean_{a in A} DT_B(a) + mean_{b in B} DT_A(b)).
    With `percentile` q, the q-th percentile of the pooled directed distances
    {DT_B(a)} u {DT_A(b)} instead (robust to a few stray lines).
    0 when both are blank; the image diagonal when only one is.
    """
    a, b = _check(a, b)
    if not a.any() and not b.any():
        return 0.0
    if not a.any() or not b.any():
        return _diagonal(a.shape)
    ab, ba = directed_chamfer(a, b), directed_chamfer(b, a)
    if percentile is not None:
        return float(np.percentile(np.concatenate([ab, ba]), percentile))
    return 0.5 * (float(ab.mean()) + float(ba.mean()))


def layered_chamfer(a_visible: np.ndarray, a_hidden: np.ndarray, b_visible: np.ndarray, b_hidden: np.ndarray) -> dict[str, float]:
    """Chamfer distances of visible lines, hidden lines and all lines apart [px]."""
    return {
        "visible": chamfer_distance(a_visible, b_visible),
        "hidden": chamfer_distance(a_hidden, b_hidden),
        "all": chamfer_distance(a_visible | a_hidden, b_visible | b_hidden),
    }


def line_iou(a: np.ndarray, b: np.ndarray, tolerance_px: float = 2.0) -> float:
    """Line IoU within a tolerance band.

    m_A = #{a in A : DT_B(a) <= tol}, m_B = #{b in B : DT_A(b) <= tol}, m = (m_A + m_B) / 2;
        IoU_tol = m / (|A| + |B| - m).
    With tol = 0 this is the plain IoU |A n B| / |A u B|; 1 for equal drawings (also both blank).
    """
    a, b = _check(a, b)
    if not a.any() and not b.any():
        return 1.0
    if not a.any() or not b.any():
        return 0.0
    m = 0.5 * ((directed_chamfer(a, b) <= tolerance_px).sum() + (directed_chamfer(b, a) <= tolerance_px).sum())
    return float(m / (a.sum() + b.sum() - m))


def skeleton_chamfer(a: np.ndarray, b: np.ndarray) -> float:
    """Symmetric chamfer distance between the one-pixel skeletons of two line masks [px]:
    chamfer(skel(A), skel(B)). Insensitive to line width, so drawings from different renderers
    compare alike."""
    from skimage.morphology import skeletonize

    a, b = _check(a, b)
    return chamfer_distance(skeletonize(a), skeletonize(b))


def moved_part_distance(
    goal_dt: np.ndarray, goal_moved: np.ndarray, drawing_lines: np.ndarray, drawing_moved: np.ndarray,
    reverse_cap: float | None = None,
) -> float:  # fmt: skip
    """The drawing distance that weighs the moved part [px].

    With M the moved part's lines in the drawing C, U the goal sketch's lines that no placed part
    explains, DT_G and DT_C the distance transforms of the goal's and the drawing's lines:
        d = mean of the pooled {DT_G(m) : m in M} u {min(DT_C(u), cap) : u in U}.
    Lines of the placed parts cancel (they are in both drawings); the image diagonal when the
    moved part draws no line. `reverse_cap` (None: no cap) [px]: where the sketch also holds
    parts not placed yet (a step adding several), their lines add the cap wherever the moved
    part is, instead of pulling it towards them.
    """
    if not drawing_moved.any():
        return float(np.hypot(*drawing_lines.shape))
    dt_c = distance_to_lines(drawing_lines)[goal_moved]
    if reverse_cap is not None:
        dt_c = np.minimum(dt_c, reverse_cap)
    return float(np.concatenate([goal_dt[drawing_moved], dt_c]).mean())
