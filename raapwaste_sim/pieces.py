"""The pieces in the physics engine: their arrival on the belt, their bodies, and riding.

Arrivals come from the trial's :class:`~raapwaste_sim.objects.ObjectGenerator`; a piece due
while the spawn line is still occupied waits (in order) until the belt has cleared it, at most
``spawn.max_spawn_delay_s``.

Riding (:mod:`raapwaste_sim.riding`): every few steps, still pieces on the belt with nothing
near go kinematic at belt speed (they *sleep*), and sleeping pieces that something nears (the
robot's links, the TCP, a moving piece) or that near the belt's end go dynamic again (they
*wake*). While every piece rides, the world skips the physics step; the kinematic bodies are
then moved on by the skipped steps when next needed (:meth:`BeltPieces.catch_up`).
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable, Collection, Iterator, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pybullet
from scipy.spatial.transform import Rotation

from raapwaste_robots.materials import Material
from raapwaste_sim import scene
from raapwaste_sim.config import SimConfig
from raapwaste_sim.materials import MATERIALS
from raapwaste_sim.objects import ObjectGenerator, ObjectSpec
from raapwaste_sim.riding import RidingConfig, Wakers, gaps_m, is_still
from raapwaste_sim.robot_body import RobotBody
from raapwaste_sim.trajectory import FloatArray

_SPAWN_GAP_M = 0.005
_FIRST_CHECK_REACH_M = 0.1
_PARKING_OFFSET_M = 100.0  # past the belt's end and under the floor
_PARKING_SPACING_M = 1.0  # more than any piece is wide


@dataclass
class PieceBody:
    """One piece's body in the engine."""

    spec: ObjectSpec
    body_id: int
    radius_m: float  # of the sphere around the hull (centre of mass at its centre)
    finished_at_s: float | None = None
    riding: bool = False  # kinematic at belt speed
    still_checks: int = 0


