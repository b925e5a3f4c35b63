"""The paper's sorting metrics from ground-truth events (pure).

Definitions (DESIGN.md, the paper), read on ground truth only:

* ST, Sorting Throughput: objects picked and placed *in their material's bin* per minute of
  trial time (a piece in the wrong bin is not sorted; ``placed_wrong`` is reported apart).
* SR, Sorting Ratio: % of detected objects for which a complete manipulation plan was
  executed, i.e. that were picked and released into a bin (any bin: the plan was carried out
  whether or not the bin was right).
* GS, Grasping Success: % of approached objects that were really grasped. An object is
  *approached* when a grasp attempt ended on it (GRASPED or MISSED event); a miss the sim could
  not attribute to any object (id -1) counts as one approached, not grasped, object.

Counts behind each number: spawned, detected, plan executed, approached, grasped, missed
(approached, never grasped). And where each spawned piece ended, in exactly one bucket: placed
correctly, placed in the wrong bin, dropped (fell after a grasp), fell off the belt (never
grasped), pushed into a bin (reached one, any, without ever being grasped: not sorted, and no plan
carried it there), left the belt, still on the belt at the end, held at the end (or released and
not yet landed). ``spawned`` equals the sum of those buckets in every report
(:meth:`Counts.unaccounted` is 0).

The events are trusted only as far as they tell one consistent story per piece the sim spawned.
An event of a piece never spawned, a second SPAWNED, an event after the piece's end, a grasp of a
held piece, a release of a free one: each is rejected and counted by its reason, and changes
nothing. So are detections of pieces never spawned (sim ids), and tracker ids beyond the number
of pieces spawned (perception ids).
"""

from __future__ import annotations

import json
import math
from collections import Counter
from collections.abc import Collection, Iterable, Mapping, Sequence
from dataclasses import asdict, dataclass, field, replace
from enum import Enum
from typing import Any

from raapwaste_robots.materials import SORTED_MATERIALS, Material
from raapwaste_sim.contacts import ContactSummary
from raapwaste_sim.events import EventKind, SimEvent

UNKNOWN = 'unknown'


class Fate(Enum):
    """Where a piece is, as the events tell it: the terminal bucket of a report at its end."""

    ON_BELT = 'on_belt_at_end'
    HELD = 'held_at_end'
    PLACED_CORRECT = 'placed_correct'
    PLACED_WRONG = 'placed_wrong'
    DROPPED = 'dropped'
    FELL_OFF_BELT = 'fell_off_belt'
    PUSHED_INTO_BIN = 'pushed_into_bin'
    LEFT_BELT = 'left_belt'

    @property
    def final(self) -> bool:
        """True when nothing more may happen to the piece."""
        return self not in (Fate.ON_BELT, Fate.HELD)


@dataclass(frozen=True)
class Counts:
    """Object counts of one material (or of all)."""

    spawned: int = 0
    detected: int = 0
    plan_executed: int = 0
    """Detected objects that were picked and released into a bin (SR's numerator)."""
    approached: int = 0
    grasped: int = 0
    missed: int = 0
    placed_correct: int = 0
    placed_wrong: int = 0
    dropped: int = 0
    fell_off_belt: int = 0
    pushed_into_bin: int = 0
    """Reached a bin without ever being grasped: knocked off the belt by a robot or another
    piece. Neither sorted (ST) nor a plan executed (SR), whichever bin it is."""
    left_belt: int = 0
    on_belt_at_end: int = 0
    held_at_end: int = 0
    """In the gripper at the end, or released and not yet landed."""

    @property
    def unaccounted(self) -> int:
        """Spawned pieces in no terminal bucket (negative: in more than one); always 0."""
        return self.spawned - sum(getattr(self, fate.value) for fate in Fate)


class Rejected(Enum):
    """Why an event or a detection was not counted."""

    NOT_SPAWNED = 'event of a piece never spawned'
    SPAWNED_TWICE = 'second SPAWNED of a piece'
    AFTER_END = 'event after the piece ended (placed, dropped, off the belt)'
    GRASPED_WHILE_HELD = 'GRASPED of a piece already held'
    RELEASED_WHILE_FREE = 'RELEASED of a piece not held'
    DETECTED_NOT_SPAWNED = 'detection of a piece never spawned'
    DETECTIONS_BEYOND_SPAWNED = 'tracker ids beyond the number of pieces spawned'


