"""Material classifier on synthetic textured patches; model save/load; unknown threshold;
colour constancy (the same patches under a colour cast and another brightness)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from raapwaste_perception.classification import (
    FEATURE_SIZE,
    UNKNOWN,
    MaterialModel,
    evaluate,
    extract_features,
    train,
)
from raapwaste_perception.colour import REFERENCE_BELT_BGR, belt_colour, normalise_to_belt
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


def _cast(img: np.ndarray, gains_bgr: tuple[float, float, float]) -> np.ndarray:
    """The frame under another light: each channel scaled (a colour cast and a brightness
    change together)."""
    return np.clip(img.astype(np.float64) * np.array(gains_bgr), 0, 255).astype(np.uint8)


def _normalised(img: np.ndarray, inst: Instance) -> np.ndarray:
    pieces = inst.full_mask(img.shape[:2])
    return normalise_to_belt(img, belt_colour(img, pieces))


def _dataset(n: int, seed: int, cast: tuple[float, float, float] = (1.0, 1.0, 1.0)):
    rng = np.random.default_rng(seed)
    labels = [MATERIALS[k % 3] for k in range(n)]
    feats = []
    for m in labels:
        img, inst = _sample(m, rng)
        img = _cast(img, cast)
        feats.append(extract_features(_normalised(img, inst), inst))
    return np.array(feats), labels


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


@pytest.mark.parametrize('cast', [(0.7, 0.9, 1.3), (1.3, 1.0, 0.75), (0.55, 0.55, 0.55),
                                  (1.4, 1.4, 1.4)])
def test_a_colour_cast_or_brightness_change_classifies_the_same(trained, cast) -> None:
    x, y = _dataset(30, seed=2)
    x_cast, _ = _dataset(30, seed=2, cast=cast)
    plain = [trained.classify_features(f).best_label for f in x]
    under_cast = [trained.classify_features(f).best_label for f in x_cast]
    assert sum(a == b for a, b in zip(plain, under_cast)) >= 29  # rounding at saturation
    assert evaluate(trained, x_cast, y).accuracy >= 0.9


def test_normalising_takes_the_belt_to_the_reference() -> None:
    rng = np.random.default_rng(0)
    img, inst = _sample('stone', rng)
    out = _normalised(_cast(img, (0.6, 1.2, 0.9)), inst)
    belt = belt_colour(out, inst.full_mask(img.shape[:2]))
    assert belt == pytest.approx(REFERENCE_BELT_BGR, abs=2.0)


def test_save_and_load_round_trip(trained, tmp_path: Path) -> None:
    path = tmp_path / 'model.joblib'
    side = trained.model.save(path)
    loaded = MaterialModel.load(path)
    x, _ = _dataset(6, seed=5)
    assert loaded.classes == trained.classes
    assert loaded.probabilities(x) == pytest.approx(trained.model.probabilities(x))
    assert path.stat().st_size < 1_000_000
    assert side.suffix == '.json' and 'scikit_learn' in side.read_text()


def test_loading_a_missing_model_raises_model_error(tmp_path: Path) -> None:
    with pytest.raises(ModelError):
        MaterialModel.load(tmp_path / 'absent.joblib')


def test_loading_a_model_of_another_feature_version_raises(trained, tmp_path: Path) -> None:
    import joblib

    path = tmp_path / 'old.joblib'
    trained.model.save(path)
    doc = joblib.load(path)
    doc['metadata']['feature_version'] = 1
    joblib.dump(doc, path)
    with pytest.raises(ModelError, match='feature version'):
        MaterialModel.load(path)


def test_training_with_one_class_raises() -> None:
    with pytest.raises(ModelError, match='two classes'):
        train(np.zeros((3, FEATURE_SIZE)), ['wood'] * 3)
