"""The physics and the look in the camera of each sorted material.

Densities (bulk solid, kg/m³), from The Engineering ToolBox, "Densities of Solids"
(https://www.engineeringtoolbox.com/density-solids-d_1265.html): granite 2691, concrete 2400,
limestone 2611, so crushed stone/concrete rubble ≈ 2600; pine 373-577, spruce 450, oak 600-900,
so construction softwood ≈ 600 (the upper end: pieces are often damp); polyethylene HDPE
941-965, polypropylene ≈ 900-910, so mixed plastic ≈ 950.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType

from raapwaste_robots.materials import Material


@dataclass(frozen=True)
class MaterialSpec:
    """Physical and visual properties of one material.

    Attributes:
        density_kg_m3: Solid density.
        rgb: Base colour, each in [0, 1]; objects jitter it by up to ``rgb_jitter``.
        rgb_jitter: Maximum per-channel colour jitter between pieces of this material.
        friction: Lateral friction coefficient against the belt.
    """

    density_kg_m3: float
    rgb: tuple[float, float, float]
    rgb_jitter: float
    friction: float


MATERIALS: Mapping[Material, MaterialSpec] = MappingProxyType({
    # Grey stone, warm brown wood, saturated blue plastic: distinct hues for a colour classifier.
    Material.STONE: MaterialSpec(2600.0, (0.55, 0.55, 0.52), 0.08, 0.7),
    Material.WOOD: MaterialSpec(600.0, (0.62, 0.42, 0.22), 0.06, 0.6),
    Material.PLASTIC: MaterialSpec(950.0, (0.15, 0.35, 0.80), 0.10, 0.4),
})
