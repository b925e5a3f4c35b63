"""Objects riding the belt untouched move kinematically: the world's sleep and wake rules.

A piece lying still on the belt (its velocity the belt's, no spin) with nothing near it moves
exactly as the belt does, so integrating it with contacts and the solver every step is wasted
work. After ``settle_s`` of stillness, with the robot, the TCP and every moving object at least
``sleep_margin_m`` away, the world makes it *riding*: a kinematic body (mass 0) at exactly the
belt velocity, which Bullet moves without contacts or solver work. It becomes dynamic again
(*woken*, its mass and belt velocity restored) as soon as the robot's links, the TCP or a moving
object come within ``wake_margin_m`` plus what they can travel before the next check, or it
nears the belt's end (so it falls off the end as before). The gap ``sleep_margin_m`` >
``wake_margin_m`` keeps a piece from toggling.

Pure numpy: the world gathers centres, radii and the robot's boxes and applies the decisions.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from raapwaste_sim.config import check_range

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class RidingConfig:
    """When pieces on the belt sleep (move kinematically) and wake.

    Attributes:
        enabled: False: every piece is always a dynamic body (the reference behaviour).
        check_period_steps: Physics steps between two sleep/wake checks.
        settle_s: A piece must be still this long before it sleeps.
        speed_tolerance_mps: Still: its velocity within this of the belt's.
        spin_tolerance_rad_s: Still: its angular speed below this.
        wake_margin_m: A sleeping piece wakes when anything moving comes this close (plus the
            distance that thing travels in two check periods).
        sleep_margin_m: A still piece sleeps only with everything moving this far away.
        end_margin_m: A sleeping piece wakes this far before its hull reaches the belt's end.
    """

    enabled: bool = True
    check_period_steps: int = 8
    settle_s: float = 0.1
    speed_tolerance_mps: float = 0.003
    spin_tolerance_rad_s: float = 0.03
    wake_margin_m: float = 0.06
    sleep_margin_m: float = 0.12
    end_margin_m: float = 0.05

    def __post_init__(self) -> None:
        check_range('riding.check_period_steps', self.check_period_steps, 1, 240)
        check_range('riding.settle_s', self.settle_s, 0.0, 10.0)
        check_range('riding.speed_tolerance_mps', self.speed_tolerance_mps, 0.0, 0.1)
        check_range('riding.spin_tolerance_rad_s', self.spin_tolerance_rad_s, 0.0, 1.0)
        check_range('riding.wake_margin_m', self.wake_margin_m, 0.0, 1.0)
        check_range('riding.sleep_margin_m', self.sleep_margin_m, self.wake_margin_m, 2.0)
        check_range('riding.end_margin_m', self.end_margin_m, 0.0, 1.0)

    def settle_checks(self, time_step_s: float) -> int:
        """Consecutive still checks that make ``settle_s``."""
        return max(1, math.ceil(self.settle_s / (self.check_period_steps * time_step_s) - 1e-9))


@dataclass(frozen=True)
class Wakers:
    """Everything that can disturb a piece, grown by how far it travels before the next check.

    Attributes:
        box_min_m: (M, 3) lower corners of axis-aligned boxes (the robot's links).
        box_max_m: (M, 3) upper corners.
        box_reach_m: (M,) how far each box may travel before the next check.
        centres_m: (K, 3) centres of spheres (the TCP, moving pieces).
        radii_m: (K,) their radii.
        reach_m: (K,) how far each sphere may travel before the next check.
    """

    box_min_m: FloatArray
    box_max_m: FloatArray
    box_reach_m: FloatArray
    centres_m: FloatArray
    radii_m: FloatArray
    reach_m: FloatArray


def gaps_m(centres_m: FloatArray, radii_m: FloatArray, wakers: Wakers) -> FloatArray:
    """Per piece (a sphere around its hull), the smallest gap to any waker less its reach.

    The pieces checked are riding or still ones, which disturb nothing: none is a waker.

    Args:
        centres_m: (N, 3) piece centres.
        radii_m: (N,) radius of each piece's bounding sphere.
        wakers: The boxes and spheres around.

    Returns:
        (N,) gaps (inf with no wakers).
    """
    gap = np.full(len(centres_m), np.inf)
    if len(centres_m) == 0:
        return gap
    c = centres_m[:, None, :]
    if len(wakers.box_min_m):
        # Per axis, how far the centre lies outside the box (0 inside its slab).
        d = np.maximum(np.maximum(wakers.box_min_m[None] - c, c - wakers.box_max_m[None]), 0.0)
        box_gap = np.sqrt((d * d).sum(axis=2)) - wakers.box_reach_m[None]
        gap = box_gap.min(axis=1) - radii_m
    if len(wakers.centres_m):
        d = c - wakers.centres_m[None]
        sphere_gap = np.sqrt((d * d).sum(axis=2)) - (wakers.radii_m + wakers.reach_m)[None]
        gap = np.minimum(gap, sphere_gap.min(axis=1) - radii_m)
    return gap


def is_still(velocity_mps: tuple[float, float, float], spin_rad_s: tuple[float, float, float],
             belt_speed_mps: float, config: RidingConfig) -> bool:
    """True when a piece moves with the belt: linear velocity (v, 0, 0), no spin."""
    tol = config.speed_tolerance_mps
    return (abs(velocity_mps[0] - belt_speed_mps) <= tol and abs(velocity_mps[1]) <= tol
            and abs(velocity_mps[2]) <= tol
            and math.sqrt(spin_rad_s[0] ** 2 + spin_rad_s[1] ** 2 + spin_rad_s[2] ** 2)
            <= config.spin_tolerance_rad_s)
