"""Grasp pose generator: a detection's contour in the conveyor frame -> one grasp candidate.

- Vacuum: the cup at the centre of the object's mask (its area centroid; the interior point
  farthest from the outline when the centroid falls outside a concave outline), tool axis
  perpendicular to the belt, ``vacuum_press_m`` below the piece's top when the detection
  knows its height, else at the fixed ``vacuum_height_m`` (a cup at 20 mm never touched a
  piece lower than 14 mm, and would have had to sink 13 cm into a 15 cm one).
- Two fingers, the paper's Algorithm 1: convex hull of the contour, the minimum-area bounding
  rectangle over the hull's edge directions (rotating calipers), its centre M, and the yaw of
  its longer side about z; the fingers close across the shorter side. The gripper's geometry
  (``raapwaste_robots`` :class:`GripperModel`, from ``config/robots/grippers.yaml``) sets the
  rest: the TCP's x axis, along which the fingers close, is turned across the shorter side; the
  fingers pre-shape to the shorter side plus the model's margin; the fingertips go to the
  model's :meth:`~GripperModel.finger_tip_height_m` for the piece's height. Refused when that
  opening exceeds the stroke, or the object is below the minimum size.

Bad contours (empty, NaN, degenerate, self-intersecting) are answered with a
:class:`GraspRefusal`, never with an exception.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from enum import Enum
from typing import Protocol

from numpy.typing import ArrayLike

from raapwaste_perception.errors import PerceptionConfigError, require_range
from raapwaste_perception.geometry import (
    PolygonIssue,
    RotatedRect,
    centroid,
    check_polygon,
    convex_hull,
    interior_point,
    min_area_rect,
    point_in_polygon,
    wrap_half_turn,
)
from raapwaste_robots.materials import Material
from raapwaste_robots.model import GripperKind, GripperModel


class GraspRefusal(Enum):
    """Why no grasp was generated for an object."""

    EMPTY_CONTOUR = 'empty_contour'
    """The contour holds no points (or is not an (N, 2) array)."""
    NON_FINITE = 'non_finite'
    """A coordinate is NaN or infinite."""
    DEGENERATE = 'degenerate'
    """Fewer than three distinct points, or zero area."""
    SELF_INTERSECTING = 'self_intersecting'
    """The outline crosses itself, so its inside is ambiguous."""
    TOO_SMALL = 'too_small'
    """The object's longer side is below the minimum size."""
    TOO_WIDE = 'too_wide'
    """The shorter side plus the pre-shape margin exceeds the finger gripper's stroke."""
    BAD_STAMP = 'bad_stamp'
    """The detection's time stamp is not finite."""


_ISSUE_TO_REFUSAL = {
    PolygonIssue.EMPTY: GraspRefusal.EMPTY_CONTOUR,
    PolygonIssue.BAD_SHAPE: GraspRefusal.EMPTY_CONTOUR,
    PolygonIssue.NON_FINITE: GraspRefusal.NON_FINITE,
    PolygonIssue.TOO_FEW_POINTS: GraspRefusal.DEGENERATE,
    PolygonIssue.DEGENERATE: GraspRefusal.DEGENERATE,
    PolygonIssue.SELF_INTERSECTING: GraspRefusal.SELF_INTERSECTING,
}


DEFAULT_MATERIAL_BINS: Mapping[str, str] = {
    'stone': 'bin_stone', 'wood': 'bin_wood', 'plastic': 'bin_plastic'}


