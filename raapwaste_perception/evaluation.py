"""Scoring perception against ground truth: the real cdw_stacked set and synthetic scenes.

Shared by ``bench/bench_perception.py`` and the tests, so the figures they quote are the same.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
from scipy.optimize import linear_sum_assignment

from raapwaste_perception.classification import FeatureConfig
from raapwaste_perception.datasets import (
    CDW_FEATURE_SCALE,
    CDW_MM_PER_PX,
    LabelledImage,
    cdw_stacked_path,
    polygon_mask,
)
from raapwaste_perception.geometry import point_in_polygon
from raapwaste_perception.grasp import GraspConfig, GraspGenerator, GripperKind, algorithm1
from raapwaste_perception.pipeline import PerceptionPipeline
from raapwaste_perception.projection import BeltProjector, CameraIntrinsics, downward_camera_pose
from raapwaste_perception.segmentation import BeltBackground, BeltSegmenter, SegmenterConfig
from raapwaste_perception.synthetic import random_objects, render
from raapwaste_perception.tracking import BeltTracker, TrackerConfig
from raapwaste_perception.train_classifier import (
    CrossValidation,
    cross_validate,
    feature_table,
    labelme_regions,
)
from raapwaste_robots.loader import load_gripper
from raapwaste_robots.materials import Material


def match_ious(pred: Sequence[np.ndarray], gt: Sequence[np.ndarray]) -> tuple[list[float], int]:
    """Best one-to-one IoU of every ground-truth mask (0 if unmatched) and the unmatched
    predictions (false positives), by the Hungarian method on IoU."""
    if not gt:
        return [], len(pred)
    if not pred:
        return [0.0] * len(gt), 0
    iou = np.array([[float((g & p).sum()) / max(float((g | p).sum()), 1.0) for p in pred]
                    for g in gt])
    rows, cols = linear_sum_assignment(-iou)
    out = np.zeros(len(gt))
    hit = iou[rows, cols] > 0
    out[rows[hit]] = iou[rows[hit], cols[hit]]
    return out.tolist(), len(pred) - int(hit.sum())


@dataclass(frozen=True)
class SegmentationScore:
    """Mask IoU per ground-truth object (label, IoU, touches another piece), false positives
    (predicted objects matched to none), images, and the segmenter's wall time per frame."""

    per_object: tuple[tuple[str, float, bool], ...]
    false_positives: int
    images: int = 1
    ms_per_frame: tuple[float, ...] = ()

    @property
    def mean_iou(self) -> float:
        return float(np.mean([v for _, v, _ in self.per_object])) if self.per_object else 0.0

    @property
    def false_per_image(self) -> float:
        return self.false_positives / max(self.images, 1)

    def share_above(self, threshold: float = 0.5) -> float:
        return float(np.mean([v > threshold for _, v, _ in self.per_object]))

    def mean_iou_by_label(self) -> dict[str, float]:
        labels = sorted({lab for lab, _, _ in self.per_object})
        return {lab: float(np.mean([v for k, v, _ in self.per_object if k == lab]))
                for lab in labels}

    def touching(self) -> tuple[int, float]:
        """Pieces that touch or overlap another, and their mean IoU."""
        v = [iou for _, iou, t in self.per_object if t]
        return len(v), float(np.mean(v)) if v else math.nan


def touching_pieces(masks: Sequence[np.ndarray], gap_px: int = 3) -> list[bool]:
    """For each ground-truth mask, whether another one lies within ``gap_px`` of it."""
    kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * gap_px + 1, 2 * gap_px + 1))
    grown = [cv2.dilate(m.astype(np.uint8), kernel).astype(bool) for m in masks]
    return [any(bool((grown[i] & masks[j]).any()) for j in range(len(masks)) if j != i)
            for i in range(len(masks))]


