"""Instance segmentation of objects on a dark, uniform belt with classical OpenCV.

Steps of :class:`BeltSegmenter`: downscale to the working resolution (``work_scale``) ->
colour constancy (each channel scaled so the belt's median colour becomes a fixed reference,
:mod:`raapwaste_perception.colour`) -> three cues, each against the belt, OR-ed:

- colour: per-pixel colour difference to a background model of the belt
  (:class:`BeltBackground`: learned from belt-only frames, or a running median over recent
  frames, or followed frame by frame (``belt_step``), or, with none, the frame's own median
  colour since the belt covers most of the view), for bright and coloured pieces;
- darkness: a one-sided, smoothed grey-level drop below the belt, for dark pieces;
- texture: local contrast (standard deviation of grey in a small window over the local
  mean grey, smoothed) as a multiple of the belt's own (its median over the frame), for dark
  pieces on a dark belt whose mean grey is the belt's but whose surface is rougher or
  carries edges (rubber); relative to the local grey, so the dimmer edges of the view hold
  the same threshold, and only where the frame is not lighter than the belt;

the colour cue is opened (speckle) and closed (gaps) on its own, the dark and texture cues
together and wider (rubber's texture is patchy, its outline is not) -> hole filling ->
connected components ->
separation of touching and stacked pieces (distance transform -> one marker per core that
stands ``split_ratio`` times above the neck joining it to another, h-maxima of the log
distance -> watershed of the negated distance) -> contours, scaled back to the frame.
Components that are too small, degenerate or too large are dropped and
counted by reason. Sizes in :class:`SegmenterConfig` are pixels of the working image.

Any learned segmenter can stand in for it by implementing :class:`Segmenter`.
"""

from __future__ import annotations

from collections import Counter, deque
from collections.abc import Iterable
from dataclasses import dataclass, field
from enum import Enum
from typing import Protocol

import cv2
import numpy as np
from numpy.typing import NDArray
from skimage.segmentation import watershed

from raapwaste_perception.colour import belt_colour, normalise_to_belt
from raapwaste_perception.errors import PerceptionConfigError, require_range

UInt8Image = NDArray[np.uint8]


class DropReason(Enum):
    """Why a candidate region was not reported as an instance."""

    TOO_SMALL = 'too_small'
    """Area below ``min_area_px`` (noise, dust, a sliver left by the watershed)."""
    TOO_LARGE = 'too_large'
    """Area above ``max_area_px`` (a lighting change or a camera bump, not an object)."""
    DEGENERATE = 'degenerate'
    """The contour has fewer than three points or no area."""
    BAD_IMAGE = 'bad_image'
    """The frame is empty or not an 8-bit colour image of the background's size."""


@dataclass(frozen=True)
class Instance:
    """One segmented object in pixel coordinates.

    Attributes:
        contour_px: ``(N, 2)`` int32 outer contour, (u, v) = (column, row).
        bbox: ``(u0, v0, width, height)`` of the mask.
        mask: Boolean mask cropped to ``bbox``.
        area_px: Number of mask pixels.
        touches_border: The mask reaches the outermost ``border_margin_px`` of the image, so
            the object may be only partly in view.
    """

    contour_px: NDArray[np.int32]
    bbox: tuple[int, int, int, int]
    mask: NDArray[np.bool_]
    area_px: int
    touches_border: bool

    @property
    def centroid_px(self) -> tuple[float, float]:
        """Mask centroid (u, v)."""
        rows, cols = np.nonzero(self.mask)
        return float(cols.mean() + self.bbox[0]), float(rows.mean() + self.bbox[1])

    def full_mask(self, shape: tuple[int, int]) -> NDArray[np.bool_]:
        """The mask pasted into an image of ``shape`` (rows, cols)."""
        out = np.zeros(shape, dtype=bool)
        u, v, w, h = self.bbox
        out[v:v + h, u:u + w] = self.mask
        return out


@dataclass(frozen=True)
class SegmentationResult:
    """Instances of one frame and the regions dropped, counted by reason."""

    instances: tuple[Instance, ...]
    dropped: Counter[DropReason] = field(default_factory=Counter)


class Segmenter(Protocol):
    """Image -> instance masks and contours. ``image`` is 8-bit BGR, (H, W, 3)."""

    def segment(self, image: UInt8Image) -> SegmentationResult: ...


