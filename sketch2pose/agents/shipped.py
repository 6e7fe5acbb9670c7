"""Where the shipped agents live (no torch import: the solver names its default model without
loading it)."""

from __future__ import annotations

from sketch2pose.cad.library import ASSETS_DIR

DEFAULT_MODEL = ASSETS_DIR / "models" / "ppo_lstm" / "model.zip"  # the shipped coarse agent
FINE_MODEL = ASSETS_DIR / "models" / "ppo_lstm_fine" / "model.zip"  # the shipped fine stage
