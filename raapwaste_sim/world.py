"""The simulated sorting cell: one class owning the pybullet client and the sim clock.

Lifecycle (py_trees style): ``SimWorld(...)`` is cheap and offline (records, the object
generator, the controller, the camera model); :meth:`SimWorld.setup` connects a physics client
(DIRECT unless a factory is injected) and builds the scene
(:func:`raapwaste_sim.scene.build_cell`); :meth:`SimWorld.close` disconnects.

Each :meth:`SimWorld.step` (``time_step_s``, 240 Hz by default) does, in order: spawn due
objects; for each robot, run its trajectory controller on the measured joints, drive it
(:mod:`raapwaste_sim.robot_body`) and run its gripper's attach rules; step the physics; advance the
clock ``t_s``; move belt slats that ran off the end back to the start; derive ground-truth
events from the object states; every few steps, let still pieces on the belt ride kinematically
and wake those something comes near (:mod:`raapwaste_sim.pieces`). Finished pieces (placed,
dropped, off the belt's end) leave the engine at once when no camera renders them, else after a
second (to be seen falling).

A line of several robots along the belt is one world with one :class:`RobotStation` per robot
(its body, controller, gripper and contact monitor), in line order: pass a sequence of mounts.
The world's own robot accessors (:attr:`SimWorld.controller`, :meth:`SimWorld.joint_state`,
...) are the first station's.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pybullet
from pybullet_utils.bullet_client import BulletClient

from raapwaste_robots.materials import Material
from raapwaste_robots.model import CellDescription, JointStateSample
from raapwaste_runtime.quiet import c_output_quieted
from raapwaste_sim import scene
from raapwaste_sim.camera import BeltCamera, CameraFrame
from raapwaste_sim.config import SimConfig, material_bins_of
from raapwaste_sim.contacts import CellContact, CellContactMonitor
from raapwaste_sim.controller import ControllerConfig, JointTrajectoryController
from raapwaste_sim.errors import SimNotConnectedError
from raapwaste_sim.events import EventKind, EventMonitor, ObjectPhase, ObjectSnapshot, SimEvent
from raapwaste_sim.gripper import GripperEventKind, SimGripper
from raapwaste_sim.mount import RobotMount
from raapwaste_sim.objects import ObjectGenerator, ObjectSpec
from raapwaste_sim.pieces import BeltPieces
from raapwaste_sim.riding import RidingConfig
from raapwaste_sim.robot_body import DriveMode, RobotBody
from raapwaste_sim.trajectory import FloatArray

__all__ = ['ClientFactory', 'DriveMode', 'RobotStation', 'SimWorld', 'StationView',
           'direct_client']

ClientFactory = Callable[[], Any]

_FINISHED_LINGER_S = 1.0
_CONTACT_CHECK_PERIOD_STEPS = 4
"""Robot-cell contacts are looked for at 60 Hz of a 240 Hz world: a link at the UR5e's
2 m/s moves 3.3 cm between two checks, less than the bins' walls and frames are deep."""
_FINISHED = (EventKind.PLACED, EventKind.DROPPED, EventKind.LEFT_BELT)


def direct_client() -> Any:
    """A headless pybullet client (the default)."""
    return BulletClient(connection_mode=pybullet.DIRECT)


@dataclass
class RobotStation:
    """One robot of the world: its body, trajectory controller, gripper and contact monitor.

    ``index`` is its place in the line (0 = most upstream); the events of its gripper carry it.
    """

    index: int
    body: RobotBody
    controller: JointTrajectoryController
    gripper: SimGripper
    contacts: CellContactMonitor | None = None
    constraints: dict[int, int] = field(default_factory=dict)
    """Held piece → its constraint."""