@dataclass(frozen=True)
class SegmenterConfig:
    """Parameters of :class:`BeltSegmenter` (pixels of the working image unless said otherwise).

    Attributes:
        work_scale: The frame is resized by this factor before segmenting (1 = as is); masks
            and contours are scaled back to the frame.
        normalise: Scale each channel so the belt's median colour becomes
            :data:`raapwaste_perception.colour.REFERENCE_BELT_BGR` first, so that the
            thresholds below hold under another light or white balance.
        diff_threshold: Colour distance to the belt (max over B, G, R) that counts as object.
        dark_threshold: Grey level by which a pixel darker than the belt counts as object
            (0 = off); lower than ``diff_threshold`` to find dark rubber on a dark belt.
        dark_blur_px: Box-blur size for the dark test (odd).
        dark_open_px: Opening of the dark mask; removes shadow rims thinner than this.
        texture_threshold: Local contrast (grey standard deviation over mean grey), as a
            multiple of the belt's median, that counts as object (0 = off).
        texture_window_px: Window of the local standard deviation (odd).
        texture_blur_px: Box blur of the local contrast before thresholding (odd): texture is
            a property of an area, not of a pixel.
        texture_max_rise: Grey levels above the belt's, over the texture's own window,
            beyond which texture does not count: the cue is for dark pieces, and neither a
            lighter, scuffed patch of belt nor the edge of a bright piece is one.
        dark_close_px: Closing of the dark-piece mask (dark and texture cues): a rubber
            piece's texture is patchy, its outline is not.
        blur_px: Box-blur size before differencing (odd; 1 = none); evens out belt texture.
        open_px: Structuring-element size of the opening that removes speckle.
        close_px: Size of the closing that bridges gaps inside an object.
        min_area_px: Smallest region kept.
        max_area_fraction: Largest region kept, as a share of the image.
        belt_step: Without a given belt model, follow the belt with a running median of the
            frames seen, moved by at most this many grey levels a frame
            (:meth:`BeltBackground.follow`; 0 = none: each frame's own median colour).
        split_touching: Separate touching objects with distance transform + watershed.
        split_ratio: A maximum of the distance transform (a piece's half-width) seeds its own
            piece when it is at least this many times the saddle (the neck's half-width;
            both plus one pixel) that joins it to a higher one.
        min_peak_px: ... and at least this many pixels from the background (the half-width of
            the smallest piece that is split off).
        border_margin_px: Width of the image frame in which a mask counts as touching the border.
        approx_epsilon_px: Polygon simplification tolerance of the output contour, pixels of
            the frame (0 = none).
    """

    work_scale: float = 1.0
    normalise: bool = True
    diff_threshold: float = 40.0
    blur_px: int = 5
    open_px: int = 5
    close_px: int = 7
    min_area_px: int = 150
    max_area_fraction: float = 0.5
    dark_threshold: float = 0.0
    dark_blur_px: int = 11
    dark_open_px: int = 21
    texture_threshold: float = 0.0
    texture_window_px: int = 5
    texture_blur_px: int = 9
    texture_max_rise: float = 3.0
    dark_close_px: int = 7
    belt_step: int = 0
    split_touching: bool = True
    split_ratio: float = 1.3
    min_peak_px: float = 6.0
    border_margin_px: int = 2
    approx_epsilon_px: float = 1.0

    def __post_init__(self) -> None:
        require_range('work_scale', self.work_scale, 0.05, 1.0)
        require_range('diff_threshold', self.diff_threshold, 1.0, 255.0)
        require_range('dark_threshold', self.dark_threshold, 0.0, 255.0)
        require_range('texture_threshold', self.texture_threshold, 0.0, 100.0)
        require_range('texture_max_rise', self.texture_max_rise, 0.0, 255.0)
        for name in ('blur_px', 'open_px', 'close_px', 'dark_blur_px', 'dark_open_px',
                     'dark_close_px', 'texture_window_px', 'texture_blur_px'):
            require_range(name, getattr(self, name), 1, 101)
        require_range('belt_step', self.belt_step, 0, 255)
        require_range('min_area_px', self.min_area_px, 1, 10**8)
        require_range('max_area_fraction', self.max_area_fraction, 1e-6, 1.0)
        require_range('split_ratio', self.split_ratio, 1.01, 100.0)
        require_range('min_peak_px', self.min_peak_px, 0.0, 1e4)
        require_range('border_margin_px', self.border_margin_px, 0, 1000)
        require_range('approx_epsilon_px', self.approx_epsilon_px, 0.0, 100.0)


