"""The robot in the physics engine: its URDF body, the drive of its joints, the TCP read back.

Drive modes: KINEMATIC (default) sets every joint with ``resetJointState`` each step to the
state of a servo model (:class:`~raapwaste_sim.config.DriveConfig`: velocity feed-forward, a
position loop of time constant ``servo_lag_s``, the joint's velocity and acceleration limits),
so a feasible plan is tracked exactly and robustly (no gains to tune per robot) and an
infeasible one falls behind as on the arm; a disturbance is injected explicitly
(:meth:`RobotBody.disturb`). Stiff velocity motors carry the servo's velocity through the step
(so contacts see a moving robot), and the joints are put exactly at q + qd dt again before
anything reads the engine after the step (:meth:`sync`). The measured state is the servo's at
the current time. MOTOR uses pybullet's position motors (only for robots whose URDF joints are
the model joints).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from enum import Enum
from typing import Any

import numpy as np
import pybullet

from raapwaste_robots.model import JointStateSample
from raapwaste_sim import scene
from raapwaste_sim.config import DriveConfig
from raapwaste_sim.errors import SimConfigError, SimSetupError
from raapwaste_sim.mount import RobotMount
from raapwaste_sim.trajectory import FloatArray

_KINEMATIC_FORCE = 1e5
_MOTOR_FORCE = 1000.0

UrdfState = tuple[list[int], list[float], list[float], list[float]]
"""URDF joint indices, positions at q and at q + qd dt, and the velocities between."""


class DriveMode(Enum):
    """How the controller's command reaches the pybullet joints."""

    KINEMATIC = 'kinematic'
    """resetJointState to the command each step: exact tracking (see the module docstring)."""
    MOTOR = 'motor'
    """Position motors with velocity feed-forward: tracking with dynamics."""


