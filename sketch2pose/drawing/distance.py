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
    goal_dt: np.ndarray, goal_moved: np.ndarray, drawing_lines: np.ndarray, drawing_moved: np.ndarray
) -> float:
    """The drawing distance that weighs the moved part [px].

    With M the moved part's lines in the drawing C, U the goal sketch's lines that no placed part
    explains, DT_G and DT_C the distance transforms of the goal's and the drawing's lines:
        d = mean of the pooled {DT_G(m) : m in M} u {DT_C(u) : u in U}.
    Lines of the placed parts cancel (they are in both drawings); the image diagonal when the
    moved part draws no line.
    """
    if not drawing_moved.any():
        return float(np.hypot(*drawing_lines.shape))
    dt_c = distance_to_lines(drawing_lines)
    return float(np.concatenate([goal_dt[drawing_moved], dt_c[goal_moved]]).mean())


def _correlate(image: np.ndarray, mask: np.ndarray, row0: int, col0: int, n_rows: int, n_cols: int) -> np.ndarray:
    """C[a, b] = sum over the mask's pixels (r, c) of image[r + row0 + a, c + col0 + b], for
    a < n_rows, b < n_cols (the image must hold every index used).

    Why not an FFT of the whole mask: the mask's lines fill a small box; OpenCV's template
    matching (float32, its own DFT) correlates with that box alone, several times faster. The
    sums are approximate at float32 precision: they rank shifts, the best are recomputed exactly."""
    rows, cols = np.nonzero(mask)
    r0, r1, c0, c1 = rows.min(), rows.max() + 1, cols.min(), cols.max() + 1
    templ = mask[r0:r1, c0:c1].astype(np.float32)
    img = image[row0 + r0 : row0 + r1 + n_rows - 1, col0 + c0 : col0 + c1 + n_cols - 1].astype(np.float32)
    return cv2.matchTemplate(img, templ, cv2.TM_CCORR).astype(np.float64)


def _lowest(values: np.ndarray, radius: int, top: int) -> list[tuple[int, int]]:
    """Indices of the `top` lowest values at least `radius` apart (Chebyshev), lowest first: the
    lowest value, then the lowest outside the windows of those taken (the greedy walk up the
    sorted values, without sorting them)."""
    v = values.astype(np.float64, copy=True)
    picks: list[tuple[int, int]] = []
    for _ in range(top):
        f = int(np.argmin(v))
        if not np.isfinite(v.flat[f]):
            break
        i, j = np.unravel_index(f, v.shape)
        picks.append((int(i), int(j)))
        v[max(0, i - radius + 1) : i + radius, max(0, j - radius + 1) : j + radius] = np.inf
    return picks


def shifted_moved_distance(
    goal_dt: np.ndarray,
    goal_moved: np.ndarray,
    moved_lines: np.ndarray,
    placed_dt: np.ndarray | None = None,
    top: int = 5,
    radius: int = 3,
) -> list[tuple[float, tuple[int, int]]]:
    """The in-plane shifts of the moved part's lines that best match the goal [px].

    An orthographic drawing moves with the part: translating the part in the drawing plane by
    s = (rows, cols) pixels translates its lines M by s (hidden-line changes aside). For every s,
    with U the goal lines no placed part explains and DT_G, DT_M, DT_P the distance transforms of
    the goal's, the moved part's and the placed parts' lines, `moved_part_distance` is
        d(s) = mean of the pooled {DT_G(m + s) : m in M} u {min(DT_P(u), DT_M(u - s)) : u in U}.
    All shifts at once (those keeping M's box within the image grown by a quarter) by two
    correlations of the terms without DT_P (moved lines leaving the image count as the largest
    goal distance); then d(s) exactly at the `top` best local minima (at least `radius` px apart).
    Returns [(d, (rows, cols))], best first.
    """
    g_dt = np.asarray(goal_dt, np.float64)
    m = np.asarray(moved_lines, bool)
    u = np.asarray(goal_moved, bool)
    if not m.any():
        raise Sketch2PoseError("the moved part draws no line: nothing to shift")
    h, w = m.shape
    far = float(np.nanmax(np.where(np.isfinite(g_dt), g_dt, np.nan)))
    g_pad = np.pad(np.where(np.isfinite(g_dt), g_dt, far), ((h, h), (w, w)), constant_values=far)
    # The shifts searched keep the moved lines' box within the image grown by a quarter of its size.
    rows, cols = np.nonzero(m)
    mr_, mc_ = h // 4, w // 4  # margins [px]
    lo_r, hi_r = max(-h, -int(rows.min()) - mr_), min(h, h - int(rows.max()) - 1 + mr_)
    lo_c, hi_c = max(-w, -int(cols.min()) - mc_), min(w, w - int(cols.max()) - 1 + mc_)
    n_r, n_c = hi_r - lo_r + 1, hi_c - lo_c + 1
    # F[a, b] = sum_m DT_G(m + s), s = (lo_r + a, lo_c + b).
    forward = _correlate(g_pad, m, h + lo_r, w + lo_c, n_r, n_c)
    m_pad = np.zeros((3 * h, 3 * w), bool)
    m_pad[h : 2 * h, w : 2 * w] = m
    dm_pad = np.zeros((3 * h, 3 * w))
    if u.any():
        # DT_M is read only where u - s falls for the shifts searched: computed on that box (and
        # M's own, so that every line of M is in it), not on the whole padded canvas.
        u_r, u_c = np.nonzero(u)
        a0, a1 = min(h - hi_r + int(u_r.min()), h + int(rows.min())), max(h - lo_r + int(u_r.max()) + 1, h + int(rows.max()) + 1)
        b0, b1 = min(w - hi_c + int(u_c.min()), w + int(cols.min())), max(w - lo_c + int(u_c.max()) + 1, w + int(cols.max()) + 1)
        dm_pad[a0:a1, b0:b1] = distance_to_lines(m_pad[a0:a1, b0:b1])
        # Correlating gives sum_u DT_M(u + (h, w) - s) at index (hi - s); the flip maps it to s - lo.
        reverse = _correlate(dm_pad, u, h - hi_r, w - hi_c, n_r, n_c)[::-1, ::-1]
    else:
        reverse = np.zeros_like(forward)
    approx = (forward + reverse) / (m.sum() + u.sum())
    picks = [(i + lo_r + h, j + lo_c + w) for i, j in _lowest(approx, radius, top)]
    mr, mc = np.nonzero(m)
    ur, uc = np.nonzero(u)
    out = []
    for i, j in picks:
        dr, dc = i - h, j - w
        r, c = mr + dr, mc + dc
        inside = (r >= 0) & (r < h) & (c >= 0) & (c < w)
        fwd = np.where(inside, g_pad[r + h, c + w], far)
        rev = dm_pad[ur - dr + h, uc - dc + w]
        if placed_dt is not None:
            rev = np.minimum(rev, np.asarray(placed_dt, np.float64)[ur, uc])
        out.append((float(np.concatenate([fwd, rev]).mean()), (dr, dc)))
    out.sort(key=lambda x: x[0])
    return out
