"""The simulated sorting cell: one class owning the pybullet client and the sim clock.

Lifecycle (py_trees style): ``SimWorld(...)`` is cheap and offline (records, the object
generator, the controller, the camera model); :meth:`SimWorld.setup` connects a physics client
(DIRECT unless a factory is injected) and builds the scene; :meth:`SimWorld.close` disconnects.

Each :meth:`SimWorld.step` (``time_step_s``, 240 Hz by default) does, in order: spawn due
objects; run the trajectory controller on the measured joints and drive the robot; run the
gripper's attach rules; step the physics; advance the clock ``t_s``; move belt slats that ran off
the end back to the start; derive ground-truth events from the object states; every few steps,
let still pieces on the belt ride kinematically and wake those something comes near
(:mod:`raapwaste_sim.riding`). Finished pieces (placed, dropped, off the belt's end) leave the
engine at once when no camera renders them, else after a second (to be seen falling).

Drive modes: KINEMATIC (default) sets every joint to the commanded position and velocity with
``resetJointState`` each step, so tracking is exact and robust (no gains to tune per robot),
and a disturbance is injected explicitly (:meth:`SimWorld.disturb`); stiff velocity motors carry
the commanded velocity through the step (so contacts see a moving robot), and the joints are put
exactly at q + qd dt again before anything reads the engine after the step. MOTOR uses
pybullet's position motors (only for robots whose URDF joints are the model joints).
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from enum import Enum
from typing import Any

import numpy as np
import pybullet
from pybullet_utils.bullet_client import BulletClient
from scipy.spatial.transform import Rotation

from raapwaste_robots.materials import Material
from raapwaste_robots.model import CellDescription, JointStateSample
from raapwaste_sim import scene
from raapwaste_sim.camera import BeltCamera, CameraFrame
from raapwaste_sim.config import SimConfig, material_bins_of
from raapwaste_sim.controller import ControllerConfig, JointTrajectoryController
from raapwaste_sim.errors import SimConfigError, SimNotConnectedError, SimSetupError
from raapwaste_sim.events import (
    CellRegions,
    EventKind,
    EventMonitor,
    ObjectPhase,
    ObjectSnapshot,
    SimEvent,
)
from raapwaste_sim.gripper import GripperEventKind, SimGripper
from raapwaste_sim.materials import MATERIALS
from raapwaste_sim.mount import RobotMount
from raapwaste_sim.objects import ObjectGenerator, ObjectSpec
from raapwaste_sim.riding import RidingConfig, Wakers, gaps_m, is_still
from raapwaste_sim.trajectory import FloatArray

ClientFactory = Callable[[], Any]

_FINISHED_LINGER_S = 1.0
_KINEMATIC_FORCE = 1e5


class DriveMode(Enum):
    """How the controller's command reaches the pybullet joints."""

    KINEMATIC = 'kinematic'
    """resetJointState to the command each step: exact tracking (see the module docstring)."""
    MOTOR = 'motor'
    """Position motors with velocity feed-forward: tracking with dynamics."""


@dataclass
class _Body:
    spec: ObjectSpec
    body_id: int
    radius_m: float  # of the sphere around the hull (centre of mass at its centre)
    finished_at_s: float | None = None
    riding: bool = False  # kinematic at belt speed (raapwaste_sim.riding)
    still_checks: int = 0


def direct_client() -> Any:
    """A headless pybullet client (the default)."""
    return BulletClient(connection_mode=pybullet.DIRECT)


