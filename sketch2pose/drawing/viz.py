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


REGION_COLOURS = {"unexplained": (240, 0, 200), "missing": (255, 140, 0)}  # magenta, orange


def mark_regions(image: np.ndarray, boxes: Sequence[tuple[str, tuple[int, int, int, int]]], pad: int = 3) -> np.ndarray:
    """A copy of an RGB overlay with each (kind, (x0, y0, x1, y1)) box [px] framed, 2 px wide:
    "unexplained" (sketch lines no part explains) magenta, "missing" (drawn lines the sketch
    lacks) orange."""
    out = np.array(image, np.uint8, copy=True)
    h, w = out.shape[:2]
    for kind, (x0, y0, x1, y1) in boxes:
        colour = REGION_COLOURS.get(kind, (240, 0, 200))
        x0, y0 = max(0, x0 - pad), max(0, y0 - pad)
        x1, y1 = min(w, x1 + pad), min(h, y1 + pad)
        for a, b in ((y0, min(y0 + 2, y1)), (max(y1 - 2, y0), y1)):
            out[a:b, x0:x1] = colour
        for a, b in ((x0, min(x0 + 2, x1)), (max(x1 - 2, x0), x1)):
            out[y0:y1, a:b] = colour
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
