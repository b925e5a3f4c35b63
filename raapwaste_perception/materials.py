"""The mapping from the classifier's labels onto the cell's material classes."""

from __future__ import annotations

from collections.abc import Mapping

from raapwaste_robots.materials import Material

DEFAULT_LABEL_MAP: Mapping[str, Material] = {
    'stone': Material.STONE, 'concrete': Material.STONE, 'brick': Material.STONE,
    'wood': Material.WOOD, 'plastic': Material.PLASTIC, 'rubber': Material.PLASTIC,
}
"""Classifier label -> sorting class; labels not listed map to ``UNKNOWN``."""


def material_from_label(label: str,
                        label_map: Mapping[str, Material] = DEFAULT_LABEL_MAP) -> Material:
    """The sorting class of a classifier label, ``UNKNOWN`` for labels not in the map."""
    return label_map.get(label.strip().lower(), Material.UNKNOWN)