class SimWorld:
    """The cell: belt, bins, stand, robot, objects, camera, controller, gripper and clock.

    Args:
        config: Sim parameters.
        robot: The robot to mount.
        cell: Bin poses and static shapes (conveyor frame); its belt values are checked against
            ``config.belt`` (the sim's config is authoritative).
        rng: The trial's random generator (object arrivals and shapes).
        controller_config: Default tolerances of the trajectory controller.
        drive_mode: How joints are driven.
        client_factory: Makes the physics client in :meth:`setup` (DIRECT by default).
        riding: When still pieces on the belt move kinematically (default: on; disabled, every
            piece is always a dynamic body).
    """

    def __init__(self, config: SimConfig, robot: RobotMount, cell: CellDescription,
                 rng: np.random.Generator, controller_config: ControllerConfig | None = None,
                 drive_mode: DriveMode = DriveMode.KINEMATIC,
                 client_factory: ClientFactory = direct_client,
                 riding: RidingConfig | None = None) -> None:
        if drive_mode is DriveMode.MOTOR and robot.urdf_joint_map is not None:
            raise SimConfigError('drive_mode = motor needs URDF joints equal to the model joints')
        if len(robot.home) != len(robot.joint_names):
            raise SimConfigError(f'robot.home has {len(robot.home)} values for '
                                 f'{len(robot.joint_names)} joints')
        self._config = config
        self._robot = robot
        self._cell = cell
        self._drive_mode = drive_mode
        self._client_factory = client_factory
        self._generator = ObjectGenerator(config.spawn, rng)
        self._controller = JointTrajectoryController(robot.joint_names, controller_config)
        self._gripper = SimGripper(robot.gripper, config.gripper)
        self._camera = BeltCamera(config.camera)
        self._pb: Any = None
        self._t_s = 0.0
        self._steps = 0
        self._q = np.array(robot.home, dtype=np.float64)
        self._qd = np.zeros_like(self._q)
        self._disturbance = np.zeros_like(self._q)
        self._disturbance_until_s = -1.0
        self._bodies: dict[int, _Body] = {}
        self._body_to_object: dict[int, int] = {}
        self._pending: deque[ObjectSpec] = deque()
        self._next_spec: ObjectSpec | None = None
        self._constraints: dict[int, int] = {}
        self._events: list[SimEvent] = []
        self._monitor: EventMonitor | None = None
        self._belt: scene.SlatBelt | None = None
        self._robot_id = -1
        self._joint_index: dict[str, int] = {}
        self._tool_link = -1
        self._next_render_t_s = 0.0
        self._probe_shape = -1
        self._riding = riding if riding is not None else RidingConfig()
        self._settle_checks = self._riding.settle_checks(config.time_step_s)
        self._riding_counts = {'slept': 0, 'woken': 0}
        self._check_riding_now = False
        self._collision_links: list[int] = []
        self._previous_boxes: FloatArray | None = None
        self._drive_indices: dict[tuple[str, ...], list[int]] = {}
        self._motor_velocities: list[float] | None = None
        # The joints' exact state in the engine, set lazily: (q, qd, at the step's end, their
        # URDF values if known). The next step's drive sets the joints anyway, so only a read
        # in between (tcp_pose, render, client, the riding checks) needs it.
        self._after_step: tuple[FloatArray, FloatArray, bool, Any] | None = None
        self._engine_step: Callable[[], Any] = lambda: None  # bound in setup
        self._base_pose: Callable[..., Any] = lambda body: None
        self._reset_joints: Callable[..., Any] = lambda *a, **k: None
        self._ahead: tuple[FloatArray, FloatArray, bool, Any] | None = None
        self._lag_steps = 0  # physics steps skipped while every piece rode (see step)
        self._riding_now = 0  # how many of the bodies ride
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
        self._pb = self._client_factory()
        self._probe_shape = -1
        pb, cfg = self._pb, self._config
        pb.resetSimulation()
        pb.setGravity(0.0, 0.0, -cfg.gravity_mps2)
        pb.setTimeStep(cfg.time_step_s)
        scene.add_floor(pb, cfg.belt)
        self._belt = scene.SlatBelt(pb, cfg.belt)
        cell = self._cell
        static_names = {shape.name for shape in cell.static}
        # The cell's 'belt' slab is replaced by the moving slats; the rest is built as given.
        for shape in cell.static:
            if shape.name != 'belt':
                scene.add_shape(pb, shape, scene.BIN_RGBA if '#' in shape.name
                                else scene.STEEL_RGBA)
        if not cell.static:
            scene.add_conveyor_frame(pb, cfg.belt)
        regions = []
        for name, conveyor_T_bin in cell.bins.items():
            default = (cfg.bins.size_x_m, cfg.bins.size_y_m, cfg.bins.depth_m)
            size = tuple(cell.bin_sizes_m.get(name, default))
            built = any(n.startswith(f'{name}#') for n in static_names)
            region, _ = scene.add_bin(pb, name, np.asarray(conveyor_T_bin), size,
                                      cfg.bins.wall_m, build=not built)
            regions.append(region)
        for shape in self._robot.stand:
            scene.add_shape(pb, shape)
        if not self._robot.stand:
            scene.add_stand(pb, self._robot.conveyor_T_base, cfg.belt)
        self._monitor = EventMonitor(CellRegions(
            cfg.belt.start_x_m, cfg.belt.end_x_m, cfg.belt.width_m / 2.0, cfg.belt.floor_z_m,
            tuple(regions)))
        self._motor_velocities, self._previous_boxes, self._lag_steps = None, None, 0
        # Bound once: the client's attribute lookup costs as much as a cheap call, every step.
        self._engine_step = pb.stepSimulation
        self._base_pose = pb.getBasePositionAndOrientation
        self._reset_joints = pb.resetJointStatesMultiDof
        self._riding_now = sum(1 for b in self._bodies.values() if b.riding)
        self._after_step = self._ahead = None
        self._load_robot()
        self._collision_links = [link for link in range(-1, pb.getNumJoints(self._robot_id))
                                 if pb.getCollisionShapeData(self._robot_id, link)]
        self._next_spec = self._generator.next()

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
    def controller(self) -> JointTrajectoryController:
        return self._controller

    @property
    def gripper(self) -> SimGripper:
        return self._gripper

    @property
    def camera(self) -> BeltCamera:
        return self._camera

    @property
    def events(self) -> tuple[SimEvent, ...]:
        """Every event of the trial so far."""
        return tuple(self._events)

    @property
    def client(self) -> Any:
        """The connected pybullet client (for tests and tools; the world owns it)."""
        pb = self._connected()
        self._catch_up()
        self._sync_robot()
        return pb

    @property
    def monitor(self) -> EventMonitor:
        if self._monitor is None:
            raise SimNotConnectedError('call setup() first')
        return self._monitor

    @property
    def riding_counts(self) -> dict[str, int]:
        """How often pieces went to sleep on the belt and woke again; how many ride now."""
        return {**self._riding_counts, 'riding': self._riding_now}

    def joint_state(self) -> JointStateSample:
        """The joint state now, as ``/joint_states`` reports it."""
        return JointStateSample(self._robot.joint_names, tuple(map(float, self._q)),
                                tuple(map(float, self._qd)), self._t_s)

    def object_ids(self) -> tuple[int, ...]:
        """Ids of the objects that exist in the physics engine now."""
        return tuple(self._bodies)

    def object_spec(self, object_id: int) -> ObjectSpec:
        return self._bodies[object_id].spec

    def object_pose(self, object_id: int) -> FloatArray:
        """``conveyor_T_object`` (frame at the piece's centre of mass)."""
        self._catch_up()
        position, quaternion = self._connected().getBasePositionAndOrientation(
            self._bodies[object_id].body_id)
        return scene.transform_of(position, quaternion)

    def object_velocity(self, object_id: int) -> FloatArray:
        linear, _ = self._connected().getBaseVelocity(self._bodies[object_id].body_id)
        return np.asarray(linear, dtype=np.float64)

    def object_snapshots(self) -> list[ObjectSnapshot]:
        """Ground truth of every live object (not yet finished)."""
        return [ObjectSnapshot(oid, b.spec.material, self.object_pose(oid),
                               b.spec.shape.vertices_m)
                for oid, b in self._bodies.items() if b.finished_at_s is None]

    def tcp_pose(self) -> FloatArray:
        """``conveyor_T_tcp`` from the tool link's pose in the engine and the gripper offset."""
        pb = self._connected()
        self._sync_robot()
        if self._tool_link < 0:
            position, quaternion = pb.getBasePositionAndOrientation(self._robot_id)
        else:
            state = pb.getLinkState(self._robot_id, self._tool_link, computeForwardKinematics=1)
            position, quaternion = state[4], state[5]
        return scene.transform_of(position, quaternion) @ np.asarray(
            self._robot.gripper.flange_T_tcp)

    # -- stepping ------------------------------------------------------------------------------

    def step(self, n: int = 1) -> list[SimEvent]:
        """Advance ``n`` physics steps; return the events they produced."""
        self._connected()
        step_simulation = self._engine_step
        start = len(self._events)
        dt = self._config.time_step_s
        riding = self._riding
        # MOTOR drive: the robot itself is dynamic, so every step runs the engine.
        kinematic = riding.enabled and self._drive_mode is DriveMode.KINEMATIC
        for _ in range(n):
            self._spawn_due()
            command = self._controller.update(self._t_s, self._q, self._qd)
            # Every piece riding (none dynamic, none held): a physics step would only move the
            # kinematic bodies. Skip it; they are moved on when next needed (_catch_up).
            idle = kinematic and self._all_riding()
            if not idle:
                self._catch_up()
            self._drive(command.positions, command.velocities, engine=not idle)
            for event in self._gripper.update(dt, self):
                self._on_gripper_event(event.kind, event.object_id, event.detail)
            if idle and not self._all_riding():  # the gripper took a piece: step after all
                idle = False
                self._catch_up()
                self._drive(command.positions, command.velocities)
            if idle:
                self._lag_steps += 1
            else:
                step_simulation()
            self._after_step = self._ahead  # the joints exactly at q + qd dt, when read
            self._steps += 1
            self._t_s = self._steps * dt
            if self._belt is not None:
                self._belt.after_step(dt)
            self._observe()
            if riding.enabled and (self._check_riding_now
                                   or self._steps % riding.check_period_steps == 0):
                self._update_riding()
        return self._events[start:]

    def run_until(self, t_s: float) -> list[SimEvent]:
        """Step until the clock reaches ``t_s``; return the events."""
        steps = int(round((t_s - self._t_s) / self._config.time_step_s))
        return self.step(max(steps, 0))

    def spawn(self, spec: ObjectSpec, x_m: float | None = None) -> int:
        """Put ``spec`` on the belt now (at ``x_m``, default the spawn line); return its id."""
        pb = self._connected()
        self._catch_up()  # the new piece lands on the slats where they are now
        cfg = self._config.spawn
        shape = spec.shape
        rotation = Rotation.from_euler('z', spec.yaw_rad)
        z = -float((shape.vertices_m @ rotation.as_matrix().T)[:, 2].min()) + cfg.drop_height_m
        col = pb.createCollisionShape(pybullet.GEOM_MESH, vertices=shape.vertices_m.tolist())
        vis = pb.createVisualShape(pybullet.GEOM_MESH, vertices=shape.vertices_m.tolist(),
                                   indices=shape.triangles.reshape(-1).tolist(),
                                   rgbaColor=list(spec.rgba))
        x = cfg.spawn_x_m if x_m is None else x_m
        body = pb.createMultiBody(spec.mass_kg, col, vis, basePosition=[x, spec.y_m, z],
                                  baseOrientation=list(rotation.as_quat()))
        pb.changeDynamics(body, -1, lateralFriction=MATERIALS[spec.material].friction)
        radius = float(np.linalg.norm(shape.vertices_m, axis=1).max())
        self._bodies[spec.object_id] = _Body(spec, int(body), radius)
        self._body_to_object[int(body)] = spec.object_id
        self._events.append(self.monitor.spawned(self._t_s, spec.object_id, spec.material,
                                                 (x, spec.y_m, z)))
        return spec.object_id

    def make_object(self, material: Material, y_m: float = 0.0,
                    yaw_rad: float = 0.0) -> ObjectSpec:
        """A piece from the trial's generator, placed as asked (for scripted tests)."""
        return self._generator.make(material, self._t_s, y_m, yaw_rad)

    def disturb(self, offset: Sequence[float], duration_s: float) -> None:
        """Push the robot: add ``offset`` (model joints) to the driven positions for a while."""
        self._disturbance = np.asarray(offset, dtype=np.float64)
        self._disturbance_until_s = self._t_s + duration_s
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
        return self._camera.render(self.client, self._t_s, self._body_to_object)

    # -- GripperHost ---------------------------------------------------------------------------

    def surface_distance(self, object_id: int, point_m: Sequence[float] | FloatArray,
                         max_distance_m: float) -> float:
        pb = self._connected()
        self._catch_up()
        if self._probe_shape < 0:
            self._probe_shape = pb.createCollisionShape(pybullet.GEOM_SPHERE, radius=1e-4)
        hits = pb.getClosestPoints(bodyA=self._bodies[object_id].body_id, bodyB=-1,
                                   distance=max_distance_m, collisionShapeB=self._probe_shape,
                                   collisionShapePositionB=list(map(float, point_m)))
        return min((h[8] for h in hits), default=float('inf'))

    def attach(self, object_id: int) -> None:
        pb = self._connected()
        if self._bodies[object_id].riding:  # the TCP wakes it first; this is a safety net
            self._wake(self._bodies[object_id])
        body = self._bodies[object_id].body_id
        tcp = self.tcp_pose()
        flange = tcp @ np.linalg.inv(np.asarray(self._robot.gripper.flange_T_tcp))
        flange_T_object = np.linalg.inv(flange) @ self.object_pose(object_id)
        position, quaternion = scene.pose_of(flange_T_object)
        constraint = pb.createConstraint(
            self._robot_id, self._tool_link, body, -1, pybullet.JOINT_FIXED, [0.0, 0.0, 0.0],
            parentFramePosition=position, childFramePosition=[0.0, 0.0, 0.0],
            parentFrameOrientation=quaternion)
        pb.changeConstraint(constraint, maxForce=self._config.gripper.attach_max_force_n)
        for link in range(-1, pb.getNumJoints(self._robot_id)):
            pb.setCollisionFilterPair(self._robot_id, body, link, -1, 0)
        self._constraints[object_id] = int(constraint)

    def detach(self, object_id: int) -> None:
        pb = self._connected()
        constraint = self._constraints.pop(object_id, None)
        if constraint is None:
            return
        pb.removeConstraint(constraint)
        body = self._bodies[object_id].body_id
        for link in range(-1, pb.getNumJoints(self._robot_id)):
            pb.setCollisionFilterPair(self._robot_id, body, link, -1, 1)

    # -- internals -----------------------------------------------------------------------------

    def _connected(self) -> Any:
        if self._pb is None:
            raise SimNotConnectedError('the world is not connected; call setup() first')
        return self._pb

    def _load_robot(self) -> None:
        pb, robot = self._pb, self._robot
        position, quaternion = scene.pose_of(np.asarray(robot.conveyor_T_base))
        try:
            self._robot_id = int(pb.loadURDF(str(robot.urdf_path), basePosition=position,
                                             baseOrientation=quaternion, useFixedBase=True))
        except pybullet.error as exc:
            raise SimSetupError(f'could not load the robot URDF {robot.urdf_path}') from exc
        links: dict[str, int] = {}
        for j in range(pb.getNumJoints(self._robot_id)):
            info = pb.getJointInfo(self._robot_id, j)
            if info[2] != pybullet.JOINT_FIXED:
                self._joint_index[info[1].decode()] = j
            links[info[12].decode()] = j
        urdf_joints = self._urdf_positions(self._q).keys()
        missing = [name for name in urdf_joints if name not in self._joint_index]
        if missing:
            raise SimSetupError(f'URDF {robot.urdf_path} lacks joints {missing}; it has '
                                f'{sorted(self._joint_index)}')
        base_name = pb.getBodyInfo(self._robot_id)[0].decode()
        if robot.tool_link in ('', None):
            self._tool_link = pb.getNumJoints(self._robot_id) - 1
        elif robot.tool_link == base_name:
            self._tool_link = -1
        elif robot.tool_link in links:
            self._tool_link = links[robot.tool_link]
        else:
            raise SimSetupError(f'URDF {robot.urdf_path} has no link {robot.tool_link!r}; '
                                f'links: {sorted(links)}')
        self._drive(self._q, self._qd)

    def _urdf_positions(self, q: FloatArray) -> Mapping[str, float]:
        if self._robot.urdf_joint_map is not None:
            return self._robot.urdf_joint_map(q)
        return dict(zip(self._robot.joint_names, map(float, q)))

    def _drive(self, positions: FloatArray, velocities: FloatArray,
               engine: bool = True) -> None:
        """Command the joints; ``engine`` False: only note the state, set lazily when read."""
        pb = self._pb
        target = positions + (self._disturbance if self._t_s < self._disturbance_until_s
                              else 0.0)
        if self._drive_mode is DriveMode.KINEMATIC:
            self._qd = np.array(velocities, dtype=np.float64)
            self._q = np.array(target, dtype=np.float64)
            self._ahead = (self._q, self._qd, True, None)
            if not engine:  # nothing dynamic to touch: the state at t, for reads until the step
                self._after_step = (self._q, self._qd, False, None)
                return
            self._after_step = None  # set now; what the last step left is obsolete
            state = self._urdf_state(self._q, self._qd)
            indices, values, later, urdf_velocities = state
            self._ahead = (self._q, self._qd, True, state)
            self._reset_joints(self._robot_id, indices, targetValues=[[v] for v in values],
                               targetVelocities=[[w] for w in urdf_velocities])
            # Stiff velocity motors carry the commanded velocity through the step (so contacts
            # see a moving robot); their targets persist in the engine until changed.
            if urdf_velocities != self._motor_velocities:
                pb.setJointMotorControlArray(self._robot_id, indices, pybullet.VELOCITY_CONTROL,
                                             targetVelocities=urdf_velocities,
                                             forces=[_KINEMATIC_FORCE] * len(indices))
                self._motor_velocities = urdf_velocities
            return
        indices = [self._joint_index[n] for n in self._robot.joint_names]
        pb.setJointMotorControlArray(self._robot_id, indices, pybullet.POSITION_CONTROL,
                                     targetPositions=list(target),
                                     targetVelocities=list(velocities),
                                     forces=[1000.0] * len(indices))
        states = pb.getJointStates(self._robot_id, indices)
        self._q = np.array([s[0] for s in states])
        self._qd = np.array([s[1] for s in states])

    def _urdf_state(self, q: FloatArray, qd: FloatArray
                    ) -> tuple[list[int], list[float], list[float], list[float]]:
        """URDF joint indices, positions at q and at q + qd dt, and the velocities between."""
        dt = self._config.time_step_s
        now = self._urdf_positions(q)
        ahead = self._urdf_positions(q + qd * dt)
        names = tuple(now)
        indices = self._drive_indices.get(names)
        if indices is None:
            indices = self._drive_indices[names] = [self._joint_index[n] for n in names]
        values = list(now.values())
        later = [ahead[name] for name in names]
        return indices, values, later, [(a - v) / dt for a, v in zip(later, values)]

    def _spawn_due(self) -> None:
        while self._next_spec is not None and self._next_spec.arrival_t_s <= self._t_s:
            self._pending.append(self._next_spec)
            self._next_spec = self._generator.next()
        while self._pending:
            spec = self._pending[0]
            waited = self._t_s - spec.arrival_t_s
            if self._spawn_blocked(spec) and waited < self._config.spawn.max_spawn_delay_s:
                return  # keep order; the belt clears the spawn line within a fraction of a s
            self._pending.popleft()
            self.spawn(spec)

    def _spawn_blocked(self, spec: ObjectSpec) -> bool:
        self._catch_up()
        x0, y0 = self._config.spawn.spawn_x_m, spec.y_m
        r_new = float(np.linalg.norm(spec.shape.vertices_m[:, :2], axis=1).max())
        for body in self._bodies.values():
            if body.finished_at_s is not None:
                continue
            p = self._pb.getBasePositionAndOrientation(body.body_id)[0]
            if math.hypot(p[0] - x0, p[1] - y0) < r_new + body.radius_m + 0.005:
                return True
        return False

    def _on_gripper_event(self, kind: GripperEventKind, object_id: int, detail: str) -> None:
        monitor = self.monitor
        if kind is GripperEventKind.MISSED:
            position = self.tcp_pose()[:3, 3]
            self._events.append(monitor.missed(self._t_s, object_id, position, detail))
            return
        position = self.object_pose(object_id)[:3, 3]
        if kind is GripperEventKind.ATTACHED:
            self._events.append(monitor.grasped(self._t_s, object_id, position))
        else:
            self._events.append(monitor.released(self._t_s, object_id, position))

    def _observe(self) -> None:
        # A riding piece moves with the belt, woken before the belt's end: it cannot change
        # phase, so only the dynamic ones are looked at.
        base_pose = self._base_pose
        positions = {oid: base_pose(b.body_id)[0] for oid, b in self._bodies.items()
                     if b.finished_at_s is None and not b.riding}
        new = self.monitor.update(self._t_s, positions)
        finished = False
        for event in new:
            if event.kind in (EventKind.PLACED, EventKind.DROPPED, EventKind.LEFT_BELT):
                self._bodies[event.object_id].finished_at_s = self._t_s
                finished = True
        self._events.extend(new)
        if self._config.remove_finished_objects and (finished or self._linger_s > 0.0):
            for oid in [oid for oid, b in self._bodies.items()
                        if b.finished_at_s is not None
                        and self._t_s - b.finished_at_s >= self._linger_s]:
                body = self._bodies.pop(oid)
                self._riding_now -= body.riding  # never: riding pieces do not finish
                self._body_to_object.pop(body.body_id, None)
                self._pb.removeBody(body.body_id)

    # -- riding pieces (raapwaste_sim.riding) --------------------------------------------------

    def _all_riding(self) -> bool:
        return self._riding_now == len(self._bodies)

    def _catch_up(self) -> None:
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

    def _sync_robot(self) -> None:
        """Put the joints exactly where the last step's command left them (see _drive)."""
        if self._after_step is not None and self._pb is not None:
            q, qd, at_end, state = self._after_step
            indices, values, later, velocities = state or self._urdf_state(q, qd)
            self._pb.resetJointStatesMultiDof(
                self._robot_id, indices, targetValues=[[v] for v in (later if at_end else values)],
                targetVelocities=[[w] for w in velocities])
            self._after_step = None

    def _update_riding(self) -> None:
        """Put still pieces with nothing near to sleep; wake sleeping ones something nears."""
        self._check_riding_now = False
        live = [b for b in self._bodies.values() if b.finished_at_s is None]
        cfg, pb = self._riding, self._pb
        belt = self._config.belt
        period_s = cfg.check_period_steps * self._config.time_step_s
        wakers, still = self._wakers(live, period_s)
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

    def _wakers(self, live: list[_Body], period_s: float) -> tuple[Wakers, list[_Body]]:
        """The robot's link boxes, the TCP and the moving pieces; and the still pieces.

        Reaches: twice what each travelled (links) or would travel (pieces, relative to the
        belt) in one check period, plus the belt's travel, since sleeping pieces move too.
        """
        pb, belt_v = self._pb, self._config.belt.speed_mps
        held = self._gripper.held_object_id
        monitor = self.monitor
        centres, radii, reaches, still = [], [], [], []
        for body in live:
            if body.riding:
                continue
            linear, angular = pb.getBaseVelocity(body.body_id)
            oid = body.spec.object_id
            if (oid != held and monitor.phase(oid) is ObjectPhase.ON_BELT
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
        self._sync_robot()
        robot, get_aabb = self._robot_id, pb.getAABB
        boxes = np.array([v for link in self._collision_links
                          for corner in get_aabb(robot, link) for v in corner]).reshape(-1, 2, 3)
        previous = self._previous_boxes
        # First check: no motion known yet; assume a fast robot (0.1 m a period).
        moved = (np.full(len(boxes), 0.1) if previous is None or previous.shape != boxes.shape
                 else np.abs(boxes - previous).max(axis=(1, 2)))
        self._previous_boxes = boxes
        box_reach = 2.0 * moved + belt_v * period_s
        centres.append(self._tcp_position())
        radii.append(max(self._robot.gripper.cup_radius_m, 0.02))
        reaches.append(float(box_reach.max(initial=0.0)))
        wakers = Wakers(boxes[:, 0], boxes[:, 1], box_reach, np.array(centres, dtype=np.float64),
                        np.array(radii), np.array(reaches))
        return wakers, still

    def _tcp_position(self) -> tuple[float, float, float]:
        """The TCP's position (as :meth:`tcp_pose`, without building the 4x4 matrices)."""
        pb = self._pb
        if self._tool_link < 0:
            p, q = pb.getBasePositionAndOrientation(self._robot_id)
        else:
            state = pb.getLinkState(self._robot_id, self._tool_link, computeForwardKinematics=1)
            p, q = state[4], state[5]
        r = pb.getMatrixFromQuaternion(q)
        t = self._robot.gripper.flange_T_tcp
        x, y, z = float(t[0][3]), float(t[1][3]), float(t[2][3])
        return (p[0] + r[0] * x + r[1] * y + r[2] * z, p[1] + r[3] * x + r[4] * y + r[5] * z,
                p[2] + r[6] * x + r[7] * y + r[8] * z)

    def _sleep(self, body: _Body) -> None:
        self._pb.changeDynamics(body.body_id, -1, mass=0.0)
        self._pb.resetBaseVelocity(body.body_id, [self._config.belt.speed_mps, 0.0, 0.0],
                                   [0.0, 0.0, 0.0])
        body.riding = True
        self._riding_now += 1
        self._riding_counts['slept'] += 1

    def _wake(self, body: _Body) -> None:
        self._catch_up()
        self._pb.changeDynamics(body.body_id, -1, mass=body.spec.mass_kg)
        self._pb.resetBaseVelocity(body.body_id, [self._config.belt.speed_mps, 0.0, 0.0],
                                   [0.0, 0.0, 0.0])
        body.riding, body.still_checks = False, 0
        self._riding_now -= 1
        self._riding_counts['woken'] += 1
