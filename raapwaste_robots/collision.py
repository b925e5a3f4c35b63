"""Collision world on python-fcl: a robot at a joint state against the static cell.

Built once from a :class:`~raapwaste_robots.model.CellDescription` (belt, bins, cell frames)
and a robot model (its stand from its YAML, its links from ``collision_shapes(q)``). The fcl
objects are created once; a query only moves the robot's objects and lets fcl's dynamic AABB
tree broadphase pick the pairs worth a narrowphase test.

Bodies and allowed contact: a shape named ``name#part`` belongs to body ``name`` (``belt``,
``bin_stone``, ``gripper``, ``wrist_3_link``, ...). Pairs of bodies can be allowed to touch:

- always, from the robot YAML's ``ignore_pairs`` (a first link resting on its pedestal) or the
  ``ignore_pairs`` argument of :class:`CollisionWorld`;
- per query, with ``allowed=`` (e.g. :data:`GRASP_CONTACT`: the gripper may touch the belt
  while it grasps a piece lying on it).

Self-collision of the robot is not checked (the joint limits and the planner's configurations
keep a UR5e's links apart; a delta or gantry cannot reach itself).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import fcl
import numpy as np

from raapwaste_robots.base import body_of
from raapwaste_robots.model import (
    CellDescription,
    CollisionShape,
    FloatArray,
    RobotModel,
    ShapeKind,
)

Pair = tuple[str, str]
"""Two body names."""

GRASP_CONTACT: tuple[Pair, ...] = (('gripper', 'belt'),)
"""Allowed pairs while grasping: the gripper may touch the belt's top surface."""


@dataclass(frozen=True)
class CollisionCheck:
    """Answer for one joint state."""

    free: bool
    min_clearance_m: float
    """Smallest distance robot-to-cell over the pairs not allowed (0 when colliding)."""
    pair: Pair | None = None
    """The first colliding (or, when free, the closest) body pair."""
    detail: str = ''


@dataclass(frozen=True)
class SegmentCheck:
    """Answer for a sampled trajectory segment."""

    free: bool
    first_collision_index: int | None
    """Index of the first sample in collision, None when every sample is free."""
    min_clearance_m: float
    """Smallest clearance over the samples checked (0 when one collides)."""
    pair: Pair | None = None
    detail: str = ''


def _geometry(shape: CollisionShape) -> fcl.CollisionGeometry:
    p = shape.params
    if shape.kind is ShapeKind.BOX:
        return fcl.Box(p[0], p[1], p[2])
    if shape.kind is ShapeKind.CYLINDER:
        return fcl.Cylinder(p[0], p[1])
    if shape.kind is ShapeKind.CAPSULE:
        return fcl.Capsule(p[0], p[1])
    return fcl.Sphere(p[0])


def _transform(pose: FloatArray) -> fcl.Transform:
    return fcl.Transform(pose[:3, :3], pose[:3, 3])


class _Query:
    """Mutable state of one broadphase traversal (passed to fcl's callback as its data)."""

    __slots__ = ('allowed', 'pair', 'min_distance', 'closest')

    def __init__(self, allowed: frozenset[frozenset[str]]) -> None:
        self.allowed = allowed
        self.pair: Pair | None = None
        self.min_distance = math.inf
        self.closest: Pair | None = None


def _away_from(robot: RobotModel) -> FloatArray:
    """A joint state that moves every joint away from home, within the limits."""
    lim = robot.limits
    return np.where(robot.home + 0.1 <= lim.upper, robot.home + 0.1, robot.home - 0.1)


