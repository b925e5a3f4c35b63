"""Decentralised piece claiming between the robots of one line: one book per robot.

Every robot runs the same protocol on its own :class:`ClaimBook`; nothing is central.

- **Claim before commit.** A robot claims a piece (:meth:`ClaimBook.claim`: its id, the piece's
  id, the predicted pick time) before it commits a plan for it. It may claim a piece a live
  robot it has heard holds only with a claim that beats that one (:attr:`Claim.priority`): a
  pick it predicts earlier, of a piece whose holder has not started its plan yet. So a robot
  that plans a whole plan ahead does not keep a piece from one that would pick it sooner.
- **Committed claims stand.** A robot marks its claim committed (:meth:`ClaimBook.commit`)
  shortly before its plan starts; from then on no later claim takes the piece. A robot whose
  claim is taken before that drops its plan, which has not started.
- **Announce the whole set.** A robot's :class:`Announcement` carries every claim it holds, and
  it is sent at every change and periodically: it is the robot's heartbeat too. So a lost
  announcement is repaired by the next one, a release is simply a claim no longer announced,
  and an announcement that arrives out of order (older stamp, or same stamp and older
  sequence number) is ignored.
- **Races resolve the same way everywhere.** Two robots that claimed one piece before hearing
  each other both keep it until they hear the other; then every book keeps the claim with the
  committed one, then the earlier predicted pick, then the lower robot id
  (:attr:`Claim.priority`). The loser learns it from :meth:`ClaimBook.hear` and drops its plan
  before execution. A claim is committed only once confirmed (below), and a robot hearing a
  better claim before it commits loses: so two committed claims on one piece never meet.
- **Commit when confirmed.** Every announcement also says, per peer, the last sequence number
  heard from it. A claim is :meth:`~ClaimBook.confirmed` once every live peer has acknowledged
  an announcement that carried it: that peer has heard the claim, so it refuses the piece from
  then on unless it beats the claim, and any claim it made before is in the acknowledging
  announcement (and resolved by then). This needs no bound on latency and survives lost
  messages. A robot that waits for confirmation before its grasp, and drops its plan when it
  loses the claim before committing it, never picks a piece another robot picks.
  :meth:`~ClaimBook.hear` says when the news deserves an early announcement (someone waits for
  the acknowledgement).
- **Listen before claiming.** A book refuses claims for ``lapse_s`` after it is made: by then
  it has heard every live peer once, so it does not claim what another robot already holds.
- **Silence lapses.** A peer not heard for ``lapse_s`` is dropped with all its claims
  (:meth:`ClaimBook.expire`): the pieces are free for the others. An own claim whose predicted
  pick lies more than ``stale_after_s`` in the past is dropped too. A robot keeps the claim on
  a piece it took until then, so that ``stale_after_s`` must cover the time a piece takes to
  pass the robots downstream: until then it is in their queues.

Times are one clock for all robots (the sim clock, or synchronised wall time), in seconds.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from enum import StrEnum

__all__ = ['Announcement', 'Claim', 'ClaimBook', 'ClaimCounts', 'ClaimRefusal', 'HeardOutcome']


@dataclass(frozen=True)
class Claim:
    """One robot's claim on one piece.

    Attributes:
        robot_id: The claiming robot (its index along the line, 1 = most upstream).
        object_id: The piece.
        pick_t_s: When the robot predicts to grasp it (s).
        claimed_t_s: When the claim was made (s).
        committed: Its plan is about to start or running: no later claim takes the piece.
    """

    robot_id: int
    object_id: int
    pick_t_s: float
    claimed_t_s: float
    committed: bool = False

    @property
    def priority(self) -> tuple[bool, float, int]:
        """Lower wins a conflict: a committed claim, then the earlier predicted pick, then the
        lower robot id."""
        return (not self.committed, self.pick_t_s, self.robot_id)


@dataclass(frozen=True)
class Announcement:
    """What a robot sends: every claim it holds, stamped and numbered (also its heartbeat)."""

    robot_id: int
    stamp_s: float
    sequence: int
    claims: tuple[Claim, ...] = ()
    heard: tuple[tuple[int, int], ...] = ()
    """(peer robot id, the last sequence heard from it), one per live peer."""


class ClaimRefusal(StrEnum):
    """Why :meth:`ClaimBook.claim` refused."""

    HELD = 'held by another robot, with a claim this one does not beat'
    LISTENING = 'still listening for the line (the first lapse_s after start-up)'
    INVALID = 'not a valid claim (id or time not finite / negative)'


@dataclass(frozen=True)
class HeardOutcome:
    """What hearing one announcement did to this book.

    Attributes:
        lost: Own pieces a better claim in the announcement took (drop their plans).
        acknowledge: The announcement carried claims not heard before: announce soon, the
            peer waits for the acknowledgement to confirm them.
        ignored: The reason the announcement was not used ('' = used): one's own, out of
            order, or malformed.
    """

    lost: tuple[int, ...] = ()
    acknowledge: bool = False
    ignored: str = ''


@dataclass
class ClaimCounts:
    """What a book did, for the report (all counts since it was made)."""

    claimed: int = 0
    taken_over: int = 0
    """Claims that beat a peer's uncommitted claim on the piece (an earlier pick)."""
    refused: int = 0
    lost: int = 0
    released: int = 0
    expired: int = 0
    """Own claims dropped because their predicted pick lay ``stale_after_s`` in the past."""
    peers_lapsed: int = 0
    claims_lapsed: int = 0
    """Claims of lapsed peers that this book dropped with them."""
    announcements_ignored: int = 0