@dataclass(frozen=True)
class MetricsReport:
    """ST, SR, GS and their counts, overall and per material."""

    duration_s: float
    st_per_min: float
    sr_percent: float
    gs_percent: float
    totals: Counts
    by_material: dict[str, Counts] = field(default_factory=dict)
    rejected: dict[str, int] = field(default_factory=dict)
    """Inputs not counted, by reason (:class:`Rejected`'s texts); empty when all was sound."""

    def to_dict(self) -> dict[str, object]:
        return asdict(self)

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), indent=2, sort_keys=True)


def headline(report: MetricsReport) -> dict[str, float]:
    """The ``SortingMetrics`` headline figures (the message's names) of ``report``."""
    minutes = report.duration_s / 60.0
    return {'elapsed_s': report.duration_s, 'sorting_throughput_per_min': report.st_per_min,
            'sorting_ratio_pct': report.sr_percent, 'grasping_success_pct': report.gs_percent,
            'placement_rate_per_min': report.totals.spawned / minutes if minutes > 0 else 0.0}


def report_document(report: MetricsReport, trial: Mapping[str, object],
                    rejected: Mapping[str, int] | None = None,
                    pacing: Mapping[str, object] | None = None,
                    real_time_factor: float | None = None,
                    timeline: Mapping[str, object] | None = None,
                    bound: Mapping[str, object] | None = None,
                    contacts: ContactSummary | None = None) -> dict[str, object]:
    """``report.json``: ``metrics`` (the headline), ``counts`` and ``by_material`` (the counts
    behind it), ``rejected`` (inputs not counted, by reason; ``rejected`` adds the caller's
    own), ``trial`` (its settings), ``pacing`` (how the graph kept pace, from
    :mod:`raapwaste_sim.pacing`, or None), ``valid`` (False when the pacing says so),
    ``real_time_factor_reached`` (sim s per wall s over the trial, None unknown), when given,
    ``timeline`` (:meth:`raapwaste_sim.timeline.TimelineRecorder.document`: the pieces' windows
    and ends, the robots' segments, ST and SR over time), and ``bound`` (:func:`bound_entry`:
    the clairvoyant bound of the trial's stream and the efficiency, ST over it; None when not
    computed), and ``robot_cell_contacts`` (:class:`~raapwaste_sim.contacts.ContactSummary`:
    any contact makes the trial not ``valid``; none when not given)."""
    full = report.to_dict()
    merged = Counter(report.rejected)
    merged.update(rejected or {})
    return {'bound': bound_entry(report.st_per_min, bound),
            'metrics': headline(report), 'counts': full['totals'],
            'by_material': full['by_material'], 'rejected': dict(sorted(merged.items())),
            'trial': dict(trial), 'pacing': dict(pacing) if pacing is not None else None,
            'valid': (bool(pacing.get('valid', True)) if pacing is not None else True) and
                     (contacts is None or contacts.count == 0),
            'robot_cell_contacts': (contacts or ContactSummary()).to_dict(),
            'real_time_factor_reached': (round(real_time_factor, 3) if real_time_factor is not None
                                         and math.isfinite(real_time_factor) else None),
            **({'timeline': dict(timeline)} if timeline is not None else {})}


def bound_entry(st_per_min: float, bound: Mapping[str, object] | None
                ) -> dict[str, object] | None:
    """A report's ``bound``: the bound's figures (``pieces``, ``per_min`` ...: those of
    ``raapwaste_scheduler.clairvoyant.ClairvoyantBound.summary``) and ``efficiency``, the
    trial's ST over ``per_min`` (None when the bound is 0)."""
    if bound is None:
        return None
    per_min = float(bound['per_min'])  # type: ignore[arg-type]
    return {**bound, 'efficiency': st_per_min / per_min if per_min > 0 else None}


def _percent(part: int, whole: int) -> float:
    return 100.0 * part / whole if whole > 0 else 0.0


