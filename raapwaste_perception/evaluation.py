"""Scoring perception against ground truth: the real cdw_stacked set and synthetic scenes.

Shared by ``bench/bench_perception.py`` and the tests, so the figures they quote are the same.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.optimize import linear_sum_assignment

from raapwaste_perception.classification import evaluate, extract_features, train
from raapwaste_perception.datasets import (
    CDW_MM_PER_PX,
    LabelledImage,
    polygon_instance,
    polygon_mask,
)
from raapwaste_perception.geometry import point_in_polygon
from raapwaste_perception.grasp import GraspConfig, GraspGenerator, GripperKind, algorithm1
from raapwaste_perception.pipeline import PerceptionPipeline
from raapwaste_perception.projection import BeltProjector, CameraIntrinsics, downward_camera_pose
from raapwaste_perception.segmentation import BeltBackground, BeltSegmenter, SegmenterConfig
from raapwaste_perception.synthetic import random_objects, render
from raapwaste_perception.tracking import BeltTracker, TrackerConfig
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
    """Mask IoU per ground-truth object (label, IoU) and false positives."""

    per_object: tuple[tuple[str, float], ...]
    false_positives: int

    @property
    def mean_iou(self) -> float:
        return float(np.mean([v for _, v in self.per_object])) if self.per_object else 0.0

    def share_above(self, threshold: float = 0.5) -> float:
        return float(np.mean([v > threshold for _, v in self.per_object]))

    def mean_iou_by_label(self) -> dict[str, float]:
        labels = sorted({lab for lab, _ in self.per_object})
        return {lab: float(np.mean([v for k, v in self.per_object if k == lab]))
                for lab in labels}


def cdw_segmentation(images: Sequence[LabelledImage],
                     config: SegmenterConfig) -> SegmentationScore:
    """Segment every image with a belt model = per-pixel median of all images (the belt shows
    at each pixel in most of them; no belt-only frames are published)."""
    bg = BeltBackground(history=len(images))
    bg.learn([d.image for d in images])
    seg = BeltSegmenter(config, bg)
    per: list[tuple[str, float]] = []
    fp = 0
    for d in images:
        shape = d.image.shape[:2]
        pred = [i.full_mask(shape) for i in seg.segment(d.image).instances]
        gt = [polygon_mask(p.points_px, shape) for p in d.polygons]
        ious, extra = match_ious(pred, gt)
        per += [(p.label, v) for p, v in zip(d.polygons, ious)]
        fp += extra
    return SegmentationScore(tuple(per), fp)


@dataclass(frozen=True)
class ClassificationScore:
    """Held-out 4-class accuracy and how the split was made."""

    accuracy: float
    unknown_share: float
    n_train: int
    n_test: int
    classes: tuple[str, ...]
    confusion: list[list[int]]
    split: str


def cdw_classification(images: Sequence[LabelledImage], *, min_confidence: float = 0.0,
                       folds: int = 5) -> ClassificationScore:
    """Accuracy on the hand-drawn regions, grouped k-fold by image (no image in both train and
    test); images sorted by name, image i in fold i mod k. ``min_confidence = 0`` scores the
    plain 4-class answer."""
    feats, labels, group = [], [], []
    for k, d in enumerate(images):
        for p in d.polygons:
            feats.append(extract_features(d.image, polygon_instance(p.points_px,
                                                                    d.image.shape[:2])))
            labels.append(p.label)
            group.append(k % folds)
    x, g = np.array(feats), np.array(group)
    classes = tuple(sorted(set(labels)))
    conf = np.zeros((len(classes), len(classes)), int)
    correct = unknown = n_test = 0
    for f in range(folds):
        tr, te = g != f, g == f
        clf = train(x[tr], [lab for lab, t in zip(labels, tr) if t], min_confidence=min_confidence)
        ev = evaluate(clf, x[te], [lab for lab, t in zip(labels, te) if t])
        correct += round(ev.accuracy * ev.n)
        unknown += round(ev.unknown_share * ev.n)
        n_test += ev.n
        for i, ci in enumerate(ev.classes):
            for j, cj in enumerate(ev.classes):
                conf[classes.index(ci), classes.index(cj)] += int(ev.confusion[i, j])
    return ClassificationScore(accuracy=correct / n_test, unknown_share=unknown / n_test,
                               n_train=len(labels) - len(labels) // folds, n_test=n_test,
                               classes=classes, confusion=conf.tolist(),
                               split=f'{folds}-fold by image (sorted names, image i -> fold '
                                     f'i mod {folds}); every region scored once held out')


@dataclass(frozen=True)
class GraspScore:
    """Algorithm 1 on the hand-drawn polygons at an assumed pixel scale."""

    n: int
    centre_inside: float
    width_fits: float
    both: float
    mm_per_px: float
    max_opening_m: float


def cdw_grasps(images: Sequence[LabelledImage], *, mm_per_px: float = CDW_MM_PER_PX,
               max_opening_m: float | None = None) -> GraspScore:
    """Share of Algorithm-1 grasps whose centre M lies inside the object and whose shorter
    side fits the gripper's opening (None: the finger gripper's stroke less its pre-shape
    margin, as the grasp generator refuses wider pieces)."""
    if max_opening_m is None:
        finger = load_gripper('finger')
        max_opening_m = finger.opening_max_m - finger.preshape_margin_m
    inside = fits = both = n = 0
    for d in images:
        for p in d.polygons:
            pts_m = p.points_px * (mm_per_px / 1000.0)
            res = algorithm1(pts_m)
            n += 1
            if res.rect is None:
                continue
            ok_in = point_in_polygon(pts_m, res.rect.center)
            ok_w = res.rect.width <= max_opening_m
            inside += ok_in
            fits += ok_w
            both += ok_in and ok_w
    return GraspScore(n=n, centre_inside=inside / n, width_fits=fits / n, both=both / n,
                      mm_per_px=mm_per_px, max_opening_m=max_opening_m)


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

