"""Material classification of segmented objects from colour and texture.

:func:`extract_features` turns an object's pixels into a fixed, material-agnostic vector, taken
on a frame already normalised against the belt (:mod:`raapwaste_perception.colour`) and on a
crop downscaled by ``FeatureConfig.scale`` (texture at a fixed grain, and fast):

- colour in CIE Lab (perceptual): mean, spread and the 10/50/90 % quantiles of L, a, b;
- texture: uniform, rotation-invariant local binary patterns (scikit-image) at radii 1 and 2;
  grey-level co-occurrence contrast, homogeneity, energy and correlation at distances 1 and 2,
  averaged over four directions; gradient energy and grain coherence (structure tensor).

:class:`TextureClassifier` wraps a scikit-learn estimator (standardised features -> RBF support
vector machine, probabilities calibrated by Platt scaling on folds grouped by image); its top
probability is the confidence, and below ``min_confidence`` the answer is 'unknown': a piece
the robot should leave rather than mis-sort. The labels are whatever the training data says
(concrete/brick/wood/rubber on real CDW, stone/wood/plastic in the sim); the map onto the cell's
sorting classes is configuration (``classifier.label_map``).

A model is a :class:`MaterialModel`: the estimator plus its metadata (data, licence, versions,
cross-validation scores), stored as ``NAME.joblib`` and a readable ``NAME.json`` beside it.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

import cv2
import joblib
import numpy as np
import sklearn
from numpy.typing import NDArray
from skimage.feature import graycomatrix, graycoprops, local_binary_pattern

from raapwaste_perception.errors import ModelError, require_range

UInt8Image = NDArray[np.uint8]
FloatArray = NDArray[np.float64]

UNKNOWN = 'unknown'
FEATURE_VERSION = 2
_LBP = ((8, 1.0), (8, 2.0))
_GLCM_DISTANCES = (1, 2)
_GLCM_ANGLES = (0.0, np.pi / 4, np.pi / 2, 3 * np.pi / 4)
_GLCM_LEVELS = 32
_GLCM_PROPS = ('contrast', 'homogeneity', 'energy', 'correlation')
FEATURE_SIZE = 3 * 5 + sum(p + 2 for p, _ in _LBP) + len(_GLCM_PROPS) * len(_GLCM_DISTANCES) + 3


class MaskRegion(Protocol):
    """An object's pixels: a boolean mask cropped to ``bbox = (u0, v0, width, height)``.

    :class:`raapwaste_perception.segmentation.Instance` satisfies it.
    """

    @property
    def mask(self) -> NDArray[np.bool_]: ...
    @property
    def bbox(self) -> tuple[int, int, int, int]: ...


@dataclass(frozen=True)
class Classification:
    """A label and its confidence in [0, 1]; ``label == 'unknown'`` below the threshold."""

    label: str
    confidence: float
    best_label: str


class MaterialClassifier(Protocol):
    """Belt-normalised image + object region -> material label and confidence."""

    @property
    def classes(self) -> tuple[str, ...]: ...

    def classify(self, image: UInt8Image, region: MaskRegion) -> Classification: ...


@dataclass(frozen=True)
class FeatureConfig:
    """How features are taken.

    Attributes:
        scale: The object's crop is resized by this factor first: the texture measures see
            grain at a fixed size in pixels, so a camera of another resolution sets it to keep
            about the same mm per pixel (cdw_stacked: ~1 mm/px, scale 0.5 -> 2 mm/px).
    """

    scale: float = 0.5

    def __post_init__(self) -> None:
        require_range('scale', self.scale, 0.05, 4.0)


DEFAULT_FEATURES = FeatureConfig()


def extract_features(image: UInt8Image, region: MaskRegion,
                     config: FeatureConfig = DEFAULT_FEATURES) -> FloatArray:
    """Colour/texture feature vector of one object (length :data:`FEATURE_SIZE`).

    ``image`` is the belt-normalised frame. The mask is eroded by one pixel (after scaling)
    so the belt seen at the outline does not leak into the texture; a mask too thin for that
    keeps its pixels. Returns zeros for an empty mask.
    """
    u0, v0, w, h = region.bbox
    crop = np.asarray(image)[v0:v0 + h, u0:u0 + w]
    mask = np.asarray(region.mask, dtype=np.uint8)[:crop.shape[0], :crop.shape[1]]
    if crop.size == 0 or not mask.any():
        return np.zeros(FEATURE_SIZE)
    if config.scale != 1.0:
        size = (max(1, round(crop.shape[1] * config.scale)),
                max(1, round(crop.shape[0] * config.scale)))
        crop = cv2.resize(crop, size, interpolation=cv2.INTER_AREA)
        mask = cv2.resize(mask, size, interpolation=cv2.INTER_NEAREST)
    inner = cv2.erode(mask, np.ones((3, 3), np.uint8))
    if inner.sum() >= 20:
        mask = inner
    sel = mask.astype(bool)
    if not sel.any():
        return np.zeros(FEATURE_SIZE)
    lab = cv2.cvtColor(crop, cv2.COLOR_BGR2LAB)[sel].astype(np.float64) / 255.0
    colour = [lab.mean(axis=0), lab.std(axis=0),
              np.percentile(lab, [10, 50, 90], axis=0).ravel()]
    grey = cv2.cvtColor(crop, cv2.COLOR_BGR2GRAY)
    lbp = []
    for points, radius in _LBP:
        codes = local_binary_pattern(grey, points, radius, 'uniform')[sel].astype(np.int64)
        lbp.append(np.bincount(codes, minlength=points + 2)[:points + 2] / len(codes))
    # co-occurrences inside the mask only: level 0 is reserved for the outside and dropped
    levels = (grey.astype(np.int32) * (_GLCM_LEVELS - 1) // 256 + 1).astype(np.uint8)
    levels[~sel] = 0
    glcm = graycomatrix(levels, list(_GLCM_DISTANCES), list(_GLCM_ANGLES),
                        levels=_GLCM_LEVELS, symmetric=True).astype(np.float64)
    glcm[0, :, :, :] = 0
    glcm[:, 0, :, :] = 0
    glcm /= np.maximum(glcm.sum(axis=(0, 1), keepdims=True), 1.0)
    co = [graycoprops(glcm, p).mean(axis=1) for p in _GLCM_PROPS]
    g = grey.astype(np.float32) / 255.0
    gx = cv2.Sobel(g, cv2.CV_32F, 1, 0, ksize=3)[sel]
    gy = cv2.Sobel(g, cv2.CV_32F, 0, 1, ksize=3)[sel]
    mag = np.hypot(gx, gy)
    jxx, jyy, jxy = float((gx * gx).mean()), float((gy * gy).mean()), float((gx * gy).mean())
    # coherence of the mean structure tensor: 1 for a single grain direction (wood), 0 for
    # isotropic texture (concrete)
    coherence = np.hypot(jxx - jyy, 2 * jxy) / max(jxx + jyy, 1e-12)
    out = np.concatenate([np.ravel(a) for a in (*colour, *lbp, *co)]
                         + [[mag.mean(), mag.std(), coherence]])
    return np.nan_to_num(out.astype(np.float64), nan=0.0, posinf=0.0, neginf=0.0)


@dataclass(frozen=True)
class MaterialModel:
    """A fitted scikit-learn estimator (``predict_proba``) and what it was made from.

    Attributes:
        estimator: The fitted estimator; its ``classes_`` are the labels.
        features: The feature settings it was trained with (inference uses the same).
        metadata: Data, licence, library versions, cross-validation scores.
    """

    estimator: Any
    features: FeatureConfig = DEFAULT_FEATURES
    metadata: Mapping[str, Any] = field(default_factory=dict)

    @property
    def classes(self) -> tuple[str, ...]:
        return tuple(str(c) for c in self.estimator.classes_)

    def probabilities(self, features: FloatArray) -> FloatArray:
        """Class probabilities of ``(N, F)`` features, ``(N, C)``."""
        return np.asarray(self.estimator.predict_proba(np.atleast_2d(features)))

    def save(self, path: Path) -> Path:
        """Write ``path`` (``.joblib``) and its metadata as ``.json`` beside it; returns the
        JSON's path."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        meta = {**self.metadata, 'feature_version': FEATURE_VERSION,
                'feature_scale': self.features.scale, 'classes': list(self.classes),
                'scikit_learn': sklearn.__version__}
        joblib.dump({'estimator': self.estimator, 'metadata': meta}, path, compress=3)
        side = path.with_suffix('.json')
        side.write_text(json.dumps(meta, indent=2, sort_keys=True) + '\n')
        return side

    @classmethod
    def load(cls, path: Path) -> MaterialModel:
        """Read a model written by :meth:`save` (a pickle: load only files you trust, such as
        the shipped ones or your own).

        Raises:
            ModelError: When the file is missing or unreadable, of another feature version,
                or written by another scikit-learn version (retrain: one command, see the
                README).
        """
        try:
            doc = joblib.load(path)
            meta = dict(doc['metadata'])
            estimator = doc['estimator']
        except (OSError, KeyError, ValueError, TypeError, EOFError, ImportError,
                AttributeError) as exc:
            raise ModelError(f'cannot load classifier model {path}: {exc}') from exc
        if int(meta.get('feature_version', -1)) != FEATURE_VERSION:
            raise ModelError(f'{path}: feature version {meta.get("feature_version")}, this code '
                             f'reads {FEATURE_VERSION}; retrain it')
        if meta.get('scikit_learn') != sklearn.__version__:
            raise ModelError(f'{path}: written by scikit-learn {meta.get("scikit_learn")}, this '
                             f'is {sklearn.__version__}; retrain it')
        return cls(estimator, FeatureConfig(float(meta['feature_scale'])), meta)


