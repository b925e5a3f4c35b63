"""Perception benchmark: real CDW (cdw_stacked), the simulator's ground truth, synthetic scenes.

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
import sys

from raapwaste_perception.datasets import CDW_MM_PER_PX, cdw_stacked_path, load_cdw_stacked
from raapwaste_perception.errors import DatasetError
from raapwaste_perception.evaluation import (
    cdw_classification,
    cdw_grasps,
    cdw_segmentation,
    synthetic_run,
)
from raapwaste_perception.segmentation import SegmenterConfig
from raapwaste_perception.sim_eval import sim_sequence_run
from raapwaste_runtime.scoped import stdout_fd_to

SIM_SEEDS = (5, 11)

# the real images are 1024x960 px at ~1 mm/px: objects span 10^4 px, belt specks are small
CDW_SEGMENTER = dict(diff_threshold=40.0, min_area_px=800, min_peak_px=15.0)


def run(frames: int, sim_frames: int) -> dict[str, object]:
    out: dict[str, object] = {}
    try:
        images = load_cdw_stacked()
    except DatasetError as exc:
        out['cdw_stacked'] = {'skipped': str(exc)}
    else:
        seg = {}
        for name, dark in (('bright_only', 0.0), ('bright_and_dark', 12.0)):
            s = cdw_segmentation(images, SegmenterConfig(dark_threshold=dark, **CDW_SEGMENTER))
            seg[name] = {'mean_iou': s.mean_iou, 'share_iou_gt_0_5': s.share_above(0.5),
                         'false_positives': s.false_positives,
                         'mean_iou_by_label': s.mean_iou_by_label(),
                         'per_object_iou': [round(v, 3) for _, v in s.per_object]}
        cls = cdw_classification(images)
        out['cdw_stacked'] = {
            'path': str(cdw_stacked_path()), 'images': len(images),
            'objects': sum(len(d.polygons) for d in images), 'segmentation': seg,
            'classification': dataclasses.asdict(cls),
            'grasp_algorithm1': dataclasses.asdict(cdw_grasps(images, mm_per_px=CDW_MM_PER_PX)),
        }
    out['sim_ground_truth'] = {str(seed): dataclasses.asdict(sim_sequence_run(
        frames=sim_frames, seed=seed)) for seed in SIM_SEEDS}
    out['synthetic_640x480'] = dataclasses.asdict(synthetic_run(frames=frames))
    return out


def _table(r: dict) -> str:
    lines = ['RaapWaste perception benchmark', '']
    cdw = r['cdw_stacked']
    if 'skipped' in cdw:
        lines.append(f'cdw_stacked: skipped ({cdw["skipped"]})')
    else:
        lines.append(f'cdw_stacked: {cdw["images"]} images, {cdw["objects"]} objects')
        for name, s in cdw['segmentation'].items():
            by = ', '.join(f'{k} {v:.2f}' for k, v in s['mean_iou_by_label'].items())
            lines.append(f'  mask IoU [{name:15s}] mean {s["mean_iou"]:.3f}  IoU>0.5 '
                         f'{100 * s["share_iou_gt_0_5"]:.0f} %  FP {s["false_positives"]}  ({by})')
        c = cdw['classification']
        lines.append(f'  4-class accuracy {100 * c["accuracy"]:.1f} % on {c["n_test"]} held-out '
                     f'regions ({c["split"]})')
        lines.append(f'    classes {c["classes"]}, confusion (rows true) {c["confusion"]}')
        g = cdw['grasp_algorithm1']
        lines.append(f'  Algorithm 1 on {g["n"]} polygons @ {g["mm_per_px"]} mm/px, opening '
                     f'{g["max_opening_m"]} m: centre inside {100 * g["centre_inside"]:.0f} %, '
                     f'width fits {100 * g["width_fits"]:.0f} %, both {100 * g["both"]:.0f} %')
    lines += ['', 'raapwaste_sim camera 640x480 (pybullet TinyRenderer), moving belt, 5 Hz:']
    for seed, m in r['sim_ground_truth'].items():
        lines += [f'  seed {seed}: {m["frames"]} frames, {m["objects_seen"]} pieces fully seen, '
                  f'{m["reported"]} reported, {m["duplicates"]} duplicates, {m["missed"]} '
                  f'missed, {m["false_positives"]} false positives',
                  f'    mask IoU mean {m["mean_iou"]:.3f} (min {m["min_iou"]:.2f}); centroid '
                  f'error mean {m["centroid_error_mm_mean"]:.2f} mm, p95 '
                  f'{m["centroid_error_mm_p95"]:.2f}, max {m["centroid_error_mm_max"]:.2f} mm; '
                  f'material accuracy {100 * m["accuracy"]:.1f} %',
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
    args = ap.parse_args(argv)
    # pybullet's C library prints to file descriptor 1 on connect; keep stdout for the JSON
    with stdout_fd_to(2):
        result = run(args.frames, args.sim_frames)
    print(json.dumps(result) if args.json else _table(result))
    return 0


if __name__ == '__main__':
    sys.exit(main())