class RobotBody:
    """The mounted robot: loaded into a client by :meth:`load`, driven by :meth:`drive`.

    Args:
        mount: The robot to load.
        drive_mode: How joints are driven.
        time_step_s: The physics step (the kinematic drive sets the joints one step ahead).
        drive: The servo model of the kinematic drive.
    """

    def __init__(self, mount: RobotMount, drive_mode: DriveMode, time_step_s: float,
                 drive: DriveConfig | None = None) -> None:
        if drive_mode is DriveMode.MOTOR and mount.urdf_joint_map is not None:
            raise SimConfigError('drive_mode = motor needs URDF joints equal to the model joints')
        if len(mount.home) != len(mount.joint_names):
            raise SimConfigError(f'robot.home has {len(mount.home)} values for '
                                 f'{len(mount.joint_names)} joints')
        self._mount = mount
        self._drive_mode = drive_mode
        self._dt = time_step_s
        n = len(mount.joint_names)
        cfg = drive or DriveConfig()
        self._servo_lag_s = cfg.servo_lag_s
        self._max_velocity = (np.asarray(mount.velocity_limits, dtype=np.float64)
                              * cfg.velocity_limit_factor if mount.velocity_limits
                              else np.full(n, np.inf))
        self._max_acceleration = (np.asarray(mount.acceleration_limits, dtype=np.float64)
                                  * cfg.acceleration_limit_factor if mount.acceleration_limits
                                  else np.full(n, np.inf))
        self._pb: Any = None
        self._q = np.array(mount.home, dtype=np.float64)
        self._qd = np.zeros_like(self._q)
        self._disturbance = np.zeros_like(self._q)
        self._disturbance_until_s = -1.0
        self.body_id = -1
        self._joint_index: dict[str, int] = {}
        self._tool_link = -1
        self._collision_links: list[int] = []
        self._drive_indices: dict[tuple[str, ...], list[int]] = {}
        self._motor_velocities: list[float] | None = None
        self._reset_joints: Any = None  # bound in load
        # The joints' exact state in the engine, set lazily: (q, qd, at the step's end, their
        # URDF values if known). The next step's drive sets the joints anyway, so only a read
        # in between (the TCP, a render, the client, the riding checks) needs it.
        self._after_step: tuple[FloatArray, FloatArray, bool, UrdfState | None] | None = None
        self._ahead: tuple[FloatArray, FloatArray, bool, UrdfState | None] | None = None

    @property
    def mount(self) -> RobotMount:
        return self._mount

    @property
    def kinematic(self) -> bool:
        """True when the drive sets the joints (nothing of the robot is dynamic)."""
        return self._drive_mode is DriveMode.KINEMATIC

    @property
    def q(self) -> FloatArray:
        """Measured joint positions (model joints), as driven by the last command."""
        return self._q

    @property
    def qd(self) -> FloatArray:
        """Measured joint velocities (model joints)."""
        return self._qd

    def joint_state(self, t_s: float) -> JointStateSample:
        """The joint state, as ``/joint_states`` reports it."""
        return JointStateSample(self._mount.joint_names, tuple(map(float, self._q)),
                                tuple(map(float, self._qd)), t_s)

    # -- loading -------------------------------------------------------------------------------

    def load(self, pb: Any, t_s: float) -> None:
        """Load the URDF into ``pb`` and put the joints at their state at ``t_s``.

        Raises:
            SimSetupError: The URDF did not load, or lacks a named joint or link.
        """
        self._pb = pb
        # Bound once: the client's attribute lookup costs as much as a cheap call, every step.
        self._reset_joints = pb.resetJointStatesMultiDof
        self._motor_velocities = None
        self._after_step = self._ahead = None
        robot = self._mount
        position, quaternion = scene.pose_of(np.asarray(robot.conveyor_T_base))
        try:
            self.body_id = int(pb.loadURDF(str(robot.urdf_path), basePosition=position,
                                           baseOrientation=quaternion, useFixedBase=True))
        except pybullet.error as exc:
            raise SimSetupError(f'could not load the robot URDF {robot.urdf_path}') from exc
        links: dict[str, int] = {}
        for j in range(pb.getNumJoints(self.body_id)):
            info = pb.getJointInfo(self.body_id, j)
            if info[2] != pybullet.JOINT_FIXED:
                self._joint_index[info[1].decode()] = j
            links[info[12].decode()] = j
        urdf_joints = self._urdf_positions(self._q).keys()
        missing = [name for name in urdf_joints if name not in self._joint_index]
        if missing:
            raise SimSetupError(f'URDF {robot.urdf_path} lacks joints {missing}; it has '
                                f'{sorted(self._joint_index)}')
        base_name = pb.getBodyInfo(self.body_id)[0].decode()
        if robot.tool_link in ('', None):
            self._tool_link = pb.getNumJoints(self.body_id) - 1
        elif robot.tool_link == base_name:
            self._tool_link = -1
        elif robot.tool_link in links:
            self._tool_link = links[robot.tool_link]
        else:
            raise SimSetupError(f'URDF {robot.urdf_path} has no link {robot.tool_link!r}; '
                                f'links: {sorted(links)}')
        self.drive(self._q, self._qd, t_s)
        self._collision_links = [link for link in range(-1, pb.getNumJoints(self.body_id))
                                 if pb.getCollisionShapeData(self.body_id, link)]

    # -- driving -------------------------------------------------------------------------------

    def disturb(self, offset: Sequence[float], until_s: float) -> None:
        """Add ``offset`` (model joints) to the driven positions until ``until_s``."""
        self._disturbance = np.asarray(offset, dtype=np.float64)
        self._disturbance_until_s = until_s

    def drive(self, positions: FloatArray, velocities: FloatArray, t_s: float,
              engine: bool = True) -> None:
        """Command the joints; ``engine`` False: only note the state, set lazily when read."""
        pb = self._pb
        target = positions + (self._disturbance if t_s < self._disturbance_until_s else 0.0)
        if self._drive_mode is DriveMode.KINEMATIC:
            self._q, self._qd = self._servo(np.asarray(target, dtype=np.float64),
                                            np.asarray(velocities, dtype=np.float64))
            self._ahead = (self._q, self._qd, True, None)
            if not engine:  # nothing dynamic to touch: the state at t, for reads until the step
                self._after_step = (self._q, self._qd, False, None)
                return
            self._after_step = None  # set now; what the last step left is obsolete
            state = self._urdf_state(self._q, self._qd)
            indices, values, later, urdf_velocities = state
            self._ahead = (self._q, self._qd, True, state)
            self._reset_joints(self.body_id, indices, targetValues=[[v] for v in values],
                               targetVelocities=[[w] for w in urdf_velocities])
            # Stiff velocity motors carry the commanded velocity through the step (so contacts
            # see a moving robot); their targets persist in the engine until changed.
            if urdf_velocities != self._motor_velocities:
                pb.setJointMotorControlArray(self.body_id, indices, pybullet.VELOCITY_CONTROL,
                                             targetVelocities=urdf_velocities,
                                             forces=[_KINEMATIC_FORCE] * len(indices))
                self._motor_velocities = urdf_velocities
            return
        indices = [self._joint_index[n] for n in self._mount.joint_names]
        pb.setJointMotorControlArray(self.body_id, indices, pybullet.POSITION_CONTROL,
                                     targetPositions=list(target),
                                     targetVelocities=list(velocities),
                                     forces=[_MOTOR_FORCE] * len(indices))
        states = pb.getJointStates(self.body_id, indices)
        self._q = np.array([s[0] for s in states])
        self._qd = np.array([s[1] for s in states])

    def _servo(self, target: FloatArray, velocity: FloatArray) -> tuple[FloatArray, FloatArray]:
        """The joints' state now and their velocity through the step, driven toward ``target``.

        Lag 0 puts them at the command. Else they keep their position and move at the
        commanded velocity plus the position error over the lag (no faster than they can brake
        to the commanded position), within their acceleration and velocity limits.
        """
        if self._servo_lag_s == 0.0:
            return target.copy(), velocity.copy()
        error = target - self._q
        # The error's share is capped at the speed from which the joint can still brake to
        # it: a saturated loop converges without overshooting.
        distance = np.abs(error)
        with np.errstate(invalid='ignore'):  # inf x 0 for a joint without a limit
            braking = np.sqrt(2.0 * self._max_acceleration * distance)
        braking = np.where(np.isfinite(self._max_acceleration), braking, np.inf)
        wanted = velocity + np.sign(error) * np.minimum(distance / self._servo_lag_s, braking)
        step = self._max_acceleration * self._dt
        qd = np.clip(np.clip(wanted, self._qd - step, self._qd + step),
                     -self._max_velocity, self._max_velocity)
        return self._q.copy(), qd

    def stepped(self) -> None:
        """The engine stepped (or was skipped): reads now see the joints at q + qd dt."""
        self._after_step = self._ahead
        if self._drive_mode is DriveMode.KINEMATIC:
            self._q = self._q + self._qd * self._dt  # the measured state at the new time

    def sync(self) -> None:
        """Put the joints exactly where the last step's command left them (see :meth:`drive`)."""
        if self._after_step is not None and self._pb is not None:
            q, qd, at_end, state = self._after_step
            indices, values, later, velocities = state or self._urdf_state(q, qd)
            self._pb.resetJointStatesMultiDof(
                self.body_id, indices, targetValues=[[v] for v in (later if at_end else values)],
                targetVelocities=[[w] for w in velocities])
            self._after_step = None

    def _urdf_positions(self, q: FloatArray) -> Mapping[str, float]:
        if self._mount.urdf_joint_map is not None:
            return self._mount.urdf_joint_map(q)
        return dict(zip(self._mount.joint_names, map(float, q)))

    def _urdf_state(self, q: FloatArray, qd: FloatArray) -> UrdfState:
        dt = self._dt
        now = self._urdf_positions(q)
        ahead = self._urdf_positions(q + qd * dt)
        names = tuple(now)
        indices = self._drive_indices.get(names)
        if indices is None:
            indices = self._drive_indices[names] = [self._joint_index[n] for n in names]
        values = list(now.values())
        later = [ahead[name] for name in names]
        return indices, values, later, [(a - v) / dt for a, v in zip(later, values)]

    # -- reading back --------------------------------------------------------------------------

    def _flange(self) -> tuple[Sequence[float], Sequence[float]]:
        """The flange's position and quaternion in the engine (after :meth:`sync`)."""
        pb = self._pb
        if self._tool_link < 0:
            position, quaternion = pb.getBasePositionAndOrientation(self.body_id)
            return position, quaternion
        state = pb.getLinkState(self.body_id, self._tool_link, computeForwardKinematics=1)
        return state[4], state[5]

    def tcp_pose(self) -> FloatArray:
        """``conveyor_T_tcp`` from the tool link's pose in the engine and the gripper offset."""
        self.sync()
        position, quaternion = self._flange()
        return scene.transform_of(position, quaternion) @ np.asarray(
            self._mount.gripper.flange_T_tcp)

    def tcp_position(self) -> tuple[float, float, float]:
        """The TCP's position (as :meth:`tcp_pose`, without building the 4x4 matrices)."""
        p, q = self._flange()
        r = self._pb.getMatrixFromQuaternion(q)
        t = self._mount.gripper.flange_T_tcp
        x, y, z = float(t[0][3]), float(t[1][3]), float(t[2][3])
        return (p[0] + r[0] * x + r[1] * y + r[2] * z, p[1] + r[3] * x + r[4] * y + r[5] * z,
                p[2] + r[6] * x + r[7] * y + r[8] * z)

    @property
    def collision_links(self) -> tuple[int, ...]:
        """The links with collision shapes (-1: the base), in :meth:`link_boxes`' order."""
        return tuple(self._collision_links)

    def link_boxes(self) -> FloatArray:
        """Axis-aligned boxes of the links that collide, ``(n, 2, 3)``: min and max corners."""
        self.sync()
        robot, get_aabb = self.body_id, self._pb.getAABB
        return np.array([v for link in self._collision_links
                         for corner in get_aabb(robot, link) for v in corner]).reshape(-1, 2, 3)

    # -- holding a piece -----------------------------------------------------------------------

    def hold(self, body_id: int, conveyor_T_object: FloatArray, max_force_n: float) -> int:
        """Fix ``body_id`` to the flange where it is now; no robot link collides with it.

        Returns:
            The constraint's id, for :meth:`release`.
        """
        pb = self._pb
        flange = self.tcp_pose() @ np.linalg.inv(np.asarray(self._mount.gripper.flange_T_tcp))
        position, quaternion = scene.pose_of(np.linalg.inv(flange) @ conveyor_T_object)
        constraint = pb.createConstraint(
            self.body_id, self._tool_link, body_id, -1, pybullet.JOINT_FIXED, [0.0, 0.0, 0.0],
            parentFramePosition=position, childFramePosition=[0.0, 0.0, 0.0],
            parentFrameOrientation=quaternion)
        pb.changeConstraint(constraint, maxForce=max_force_n)
        self._collide(body_id, False)
        return int(constraint)

    def release(self, constraint: int, body_id: int) -> None:
        """Undo :meth:`hold`."""
        self._pb.removeConstraint(constraint)
        self._collide(body_id, True)

    def _collide(self, body_id: int, enable: bool) -> None:
        pb = self._pb
        for link in range(-1, pb.getNumJoints(self.body_id)):
            pb.setCollisionFilterPair(self.body_id, body_id, link, -1, int(enable))
