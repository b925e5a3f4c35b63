"""The common gripper interface and the paper's attach rules, as pure logic.

One interface for both grippers (DESIGN.md): a finger gripper takes an *opening setpoint* (m),
a vacuum gripper a *target pressure* (Pa relative to atmosphere; 0 = off, e.g. -60 kPa = on).

Attach rules (the paper's geometric constraints; nothing is simulated at the contact level):

* Vacuum: while suction is on, an object attaches when the cup touches it (TCP within
  ``contact_margin_m`` of its surface), their centres are close in the belt plane (xy offset
  ≤ ``vacuum_centre_tolerance_m``) and the cup points down within the tilt tolerance.
* Finger, a parallel gripper: the two pads close symmetrically along the TCP's x axis at a
  constant speed (full stroke in ``close_time_s``). Each pad is ``pad_width_m`` wide (TCP y)
  and reaches ``pad_length_m`` up from the fingertip (TCP -z); the gripper model
  (``config/robots/grippers.yaml``) is the one source of these. What the pads can squeeze is
  the piece's section through the pad slab, its extent along x there (:func:`pad_contact`).
  When a grasp begins, that section must lie inside the opening: a piece reaching past a pad
  means the finger came down on it (a miss). Closing, the first pad to touch pushes the piece
  until the other touches: the piece is held when the opening has come down to the section's
  width and the piece's centre lies between the pads (within their width across the closing
  axis, and not above their top), so the squeeze from both sides runs through it; a piece
  squeezed off its centre turns out of the pads (a miss). Only a grasp command starts a grasp
  attempt; a pre-shape or release command only moves the fingers.
* Otherwise the attempt is a miss: when suction goes off / the fingers open again with nothing
  attached, the gripper reports a miss on the nearest object within ``approach_radius_m``,
  with the reason the rule gave for it.

The physics part (a fixed constraint, collision filtering) is done by the host, the world,
through the :class:`GripperHost` protocol.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from enum import Enum
from typing import Protocol

import numpy as np
from scipy.optimize import linprog

from raapwaste_robots.model import GripperKind, GripperModel
from raapwaste_sim.config import GripperSimConfig
from raapwaste_sim.errors import SimError
from raapwaste_sim.events import ObjectSnapshot
from raapwaste_sim.trajectory import FloatArray


class GripperCommandError(SimError, ValueError):
    """A command that does not fit the gripper (wrong kind, out of range, not finite)."""


@dataclass(frozen=True)
class GripperCommand:
    """A setpoint: ``opening_m`` for a finger gripper, ``pressure_pa`` for a vacuum gripper.

    ``grasp``: a finger command that closes to grasp (a grasp attempt, a miss when nothing is
    held at its end), not one that only moves the fingers (pre-shape, release).
    """

    opening_m: float | None = None
    pressure_pa: float | None = None
    grasp: bool = False

    @staticmethod
    def finger(opening_m: float, grasp: bool = False) -> GripperCommand:
        return GripperCommand(opening_m=opening_m, grasp=grasp)

    @staticmethod
    def vacuum(pressure_pa: float) -> GripperCommand:
        return GripperCommand(pressure_pa=pressure_pa)


@dataclass(frozen=True)
class GripperState:
    """What the gripper's sensors report (and what it really holds, for ground truth)."""

    kind: GripperKind
    opening_m: float
    pressure_pa: float
    held_object_id: int  # -1: nothing
    moving: bool


class GripperEventKind(Enum):
    ATTACHED = 'attached'
    DETACHED = 'detached'
    MISSED = 'missed'


@dataclass(frozen=True)
class GripperEvent:
    kind: GripperEventKind
    object_id: int
    detail: str = ''


class GripperHost(Protocol):
    """What the gripper needs from the world (the world implements it with pybullet)."""

    def tcp_pose(self) -> FloatArray:
        """``conveyor_T_tcp`` now."""
        ...

    def object_snapshots(self) -> Sequence[ObjectSnapshot]:
        """Every object on or above the belt (held ones included)."""
        ...

    def surface_distance(self, object_id: int, point_m: Sequence[float] | FloatArray,
                         max_distance_m: float) -> float:
        """Distance from ``point_m`` to the object's surface, inf beyond ``max_distance_m``."""
        ...

    def attach(self, object_id: int) -> None: ...

    def detach(self, object_id: int) -> None: ...


