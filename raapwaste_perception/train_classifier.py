"""Train the material classifier, score it by grouped cross-validation, and ship it.

Usage::

    python -m raapwaste_perception.train_classifier labelme PATH [--out FILE] [--augment N]
    python -m raapwaste_perception.train_classifier sim [--scenes N] [--out FILE]

(``raapwaste train-perception PATH`` runs the first.) ``labelme``: a folder of real images
(``images/*.png``) with one LabelMe file each (``labels/*.json``, polygons with a material
label), such as cdw_stacked. ``sim``: raapwaste_sim's camera renders pieces of every material
(:func:`raapwaste_perception.sim_data.scattered_scenes`), each cut out by its true mask.

Every labelled region is normalised against its frame's belt (:mod:`raapwaste_perception.colour`)
and, for training only, augmented ``N`` times: rotation (any angle), scale (0.8-1.25), and a
light change applied to the whole frame before normalisation: brightness (0.6-1.4), per-channel
colour jitter (0.9-1.1) and gamma (0.8-1.25), which the normalisation only partly undoes.
Cross-validation is k-fold grouped by image (image i in fold i mod k, no image in both train and
test), augmenting the training folds only; then the model is fitted on all of it and written
with its metadata (data, licence, versions, scores) to ``--out``. Exit code 0 when the grouped
cross-validated accuracy reaches ``--min-accuracy``, 1 otherwise.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Iterable, Sequence
from dataclasses import asdict, dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import cv2
import numpy as np
from numpy.typing import NDArray

from raapwaste_perception.classification import (
    DEFAULT_FEATURES,
    SHIPPED_MODELS,
    FeatureConfig,
    TextureClassifier,
    evaluate,
    extract_features,
    train,
)
from raapwaste_perception.colour import belt_colour, belt_gains
from raapwaste_perception.segmentation import BeltSegmenter, Instance, Segmenter

UInt8Image = NDArray[np.uint8]

SIM_TRAIN_SEED = 1001
"""World seed of the sim scenes the shipped sim model is trained on (tests score it on others)."""


@dataclass(frozen=True)
class LabelledRegion:
    """One labelled object: a raw (not normalised) crop around it, its mask in the crop, the
    belt colour of its frame and the image it came from (the cross-validation group)."""

    label: str
    crop: UInt8Image
    mask: NDArray[np.bool_]
    belt_bgr: NDArray[np.float64]
    group: int


def _region(mask_full: NDArray[np.bool_], image: UInt8Image, label: str,
            belt: NDArray[np.float64], group: int, margin_px: int) -> LabelledRegion | None:
    rows, cols = np.nonzero(mask_full)
    if len(rows) == 0:
        return None
    h, w = mask_full.shape
    r0, r1 = max(rows.min() - margin_px, 0), min(rows.max() + 1 + margin_px, h)
    c0, c1 = max(cols.min() - margin_px, 0), min(cols.max() + 1 + margin_px, w)
    return LabelledRegion(label, image[r0:r1, c0:c1].copy(), mask_full[r0:r1, c0:c1].copy(),
                          belt, group)


def labelme_regions(root: Path, margin_px: int = 40) -> list[LabelledRegion]:
    """Every polygon of a LabelMe folder (see :mod:`raapwaste_perception.datasets`)."""
    from raapwaste_perception.datasets import load_cdw_stacked, polygon_mask

    out: list[LabelledRegion] = []
    for k, d in enumerate(load_cdw_stacked(root)):
        shape = d.image.shape[:2]
        masks = [polygon_mask(p.points_px, shape) for p in d.polygons]
        pieces = np.any(masks, axis=0) if masks else np.zeros(shape, bool)
        belt = belt_colour(d.image, pieces)
        for p, m in zip(d.polygons, masks):
            r = _region(m, d.image, p.label, belt, k, margin_px)
            if r is not None:
                out.append(r)
    return out


def sim_regions(n_scenes: int, seed: int, min_area_px: int = 150, margin_px: int = 10,
                segmenter: Segmenter | None = None) -> list[LabelledRegion]:
    """Every fully visible object of ``n_scenes`` sim scenes, group = scene, with the mask
    ``segmenter`` finds for it (default: the node's, from ``PERCEPTION_PARAMS``'s defaults).

    The node classifies the segmenter's masks, not the true ones: trained on the true masks,
    the model took a sixth of the sim's wood, seen with its shaded rim, for stone. A piece the
    segmenter does not find alone (best IoU below 0.5) is left out.
    """
    from raapwaste_perception.config import PERCEPTION_PARAMS, perception_settings
    from raapwaste_perception.sim_data import scattered_scenes

    if segmenter is None:
        defaults = {spec.name: spec.default for spec in PERCEPTION_PARAMS}
        segmenter = BeltSegmenter(perception_settings(defaults).segmenter)
    out: list[LabelledRegion] = []
    for k, frame in enumerate(scattered_scenes(n_scenes, seed)):
        objs = [o for o in frame.objects if o.fully_in_view and o.mask.sum() >= min_area_px]
        pieces = np.any([o.mask for o in frame.objects], axis=0) if frame.objects else None
        belt = belt_colour(frame.image, pieces)
        shape = frame.image.shape[:2]
        found = [i.full_mask(shape) for i in segmenter.segment(frame.image).instances]
        for o in objs:
            ious = [float((o.mask & m).sum()) / float((o.mask | m).sum()) for m in found]
            if not ious or max(ious) < 0.5:
                continue
            r = _region(found[int(np.argmax(ious))], frame.image, o.material, belt, k,
                        margin_px)
            if r is not None:
                out.append(r)
    return out


def region_table(regions: Sequence[LabelledRegion], config: FeatureConfig
                 ) -> tuple[NDArray[np.float64], list[str]]:
    """Features (belt-normalised, not augmented) and labels of ``regions``."""
    feats = [region_features(r, config) for r in regions]
    keep = [i for i, f in enumerate(feats) if f is not None]
    return np.array([feats[i] for i in keep]), [regions[i].label for i in keep]


def _instance(mask: NDArray[np.bool_]) -> Instance:
    rows, cols = np.nonzero(mask)
    r0, r1, c0, c1 = rows.min(), rows.max() + 1, cols.min(), cols.max() + 1
    return Instance(contour_px=np.zeros((0, 2), np.int32),
                    bbox=(int(c0), int(r0), int(c1 - c0), int(r1 - r0)),
                    mask=mask[r0:r1, c0:c1], area_px=int(mask.sum()), touches_border=False)


def region_features(r: LabelledRegion, config: FeatureConfig, *,
                    rng: np.random.Generator | None = None) -> NDArray[np.float64] | None:
    """The features of a region, or of a randomly augmented copy when ``rng`` is given."""
    crop = r.crop.astype(np.float32)
    mask = r.mask.astype(np.uint8)
    belt = r.belt_bgr.astype(np.float64)
    if rng is not None:
        gain = rng.uniform(0.6, 1.4) * rng.uniform(0.9, 1.1, 3)
        gamma = rng.uniform(0.8, 1.25)

        def light(x: Any) -> Any:
            return 255.0 * (np.clip(np.asarray(x) * gain, 0, 255) / 255.0) ** gamma

        crop = light(crop).astype(np.float32)
        belt = light(belt.reshape(1, 3)).reshape(3)
        h, w = mask.shape
        rows, cols = np.nonzero(mask)
        centre = (float(cols.mean()), float(rows.mean()))
        rot = cv2.getRotationMatrix2D(centre, float(rng.uniform(0, 360)),
                                      float(rng.uniform(0.8, 1.25)))
        crop = cv2.warpAffine(crop, rot, (w, h), flags=cv2.INTER_LINEAR,
                              borderMode=cv2.BORDER_REFLECT)
        mask = cv2.warpAffine(mask, rot, (w, h), flags=cv2.INTER_NEAREST)
        if mask.sum() < 20:
            return None
    g = belt_gains(belt)
    normalised = np.clip(crop * g.astype(np.float32), 0, 255).astype(np.uint8)
    return extract_features(normalised, _instance(mask.astype(bool)), config)


def feature_table(regions: Sequence[LabelledRegion], config: FeatureConfig, augment: int,
                  seed: int) -> tuple[NDArray[np.float64], list[str], NDArray[np.int64],
                                      NDArray[np.int64]]:
    """Features, labels, groups and source-region index: each region once as it is, then
    ``augment`` augmented copies."""
    rng = np.random.default_rng(seed)
    x: list[NDArray[np.float64]] = []
    y: list[str] = []
    g: list[int] = []
    src: list[int] = []
    for i, r in enumerate(regions):
        for a in range(augment + 1):
            f = region_features(r, config, rng=rng if a else None)
            if f is not None:
                x.append(f)
                y.append(r.label)
                g.append(r.group)
                src.append(i if a == 0 else -1 - i)  # negative: an augmented copy of i
    return np.array(x), y, np.array(g), np.array(src)


@dataclass(frozen=True)
class CrossValidation:
    """Grouped k-fold scores of the un-augmented regions, each scored once held out.

    ``accuracy`` is the top class's (the plain k-class answer); at ``min_confidence``, a share
    ``unknown_share`` is answered 'unknown' and ``accuracy_when_known`` of the rest is right.
    """

    accuracy: float
    unknown_share: float
    accuracy_when_known: float
    n: int
    folds: int
    classes: tuple[str, ...]
    confusion: list[list[int]]
    min_confidence: float
    split: str


def cross_validate(x: NDArray[np.float64], y: Sequence[str], groups: NDArray[np.int64],
                   src: NDArray[np.int64], *, folds: int = 5, min_confidence: float = 0.6,
                   config: FeatureConfig = DEFAULT_FEATURES) -> CrossValidation:
    """Train on k-1 folds (with their augmented copies), score the held-out fold's original
    regions; folds by image, image i in fold i mod ``folds``."""
    labels = np.asarray(y)
    classes = tuple(sorted(set(y)))
    conf = np.zeros((len(classes), len(classes)), int)
    correct = unknown = n = 0
    fold = groups % folds
    for f in range(folds):
        tr, te = fold != f, (fold == f) & (src >= 0)
        if not te.any():
            continue
        clf = train(x[tr], list(labels[tr]), groups=list(groups[tr]),
                    min_confidence=min_confidence, feature_config=config)
        ev = evaluate(clf, x[te], list(labels[te]))
        correct += round(ev.accuracy * ev.n)
        unknown += round(ev.unknown_share * ev.n)
        n += ev.n
        for i, ci in enumerate(ev.classes):
            for j, cj in enumerate(ev.classes):
                conf[classes.index(ci), classes.index(cj)] += int(ev.confusion[i, j])
    return CrossValidation(
        accuracy=float(np.trace(conf)) / n if n else 0.0,
        unknown_share=unknown / n if n else 0.0,
        accuracy_when_known=correct / max(n - unknown, 1), n=n, folds=folds, classes=classes,
        confusion=conf.tolist(), min_confidence=min_confidence,
        split=f'{folds}-fold by image (image i -> fold i mod {folds}); every region scored '
              'once held out')


@dataclass(frozen=True)
class TrainingReport:
    """What a training run did."""

    n_regions: int
    n_samples: int
    cross_validation: CrossValidation
    model: str
    model_bytes: int


def train_and_save(regions: Sequence[LabelledRegion], out: Path | None, *,
                   data: dict[str, Any], augment: int = 6, folds: int = 5, seed: int = 0,
                   min_confidence: float = 0.6, config: FeatureConfig = DEFAULT_FEATURES,
                   ) -> tuple[TextureClassifier, TrainingReport]:
    """Cross-validate, fit on everything and write the model (None: don't write)."""
    x, y, g, src = feature_table(regions, config, augment, seed)
    cv = cross_validate(x, y, g, src, folds=folds, min_confidence=min_confidence,
                        config=config)
    meta = {'data': data, 'augment_copies': augment, 'seed': seed,
            'trained_utc': datetime.now(UTC).strftime('%Y-%m-%dT%H:%M:%SZ'),
            'n_regions': len(regions), 'n_samples': len(y),
            'estimator': 'StandardScaler -> SVC(rbf, C=3), Platt-calibrated (3 folds by image)',
            'cross_validation': asdict(cv)}
    clf = train(x, y, groups=list(g), min_confidence=min_confidence, feature_config=config,
                metadata=meta)
    size = 0
    if out is not None:
        clf.model.save(out)
        size = out.stat().st_size
    return clf, TrainingReport(len(regions), len(y), cv, str(out or ''), size)


def _data_description(root: Path) -> dict[str, Any]:
    """The data set's name, origin and licence, from the first lines of its README that
    start with 'Source' and 'Licence' (the licence name before a dash or a full stop)."""
    readme = root / 'README.md'
    lines = readme.read_text().splitlines() if readme.is_file() else []

    def field_of(prefix: tuple[str, ...]) -> str:
        line = next((x.strip() for x in lines if x.lower().startswith(prefix)), '')
        value = line.split(':', 1)[1] if ':' in line else line
        return value.split(' \u2014 ')[0].split('. ')[0].strip() or 'not stated'

    return {'source': 'labelme', 'name': root.name, 'origin': field_of(('source',)),
            'licence': field_of(('licence', 'license'))}


def main(argv: Iterable[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest='source', required=True)
    lm = sub.add_parser('labelme', help='real images with LabelMe polygons (e.g. cdw_stacked)')
    lm.add_argument('path', type=Path, help='folder with images/ and labels/')
    lm.add_argument('--out', type=Path, default=SHIPPED_MODELS['cdw'], help='model .joblib')
    lm.add_argument('--scale', type=float, default=0.5, help='feature crop scale (~2 mm/px)')
    sm = sub.add_parser('sim', help="raapwaste_sim's camera images")
    sm.add_argument('--scenes', type=int, default=60, help='scenes of 6 pieces')
    sm.add_argument('--out', type=Path, default=SHIPPED_MODELS['sim'], help='model .joblib')
    sm.add_argument('--scale', type=float, default=1.0, help='feature crop scale')
    for p in (lm, sm):
        p.add_argument('--augment', type=int, default=6, help='augmented copies per region')
        p.add_argument('--folds', type=int, default=5, help='cross-validation folds (by image)')
        p.add_argument('--min-confidence', type=float, default=0.6,
                       help="below this top probability the answer is 'unknown'")
        p.add_argument('--min-accuracy', type=float, default=0.9)
        p.add_argument('--seed', type=int, default=0)
        p.add_argument('--json', action='store_true', help='one JSON object on stdout')
    args = ap.parse_args(list(argv) if argv is not None else None)
    if args.source == 'labelme':
        regions = labelme_regions(args.path)
        data = _data_description(args.path)
    else:
        regions = sim_regions(args.scenes, SIM_TRAIN_SEED + args.seed)
        data = {'source': 'raapwaste_sim camera (scattered_scenes), masks as the node segments',
                'scenes': args.scenes,
                'licence': 'generated by this project'}
    if not regions:
        print(f'no labelled regions found ({args.source})', file=sys.stderr)
        return 2
    _, rep = train_and_save(regions, args.out, data=data, augment=args.augment,
                            folds=args.folds, seed=args.seed,
                            min_confidence=args.min_confidence,
                            config=FeatureConfig(args.scale))
    cv = rep.cross_validation
    if args.json:
        print(json.dumps(asdict(rep)))
    else:
        print(f'{rep.n_regions} regions ({rep.n_samples} with augmentation); grouped '
              f'{cv.folds}-fold CV: accuracy {100 * cv.accuracy:.1f} % (unknown '
              f'{100 * cv.unknown_share:.1f} % at confidence < {cv.min_confidence}; '
              f'{100 * cv.accuracy_when_known:.1f} % of the rest right)')
        print(f'classes {cv.classes}, confusion (rows true, cols predicted) {cv.confusion}')
        print(f'model {rep.model} ({rep.model_bytes} bytes), metadata beside it (.json)')
    return 0 if cv.accuracy >= args.min_accuracy else 1


if __name__ == '__main__':
    sys.exit(main())