@dataclass(frozen=True)
class GraspConfig:
    """Parameters of the grasp generator (``config/grasp_generator.yaml``).

    Attributes:
        gripper: The configured end effector.
        finger: The finger gripper's model (stroke, pre-shape margin, pads, tip clearance),
            required for two-finger grasps: ``raapwaste_robots.loader.load_gripper('finger')``.
        min_size_m: Objects whose longer side is shorter than this are refused.
        vacuum_height_m: Tool height of the vacuum cup above the belt top when the piece's
            height is unknown.
        vacuum_press_m: With a known piece height, the cup goes this far below its top (the
            compliance of the cup's bellows).
        material_bins: Material value -> bin name; materials not listed go to ``default_bin``.
        default_bin: Bin of materials without an entry (e.g. ``unknown``).
    """

    gripper: GripperKind = GripperKind.VACUUM
    finger: GripperModel | None = None
    min_size_m: float = 0.025
    vacuum_height_m: float = 0.02
    vacuum_press_m: float = 0.004
    material_bins: Mapping[str, str] = field(
        default_factory=lambda: dict(DEFAULT_MATERIAL_BINS))
    default_bin: str = 'bin_reject'

    def __post_init__(self) -> None:
        if not isinstance(self.gripper, GripperKind):
            raise PerceptionConfigError(
                f'gripper must be one of {[g.value for g in GripperKind]}, got {self.gripper!r}')
        if self.gripper is GripperKind.FINGER and (
                self.finger is None or self.finger.kind is not GripperKind.FINGER):
            raise PerceptionConfigError(
                'a two-finger grasp config needs the finger gripper\'s model (finger=...), '
                f'got {self.finger!r}')
        require_range('min_size_m', self.min_size_m, 0.0, 1.0)
        require_range('vacuum_height_m', self.vacuum_height_m, -0.1, 1.0)
        require_range('vacuum_press_m', self.vacuum_press_m, 0.0, 0.05)


@dataclass(frozen=True)
class GraspCandidate:
    """One grasp for one object, valid at ``stamp_s``; later at x + v (t - stamp_s).

    Attributes:
        object_id: The tracked object's id.
        material: Its material class.
        gripper: The end effector this grasp is for.
        position_m: Tool centre point ``(x, y, z)`` in the conveyor frame at ``stamp_s``.
        yaw_rad: Tool rotation about the conveyor's z axis, in ``(-pi/2, pi/2]``; for the
            fingers, the direction of the TCP's x axis, their closing axis: across the
            rectangle's shorter side (Algorithm 1's yaw of the longer side + pi/2).
        stamp_s: The time the pose holds for.
        opening_m: The fingers' pre-shape opening: the shorter side plus the gripper's
            margin (0 for vacuum).
        target_bin: Where the object goes, from the material -> bin map.
        length_m: Longer side of the minimum-area rectangle.
        width_m: Shorter side of the minimum-area rectangle.
    """

    object_id: int
    material: Material
    gripper: GripperKind
    position_m: tuple[float, float, float]
    yaw_rad: float
    stamp_s: float
    opening_m: float
    target_bin: str
    length_m: float
    width_m: float


@dataclass(frozen=True)
class GraspOutcome:
    """A candidate, or the reason there is none (``detail`` carries the values)."""

    candidate: GraspCandidate | None
    refusal: GraspRefusal | None = None
    detail: str = ''


@dataclass(frozen=True)
class Algorithm1Result:
    """The geometry of Algorithm 1 on one contour, or why it has none."""

    rect: RotatedRect | None
    issue: PolygonIssue | None = None


def algorithm1(contour: ArrayLike) -> Algorithm1Result:
    """The paper's Algorithm 1 geometry: hull -> min-area rectangle (centre M, yaw, sides).

    Works in any planar unit (pixels or metres). Never raises on bad input.
    """
    pts, issue = check_polygon(contour)
    if pts is None:
        return Algorithm1Result(rect=None, issue=issue)
    hull = convex_hull(pts)
    if len(hull) < 3:
        return Algorithm1Result(rect=None, issue=PolygonIssue.DEGENERATE)
    return Algorithm1Result(rect=min_area_rect(hull))


def closing_yaw(longer_side_yaw_rad: float) -> float:
    """The TCP yaw that puts the closing axis (TCP x) across the shorter side, in
    ``(-pi/2, pi/2]`` (a parallel gripper is symmetric under a half turn)."""
    return wrap_half_turn(longer_side_yaw_rad + 0.5 * math.pi)