def vacuum_attach_ok(conveyor_T_tcp: FloatArray, centre_m: Sequence[float] | FloatArray,
                     surface_distance_m: float, config: GripperSimConfig) -> tuple[bool, str]:
    """The vacuum rule: contact, centres close in xy, cup pointing down. Returns (ok, why not)."""
    if surface_distance_m > config.contact_margin_m:
        return False, f'no contact ({surface_distance_m:.4f} m)'
    offset = math.hypot(centre_m[0] - conveyor_T_tcp[0, 3], centre_m[1] - conveyor_T_tcp[1, 3])
    if offset > config.vacuum_centre_tolerance_m:
        return False, f'centre offset {offset:.4f} m > {config.vacuum_centre_tolerance_m} m'
    tilt = math.degrees(math.acos(float(np.clip(-conveyor_T_tcp[2, 2], -1.0, 1.0))))
    if tilt > config.vacuum_tilt_tolerance_deg:
        return False, f'cup tilted {tilt:.1f} deg'
    return True, ''


@dataclass(frozen=True)
class PadContact:
    """A piece's section through the pad slab, in the TCP frame (m).

    Attributes:
        low_m: Its least x (the closing axis).
        high_m: Its greatest x.
        centre_m: The piece's centre (its body origin) in the TCP frame.
    """

    low_m: float
    high_m: float
    centre_m: tuple[float, float, float]

    @property
    def width_m(self) -> float:
        """What the pads close on: the section's extent along the closing axis."""
        return self.high_m - self.low_m


def pad_contact(conveyor_T_tcp: FloatArray, obj: ObjectSnapshot,
                model: GripperModel) -> PadContact | None:
    """Where the piece meets the slab the pads sweep when they close, or None when it does not
    reach between them.

    The slab: ``|y| <= pad_width_m / 2`` and ``-pad_length_m <= z <= 0`` in the TCP frame. The
    piece is its convex hull, so its section's extent along x is a small linear programme over
    the hull's vertices (exact, where a vertex test misses a box whose corners lie outside the
    slab though its faces cross it).
    """
    tcp_T_object = np.linalg.inv(conveyor_T_tcp) @ obj.conveyor_T_object
    p = obj.vertices_m @ tcp_T_object[:3, :3].T + tcp_T_object[:3, 3]
    half_w, length = model.pad_width_m / 2.0, model.pad_length_m
    if (p[:, 1].min() > half_w or p[:, 1].max() < -half_w or p[:, 2].min() > 0.0
            or p[:, 2].max() < -length):
        return None  # the hull's bounding box misses the slab
    # point = p.T @ lam, lam >= 0, sum(lam) = 1; the slab as bounds on its y and z
    a_ub = np.vstack([p[:, 1], -p[:, 1], p[:, 2], -p[:, 2]])
    b_ub = np.array([half_w, half_w, 0.0, length])
    a_eq, b_eq = np.ones((1, len(p))), np.ones(1)
    ends = []
    for sign in (1.0, -1.0):
        res = linprog(sign * p[:, 0], A_ub=a_ub, b_ub=b_ub, A_eq=a_eq, b_eq=b_eq,
                      bounds=(0.0, None), method='highs')
        if res.status != 0:
            return None  # infeasible: the hull does not cross the slab
        ends.append(sign * float(res.fun))
    centre = tcp_T_object[:3, 3]
    return PadContact(ends[0], ends[1], (float(centre[0]), float(centre[1]), float(centre[2])))


