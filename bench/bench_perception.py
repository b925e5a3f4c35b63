"""Perception benchmark: real CDW (cdw_stacked), the simulator's ground truth, synthetic scenes.

The real part segments every cdw_stacked image with ``config/perception_cdw.yaml``'s values,
against a per-pixel belt model (the median of all images) and as the node runs it (the belt
followed frame by frame, ``segmentation.belt_step``), scores the material
classifier by 5-fold cross-validation grouped by image (the same procedure
``raapwaste train-perception`` reports for the model it ships), and runs Algorithm 1 and both
grippers of ``config/robots/grippers.yaml`` on the hand-drawn outlines. Each figure is printed
beside its target and the wall time it took per frame.

The sim part renders raapwaste_sim's camera (pybullet DIRECT) on a belt fed by its Poisson
spawner and scores the node's default pipeline (shipped classifier) against the segmentation
buffer and object poses (see ``raapwaste_perception.sim_eval``).

Usage: ``python bench/bench_perception.py [--json] [--frames N] [--sim-frames N]``. Prints a
table; with
``--json`` exactly one JSON object on stdout. The real-data part is skipped (and says so) when
the dataset folder is absent.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import statistics
import sys
import time

from raapwaste_perception.config import read_ros_params, segmenter_config
from raapwaste_perception.datasets import CDW_MM_PER_PX, cdw_stacked_path, load_cdw_stacked
from raapwaste_perception.errors import DatasetError
from raapwaste_perception.evaluation import (
    cdw_classification,
    cdw_grasps,
    cdw_segmentation,
    synthetic_run,
)
from raapwaste_perception.sim_eval import sim_sequence_run
from raapwaste_runtime.paths import CONFIG_DIR
from raapwaste_runtime.scoped import stdout_fd_to

SIM_SEEDS = (5, 11)
TARGETS = {'accuracy': 0.90, 'mean_iou': 0.80, 'rubber_iou': 0.70, 'false_per_image': 0.5,
           'centre_inside': 0.98, 'frame_ms_median': 20.0}
"""Issue 16's targets on real CDW."""


def run(frames: int, sim_frames: int, augment: int) -> dict[str, object]:
    out: dict[str, object] = {'targets': TARGETS}
    try:
        images = load_cdw_stacked()
    except DatasetError as exc:
        out['cdw_stacked'] = {'skipped': str(exc)}
    else:
        cfg = segmenter_config(read_ros_params(CONFIG_DIR / 'perception_cdw.yaml',
                                               'raapwaste_perception'))
        s = cdw_segmentation(images, cfg)  # against the median of all images
        n_touch, iou_touch = s.touching()
        seg = {'config': dataclasses.asdict(cfg), 'mean_iou': s.mean_iou,
               'share_iou_gt_0_5': s.share_above(0.5), 'false_positives': s.false_positives,
               'false_per_image': s.false_per_image, 'mean_iou_by_label': s.mean_iou_by_label(),
               'touching_pieces': n_touch, 'touching_mean_iou': iou_touch,
               'ms_median': statistics.median(s.ms_per_frame),
               'ms_p95': sorted(s.ms_per_frame)[int(0.95 * (len(s.ms_per_frame) - 1))],
               'frame_px': list(images[0].image.shape[:2]),
               'per_object_iou': [round(v, 3) for _, v, _ in s.per_object]}
        # what the node has on a real camera: no learned belt, the belt followed frame by frame
        f = cdw_segmentation(images, cfg, learn_belt=False)
        seg['belt_followed'] = {'belt_step': cfg.belt_step, 'mean_iou': f.mean_iou,
                                'mean_iou_by_label': f.mean_iou_by_label(),
                                'false_per_image': f.false_per_image,
                                'touching_mean_iou': f.touching()[1],
                                'ms_median': statistics.median(f.ms_per_frame)}
        t0 = time.perf_counter()
        cls = cdw_classification(augment=augment)
        cls_s = time.perf_counter() - t0
        out['cdw_stacked'] = {
            'path': str(cdw_stacked_path()), 'images': len(images),
            'objects': sum(len(d.polygons) for d in images), 'segmentation': seg,
            'classification': {**dataclasses.asdict(cls), 'augment': augment,
                               'wall_s': cls_s},
            'grasps': dataclasses.asdict(cdw_grasps(images, mm_per_px=CDW_MM_PER_PX)),
        }
    out['sim_ground_truth'] = {str(seed): dataclasses.asdict(sim_sequence_run(
        frames=sim_frames, seed=seed)) for seed in SIM_SEEDS}
    out['synthetic_640x480'] = dataclasses.asdict(synthetic_run(frames=frames))
    return out


def _mark(value: float, target: float, higher_is_better: bool = True) -> str:
    ok = value >= target if higher_is_better else value <= target
    return 'met' if ok else 'NOT met'


