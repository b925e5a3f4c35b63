"""The clairvoyant bound's solver is exact: it equals brute force on small random streams."""

from __future__ import annotations

import math

import numpy as np
import pytest

from raapwaste_scheduler.clairvoyant import PickOption, max_sorted


def brute_force(options: list[PickOption], transfer_s: list[list[float]], pause_s: float,
                start_rest: int = 0, start_s: float = 0.0) -> int:
    """Every order of picks of distinct pieces, each from the rest state the previous one ended
    at (or one a move away, moves chained), tried."""
    rests = len(transfer_s)

    def moves_from(r: int, free_s: float) -> dict[int, float]:
        reach = {r: free_s}
        changed = True
        while changed:
            changed = False
            for a, t in list(reach.items()):
                for b in range(rests):
                    arrive = t + transfer_s[a][b]
                    if b != a and arrive < reach.get(b, math.inf):
                        reach[b], changed = arrive, True
        return reach

    def best(r: int, free_s: float, used: frozenset[int]) -> int:
        top = 0
        at = moves_from(r, free_s)
        for o in options:
            if o.piece in used:
                continue
            if any(t <= o.latest_start_s[s] for s, t in at.items()):
                top = max(top, 1 + best(o.rest, o.free_s + pause_s, used | {o.piece}))
        return top

    return best(start_rest, start_s + pause_s, frozenset())


def random_stream(rng: np.random.Generator, pieces: int, long_windows: bool
                  ) -> tuple[list[PickOption], list[list[float]], float]:
    """Pieces with windows of grid options; short cycles against long windows make a piece
    pickable twice over in the relaxed graph, which the solver must refuse."""
    options = []
    for piece in range(pieces):
        t0 = float(rng.uniform(0.0, 12.0))
        step = 0.5 if long_windows else 0.2
        for j in range(int(rng.integers(1, 8 if long_windows else 5))):
            t = t0 + step * j
            rest = int(rng.integers(1, 3))
            latest = tuple(-math.inf if rng.random() < 0.15 else
                           t - float(rng.uniform(0.2, 1.5)) for _ in range(3))
            if max(latest) == -math.inf:
                continue
            cycle = float(rng.uniform(0.2, 0.8)) if long_windows else float(rng.uniform(0.5, 2.5))
            options.append(PickOption(piece, t, rest, t + cycle, latest))
    to_home = [0.0, float(rng.uniform(0.1, 0.8)), float(rng.uniform(0.1, 0.8))]
    transfer = [[0.0 if a == b else (to_home[a] if b == 0 else math.inf) for b in range(3)]
                for a in range(3)]
    return options, transfer, float(rng.choice([0.0, 0.15]))


@pytest.mark.parametrize('seed', range(40))
def test_the_solver_equals_brute_force_on_small_streams(seed: int) -> None:
    rng = np.random.default_rng(seed)
    options, transfer, pause = random_stream(rng, int(rng.integers(2, 7)), seed % 2 == 1)
    solution = max_sorted(options, transfer, pause)
    assert solution.count == brute_force(options, transfer, pause)


@pytest.mark.parametrize('seed', range(10))
def test_the_schedule_is_feasible_and_sorts_each_piece_once(seed: int) -> None:
    rng = np.random.default_rng(100 + seed)
    options, transfer, pause = random_stream(rng, 6, True)
    solution = max_sorted(options, transfer, pause)
    assert len(solution.picks) == solution.count
    assert len({o.piece for o in solution.picks}) == solution.count
    rest, free_s = 0, pause
    for o in solution.picks:
        home = free_s + transfer[rest][0]
        assert free_s <= o.latest_start_s[rest] or home <= o.latest_start_s[0]
        rest, free_s = o.rest, o.free_s + pause


def test_a_piece_with_a_long_window_is_sorted_once() -> None:
    """Two options of one piece, one cycle apart: the relaxed graph's longest path takes both;
    the bound counts the piece once."""
    a = PickOption(7, 1.0, 1, 1.5, (0.0, 0.5))
    b = PickOption(7, 3.0, 1, 3.5, (2.0, 2.5))
    transfer = [[0.0, math.inf], [0.2, 0.0]]
    assert max_sorted([a, b], transfer).count == 1


def test_a_pick_out_of_reach_of_the_start_is_not_counted() -> None:
    """The first plan starts pause_s after the start at home: a pick needing an earlier start
    is out of reach."""
    early = PickOption(1, 0.5, 1, 1.0, (0.1, -math.inf))
    transfer = [[0.0, math.inf], [0.3, 0.0]]
    assert max_sorted([early], transfer, pause_s=0.0).count == 1
    assert max_sorted([early], transfer, pause_s=0.15).count == 0


def test_an_inconsistent_option_is_refused() -> None:
    with pytest.raises(ValueError, match='latest start < pick <= end'):
        max_sorted([PickOption(1, 1.0, 0, 2.0, (1.5,))], [[0.0]])