class TextureClassifier:
    """:class:`MaterialClassifier` on :func:`extract_features` and a :class:`MaterialModel`.

    Args:
        model: The fitted model.
        min_confidence: Below this top probability the answer is ``'unknown'``.
    """

    def __init__(self, model: MaterialModel, min_confidence: float = 0.6) -> None:
        self.model = model
        self.min_confidence = require_range('min_confidence', min_confidence, 0.0, 1.0)

    @property
    def classes(self) -> tuple[str, ...]:
        return self.model.classes

    def classify_features(self, features: FloatArray) -> Classification:
        """Classify one precomputed feature vector."""
        if not np.all(np.isfinite(features)):
            return Classification(UNKNOWN, 0.0, UNKNOWN)
        p = self.model.probabilities(features)[0]
        k = int(np.argmax(p))
        best = self.model.classes[k]
        conf = float(p[k])
        return Classification(best if conf >= self.min_confidence else UNKNOWN, conf, best)

    def classify(self, image: UInt8Image, region: MaskRegion) -> Classification:
        return self.classify_features(extract_features(image, region, self.model.features))


def make_estimator(groups: Sequence[int] | None = None) -> Any:
    """The untrained estimator: standardised features -> RBF SVM, Platt-calibrated.

    ``groups`` (e.g. the source image of each sample) keep augmented copies of one piece in
    the same calibration fold, so the probabilities are those of unseen pieces.
    """
    from sklearn.calibration import CalibratedClassifierCV
    from sklearn.model_selection import GroupKFold
    from sklearn.pipeline import make_pipeline
    from sklearn.preprocessing import StandardScaler
    from sklearn.svm import SVC

    svm = make_pipeline(StandardScaler(), SVC(C=3.0, gamma='scale', random_state=0))
    cv: Any = 3
    if groups is not None:
        g = np.asarray(groups)
        cv = list(GroupKFold(n_splits=min(3, len(set(g.tolist())))).split(g, g, g))
    return CalibratedClassifierCV(svm, method='sigmoid', cv=cv, ensemble=False)


