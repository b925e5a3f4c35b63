"""The colours the live view and the report's pictures draw each material in (RGB, 0-1)."""

from __future__ import annotations

MATERIAL_RGB: dict[str, tuple[float, float, float]] = {
    'stone': (0.55, 0.55, 0.55), 'wood': (0.69, 0.48, 0.27), 'plastic': (0.23, 0.56, 0.84)}
UNKNOWN_RGB = (0.8, 0.2, 0.8)
"""A material without a colour of its own: loud, so it is noticed."""
