"""Material classification of segmented objects from colour and texture.

:func:`extract_features` turns an object's pixels into a fixed, material-agnostic vector:
hue histogram weighted by saturation, saturation and value histograms, CIE Lab means and
spreads, and texture measures of the lightness channel (gradient energy, Laplacian energy,
Laws' texture energies, grain coherence of the structure tensor). :class:`SoftmaxClassifier`
is a multinomial logistic regression on the standardised features, fitted with L-BFGS (scipy);
its top probability is the confidence, and below ``min_confidence`` the answer is 'unknown'.
The labels are whatever the training data says (stone/wood/plastic in the cell, concrete/brick/
wood/rubber on the real dataset).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

import cv2
import numpy as np
from numpy.typing import NDArray
from scipy.optimize import minimize

from raapwaste_perception.errors import ModelError, require_range

UInt8Image = NDArray[np.uint8]
FloatArray = NDArray[np.float64]

UNKNOWN = 'unknown'
FEATURE_VERSION = 1
_HUE_BINS, _SAT_BINS, _VAL_BINS = 12, 4, 4
_LAWS = {'L5': [1, 4, 6, 4, 1], 'E5': [-1, -2, 0, 2, 1], 'S5': [-1, 0, 2, 0, -1],
         'R5': [1, -4, 6, -4, 1]}
_LAWS_PAIRS = (('L5', 'E5'), ('E5', 'L5'), ('E5', 'E5'), ('S5', 'S5'), ('R5', 'R5'))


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
    """Image + object region -> material label and confidence."""

    @property
    def classes(self) -> tuple[str, ...]: ...

    def classify(self, image: UInt8Image, region: MaskRegion) -> Classification: ...


FEATURE_SIZE = _HUE_BINS + _SAT_BINS + _VAL_BINS + 6 + 4 + len(_LAWS_PAIRS) + 1


def extract_features(image: UInt8Image, region: MaskRegion) -> FloatArray:
    """Colour/texture feature vector of one object (length :data:`FEATURE_SIZE`).

    The mask is eroded by two pixels first so the belt seen at the outline does not leak into
    the texture; a mask too thin for that keeps its pixels. Returns zeros for an empty mask.
    """
    u0, v0, w, h = region.bbox
    pad = 3  # the texture filters need a margin around the crop
    img_h, img_w = image.shape[:2]
    a0, b0 = max(u0 - pad, 0), max(v0 - pad, 0)
    a1, b1 = min(u0 + w + pad, img_w), min(v0 + h + pad, img_h)
    crop = image[b0:b1, a0:a1]
    mask = np.zeros(crop.shape[:2], np.uint8)
    mask[v0 - b0:v0 - b0 + h, u0 - a0:u0 - a0 + w] = region.mask
    inner = cv2.erode(mask, np.ones((5, 5), np.uint8))
    if inner.sum() >= 20:
        mask = inner
    sel = mask.astype(bool)
    if not sel.any() or crop.size == 0:
        return np.zeros(FEATURE_SIZE)
    hsv = cv2.cvtColor(crop, cv2.COLOR_BGR2HSV)[sel].astype(np.float64)
    lab = cv2.cvtColor(crop, cv2.COLOR_BGR2LAB)[sel].astype(np.float64)
    sat = hsv[:, 1] / 255.0
    hue_hist = np.histogram(hsv[:, 0], bins=_HUE_BINS, range=(0, 180), weights=sat)[0]
    hue_hist = hue_hist / max(len(sat), 1)  # so grey objects keep a small hue mass
    sat_hist = np.histogram(hsv[:, 1], bins=_SAT_BINS, range=(0, 256))[0] / len(sat)
    val_hist = np.histogram(hsv[:, 2], bins=_VAL_BINS, range=(0, 256))[0] / len(sat)
    lab_stats = np.concatenate([lab.mean(axis=0) / 255.0, lab.std(axis=0) / 64.0])
    light = cv2.cvtColor(crop, cv2.COLOR_BGR2GRAY).astype(np.float32) / 255.0
    gx = cv2.Sobel(light, cv2.CV_32F, 1, 0, ksize=3)
    gy = cv2.Sobel(light, cv2.CV_32F, 0, 1, ksize=3)
    lap = cv2.Laplacian(light, cv2.CV_32F, ksize=3)
    mag = np.sqrt(gx[sel] ** 2 + gy[sel] ** 2)
    local_mean = cv2.blur(light, (7, 7))
    local_sd = np.sqrt(np.maximum(cv2.blur(light * light, (7, 7)) - local_mean ** 2, 0))
    tex = [mag.mean(), mag.std(), np.abs(lap[sel]).mean(), local_sd[sel].mean()]
    centred = light - local_mean  # Laws' energies are taken on the locally de-meaned image
    laws = []
    for a, b in _LAWS_PAIRS:
        resp = cv2.sepFilter2D(centred, cv2.CV_32F, np.float32(_LAWS[b]), np.float32(_LAWS[a]))
        laws.append(float(np.abs(resp[sel]).mean()))
    jxx, jyy, jxy = float((gx[sel] ** 2).mean()), float((gy[sel] ** 2).mean()), float(
        (gx[sel] * gy[sel]).mean())
    # coherence of the mean structure tensor: 1 for a single grain direction, 0 for isotropic
    coherence = np.hypot(jxx - jyy, 2 * jxy) / max(jxx + jyy, 1e-12)
    return np.concatenate([hue_hist, sat_hist, val_hist, lab_stats, tex, np.sqrt(laws),
                           [coherence]]).astype(np.float64)


@dataclass(frozen=True)
class SoftmaxModel:
    """Parameters of a fitted multinomial logistic regression."""

    classes: tuple[str, ...]
    mean: FloatArray
    scale: FloatArray
    weights: FloatArray  # (n_features, n_classes)
    bias: FloatArray     # (n_classes,)

    def probabilities(self, features: FloatArray) -> FloatArray:
        """Class probabilities of ``(N, F)`` features, ``(N, C)``."""
        z = ((np.atleast_2d(features) - self.mean) / self.scale) @ self.weights + self.bias
        z -= z.max(axis=1, keepdims=True)
        e = np.exp(z)
        return e / e.sum(axis=1, keepdims=True)

    def save(self, path: Path) -> None:
        """Write the model as a small ``.npz`` file."""
        np.savez(path, classes=np.array(self.classes), mean=self.mean, scale=self.scale,
                 weights=self.weights, bias=self.bias, version=FEATURE_VERSION)

    @classmethod
    def load(cls, path: Path) -> SoftmaxModel:
        """Read a model written by :meth:`save`.

        Raises:
            ModelError: When the file is missing, unreadable or of another feature version.
        """
        try:
            with np.load(path, allow_pickle=False) as d:
                if int(d['version']) != FEATURE_VERSION:
                    raise ModelError(f'{path}: feature version {int(d["version"])}, '
                                     f'this code reads {FEATURE_VERSION}')
                return cls(classes=tuple(str(c) for c in d['classes']), mean=d['mean'],
                           scale=d['scale'], weights=d['weights'], bias=d['bias'])
        except (OSError, KeyError, ValueError) as exc:
            raise ModelError(f'cannot load classifier model {path}: {exc}') from exc


def fit_softmax(features: FloatArray, labels: Sequence[str], l2: float = 1e-2) -> SoftmaxModel:
    """Fit a multinomial logistic regression with L2 penalty ``l2`` on the weights.

    Raises:
        ModelError: With fewer than two classes or mismatched sizes.
    """
    x = np.asarray(features, dtype=np.float64)
    if x.ndim != 2 or len(x) != len(labels) or len(x) == 0:
        raise ModelError(f'features {x.shape} and {len(labels)} labels do not match')
    classes = tuple(sorted(set(labels)))
    if len(classes) < 2:
        raise ModelError(f'need at least two classes to train, got {classes}')
    require_range('l2', l2, 0.0, 1e6)
    mean = x.mean(axis=0)
    scale = x.std(axis=0)
    scale[scale < 1e-9] = 1.0
    xs = (x - mean) / scale
    n, f = xs.shape
    c = len(classes)
    y = np.zeros((n, c))
    y[np.arange(n), [classes.index(lab) for lab in labels]] = 1.0

    def loss(theta: FloatArray) -> tuple[float, FloatArray]:
        w, b = theta[:f * c].reshape(f, c), theta[f * c:]
        z = xs @ w + b
        z -= z.max(axis=1, keepdims=True)
        log_p = z - np.log(np.exp(z).sum(axis=1, keepdims=True))
        p = np.exp(log_p)
        value = -float((y * log_p).sum()) / n + 0.5 * l2 * float((w * w).sum())
        g = (p - y) / n
        grad = np.concatenate([(xs.T @ g + l2 * w).ravel(), g.sum(axis=0)])
        return value, grad

    res = minimize(loss, np.zeros(f * c + c), jac=True, method='L-BFGS-B',
                   options={'maxiter': 500})
    w, b = res.x[:f * c].reshape(f, c), res.x[f * c:]
    return SoftmaxModel(classes=classes, mean=mean, scale=scale, weights=w, bias=b)


class SoftmaxClassifier:
    """:class:`MaterialClassifier` on :func:`extract_features` and a :class:`SoftmaxModel`.

    Args:
        model: The fitted model.
        min_confidence: Below this top probability the answer is ``'unknown'``.
    """

    def __init__(self, model: SoftmaxModel, min_confidence: float = 0.6) -> None:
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
        return self.classify_features(extract_features(image, region))


@dataclass(frozen=True)
class Evaluation:
    """Held-out scores: accuracy over all samples (an 'unknown' answer counts as wrong), the
    share answered 'unknown', and the confusion matrix (rows true, columns predicted best)."""

    accuracy: float
    unknown_share: float
    classes: tuple[str, ...]
    confusion: NDArray[np.int64]
    n: int


def train(features: FloatArray, labels: Sequence[str], *, min_confidence: float = 0.6,
          l2: float = 1e-2) -> SoftmaxClassifier:
    """Fit a classifier on precomputed features (see :func:`extract_features`)."""
    return SoftmaxClassifier(fit_softmax(features, labels, l2=l2), min_confidence)


def evaluate(classifier: SoftmaxClassifier, features: FloatArray,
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


DEFAULT_MODEL_PATH = Path(__file__).resolve().parent / 'data' / 'material_classifier.npz'
"""The shipped model (trained on the simulator's images by ``train_classifier``)."""


def load_classifier(path: str | Path, min_confidence: float = 0.6) -> SoftmaxClassifier | None:
    """The classifier at ``path``; ``'default'`` is :data:`DEFAULT_MODEL_PATH`, ``'none'`` or
    ``''`` is no classifier (None).

    Raises:
        ModelError: When the file is missing or unreadable.
    """
    name = str(path).strip()
    if name.lower() in ('', 'none'):
        return None
    file = DEFAULT_MODEL_PATH if name.lower() == 'default' else Path(name)
    return SoftmaxClassifier(SoftmaxModel.load(file), min_confidence)
