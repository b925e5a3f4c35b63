"""The simulated sorting cell: one class owning the pybullet client and the sim clock.

Lifecycle (py_trees style): ``SimWorld(...)`` is cheap and offline (records, the object
generator, the controller, the camera model); :meth:`SimWorld.setup` connects a physics client
(DIRECT unless a factory is injected) and builds the scene; :meth:`SimWorld.close` disconnects.

Each :meth:`SimWorld.step` (``time_step_s``, 240 Hz by default) does, in order: spawn due
objects; run the trajectory controller on the measured joints and drive the robot; run the
gripper's attach rules; step the physics; advance the clock ``t_s``; move belt slats that ran off
the end back to the start; derive ground-truth events from the object states.

Drive modes: KINEMATIC (default) sets every joint to the commanded position and velocity with
``resetJointState`` each step, so tracking is exact and robust (no gains to tune per robot),
and a disturbance is injected explicitly (:meth:`SimWorld.disturb`); MOTOR uses pybullet's
position motors (only for robots whose URDF joints are the model joints).
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass
from enum import Enum
from typing import Any, Callable, Mapping, Sequence

import numpy as np
import pybullet
from pybullet_utils.bullet_client import BulletClient
from scipy.spatial.transform import Rotation

from raapwaste_robots.model import CellDescription
from raapwaste_sim.camera import BeltCamera, CameraFrame
from raapwaste_sim.config import SimConfig, material_bins_of
from raapwaste_sim.controller import ControllerConfig, JointTrajectoryController
from raapwaste_sim.errors import SimConfigError, SimNotConnectedError, SimSetupError
from raapwaste_sim.events import (
    CellRegions, EventKind, EventMonitor, ObjectSnapshot, SimEvent)
from raapwaste_sim.gripper import GripperEventKind, SimGripper
from raapwaste_sim.materials import MATERIALS, Material
from raapwaste_sim.mount import RobotMount
from raapwaste_sim.objects import ObjectGenerator, ObjectSpec
from raapwaste_sim import scene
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


@dataclass(frozen=True)
class JointStateSample:
    """/joint_states as plain data, in the model's joint order."""

    stamp_s: float
    names: tuple[str, ...]
    positions: FloatArray
    velocities: FloatArray


