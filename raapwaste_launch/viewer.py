"""The live view: the cell served to Foxglove over its WebSocket protocol (foxglove-sdk).

:class:`CellView` turns plain values into Foxglove messages on these channels (all in the
conveyor frame, ``conveyor``):

- ``/raapwaste/view/cell`` (SceneUpdate): the belt and the bins, once and to each new client;
- ``/raapwaste/view/robot`` (SceneUpdate): the robot's links, posed from the joint state (the
  collision primitives its model loads from the URDF, so the delta shows its real mechanism);
- ``/raapwaste/view/pieces`` (SceneUpdate): the pieces on the belt and in the gripper, each a
  prism of its outline coloured by material;
- ``/raapwaste/view/grasps`` (SceneUpdate): the grasp candidates (arrows) and their projections
  along the belt (small spheres, ``k`` steps of ``dt``);
- ``/raapwaste/view/plan`` (SceneUpdate): the plan being executed, as the TCP's path;
- ``/camera/image`` (RawImage): the belt camera's frames, when the camera renders;
- ``/raapwaste/view/metrics`` (JSON): ST, SR, GS and the counts, for Plot panels;
- ``/raapwaste/view/tree`` (JSON): the behaviour tree's snapshot (its nodes and statuses).

The server listens on localhost only (``host``, ``port``). ``config/foxglove/raapwaste.json``
is a saved layout of these panels. The graph's view is the node ``raapwaste-viewer``
(:mod:`raapwaste_launch.viewer_node`); headless, the trial feeds a ``CellView`` itself.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass

import foxglove
import numpy as np
from foxglove.channels import RawImageChannel, SceneUpdateChannel
from foxglove.messages import (
    ArrowPrimitive,
    Color,
    CubePrimitive,
    CylinderPrimitive,
    LinePrimitive,
    LinePrimitiveLineType,
    Point3,
    Pose,
    Quaternion,
    RawImage,
    SceneEntity,
    SceneUpdate,
    SpherePrimitive,
    Timestamp,
    TriangleListPrimitive,
    Vector3,
)
from scipy.spatial.transform import Rotation

from raapwaste_launch.palette import MATERIAL_RGB, UNKNOWN_RGB
from raapwaste_robots.model import CellDescription, CollisionShape, RobotModel, ShapeKind
from raapwaste_scheduler.records import GraspCandidate

FRAME = 'conveyor'
VIEW_PORT = 8765
"""The live view's port on localhost (Foxglove's default)."""
TOPICS = ('/raapwaste/view/cell', '/raapwaste/view/robot', '/raapwaste/view/pieces',
          '/raapwaste/view/grasps', '/raapwaste/view/plan', '/camera/image',
          '/raapwaste/view/metrics', '/raapwaste/view/tree')
_GREY = Color(r=0.35, g=0.37, b=0.4, a=1.0)
_BIN = Color(r=0.25, g=0.5, b=0.3, a=0.45)
_ROBOT = Color(r=0.95, g=0.6, b=0.1, a=1.0)


def _json_schema(name: str) -> foxglove.Schema:
    return foxglove.Schema(name=name, encoding='jsonschema',
                           data=json.dumps({'type': 'object'}).encode())


@dataclass(frozen=True)
class PieceView:
    """A piece as shown: its outline (conveyor x, y), its top height and material."""

    object_id: int
    material: str
    outline_m: tuple[tuple[float, float], ...]
    top_z_m: float
    held: bool = False
    """Held by the gripper: drawn under the TCP given to :meth:`CellView.show_pieces`."""
    base_z_m: float = 0.0


@dataclass(frozen=True)
class GraspView:
    """A grasp candidate: where the tool would meet the piece when it was detected."""

    object_id: int
    x_m: float
    y_m: float
    z_m: float
    yaw_rad: float
    stamp_s: float

    @staticmethod
    def of(grasp: GraspCandidate) -> GraspView:
        """The view of the scheduler's grasp record (at its detection time)."""
        return GraspView(grasp.object_id, grasp.x_m, grasp.y_m, grasp.z_m, grasp.yaw_rad,
                         grasp.t_detect_s)


