"""One call per frame: image + stamp -> segment -> project -> track -> classify -> detections.

Classification runs only on objects reported this frame (each physical object once), which
keeps the per-frame cost at segmentation plus a few feature vectors. It sees the frame
normalised against the belt (:mod:`raapwaste_perception.colour`): the belt's colour is the
median of the pixels outside this frame's objects, so a change of light or white balance does
not move the classes. The classifier's labels map onto the cell's sorting classes through
``label_map`` (configuration: ``classifier.label_map``).
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from raapwaste_perception.classification import MaterialClassifier
from raapwaste_perception.colour import belt_colour, normalise_to_belt
from raapwaste_perception.materials import DEFAULT_LABEL_MAP, material_from_label
from raapwaste_perception.projection import BeltProjector
from raapwaste_perception.segmentation import DropReason, Instance, Segmenter
from raapwaste_perception.tracking import BeltTracker, FrameIssue, Observation
from raapwaste_robots.materials import Material

FloatArray = NDArray[np.float64]

_TOP_PERCENTILE = 90.0
"""Percentile of a piece's point heights taken as its top."""
_MIN_DEPTH_PIXELS = 10
"""Fewer valid depth pixels under a mask give no height."""


@dataclass(frozen=True)
class Detection:
    """One physical object, reported once, in the conveyor frame at ``stamp_s``.

    Attributes:
        object_id: Stable track id.
        material: Sorting class (``UNKNOWN`` below the classifier's confidence threshold).
        label: The classifier's own label ('unknown' likewise).
        confidence: The classifier's top probability.
        contour_m: ``(N, 2)`` outline ``(x, y)`` on the belt, read-only.
        centroid_m: Mask centroid ``(x, y)``.
        stamp_s: Time of the frame the object was seen in.
        velocity_mps: ``(vx, vy)`` of the object: the belt's, ``(v, 0)``.
        height_m: The piece's top above the belt, from a depth image registered to the colour
            one (0: unknown, as from a colour camera alone).
    """

    object_id: int
    material: Material
    label: str
    confidence: float
    contour_m: FloatArray
    centroid_m: tuple[float, float]
    stamp_s: float
    velocity_mps: tuple[float, float]
    height_m: float = 0.0


@dataclass(frozen=True)
class FrameResult:
    """Detections first reported in this frame, and what was dropped on the way."""

    detections: tuple[Detection, ...]
    n_instances: int
    track_ids: tuple[int, ...]
    dropped: Counter[DropReason] = field(default_factory=Counter)
    issues: Counter[FrameIssue] = field(default_factory=Counter)


class PerceptionPipeline:
    """Strings the parts together; each is injected, so any can be swapped or faked.

    Args:
        segmenter: Image -> instances.
        classifier: Image + instance -> label; None labels everything 'unknown'.
        projector: Pixels -> conveyor frame.
        tracker: Belt tracker (its config holds the belt speed).
        plane_z_m: Height of the plane the outlines are projected onto.
        label_map: Classifier label -> sorting class.
    """

    def __init__(self, segmenter: Segmenter, classifier: MaterialClassifier | None,
                 projector: BeltProjector, tracker: BeltTracker[Instance],
                 plane_z_m: float = 0.0,
                 label_map: Mapping[str, Material] = DEFAULT_LABEL_MAP) -> None:
        self.segmenter = segmenter
        self.classifier = classifier
        self.projector = projector
        self.tracker = tracker
        self.plane_z_m = plane_z_m
        self.label_map = label_map

    def process(self, image: NDArray[np.uint8], stamp_s: float,
                depth_m: NDArray[np.float32] | None = None) -> FrameResult:
        """Run one frame; never raises on a bad image or stamp (see the counters).
        ``depth_m``: the depth image of the same instant, registered to ``image`` (distance
        along the optical axis, m; NaN or 0 where unknown), for the pieces' heights."""
        seg = self.segmenter.segment(image)
        obs: list[Observation[Instance]] = []
        for inst in seg.instances:
            c = self.projector.pixels_to_belt(np.array(inst.centroid_px), self.plane_z_m)
            obs.append(Observation((float(c[0]), float(c[1])), not inst.touches_border, inst))
        upd = self.tracker.update(obs, stamp_s)
        v = self.tracker.config.speed_mps
        dets: list[Detection] = []
        normalised = None
        if upd.reports and self.classifier is not None:
            normalised = self.normalised(image, seg.instances)
        for rep in upd.reports:
            inst = rep.observation.payload
            contour = self.projector.pixels_to_belt(inst.contour_px.astype(np.float64),
                                                    self.plane_z_m)
            contour.setflags(write=False)
            if self.classifier is not None and normalised is not None:
                cls = self.classifier.classify(normalised, inst)
                label, conf = cls.label, cls.confidence
            else:
                label, conf = 'unknown', 0.0
            dets.append(Detection(
                object_id=rep.track_id, material=material_from_label(label, self.label_map),
                label=label, confidence=conf, contour_m=contour,
                centroid_m=rep.observation.centroid_m, stamp_s=float(stamp_s),
                velocity_mps=(v, 0.0), height_m=self.height_m(inst, depth_m)))
        return FrameResult(tuple(dets), len(seg.instances), upd.ids, seg.dropped, upd.issues)

    def height_m(self, inst: Instance, depth_m: NDArray[np.float32] | None) -> float:
        """The piece's top above the belt plane (z = 0) from the depth under its mask: a high
        percentile of its points' heights, which a few pixels of edge or of a neighbour do
        not move; 0 without a depth image of the frame's size or with too few valid pixels."""
        k = self.projector.intrinsics
        if depth_m is None or depth_m.shape != (k.height_px, k.width_px):
            return 0.0
        u0, v0 = inst.bbox[:2]
        rows, cols = np.nonzero(inst.mask)
        depth = depth_m[rows + v0, cols + u0]
        ok = np.isfinite(depth) & (depth > 0)
        if int(ok.sum()) < _MIN_DEPTH_PIXELS:
            return 0.0
        uv = np.column_stack([cols[ok] + u0, rows[ok] + v0]).astype(np.float64)
        z = self.projector.pixels_to_heights(uv, depth[ok])
        return max(float(np.percentile(z, _TOP_PERCENTILE)), 0.0)

    @staticmethod
    def normalised(image: NDArray[np.uint8],
                   instances: Sequence[Instance]) -> NDArray[np.uint8]:
        """``image`` normalised against the belt: the pixels outside the instances' boxes."""
        pieces = np.zeros(image.shape[:2], bool)
        for inst in instances:
            u, v, w, h = inst.bbox
            pieces[v:v + h, u:u + w] = True
        return normalise_to_belt(image, belt_colour(image, pieces))