def _table(r: dict) -> str:
    lines = ['RaapWaste perception benchmark', '']
    cdw = r['cdw_stacked']
    t = r['targets']
    if 'skipped' in cdw:
        lines.append(f'cdw_stacked: skipped ({cdw["skipped"]})')
    else:
        lines.append(f'cdw_stacked: {cdw["images"]} images {cdw["segmentation"]["frame_px"]} '
                     f'px, {cdw["objects"]} objects (grouped by image; no figure tuned on a '
                     'held-out fold)')
        s = cdw['segmentation']
        by = ', '.join(f'{k} {v:.2f}' for k, v in s['mean_iou_by_label'].items())
        rubber = s['mean_iou_by_label'].get('rubber', 0.0)
        lines += [
            f'  segmentation        {s["ms_median"]:7.1f} ms/frame median (p95 '
            f'{s["ms_p95"]:.1f}; target <= {t["frame_ms_median"]:g}: '
            f'{_mark(s["ms_median"], t["frame_ms_median"], False)})',
            f'    mask IoU mean     {s["mean_iou"]:.3f}  (target >= {t["mean_iou"]}: '
            f'{_mark(s["mean_iou"], t["mean_iou"])}); IoU > 0.5 for '
            f'{100 * s["share_iou_gt_0_5"]:.0f} % of the pieces',
            f'    by class          {by}  (rubber target >= {t["rubber_iou"]}: '
            f'{_mark(rubber, t["rubber_iou"])})',
            f'    touching pieces   {s["touching_pieces"]}, mean IoU '
            f'{s["touching_mean_iou"]:.3f}',
            f'    false objects     {s["false_per_image"]:.2f} per image ({s["false_positives"]}'
            f' in all; target <= {t["false_per_image"]}: '
            f'{_mark(s["false_per_image"], t["false_per_image"], False)})']
        f = s['belt_followed']
        lines.append(
            f'    as the node runs it (belt followed frame by frame, belt_step '
            f'{f["belt_step"]}): mask IoU {f["mean_iou"]:.3f}, rubber '
            f'{f["mean_iou_by_label"].get("rubber", 0.0):.2f}, false objects '
            f'{f["false_per_image"]:.2f} per image, touching {f["touching_mean_iou"]:.3f}, '
            f'{f["ms_median"]:.1f} ms/frame')
        c = cdw['classification']
        lines += [
            f'  classification      {c["n"]} regions, {c["split"]}; training folds '
            f'augmented x{c["augment"]} ({c["wall_s"]:.0f} s)',
            f'    4-class accuracy  {100 * c["accuracy"]:.1f} %  (target >= '
            f'{100 * t["accuracy"]:.0f} %: {_mark(c["accuracy"], t["accuracy"])})',
            f'    at confidence >= {c["min_confidence"]}: {100 * c["unknown_share"]:.1f} % '
            f'unknown (left on the belt), {100 * c["accuracy_when_known"]:.1f} % of the rest '
            'right',
            f'    classes {c["classes"]}, confusion (rows true) {c["confusion"]}']
        g = cdw['grasps']
        lines += [
            f'  Algorithm 1 on {g["n"]} outlines @ {g["mm_per_px"]} mm/px: centre M inside '
            f'{100 * g["centre_inside"]:.1f} % (target >= {100 * t["centre_inside"]:.0f} %: '
            f'{_mark(g["centre_inside"], t["centre_inside"])})',
            f'    finger pick width (median/p95/max) {g["pick_width_mm"]} mm, opening needed '
            f'{g["opening_needed_mm"]} mm, stroke {g["finger_stroke_mm"]:g} mm']
        for share in g['grippers']:
            lines.append(f'    {share["gripper"]:7s} can take {100 * share["can_take"]:.0f} % '
                         f'of the pieces ({share["detail"]})')
    lines += ['', 'raapwaste_sim camera 640x480 (pybullet TinyRenderer), moving belt, 5 Hz:']
    for seed, m in r['sim_ground_truth'].items():
        lines += [f'  seed {seed}: {m["frames"]} frames, {m["objects_seen"]} pieces fully seen, '
                  f'{m["reported"]} reported, {m["duplicates"]} duplicates, {m["missed"]} '
                  f'missed, {m["false_positives"]} false positives',
                  f'    mask IoU mean {m["mean_iou"]:.3f} (min {m["min_iou"]:.2f}); centroid '
                  f'error mean {m["centroid_error_mm_mean"]:.2f} mm, p95 '
                  f'{m["centroid_error_mm_p95"]:.2f}, max {m["centroid_error_mm_max"]:.2f} mm; '
                  f'material accuracy {100 * m["accuracy"]:.1f} %; height from depth: error '
                  f'mean {m["height_error_mm_mean"]:.1f} mm, largest '
                  f'{m["height_error_mm_max_abs"]:.1f} mm',
                  f'    latency perception median {m["perception_ms_median"]:.2f} ms, p95 '
                  f'{m["perception_ms_p95"]:.2f} ms; grasps {m["grasp_ms_median"]:.3f} ms; '
                  f'{m["grasps"]} grasps, {m["grasps_refused"]} refused']
    s = r['synthetic_640x480']
    lines += ['', f'synthetic 640x480, {s["frames"]} frames: {s["objects"]} objects fully seen, '
              f'{s["reported"]} reported, {s["duplicates"]} duplicates, {s["missed"]} missed',
              f'  centroid error mean {s["centroid_error_mm_mean"]:.2f} mm, '
              f'max {s["centroid_error_mm_max"]:.2f} mm',
              f'  latency perception median {s["perception_ms_median"]:.2f} ms, '
              f'p95 {s["perception_ms_p95"]:.2f} ms; grasps (all objects in view) median '
              f'{s["grasp_ms_median"]:.3f} ms a frame (target < 20 ms)']
    return '\n'.join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--json', action='store_true', help='one JSON object on stdout')
    ap.add_argument('--frames', type=int, default=90, help='synthetic frames (default 90)')
    ap.add_argument('--sim-frames', type=int, default=100, help='sim frames per seed')
    ap.add_argument('--augment', type=int, default=6,
                    help='augmented copies per training region in the cross-validation')
    args = ap.parse_args(argv)
    # pybullet's C library prints to file descriptor 1 on connect; keep stdout for the JSON
    with stdout_fd_to(2):
        result = run(args.frames, args.sim_frames, args.augment)
    print(json.dumps(result) if args.json else _table(result))
    return 0


if __name__ == '__main__':
    sys.exit(main())
