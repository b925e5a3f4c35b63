"""Is a cell a cell an integrator could build around a robot? The checks of a layout.

A cell (``config/cells/<name>.yaml``) passes for a robot when:

- every sorted material has a bin of its own (the material -> bin map, one bin per material);
- every bin opens upwards and its opening holds the largest piece (:data:`LARGEST_PIECE_M`)
  with :data:`OPENING_MARGIN_M` to spare on each side;
- no bin lies over the belt: its footprint is :data:`CLEARANCE_M` off the belt's width;
- every bin is :data:`CLEARANCE_M` clear of the belt, the cell's fixed frames, the robot's
  stand and the other bins;
- the robot has a place configuration for every bin, within its joint limits, whose TCP lies
  over the bin's opening and above its rim, and which is collision-free with the whole cell.

:func:`place_configuration` computes the configuration above a bin for a cell file (the
``place_configurations`` of a new cell): run ``python -m raapwaste_robots.cell_check --robot R
--cell C`` to print them and the problems found. Pure code, no rclpy.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from dataclasses import dataclass

import fcl
import numpy as np

from raapwaste_robots.collision import CollisionWorld, _geometry, _transform
from raapwaste_robots.loader import load_cell, load_robot
from raapwaste_robots.materials import SORTED_MATERIALS
from raapwaste_robots.model import (
    CellDescription,
    CollisionShape,
    FloatArray,
    RobotConfigError,
    RobotModel,
)

LARGEST_PIECE_M = 0.15
"""The largest dimension of a piece (the sim's ``spawn.size_max_m``, the design's 150 mm)."""
OPENING_MARGIN_M = 0.02
"""Room each side of the largest piece in a bin's opening."""
CLEARANCE_M = 0.01
"""Least gap between a bin and anything fixed: a real cell is built to a tolerance."""
UPRIGHT_TOL = 1e-6
"""Largest tilt of a bin's z axis from the vertical (cosine shortfall)."""


@dataclass(frozen=True)
class CellProblem:
    """One thing wrong with a cell for a robot: which part, and what."""

    part: str
    detail: str

    def __str__(self) -> str:
        return f'{self.part}: {self.detail}'


def _bins_by_material(cell: CellDescription) -> list[CellProblem]:
    problems = []
    used: dict[str, str] = {}
    for material in SORTED_MATERIALS:
        name = cell.material_bins.get(material.value)
        if name is None or name not in cell.bins:
            problems.append(CellProblem(material.value, f'no bin (material_bins: '
                                                        f'{cell.material_bins})'))
        elif name in used:
            problems.append(CellProblem(material.value, f'shares {name} with {used[name]}'))
        else:
            used[name] = material.value
    return problems


def _bin_shape(cell: CellDescription, name: str) -> list[CollisionShape]:
    return [s for s in cell.static if s.name.split('#')[0] == name]


def _footprint(cell: CellDescription, name: str) -> tuple[FloatArray, FloatArray]:
    """The axis-aligned xy extent (min, max) of a bin's outer box."""
    pose, size = cell.bins[name], cell.bin_sizes_m[name]
    half = np.abs(pose[:2, :2]) @ (size[:2] / 2)
    return pose[:2, 3] - half, pose[:2, 3] + half


def _bin_geometry(cell: CellDescription) -> list[CellProblem]:
    problems = []
    belt_half = cell.belt_width_m / 2
    for name, pose in cell.bins.items():
        if pose[2, 2] < 1.0 - UPRIGHT_TOL:
            tilt_deg = np.degrees(np.arccos(np.clip(pose[2, 2], -1.0, 1.0)))
            problems.append(CellProblem(name, f'opening tilted {tilt_deg:.1f} deg from up'))
        size, opening = cell.bin_sizes_m[name], cell.bin_opening_m(name)
        need = LARGEST_PIECE_M + 2 * OPENING_MARGIN_M
        if opening.min() < need:
            problems.append(CellProblem(name, f'opening {opening[0]:.3f} x {opening[1]:.3f} m '
                                              f'< {need:.3f} m (largest piece + margins)'))
        if size[2] < LARGEST_PIECE_M:
            problems.append(CellProblem(name, f'depth {size[2]:.3f} m < the largest piece'))
        low, high = _footprint(cell, name)
        if low[1] < belt_half + CLEARANCE_M and high[1] > -belt_half - CLEARANCE_M:
            problems.append(CellProblem(name, f'over the belt (or nearer than {CLEARANCE_M} m): y '
                                              f'{low[1]:.3f} .. {high[1]:.3f} m '
                                              f'within the belt +-{belt_half:.3f} m'))
    return problems