class StationView:
    """One robot of a world as its executor and its tree see it: the clock, and its
    controller, gripper, joint state and TCP."""

    def __init__(self, world: SimWorld, index: int) -> None:
        self._world, self.index = world, index
        self._station = world.stations[index]

    @property
    def t_s(self) -> float:
        return self._world.t_s

    @property
    def controller(self) -> JointTrajectoryController:
        return self._station.controller

    @property
    def gripper(self) -> SimGripper:
        return self._station.gripper

    def joint_state(self) -> JointStateSample:
        return self._world.joint_state(self.index)

    def tcp_pose(self) -> FloatArray:
        return self._world.tcp_pose(self.index)


class _StationHost:
    """The world as one station's gripper sees it (:class:`~raapwaste_sim.gripper.GripperHost`)."""

    def __init__(self, world: SimWorld, station: RobotStation) -> None:
        self._world, self._station = world, station

    def tcp_pose(self) -> FloatArray:
        return self._world.tcp_pose(self._station.index)

    def object_snapshots(self) -> list[ObjectSnapshot]:
        return self._world.object_snapshots()

    def surface_distance(self, object_id: int, point_m: Sequence[float] | FloatArray,
                         max_distance_m: float) -> float:
        return self._world.surface_distance(object_id, point_m, max_distance_m)

    def attach(self, object_id: int) -> None:
        self._world._attach(self._station, object_id)

    def detach(self, object_id: int) -> None:
        self._world._detach(self._station, object_id)


