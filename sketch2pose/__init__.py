"""sketch2pose: read the ISO line drawings of an assembly manual into part poses."""

from sketch2pose.gl import ensure_backend

ensure_backend()

__version__ = "0.1.0"