def _collides(a: CollisionShape, b: CollisionShape) -> bool:
    """True when the two shapes are closer than :data:`CLEARANCE_M` (or touch)."""
    request, result = fcl.DistanceRequest(), fcl.DistanceResult()
    distance = fcl.distance(fcl.CollisionObject(_geometry(a), _transform(a.conveyor_T_shape)),
                            fcl.CollisionObject(_geometry(b), _transform(b.conveyor_T_shape)),
                            request, result)
    return bool(distance < CLEARANCE_M - 1e-9)


def _clearances(cell: CellDescription, robot: RobotModel) -> list[CellProblem]:
    """Bins against the belt, fixed frames, the stand and one another."""
    stand = tuple(getattr(getattr(robot, 'spec', None), 'stand', ()))
    problems = []
    others = [s for s in cell.static if s.name.split('#')[0] not in cell.bins] + list(stand)
    names = list(cell.bins)
    for i, name in enumerate(names):
        walls = _bin_shape(cell, name)
        for shape in others:
            if any(_collides(w, shape) for w in walls):
                problems.append(CellProblem(name, f'touches {shape.name} (or is nearer than '
                                                  f'{CLEARANCE_M} m)'))
        for other in names[i + 1:]:
            if any(_collides(w, o) for w in walls for o in _bin_shape(cell, other)):
                problems.append(CellProblem(name, f'touches {other} (or is nearer than '
                                                  f'{CLEARANCE_M} m)'))
    return problems


def _places(cell: CellDescription, robot: RobotModel) -> list[CellProblem]:
    problems = []
    world = CollisionWorld(cell, robot)
    for name, pose in cell.bins.items():
        q = robot.place_configurations.get(name)
        if q is None:
            problems.append(CellProblem(name, f'no place configuration for {robot.name}'))
            continue
        if not robot.limits.within(q):
            problems.append(CellProblem(name, 'place configuration beyond the joint limits'))
        tcp_in_bin = np.linalg.inv(pose) @ robot.fk(q)[:, 3]
        inner = cell.bin_opening_m(name) / 2
        if np.any(np.abs(tcp_in_bin[:2]) > inner - LARGEST_PIECE_M / 2):
            problems.append(CellProblem(name, f'place TCP {tcp_in_bin[:2].round(3).tolist()} m '
                                              'from the rim centre: a piece there overhangs '
                                              'the opening'))
        if tcp_in_bin[2] < LARGEST_PIECE_M:
            problems.append(CellProblem(name, f'place TCP {tcp_in_bin[2]:.3f} m above the rim: '
                                              'a held piece reaches below it'))
        check = world.check(q)
        if not check.free:
            problems.append(CellProblem(name, f'place configuration collides: {check.pair}'))
    return problems


def check_cell(cell: CellDescription, robot: RobotModel) -> list[CellProblem]:
    """Every problem of ``cell`` as a layout for ``robot`` (empty: it passes)."""
    return (_bins_by_material(cell) + _bin_geometry(cell) + _clearances(cell, robot)
            + _places(cell, robot))


def place_configuration(robot: RobotModel, cell: CellDescription, bin_name: str,
                        height_above_rim_m: float) -> FloatArray | None:
    """The joint configuration nearest home with the TCP ``height_above_rim_m`` over the centre
    of the bin's rim, the tool as at home (None: unreachable there)."""
    target = robot.fk(robot.home).copy()
    target[:3, 3] = cell.bins[bin_name][:3, 3] + np.array([0.0, 0.0, height_above_rim_m])
    result = robot.nearest_ik(target, robot.home)
    return result.solutions[0] if result.reachable else None


def main(argv: Sequence[str] | None = None) -> int:
    """Print a cell's place configurations for a robot and the problems of its layout."""
    parser = argparse.ArgumentParser(description=main.__doc__)
    parser.add_argument('--robot', required=True)
    parser.add_argument('--cell', required=True)
    parser.add_argument('--height-above-rim-m', type=float, default=0.3,
                        help='TCP height over the rim centre of the printed configurations')
    args = parser.parse_args(argv)
    cell = load_cell(name=args.cell)
    try:
        robot = load_robot(args.robot, cell=args.cell)
    except RobotConfigError:  # a new cell without them yet: the same robot, the shared cell's
        robot = load_robot(args.robot)
    print(f'        {args.robot}:')
    for name in cell.bins:
        q = place_configuration(robot, cell, name, args.height_above_rim_m)
        print(f'          {name}: ' + ('unreachable' if q is None
                                       else str(np.round(q, 4).tolist())))
    problems = check_cell(cell, robot)
    for problem in problems:
        print(f'problem: {problem}', file=sys.stderr)
    return 1 if problems else 0


if __name__ == '__main__':
    sys.exit(main())
