"""Colour constancy against the belt, the one known reference in every frame.

A change of light or of the camera's white balance scales the three channels of every pixel
(to first order, the diagonal or von Kries model). The belt is in every frame and is the same
material all day, so dividing each channel by the belt's value in that channel and multiplying
by a fixed reference undoes the cast and the brightness change alike: after
:func:`normalise_to_belt`, the belt is :data:`REFERENCE_BELT_BGR` whatever the light, and a
piece keeps its colour relative to it. Segmentation thresholds and classifier features are
both taken on the normalised frame.

The belt's colour is the median of the pixels the segmenter did not call foreground (or, before
any segmentation, of the whole frame, since the belt covers most of the view), read on a sparse
grid: a median of ~5000 pixels moves by less than one grey level between frames.
"""

from __future__ import annotations

import cv2
import numpy as np
from numpy.typing import NDArray

UInt8Image = NDArray[np.uint8]

REFERENCE_BELT_BGR: tuple[float, float, float] = (64.0, 64.0, 64.0)
"""The belt's colour after normalisation: a neutral dark grey, about the real belt's level
(cdw_stacked's belt is 45-55 grey), so a normalised frame keeps the camera's dynamic range."""

_MIN_BELT_LEVEL = 1.0
"""A channel of the belt darker than this is treated as this (a black frame, a dead channel):
the gain stays finite."""


def belt_colour(image: UInt8Image, foreground: NDArray[np.bool_] | None = None,
                step_px: int = 8) -> NDArray[np.float64]:
    """The belt's BGR colour in ``image``: the median of the pixels outside ``foreground``
    (None: of all pixels) on a grid of ``step_px``. Falls back to all pixels when the
    foreground covers the whole grid."""
    grid = image[::step_px, ::step_px].reshape(-1, 3)
    if foreground is not None:
        keep = ~np.asarray(foreground, dtype=bool)[::step_px, ::step_px].reshape(-1)
        if keep.any():
            grid = grid[keep]
    return np.median(grid, axis=0).astype(np.float64)


def belt_gains(belt_bgr: NDArray[np.float64] | tuple[float, float, float],
               reference_bgr: tuple[float, float, float] = REFERENCE_BELT_BGR,
               ) -> NDArray[np.float64]:
    """Per-channel gains that take the belt's colour to the reference."""
    belt = np.maximum(np.asarray(belt_bgr, dtype=np.float64), _MIN_BELT_LEVEL)
    return np.asarray(reference_bgr, dtype=np.float64) / belt


def normalise_to_belt(image: UInt8Image,
                      belt_bgr: NDArray[np.float64] | tuple[float, float, float],
                      reference_bgr: tuple[float, float, float] = REFERENCE_BELT_BGR,
                      ) -> UInt8Image:
    """``image`` with each channel scaled so the belt becomes ``reference_bgr`` (saturating
    at 255)."""
    # a diagonal colour transform: one pass over the uint8 image, saturating (about 15x
    # cv2.multiply by a per-channel scalar, which converts through floating point)
    return cv2.transform(np.ascontiguousarray(image), np.diag(belt_gains(belt_bgr,
                                                                         reference_bgr)))
