"""Perception against raapwaste_sim's own ground truth (pybullet DIRECT, TinyRenderer).

Thresholds, from ``bench/bench_perception.py`` (seeds 5 and 11, 60 frames: mean IoU 0.91 /
0.93, centroid error mean 2.1 / 2.4 mm, max 4.0 / 7.4 mm, accuracy 100 %):
- no duplicates, no misses, no false positives: the issue's target, and each piece is seen
  fully in about eight frames at 5 Hz and 0.35 m/s, so a miss is a real fault;
- mean mask IoU >= 0.85: the segmenter loses the darkest shaded rim pixels and the 5 px
  opening rounds corners; below 0.85 something (threshold, ROI, camera model) is off;
- centroid error mean < 5 mm (the issue's target) and max < 10 mm: the pieces' heights are
  unknown to a single camera, so one projection plane (12 mm) leaves up to ~15 mm of height
  error times up to 0.4 m off-axis / 1 m, about 6 mm, at the image corners;
- the height from the depth image within 6 mm of the piece's top (measured: 1.5 mm low on
  average, at most 3.7 mm off; the 90th percentile of a piece's points is a little below its
  highest vertex);
- classification >= 90 % on the pieces reported: the texture classifier trained on the
  segmenter's masks of 40 sim scenes scores 100 % by grouped cross-validation and 13 of the
  14 pieces (92.9 %) of this sequence; over 150 frames of seeds 5, 11 and 23, 96.4, 97.0 and
  100 % (trained on the true masks: 96.4, 84.8, 96.0 %; the paper's figure is 95 %).
"""

from __future__ import annotations

import pytest

from raapwaste_perception.classification import DEFAULT_MODEL_PATH, evaluate, load_classifier
from raapwaste_perception.sim_eval import sim_sequence_run
from raapwaste_perception.train_classifier import SIM_TRAIN_SEED, region_table, sim_regions

pytestmark = pytest.mark.slow


def test_moving_sequence_matches_the_sim_ground_truth() -> None:
    s = sim_sequence_run(frames=60, seed=5)
    assert s.objects_seen >= 10
    assert (s.duplicates, s.missed, s.false_positives) == (0, 0, 0), s
    assert s.mean_iou >= 0.85, s
    assert s.centroid_error_mm_mean < 5.0 and s.centroid_error_mm_max < 10.0, s
    assert s.accuracy >= 0.9, s
    assert abs(s.height_error_mm_mean) < 3.0 and s.height_error_mm_max_abs < 6.0, s
    assert s.grasps + s.grasps_refused == s.reported


def test_shipped_model_is_small_and_scores_95_percent_on_unseen_sim_scenes() -> None:
    assert DEFAULT_MODEL_PATH.stat().st_size < 1_000_000
    clf = load_classifier('default')
    assert clf is not None and set(clf.classes) == {'stone', 'wood', 'plastic'}
    seed = 3003  # not the training seed of train_classifier
    assert seed != SIM_TRAIN_SEED
    x, y = region_table(sim_regions(12, seed), clf.model.features)
    ev = evaluate(clf, x, y)
    assert ev.n >= 50 and ev.accuracy >= 0.95, ev