def train(features: FloatArray, labels: Sequence[str], *, groups: Sequence[int] | None = None,
          min_confidence: float = 0.6, feature_config: FeatureConfig = DEFAULT_FEATURES,
          metadata: Mapping[str, Any] | None = None) -> TextureClassifier:
    """Fit a classifier on precomputed features (see :func:`extract_features`).

    Raises:
        ModelError: With fewer than two classes or mismatched sizes.
    """
    x = np.asarray(features, dtype=np.float64)
    if x.ndim != 2 or len(x) != len(labels) or len(x) == 0:
        raise ModelError(f'features {x.shape} and {len(labels)} labels do not match')
    if len(set(labels)) < 2:
        raise ModelError(f'need at least two classes to train, got {sorted(set(labels))}')
    est = make_estimator(groups)
    est.fit(x, np.asarray(labels))
    return TextureClassifier(MaterialModel(est, feature_config, dict(metadata or {})),
                             min_confidence)


@dataclass(frozen=True)
class Evaluation:
    """Held-out scores: accuracy over all samples (an 'unknown' answer counts as wrong), the
    share answered 'unknown', and the confusion matrix (rows true, columns predicted best)."""

    accuracy: float
    unknown_share: float
    classes: tuple[str, ...]
    confusion: NDArray[np.int64]
    n: int


def evaluate(classifier: TextureClassifier, features: FloatArray,
             labels: Sequence[str]) -> Evaluation:
    """Score a classifier on held-out features."""
    classes = classifier.classes
    conf = np.zeros((len(classes), len(classes)), np.int64)
    correct = unknown = 0
    for x, lab in zip(np.atleast_2d(features), labels):
        out = classifier.classify_features(x)
        correct += out.label == lab
        unknown += out.label == UNKNOWN
        if lab in classes:
            conf[classes.index(lab), classes.index(out.best_label)] += 1
    n = len(labels)
    return Evaluation(accuracy=correct / n if n else 0.0, unknown_share=unknown / n if n else 0.0,
                      classes=classes, confusion=conf, n=n)


DATA_DIR = Path(__file__).resolve().parent / 'data'
SHIPPED_MODELS: Mapping[str, Path] = {
    'sim': DATA_DIR / 'material_classifier_sim.joblib',
    'cdw': DATA_DIR / 'material_classifier_cdw.joblib',
}
"""The models shipped with the package: ``sim`` is trained on raapwaste_sim's camera
(stone/wood/plastic), ``cdw`` on the real cdw_stacked images (concrete/brick/wood/rubber)."""
DEFAULT_MODEL_PATH = SHIPPED_MODELS['sim']
"""The model ``classifier.model_path: default`` loads: the sim's, as the default run is one."""


def load_classifier(path: str | Path, min_confidence: float = 0.6) -> TextureClassifier | None:
    """The classifier at ``path``: ``'default'`` is :data:`DEFAULT_MODEL_PATH`, a name of
    :data:`SHIPPED_MODELS` that model, ``'none'`` or ``''`` no classifier (None).

    Raises:
        ModelError: When the file is missing or unreadable.
    """
    name = str(path).strip()
    if name.lower() in ('', 'none'):
        return None
    if name.lower() == 'default':
        file = DEFAULT_MODEL_PATH
    else:
        file = SHIPPED_MODELS.get(name.lower(), Path(name))
    return TextureClassifier(MaterialModel.load(file), min_confidence)