def cdw_segmentation(images: Sequence[LabelledImage], config: SegmenterConfig, *,
                     learn_belt: bool = True) -> SegmentationScore:
    """Segment every image against a per-pixel belt model.

    With ``learn_belt``, the model is the median of all images, as :class:`BeltBackground`
    keeps it over a moving belt (the belt shows at each pixel in most of them; no belt-only
    frames are published). Without it, the segmenter has what the node has: the belt
    followed over the frames (``config.belt_step``; the images are shown once before they are
    scored, as a camera's first seconds would be) or, with that off, each frame's own median.
    """
    bg = None
    if learn_belt:
        bg = BeltBackground(history=len(images))
        bg.learn([d.image for d in images])
    seg = BeltSegmenter(config, bg)
    if bg is None and config.belt_step > 0:
        for d in images:
            seg.segment(d.image)
    per: list[tuple[str, float, bool]] = []
    fp = 0
    ms: list[float] = []
    for d in images:
        shape = d.image.shape[:2]
        t0 = time.perf_counter()
        instances = seg.segment(d.image).instances
        ms.append(1e3 * (time.perf_counter() - t0))
        pred = [i.full_mask(shape) for i in instances]
        gt = [polygon_mask(p.points_px, shape) for p in d.polygons]
        ious, extra = match_ious(pred, gt)
        per += [(p.label, v, t) for p, v, t in zip(d.polygons, ious, touching_pieces(gt))]
        fp += extra
    return SegmentationScore(tuple(per), fp, len(images), tuple(ms))


def cdw_classification(root: Path | None = None, *, augment: int = 6, folds: int = 5,
                       min_confidence: float = 0.6, seed: int = 0) -> CrossValidation:
    """Grouped k-fold cross-validation of the material classifier on the real set's
    hand-drawn regions, exactly as ``raapwaste train-perception`` scores the model it ships
    (augmented training folds, un-augmented held-out regions; no image in both)."""
    regions = labelme_regions(root or cdw_stacked_path())
    x, y, g, src = feature_table(regions, FeatureConfig(CDW_FEATURE_SCALE), augment, seed)
    return cross_validate(x, y, g, src, folds=folds, min_confidence=min_confidence,
                          config=FeatureConfig(CDW_FEATURE_SCALE))


@dataclass(frozen=True)
class GripperShare:
    """Which of the real pieces one gripper can take, from their hand-drawn outlines."""

    gripper: str
    n: int
    can_take: float
    detail: str


@dataclass(frozen=True)
class GraspScore:
    """Algorithm 1 and both grippers on the hand-drawn polygons at an assumed pixel scale.

    Attributes:
        centre_inside: Share of pieces whose Algorithm-1 centre M lies inside the outline.
        pick_width_mm: Algorithm 1's pick width (the rectangle's shorter side): median, p95
            and max over the pieces.
        opening_needed_mm: The finger pre-shape for it (width + the model's margin): median,
            p95, max; against the stroke ``finger_stroke_mm``.
        grippers: Share each gripper can take.
    """

    n: int
    mm_per_px: float
    centre_inside: float
    pick_width_mm: tuple[float, float, float]
    opening_needed_mm: tuple[float, float, float]
    finger_stroke_mm: float
    grippers: tuple[GripperShare, ...]


def _stats(values: Sequence[float]) -> tuple[float, float, float]:
    v = np.asarray(values, dtype=np.float64)
    return (round(float(np.median(v)), 1), round(float(np.percentile(v, 95)), 1),
            round(float(v.max()), 1))


def cdw_grasps(images: Sequence[LabelledImage], *,
               mm_per_px: float = CDW_MM_PER_PX) -> GraspScore:
    """Algorithm 1 on every outline, and the share each gripper of ``grippers.yaml`` can take:
    the finger gripper when the grasp generator makes a grasp (the pre-shape fits the stroke),
    the vacuum cup when the generator's cup point has the whole cup on the piece (a seal)."""
    finger = load_gripper('finger')
    vacuum = load_gripper('vacuum')
    fingers = GraspGenerator(GraspConfig(gripper=GripperKind.FINGER, finger=finger,
                                         min_size_m=0.0))
    cup = GraspGenerator(GraspConfig(gripper=GripperKind.VACUUM, min_size_m=0.0))
    inside = n = finger_ok = cup_ok = 0
    widths: list[float] = []
    openings: list[float] = []
    for d in images:
        for p in d.polygons:
            pts_m = p.points_px * (mm_per_px / 1000.0)
            n += 1
            res = algorithm1(pts_m)
            if res.rect is None:
                continue
            inside += point_in_polygon(pts_m, res.rect.center)
            widths.append(1e3 * res.rect.width)
            openings.append(1e3 * finger.preshape_opening_m(res.rect.width))
            kw = dict(object_id=n, material=Material.STONE, stamp_s=0.0)
            finger_ok += fingers.generate(pts_m, **kw).candidate is not None  # type: ignore
            grasp = cup.generate(pts_m, **kw).candidate  # type: ignore[arg-type]
            if grasp is not None:
                margin = cv2.pointPolygonTest(pts_m.astype(np.float32).reshape(-1, 1, 2),
                                              grasp.position_m[:2], True)
                cup_ok += margin >= vacuum.cup_radius_m
    shares = (
        GripperShare('finger', n, finger_ok / n,
                     f'pre-shape (width + {1e3 * finger.preshape_margin_m:g} mm) <= stroke '
                     f'{1e3 * finger.opening_max_m:g} mm'),
        GripperShare('vacuum', n, cup_ok / n,
                     f'cup of radius {1e3 * vacuum.cup_radius_m:g} mm wholly on the piece at '
                     'the cup point'))
    return GraspScore(n=n, mm_per_px=mm_per_px, centre_inside=inside / n,
                      pick_width_mm=_stats(widths), opening_needed_mm=_stats(openings),
                      finger_stroke_mm=1e3 * finger.opening_max_m, grippers=shares)


