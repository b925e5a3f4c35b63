"""A trial's timeline, for its pictures: each piece's story and each robot's segments (pure).

The report's ``timeline`` section (:func:`raapwaste_sim.metrics.report_document` writes it)
holds what the timeline PNG draws (:mod:`raapwaste_launch.report_plots`):

- ``pieces``: per piece the sim spawned, its material, when it was spawned, when it was
  grasped and missed, how it ended (``placed``, ``pushed_into_bin``: in a bin it was never
  grasped, ``dropped``, ``left_belt``, or ``''``: still in the cell at the end) and when, and
  per robot its *pickable window*: the sim-time interval in which its centre, riding the belt,
  lies in that robot's workspace for a top-down grasp;
- ``robots``: a list (one entry today; a line of robots later), each with its name and the
  segments of the plans its executor began: name, start and end in sim time, object id;
- ``samples``: ST and SR over sim time (``t_s``, ``st_per_min``, ``sr_pct``).

:class:`TimelineRecorder` collects them from the same ground-truth events the metrics count,
the plans as the executor begins them, and the metrics sampled as the trial runs. Headless,
the graph's metrics node and a recorded bag feed it alike.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import asdict, dataclass, field

import numpy as np

from raapwaste_robots.model import RobotModel
from raapwaste_robots.plans import Plan
from raapwaste_sim.events import EventKind, SimEvent

WINDOW_STEP_S = 0.05
"""Sampling of a piece's path for its pickable window (0.35 m/s: 17.5 mm a sample)."""
_ENDS = {EventKind.PLACED: 'placed', EventKind.DROPPED: 'dropped',
         EventKind.LEFT_BELT: 'left_belt'}
# A tool pointing down at the belt: x along the belt, z along -z (Rx(pi)).
_TOOL_DOWN = np.diag([1.0, -1.0, -1.0])


@dataclass
class PieceStory:
    """One piece, from SPAWNED to its end."""

    object_id: int
    material: str
    spawned_t_s: float
    spawn_position_m: tuple[float, float, float]
    grasped_t_s: list[float] = field(default_factory=list)
    missed_t_s: list[float] = field(default_factory=list)
    end: str = ''
    end_t_s: float | None = None
    bin_name: str = ''
    windows_s: dict[str, tuple[float, float] | None] = field(default_factory=dict)
    """Robot name -> its pickable window (None: never in reach)."""


@dataclass(frozen=True)
class SegmentSpan:
    """One segment a robot's executor sent: ``name`` from ``start_t_s`` to ``end_t_s``."""

    name: str
    start_t_s: float
    end_t_s: float
    object_id: int = -1


def pickable_window(robot: RobotModel, spawn_position_m: Sequence[float], spawned_t_s: float,
                    belt_speed_mps: float, until_t_s: float,
                    step_s: float = WINDOW_STEP_S) -> tuple[float, float] | None:
    """The first interval of sim time in which the piece's centre, moving with the belt from
    where it was spawned, is in ``robot``'s workspace for a top-down grasp (None: never before
    ``until_t_s``)."""
    x0, y, z = (float(v) for v in spawn_position_m)
    times = np.arange(spawned_t_s, max(until_t_s, spawned_t_s) + step_s, step_s)
    pose = np.eye(4)
    pose[:3, :3] = _TOOL_DOWN
    start = None
    for t in times:
        pose[:3, 3] = (x0 + belt_speed_mps * (t - spawned_t_s), y, max(z, 0.0))
        inside = robot.workspace(pose).inside
        if inside and start is None:
            start = float(t)
        elif not inside and start is not None:
            return (start, float(t))
    return None if start is None else (start, float(times[-1]))