def _reconstruct(marker: NDArray[np.float32], mask: NDArray[np.float32]) -> NDArray[np.float32]:
    """Morphological reconstruction by dilation of ``marker`` under ``mask``: repeated 3x3
    dilation until stable (on a distance map, about as many passes as the largest half-width,
    each a fraction of a millisecond in OpenCV)."""
    kernel = np.ones((3, 3), np.uint8)
    rec = cv2.min(marker, mask)
    # dilations past the fixed point change nothing, so stability is checked only every few
    # passes: the comparison cost as much as the dilation
    for _ in range(0, 4 * max(mask.shape), _PASSES_PER_CHECK):
        nxt = rec
        for _ in range(_PASSES_PER_CHECK):
            nxt = cv2.min(cv2.dilate(nxt, kernel), mask)
        if np.array_equal(nxt, rec):
            break
        rec = nxt
    return rec


_PASSES_PER_CHECK = 4


def h_maxima(image: NDArray[np.floating], h: float) -> NDArray[np.bool_]:
    """The h-maxima of ``image``: one connected marker per regional maximum whose dynamic
    (height above the saddle to a higher maximum) is at least ``h``.

    The regional maxima of the reconstruction of ``image - h`` under ``image``, themselves
    found as the reconstruction's tops by a second, infinitesimal reconstruction (skimage's
    ``h_maxima`` sorts every pixel and took ~100x longer on the same crops).
    """
    f = np.asarray(image, dtype=np.float32)
    rec = _reconstruct(f - np.float32(h), f)
    eps = np.float32(1e-3)
    return (rec - _reconstruct(rec - eps, rec)) > eps / 2


class BeltBackground:
    """Per-pixel colour model of the empty belt.

    Either learned once from belt-only frames (:meth:`learn`) or kept as the median of the
    last ``history`` frames (:meth:`update`): on a moving belt each pixel shows belt most of the
    time, so the median is belt even while objects pass.

    Args:
        history: Frames kept for the running median.
    """

    def __init__(self, history: int = 15) -> None:
        require_range('history', history, 1, 1000)
        self._frames: deque[UInt8Image] = deque(maxlen=int(history))
        self._model: UInt8Image | None = None

    @property
    def model(self) -> UInt8Image | None:
        """The current belt image, or None before any frame was seen."""
        return self._model

    def learn(self, frames: Iterable[UInt8Image]) -> None:
        """Set the model to the per-pixel median of ``frames`` (belt-only or mostly belt)."""
        stack = [np.asarray(f, dtype=np.uint8) for f in frames]
        if not stack:
            raise PerceptionConfigError('learn() needs at least one frame')
        self._frames.clear()
        self._frames.extend(stack[-self._frames.maxlen:] if self._frames.maxlen else stack)
        self._model = np.median(np.stack(stack), axis=0).astype(np.uint8)

    def update(self, frame: UInt8Image) -> None:
        """Add a frame to the running median and recompute the model."""
        self._frames.append(np.asarray(frame, dtype=np.uint8))
        self._model = np.median(np.stack(self._frames), axis=0).astype(np.uint8)

    def follow(self, frame: UInt8Image, step: int) -> None:
        """Move the model towards ``frame`` by at most ``step`` grey levels per pixel and
        channel: a running median that keeps no frames and costs a few array operations
        (the approximate median of McFarlane and Schofield, 1995). A piece passes a pixel in
        a few frames and pulls the model by a few levels; the belt, there most of the time,
        holds it. The first frame sets the model to its own median colour everywhere."""
        f = np.asarray(frame, dtype=np.uint8)
        if self._model is None or self._model.shape != f.shape:
            colour = np.median(f[::8, ::8].reshape(-1, 3), axis=0)
            self._model = np.empty_like(f)
            self._model[...] = colour.astype(np.uint8)
            return
        limit = (float(step),) * 4  # a bare number would limit the first channel only
        up = cv2.min(cv2.subtract(f, self._model), limit)
        down = cv2.min(cv2.subtract(self._model, f), limit)
        self._model = cv2.subtract(cv2.add(self._model, up), down)


_MIN_GREY = 4.0
"""Grey level below which local contrast is not divided by the local grey: it is noise."""
_MIN_CONTRAST = 0.5 / 64.0
"""Least belt contrast: half a grey level on the normalised belt's grey of 64."""


