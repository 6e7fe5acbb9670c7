"""One exception family for the package; every message says what was wrong and what is expected."""

from __future__ import annotations

from collections.abc import Iterable


class Sketch2PoseError(ValueError):
    """Base class of every error sketch2pose raises on bad input."""


class MeshError(Sketch2PoseError):
    """A mesh file is missing, unreadable, empty or degenerate."""


class UnitsError(Sketch2PoseError):
    """Units are missing, unknown or inconsistent."""


class CameraError(Sketch2PoseError):
    """A camera spec is incomplete or geometrically invalid."""


class SketchError(Sketch2PoseError):
    """A sketch image is missing, not an image, blank, or of the wrong size."""


class PageError(SketchError):
    """A manual page cannot be read (page number, crop, dpi, PDF) or its drawing not found on it."""


class ModelError(Sketch2PoseError):
    """A saved agent (model zip and its config.yaml) is missing, damaged or does not fit its config."""


class RenderError(Sketch2PoseError):
    """A drawing cannot be made within the renderer's limits (line samples, image size)."""


class ProblemError(Sketch2PoseError):
    """A problem or assembly file does not follow the expected format."""


def choices_message(what: str, got: object, valid: Iterable[object]) -> str:
    """Format "unknown <what> 'got'; valid choices: a, b, c"."""
    options = ", ".join(repr(v) for v in valid)
    return f"unknown {what} {got!r}; valid choices: {options}"
