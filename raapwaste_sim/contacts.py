"""Robot-cell contacts, by ground truth: every time a robot link starts to touch the cell.

The planner checks each motion against the cell with FCL on its samples
(:mod:`raapwaste_robots.collision`); the sim is what says whether the arm really touched
anything. :class:`CellContactMonitor` asks the engine for the closest points between each
colliding robot link and each fixed body of the cell (bins, frames, the robot's stand, the
floor) whose boxes overlap, at most ``distance_m`` apart, every time :meth:`check` is called. A
contact is counted once when a (link, body) pair starts to touch, not at every check while it
touches. The belt's slats are not in the set: the gripper rests on the belt while it grasps
(the planner allows that pair too), and pieces are not the cell.

The robot is kinematic and the world skips physics steps while nothing is dynamic, so the
engine's contact manifold is not kept up to date: the closest-point query is, whenever it runs.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from raapwaste_sim.trajectory import FloatArray


@dataclass(frozen=True)
class CellContact:
    """A robot link that started to touch a fixed body of the cell."""

    t_s: float
    link: str
    body: str
    """The cell body's name (``bin_stone#floor``, ``belt_frame``, ``pedestal``, ``floor``...)."""
    depth_m: float
    """Penetration at the first check that saw it (>= 0)."""


FIRST_CONTACTS_KEPT = 20
"""Contacts a summary lists (its count counts them all)."""


@dataclass(frozen=True)
class ContactSummary:
    """A trial's robot-cell contacts for its report and for ``/diagnostics``: how many, and
    the first :data:`FIRST_CONTACTS_KEPT`. Any contact fails the trial."""

    count: int = 0
    first: tuple[CellContact, ...] = ()

    @classmethod
    def of(cls, contacts: Sequence[CellContact]) -> ContactSummary:
        return cls(len(contacts), tuple(contacts[:FIRST_CONTACTS_KEPT]))

    def to_dict(self) -> dict[str, object]:
        """The report's ``robot_cell_contacts``."""
        return {'count': self.count, 'first': [asdict(c) for c in self.first]}

    def to_values(self) -> dict[str, str]:
        """As a diagnostic status's key-value pairs (``count``, ``contact_<i>``)."""
        values = {'count': str(self.count)}
        for i, c in enumerate(self.first):
            values[f'contact_{i}'] = f'{c.t_s!r};{c.link};{c.body};{c.depth_m!r}'
        return values

    @classmethod
    def from_values(cls, values: Mapping[str, str]) -> ContactSummary:
        """Inverse of :meth:`to_values`; a malformed entry raises ValueError."""
        first = []
        for i in range(FIRST_CONTACTS_KEPT):
            text = values.get(f'contact_{i}')
            if text is None:
                break
            t_s, link, body, depth = text.split(';')
            first.append(CellContact(float(t_s), link, body, float(depth)))
        return cls(int(values.get('count', '0')), tuple(first))


class CellContactMonitor:
    """Counts robot-cell contacts (see the module docstring).

    Args:
        client: The connected pybullet client.
        robot_body: The robot's body id.
        links: Its links with collision shapes (-1: the base).
        cell_bodies: Body id -> name of every fixed body of the cell to watch.
        ignored_pairs: (link, body) names that touch by design (a base on its pedestal).
        distance_m: Closest-point threshold; 0 counts touching and penetration only.
    """

    def __init__(self, client: Any, robot_body: int, links: Sequence[int],
                 cell_bodies: Mapping[int, str],
                 ignored_pairs: Sequence[tuple[str, str]] = (),
                 distance_m: float = 0.0) -> None:
        self._pb = client
        self._robot = robot_body
        self._links = list(links)
        names = {-1: client.getBodyInfo(robot_body)[0].decode()}
        names.update({j: client.getJointInfo(robot_body, j)[12].decode()
                      for j in range(client.getNumJoints(robot_body))})
        self.link_names = names
        ignored = {frozenset(pair) for pair in ignored_pairs}
        self._ignored = {(link, body) for link in self._links for body, name in
                         cell_bodies.items() if frozenset((names[link], name)) in ignored}
        self._bodies = dict(cell_bodies)
        self._body_ids = list(self._bodies)
        self._cell_boxes = np.array([client.getAABB(body) for body in self._body_ids]
                                    ).reshape(-1, 2, 3)
        self._distance_m = distance_m
        self._touching: set[tuple[int, int]] = set()
        self.contacts: list[CellContact] = []

    @property
    def count(self) -> int:
        """How many contacts began so far."""
        return len(self.contacts)

    def check(self, t_s: float, link_boxes: FloatArray | None = None) -> list[CellContact]:
        """The contacts that began since the last check.

        Args:
            link_boxes: The robot links' boxes ``(n, 2, 3)`` in the order of ``links`` when
                the caller has them (else read from the engine).
        """
        pb = self._pb
        boxes = link_boxes if link_boxes is not None else np.array(
            [pb.getAABB(self._robot, link) for link in self._links])
        margin = self._distance_m
        now: set[tuple[int, int]] = set()
        new: list[CellContact] = []
        cells = self._cell_boxes
        # boxes that overlap (links x bodies, in one pass): only their shapes can touch
        near = np.all((boxes[:, None, 0] - margin <= cells[None, :, 1])
                      & (cells[None, :, 0] <= boxes[:, None, 1] + margin), axis=2)
        for i, k in zip(*np.nonzero(near)):
            link, body = self._links[int(i)], self._body_ids[int(k)]
            if (link, body) in self._ignored:
                continue
            hits = pb.getClosestPoints(bodyA=self._robot, bodyB=body, distance=margin,
                                       linkIndexA=link)
            if not hits:
                continue
            now.add((link, body))
            if (link, body) not in self._touching:
                depth = max(0.0, -min(h[8] for h in hits))
                new.append(CellContact(t_s, self.link_names[link], self._bodies[body], depth))
        self._touching = now
        self.contacts += new
        return new