def _without_lighter_regions(mask: NDArray[np.uint8], grey: NDArray[np.uint8],
                             belt_grey: NDArray[np.uint8], max_rise: float) -> NDArray[np.uint8]:
    """``mask`` without its regions whose mean ``grey`` lies more than ``max_rise`` above
    ``belt_grey``: a dark piece is darker than the belt on the whole, even where its own
    grain is lighter, and a sliver along a lighter patch of belt is not."""
    n, labels = cv2.connectedComponents(mask, connectivity=8)
    if n <= 1:
        return mask
    inside = labels > 0
    rise = grey[inside].astype(np.float64) - belt_grey[inside]
    sums = np.bincount(labels[inside], weights=rise, minlength=n)
    keep = sums / np.maximum(np.bincount(labels[inside], minlength=n), 1) <= max_rise
    keep[0] = False
    return keep[labels].astype(np.uint8) * 255


@dataclass(frozen=True)
class _WorkingBelt:
    """The belt at the working resolution, prepared once per frame size and belt model: the
    ROI (0/255), the normalised model blurred for the colour cue, and its grey blurred for
    the dark cue (both None without a model)."""

    roi: NDArray[np.uint8] | None
    blurred: UInt8Image | None = None
    dark_grey: NDArray[np.uint8] | None = None


def _kernel(size: int) -> NDArray[np.uint8]:
    return cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (int(size), int(size)))


_LARGE_DISC_PX = 13
"""Discs at least this wide are applied as two half discs (see :func:`_disc_morphology`)."""


