"""The material classes of the cell: what the sim spawns, perception answers and bins hold.

One enum for every package. :data:`SORTED_MATERIALS` are the classes the cell sorts into bins
(a cell's ``material_bins`` names them, ``config/cells/``); ``Material.UNKNOWN`` is perception's
answer when the classifier is not confident, and the messages carry it as ``'unknown'``. It is
a member, not ``None``, so that a detection or a grasp has one material type whichever the
answer, and a message's string maps back to a member. Nothing physical is unknown: the sim
spawns, and the metrics count, the sorted materials only, so code that means "every material"
iterates :data:`SORTED_MATERIALS`, never ``Material`` itself.
"""

from __future__ import annotations

from enum import Enum


class Material(Enum):
    """A CDW material class."""

    STONE = 'stone'
    """Mineral CDW: crushed stone, brick, tiles and concrete rubble."""
    WOOD = 'wood'
    """Demolition timber: planks, beams, boards, chipboard."""
    PLASTIC = 'plastic'
    """Plastics and rubber: pipes, foils, profiles (PE, PP, PVC)."""
    UNKNOWN = 'unknown'
    """Perception's answer when the classifier is not confident (or the label is not known)."""


SORTED_MATERIALS: tuple[Material, ...] = (Material.STONE, Material.WOOD, Material.PLASTIC)
"""The materials the cell sorts into bins, in declaration order: every one but ``UNKNOWN``."""


def parse_material(name: str) -> Material:
    """The sorted :class:`Material` called ``name`` (case-insensitive).

    Raises:
        ValueError: ``name`` is not one of :data:`SORTED_MATERIALS`.
    """
    try:
        material = Material(name.strip().lower())
    except ValueError:
        material = Material.UNKNOWN
    if material not in SORTED_MATERIALS:
        allowed = ', '.join(m.value for m in SORTED_MATERIALS)
        raise ValueError(f'unknown material {name!r}; allowed: {allowed}')
    return material
