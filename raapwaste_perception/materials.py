"""Material classes of the sorting cell and the mapping from classifier labels onto them."""

from __future__ import annotations

from collections.abc import Mapping
from enum import Enum


class Material(Enum):
    """Material class of a detected object, as sorted into bins."""

    STONE = 'stone'
    """Mineral CDW: concrete, brick, tiles, natural stone."""
    WOOD = 'wood'
    """Timber, boards, chipboard."""
    PLASTIC = 'plastic'
    """Plastics and rubber."""
    UNKNOWN = 'unknown'
    """The classifier was not confident enough (or the label is not known)."""


DEFAULT_LABEL_MAP: Mapping[str, Material] = {
    'stone': Material.STONE, 'concrete': Material.STONE, 'brick': Material.STONE,
    'wood': Material.WOOD, 'plastic': Material.PLASTIC, 'rubber': Material.PLASTIC,
}
"""Classifier label -> sorting class; labels not listed map to ``UNKNOWN``."""


def material_from_label(label: str,
                        label_map: Mapping[str, Material] = DEFAULT_LABEL_MAP) -> Material:
    """The sorting class of a classifier label, ``UNKNOWN`` for labels not in the map."""
    return label_map.get(label.strip().lower(), Material.UNKNOWN)