class DetectionLike(Protocol):
    """What the generator reads from a detection (``pipeline.Detection`` satisfies it)."""

    @property
    def object_id(self) -> int: ...
    @property
    def material(self) -> Material: ...
    @property
    def contour_m(self) -> ArrayLike: ...
    @property
    def stamp_s(self) -> float: ...


class GraspGenerator:
    """Generates one grasp per detection for the configured gripper."""

    def __init__(self, config: GraspConfig) -> None:
        self.config = config

    def target_bin(self, material: Material) -> str:
        return self.config.material_bins.get(material.value, self.config.default_bin)

    def generate(self, contour_m: ArrayLike, *, object_id: int, material: Material,
                 stamp_s: float, height_m: float = 0.0) -> GraspOutcome:
        """A grasp candidate for one object outline in the conveyor frame, or a refusal.

        ``height_m``: the piece's top above the belt when known (0, negative or NaN: unknown).
        """
        if not isinstance(stamp_s, (int, float)) or stamp_s != stamp_s or abs(stamp_s) == float(
                'inf'):
            return GraspOutcome(None, GraspRefusal.BAD_STAMP, f'stamp_s={stamp_s!r}')
        pts, issue = check_polygon(contour_m)
        if pts is None:
            reason = _ISSUE_TO_REFUSAL.get(issue, GraspRefusal.DEGENERATE) if issue else (
                GraspRefusal.DEGENERATE)
            return GraspOutcome(None, reason, f'contour: {issue.value if issue else "invalid"}')
        rect = min_area_rect(convex_hull(pts))
        cfg = self.config
        if rect.length < cfg.min_size_m:
            return GraspOutcome(None, GraspRefusal.TOO_SMALL,
                                f'longer side {rect.length:.4f} m < min_size_m {cfg.min_size_m}')
        common = dict(object_id=int(object_id), material=material, stamp_s=float(stamp_s),
                      target_bin=self.target_bin(material), length_m=rect.length,
                      width_m=rect.width)
        if cfg.gripper is GripperKind.VACUUM:
            c = centroid(pts)
            if not point_in_polygon(pts, c):
                c = interior_point(pts)
            known = isinstance(height_m, (int, float)) and math.isfinite(height_m) and \
                height_m > cfg.vacuum_press_m
            z_m = height_m - cfg.vacuum_press_m if known else cfg.vacuum_height_m
            return GraspOutcome(GraspCandidate(
                gripper=GripperKind.VACUUM, position_m=(c[0], c[1], float(z_m)),
                yaw_rad=0.0, opening_m=0.0, **common))  # type: ignore[arg-type]
        finger = cfg.finger
        assert finger is not None  # __post_init__ requires it for two fingers
        opening = finger.preshape_opening_m(rect.width)
        if opening > finger.opening_max_m:
            return GraspOutcome(None, GraspRefusal.TOO_WIDE,
                                f'shorter side {rect.width:.4f} m + pre-shape margin '
                                f'{finger.preshape_margin_m} m > stroke '
                                f'{finger.opening_max_m} m of {finger.name!r}')
        return GraspOutcome(GraspCandidate(
            gripper=GripperKind.FINGER,
            position_m=(rect.center[0], rect.center[1], finger.finger_tip_height_m(height_m)),
            yaw_rad=closing_yaw(rect.yaw_rad), opening_m=opening,
            **common))  # type: ignore[arg-type]

    def generate_many(self, detections: Iterable[DetectionLike]
                      ) -> tuple[list[GraspCandidate], Counter[GraspRefusal]]:
        """Candidates for every detection that has one, and the refusals counted by reason."""
        out: list[GraspCandidate] = []
        refused: Counter[GraspRefusal] = Counter()
        for d in detections:
            res = self.generate(d.contour_m, object_id=d.object_id, material=d.material,
                                stamp_s=d.stamp_s)
            if res.candidate is not None:
                out.append(res.candidate)
            elif res.refusal is not None:
                refused[res.refusal] += 1
        return out, refused
