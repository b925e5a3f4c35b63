"""The live view of a headless trial: the trial's own objects fed to a
:class:`~raapwaste_launch.viewer.CellView` (the graph's ``raapwaste-viewer`` hears the same
from the topics)."""

from __future__ import annotations

from collections.abc import Callable

import cv2
import numpy as np

from raapwaste_launch.viewer import TOPICS, CellView, GraspView, PieceView
from raapwaste_robots.plans import Plan
from raapwaste_scheduler.records import GraspCandidate
from raapwaste_sim.metrics import MetricsReport
from raapwaste_sim.world import SimWorld

VIEW_PERIOD_S = 0.1
"""Sim seconds between the view's updates of the robot, the pieces and the grasps."""


class HeadlessView:
    """Shows a headless trial: call :meth:`update` every ``VIEW_PERIOD_S`` of sim time."""

    def __init__(self, view: CellView, world: SimWorld, belt_speed_mps: float) -> None:
        self.view = view
        self._world = world
        self._speed = belt_speed_mps
        self._grasps: dict[int, GraspView] = {}
        view.show_cell(0.0)

    def on_grasp(self, grasp: GraspCandidate) -> None:
        self._grasps[grasp.object_id] = GraspView.of(grasp)

    def on_plan(self, plan: Plan) -> None:
        self._grasps.pop(plan.object_id, None)
        self.view.show_plan(self._world.t_s, [p.positions for s in plan.segments
                                               for p in s.trajectory.points])

    def update(self) -> None:
        world, t = self._world, self._world.t_s
        self.view.show_robot(t, world.joint_state().positions)
        if self.view.watched(TOPICS[3]):
            self.view.show_grasps(t, self._grasps.values(), self._speed)
        if not self.view.watched(TOPICS[2]):
            return
        pieces = []
        for snap in world.object_snapshots():  # the true poses: a held piece hangs from the TCP
            pose = np.asarray(snap.conveyor_T_object, dtype=float)
            vertices = np.asarray(snap.vertices_m, dtype=float) @ pose[:3, :3].T + pose[:3, 3]
            pieces.append(PieceView(snap.object_id, snap.material.value,
                                    _hull_xy(vertices[:, :2]), float(vertices[:, 2].max()),
                                    base_z_m=float(vertices[:, 2].min())))
        self.view.show_pieces(t, pieces)
        live = {p.object_id for p in pieces}
        self._grasps = {k: g for k, g in self._grasps.items() if k in live}

    def metrics(self, t_s: float, report: MetricsReport) -> None:
        c = report.totals
        self.view.show_metrics(t_s, {'st_per_min': report.st_per_min,
                                     'sr_pct': report.sr_percent, 'gs_pct': report.gs_percent,
                                     'spawned': c.spawned, 'placed_correct': c.placed_correct})

    def tree(self, t_s: float, snapshot: Callable[[], str]) -> None:
        if self.view.watched(TOPICS[7]):
            self.view.show_tree(t_s, snapshot())


def _hull_xy(points: np.ndarray) -> tuple[tuple[float, float], ...]:
    hull = cv2.convexHull(points.astype(np.float32)).reshape(-1, 2)
    return tuple((float(x), float(y)) for x, y in hull)