def _stamp(t_s: float) -> Timestamp:
    sec = int(math.floor(t_s))
    return Timestamp(sec, int(round((t_s - sec) * 1e9)) % 1_000_000_000)


def _pose(transform: np.ndarray) -> Pose:
    x, y, z, w = Rotation.from_matrix(transform[:3, :3]).as_quat()
    px, py, pz = (float(v) for v in transform[:3, 3])
    return Pose(position=Vector3(x=px, y=py, z=pz),
                orientation=Quaternion(x=float(x), y=float(y), z=float(z), w=float(w)))


def _primitives(shapes: Iterable[CollisionShape], colour: Color) -> dict[str, list[object]]:
    """Cubes, cylinders and spheres of collision shapes (a capsule as its cylinder and caps)."""
    out: dict[str, list[object]] = {'cubes': [], 'cylinders': [], 'spheres': []}
    for shape in shapes:
        pose = _pose(np.asarray(shape.conveyor_T_shape, dtype=float))
        if shape.kind is ShapeKind.BOX:
            sx, sy, sz = shape.params
            out['cubes'].append(CubePrimitive(pose=pose, size=Vector3(x=sx, y=sy, z=sz),
                                              color=colour))
        elif shape.kind in (ShapeKind.CYLINDER, ShapeKind.CAPSULE):
            radius, length = shape.params[:2]
            out['cylinders'].append(CylinderPrimitive(
                pose=pose, size=Vector3(x=2 * radius, y=2 * radius, z=length), bottom_scale=1.0,
                top_scale=1.0, color=colour))
            if shape.kind is ShapeKind.CAPSULE:
                for sign in (-1.0, 1.0):
                    end = np.asarray(shape.conveyor_T_shape, dtype=float) @ np.array(
                        [0.0, 0.0, sign * length / 2, 1.0])
                    out['spheres'].append(SpherePrimitive(
                        pose=Pose(position=Vector3(x=end[0], y=end[1], z=end[2])),
                        size=Vector3(x=2 * radius, y=2 * radius, z=2 * radius), color=colour))
        elif shape.kind is ShapeKind.SPHERE:
            d = 2 * shape.params[0]
            out['spheres'].append(SpherePrimitive(pose=pose, size=Vector3(x=d, y=d, z=d),
                                                  color=colour))
    return out


def prism_vertices(outline: Sequence[tuple[float, float]], top_z: float,
                   base_z: float = 0.0) -> list[tuple[float, float, float]]:
    """A piece's outline extruded from ``base_z`` (the belt) to its top: the vertices of the
    triangles of its sides and top, three by three (a fan: the outlines are convex hulls)."""
    vertices: list[tuple[float, float, float]] = []
    n = len(outline)
    for i in range(n):
        (x0, y0), (x1, y1) = outline[i], outline[(i + 1) % n]
        vertices += [(x0, y0, base_z), (x1, y1, base_z), (x1, y1, top_z),
                     (x0, y0, base_z), (x1, y1, top_z), (x0, y0, top_z)]
    for i in range(1, n - 1):
        vertices += [(x, y, top_z) for x, y in (outline[0], outline[i], outline[i + 1])]
    return vertices


def _prism(outline: Sequence[tuple[float, float]], top_z: float,
           colour: tuple[float, float, float], base_z: float = 0.0) -> TriangleListPrimitive:
    points = [Point3(x=x, y=y, z=z) for x, y, z in prism_vertices(outline, top_z, base_z)]
    r, g, b = colour
    return TriangleListPrimitive(points=points, color=Color(r=r, g=g, b=b, a=1.0))


