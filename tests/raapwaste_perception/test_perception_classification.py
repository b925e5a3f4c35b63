"""Material classifier on synthetic textured patches; model save/load; unknown threshold."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from raapwaste_perception.classification import (
    FEATURE_SIZE,
    UNKNOWN,
    SoftmaxModel,
    evaluate,
    extract_features,
    train,
)
from raapwaste_perception.errors import ModelError
from raapwaste_perception.segmentation import Instance
from raapwaste_perception.synthetic import MATERIALS, belt_image, texture


def _sample(material: str, rng: np.random.Generator):
    img = belt_image((120, 120), rng)
    h, w = int(rng.integers(40, 80)), int(rng.integers(40, 80))
    img[20:20 + h, 20:20 + w] = texture(material, (h, w), rng, rng.uniform(0, 3))
    inst = Instance(contour_px=np.array([[20, 20], [20 + w, 20], [20 + w, 20 + h]], np.int32),
                    bbox=(20, 20, w, h), mask=np.ones((h, w), bool), area_px=h * w,
                    touches_border=False)
    return img, inst


def _dataset(n: int, seed: int):
    rng = np.random.default_rng(seed)
    labels = [MATERIALS[k % 3] for k in range(n)]
    feats = np.array([extract_features(*_sample(m, rng)) for m in labels])
    return feats, labels


@pytest.fixture(scope='module')
def trained():
    x, y = _dataset(90, seed=1)
    return train(x, y, min_confidence=0.6)


def test_features_have_fixed_size_and_are_finite() -> None:
    x, _ = _dataset(3, seed=0)
    assert x.shape == (3, FEATURE_SIZE) and np.all(np.isfinite(x))


def test_held_out_accuracy_on_synthetic_patches(trained) -> None:
    x, y = _dataset(60, seed=2)  # a different seed: unseen patches
    ev = evaluate(trained, x, y)
    assert ev.n == 60
    assert ev.accuracy >= 0.95
    assert ev.confusion.sum() == 60


def test_low_confidence_answers_unknown(trained) -> None:
    x, _ = _dataset(3, seed=3)
    strict = train(*_dataset(30, seed=4), min_confidence=1.0)
    assert strict.classify_features(x[0]).label == UNKNOWN
    out = trained.classify_features(x[0])
    assert out.label == out.best_label != UNKNOWN


def test_nan_features_give_unknown(trained) -> None:
    out = trained.classify_features(np.full(FEATURE_SIZE, np.nan))
    assert out.label == UNKNOWN and out.confidence == 0.0


def test_save_and_load_round_trip(trained, tmp_path: Path) -> None:
    path = tmp_path / 'model.npz'
    trained.model.save(path)
    loaded = SoftmaxModel.load(path)
    x, _ = _dataset(6, seed=5)
    assert loaded.classes == trained.classes
    assert loaded.probabilities(x) == pytest.approx(trained.model.probabilities(x))
    assert path.stat().st_size < 1_000_000


def test_loading_a_missing_model_raises_model_error(tmp_path: Path) -> None:
    with pytest.raises(ModelError):
        SoftmaxModel.load(tmp_path / 'absent.npz')


def test_training_with_one_class_raises() -> None:
    with pytest.raises(ModelError, match='two classes'):
        train(np.zeros((3, FEATURE_SIZE)), ['wood'] * 3)
