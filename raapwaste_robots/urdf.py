"""A minimal URDF reader for the robot models: the kinematic tree and the collision primitives.

Pinocchio and yourdfpy load the same files (the tests check they agree); the models use this
reader at run time because it has no compiled dependency and evaluates a short chain in a few
microseconds. Only what the models need is read: joint origins, axes and types, and
``<collision>`` boxes, cylinders and spheres.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from raapwaste_robots.model import FloatArray, RobotConfigError, ShapeKind
from raapwaste_robots.transforms import Affine12, compose12, make_transform, to_affine12


@dataclass(frozen=True)
class UrdfJoint:
    """One joint: ``parent_T_child(q) = origin @ motion(axis, q)``."""

    name: str
    kind: str  # 'revolute', 'continuous', 'prismatic' or 'fixed'
    parent: str
    child: str
    origin: FloatArray
    axis: tuple[float, float, float]


@dataclass(frozen=True)
class UrdfShape:
    """A collision primitive of a link, ``link_T_shape`` relative to the link frame."""

    link: str
    kind: ShapeKind
    params: tuple[float, ...]
    link_T_shape: FloatArray


def _origin(element: ET.Element | None) -> FloatArray:
    if element is None:
        return np.eye(4)
    xyz = [float(v) for v in element.get('xyz', '0 0 0').split()]
    rpy = [float(v) for v in element.get('rpy', '0 0 0').split()]
    return make_transform(xyz, rpy)


def _shape(link: str, collision: ET.Element, path: Path) -> UrdfShape:
    geometry = collision.find('geometry')
    origin = _origin(collision.find('origin'))
    if geometry is None or len(geometry) == 0:
        raise RobotConfigError(f'{path}: link {link!r} has a <collision> without geometry')
    shape = geometry[0]
    if shape.tag == 'box':
        size = tuple(float(v) for v in shape.get('size', '').split())
        return UrdfShape(link, ShapeKind.BOX, size, origin)
    if shape.tag == 'cylinder':
        return UrdfShape(link, ShapeKind.CYLINDER,
                         (float(shape.get('radius', 'nan')), float(shape.get('length', 'nan'))),
                         origin)
    if shape.tag == 'sphere':
        return UrdfShape(link, ShapeKind.SPHERE, (float(shape.get('radius', 'nan')),), origin)
    raise RobotConfigError(
        f'{path}: link {link!r}: collision geometry <{shape.tag}> is not one of box, '
        'cylinder, sphere')


class UrdfChain:
    """The joints and collision shapes of a URDF whose links form a single chain."""

    def __init__(self, path: Path) -> None:
        try:
            root = ET.parse(path).getroot()
        except (OSError, ET.ParseError) as err:
            raise RobotConfigError(f'{path}: cannot read URDF: {err}') from err
        self.path = path
        self.robot_name = root.get('name', '')
        self.link_names = tuple(link.get('name', '') for link in root.findall('link'))
        self.shapes = tuple(_shape(link.get('name', ''), col, path)
                            for link in root.findall('link') for col in link.findall('collision'))
        joints: list[UrdfJoint] = []
        for element in root.findall('joint'):
            axis_el = element.find('axis')
            axis = tuple(float(v) for v in (axis_el.get('xyz', '1 0 0') if axis_el is not None
                                            else '1 0 0').split())
            parent, child = element.find('parent'), element.find('child')
            joints.append(UrdfJoint(
                element.get('name', ''), element.get('type', ''),
                parent.get('link', '') if parent is not None else '',
                child.get('link', '') if child is not None else '',
                _origin(element.find('origin')), (axis[0], axis[1], axis[2])))
        children = {j.child for j in joints}
        roots = [name for name in self.link_names if name not in children]
        if len(roots) != 1:
            raise RobotConfigError(f'{path}: expected one root link, found {roots}')
        self.root_link = roots[0]
        # Order joints root to leaves so one forward pass gives every link pose.
        by_parent: dict[str, list[UrdfJoint]] = {}
        for joint in joints:
            by_parent.setdefault(joint.parent, []).append(joint)
        ordered: list[UrdfJoint] = []
        frontier = [self.root_link]
        while frontier:
            link = frontier.pop()
            for joint in by_parent.get(link, []):
                ordered.append(joint)
                frontier.append(joint.child)
        self.joints = tuple(ordered)
        self.movable_joints = tuple(j.name for j in ordered if j.kind != 'fixed')
        self._compiled = [(j.name, j.parent, j.child, to_affine12(j.origin),
                           'rotary' if j.kind in ('revolute', 'continuous') else j.kind,
                           j.axis) for j in ordered]

    def joint(self, name: str) -> UrdfJoint:
        """The joint called ``name``."""
        for joint in self.joints:
            if joint.name == name:
                return joint
        raise RobotConfigError(f'{self.path}: no joint {name!r}')

    def link_poses12(self, root: Affine12, positions: dict[str, float]) -> dict[str, Affine12]:
        """``world_T_link`` of every link in the 12-float format, given ``world_T_root``.

        The hot path of collision queries: plain floats, about 2 us per joint.
        """
        poses = {self.root_link: root}
        for name, parent, child, origin, kind, axis in self._compiled:
            value = positions.get(name, 0.0)
            pose = compose12(poses[parent], origin)
            if kind == 'fixed' or value == 0.0:
                poses[child] = pose
                continue
            if kind == 'prismatic':
                x, y, z = axis[0] * value, axis[1] * value, axis[2] * value
                pose[3] += pose[0] * x + pose[1] * y + pose[2] * z
                pose[7] += pose[4] * x + pose[5] * y + pose[6] * z
                pose[11] += pose[8] * x + pose[9] * y + pose[10] * z
            elif axis == (0.0, 0.0, 1.0):
                c, s = math.cos(value), math.sin(value)
                for r in (0, 4, 8):  # columns 0 and 1 rotate about the joint's z
                    c0, c1 = pose[r], pose[r + 1]
                    pose[r], pose[r + 1] = c0 * c + c1 * s, c1 * c - c0 * s
            else:
                rot = _axis_angle(axis, value)
                pose = compose12(pose, [rot[0, 0], rot[0, 1], rot[0, 2], 0.0,
                                        rot[1, 0], rot[1, 1], rot[1, 2], 0.0,
                                        rot[2, 0], rot[2, 1], rot[2, 2], 0.0])
            poses[child] = pose
        return poses

    def link_poses_many(self, root: FloatArray, positions: dict[str, FloatArray],
                        count: int) -> dict[str, FloatArray]:
        """:meth:`link_poses12` for ``count`` joint states at once: ``world_T_link`` of every
        link as a (count, 4, 4) array, given ``world_T_root`` (4, 4) and each joint's
        positions (count,) (missing joints at 0). One numpy pass per joint, whatever the
        count: what checking a whole sampled segment for collisions needs."""
        poses = {self.root_link: np.broadcast_to(root, (count, 4, 4))}
        for joint in self.joints:
            pose = poses[joint.parent] @ joint.origin
            value = positions.get(joint.name)
            if joint.kind == 'fixed' or value is None:
                poses[joint.child] = pose
                continue
            value = np.asarray(value, dtype=float)
            axis = joint.axis
            if joint.kind == 'prismatic':
                pose[:, :3, 3] += np.einsum('nij,j->ni', pose[:, :3, :3], axis) * value[:, None]
            elif axis == (0.0, 0.0, 1.0):
                c, s = np.cos(value)[:, None], np.sin(value)[:, None]
                c0, c1 = pose[:, :3, 0].copy(), pose[:, :3, 1]
                pose[:, :3, 0] = c0 * c + c1 * s
                pose[:, :3, 1] = c1 * c - c0 * s
            else:
                motion = np.zeros((count, 4, 4))
                motion[:, 3, 3] = 1.0
                motion[:, :3, :3] = _axis_angles(axis, value)
                pose = pose @ motion
            poses[joint.child] = pose
        return poses

    def link_poses(self, positions: dict[str, float]) -> dict[str, FloatArray]:
        """``root_T_link`` of every link at the given joint positions (missing joints at 0)."""
        poses = {self.root_link: np.eye(4)}
        for joint in self.joints:
            value = positions.get(joint.name, 0.0)
            motion = np.eye(4)
            if joint.kind in ('revolute', 'continuous'):
                motion[:3, :3] = _axis_angle(joint.axis, value)
            elif joint.kind == 'prismatic':
                motion[:3, 3] = np.asarray(joint.axis) * value
            poses[joint.child] = poses[joint.parent] @ joint.origin @ motion
        return poses


def _axis_angles(axis: tuple[float, float, float], angles: FloatArray) -> FloatArray:
    """:func:`_axis_angle` of many angles (n,) at once: (n, 3, 3)."""
    x, y, z = axis
    c, s = np.cos(angles), np.sin(angles)
    t = 1.0 - c
    return np.stack([
        np.stack([t * x * x + c, t * x * y - s * z, t * x * z + s * y], axis=-1),
        np.stack([t * x * y + s * z, t * y * y + c, t * y * z - s * x], axis=-1),
        np.stack([t * x * z - s * y, t * y * z + s * x, t * z * z + c], axis=-1)], axis=-2)


def _axis_angle(axis: tuple[float, float, float], angle: float) -> FloatArray:
    """Rodrigues' rotation matrix about a unit ``axis``."""
    x, y, z = axis
    c, s = math.cos(angle), math.sin(angle)
    t = 1.0 - c
    return np.array([
        [t * x * x + c, t * x * y - s * z, t * x * z + s * y],
        [t * x * y + s * z, t * y * y + c, t * y * z - s * x],
        [t * x * z - s * y, t * y * z + s * x, t * z * z + c],
    ])