@dataclass
class _Body:
    spec: ObjectSpec
    body_id: int
    finished_at_s: float | None = None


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
    """

    def __init__(self, config: SimConfig, robot: RobotMount, cell: CellDescription,
                 rng: np.random.Generator, controller_config: ControllerConfig | None = None,
                 drive_mode: DriveMode = DriveMode.KINEMATIC,
                 client_factory: ClientFactory = direct_client) -> None:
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
        self._after_step: list[tuple[int, float, float]] = []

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
        self._load_robot()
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
        return self._connected()

    @property
    def monitor(self) -> EventMonitor:
        if self._monitor is None:
            raise SimNotConnectedError('call setup() first')
        return self._monitor

    def joint_state(self) -> JointStateSample:
        return JointStateSample(self._t_s, self._robot.joint_names, self._q.copy(),
                                self._qd.copy())

    def object_ids(self) -> tuple[int, ...]:
        """Ids of the objects that exist in the physics engine now."""
        return tuple(self._bodies)

    def object_spec(self, object_id: int) -> ObjectSpec:
        return self._bodies[object_id].spec

    def object_pose(self, object_id: int) -> FloatArray:
        """``conveyor_T_object`` (frame at the piece's centre of mass)."""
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
        pb = self._connected()
        start = len(self._events)
        dt = self._config.time_step_s
        for _ in range(n):
            self._spawn_due()
            command = self._controller.update(self._t_s, self._q, self._qd)
            self._drive(command.positions, command.velocities)
            for event in self._gripper.update(dt, self):
                self._on_gripper_event(event.kind, event.object_id, event.detail)
            pb.stepSimulation()
            for index, value, velocity in self._after_step:
                pb.resetJointState(self._robot_id, index, value, velocity)
            self._steps += 1
            self._t_s = self._steps * dt
            if self._belt is not None:
                self._belt.after_step(dt)
            self._observe()
        return self._events[start:]

    def run_until(self, t_s: float) -> list[SimEvent]:
        """Step until the clock reaches ``t_s``; return the events."""
        steps = int(round((t_s - self._t_s) / self._config.time_step_s))
        return self.step(max(steps, 0))

    def spawn(self, spec: ObjectSpec, x_m: float | None = None) -> int:
        """Put ``spec`` on the belt now (at ``x_m``, default the spawn line); return its id."""
        pb = self._connected()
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
        self._bodies[spec.object_id] = _Body(spec, int(body))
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

    def camera_due(self) -> bool:
        """True (once per period) when a frame is due at ``camera.rate_hz`` of sim time."""
        rate = self._config.camera.rate_hz
        if rate <= 0.0 or self._t_s + 1e-9 < self._next_render_t_s:
            return False
        self._next_render_t_s += 1.0 / rate
        return True

    def render(self) -> CameraFrame:
        """Render the camera now (tens of ms: TinyRenderer)."""
        return self._camera.render(self._connected(), self._t_s, self._body_to_object)

    # -- GripperHost ---------------------------------------------------------------------------

    def surface_distance(self, object_id: int, point_m: Sequence[float],
                         max_distance_m: float) -> float:
        pb = self._connected()
        if self._probe_shape < 0:
            self._probe_shape = pb.createCollisionShape(pybullet.GEOM_SPHERE, radius=1e-4)
        hits = pb.getClosestPoints(bodyA=self._bodies[object_id].body_id, bodyB=-1,
                                   distance=max_distance_m, collisionShapeB=self._probe_shape,
                                   collisionShapePositionB=list(map(float, point_m)))
        return min((h[8] for h in hits), default=float('inf'))

    def attach(self, object_id: int) -> None:
        pb = self._connected()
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

    def _drive(self, positions: FloatArray, velocities: FloatArray) -> None:
        pb = self._pb
        target = positions + (self._disturbance if self._t_s < self._disturbance_until_s
                              else 0.0)
        if self._drive_mode is DriveMode.KINEMATIC:
            dt = self._config.time_step_s
            now = self._urdf_positions(target)
            ahead = self._urdf_positions(target + np.asarray(velocities) * dt)
            indices = [self._joint_index[name] for name in now]
            urdf_velocities = [(ahead[name] - value) / dt for name, value in now.items()]
            for index, value, velocity in zip(indices, now.values(), urdf_velocities):
                pb.resetJointState(self._robot_id, index, value, velocity)
            # Stiff velocity motors carry the commanded velocity through the step (so contacts
            # see a moving robot); after the step the joints are put exactly at q + qd dt.
            pb.setJointMotorControlArray(self._robot_id, indices, pybullet.VELOCITY_CONTROL,
                                         targetVelocities=urdf_velocities,
                                         forces=[_KINEMATIC_FORCE] * len(indices))
            self._after_step = list(zip(indices, ahead.values(), urdf_velocities))
            self._qd = np.array(velocities, dtype=np.float64)
            self._q = np.array(target, dtype=np.float64)
            return
        indices = [self._joint_index[n] for n in self._robot.joint_names]
        pb.setJointMotorControlArray(self._robot_id, indices, pybullet.POSITION_CONTROL,
                                     targetPositions=list(target),
                                     targetVelocities=list(velocities),
                                     forces=[1000.0] * len(indices))
        states = pb.getJointStates(self._robot_id, indices)
        self._q = np.array([s[0] for s in states])
        self._qd = np.array([s[1] for s in states])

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
        x0, y0 = self._config.spawn.spawn_x_m, spec.y_m
        r_new = float(np.linalg.norm(spec.shape.vertices_m[:, :2], axis=1).max())
        for oid, body in self._bodies.items():
            if body.finished_at_s is not None:
                continue
            p = self._pb.getBasePositionAndOrientation(body.body_id)[0]
            r_old = float(np.linalg.norm(body.spec.shape.vertices_m, axis=1).max())
            if np.hypot(p[0] - x0, p[1] - y0) < r_new + r_old + 0.005:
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
        pb = self._pb
        positions = {oid: pb.getBasePositionAndOrientation(b.body_id)[0]
                     for oid, b in self._bodies.items() if b.finished_at_s is None}
        new = self.monitor.update(self._t_s, positions)
        for event in new:
            if event.kind in (EventKind.PLACED, EventKind.DROPPED, EventKind.LEFT_BELT):
                self._bodies[event.object_id].finished_at_s = self._t_s
        self._events.extend(new)
        if self._config.remove_finished_objects:
            for oid in [oid for oid, b in self._bodies.items()
                        if b.finished_at_s is not None
                        and self._t_s - b.finished_at_s >= _FINISHED_LINGER_S]:
                body = self._bodies.pop(oid)
                self._body_to_object.pop(body.body_id, None)
                self._pb.removeBody(body.body_id)