@dataclass(frozen=True)
class SyntheticScore:
    """Closed-loop figures on synthetic scenes (our own OpenCV renderer, not the simulator)."""

    objects: int
    reported: int
    duplicates: int
    missed: int
    centroid_error_mm_mean: float
    centroid_error_mm_max: float
    perception_ms_median: float
    perception_ms_p95: float
    grasp_ms_median: float
    frames: int


def synthetic_run(*, frames: int = 90, n_objects: int = 12, fps: float = 15.0,
                  speed_mps: float = 0.35, seed: int = 0) -> SyntheticScore:
    """Objects on a 640x480 view move through at belt speed; every report is matched to the
    ground-truth object under it. Latency is wall time per ``process`` and per grasp batch."""
    rng = np.random.default_rng(seed)
    projector = BeltProjector(CameraIntrinsics.from_fov(0.9, 640, 480),
                              downward_camera_pose(0.0, 0.0, 0.9))
    span = speed_mps * frames / fps
    objects = random_objects(n_objects, rng, x_range_m=(-0.45 - span + 0.3, -0.3),
                             y_range_m=(-0.2, 0.2))
    pipe = PerceptionPipeline(BeltSegmenter(), None, projector,
                              BeltTracker(TrackerConfig(speed_mps=speed_mps, exit_x_m=0.6)))
    grasper = GraspGenerator(GraspConfig(gripper=GripperKind.FINGER,
                                         finger=load_gripper('finger')))
    per_gt: dict[int, int] = {}
    errors: list[float] = []
    t_perc: list[float] = []
    t_grasp: list[float] = []
    seen_gt: set[int] = set()
    for k in range(frames):
        t = k / fps
        frame = render(objects, projector, t, speed_mps, rng)
        seen_gt |= {oid for oid, c in frame.centroids_m.items() if _fully_visible(frame, oid)}
        t0 = time.perf_counter()
        res = pipe.process(frame.image, t)
        t1 = time.perf_counter()
        # a frame's worth of grasp work: every object in view, not only this frame's reports
        for oid, poly in frame.polygons_m.items():
            grasper.generate(poly, object_id=oid, material=Material.STONE, stamp_s=t)
        t2 = time.perf_counter()
        t_perc.append((t1 - t0) * 1e3)
        t_grasp.append((t2 - t1) * 1e3)
        for det in res.detections:
            u, v = projector.belt_to_pixels(np.array(det.centroid_m))
            gid = int(frame.labels[int(round(v)), int(round(u))]) if (
                0 <= round(v) < 480 and 0 <= round(u) < 640) else 0
            if gid == 0:
                continue
            per_gt[gid] = per_gt.get(gid, 0) + 1
            gx, gy = frame.centroids_m[gid]
            errors.append(1e3 * math.hypot(gx - det.centroid_m[0], gy - det.centroid_m[1]))
    return SyntheticScore(
        objects=len(seen_gt), reported=sum(per_gt.values()),
        duplicates=sum(c - 1 for c in per_gt.values() if c > 1),
        missed=len(seen_gt - set(per_gt)),
        centroid_error_mm_mean=float(np.mean(errors)) if errors else math.nan,
        centroid_error_mm_max=float(np.max(errors)) if errors else math.nan,
        perception_ms_median=float(np.median(t_perc)),
        perception_ms_p95=float(np.percentile(t_perc, 95)),
        grasp_ms_median=float(np.median(t_grasp)), frames=frames)


def _fully_visible(frame, oid: int) -> bool:
    rows, cols = np.nonzero(frame.labels == oid)
    h, w = frame.labels.shape
    return bool(len(rows) and rows.min() > 2 and cols.min() > 2 and rows.max() < h - 3
                and cols.max() < w - 3)

