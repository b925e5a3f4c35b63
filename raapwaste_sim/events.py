"""Ground truth from the sim state: per-object events and a ground-truth detector.

Nothing here trusts the planner: an object is *grasped* when the gripper really attached it in
the physics engine, *placed in bin X* when its centre came to lie inside bin X's volume, and so
on. The world feeds :class:`EventMonitor` with object positions every step; the monitor turns
them into :class:`SimEvent` transitions.

:func:`ground_truth_detections` is the clearly named stand-in for perception: detections made
from the sim state (the hull projected on the belt), not from images.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from enum import Enum
from functools import cached_property

import cv2
import numpy as np
from numpy.typing import NDArray

from raapwaste_robots.materials import Material

FloatArray = NDArray[np.float64]


class EventKind(Enum):
    """What happened to an object, by ground truth."""

    SPAWNED = 'spawned'
    """Put on the belt."""
    GRASPED = 'grasped'
    """Attached to the gripper (the paper's contact/centre or between-fingers rule held)."""
    MISSED = 'missed'
    """A grasp attempt (suction on / fingers closed) ended with nothing attached; the object is
    the nearest one to the TCP within the approach radius, or -1 when there was none."""
    RELEASED = 'released'
    """Detached from the gripper on command."""
    PLACED = 'placed'
    """Came to lie inside bin ``bin_name``."""
    DROPPED = 'dropped'
    """Reached the floor outside every bin (dropped from the gripper or knocked off the belt)."""
    LEFT_BELT = 'left_belt'
    """Rode past the belt's end unsorted."""


@dataclass(frozen=True)
class SimEvent:
    """One ground-truth event."""

    t_s: float
    kind: EventKind
    object_id: int
    material: Material | None
    position_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    bin_name: str = ''
    detail: str = ''
    robot: int = 0
    """The robot's place in the line (0 = the first) for its gripper's events."""


class ObjectPhase(Enum):
    """Where an object is, by ground truth."""

    ON_BELT = 'on_belt'
    HELD = 'held'
    FREE = 'free'
    """Released or knocked loose, not yet at rest anywhere known."""
    IN_BIN = 'in_bin'
    ON_FLOOR = 'on_floor'
    LEFT_BELT = 'left_belt'

    @property
    def terminal(self) -> bool:
        return self in (ObjectPhase.IN_BIN, ObjectPhase.ON_FLOOR, ObjectPhase.LEFT_BELT)


@dataclass(frozen=True)
class BinRegion:
    """A bin's inner volume; the frame is the centre of the bin's rim, z up (config/cells/)."""

    name: str
    conveyor_T_bin: FloatArray
    half_x_m: float
    half_y_m: float
    depth_m: float

    @cached_property
    def top_z_m(self) -> float:
        """Highest point of the rim in the conveyor frame."""
        corners = np.array([[sx * self.half_x_m, sy * self.half_y_m, 0.0]
                            for sx in (-1, 1) for sy in (-1, 1)])
        world = corners @ self.conveyor_T_bin[:3, :3].T + self.conveyor_T_bin[:3, 3]
        return float(world[:, 2].max())

    @cached_property
    def _bin_T_conveyor(self) -> FloatArray:
        return np.asarray(np.linalg.inv(self.conveyor_T_bin), dtype=np.float64)

    def contains(self, position_m: Sequence[float] | FloatArray) -> bool:
        """True when the point lies inside the bin (between its walls, below its rim)."""
        bin_T_conveyor = self._bin_T_conveyor
        p = bin_T_conveyor[:3, :3] @ np.asarray(position_m) + bin_T_conveyor[:3, 3]
        return bool(abs(p[0]) <= self.half_x_m and abs(p[1]) <= self.half_y_m
                    and -self.depth_m - 0.05 <= p[2] <= 0.0)


@dataclass(frozen=True)
class CellRegions:
    """The regions the monitor classifies positions into."""

    belt_start_x_m: float
    belt_end_x_m: float
    belt_half_width_m: float
    floor_z_m: float
    bins: tuple[BinRegion, ...]


@dataclass
class _Tracked:
    material: Material
    phase: ObjectPhase
    was_grasped: bool = False


class EventMonitor:
    """Turns object positions into ground-truth events (one object, one terminal event)."""

    def __init__(self, regions: CellRegions) -> None:
        self._regions = regions
        self._objects: dict[int, _Tracked] = {}
        # Highest rim point over all bins: anything above cannot be inside a bin (cheap test
        # first, this runs for every object at every step).
        self._bins_top_z = max((b.top_z_m for b in regions.bins), default=-np.inf)

    def phase(self, object_id: int) -> ObjectPhase | None:
        tracked = self._objects.get(object_id)
        return None if tracked is None else tracked.phase

    def material(self, object_id: int) -> Material | None:
        tracked = self._objects.get(object_id)
        return None if tracked is None else tracked.material

    def spawned(self, t_s: float, object_id: int, material: Material,
                position_m: Sequence[float] | FloatArray) -> SimEvent:
        self._objects[object_id] = _Tracked(material, ObjectPhase.ON_BELT)
        return self._event(t_s, EventKind.SPAWNED, object_id, position_m)

    def grasped(self, t_s: float, object_id: int,
                position_m: Sequence[float] | FloatArray) -> SimEvent:
        tracked = self._objects[object_id]
        tracked.phase, tracked.was_grasped = ObjectPhase.HELD, True
        return self._event(t_s, EventKind.GRASPED, object_id, position_m)

    def released(self, t_s: float, object_id: int,
                 position_m: Sequence[float] | FloatArray) -> SimEvent:
        self._objects[object_id].phase = ObjectPhase.FREE
        return self._event(t_s, EventKind.RELEASED, object_id, position_m)

    def missed(self, t_s: float, object_id: int, position_m: Sequence[float] | FloatArray,
               detail: str) -> SimEvent:
        return self._event(t_s, EventKind.MISSED, object_id, position_m, detail=detail)

    def update(self, t_s: float, positions_m: Mapping[int, Sequence[float]]) -> list[SimEvent]:
        """Classify every non-held, non-finished object; return the transitions.

        Args:
            t_s: Sim time of the positions.
            positions_m: Object id → centre position in the conveyor frame.
        """
        events = []
        r = self._regions
        for object_id, p in positions_m.items():
            tracked = self._objects.get(object_id)
            if tracked is None or tracked.phase.terminal or tracked.phase is ObjectPhase.HELD:
                continue
            x, y, z = float(p[0]), float(p[1]), float(p[2])
            bin_region = None if z > self._bins_top_z else next(
                (b for b in r.bins if b.contains(p)), None)
            if bin_region is not None:
                tracked.phase = ObjectPhase.IN_BIN
                events.append(self._event(t_s, EventKind.PLACED, object_id, p,
                                          bin_name=bin_region.name))
            elif z < r.floor_z_m + 0.2:
                tracked.phase = ObjectPhase.ON_FLOOR
                detail = 'dropped after a grasp' if tracked.was_grasped else 'fell off the belt'
                events.append(self._event(t_s, EventKind.DROPPED, object_id, p, detail=detail))
            elif tracked.phase is ObjectPhase.ON_BELT and x > r.belt_end_x_m:
                tracked.phase = ObjectPhase.LEFT_BELT
                events.append(self._event(t_s, EventKind.LEFT_BELT, object_id, p))
            elif (tracked.phase is ObjectPhase.FREE and abs(y) <= r.belt_half_width_m
                  and r.belt_start_x_m <= x <= r.belt_end_x_m and -0.02 <= z <= 0.2):
                tracked.phase = ObjectPhase.ON_BELT  # released back onto the belt
        return events

    def _event(self, t_s: float, kind: EventKind, object_id: int, p: Sequence[float] | FloatArray,
               bin_name: str = '', detail: str = '') -> SimEvent:
        return SimEvent(t_s, kind, object_id, self.material(object_id),
                        (float(p[0]), float(p[1]), float(p[2])), bin_name, detail)


@dataclass(frozen=True)
class ObjectSnapshot:
    """One object's ground-truth state, as the world reports it."""

    object_id: int
    material: Material
    conveyor_T_object: FloatArray
    vertices_m: FloatArray  # body-frame hull vertices

    def conveyor_vertices_m(self) -> FloatArray:
        """The hull vertices in the conveyor frame, ``(N, 3)``."""
        t = self.conveyor_T_object
        return self.vertices_m @ t[:3, :3].T + t[:3, 3]


@dataclass(frozen=True)
class GroundTruthDetection:
    """A detection made from the sim state (NOT from images): the perfect-perception stand-in.

    Attributes:
        object_id: The sim's object id (stable, so tracking is trivially perfect).
        material: True material class (confidence 1).
        contour_m: (K, 2) convex polygon of the piece's hull projected on the belt, conveyor
            frame, counter-clockwise.
        centroid_m: (x, y) area centroid of the contour.
        top_z_m: Highest point of the piece.
        stamp_s: Sim time of the state.
    """

    object_id: int
    material: Material
    contour_m: FloatArray
    centroid_m: tuple[float, float]
    top_z_m: float
    stamp_s: float


def ground_truth_detections(stamp_s: float, objects: Iterable[ObjectSnapshot],
                            x_range_m: tuple[float, float] = (-np.inf, np.inf),
                            ) -> list[GroundTruthDetection]:
    """Detections of the objects whose centre lies within ``x_range_m`` (e.g. the camera view).

    Args:
        stamp_s: Sim time of the snapshots.
        objects: Ground-truth object states.
        x_range_m: Only objects with centre x in [low, high] are reported.
    """
    detections = []
    for obj in objects:
        T = obj.conveyor_T_object
        if not x_range_m[0] <= T[0, 3] <= x_range_m[1]:
            continue
        world = obj.conveyor_vertices_m()
        # OpenCV's hull of float32 points; clockwise=False gives counter-clockwise in a
        # right-handed x-y plane.
        hull = cv2.convexHull(world[:, :2].astype(np.float32), clockwise=False)
        contour = hull.reshape(-1, 2).astype(np.float64)
        moments = cv2.moments(contour.astype(np.float32))
        if abs(moments['m00']) > 1e-12:  # ratios are sign-invariant
            centroid = (moments['m10'] / moments['m00'], moments['m01'] / moments['m00'])
        else:
            centroid = (float(contour[:, 0].mean()), float(contour[:, 1].mean()))
        detections.append(GroundTruthDetection(
            object_id=obj.object_id, material=obj.material, contour_m=contour,
            centroid_m=(float(centroid[0]), float(centroid[1])),
            top_z_m=float(world[:, 2].max()), stamp_s=stamp_s))
    return detections
