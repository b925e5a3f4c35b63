"""The pipeline scored against the simulator's ground truth on a moving belt.

:func:`sim_sequence_run` lets raapwaste_sim's own Poisson spawner put pieces on the belt,
renders its camera at the sim's camera rate, runs :class:`PerceptionPipeline` (configured from
the defaults of ``config/perception.yaml`` and the shipped classifier) on every frame and
compares with the truth: pybullet's segmentation buffer (mask IoU of every fully visible
object, every frame), the object poses (centroid error of each report against the piece's
centre of mass at the frame's time), the spawn materials (accuracy), and the ids (duplicates:
one piece reported twice; missed: fully seen, large enough, never reported; false positives:
a report on no piece), and each piece's top (the height reported from the depth image).
Shared by ``bench/bench_perception.py`` and the tests.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from raapwaste_perception.classification import load_classifier
from raapwaste_perception.config import PERCEPTION_PARAMS, perception_settings
from raapwaste_perception.evaluation import match_ious
from raapwaste_perception.grasp import GraspConfig, GraspGenerator, GripperKind
from raapwaste_perception.pipeline import PerceptionPipeline
from raapwaste_perception.projection import BeltProjector, belt_roi
from raapwaste_perception.segmentation import BeltSegmenter
from raapwaste_perception.sim_data import camera_model, make_world, render_frame
from raapwaste_perception.tracking import BeltTracker
from raapwaste_robots.loader import load_gripper


@dataclass(frozen=True)
class SimSequenceScore:
    """Figures of one moving sequence (see the module docstring)."""

    frames: int
    objects_seen: int
    reported: int
    duplicates: int
    missed: int
    false_positives: int
    mean_iou: float
    min_iou: float
    centroid_error_mm_mean: float
    centroid_error_mm_p95: float
    centroid_error_mm_max: float
    accuracy: float
    grasps: int
    grasps_refused: int
    perception_ms_median: float
    perception_ms_p95: float
    grasp_ms_median: float
    height_error_mm_mean: float = float('nan')
    """Reported height minus the piece's true top, from the depth image."""
    height_error_mm_max_abs: float = float('nan')


def default_pipeline(projector: BeltProjector) -> PerceptionPipeline:
    """The node's pipeline with its default parameters, on ``projector``."""
    st = perception_settings({s.name: s.default for s in PERCEPTION_PARAMS})
    roi = belt_roi(projector, st.belt_half_width_m, st.plane_z_m)
    return PerceptionPipeline(BeltSegmenter(st.segmenter, roi=roi),
                              load_classifier('default', st.min_confidence), projector,
                              BeltTracker(st.tracker), plane_z_m=st.plane_z_m,
                              label_map=st.label_map)


def sim_sequence_run(frames: int = 60, seed: int = 5, rate_per_min: float = 60.0,
                     min_area_px: int = 150) -> SimSequenceScore:
    """Run ``frames`` camera frames of a sim trial (see the module docstring)."""
    world = make_world(seed, rate_per_min=rate_per_min)
    try:
        projector = BeltProjector(*camera_model(world))
        pipe = default_pipeline(projector)
        grasper = GraspGenerator(GraspConfig(gripper=GripperKind.FINGER,
                                         finger=load_gripper('finger')))
        # warm up until the first pieces have ridden from the spawn line into the view
        low, _ = world.camera.belt_x_range_m()  # type: ignore[attr-defined]
        spawn_x = world.config.spawn.spawn_x_m  # type: ignore[attr-defined]
        world.run_until(max(low - spawn_x, 0.0) / 0.35)  # type: ignore[attr-defined]
        period_s = 1.0 / world.config.camera.rate_hz  # type: ignore[attr-defined]
        ious: list[float] = []
        errors: list[float] = []
        height_errors: list[float] = []
        correct = n_cls = fp = n_grasp = n_refused = 0
        per_gt: dict[int, int] = {}
        seen: set[int] = set()
        t_perc: list[float] = []
        t_grasp: list[float] = []
        for _ in range(frames):
            world.run_until(world.t_s + period_s)  # type: ignore[attr-defined]
            frame = render_frame(world)
            full = [o for o in frame.objects if o.fully_in_view and o.mask.sum() >= min_area_px]
            seen |= {o.object_id for o in full}
            t0 = time.perf_counter()
            res = pipe.process(frame.image, frame.stamp_s, frame.depth_m)
            t1 = time.perf_counter()
            found, refused = grasper.generate_many(res.detections)
            t_grasp.append((time.perf_counter() - t1) * 1e3)
            t_perc.append((t1 - t0) * 1e3)
            n_grasp += len(found)
            n_refused += sum(refused.values())
            shape = frame.image.shape[:2]
            seg = pipe.segmenter.segment(frame.image)  # the same masks the pipeline used
            frame_ious, _ = match_ious([i.full_mask(shape) for i in seg.instances],
                                       [o.mask for o in full])
            ious += frame_ious
            truth = {o.object_id: o for o in frame.objects}
            for det in res.detections:
                oid = _piece_under(det.centroid_m, truth, projector, pipe.plane_z_m)
                if oid is None:
                    fp += 1
                    continue
                per_gt[oid] = per_gt.get(oid, 0) + 1
                gx, gy, _ = truth[oid].position_m
                errors.append(1e3 * math.hypot(det.centroid_m[0] - gx, det.centroid_m[1] - gy))
                height_errors.append(1e3 * (det.height_m - truth[oid].top_z_m))
                n_cls += 1
                correct += det.material.value == truth[oid].material
    finally:
        world.close()  # type: ignore[attr-defined]
    err = np.array(errors) if errors else np.array([math.nan])
    h_err = np.array(height_errors) if height_errors else np.array([math.nan])
    return SimSequenceScore(
        frames=frames, objects_seen=len(seen), reported=sum(per_gt.values()),
        duplicates=sum(c - 1 for c in per_gt.values() if c > 1),
        missed=len(seen - set(per_gt)), false_positives=fp,
        mean_iou=float(np.mean(ious)) if ious else math.nan,
        min_iou=float(np.min(ious)) if ious else math.nan,
        centroid_error_mm_mean=float(np.mean(err)),
        centroid_error_mm_p95=float(np.percentile(err, 95)),
        centroid_error_mm_max=float(np.max(err)), accuracy=correct / n_cls if n_cls else 0.0,
        grasps=n_grasp, grasps_refused=n_refused,
        perception_ms_median=float(np.median(t_perc)),
        perception_ms_p95=float(np.percentile(t_perc, 95)),
        grasp_ms_median=float(np.median(t_grasp)),
        height_error_mm_mean=float(np.mean(h_err)),
        height_error_mm_max_abs=float(np.max(np.abs(h_err))))


def _piece_under(centroid_m: tuple[float, float], truth: dict, projector: BeltProjector,
                 plane_z_m: float) -> int | None:
    """The sim object whose true mask holds the detection's centroid pixel, else None."""
    u, v = projector.belt_to_pixels(np.array([centroid_m[0], centroid_m[1], plane_z_m]))
    if not (math.isfinite(u) and math.isfinite(v)):
        return None
    r, c = int(round(v)), int(round(u))
    for oid, obj in truth.items():
        h, w = obj.mask.shape
        if 0 <= r < h and 0 <= c < w and obj.mask[r, c]:
            return int(oid)
    return None