class TimelineRecorder:
    """Collects a trial's timeline as it runs; :meth:`document` is the report's section.

    Args:
        robots: The robot names, in the line's order (one today).
    """

    def __init__(self, robots: Sequence[str]) -> None:
        self._robots = list(robots)
        self._pieces: dict[int, PieceStory] = {}
        self._segments: dict[str, list[SegmentSpan]] = {r: [] for r in self._robots}
        self._samples: list[tuple[float, float, float]] = []
        self._unattributed_misses: list[float] = []

    def add_events(self, events: Iterable[SimEvent]) -> None:
        for event in events:
            self.add_event(event)

    def add_event(self, event: SimEvent) -> None:
        """A ground-truth event; one of an unknown piece (never spawned) tells no story."""
        oid = event.object_id
        if event.kind is EventKind.SPAWNED:
            if oid >= 0 and oid not in self._pieces:
                material = event.material.value if event.material is not None else ''
                self._pieces[oid] = PieceStory(oid, material, event.t_s,
                                               tuple(event.position_m))  # type: ignore[arg-type]
            return
        piece = self._pieces.get(oid)
        if piece is None:
            if event.kind is EventKind.MISSED:
                self._unattributed_misses.append(event.t_s)
            return
        if piece.end:
            return
        if event.kind is EventKind.GRASPED:
            piece.grasped_t_s.append(event.t_s)
        elif event.kind is EventKind.MISSED:
            piece.missed_t_s.append(event.t_s)
        elif event.kind in _ENDS:
            pushed = event.kind is EventKind.PLACED and not piece.grasped_t_s
            piece.end = 'pushed_into_bin' if pushed else _ENDS[event.kind]
            piece.end_t_s, piece.bin_name = event.t_s, event.bin_name

    def add_plan(self, robot: str, plan: Plan) -> None:
        """A plan ``robot``'s executor began: its segments, each from its trajectory's start
        for its duration (as planned: a plan stopped early still shows all of them)."""
        for segment in plan.segments:
            start = segment.trajectory.start_time_s
            self.add_segment(robot, SegmentSpan(segment.name, start,
                                                start + segment.trajectory.duration_s,
                                                plan.object_id))

    def add_segment(self, robot: str, span: SegmentSpan) -> None:
        self._segments.setdefault(robot, []).append(span)
        if robot not in self._robots:
            self._robots.append(robot)

    def add_sample(self, t_s: float, st_per_min: float, sr_pct: float) -> None:
        """ST and SR so far at sim time ``t_s``."""
        self._samples.append((t_s, st_per_min, sr_pct))

    def document(self, duration_s: float, belt_speed_mps: float,
                 models: Mapping[str, RobotModel] | None = None,
                 offsets_m: Mapping[str, float] | None = None) -> dict[str, object]:
        """The report's ``timeline`` section; with ``models``, each piece's pickable window
        for each robot (computed now: a few ms a piece), a robot of a line standing at its
        ``offsets_m`` along the belt (default 0)."""
        pieces = []
        for piece in sorted(self._pieces.values(), key=lambda p: p.object_id):
            until = piece.end_t_s if piece.end_t_s is not None else duration_s
            for name, model in (models or {}).items():
                x, y, z = piece.spawn_position_m
                offset_m = (offsets_m or {}).get(name, 0.0)
                piece.windows_s[name] = pickable_window(model, (x - offset_m, y, z),
                                                        piece.spawned_t_s, belt_speed_mps,
                                                        until)
            entry = asdict(piece)
            entry['windows_s'] = {k: (list(v) if v is not None else None)
                                  for k, v in piece.windows_s.items()}
            pieces.append(entry)
        return {
            'duration_s': duration_s,
            'belt_speed_mps': belt_speed_mps,
            'pieces': pieces,
            'unattributed_misses_t_s': list(self._unattributed_misses),
            'robots': [{'name': name, 'segments': [asdict(s) for s in
                                                   sorted(self._segments.get(name, []),
                                                          key=lambda s: s.start_t_s)]}
                       for name in self._robots],
            'samples': [{'t_s': t, 'st_per_min': st, 'sr_pct': sr}
                        for t, st, sr in self._samples],
        }
