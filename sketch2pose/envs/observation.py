"""The observation's channels: a drawing as the network sees it."""

from __future__ import annotations

import cv2
import numpy as np


def _lines_u8(mask: np.ndarray) -> np.ndarray:
    return mask.astype(np.uint8) * 255


def observe(mask: np.ndarray, supersample: int) -> np.ndarray:
    """A channel of the observation from a drawing at render_size [uint8, 255 = line]: the mask
    itself without supersampling; else its lines widened by one observation pixel (a box of
    supersample render pixels, so a line's weight centre moves by 1 / supersample of a pixel
    with each render pixel it moves) and averaged over each supersample x supersample block."""
    u8 = _lines_u8(mask)
    if supersample == 1:
        return u8
    wide = cv2.dilate(u8, np.ones((supersample, supersample), np.uint8))
    n = mask.shape[0] // supersample
    return cv2.resize(wide, (n, n), interpolation=cv2.INTER_AREA)
