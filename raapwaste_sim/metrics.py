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

Counts behind each number: spawned, detected, plan executed, approached, grasped, placed
correctly, placed in the wrong bin, missed (approached, never grasped), dropped (fell after a
grasp), fell off the belt (never grasped), left the belt.
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Mapping
from dataclasses import asdict, dataclass, field, replace

from raapwaste_robots.materials import SORTED_MATERIALS, Material
from raapwaste_sim.events import EventKind, SimEvent

UNKNOWN = 'unknown'


@dataclass(frozen=True)
class Counts:
    """Object counts of one material (or of all)."""

    spawned: int = 0
    detected: int = 0
    plan_executed: int = 0
    """Detected objects that were picked and released into a bin (SR's numerator)."""
    approached: int = 0
    grasped: int = 0
    placed_correct: int = 0
    placed_wrong: int = 0
    missed: int = 0
    dropped: int = 0
    fell_off_belt: int = 0
    left_belt: int = 0


@dataclass(frozen=True)
class MetricsReport:
    """ST, SR, GS and their counts, overall and per material."""

    duration_s: float
    st_per_min: float
    sr_percent: float
    gs_percent: float
    totals: Counts
    by_material: dict[str, Counts] = field(default_factory=dict)

    def to_dict(self) -> dict[str, object]:
        return asdict(self)

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), indent=2, sort_keys=True)


def _percent(part: int, whole: int) -> float:
    return 100.0 * part / whole if whole > 0 else 0.0


class MetricsAccumulator:
    """Live metrics: feed events and detections as they come, ask for a report any time.

    Args:
        material_bins: The right bin for each material; a material missing here belongs in the
            bin named after it (``Material.STONE`` → ``'stone'``).
    """

    def __init__(self, material_bins: Mapping[Material, str] | None = None) -> None:
        self._bins = {m: (material_bins or {}).get(m, m.value) for m in SORTED_MATERIALS}
        self._material: dict[int, Material] = {}
        self._spawned: set[int] = set()
        self._detected: set[int] = set()
        self._approached: set[int] = set()
        self._grasped: set[int] = set()
        self._placed: dict[int, bool] = {}  # object id -> in the right bin
        self._dropped: set[int] = set()
        self._fell: set[int] = set()
        self._left: set[int] = set()
        self._unattributed_misses = 0
        self._foreign_detections: set[int] = set()

    def add_detection(self, object_id: int, is_sim_id: bool = True) -> None:
        """Record that ``object_id`` was detected.

        Args:
            object_id: The detection's id.
            is_sim_id: True when the id is the sim's object id (the ground-truth detector);
                False for a perception tracker's own ids, which count towards ``detected``
                (totals only) and let SR credit placed objects no sim-id detection covers.
        """
        (self._detected if is_sim_id else self._foreign_detections).add(object_id)

    def add_events(self, events: Iterable[SimEvent]) -> None:
        for event in events:
            self.add_event(event)

    def add_event(self, event: SimEvent) -> None:
        oid = event.object_id
        if event.material is not None and oid >= 0:
            self._material.setdefault(oid, event.material)
        kind = event.kind
        if kind is EventKind.SPAWNED:
            self._spawned.add(oid)
        elif kind is EventKind.GRASPED:
            self._approached.add(oid)
            self._grasped.add(oid)
        elif kind is EventKind.MISSED:
            if oid >= 0:
                self._approached.add(oid)
            else:
                self._unattributed_misses += 1
        elif kind is EventKind.PLACED:
            material = self._material.get(oid)
            self._placed[oid] = material is not None and self._bins[material] == event.bin_name
        elif kind is EventKind.DROPPED:
            (self._dropped if oid in self._grasped else self._fell).add(oid)
        elif kind is EventKind.LEFT_BELT:
            self._left.add(oid)

    def report(self, duration_s: float) -> MetricsReport:
        """The metrics over a trial of ``duration_s`` sim seconds so far."""
        totals = self._counts(None)
        if self._foreign_detections:
            uncovered = sum(1 for oid in self._placed if oid not in self._detected)
            foreign = len(self._foreign_detections)
            totals = replace(totals, detected=totals.detected + foreign,
                             plan_executed=totals.plan_executed + min(foreign, uncovered))
        by_material = {m.value: self._counts(m) for m in SORTED_MATERIALS}
        minutes = duration_s / 60.0
        return MetricsReport(
            duration_s=duration_s,
            st_per_min=totals.placed_correct / minutes if minutes > 0.0 else 0.0,
            sr_percent=_percent(totals.plan_executed, totals.detected),
            gs_percent=_percent(totals.grasped, totals.approached),
            totals=totals, by_material=by_material)

    def _counts(self, material: Material | None) -> Counts:
        def count(ids: Iterable[int]) -> int:
            return sum(1 for oid in ids if material is None or self._material.get(oid) is material)

        extra = self._unattributed_misses if material is None else 0
        approached = count(self._approached) + extra
        grasped = count(self._grasped)
        return Counts(
            spawned=count(self._spawned), detected=count(self._detected),
            plan_executed=count(o for o in self._detected if o in self._placed),
            approached=approached, grasped=grasped,
            placed_correct=count(o for o, ok in self._placed.items() if ok),
            placed_wrong=count(o for o, ok in self._placed.items() if not ok),
            missed=approached - grasped, dropped=count(self._dropped),
            fell_off_belt=count(self._fell), left_belt=count(self._left))


def compute_metrics(events: Iterable[SimEvent], detected_ids: Iterable[int], duration_s: float,
                    material_bins: Mapping[Material, str] | None = None) -> MetricsReport:
    """The final report of a trial from its event log and the ids perception reported."""
    acc = MetricsAccumulator(material_bins)
    acc.add_events(events)
    for oid in detected_ids:
        acc.add_detection(oid)
    return acc.report(duration_s)