@dataclass
class _Peer:
    heard_t_s: float
    stamp_s: float
    sequence: int
    acked: int
    """The last of this book's sequence numbers the peer said it heard."""
    claims: dict[int, Claim] = field(default_factory=dict)


class ClaimBook:
    """One robot's view of the line's claims (its own, and every live peer's last announcement).

    Args:
        robot_id: This robot's id (distinct along the line, ≥ 0).
        lapse_s: A peer not heard for this long is gone, and its claims with it (> 0).
        started_s: When the robot started (s): it listens ``lapse_s`` before claiming.
        stale_after_s: An own claim whose predicted pick lies this far in the past is dropped
            (> 0): a plan ends seconds after its pick, so only a claim never released stays.
    """

    def __init__(self, robot_id: int, lapse_s: float, started_s: float = 0.0,
                 stale_after_s: float = 30.0) -> None:
        if robot_id < 0:
            raise ValueError(f'robot_id {robot_id}: must be ≥ 0')
        if not (math.isfinite(lapse_s) and lapse_s > 0.0):
            raise ValueError(f'lapse_s {lapse_s}: must be a finite number > 0')
        if not math.isfinite(started_s):
            raise ValueError(f'started_s {started_s}: must be finite')
        if not (math.isfinite(stale_after_s) and stale_after_s > 0.0):
            raise ValueError(f'stale_after_s {stale_after_s}: must be a finite number > 0')
        self.robot_id = robot_id
        self.lapse_s = lapse_s
        self.listening_until_s = started_s + lapse_s
        self.stale_after_s = stale_after_s
        self.counts = ClaimCounts()
        self._own: dict[int, Claim] = {}
        self._first_announced: dict[int, int] = {}
        """Own piece → the sequence of the first announcement that carried its claim."""
        self._peers: dict[int, _Peer] = {}
        self._sequence = 0

    # -- this robot's claims ---------------------------------------------------------------------

    def claim(self, object_id: int, pick_t_s: float, now_s: float) -> Claim | ClaimRefusal:
        """Claim ``object_id`` for a pick at ``pick_t_s`` (then send :meth:`announcement`).

        A piece this robot holds already gets the new pick time (a new plan for it), keeping
        the time it was first claimed and whether it is committed. A piece a live peer holds
        is refused unless this claim beats the peer's (see :meth:`pick_before`).
        """
        if object_id < 0 or not (math.isfinite(pick_t_s) and math.isfinite(now_s)):
            self.counts.refused += 1
            return ClaimRefusal.INVALID
        if now_s < self.listening_until_s:
            self.counts.refused += 1
            return ClaimRefusal.LISTENING
        previous = self._own.get(object_id)
        claimed_t_s = previous.claimed_t_s if previous is not None else now_s
        claim = Claim(self.robot_id, object_id, float(pick_t_s), float(claimed_t_s),
                      previous is not None and previous.committed)
        best = self._best_of_others(now_s).get(object_id)
        if best is not None and best.priority < claim.priority:
            self.counts.refused += 1
            return ClaimRefusal.HELD
        self._own[object_id] = claim
        if previous is None:
            self.counts.claimed += 1
            self.counts.taken_over += best is not None
        return claim

    def commit(self, object_id: int) -> bool:
        """Mark the claim on ``object_id`` committed (its plan is about to start): no later
        claim takes it. False when this robot does not hold it (then send
        :meth:`announcement` only when True)."""
        claim = self._own.get(object_id)
        if claim is None or claim.committed:
            return False
        self._own[object_id] = dataclasses.replace(claim, committed=True)
        return True

    def release(self, object_id: int) -> bool:
        """Give up ``object_id`` (its plan failed, was cancelled or ended); False if not held."""
        if self._drop(object_id) is None:
            return False
        self.counts.released += 1
        return True

    def holds(self, object_id: int) -> bool:
        return object_id in self._own

    @property
    def own_claims(self) -> tuple[Claim, ...]:
        return tuple(sorted(self._own.values(), key=lambda c: c.object_id))

    def confirmed(self, object_id: int, now_s: float) -> bool:
        """True when this robot holds ``object_id`` and every live peer has acknowledged an
        announcement that carried the claim (without a better one): it is safe to grasp."""
        first = self._first_announced.get(object_id)
        if object_id not in self._own or first is None:
            return False
        return all(peer.acked >= first for peer in self._live_peers(now_s).values())

    def announcement(self, now_s: float) -> Announcement:
        """The announcement to send now: every claim held, the last sequence heard from each
        live peer, and the next sequence number."""
        self._sequence += 1
        for object_id in self._own:
            self._first_announced.setdefault(object_id, self._sequence)
        heard = tuple((robot, peer.sequence)
                      for robot, peer in sorted(self._live_peers(now_s).items()))
        return Announcement(self.robot_id, float(now_s), self._sequence, self.own_claims,
                            heard)

    # -- the others ------------------------------------------------------------------------------

    def hear(self, announcement: Announcement, now_s: float) -> HeardOutcome:
        """Take in a peer's announcement; return the own pieces that a better claim took."""
        reason = self._unusable(announcement)
        if reason:
            self.counts.announcements_ignored += 1
            return HeardOutcome(ignored=reason)
        peer = self._peers.get(announcement.robot_id)
        # Ordered by stamp, then sequence: a restarted robot counts from 1 again, later.
        if peer is not None and ((announcement.stamp_s, announcement.sequence)
                                 <= (peer.stamp_s, peer.sequence)):
            self.counts.announcements_ignored += 1
            return HeardOutcome(ignored=f'out of order (sequence {announcement.sequence} at '
                                        f'{announcement.stamp_s:.3f} s after {peer.sequence} '
                                        f'at {peer.stamp_s:.3f} s)')
        claims = {c.object_id: c for c in announcement.claims}
        acked = dict(announcement.heard).get(self.robot_id, 0)
        news = peer is None or any(c not in peer.claims for c in claims)
        self._peers[announcement.robot_id] = _Peer(now_s, announcement.stamp_s,
                                                   announcement.sequence, acked, claims)
        lost = tuple(sorted(object_id for object_id, own in self._own.items()
                            if object_id in claims
                            and claims[object_id].priority < own.priority))
        for object_id in lost:
            self._drop(object_id)
        self.counts.lost += len(lost)
        return HeardOutcome(lost=lost, acknowledge=news and bool(claims))

    def expire(self, now_s: float) -> tuple[int, ...]:
        """Drop the peers not heard for ``lapse_s`` (and their claims) and own claims gone
        stale; return the robot ids that lapsed."""
        lapsed = tuple(sorted(robot for robot, peer in self._peers.items()
                              if now_s - peer.heard_t_s > self.lapse_s))
        for robot in lapsed:
            self.counts.claims_lapsed += len(self._peers.pop(robot).claims)
        self.counts.peers_lapsed += len(lapsed)
        stale = [object_id for object_id, claim in self._own.items()
                 if now_s - claim.pick_t_s > self.stale_after_s]
        for object_id in stale:
            self._drop(object_id)
        self.counts.expired += len(stale)
        return lapsed

    def held_by_others(self, object_id: int, now_s: float) -> bool:
        """Whether a live peer holds ``object_id``."""
        return any(object_id in peer.claims for peer in self._live_peers(now_s).values())

    def committed_by_others(self, now_s: float) -> frozenset[int]:
        """Every piece a live peer holds with a committed claim (plan for none of them)."""
        return frozenset(o for o, c in self._best_of_others(now_s).items() if c.committed)

    def pick_before(self, now_s: float) -> dict[int, float]:
        """The pieces live peers hold without committing, each with the predicted pick time
        (s) this robot's claim must come before to take it (a tie goes to the lower id, so a
        tie is left out: a plan must pick strictly sooner)."""
        return {o: c.pick_t_s for o, c in self._best_of_others(now_s).items()
                if not c.committed}

    def holder(self, object_id: int, now_s: float) -> Claim | None:
        """The winning claim on ``object_id`` as this book sees it (None = free)."""
        claims = [peer.claims[object_id] for peer in self._live_peers(now_s).values()
                  if object_id in peer.claims]
        if object_id in self._own:
            claims.append(self._own[object_id])
        return min(claims, key=lambda c: c.priority, default=None)

    @property
    def peers(self) -> tuple[int, ...]:
        """The robot ids heard and not lapsed (as of the last :meth:`expire`)."""
        return tuple(sorted(self._peers))

    # -- internals -------------------------------------------------------------------------------

    def _drop(self, object_id: int) -> Claim | None:
        self._first_announced.pop(object_id, None)
        return self._own.pop(object_id, None)

    def _best_of_others(self, now_s: float) -> dict[int, Claim]:
        """The winning claim of the live peers on each piece they hold."""
        best: dict[int, Claim] = {}
        for peer in self._live_peers(now_s).values():
            for object_id, claim in peer.claims.items():
                if object_id not in best or claim.priority < best[object_id].priority:
                    best[object_id] = claim
        return best

    def _live_peers(self, now_s: float) -> dict[int, _Peer]:
        """The peers heard within ``lapse_s`` of ``now_s``, by robot id."""
        return {robot: peer for robot, peer in self._peers.items()
                if now_s - peer.heard_t_s <= self.lapse_s}

    def _unusable(self, announcement: Announcement) -> str:
        if announcement.robot_id == self.robot_id:
            return 'own announcement'
        if announcement.robot_id < 0 or not math.isfinite(announcement.stamp_s):
            return f'malformed (robot {announcement.robot_id}, stamp {announcement.stamp_s})'
        for claim in announcement.claims:
            if (claim.robot_id != announcement.robot_id or claim.object_id < 0
                    or not math.isfinite(claim.pick_t_s)
                    or not math.isfinite(claim.claimed_t_s)):
                return f'malformed claim {claim}'
        return ''