def _disc_morphology(mask: NDArray[np.uint8], op: int, size: int) -> NDArray[np.uint8]:
    """Opening or closing of ``mask`` by a disc ``size`` px across. A wide disc is the
    Minkowski sum of two half discs, and OpenCV's cost grows with the kernel's area: a
    21 px disc as two 11 px ones takes about half the time."""
    if size < _LARGE_DISC_PX:
        return cv2.morphologyEx(mask, op, _kernel(size))
    radius = (int(size) - 1) // 2
    halves = (_kernel(2 * (radius // 2) + 1), _kernel(2 * (radius - radius // 2) + 1))
    first, second = (cv2.erode, cv2.dilate) if op == cv2.MORPH_OPEN else (cv2.dilate,
                                                                           cv2.erode)
    for morph in (first, second):
        for k in halves:
            mask = morph(mask, k)
    return mask


class BeltSegmenter:
    """The OpenCV :class:`Segmenter` for a dark, uniform belt.

    Args:
        config: Thresholds and sizes.
        background: Belt model; None follows the belt over the frames (``belt_step``) or,
            with that off, takes each frame's median colour as the belt.
        roi: Boolean ``(H, W)`` mask of the pixels that show the belt (see
            :func:`raapwaste_perception.projection.belt_roi`); pixels outside it (the floor
            beside the belt, the frame) are never foreground. None = the whole image.
    """

    def __init__(self, config: SegmenterConfig | None = None,
                 background: BeltBackground | None = None,
                 roi: NDArray[np.bool_] | None = None) -> None:
        self.config = config or SegmenterConfig()
        self.background = background
        # without a given model, the belt is followed at the working resolution, where it
        # costs least
        self._following = (BeltBackground() if background is None and self.config.belt_step > 0
                           else None)
        self.roi = None if roi is None else np.asarray(roi, dtype=bool)
        self._roi_u8 = None if self.roi is None else self.roi.astype(np.uint8) * 255
        # The belt model and the ROI at the working resolution, normalised: they change only
        # with the frame size or when the background learns, not with every frame.
        self._prepared: tuple[tuple[int, ...], object, _WorkingBelt] | None = None

    def _working(self, image: UInt8Image) -> tuple[UInt8Image, _WorkingBelt]:
        """The frame at the working resolution, normalised, and the belt prepared for it."""
        cfg = self.config
        shape = image.shape
        if cfg.work_scale < 1.0:
            image = cv2.resize(image, self._working_size(image.shape),
                               interpolation=cv2.INTER_AREA)
        if self._following is not None:
            self._following.follow(image, cfg.belt_step)
        belt = self._working_belt(shape)
        if cfg.normalise:
            image = normalise_to_belt(image, belt_colour(image, None if belt.roi is None
                                                         else belt.roi == 0))
        return image, belt

    def _working_size(self, shape: tuple[int, ...]) -> tuple[int, int]:
        scale = self.config.work_scale
        return max(1, round(shape[1] * scale)), max(1, round(shape[0] * scale))

    def _working_belt(self, shape: tuple[int, ...]) -> _WorkingBelt:
        """The belt for frames of ``shape``: the given model, or the followed one (kept at the
        working resolution), or none."""
        given = self.background is not None
        source = (self.background.model if self.background is not None
                  else None if self._following is None else self._following.model)
        cached = self._prepared
        if cached is not None and cached[0] == shape and cached[1] is source:
            return cached[2]
        cfg = self.config
        model, roi = source, self._roi_u8
        if cfg.work_scale < 1.0:
            size = self._working_size(shape)
            if model is not None and given:
                model = cv2.resize(model, size, interpolation=cv2.INTER_AREA)
            if roi is not None:
                roi = cv2.resize(roi, size, interpolation=cv2.INTER_NEAREST)
        belt = _WorkingBelt(roi=roi)
        if model is not None:
            if cfg.normalise:
                model = normalise_to_belt(model, belt_colour(model, None if roi is None
                                                             else roi == 0))
            k = cfg.dark_blur_px
            belt = _WorkingBelt(
                roi=roi,
                blurred=cv2.blur(model, (cfg.blur_px, cfg.blur_px)) if cfg.blur_px > 1
                else model,
                dark_grey=cv2.cvtColor(cv2.blur(model, (k, k)), cv2.COLOR_BGR2GRAY))
        self._prepared = (tuple(shape), source, belt)
        return belt

    def foreground(self, image: UInt8Image) -> NDArray[np.uint8]:
        """Binary (0/255) foreground mask after threshold, morphology and hole filling, at the
        working resolution (``work_scale`` of the frame)."""
        return self._foreground(*self._working(image))

    def _foreground(self, image: UInt8Image, belt: _WorkingBelt) -> NDArray[np.uint8]:
        cfg = self.config
        roi = belt.roi
        img = cv2.blur(image, (cfg.blur_px, cfg.blur_px)) if cfg.blur_px > 1 else image
        if belt.blurred is None:
            sample = img[::8, ::8] if roi is None else img[::8, ::8][roi[::8, ::8] > 0]
            if sample.size == 0:
                sample = img[::8, ::8]
            colour = np.median(sample.reshape(-1, 3), axis=0)
            diff = cv2.absdiff(img, (float(colour[0]), float(colour[1]), float(colour[2]),
                                     0.0))
        else:
            diff = cv2.absdiff(img, belt.blurred)
        b, g, r = cv2.split(diff)  # OpenCV's max is ~10x numpy's reduce over the channel axis
        dist = cv2.max(cv2.max(b, g), r)
        _, fg = cv2.threshold(dist, cfg.diff_threshold, 255, cv2.THRESH_BINARY)
        if roi is not None:
            fg = cv2.bitwise_and(fg, roi)
        fg = cv2.morphologyEx(fg, cv2.MORPH_OPEN, _kernel(cfg.open_px))
        fg = cv2.morphologyEx(fg, cv2.MORPH_CLOSE, _kernel(cfg.close_px))
        dark = self._dark_pieces(image, belt)
        if dark is not None:
            fg = cv2.bitwise_or(fg, dark)
        # fill holes: a dark knot in wood or a shadow inside a stone belongs to the object
        contours, _ = cv2.findContours(fg, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
        filled = np.zeros_like(fg)
        cv2.drawContours(filled, contours, -1, 255, thickness=cv2.FILLED)
        return filled

    def _dark_pieces(self, image: UInt8Image, belt: _WorkingBelt) -> NDArray[np.uint8] | None:
        """Mask of dark pieces (the dark and texture cues), or None with both cues off."""
        cfg = self.config
        if cfg.dark_threshold <= 0 and cfg.texture_threshold <= 0:
            return None
        k = cfg.dark_blur_px
        roi = belt.roi
        grey = cv2.cvtColor(cv2.blur(image, (k, k)), cv2.COLOR_BGR2GRAY)
        ref = (np.full_like(grey, int(np.median(grey[::8, ::8]))) if belt.dark_grey is None
               else belt.dark_grey)
        mask = np.zeros_like(grey)
        if cfg.dark_threshold > 0:
            # dark pieces (rubber) differ from a dark belt by little, but only downwards: a
            # lower, one-sided threshold on heavily smoothed grey catches them without noise
            _, dark = cv2.threshold(cv2.subtract(ref, grey), cfg.dark_threshold, 255,
                                    cv2.THRESH_BINARY)
            # shadows next to bright pieces are thin rims; a wide opening keeps only bulk
            mask = _disc_morphology(dark, cv2.MORPH_OPEN, cfg.dark_open_px)
        if cfg.texture_threshold > 0:
            mask = cv2.bitwise_or(mask, self._texture(image, ref, roi))
        if roi is not None:
            mask = cv2.bitwise_and(mask, roi)
        mask = cv2.morphologyEx(mask, cv2.MORPH_OPEN, _kernel(cfg.open_px))
        mask = _disc_morphology(mask, cv2.MORPH_CLOSE, cfg.dark_close_px)
        return _without_lighter_regions(mask, grey, ref, cfg.texture_max_rise)

    def _texture(self, image: UInt8Image, belt_grey: NDArray[np.uint8],
                 roi: NDArray[np.uint8] | None) -> NDArray[np.uint8]:
        """Pixels whose smoothed local contrast exceeds ``texture_threshold`` times the belt's,
        where the grey over the same window is at most ``texture_max_rise`` above
        ``belt_grey``."""
        cfg = self.config
        grey = cv2.cvtColor(image, cv2.COLOR_BGR2GRAY).astype(np.float32)
        k = (cfg.texture_window_px, cfg.texture_window_px)
        mean = cv2.blur(grey, k)
        sd = cv2.sqrt(cv2.max(cv2.blur(grey * grey, k) - mean * mean, 0.0))
        kb = cfg.texture_blur_px
        if kb > 1:
            sd, mean = cv2.blur(sd, (kb, kb)), cv2.blur(mean, (kb, kb))
        # contrast relative to the local grey: a piece in the dimmer edge of the view has its
        # texture scaled down with its light, as the belt beside it has
        tex = sd / cv2.max(mean, _MIN_GREY)
        sample = tex[::4, ::4] if roi is None else tex[::4, ::4][roi[::4, ::4] > 0]
        # the belt covers most of the view, so the median contrast is the belt's; a floor
        # keeps a noiseless (rendered) belt from calling every ripple texture
        belt = max(float(np.median(sample)) if sample.size else 0.0, _MIN_CONTRAST)
        mask = (tex > cfg.texture_threshold * belt).astype(np.uint8) * 255
        # the window and the blur spread a piece's texture beyond its outline by about half
        # their supports; eroding by that much gives the outline back
        grow = (cfg.texture_window_px + kb) // 2
        if grow > 1:
            mask = cv2.erode(mask, _kernel(grow))
        # the cue is for dark pieces: a lighter, scuffed patch of belt is none, nor is the
        # edge of a bright piece, whose texture spreads onto the belt beside it (and joined
        # neighbouring pieces); both are lighter than the belt over the window
        lighter = (mean - belt_grey > cfg.texture_max_rise).astype(np.uint8) * 255
        return cv2.bitwise_and(mask, cv2.bitwise_not(lighter))

    def _split(self, comp: NDArray[np.uint8]) -> NDArray[np.int32]:
        """Label image of one component (ROI), touching objects split; 0 = background."""
        cfg = self.config
        # the exact Euclidean distance: the 5x5 mask's approximation puts false ridges on it
        dist = cv2.distanceTransform(comp, cv2.DIST_L2, cv2.DIST_MASK_PRECISE)
        if float(dist.max()) < cfg.min_peak_px:
            return (comp > 0).astype(np.int32)
        # a piece's core is a maximum of the distance that stands split_ratio times above the
        # saddle (the neck) joining it to a higher one: h-maxima of log distance, so a small
        # piece touching a big one is split as readily as two equal ones, and a bump on an
        # irregular outline (a shallow saddle) is not
        peaks = h_maxima(np.log1p(dist), float(np.log(cfg.split_ratio)))
        peaks &= dist >= cfg.min_peak_px
        n, markers = cv2.connectedComponents(peaks.astype(np.uint8))
        if n <= 2:  # background + one seed: nothing to split
            return (comp > 0).astype(np.int32)
        return watershed(-dist, markers, mask=comp > 0).astype(np.int32)

    def segment(self, image: UInt8Image) -> SegmentationResult:
        """Segment one BGR frame into instances; never raises on a bad frame."""
        dropped: Counter[DropReason] = Counter()
        img = np.asarray(image)
        bg = self.background.model if self.background is not None else None
        if (img.ndim != 3 or img.shape[2] != 3 or img.dtype != np.uint8 or img.size == 0
                or (bg is not None and bg.shape != img.shape)
                or (self.roi is not None and self.roi.shape != img.shape[:2])):
            dropped[DropReason.BAD_IMAGE] += 1
            return SegmentationResult((), dropped)
        cfg = self.config
        work, belt = self._working(img)
        h, w = work.shape[:2]
        max_area = cfg.max_area_fraction * h * w
        fg = self._foreground(work, belt)
        n, labels, stats, _ = cv2.connectedComponentsWithStats(fg, connectivity=8)
        instances: list[Instance] = []
        for i in range(1, n):
            u0, v0, bw, bh, area = (int(x) for x in stats[i])
            if area < cfg.min_area_px:
                dropped[DropReason.TOO_SMALL] += 1
                continue
            if area > max_area:
                dropped[DropReason.TOO_LARGE] += 1
                continue
            roi_i = (labels[v0:v0 + bh, u0:u0 + bw] == i).astype(np.uint8)
            if cfg.split_touching:
                # pad so the distance transform sees background around the object
                padded = cv2.copyMakeBorder(roi_i, 1, 1, 1, 1, cv2.BORDER_CONSTANT, value=0)
                parts = self._split(padded)[1:-1, 1:-1]
            else:
                parts = roi_i.astype(np.int32)
            for k in range(1, int(parts.max()) + 1):
                part = parts == k
                if int(part.sum()) < cfg.min_area_px:
                    dropped[DropReason.TOO_SMALL] += 1
                    continue
                inst = self._instance(part, u0, v0, img.shape[:2], dropped)
                if inst is not None:
                    instances.append(inst)
        return SegmentationResult(tuple(instances), dropped)

    def _instance(self, part: NDArray[np.bool_], u0: int, v0: int, shape: tuple[int, int],
                  dropped: Counter[DropReason]) -> Instance | None:
        """The instance of one part (working pixels, offset u0, v0) in frame pixels."""
        cfg = self.config
        h, w = shape
        if cfg.work_scale < 1.0:
            inv = 1.0 / cfg.work_scale
            fu0, fv0 = int(round(u0 * inv)), int(round(v0 * inv))
            fw = min(int(round(part.shape[1] * inv)), w - fu0)
            fh = min(int(round(part.shape[0] * inv)), h - fv0)
            if fw <= 0 or fh <= 0:
                dropped[DropReason.DEGENERATE] += 1
                return None
            up = cv2.resize(part.astype(np.uint8) * 255, (fw, fh),
                            interpolation=cv2.INTER_LINEAR)
            part, u0, v0 = up > 127, fu0, fv0
        area = int(part.sum())
        if area == 0:
            dropped[DropReason.DEGENERATE] += 1
            return None
        contours, _ = cv2.findContours(part.astype(np.uint8), cv2.RETR_EXTERNAL,
                                       cv2.CHAIN_APPROX_SIMPLE)
        if not contours:
            dropped[DropReason.DEGENERATE] += 1
            return None
        c = max(contours, key=cv2.contourArea)
        if cfg.approx_epsilon_px > 0:
            c = cv2.approxPolyDP(c, cfg.approx_epsilon_px, True)
        if len(c) < 3 or cv2.contourArea(c) <= 0:
            dropped[DropReason.DEGENERATE] += 1
            return None
        rows, cols = np.nonzero(part)
        r0, r1, c0, c1 = rows.min(), rows.max() + 1, cols.min(), cols.max() + 1
        bbox = (u0 + int(c0), v0 + int(r0), int(c1 - c0), int(r1 - r0))
        m = cfg.border_margin_px
        touches = bool(bbox[0] <= m or bbox[1] <= m or bbox[0] + bbox[2] >= w - m
                       or bbox[1] + bbox[3] >= h - m)
        contour = (c[:, 0, :] + np.array([u0, v0])).astype(np.int32)
        return Instance(contour_px=contour, bbox=bbox, mask=part[r0:r1, c0:c1].copy(),
                        area_px=area, touches_border=touches)
