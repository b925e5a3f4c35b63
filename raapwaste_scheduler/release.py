"""Release in passing: where a piece let go by a moving tool lands, and when the tool may let go.

A cup that vents (or fingers that open) while the transfer still decelerates towards the
place configuration saves the dwell at rest above the bin. The piece leaves the gripper some
time after the command, with the tool's velocity at that instant, and falls freely; it must
enter the bin's opening whole. The test is conservative in every unknown:

* the piece's lowest point hangs anywhere from 0 to :data:`~raapwaste_robots.cell_check.
  LARGEST_PIECE_M` below the TCP (the lower it hangs, the shorter its fall and its flight:
  both ends are tested), and the piece reaches half that size each side, as the cell check
  assumes at rest;
* its lowest point must cross the rim's plane inside the opening less that half width, so the
  whole piece is over the opening when it reaches the rim (above the rim nothing of the bin
  is in its way: the walls end there);
* the piece leaves at any instant the gripper model allows after the command
  (:attr:`~raapwaste_robots.model.GripperModel.letting_go_s`: fingers as they part, a cup
  once vented), give or take ``tolerance_s`` (the sim applies a command at its physics step;
  a controller at its I/O cycle).

Drag and spin are ignored; a piece released at rest above a checked place configuration
always passes, so a release at the transfer's end (the old plan) is the fallback.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from raapwaste_robots.cell_check import LARGEST_PIECE_M
from raapwaste_robots.model import CellDescription, RobotModel
from raapwaste_scheduler.records import FloatArray
from raapwaste_scheduler.trajectory import JointSamples

GRAVITY_MPS2 = 9.81
_FK_STEP_S = 1e-3
"""Time step of the finite difference that gives the TCP's velocity from the joints'."""
_DETACH_STEP_S = 0.01
"""Largest step between two detach times tested for one release command."""


@dataclass(frozen=True, eq=False)
class Opening:
    """A bin's opening: ``conveyor_T_rim`` (the rim's centre, z up) and its inner size (x, y)
    in the rim's frame, m."""

    conveyor_T_rim: FloatArray
    size_m: FloatArray

    @classmethod
    def of(cls, cell: CellDescription, name: str) -> Opening:
        return cls(np.asarray(cell.bins[name], dtype=float), cell.bin_opening_m(name))


def landing_offset_m(opening: Opening, position_m: FloatArray, velocity_mps: FloatArray,
                     hang_m: float = LARGEST_PIECE_M) -> FloatArray | None:
    """Where, in the rim's frame (x, y from its centre), the lowest point of a piece released
    at TCP ``position_m`` with ``velocity_mps`` (conveyor frame) crosses the rim's plane; None
    when that point starts below the plane (it would hit the bin's side)."""
    rim = opening.conveyor_T_rim
    up = rim[:3, 2]
    height = float(up @ (np.asarray(position_m) - rim[:3, 3])) - hang_m
    if height < 0.0:
        return None
    v_up = float(up @ velocity_mps)
    fall_s = (v_up + math.sqrt(v_up * v_up + 2.0 * GRAVITY_MPS2 * height)) / GRAVITY_MPS2
    # a free fall along -z of the conveyor frame; the rim is level (the cell check says so),
    # so the point's height does not move it in the rim's x, y
    landing = np.asarray(position_m, dtype=float) + np.asarray(velocity_mps) * fall_s
    return (rim[:3, :3].T @ (landing - rim[:3, 3]))[:2]


def lands_inside(opening: Opening, position_m: FloatArray, velocity_mps: FloatArray,
                 hangs_m: tuple[float, ...] = (0.0, LARGEST_PIECE_M),
                 reach_m: float = LARGEST_PIECE_M / 2) -> bool:
    """True when the whole piece (``reach_m`` from its lowest point across) enters the
    opening however far below the TCP it hangs, of ``hangs_m`` (the ends of the range: the
    landing point moves monotonically with the hang; see :func:`landing_offset_m`)."""
    for hang_m in hangs_m:
        offset = landing_offset_m(opening, position_m, velocity_mps, hang_m)
        if offset is None or bool(np.any(np.abs(offset) > opening.size_m / 2 - reach_m)):
            return False
    return True


def tcp_state(robot: RobotModel, samples: JointSamples, t_s: float
              ) -> tuple[FloatArray, FloatArray]:
    """The TCP's position and velocity (conveyor frame) at ``t_s`` along ``samples`` (joint
    states interpolated linearly between samples; held at the last one after the end)."""
    t = min(max(t_s, 0.0), samples.duration_s)
    q = np.array([np.interp(t, samples.t_s, samples.q[:, j]) for j in range(samples.q.shape[1])])
    qd = np.array([np.interp(t, samples.t_s, samples.qd[:, j])
                   for j in range(samples.qd.shape[1])])
    if t >= samples.duration_s:
        qd = np.zeros_like(qd)  # the arm holds the last point
    ahead = robot.fk(q + qd * _FK_STEP_S)[:3, 3]
    behind = robot.fk(q - qd * _FK_STEP_S)[:3, 3]
    return robot.fk(q)[:3, 3], (ahead - behind) / (2.0 * _FK_STEP_S)


def release_command_s(robot: RobotModel, transfer: JointSamples, opening: Opening,
                      let_go_s: tuple[float, float], tolerance_s: float,
                      enough_s: float = -math.inf) -> float:
    """The earliest sample time along ``transfer`` (a motion that ends at rest above the bin)
    at which the release may be commanded: the piece, let go anywhere from ``let_go_s[0]`` to
    ``let_go_s[1]`` after the command, ± the tolerance, lands inside ``opening`` for that
    sample and every later one. The transfer's end when no earlier sample does (a release at
    rest, as without release in passing).

    The search stops at the first such sample at or before ``enough_s``: what needs only to
    know whether the command can come that early (the gripper's dwell after the transfer is
    then none) gets a later sample than the earliest."""
    end_s = transfer.duration_s
    low, high = let_go_s[0] - tolerance_s, let_go_s[1] + tolerance_s
    after = np.linspace(low, high, max(3, math.ceil((high - low) / _DETACH_STEP_S) + 1))
    best = end_s
    for t_cmd in transfer.t_s[::-1][1:]:
        detach = float(t_cmd) + after
        moving = detach[detach < end_s]  # a piece let go at rest above the bin lands inside
        if not all(lands_inside(opening, *tcp_state(robot, transfer, float(t))) for t in moving):
            break
        best = float(t_cmd)
        if best <= enough_s:
            break
    return best
