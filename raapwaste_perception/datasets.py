"""Readers for evaluation datasets kept outside the package (never copied into it).

``cdw_stacked``: 25 real top-view images of CDW (concrete, brick, wood, rubber) on a dark belt
with hand-drawn LabelMe polygons; CC BY-NC-SA 4.0, see the folder's README. Found at
``$RAAPWASTE_CDW_STACKED`` or ``<repo>/../shared/datasets/cdw_stacked``.
"""

from __future__ import annotations

import json
import os
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
from numpy.typing import NDArray

from raapwaste_perception.errors import DatasetError
from raapwaste_runtime.paths import REPO

FloatArray = NDArray[np.float64]

CDW_MM_PER_PX = 1.0
"""Assumed pixel scale of cdw_stacked: its largest brick piece spans 236 x 109 px, a standard
brick is 240 x 115 mm, so about 1.0 mm per pixel (0.95-1.02)."""

CDW_FEATURE_SCALE = 0.5
"""Crop scale of the classifier's features on cdw_stacked: 2 mm per pixel of texture."""


def cdw_stacked_path() -> Path:
    """Where the cdw_stacked folder is expected (it may be absent)."""
    env = os.environ.get('RAAPWASTE_CDW_STACKED')
    if env:
        return Path(env)
    return REPO.parent / 'shared' / 'datasets' / 'cdw_stacked'


@dataclass(frozen=True)
class LabelledPolygon:
    """One hand-drawn object outline, pixel coordinates (u, v)."""

    label: str
    points_px: FloatArray


@dataclass(frozen=True)
class LabelledImage:
    """One image (BGR) and its polygons."""

    name: str
    image: NDArray[np.uint8]
    polygons: tuple[LabelledPolygon, ...]


def load_cdw_stacked(root: Path | None = None) -> list[LabelledImage]:
    """All images of the set, sorted by name.

    Raises:
        DatasetError: When the folder or a file is missing or unreadable.
    """
    root = root or cdw_stacked_path()
    labels_dir = root / 'labels'
    if not labels_dir.is_dir():
        raise DatasetError(f'cdw_stacked not found at {root}')
    return list(_iter_images(root, sorted(labels_dir.glob('*.json'))))


def _iter_images(root: Path, files: list[Path]) -> Iterator[LabelledImage]:
    for f in files:
        try:
            doc = json.loads(f.read_text())
            polys = tuple(LabelledPolygon(s['label'].strip().lower(),
                                          np.asarray(s['points'], dtype=np.float64))
                          for s in doc['shapes'] if s.get('shape_type') == 'polygon')
        except (OSError, ValueError, KeyError) as exc:
            raise DatasetError(f'cannot read {f}: {exc}') from exc
        image = cv2.imread(str(root / 'images' / f'{f.stem}.png'), cv2.IMREAD_COLOR)
        if image is None:
            raise DatasetError(f'image of {f} not readable')
        yield LabelledImage(name=f.stem, image=image, polygons=polys)


def polygon_mask(points_px: FloatArray, shape: tuple[int, int]) -> NDArray[np.bool_]:
    """Full-image boolean mask of a polygon."""
    mask = np.zeros(shape, np.uint8)
    cv2.fillPoly(mask, [np.round(points_px).astype(np.int32)], 1)
    return mask.astype(bool)
