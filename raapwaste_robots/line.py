"""A line of robots along one belt: where each stands, and the one cell they make together.

Robot k of a line (0 = the most upstream) stands ``offset_m`` downstream of where its own cell
file and robot file put it: its stand, its bins or chutes and its place configurations move
with it. So each robot's stack (grasp generator, scheduler, executor, tree) works unchanged in
its *station frame*, the conveyor frame shifted by its offset along the belt; only the grasps
it gets are moved into that frame (x − offset), and the sim puts its body and its cell at the
offset.

The line's cell (what the sim builds) is the first robot's cell, plus every further robot's
bins and their walls, shifted, with the bin names tagged by the robot's place
(:func:`station_bin`). The belt, its frame and the camera are the first cell's: they are the
line's. Plain Python.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

import numpy as np

from raapwaste_robots.materials import SORTED_MATERIALS
from raapwaste_robots.model import CellDescription, CollisionShape, FloatArray

STATION_TAG = '@'
"""Separates a bin's name in its robot's cell from the robot's place in the line."""
LINE_SEPARATOR = ','
"""Joins the robots of a line in one value, upstream first (``delta,ur5e``)."""


def station_name(index: int, count: int) -> str:
    """The name of robot ``index`` (0 upstream) of a line of ``count``: ``robot<k>``, k from 1,
    which is its namespace in the graph; '' for a line of one (a cell: the root namespace)."""
    return f'robot{index + 1}' if count > 1 else ''


def line_members(value: str) -> tuple[str, ...]:
    """The values joined in ``value`` (``'delta, ur5e'`` → ``('delta', 'ur5e')``); one alone."""
    return tuple(v.strip() for v in str(value).split(LINE_SEPARATOR))


def station_values(value: str, count: int, name: str) -> tuple[str, ...]:
    """One value per robot of a line of ``count`` from ``value``: the same for all, or one
    each joined by commas (``robot: delta,ur5e`` with ``cell: shared`` or ``cell: delta,ur5e``).

    Raises:
        ValueError: A list of another length (the message names the parameter ``name``).
    """
    values = line_members(value)
    if len(values) == 1:
        return values * count
    if len(values) != count or not all(values):
        raise ValueError(f'{name} {value!r}: one value for every robot of the line, or one '
                         f'each joined by commas ({count} robots)')
    return values


def station_bin(name: str, index: int) -> str:
    """The name, in the line's cell, of bin ``name`` of robot ``index`` (the first robot's
    bins keep their names: a line of one is the robot's own cell)."""
    return name if index == 0 else f'{name}{STATION_TAG}{index + 1}'


def shifted(T: FloatArray, offset_m: float) -> FloatArray:
    """``T`` moved ``offset_m`` along the belt (+x of the conveyor frame)."""
    out = np.array(T, dtype=np.float64)
    out[0, 3] += offset_m
    return out


def shifted_shape(shape: CollisionShape, offset_m: float, name: str = '') -> CollisionShape:
    return dataclasses.replace(shape, name=name or shape.name,
                               conveyor_T_shape=shifted(shape.conveyor_T_shape, offset_m))


def line_cell(cells: Sequence[CellDescription], offsets_m: Sequence[float]) -> CellDescription:
    """The one cell of a line: robot k's cell ``cells[k]`` at ``offsets_m[k]``.

    Raises:
        ValueError: No cell, a count that differs from the offsets', or robots whose belt
            differs from the first's (one belt runs past all of them).
    """
    if not cells or len(cells) != len(offsets_m):
        raise ValueError(f'a line needs one offset per cell: {len(cells)} cells, '
                         f'{len(offsets_m)} offsets')
    first = cells[0]
    belt = (first.belt_x_min_m, first.belt_length_m, first.belt_width_m, first.belt_speed_mps)
    static: list[CollisionShape] = []
    bins: dict[str, FloatArray] = {}
    sizes: dict[str, FloatArray] = {}
    walls: dict[str, float] = {}
    for index, (cell, offset) in enumerate(zip(cells, offsets_m)):
        here = (cell.belt_x_min_m, cell.belt_length_m, cell.belt_width_m, cell.belt_speed_mps)
        if here != belt:
            raise ValueError(f'cell {cell.name!r} of robot {index + 1}: its belt {here} is not '
                             f"the line's {belt} (x_min, length, width, speed)")
        for name, T in cell.bins.items():
            tagged = station_bin(name, index)
            bins[tagged] = shifted(T, offset)
            if name in cell.bin_sizes_m:
                sizes[tagged] = cell.bin_sizes_m[name]
            if name in cell.bin_walls_m:
                walls[tagged] = cell.bin_walls_m[name]
        for shape in cell.static:
            owner = _bin_of(shape.name, cell)
            if owner:  # a bin's floor and walls: '<bin>#<part>'
                part = shape.name[len(owner):]
                static.append(shifted_shape(shape, offset, station_bin(owner, index) + part))
            elif index == 0:  # the belt's own frames: the first cell's are the line's
                static.append(shape)
    _refuse_overlaps(bins, sizes)
    return dataclasses.replace(first, bins=bins, static=tuple(static), bin_sizes_m=sizes,
                               bin_walls_m=walls, name='+'.join(c.name for c in cells))


def _refuse_overlaps(bins: dict[str, FloatArray], sizes: dict[str, FloatArray]) -> None:
    """Two robots' bins may not share floor space (the spacing is too small for the cells)."""
    boxes = {}
    for name, T in bins.items():
        if name in sizes:
            half = np.asarray(sizes[name][:2], dtype=np.float64) / 2.0
            boxes[name] = (T[:2, 3] - half, T[:2, 3] + half)
    names = sorted(boxes)
    for i, a in enumerate(names):
        for b in names[i + 1:]:
            (lo_a, hi_a), (lo_b, hi_b) = boxes[a], boxes[b]
            if np.all(lo_a < hi_b - 1e-9) and np.all(lo_b < hi_a - 1e-9):
                raise ValueError(f'bins {a} and {b} overlap: the robots stand too close for '
                                 'their cells (line.station_spacing_m)')


def line_material_bins(cells: Sequence[CellDescription]) -> dict[str, tuple[str, ...]]:
    """Sorted material class name → its right bins in the line's cell, one per robot (a cell
    that maps no bin to a material has it go to the bin named after it)."""
    return {m.value: tuple(station_bin(cell.material_bins.get(m.value, m.value), index)
                           for index, cell in enumerate(cells))
            for m in SORTED_MATERIALS}


def _bin_of(shape_name: str, cell: CellDescription) -> str:
    """The bin a static shape is part of ('' for the belt's and the cell's frames)."""
    owner, tag, _ = shape_name.partition('#')
    return owner if tag and owner in cell.bins else ''
