"""The in-plane shift of a part's lines that best matches a sketch: every pixel shift at once.

An orthographic drawing moves with the part: translating the part in the drawing plane by
s = (rows, cols) pixels translates its lines by s (hidden-line changes aside), so one drawing of
the part and two correlations score it everywhere in the plane (`ShiftSearch`).
"""

from __future__ import annotations

import cv2
import numpy as np

from sketch2pose.drawing.distance import distance_to_lines
from sketch2pose.errors import Sketch2PoseError

AT_CHUNK_PIXELS = 4_000_000  # `ShiftSearch.at` evaluates shifts x pixels in blocks of about this many


def _correlate(
    image: np.ndarray, mask: np.ndarray, row0: int, col0: int, n_rows: int, n_cols: int, k: int, blocks=None
) -> np.ndarray:
    """C[a, b] = sum over the mask's pixels (r, c) of image[r + row0 + k a, c + col0 + k b], for
    a < n_rows, b < n_cols (the image must hold every index used).

    Why not an FFT of the whole mask: the mask's lines fill a small box; OpenCV's template
    matching (float32, its own DFT) correlates with that box alone, several times faster. The
    sums are approximate at float32 precision: they rank shifts, the best are recomputed exactly.
    With k > 1 the mask's pixels are counted per k x k block and the image averaged over the same
    blocks (about k^2 times cheaper): exact for an image constant on blocks, and a distance
    transform (1-Lipschitz) is off by under k px a pixel, enough to rank where to look closer.
    `blocks`, when given, holds the image's block means for each phase (`_block_means`)."""
    rows, cols = np.nonzero(mask)
    r0, c0 = int(rows.min()), int(cols.min())
    templ = _block_sum(mask[r0 : rows.max() + 1, c0 : cols.max() + 1].astype(np.float32), k)
    t_h, t_w = templ.shape
    i0, j0 = row0 + r0, col0 + c0
    if blocks is not None:
        img = blocks[i0 % k][j0 % k][i0 // k : i0 // k + t_h + n_rows - 1, j0 // k : j0 // k + t_w + n_cols - 1]
    else:
        img = image[i0 : i0 + k * (t_h + n_rows - 1), j0 : j0 + k * (t_w + n_cols - 1)].astype(np.float32)
        img = _block_sum(img, k) * np.float32(1.0 / (k * k)) if k > 1 else img
    return cv2.matchTemplate(img, templ, cv2.TM_CCORR).astype(np.float64)


def _block_means(image: np.ndarray, k: int) -> list[list[np.ndarray]]:
    """[p][q]: the float32 means of image[p:, q:] over k x k blocks, for each phase p, q < k."""
    a = image.astype(np.float32)
    return [[_block_sum(a[p:, q:], k) * np.float32(1.0 / (k * k)) for q in range(k)] for p in range(k)]


def _block_sum(a: np.ndarray, k: int) -> np.ndarray:
    """Sums over k x k blocks (the array padded with zeros to a multiple of k)."""
    if k == 1:
        return a
    h, w = a.shape
    if h % k or w % k:
        a = np.pad(a, ((0, -h % k), (0, -w % k)))
    return sum(a[i::k, j::k] for i in range(k) for j in range(k))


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


def shift_step(shape: tuple[int, ...]) -> int:
    """The shift search's block size for a sketch of this shape [px]: every other shift from
    160 px up (its finds walked to the exact minimum; about 4x cheaper), every shift below, where
    a part's lines are few and a block would blur them."""
    return 2 if min(shape) >= 160 else 1


class ShiftSearch:
    """The shifts of a moved part's lines that best match a goal sketch, for one goal and many
    drawings of the part (the goal's padded distance map made once).

    With M the moved part's lines, U the goal lines no placed part explains and DT_G, DT_M, DT_P
    the distance transforms of the goal's, the moved part's and the placed parts' lines,
    `distance.moved_part_distance` of the part shifted by s = (rows, cols) [px] is
        d(s) = mean of the pooled {DT_G(m + s) : m in M} u {min(DT_P(u), DT_M(u - s)) : u in U}.
    Moved lines leaving the image count as the goal's largest distance.
    """

    def __init__(
        self, goal_dt: np.ndarray, goal_moved: np.ndarray, placed_dt: np.ndarray | None = None, step: int = 1,
        reverse_cap: float | None = None,
    ) -> None:  # fmt: skip
        """goal_dt: DT_G (H, W) [px]; goal_moved: U (H, W) bool; placed_dt: DT_P, or None when
        no part is placed; step: the correlations' block size k (1: every shift, exact ranking;
        2: every other shift, about 4x cheaper, each find walked to its exact local minimum);
        reverse_cap: the U term's distances capped there [px] (`moved_part_distance`; None: not)."""
        self.cap = reverse_cap
        g_dt = np.asarray(goal_dt, np.float64)
        self.u = np.asarray(goal_moved, bool)
        if g_dt.ndim != 2 or self.u.shape != g_dt.shape:
            raise Sketch2PoseError(f"goal distance and lines must be 2-D of one shape, got {g_dt.shape} and {self.u.shape}")
        if step < 1:
            raise Sketch2PoseError(f"step must be a whole number of pixels >= 1, got {step}")
        self.shape, self.k = g_dt.shape, int(step)
        h, w = self.shape
        self.far = float(np.nanmax(np.where(np.isfinite(g_dt), g_dt, np.nan)))
        # k more rows and columns: the coarse grid's blocks reach past the last shift
        finite = np.where(np.isfinite(g_dt), g_dt, self.far)
        self.g_pad = np.pad(finite, ((h, h + self.k), (w, w + self.k)), constant_values=self.far)
        self.g_blocks = _block_means(self.g_pad, self.k) if self.k > 1 else [[self.g_pad.astype(np.float32)]]
        ur, uc = np.nonzero(self.u)
        self.u_box = (int(ur.min()), int(ur.max()), int(uc.min()), int(uc.max())) if len(ur) else None
        self.u_pixels = (ur, uc)
        self.u_placed_dt = None if placed_dt is None else np.asarray(placed_dt, np.float64)[ur, uc]
        if self.cap is not None:
            cap = np.full(len(ur), float(self.cap))
            self.u_placed_dt = cap if self.u_placed_dt is None else np.minimum(self.u_placed_dt, cap)

    def search(self, moved_lines: np.ndarray, top: int = 5, radius: int = 3, subpixel: bool = False) -> list[tuple[float, tuple]]:
        """[(d(s), s)] at the `top` best local minima of d (at least `radius` px apart), best
        first, among the shifts that keep M's box within the image grown by a quarter of its size;
        with `subpixel`, each s moved to where a V fitted to d along each axis through s and its
        two neighbours is lowest (within half a pixel; d stays the value at the whole pixel).
        All shifts at once by two correlations of the terms without DT_P, then d(s) exactly where
        they are lowest (with step k > 1, walked downhill on d itself one pixel at a time)."""
        m = np.asarray(moved_lines, bool)
        if m.shape != self.shape:
            raise Sketch2PoseError(f"the moved lines are {m.shape}, the goal {self.shape}")
        if not m.any():
            raise Sketch2PoseError("the moved part draws no line: nothing to shift")
        (h, w), k, g_pad = self.shape, self.k, self.g_pad
        mr, mc = np.nonzero(m)
        mr_, mc_ = h // 4, w // 4  # margins [px]
        lo_r, hi_r = max(-h, -int(mr.min()) - mr_), min(h, h - int(mr.max()) - 1 + mr_)
        lo_c, hi_c = max(-w, -int(mc.min()) - mc_), min(w, w - int(mc.max()) - 1 + mc_)
        # the coarse grid's shifts s = lo + k a: the range rounded up to whole steps
        hi_r, hi_c = lo_r + k * -(-(hi_r - lo_r) // k), lo_c + k * -(-(hi_c - lo_c) // k)
        n_r, n_c = (hi_r - lo_r) // k + 1, (hi_c - lo_c) // k + 1
        # F[a, b] = sum_m DT_G(m + s), s = (lo_r + k a, lo_c + k b).
        approx = _correlate(g_pad, m, h + lo_r, w + lo_c, n_r, n_c, k, self.g_blocks)
        dm, a0, b0, exact, _ = self._exact(m, lo_r, hi_r, lo_c, hi_c)
        if dm is not None:
            # Correlating gives sum_u DT_M(u + (h, w) - s) at index (hi - s); the flip maps it to s - lo.
            approx += _correlate(dm, self.u, h - hi_r - a0, w - hi_c - b0, n_r, n_c, k)[::-1, ::-1]

        seen: dict[tuple[int, int], float] = {}  # d(s) of every shift evaluated
        ends: dict[tuple[int, int], float] = {}
        for i, j in _lowest(approx, max(1, -(-radius // k)), top):
            s = (lo_r + k * i, lo_c + k * j)
            d = seen[s] = seen.get(s, exact(*s))
            while k > 1:  # downhill one pixel at a time, within the range searched
                near = [(s[0] + a, s[1] + b) for a in (-1, 0, 1) for b in (-1, 0, 1) if a or b]
                near = [t for t in near if lo_r <= t[0] <= hi_r and lo_c <= t[1] <= hi_c]
                for t in near:
                    if t not in seen:
                        seen[t] = exact(*t)
                best = min(near, key=seen.__getitem__, default=s)
                if seen[best] >= d:
                    break
                s, d = best, seen[best]
            ends[s] = d  # walks that meet end once
        found = sorted(((d, s) for s, d in ends.items()), key=lambda x: x[0])
        if not subpixel:
            return found

        def value(t: tuple[int, int]) -> float:
            if t not in seen:
                seen[t] = exact(*t)
            return seen[t]

        out = []
        for d, (i, j) in found:
            # d is V-shaped about its minimum (a mean of distances): the V through the three
            # values on each axis puts the minimum within half a pixel. At the edge of the range
            # searched (where the padded maps end) the shift stays whole on that axis.
            offset = []
            for before, after, ok in (
                ((i - 1, j), (i + 1, j), lo_r < i < hi_r),
                ((i, j - 1), (i, j + 1), lo_c < j < hi_c),
            ):
                a, b = (value(before), value(after)) if ok else (d, d)
                rise = max(a, b) - d
                offset.append(0.0 if rise <= 1e-12 else float(np.clip(0.5 * (a - b) / rise, -0.5, 0.5)))
            out.append((d, (i + offset[0], j + offset[1])))
        return out

    def at(self, moved_lines: np.ndarray, shifts: list[tuple[int, int]]) -> list[float]:
        """d(s) [px] at each whole-pixel shift s = (rows, cols) of `shifts` (a slide along a line,
        say), exactly."""
        m = np.asarray(moved_lines, bool)
        if m.shape != self.shape or not m.any():
            raise Sketch2PoseError(f"the moved lines must be a non-empty {self.shape} mask")
        h, w = self.shape
        s = np.clip(np.asarray(shifts, np.int64).reshape(-1, 2), (-h, -w), (h, w))
        if len(s) == 0:
            return []
        lo_r, hi_r, lo_c, hi_c = int(s[:, 0].min()), int(s[:, 0].max()), int(s[:, 1].min()), int(s[:, 1].max())
        many = self._exact(m, lo_r, hi_r, lo_c, hi_c)[4]
        return many(s[:, 0], s[:, 1]).tolist()

    def _exact(self, m: np.ndarray, lo_r: int, hi_r: int, lo_c: int, hi_c: int):
        """(DT_M's box or None, its row and column offsets, d(s) for one whole-pixel s in the
        range, and d at many: arrays of rows and columns in the range -> array of d)."""
        (h, w), k, g_pad = self.shape, self.k, self.g_pad
        mr, mc = np.nonzero(m)
        # DT_M on the padded canvas (M at (h, w)), held as its box [a0:a1, b0:b1] only
        dm, a0, b0 = None, 0, 0
        if self.u_box is not None:
            # DT_M is read only where u - s falls for the shifts searched: computed on that box
            # (and M's own, so that every line of M is in it), not on the whole padded canvas.
            u0, u1, v0, v1 = self.u_box
            a0, a1 = min(h - hi_r + u0, h + int(mr.min())), max(h - lo_r + u1 + 1, h + int(mr.max()) + 1) + 2 * k
            b0, b1 = min(w - hi_c + v0, w + int(mc.min())), max(w - lo_c + v1 + 1, w + int(mc.max()) + 1) + 2 * k
            m_box = np.zeros((a1 - a0, b1 - b0), bool)
            m_box[mr + h - a0, mc + w - b0] = True
            dm = distance_to_lines(m_box)
            if self.cap is not None:
                dm = np.minimum(dm, np.float32(self.cap))  # the correlation sums the capped U term too
        # d(s) by flat indices: g_pad is `far` wherever a shifted line leaves the image
        g_flat = g_pad.ravel()
        dm_flat = np.zeros(1) if dm is None else dm.ravel()
        g_w, dm_w = g_pad.shape[1], (1 if dm is None else dm.shape[1])
        ur, uc = self.u_pixels
        m_at, u_at = (mr + h) * g_w + mc + w, (ur + h - a0) * dm_w + uc + w - b0
        count = len(m_at) + len(u_at)

        def exact(dr: int, dc: int) -> float:
            rev = dm_flat.take(u_at - (dr * dm_w + dc))
            if self.u_placed_dt is not None:
                rev = np.minimum(rev, self.u_placed_dt)
            return float((g_flat.take(m_at + (dr * g_w + dc)).sum() + rev.sum()) / count)

        def many(dr: np.ndarray, dc: np.ndarray) -> np.ndarray:
            out = np.empty(len(dr))
            chunk = max(1, AT_CHUNK_PIXELS // max(1, count))  # shifts at a time: a bounded (shifts, pixels) block
            for i in range(0, len(dr), chunk):
                r, c = dr[i : i + chunk, None], dc[i : i + chunk, None]
                rev = dm_flat.take(u_at[None, :] - (r * dm_w + c))
                if self.u_placed_dt is not None:
                    rev = np.minimum(rev, self.u_placed_dt[None, :])
                out[i : i + chunk] = (g_flat.take(m_at[None, :] + (r * g_w + c)).sum(1) + rev.sum(1)) / count
            return out

        return dm, a0, b0, exact, many


def shifted_moved_distance(
    goal_dt: np.ndarray,
    goal_moved: np.ndarray,
    moved_lines: np.ndarray,
    placed_dt: np.ndarray | None = None,
    top: int = 5,
    radius: int = 3,
    step: int = 1,
) -> list[tuple[float, tuple[int, int]]]:
    """`ShiftSearch(goal_dt, goal_moved, placed_dt, step).search(moved_lines, top, radius)`: the
    in-plane shifts (rows, cols) [px] of the moved part's lines that best match the goal, with
    their drawing distance d [px], best first."""
    return ShiftSearch(goal_dt, goal_moved, placed_dt, step).search(moved_lines, top, radius)