def squeeze_refusal(contact: PadContact, opening_m: float, model: GripperModel) -> str:
    """Why closing from ``opening_m`` on this piece would not hold it ('' when it would)."""
    half = opening_m / 2.0 + 1e-4  # the pads' inner faces, with round-off
    if contact.low_m < -half or contact.high_m > half:
        return (f'a finger came down on the piece (section {contact.low_m:+.4f} .. '
                f'{contact.high_m:+.4f} m, opening {opening_m:.4f} m)')
    if contact.width_m < model.opening_min_m:
        return f'piece section {contact.width_m:.4f} m below the closed opening'
    _, cy, cz = contact.centre_m
    if abs(cy) > model.pad_width_m / 2.0:
        return (f'piece centre {abs(cy) * 1e3:.1f} mm beside the pads (half width '
                f'{model.pad_width_m * 500.0:.1f} mm): squeezed off its centre')
    if cz < -model.pad_length_m:
        return (f'piece centre {(-cz - model.pad_length_m) * 1e3:.1f} mm above the pads: '
                'squeezed below its centre')
    return ''


class SimGripper:
    """A simulated gripper following the common interface.

    Args:
        model: The gripper (kind, opening range, actuation times, cup radius).
        config: Attach-rule tolerances.
    """

    def __init__(self, model: GripperModel, config: GripperSimConfig) -> None:
        self._kind = model.kind
        self._model = model
        self._config = config
        self._opening = model.opening_max_m
        self._opening_target = model.opening_max_m
        self._pressure_target = 0.0
        self._release_timer_s = 0.0
        self._held = -1
        self._episode = False  # a grasp attempt is in progress
        self._episode_attached = False
        self._nearest: tuple[float, int] = (math.inf, -1)
        self._miss_reason = ''  # the finger rule's last word on the attempt
        self._grasp_opening_m = self._opening

    @property
    def kind(self) -> GripperKind:
        return self._kind

    @property
    def model(self) -> GripperModel:
        return self._model

    @property
    def held_object_id(self) -> int:
        return self._held

    def state(self) -> GripperState:
        suction = self._pressure_target <= self._config.vacuum_on_below_pa
        # An open cup only reaches a tenth of the target: the sensor tells a seal from a miss.
        pressure = self._pressure_target if self._held >= 0 or not suction else (
            0.1 * self._pressure_target)
        return GripperState(self._kind, self._opening, pressure, self._held,
                            moving=abs(self._opening - self._opening_target) > 1e-6)

    def check(self, command: GripperCommand) -> float:
        """The command's setpoint (pressure, Pa, or opening, m) if it fits this gripper.

        Raises:
            GripperCommandError: The command does not fit this gripper or is out of range.
        """
        if self._kind is GripperKind.VACUUM:
            value = command.pressure_pa
            # Positive pressure is a blow-off: a release, as venting to ambient.
            if value is None or not math.isfinite(value) or value < -101_325.0:
                raise GripperCommandError(
                    f'vacuum gripper needs a finite pressure_pa >= -101325 Pa, got {command!r}')
            return value
        value = command.opening_m
        if value is None or not math.isfinite(value) or value < 0.0:
            raise GripperCommandError(
                f'finger gripper needs a finite opening_m >= 0, got {command!r}')
        return value

    def command(self, command: GripperCommand) -> None:
        """Set the opening (finger) or target pressure (vacuum).

        Raises:
            GripperCommandError: The command does not fit this gripper or is out of range.
        """
        value = self.check(command)
        if self._kind is GripperKind.VACUUM:
            self._pressure_target = min(value, 0.0)
            if value <= self._config.vacuum_on_below_pa:
                self._start_episode()
            else:
                self._release_timer_s = self._model.open_time_s
            return
        value = min(value, self._model.opening_max_m)  # the stroke saturates, as a real one
        if command.grasp and value < self._opening - 1e-9 and self._held < 0:
            self._start_episode()
        self._opening_target = value

    def update(self, dt_s: float, host: GripperHost) -> list[GripperEvent]:
        """Advance actuation by ``dt_s``; attach, release or report a miss."""
        events: list[GripperEvent] = []
        if self._kind is GripperKind.VACUUM:
            self._update_vacuum(dt_s, host, events)
        else:
            self._update_finger(dt_s, host, events)
        return events

    # -- internals -----------------------------------------------------------------------------

    def _start_episode(self) -> None:
        if not self._episode:
            self._episode, self._episode_attached = True, False
            self._nearest = (math.inf, -1)
            self._miss_reason = ''
            self._grasp_opening_m = self._opening  # where the fingers began to close

    def _end_episode(self, events: list[GripperEvent]) -> None:
        if self._episode and not self._episode_attached:
            why = self._miss_reason or 'nothing between the pads'
            events.append(GripperEvent(GripperEventKind.MISSED, self._nearest[1],
                                       f'grasp attempt ended with nothing attached: {why}'))
        self._episode = False

    def _track_nearest(self, tcp: FloatArray, objects: Sequence[ObjectSnapshot]) -> None:
        for obj in objects:
            d = float(np.linalg.norm(obj.conveyor_T_object[:3, 3] - tcp[:3, 3]))
            if d <= self._config.approach_radius_m and d < self._nearest[0]:
                self._nearest = (d, obj.object_id)

    def _attach(self, object_id: int, host: GripperHost, events: list[GripperEvent]) -> None:
        host.attach(object_id)
        self._held, self._episode_attached = object_id, True
        events.append(GripperEvent(GripperEventKind.ATTACHED, object_id))

    def _release(self, host: GripperHost, events: list[GripperEvent]) -> None:
        if self._held >= 0:
            host.detach(self._held)
            events.append(GripperEvent(GripperEventKind.DETACHED, self._held))
            self._held = -1
        self._end_episode(events)

    def _update_vacuum(self, dt_s: float, host: GripperHost,
                       events: list[GripperEvent]) -> None:
        on = self._pressure_target <= self._config.vacuum_on_below_pa
        if not on:
            if self._episode or self._held >= 0:
                self._release_timer_s -= dt_s
                if self._release_timer_s <= 0.0:
                    self._release(host, events)
            return
        if self._held >= 0:
            return
        tcp = host.tcp_pose()
        objects = host.object_snapshots()
        self._track_nearest(tcp, objects)
        for obj in objects:
            centre = obj.conveyor_T_object[:3, 3]
            if np.linalg.norm(centre[:2] - tcp[:2, 3]) > self._config.approach_radius_m:
                continue
            dist = host.surface_distance(obj.object_id, tcp[:3, 3],
                                         self._config.contact_margin_m)
            if vacuum_attach_ok(tcp, centre, dist, self._config)[0]:
                self._attach(obj.object_id, host, events)
                return

    def _update_finger(self, dt_s: float, host: GripperHost,
                       events: list[GripperEvent]) -> None:
        model = self._model
        target = self._opening_target
        if target > self._opening + 1e-9:  # opening: release at once, then move
            if self._held >= 0 or self._episode:
                self._release(host, events)
            open_step = model.stroke_m / max(model.open_time_s, 1e-6) * dt_s
            self._opening = min(target, self._opening + open_step)
            return
        if target >= self._opening - 1e-9 or self._held >= 0:
            return
        new_opening = max(target, self._opening - model.stroke_m /
                          max(model.close_time_s, 1e-6) * dt_s)
        if not self._episode:  # a pre-shape: the fingers only move
            self._opening = new_opening
            return
        tcp = host.tcp_pose()
        objects = host.object_snapshots()
        self._track_nearest(tcp, objects)
        for obj in objects:
            if np.linalg.norm(obj.conveyor_T_object[:3, 3] - tcp[:3, 3]) > \
                    self._config.approach_radius_m:
                continue
            contact = pad_contact(tcp, obj, model)
            if contact is None or new_opening > contact.width_m:
                continue  # not between the pads, or both pads not yet on it
            why = squeeze_refusal(contact, self._grasp_opening_m, model)
            if why:
                self._miss_reason = f'piece {obj.object_id}: {why}'
                continue
            self._opening = self._opening_target = contact.width_m
            self._attach(obj.object_id, host, events)
            return
        self._opening = new_opening