class CollisionWorld:
    """The static cell and one robot, answering collision and clearance queries.

    Not thread-safe (it moves the robot's fcl objects); make one per thread.
    """

    def __init__(self, cell: CellDescription, robot: RobotModel,
                 ignore_pairs: Iterable[Pair] = ()) -> None:
        self.robot = robot
        stand = tuple(getattr(getattr(robot, 'spec', None), 'stand', ()))
        robot_ignores: frozenset[frozenset[str]] = getattr(
            getattr(robot, 'spec', None), 'ignore_pairs', frozenset())
        self._ignore = frozenset(robot_ignores) | frozenset(frozenset(p) for p in ignore_pairs)
        self._allowed_cache: dict[tuple[Pair, ...], frozenset[frozenset[str]]] = {}
        self._names: dict[int, str] = {}
        self.static_shapes = cell.static + stand
        self._static = [self._object(s) for s in self.static_shapes]
        self._static_manager = fcl.DynamicAABBTreeCollisionManager()
        self._static_manager.registerObjects(self._static)
        self._static_manager.setup()
        shapes = robot.collision_shapes(robot.home)
        # Shapes that no joint moves (a base link) are left out: their clearance to the cell
        # is a constant of the installation and would mask every meaningful one.
        moved = robot.collision_shapes(_away_from(robot))
        self._moving = [i for i, (a, b) in enumerate(zip(shapes, moved))
                        if not np.allclose(a.conveyor_T_shape, b.conveyor_T_shape)]
        self.robot_shape_names = tuple(shapes[i].name for i in self._moving)
        self._robot = [self._object(shapes[i]) for i in self._moving]
        self._robot_manager = fcl.DynamicAABBTreeCollisionManager()
        self._robot_manager.registerObjects(self._robot)
        self._robot_manager.setup()
        self._contact_request = fcl.CollisionRequest(num_max_contacts=1, enable_contact=True)
        self._distance_request = fcl.DistanceRequest()

    def _object(self, shape: CollisionShape) -> fcl.CollisionObject:
        geom = _geometry(shape)
        # fcl hands callbacks fresh wrapper objects, but contacts and distance results carry
        # the original geometry objects: their id names the body.
        self._names[id(geom)] = body_of(shape.name)
        return fcl.CollisionObject(geom, _transform(shape.conveyor_T_shape))

    # -- queries --------------------------------------------------------------------------------
    def is_free(self, q: FloatArray, allowed: Sequence[Pair] = ()) -> bool:
        """True when no robot shape touches the cell at ``q`` (other than ``allowed`` pairs)."""
        return self._collide(q, allowed) is None

    def min_clearance(self, q: FloatArray, allowed: Sequence[Pair] = ()) -> float:
        """Smallest robot-to-cell distance (m) at ``q`` over pairs not allowed; 0 if touching."""
        return self.check(q, allowed).min_clearance_m

    def check(self, q: FloatArray, allowed: Sequence[Pair] = ()) -> CollisionCheck:
        """Collision and clearance at one joint state."""
        if not self._valid(q):
            return CollisionCheck(False, 0.0, None, 'q is not a finite joint vector')
        hit = self._collide(q, allowed)
        if hit is not None:
            return CollisionCheck(False, 0.0, hit)
        query = _Query(self._allowed(allowed))
        self._static_manager.distance(self._robot_manager, query, self._distance_callback)
        return CollisionCheck(True, max(0.0, query.min_distance), query.closest)

    def check_segment(self, q_samples: Sequence[FloatArray] | FloatArray,
                      allowed: Sequence[Pair] = (), clearance: bool = True) -> SegmentCheck:
        """Check the samples of a segment in order; stops at the first collision.

        Args:
            q_samples: joint states along the segment (an (N, dof) array or a sequence).
            allowed: body pairs allowed to touch on this segment.
            clearance: also compute the minimum clearance (a distance query per sample);
                without it ``min_clearance_m`` is ``inf`` for a free segment.
        """
        best, closest = math.inf, None
        for index, q in enumerate(q_samples):
            if not self._valid(q):
                return SegmentCheck(False, index, 0.0, None, f'sample {index} is not finite')
            if clearance:
                result = self.check(q, allowed)
                if not result.free:
                    return SegmentCheck(False, index, 0.0, result.pair)
                if result.min_clearance_m < best:
                    best, closest = result.min_clearance_m, result.pair
            else:
                hit = self._collide(q, allowed)
                if hit is not None:
                    return SegmentCheck(False, index, 0.0, hit)
        return SegmentCheck(True, None, best, closest)

    def first_colliding(self, q_samples: Sequence[FloatArray] | FloatArray,
                        allowed: Sequence[Pair] = ()) -> int | None:
        """Index of the first sample that is not :meth:`is_free` (same answer per sample), or
        None when all are free. The robot's shape poses for all samples come from one batch
        (its optional ``collision_poses_many``) instead of one pass per sample."""
        qs = np.asarray(q_samples, dtype=float) if len(q_samples) else np.empty((0, 0))
        if not len(qs):
            return None
        many = getattr(self.robot, 'collision_poses_many', None)
        poses = many(qs) if many is not None and qs.ndim == 2 and \
            qs.shape[1] == len(self.robot.joint_names) and np.isfinite(qs).all() else None
        if poses is None:
            for index, q in enumerate(q_samples):
                if not self.is_free(q, allowed):
                    return index
            return None
        moving = poses[:, self._moving]
        rotations = np.ascontiguousarray(moving[..., :3])
        translations = np.ascontiguousarray(moving[..., 3])
        query_allowed = self._allowed(allowed)
        objects = self._robot
        for index in range(len(qs)):
            # in place: cheaper than a new fcl.Transform per object
            for obj, rot, trans in zip(objects, rotations[index], translations[index]):
                obj.setRotation(rot)
                obj.setTranslation(trans)
            self._robot_manager.update()
            query = _Query(query_allowed)
            self._static_manager.collide(self._robot_manager, query, self._collide_callback)
            if query.pair is not None:
                return index
        return None

    # -- internals ------------------------------------------------------------------------------
    def _valid(self, q: FloatArray) -> bool:
        try:
            values = np.asarray(q, dtype=float)
        except (TypeError, ValueError):
            return False
        return values.shape == (len(self.robot.joint_names),) and bool(np.isfinite(values).all())

    def _allowed(self, allowed: Sequence[Pair]) -> frozenset[frozenset[str]]:
        key = tuple(allowed)
        cached = self._allowed_cache.get(key)
        if cached is None:
            cached = self._ignore | frozenset(frozenset(p) for p in key)
            self._allowed_cache[key] = cached
        return cached

    def _place(self, q: FloatArray) -> None:
        fast = getattr(self.robot, 'collision_poses12', None)
        if fast is not None:
            poses = np.array(fast(q)).reshape(-1, 3, 4)
        else:
            poses = np.array([s.conveyor_T_shape[:3] for s in self.robot.collision_shapes(q)])
        # contiguous copies once: fcl converts a contiguous block faster than a strided view
        rotations = np.ascontiguousarray(poses[:, :, :3])
        translations = np.ascontiguousarray(poses[:, :, 3])
        for obj, index in zip(self._robot, self._moving):
            obj.setRotation(rotations[index])  # in place: cheaper than a new fcl.Transform
            obj.setTranslation(translations[index])
        self._robot_manager.update()

    def _collide(self, q: FloatArray, allowed: Sequence[Pair]) -> Pair | None:
        if not self._valid(q):
            return ('invalid', 'q')
        self._place(q)
        query = _Query(self._allowed(allowed))
        self._static_manager.collide(self._robot_manager, query, self._collide_callback)
        return query.pair

    def _collide_callback(self, o1: fcl.CollisionObject, o2: fcl.CollisionObject,
                          query: _Query) -> bool:
        result = fcl.CollisionResult()
        if not fcl.collide(o1, o2, self._contact_request, result):
            return False
        contact = result.contacts[0]
        pair = (self._names[id(contact.o1)], self._names[id(contact.o2)])
        if frozenset(pair) in query.allowed:
            return False
        query.pair = pair
        return True  # one forbidden contact answers the query

    def _distance_callback(self, o1: fcl.CollisionObject, o2: fcl.CollisionObject,
                           query: _Query) -> tuple[bool, float]:
        result = fcl.DistanceResult()
        distance = fcl.distance(o1, o2, self._distance_request, result)
        if result.o1 is None:
            # fcl leaves the result empty for some touching shapes: name them by a contact.
            contact_result = fcl.CollisionResult()
            fcl.collide(o1, o2, self._contact_request, contact_result)
            if not contact_result.contacts:
                return False, query.min_distance
            first = contact_result.contacts[0]
            pair = (self._names[id(first.o1)], self._names[id(first.o2)])
            distance = 0.0
        else:
            pair = (self._names[id(result.o1)], self._names[id(result.o2)])
        if frozenset(pair) in query.allowed:
            return False, query.min_distance
        if distance < query.min_distance:
            query.min_distance, query.closest = max(0.0, distance), pair
        return query.min_distance <= 0.0, query.min_distance