class CellView:
    """The cell's channels on a Foxglove WebSocket server of its own (localhost).

    Args:
        robot: The robot model (its links and its TCP's forward kinematics).
        cell: The belt and bins.
        port: The server's port (0: any free one; :attr:`port` says which).
        host: Its address (localhost by default: the view is for this machine).
        projections: ``(k, dt_s)`` of the grasps' projections along the belt (the scheduler's).
    """

    def __init__(self, robot: RobotModel, cell: CellDescription, port: int = VIEW_PORT,
                 host: str = '127.0.0.1', projections: tuple[int, float] = (24, 0.2),
                 name: str = 'RaapWaste') -> None:
        self._robot = robot
        self._cell = cell
        self._k, self._dt_s = projections
        self._context = foxglove.Context()
        ctx = self._context
        self._scene = {topic: SceneUpdateChannel(topic, context=ctx) for topic in TOPICS[:5]}
        self._image = RawImageChannel(TOPICS[5], context=ctx)
        self._metrics = foxglove.Channel(TOPICS[6], schema=_json_schema('raapwaste.Metrics'),
                                         message_encoding='json', context=ctx)
        self._tree = foxglove.Channel(TOPICS[7], schema=_json_schema('raapwaste.TreeSnapshot'),
                                      message_encoding='json', context=ctx)
        view = self

        class _Listener(foxglove.ServerListener):  # type: ignore[misc]
            def on_subscribe(self, client: object, channel: object) -> None:
                if getattr(channel, 'topic', '') == TOPICS[0]:
                    view.show_cell(view.last_t_s)  # a late viewer sees the belt and bins too

        self.last_t_s = 0.0
        self._server = foxglove.start_server(name=name, host=host, port=port, context=ctx,
                                             server_listener=_Listener())
        self.port = int(self._server.port)

    @property
    def cell(self) -> CellDescription:
        """The cell drawn: its belt and bins."""
        return self._cell

    def close(self) -> None:
        self._server.stop()

    def watched(self, topic: str) -> bool:
        """Whether a client subscribes to ``topic`` now: what nobody watches is not built."""
        channel = self._scene.get(topic) or {TOPICS[5]: self._image, TOPICS[6]: self._metrics,
                                             TOPICS[7]: self._tree}[topic]
        return bool(channel.has_sinks())

    def _entity(self, t_s: float, entity_id: str, **primitives: object) -> SceneEntity:
        return SceneEntity(timestamp=_stamp(t_s), frame_id=FRAME, id=entity_id, **primitives)

    def _publish(self, topic: str, t_s: float, entities: list[SceneEntity]) -> None:
        self.last_t_s = t_s
        self._scene[topic].log(SceneUpdate(entities=entities), log_time=int(t_s * 1e9))

    def show_cell(self, t_s: float) -> None:
        """The belt and the bins (static)."""
        belt = [s for s in self._cell.static if not s.name.startswith('bin_')]
        bins = [s for s in self._cell.static if s.name.startswith('bin_')]
        self._publish(TOPICS[0], t_s, [self._entity(t_s, 'belt', **_primitives(belt, _GREY)),
                                       self._entity(t_s, 'bins', **_primitives(bins, _BIN))])

    def show_robot(self, t_s: float, q: Sequence[float]) -> None:
        """The robot's links at joint state ``q``."""
        if not self.watched(TOPICS[1]):
            return
        shapes = self._robot.collision_shapes(np.asarray(q, dtype=float))
        self._publish(TOPICS[1], t_s, [self._entity(t_s, 'robot',
                                                    **_primitives(shapes, _ROBOT))])

    def show_pieces(self, t_s: float, pieces: Iterable[PieceView],
                    tcp_m: Sequence[float] | None = None) -> None:
        """The pieces: on the belt where they are, a held one under the TCP."""
        if not self.watched(TOPICS[2]):
            return
        triangles = []
        for piece in pieces:
            outline, base_z, top_z = piece.outline_m, piece.base_z_m, piece.top_z_m
            if piece.held and tcp_m is not None and outline:  # hanging from the TCP
                cx = sum(p[0] for p in outline) / len(outline)
                cy = sum(p[1] for p in outline) / len(outline)
                outline = tuple((x - cx + tcp_m[0], y - cy + tcp_m[1]) for x, y in outline)
                base_z, top_z = tcp_m[2] - piece.top_z_m, tcp_m[2]
            if len(outline) >= 3:
                triangles.append(_prism(outline, top_z, MATERIAL_RGB.get(
                    piece.material, UNKNOWN_RGB), base_z))
        self._publish(TOPICS[2], t_s, [self._entity(t_s, 'pieces', triangles=triangles)])

    def show_grasps(self, t_s: float, grasps: Iterable[GraspView],
                    belt_speed_mps: float) -> None:
        """Each candidate as an arrow down onto its grasp, and its projections along the belt
        from now (``k`` steps of ``dt``)."""
        if not self.watched(TOPICS[3]):
            return
        arrows, spheres = [], []
        down = Rotation.from_euler('y', 90, degrees=True)  # an arrow's +x pointing down (-z)
        for g in grasps:
            x_now = g.x_m + belt_speed_mps * (t_s - g.stamp_s)
            turn = Rotation.from_euler('z', g.yaw_rad) * down
            qx, qy, qz, qw = turn.as_quat()
            arrows.append(ArrowPrimitive(
                pose=Pose(position=Vector3(x=x_now, y=g.y_m, z=g.z_m + 0.12),
                          orientation=Quaternion(x=qx, y=qy, z=qz, w=qw)),
                shaft_length=0.08, shaft_diameter=0.008, head_length=0.04, head_diameter=0.02,
                color=Color(r=0.1, g=0.8, b=0.2, a=1.0)))
            for i in range(1, self._k + 1):
                spheres.append(SpherePrimitive(
                    pose=Pose(position=Vector3(x=x_now + belt_speed_mps * i * self._dt_s,
                                               y=g.y_m, z=g.z_m)),
                    size=Vector3(x=0.012, y=0.012, z=0.012),
                    color=Color(r=0.1, g=0.8, b=0.2, a=0.35)))
        self._publish(TOPICS[3], t_s, [self._entity(t_s, 'grasps', arrows=arrows,
                                                    spheres=spheres)])

    def show_plan(self, t_s: float, joint_path: Sequence[Sequence[float]]) -> None:
        """The executing plan: the TCP's path through its joint positions."""
        if not self.watched(TOPICS[4]):
            return
        points = []
        for q in joint_path:
            x, y, z = (float(v) for v in self._robot.fk(np.asarray(q, dtype=float))[:3, 3])
            points.append(Point3(x=x, y=y, z=z))
        line = LinePrimitive(type=LinePrimitiveLineType.LineStrip, thickness=4.0,
                             scale_invariant=True, points=points,
                             color=Color(r=0.9, g=0.1, b=0.6, a=1.0))
        self._publish(TOPICS[4], t_s, [self._entity(t_s, 'plan', lines=[line])])

    def show_image(self, t_s: float, width: int, height: int, encoding: str, step: int,
                   data: bytes) -> None:
        if not self.watched(TOPICS[5]):
            return
        self._image.log(RawImage(timestamp=_stamp(t_s), frame_id='camera', width=width,
                                 height=height, encoding=encoding, step=step, data=data),
                        log_time=int(t_s * 1e9))

    def show_metrics(self, t_s: float, values: Mapping[str, float]) -> None:
        if not self.watched(TOPICS[6]):
            return
        self._metrics.log(json.dumps({'t_s': t_s, **values}).encode(), log_time=int(t_s * 1e9))

    def show_tree(self, t_s: float, snapshot: str) -> None:
        if not self.watched(TOPICS[7]):
            return
        self._tree.log(json.dumps({'t_s': t_s, 'tree': snapshot}).encode(),
                       log_time=int(t_s * 1e9))