class MetricsAccumulator:
    """Live metrics: feed events and detections as they come, ask for a report any time.

    Args:
        material_bins: The right bin for each material, or its right bins (a line has one per
            robot); a material missing here belongs in the bin named after it
            (``Material.STONE`` → ``'stone'``).
    """

    def __init__(self, material_bins: Mapping[Material, str | Collection[str]] | None = None
                 ) -> None:
        given = material_bins or {}
        self._bins = {m: _names(given.get(m, m.value)) for m in SORTED_MATERIALS}
        self._grasper: dict[int, int] = {}  # piece → the robot that grasped it last
        self._pickers: dict[int, set[int]] = {}  # piece → every robot that grasped it
        self._placed_by: Counter[tuple[int, bool]] = Counter()  # (robot, right bin)
        self._material: dict[int, Material | None] = {}
        self._fate: dict[int, Fate] = {}  # every spawned piece, in order
        self._detected: set[int] = set()
        self._approached: set[int] = set()
        self._grasped: set[int] = set()
        self._released: set[int] = set()  # released by the gripper, not landed nor re-grasped
        self._released_in_bin: set[int] = set()  # placed in any bin: the plan was carried out
        self._unattributed_misses = 0
        self._foreign_detections: set[int] = set()
        self._rejected: Counter[Rejected] = Counter()

    def add_detection(self, object_id: int, is_sim_id: bool = True) -> None:
        """Record that ``object_id`` was detected.

        Args:
            object_id: The detection's id.
            is_sim_id: True when the id is the sim's object id (the ground-truth detector);
                False for a perception tracker's own ids, which count towards ``detected``
                (totals only) and let SR credit placed objects no sim-id detection covers.
        """
        # A detection may overtake its piece's SPAWNED (another topic): sim ids are checked
        # against the spawned pieces when a report is made.
        (self._detected if is_sim_id else self._foreign_detections).add(object_id)

    def add_events(self, events: Iterable[SimEvent]) -> None:
        for event in events:
            self.add_event(event)

    def add_event(self, event: SimEvent) -> bool:
        """Count ``event``; False when it was rejected (counted by its reason instead)."""
        reason = self._refusal(event)
        if reason is not None:
            self._rejected[reason] += 1
            return False
        oid, kind = event.object_id, event.kind
        if kind is EventKind.SPAWNED:
            self._fate[oid] = Fate.ON_BELT
            self._material[oid] = event.material
        elif kind is EventKind.MISSED:
            if oid >= 0:
                self._approached.add(oid)
            else:
                self._unattributed_misses += 1
        elif kind is EventKind.GRASPED:
            self._grasper[oid] = event.robot
            self._pickers.setdefault(oid, set()).add(event.robot)
            self._approached.add(oid)
            self._grasped.add(oid)
            self._released.discard(oid)
            self._fate[oid] = Fate.HELD
        elif kind is EventKind.RELEASED:
            self._released.add(oid)  # in the HELD bucket until it lands
        elif kind is EventKind.PLACED and oid not in self._grasped:
            self._fate[oid] = Fate.PUSHED_INTO_BIN
        elif kind is EventKind.PLACED:
            material = self._material.get(oid)
            right = material is not None and event.bin_name in self._bins[material]
            self._fate[oid] = Fate.PLACED_CORRECT if right else Fate.PLACED_WRONG
            if oid in self._grasper:
                self._placed_by[self._grasper[oid], right] += 1
            self._released_in_bin.add(oid)
            self._released.discard(oid)
        elif kind is EventKind.DROPPED:
            self._fate[oid] = Fate.DROPPED if oid in self._grasped else Fate.FELL_OFF_BELT
            self._released.discard(oid)
        elif kind is EventKind.LEFT_BELT:
            self._fate[oid] = Fate.LEFT_BELT
            self._released.discard(oid)
        return True

    def _refusal(self, event: SimEvent) -> Rejected | None:
        oid, kind = event.object_id, event.kind
        fate = self._fate.get(oid)
        if kind is EventKind.SPAWNED:
            return Rejected.SPAWNED_TWICE if fate is not None else (
                Rejected.NOT_SPAWNED if oid < 0 else None)
        if kind is EventKind.MISSED and oid < 0:
            return None  # a miss with no piece near: GS counts it
        if fate is None:
            return Rejected.NOT_SPAWNED
        if fate.final:
            return Rejected.AFTER_END
        if kind is EventKind.GRASPED and fate is Fate.HELD and oid not in self._released:
            return Rejected.GRASPED_WHILE_HELD
        if kind is EventKind.RELEASED and (fate is not Fate.HELD or oid in self._released):
            return Rejected.RELEASED_WHILE_FREE
        return None

    def report(self, duration_s: float) -> MetricsReport:
        """The metrics over a trial of ``duration_s`` sim seconds so far."""
        rejected = Counter(self._rejected)
        unknown = self._detected.difference(self._fate)
        if unknown:
            rejected[Rejected.DETECTED_NOT_SPAWNED] += len(unknown)
        totals = self._counts(None)
        if self._foreign_detections:
            foreign = min(len(self._foreign_detections), len(self._fate))
            if len(self._foreign_detections) > foreign:
                rejected[Rejected.DETECTIONS_BEYOND_SPAWNED] += (
                    len(self._foreign_detections) - foreign)
            uncovered = sum(1 for oid in self._released_in_bin if oid not in self._detected)
            totals = replace(totals, detected=min(totals.detected + foreign, totals.spawned),
                             plan_executed=totals.plan_executed + min(foreign, uncovered))
        by_material = {m.value: self._counts(m) for m in SORTED_MATERIALS}
        minutes = duration_s / 60.0
        return MetricsReport(
            duration_s=duration_s,
            st_per_min=totals.placed_correct / minutes if minutes > 0.0 else 0.0,
            sr_percent=_percent(totals.plan_executed, totals.detected),
            gs_percent=_percent(totals.grasped, totals.approached),
            totals=totals, by_material=by_material,
            rejected={reason.value: n for reason, n in sorted(
                rejected.items(), key=lambda item: item[0].value)})

    def per_robot(self, robots: Sequence[str], duration_s: float) -> dict[str, dict[str, Any]]:
        """Per robot of a line (named in line order): pieces it grasped, placed in the right
        bin and in a wrong one, and its ST (/min)."""
        minutes = duration_s / 60.0
        out = {}
        for index, name in enumerate(robots):
            right = self._placed_by[index, True]
            out[name] = {
                'grasped': sum(1 for by in self._pickers.values() if index in by),
                'placed_correct': right, 'placed_wrong_bin': self._placed_by[index, False],
                'st_per_min': right / minutes if minutes > 0.0 else 0.0}
        return out

    def line_entry(self, robots: Mapping[str, Mapping[str, Any]],
                   duration_s: float) -> dict[str, Any]:
        """A line's report section: each robot's figures (:meth:`per_robot`, by the sim's
        ground truth) beside what its stack said of itself (``robots``, in line order: its
        model, its offset, its book's ``claims`` counts...), the pieces grasped by two robots,
        and the claims lost, taken over (by an earlier pick) and lapsed along the line."""
        per_robot = self.per_robot(list(robots), duration_s)
        entries = {name: {**extra, **per_robot[name]} for name, extra in robots.items()}
        claims = [dict(e.get('claims') or {}) for e in entries.values()]
        return {'robots': entries, 'picked_twice': self.picked_twice,
                'claims_lost': sum(int(c.get('lost', 0)) for c in claims),
                'claims_taken_over': sum(int(c.get('taken_over', 0)) for c in claims),
                'claims_lapsed': sum(int(c.get('claims_lapsed', 0)) for c in claims)}

    @property
    def picked_twice(self) -> int:
        """Pieces that more than one robot grasped (a line's claims must keep this 0)."""
        return sum(1 for by in self._pickers.values() if len(by) > 1)

    def _counts(self, material: Material | None) -> Counts:
        def count(ids: Iterable[int]) -> int:
            return sum(1 for oid in ids if material is None or self._material.get(oid) is material)

        extra = self._unattributed_misses if material is None else 0
        approached = count(self._approached) + extra
        grasped = count(self._grasped)
        fates = Counter(fate for oid, fate in self._fate.items()
                        if material is None or self._material.get(oid) is material)
        detected = [oid for oid in self._detected if oid in self._fate]
        return Counts(
            spawned=count(self._fate), detected=count(detected),
            plan_executed=count(o for o in detected if o in self._released_in_bin),
            approached=approached, grasped=grasped, missed=approached - grasped,
            **{fate.value: fates[fate] for fate in Fate})


def _names(bins: str | Collection[str]) -> frozenset[str]:
    return frozenset((bins,) if isinstance(bins, str) else bins)


def compute_metrics(events: Iterable[SimEvent], detected_ids: Iterable[int], duration_s: float,
                    material_bins: Mapping[Material, str] | None = None) -> MetricsReport:
    """The final report of a trial from its event log and the ids perception reported."""
    acc = MetricsAccumulator(material_bins)
    acc.add_events(events)
    for oid in detected_ids:
        acc.add_detection(oid)
    return acc.report(duration_s)