class SimWorld:
    """The cell: belt, bins, stand, robot, objects, camera, controller, gripper and clock.

    Args:
        config: Sim parameters.
        robot: The robot to mount, or the robots of a line (upstream first), each with its
            own base pose.
        cell: Bin poses and static shapes (conveyor frame); its belt values are checked against
            ``config.belt`` (the sim's config is authoritative).
        rng: The trial's random generator (object arrivals and shapes).
        controller_config: Default tolerances of the trajectory controller.
        drive_mode: How joints are driven (:class:`~raapwaste_sim.robot_body.DriveMode`).
        client_factory: Makes the physics client in :meth:`setup` (DIRECT by default).
        riding: When still pieces on the belt move kinematically (default: on; disabled, every
            piece is always a dynamic body).
        event_history: Keep every event for :attr:`events` (off for a node or a trial: each
            step's events are handed out by :meth:`step`, and a long run would hold them all).
    """

    def __init__(self, config: SimConfig, robot: RobotMount | Sequence[RobotMount],
                 cell: CellDescription,
                 rng: np.random.Generator, controller_config: ControllerConfig | None = None,
                 drive_mode: DriveMode = DriveMode.KINEMATIC,
                 client_factory: ClientFactory = direct_client,
                 riding: RidingConfig | None = None, event_history: bool = True) -> None:
        self._config = config
        mounts = (robot,) if isinstance(robot, RobotMount) else tuple(robot)
        if not mounts:
            raise ValueError('a world needs at least one robot')
        self._stations = tuple(
            RobotStation(i, RobotBody(m, drive_mode, config.time_step_s, config.drive),
                         JointTrajectoryController(m.joint_names, controller_config),
                         SimGripper(m.gripper, config.gripper))
            for i, m in enumerate(mounts))
        self._hosts = tuple(_StationHost(self, st) for st in self._stations)
        self._cell = cell
        self._client_factory = client_factory
        self._riding = riding if riding is not None else RidingConfig()
        self._pieces = BeltPieces(config, ObjectGenerator(config.spawn, rng), self._riding)
        self._camera = BeltCamera(config.camera)
        self._pb: Any = None
        self._t_s = 0.0
        self._steps = 0
        self._events: list[SimEvent] = []  # since the last step() returned them
        # Every event of the trial, for tests and short studies; a node's world keeps none, or
        # a long trial grows by every event it ever had.
        self._history: list[SimEvent] | None = [] if event_history else None
        self._monitor: EventMonitor | None = None
        self._belt: scene.SlatBelt | None = None
        self._next_render_t_s = 0.0
        self._probe_shape = -1
        self._check_riding_now = False
        self._engine_step: Callable[[], Any] = lambda: None  # bound in setup
        # Finished pieces stay a second only to be seen (falling into the bin, off the end).
        self._linger_s = _FINISHED_LINGER_S if config.camera.rate_hz > 0.0 else 0.0

    # -- lifecycle -----------------------------------------------------------------------------

    def setup(self) -> None:
        """Connect the physics client and build the scene.

        Raises:
            SimSetupError: The robot URDF did not load or lacks a named joint or link.
        """
        if self._pb is not None:
            return
        with c_output_quieted():  # pybullet's argv[0]= on connect; the URDF's inertia warnings
            self._connect()

    def _connect(self) -> None:
        self._pb = self._client_factory()
        self._probe_shape = -1
        pb, cfg = self._pb, self._config
        pb.resetSimulation()
        pb.setGravity(0.0, 0.0, -cfg.gravity_mps2)
        pb.setTimeStep(cfg.time_step_s)
        self._belt, regions, fixed = scene.build_cell(
            pb, cfg, self._cell, [st.body.mount for st in self._stations])
        self._monitor = EventMonitor(regions)
        # Bound once: the client's attribute lookup costs as much as a cheap call, every step.
        self._engine_step = pb.stepSimulation
        for station in self._stations:
            station.body.load(pb, self._t_s)
        self._pieces.connect(pb, self._belt)
        for station in self._stations:
            robot = station.body
            station.contacts = CellContactMonitor(pb, robot.body_id, robot.collision_links,
                                                  fixed, robot.mount.ignore_pairs)

    def close(self) -> None:
        """Disconnect the physics client (idempotent)."""
        if self._pb is not None:
            self._pb.disconnect()
            self._pb = None

    def __enter__(self) -> SimWorld:
        self.setup()
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # -- read access ---------------------------------------------------------------------------

    @property
    def t_s(self) -> float:
        """The sim clock (s since setup)."""
        return self._t_s

    @property
    def config(self) -> SimConfig:
        return self._config

    @property
    def material_bins(self) -> dict[Material, str]:
        """The right bin for each material (for metrics)."""
        return material_bins_of(self._config, self._cell)

    @property
    def stations(self) -> tuple[RobotStation, ...]:
        """The robots, in line order (one for a single-robot cell)."""
        return self._stations

    def station_view(self, index: int = 0) -> StationView:
        """Robot ``index`` (line order) as its executor and tree see it."""
        return StationView(self, index)

    @property
    def controller(self) -> JointTrajectoryController:
        return self._stations[0].controller

    @property
    def gripper(self) -> SimGripper:
        return self._stations[0].gripper

    @property
    def camera(self) -> BeltCamera:
        return self._camera

    @property
    def events(self) -> tuple[SimEvent, ...]:
        """Every event of the trial so far (with ``event_history``; else none)."""
        return tuple(self._history or ()) + tuple(self._events)

    @property
    def client(self) -> Any:
        """The connected pybullet client (for tests and tools; the world owns it)."""
        pb = self._connected()
        self._pieces.catch_up()
        for station in self._stations:
            station.body.sync()
        return pb

    @property
    def monitor(self) -> EventMonitor:
        if self._monitor is None:
            raise SimNotConnectedError('call setup() first')
        return self._monitor

    @property
    def cell_contacts(self) -> tuple[CellContact, ...]:
        """Every robot-cell contact so far, of every robot (:mod:`raapwaste_sim.contacts`):
        must stay none."""
        return tuple(c for st in self._stations if st.contacts is not None
                     for c in st.contacts.contacts)

    @property
    def engine_bodies(self) -> int:
        """Piece bodies the engine holds (in play and parked): bounded however long it runs."""
        return self._pieces.engine_bodies

    @property
    def riding_counts(self) -> dict[str, int]:
        """How often pieces went to sleep on the belt and woke again; how many ride now."""
        return self._pieces.riding_counts

    def joint_state(self, station: int = 0) -> JointStateSample:
        """The joint state of robot ``station`` now, as ``/joint_states`` reports it."""
        return self._stations[station].body.joint_state(self._t_s)

    def object_ids(self) -> tuple[int, ...]:
        """Ids of the objects that exist in the physics engine now."""
        return self._pieces.ids()

    def object_spec(self, object_id: int) -> ObjectSpec:
        return self._pieces.spec(object_id)

    def object_pose(self, object_id: int) -> FloatArray:
        """``conveyor_T_object`` (frame at the piece's centre of mass)."""
        self._connected()
        return self._pieces.pose(object_id)

    def object_velocity(self, object_id: int) -> FloatArray:
        self._connected()
        return self._pieces.velocity(object_id)

    def object_snapshots(self) -> list[ObjectSnapshot]:
        """Ground truth of every live object (not yet finished)."""
        return [ObjectSnapshot(b.spec.object_id, b.spec.material,
                               self.object_pose(b.spec.object_id), b.spec.shape.vertices_m)
                for b in list(self._pieces.live())]

    def tcp_pose(self, station: int = 0) -> FloatArray:
        """``conveyor_T_tcp`` of robot ``station``, from its tool link's pose in the engine and
        the gripper offset."""
        self._connected()
        return self._stations[station].body.tcp_pose()

    # -- stepping ------------------------------------------------------------------------------

    def step(self, n: int = 1) -> list[SimEvent]:
        """Advance ``n`` physics steps; return the events they produced."""
        self._connected()
        step_simulation = self._engine_step
        dt = self._config.time_step_s
        riding, pieces, stations = self._riding, self._pieces, self._stations
        # MOTOR drive: the robot itself is dynamic, so every step runs the engine.
        kinematic = riding.enabled and all(st.body.kinematic for st in stations)
        for _ in range(n):
            self._spawn_due()
            commands = [st.controller.update(self._t_s, st.body.q, st.body.qd)
                        for st in stations]
            # Every piece riding (none dynamic, none held): a physics step would only move the
            # kinematic bodies. Skip it; they are moved on when next needed (catch_up).
            idle = kinematic and pieces.all_riding
            if not idle:
                pieces.catch_up()
            for station, host, command in zip(stations, self._hosts, commands):
                station.body.drive(command.positions, command.velocities, self._t_s,
                                   engine=not idle)
                for event in station.gripper.update(dt, host):
                    self._on_gripper_event(station, event.kind, event.object_id, event.detail)
            if idle and not pieces.all_riding:  # a gripper took a piece: step after all
                idle = False
                pieces.catch_up()
                for station, command in zip(stations, commands):
                    station.body.drive(command.positions, command.velocities, self._t_s)
            if idle:
                pieces.skip_step()
            else:
                step_simulation()
            for station in stations:
                station.body.stepped()
            self._steps += 1
            self._t_s = self._steps * dt
            if self._belt is not None:
                self._belt.after_step(dt)
            self._observe()
            if self._steps % _CONTACT_CHECK_PERIOD_STEPS == 0:
                for station in stations:
                    if station.contacts is not None:
                        station.contacts.check(self._t_s, station.body.link_boxes())
            if riding.enabled and (self._check_riding_now
                                   or self._steps % riding.check_period_steps == 0):
                self._check_riding_now = False
                pieces.update_riding([st.body for st in stations],
                                     {st.gripper.held_object_id for st in stations},
                                     self._on_belt)
        events, self._events = self._events, []
        if self._history is not None:
            self._history.extend(events)
        return events

    def run_until(self, t_s: float) -> list[SimEvent]:
        """Step until the clock reaches ``t_s``; return the events."""
        steps = int(round((t_s - self._t_s) / self._config.time_step_s))
        return self.step(max(steps, 0))

    def spawn(self, spec: ObjectSpec, x_m: float | None = None) -> int:
        """Put ``spec`` on the belt now (at ``x_m``, default the spawn line); return its id."""
        self._connected()
        position = self._pieces.spawn(spec, x_m)
        self._events.append(self.monitor.spawned(self._t_s, spec.object_id, spec.material,
                                                 position))
        return spec.object_id

    def make_object(self, material: Material, y_m: float = 0.0,
                    yaw_rad: float = 0.0) -> ObjectSpec:
        """A piece from the trial's generator, placed as asked (for scripted tests)."""
        return self._pieces.make(material, self._t_s, y_m, yaw_rad)

    def disturb(self, offset: Sequence[float], duration_s: float, station: int = 0) -> None:
        """Push robot ``station``: add ``offset`` (model joints) to its driven positions for a
        while."""
        self._stations[station].body.disturb(offset, self._t_s + duration_s)
        self._check_riding_now = True  # the robot jumps: wake what it may hit at once

    def camera_due(self) -> bool:
        """True (once per period) when a frame is due at ``camera.rate_hz`` of sim time."""
        rate = self._config.camera.rate_hz
        if rate <= 0.0 or self._t_s + 1e-9 < self._next_render_t_s:
            return False
        self._next_render_t_s += 1.0 / rate
        return True

    def render(self) -> CameraFrame:
        """Render the camera now (tens of ms: TinyRenderer)."""
        return self._camera.render(self.client, self._t_s, self._pieces.body_to_object)

    # -- what each station's gripper host asks of the world -----------------------------------

    def surface_distance(self, object_id: int, point_m: Sequence[float] | FloatArray,
                         max_distance_m: float) -> float:
        pb = self._connected()
        self._pieces.catch_up()
        if self._probe_shape < 0:
            self._probe_shape = pb.createCollisionShape(pybullet.GEOM_SPHERE, radius=1e-4)
        hits = pb.getClosestPoints(bodyA=self._pieces.body_id(object_id), bodyB=-1,
                                   distance=max_distance_m, collisionShapeB=self._probe_shape,
                                   collisionShapePositionB=list(map(float, point_m)))
        return min((h[8] for h in hits), default=float('inf'))

    def _attach(self, station: RobotStation, object_id: int) -> None:
        self._connected()
        self._pieces.wake(object_id)  # the TCP wakes it first; this is a safety net
        station.constraints[object_id] = station.body.hold(
            self._pieces.body_id(object_id), self._pieces.pose(object_id),
            self._config.gripper.attach_max_force_n)

    def _detach(self, station: RobotStation, object_id: int) -> None:
        self._connected()
        constraint = station.constraints.pop(object_id, None)
        if constraint is not None:
            station.body.release(constraint, self._pieces.body_id(object_id))

    # -- internals -----------------------------------------------------------------------------

    def _connected(self) -> Any:
        if self._pb is None:
            raise SimNotConnectedError('the world is not connected; call setup() first')
        return self._pb

    def _spawn_due(self) -> None:
        monitor = self.monitor
        for spec, position in self._pieces.spawn_due(self._t_s):
            self._events.append(monitor.spawned(self._t_s, spec.object_id, spec.material,
                                                position))

    def _on_belt(self, object_id: int) -> bool:
        return self.monitor.phase(object_id) is ObjectPhase.ON_BELT

    def _on_gripper_event(self, station: RobotStation, kind: GripperEventKind, object_id: int,
                          detail: str) -> None:
        monitor = self.monitor
        if kind is GripperEventKind.MISSED:
            position = station.body.tcp_pose()[:3, 3]
            event = monitor.missed(self._t_s, object_id, position, detail)
        else:
            position = self.object_pose(object_id)[:3, 3]
            event = (monitor.grasped(self._t_s, object_id, position)
                     if kind is GripperEventKind.ATTACHED
                     else monitor.released(self._t_s, object_id, position))
        self._events.append(dataclasses.replace(event, robot=station.index)
                            if station.index else event)

    def _observe(self) -> None:
        pieces = self._pieces
        new = self.monitor.update(self._t_s, pieces.dynamic_positions())
        finished = False
        for event in new:
            if event.kind in _FINISHED:
                pieces.finish(event.object_id, self._t_s)
                finished = True
        self._events.extend(new)
        if self._config.remove_finished_objects and (finished or self._linger_s > 0.0):
            pieces.remove_finished(self._t_s, self._linger_s)
