"""Pictures for people: two drawings over each other, contact sheets."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np


def overlay(reference: np.ndarray, found: np.ndarray) -> np.ndarray:
    """(H, W, 3) uint8 RGB: reference-only lines blue, found-only red, shared black, paper white.

    Both inputs are (H, W) bool line masks (True = line)."""
    ref, fnd = np.asarray(reference, bool), np.asarray(found, bool)
    if ref.shape != fnd.shape:
        raise ValueError(f"drawings differ in size: {ref.shape} vs {fnd.shape}")
    out = np.full((*ref.shape, 3), 255, np.uint8)
    out[ref & ~fnd] = (40, 90, 255)
    out[fnd & ~ref] = (230, 30, 30)
    out[ref & fnd] = (0, 0, 0)
    return out


def contact_sheet(images: Sequence[np.ndarray], columns: int = 4) -> np.ndarray:
    """Tile equal-sized grey or RGB images into one RGB image (white fill)."""
    tiles = [np.repeat(im[..., None], 3, 2) if im.ndim == 2 else im for im in images]
    h, w = tiles[0].shape[:2]
    rows = -(-len(tiles) // columns)
    sheet = np.full((rows * h, columns * w, 3), 255, np.uint8)
    for i, t in enumerate(tiles):
        r, c = divmod(i, columns)
        sheet[r * h : (r + 1) * h, c * w : (c + 1) * w] = t
    return sheet