class BeltPieces:
    """Every piece in the engine, from its arrival to its removal.

    Args:
        config: Sim parameters (spawning, belt, time step).
        generator: The trial's arrivals.
        riding: When still pieces ride kinematically.
    """

    def __init__(self, config: SimConfig, generator: ObjectGenerator,
                 riding: RidingConfig) -> None:
        self._config = config
        self._generator = generator
        self._riding = riding
        self._settle_checks = riding.settle_checks(config.time_step_s)
        self._pb: Any = None
        self._belt: scene.SlatBelt | None = None
        self._bodies: dict[int, PieceBody] = {}
        self.body_to_object: dict[int, int] = {}
        """Engine body id → object id (for the camera's segmentation)."""
        self._pending: deque[ObjectSpec] = deque()
        self._next_spec: ObjectSpec | None = None
        self._counts = {'slept': 0, 'woken': 0}
        self._riding_now = 0
        self._lag_steps = 0
        self._previous_boxes: FloatArray | None = None
        self._collision_shapes: dict[int, int] = {}  # shape bank index -> engine shape id
        self._parked: dict[int, list[int]] = {}  # shape bank index -> bodies out of play

    def connect(self, pb: Any, belt: scene.SlatBelt) -> None:
        """Use ``pb`` from now on, with its belt; the first arrival is drawn."""
        self._pb, self._belt = pb, belt
        self._collision_shapes, self._parked = {}, {}
        self._previous_boxes, self._lag_steps = None, 0
        self._riding_now = sum(1 for b in self._bodies.values() if b.riding)
        self._next_spec = self._generator.next()

    # -- reading -------------------------------------------------------------------------------

    def __contains__(self, object_id: int) -> bool:
        return object_id in self._bodies

    def ids(self) -> tuple[int, ...]:
        """Ids of the pieces in the engine now."""
        return tuple(self._bodies)

    def spec(self, object_id: int) -> ObjectSpec:
        return self._bodies[object_id].spec

    def body_id(self, object_id: int) -> int:
        return self._bodies[object_id].body_id

    def live(self) -> Iterator[PieceBody]:
        """The pieces not yet finished (placed, dropped, off the belt's end)."""
        return (b for b in self._bodies.values() if b.finished_at_s is None)

    def pose(self, object_id: int) -> FloatArray:
        """``conveyor_T_object`` (frame at the piece's centre of mass)."""
        self.catch_up()
        position, quaternion = self._pb.getBasePositionAndOrientation(
            self._bodies[object_id].body_id)
        return scene.transform_of(position, quaternion)

    def velocity(self, object_id: int) -> FloatArray:
        linear, _ = self._pb.getBaseVelocity(self._bodies[object_id].body_id)
        return np.asarray(linear, dtype=np.float64)

    def dynamic_positions(self) -> dict[int, Sequence[float]]:
        """Positions of the live pieces that do not ride.

        A riding piece moves with the belt, woken before the belt's end: it cannot change phase.
        """
        base_pose = self._pb.getBasePositionAndOrientation
        return {oid: base_pose(b.body_id)[0] for oid, b in self._bodies.items()
                if b.finished_at_s is None and not b.riding}

    @property
    def all_riding(self) -> bool:
        """True when no piece is dynamic (a physics step would only move kinematic bodies)."""
        return self._riding_now == len(self._bodies)

    @property
    def engine_bodies(self) -> int:
        """Piece bodies the engine holds: in play and parked for reuse."""
        return len(self._bodies) + sum(map(len, self._parked.values()))

    @property
    def riding_counts(self) -> dict[str, int]:
        """How often pieces went to sleep on the belt and woke again; how many ride now."""
        return {**self._counts, 'riding': self._riding_now}

    # -- arriving ------------------------------------------------------------------------------

    def make(self, material: Material, t_s: float, y_m: float, yaw_rad: float) -> ObjectSpec:
        """A piece from the trial's generator, placed as asked (for scripted tests)."""
        return self._generator.make(material, t_s, y_m, yaw_rad)

    def spawn_due(self, t_s: float) -> list[tuple[ObjectSpec, tuple[float, float, float]]]:
        """Put the pieces due by ``t_s`` on the belt, in order; return them and where."""
        spawned = []
        while self._next_spec is not None and self._next_spec.arrival_t_s <= t_s:
            self._pending.append(self._next_spec)
            self._next_spec = self._generator.next()
        while self._pending:
            spec = self._pending[0]
            waited = t_s - spec.arrival_t_s
            if self._spawn_blocked(spec) and waited < self._config.spawn.max_spawn_delay_s:
                break  # keep order; the belt clears the spawn line within a fraction of a s
            self._pending.popleft()
            spawned.append((spec, self.spawn(spec)))
        return spawned

    def spawn(self, spec: ObjectSpec, x_m: float | None = None) -> tuple[float, float, float]:
        """Put ``spec`` on the belt now (at ``x_m``, default the spawn line); return where."""
        pb = self._pb
        self.catch_up()  # the new piece lands on the slats where they are now
        cfg = self._config.spawn
        shape = spec.shape
        rotation = Rotation.from_euler('z', spec.yaw_rad)
        z = -float((shape.vertices_m @ rotation.as_matrix().T)[:, 2].min()) + cfg.drop_height_m
        x = cfg.spawn_x_m if x_m is None else x_m
        position, orientation = [x, spec.y_m, z], list(rotation.as_quat())
        parked = self._parked.get(spec.shape_index)
        if parked:
            body = parked.pop()
            pb.resetBasePositionAndOrientation(body, position, orientation)
            pb.resetBaseVelocity(body, [0.0, 0.0, 0.0], [0.0, 0.0, 0.0])
            pb.changeVisualShape(body, -1, rgbaColor=list(spec.rgba))
        else:
            body = self._new_body(spec, position, orientation)
        pb.changeDynamics(body, -1, mass=spec.mass_kg,
                          lateralFriction=MATERIALS[spec.material].friction)
        radius = float(np.linalg.norm(shape.vertices_m, axis=1).max())
        self._bodies[spec.object_id] = PieceBody(spec, body, radius)
        self.body_to_object[body] = spec.object_id
        return x, spec.y_m, z

    def _new_body(self, spec: ObjectSpec, position: list[float],
                  orientation: list[float]) -> int:
        pb, shape = self._pb, spec.shape
        col = self._collision_shapes.get(spec.shape_index)
        if col is None:  # bodies of one bank shape share its collision shape
            col = self._collision_shapes[spec.shape_index] = pb.createCollisionShape(
                pybullet.GEOM_MESH, vertices=shape.vertices_m.tolist())
        vis = pb.createVisualShape(pybullet.GEOM_MESH, vertices=shape.vertices_m.tolist(),
                                   indices=shape.triangles.reshape(-1).tolist(),
                                   rgbaColor=list(spec.rgba))
        return int(pb.createMultiBody(spec.mass_kg, col, vis, basePosition=position,
                                      baseOrientation=orientation))

    def _spawn_blocked(self, spec: ObjectSpec) -> bool:
        self.catch_up()
        x0, y0 = self._config.spawn.spawn_x_m, spec.y_m
        r_new = float(np.linalg.norm(spec.shape.vertices_m[:, :2], axis=1).max())
        for body in self.live():
            p = self._pb.getBasePositionAndOrientation(body.body_id)[0]
            if math.hypot(p[0] - x0, p[1] - y0) < r_new + body.radius_m + _SPAWN_GAP_M:
                return True
        return False

    # -- finishing -----------------------------------------------------------------------------

    def finish(self, object_id: int, t_s: float) -> None:
        """The piece was placed, dropped or left the belt at ``t_s``."""
        self._bodies[object_id].finished_at_s = t_s

    def remove_finished(self, t_s: float, linger_s: float) -> None:
        """Take out of play the pieces finished at least ``linger_s`` ago.

        Their bodies are parked, static and far apart out of every view, for the next piece
        of the same bank shape: pybullet frees neither the shapes of a removed body nor the
        memory behind them, so removing bodies would grow the sim for as long as it runs.
        """
        for oid in [oid for oid, b in self._bodies.items()
                    if b.finished_at_s is not None and t_s - b.finished_at_s >= linger_s]:
            body = self._bodies.pop(oid)
            self._riding_now -= body.riding  # never: riding pieces do not finish
            self.body_to_object.pop(body.body_id, None)
            self._pb.changeDynamics(body.body_id, -1, mass=0.0)
            # One spot per body: static bodies side by side would still pair in the broadphase.
            self._pb.resetBasePositionAndOrientation(
                body.body_id, [self._config.belt.end_x_m + _PARKING_OFFSET_M
                               + _PARKING_SPACING_M * body.body_id, 0.0,
                               self._config.belt.floor_z_m - _PARKING_OFFSET_M], [0, 0, 0, 1])
            self._pb.resetBaseVelocity(body.body_id, [0.0, 0.0, 0.0], [0.0, 0.0, 0.0])
            self._parked.setdefault(body.spec.shape_index, []).append(body.body_id)

    # -- riding --------------------------------------------------------------------------------

    def skip_step(self) -> None:
        """The world skipped a physics step: the kinematic bodies lag by one more."""
        self._lag_steps += 1

    def catch_up(self) -> None:
        """Move the kinematic bodies (slats, riding pieces) on by the physics steps skipped."""
        if not self._lag_steps:
            return
        v = self._config.belt.speed_mps
        shift = self._lag_steps * self._config.time_step_s * v
        self._lag_steps = 0
        pb = self._pb
        if self._belt is not None:
            self._belt.sync()
        for body in self._bodies.values():
            if body.riding:
                p, q = pb.getBasePositionAndOrientation(body.body_id)
                pb.resetBasePositionAndOrientation(body.body_id, [p[0] + shift, p[1], p[2]], q)
                pb.resetBaseVelocity(body.body_id, [v, 0.0, 0.0], [0.0, 0.0, 0.0])

    def wake(self, object_id: int) -> None:
        """Make the piece dynamic if it rides (before the gripper holds it)."""
        body = self._bodies[object_id]
        if body.riding:
            self._wake(body)

    def update_riding(self, robots: Sequence[RobotBody], held_object_ids: Collection[int],
                      on_belt: Callable[[int], bool]) -> None:
        """Put still pieces with nothing near to sleep; wake sleeping ones something nears.

        Args:
            robots: Their links and TCPs wake what they near.
            held_object_ids: The pieces in the grippers (never still).
            on_belt: Whether a piece lies on the belt (only those may sleep).
        """
        cfg, pb = self._riding, self._pb
        belt = self._config.belt
        period_s = cfg.check_period_steps * self._config.time_step_s
        live = list(self.live())
        wakers, still = self._wakers(live, period_s, robots, held_object_ids, on_belt)
        riding = [b for b in live if b.riding]
        candidates = [b for b in still if b.still_checks >= self._settle_checks]
        checked = riding + candidates
        if not checked:
            return
        base_pose = pb.getBasePositionAndOrientation
        centres = np.array([base_pose(b.body_id)[0] for b in checked])
        # Riding pieces lag by the skipped steps (candidates exist only when nothing lags).
        centres[:, 0] += self._lag_steps * self._config.time_step_s * belt.speed_mps
        radii = np.array([b.radius_m for b in checked])
        gaps = gaps_m(centres, radii, wakers)
        # Past this a piece would reach the belt's end before the next check: it goes dynamic
        # to fall off the end as before.
        end_x = belt.end_x_m - cfg.end_margin_m - belt.speed_mps * period_s
        near_end = centres[:, 0] + radii > end_x
        for body, gap, at_end in zip(checked, gaps, near_end):
            if body.riding and (gap < cfg.wake_margin_m or at_end):
                self._wake(body)
            elif not body.riding and gap >= cfg.sleep_margin_m and not at_end:
                self._sleep(body)

    def _wakers(self, live: list[PieceBody], period_s: float, robots: Sequence[RobotBody],
                held: Collection[int], on_belt: Callable[[int], bool]
                ) -> tuple[Wakers, list[PieceBody]]:
        """The robots' link boxes, the TCPs and the moving pieces; and the still pieces.

        Reaches: twice what each travelled (links) or would travel (pieces, relative to the
        belt) in one check period, plus the belt's travel, since sleeping pieces move too.
        """
        pb, belt_v = self._pb, self._config.belt.speed_mps
        centres, radii, reaches, still = [], [], [], []
        for body in live:
            if body.riding:
                continue
            linear, angular = pb.getBaseVelocity(body.body_id)
            oid = body.spec.object_id
            if (oid not in held and on_belt(oid)
                    and is_still(linear, angular, belt_v, self._riding)):
                body.still_checks += 1
                still.append(body)
                continue
            body.still_checks = 0
            centres.append(pb.getBasePositionAndOrientation(body.body_id)[0])
            radii.append(body.radius_m)
            relative = math.hypot(linear[0] - belt_v, linear[1], linear[2])
            spin = math.sqrt(angular[0] ** 2 + angular[1] ** 2 + angular[2] ** 2)
            reaches.append((2.0 * relative + spin * body.radius_m) * period_s)
        boxes = np.concatenate([robot.link_boxes() for robot in robots])
        previous = self._previous_boxes
        # First check: no motion known yet; assume a fast robot.
        moved = (np.full(len(boxes), _FIRST_CHECK_REACH_M)
                 if previous is None or previous.shape != boxes.shape
                 else np.abs(boxes - previous).max(axis=(1, 2)))
        self._previous_boxes = boxes
        box_reach = 2.0 * moved + belt_v * period_s
        for robot in robots:
            centres.append(robot.tcp_position())
            radii.append(max(robot.mount.gripper.cup_radius_m, 0.02))
            reaches.append(float(box_reach.max(initial=0.0)))
        wakers = Wakers(boxes[:, 0], boxes[:, 1], box_reach, np.array(centres, dtype=np.float64),
                        np.array(radii), np.array(reaches))
        return wakers, still

    def _sleep(self, body: PieceBody) -> None:
        self._pb.changeDynamics(body.body_id, -1, mass=0.0)
        self._pb.resetBaseVelocity(body.body_id, [self._config.belt.speed_mps, 0.0, 0.0],
                                   [0.0, 0.0, 0.0])
        body.riding = True
        self._riding_now += 1
        self._counts['slept'] += 1

    def _wake(self, body: PieceBody) -> None:
        self.catch_up()
        self._pb.changeDynamics(body.body_id, -1, mass=body.spec.mass_kg)
        self._pb.resetBaseVelocity(body.body_id, [self._config.belt.speed_mps, 0.0, 0.0],
                                   [0.0, 0.0, 0.0])
        body.riding, body.still_checks = False, 0
        self._riding_now -= 1
        self._counts['woken'] += 1
