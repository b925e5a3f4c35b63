"""Train the material classifier on the simulator's camera images and ship it.

Usage: ``python -m raapwaste_perception.train_classifier [--train-scenes N] [--test-scenes N]
[--out PATH] [--json]``.

Data: :func:`raapwaste_perception.sim_data.scattered_scenes` renders pieces of every material
on the belt with raapwaste_sim's camera (pybullet DIRECT, TinyRenderer); each object is cut out
with the segmentation buffer (its true mask) and labelled with its spawn material. Training
and held-out scenes come from different world seeds (other shapes, colour jitter, positions and
yaws), so no piece is in both. Writes the model (a few kB ``.npz``) to ``--out``, by default
the package's ``data/material_classifier.npz`` that ``raapwaste-perception`` loads.
Exit code 0 when the held-out accuracy reaches ``--min-accuracy``, 1 otherwise.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from raapwaste_perception.classification import (
    DEFAULT_MODEL_PATH,
    Evaluation,
    SoftmaxClassifier,
    evaluate,
    extract_features,
    train,
)
from raapwaste_perception.sim_data import mask_instance, scattered_scenes

TRAIN_SEED = 1001
TEST_SEED = 2002


@dataclass(frozen=True)
class TrainingReport:
    """What a training run did and how well the model scores on held-out scenes."""

    n_train: int
    n_test: int
    evaluation: Evaluation
    model_bytes: int
    path: str


def sim_features(n_scenes: int, seed: int, min_area_px: int = 150
                 ) -> tuple[np.ndarray, list[str]]:
    """Features and material labels of every fully visible object of ``n_scenes`` scenes.

    Objects smaller than ``min_area_px`` are left out: the segmenter drops them too.
    """
    feats: list[np.ndarray] = []
    labels: list[str] = []
    for frame in scattered_scenes(n_scenes, seed):
        for obj in frame.objects:
            if obj.fully_in_view and obj.mask.sum() >= min_area_px:
                feats.append(extract_features(frame.image, mask_instance(obj.mask)))
                labels.append(obj.material)
    return np.array(feats), labels


def train_on_sim(train_scenes: int, test_scenes: int, out: Path | None,
                 min_confidence: float = 0.6) -> tuple[SoftmaxClassifier, TrainingReport]:
    """Generate, train, score on held-out scenes, and save to ``out`` (None: don't save)."""
    x_train, y_train = sim_features(train_scenes, TRAIN_SEED)
    x_test, y_test = sim_features(test_scenes, TEST_SEED)
    clf = train(x_train, y_train, min_confidence=min_confidence)
    ev = evaluate(clf, x_test, y_test)
    size = 0
    if out is not None:
        out.parent.mkdir(parents=True, exist_ok=True)
        clf.model.save(out)
        size = out.stat().st_size
    return clf, TrainingReport(len(y_train), len(y_test), ev, size, str(out or ''))


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--train-scenes', type=int, default=120, help='scenes of 6 pieces')
    ap.add_argument('--test-scenes', type=int, default=50, help='held-out scenes')
    ap.add_argument('--out', type=Path, default=DEFAULT_MODEL_PATH, help='model .npz')
    ap.add_argument('--min-accuracy', type=float, default=0.95)
    ap.add_argument('--json', action='store_true', help='one JSON object on stdout')
    args = ap.parse_args(argv)
    _, rep = train_on_sim(args.train_scenes, args.test_scenes, args.out)
    ev = rep.evaluation
    summary = {'n_train': rep.n_train, 'n_test': rep.n_test, 'accuracy': ev.accuracy,
               'unknown_share': ev.unknown_share, 'classes': list(ev.classes),
               'confusion': ev.confusion.tolist(), 'model': rep.path,
               'model_bytes': rep.model_bytes, 'train_seed': TRAIN_SEED, 'test_seed': TEST_SEED}
    if args.json:
        print(json.dumps(summary))
    else:
        print(f'trained on {rep.n_train} sim objects, held-out {rep.n_test}: accuracy '
              f'{100 * ev.accuracy:.1f} % (unknown {100 * ev.unknown_share:.1f} %)')
        print(f'classes {ev.classes}, confusion (rows true, cols predicted) '
              f'{ev.confusion.tolist()}')
        print(f'model {rep.path} ({rep.model_bytes} bytes)')
    return 0 if ev.accuracy >= args.min_accuracy else 1


if __name__ == '__main__':
    sys.exit(main())
