"""Sweep results as rows, their CSV, means per grid cell, and headless-vs-graph agreement.

Pure code: rows are flat dicts (one trial each, the CSV's columns); cells group them by robot,
rule and placement rate over the seeds.
"""

from __future__ import annotations

import csv
import math
from collections import defaultdict
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

COUNT_KEYS = ('spawned', 'detected', 'plan_executed', 'approached', 'grasped',
              'placed_correct', 'placed_wrong', 'missed', 'dropped', 'fell_off_belt',
              'pushed_into_bin', 'left_belt', 'on_belt_at_end', 'held_at_end')
COLUMNS = ('robot', 'gripper', 'rule', 'placement_rate_per_min', 'seed', 'duration_s', 'mode',
           'st_per_min', 'sr_pct', 'gs_pct', 'bound_per_min', 'efficiency', *COUNT_KEYS,
           'picked_twice', 'wall_s', 'real_time_factor', 'error')
BOUND_KEYS = ('bound_per_min', 'efficiency')
"""The clairvoyant bound of the trial's stream (/min) and the rule's ST over it (NaN when the
report has none)."""


def row_from_report(report: Mapping[str, Any], wall_s: float, error: str = '') -> dict[str, Any]:
    """One CSV row from a trial's report (headless or the metrics node's ``report.json``)."""
    trial, metrics, counts = report['trial'], report['metrics'], report['counts']
    run = report.get('run', {})
    bound = report.get('bound') or {}
    return {'robot': trial['robot'], 'gripper': trial['gripper'], 'rule': trial['rule'],
            'placement_rate_per_min': float(trial['placement_rate_per_min']),
            'seed': int(trial['seed']), 'duration_s': float(trial['duration_s']),
            'mode': report.get('mode', 'graph'),
            'st_per_min': float(metrics['sorting_throughput_per_min']),
            'sr_pct': float(metrics['sorting_ratio_pct']),
            'gs_pct': float(metrics['grasping_success_pct']),
            'bound_per_min': float(bound.get('per_min', math.nan)),
            'efficiency': _number(bound.get('efficiency')),
            **{k: int(counts[k]) for k in COUNT_KEYS},
            'picked_twice': int((report.get('line') or {}).get('picked_twice', 0)),
            'wall_s': wall_s,
            'real_time_factor': float(run.get('real_time_factor', math.nan)), 'error': error}


def _number(value: Any) -> float:
    return math.nan if value is None else float(value)


def failed_row(trial: Mapping[str, Any], mode: str, wall_s: float, error: str) -> dict[str, Any]:
    """A row for a trial that produced no report."""
    row: dict[str, Any] = {k: trial.get(k, '') for k in COLUMNS}
    row.update({'mode': mode, 'st_per_min': math.nan, 'sr_pct': math.nan, 'gs_pct': math.nan,
                'bound_per_min': math.nan, 'efficiency': math.nan, 'wall_s': wall_s,
                'real_time_factor': math.nan, 'error': error})
    for key in (*COUNT_KEYS, 'picked_twice'):
        row[key] = 0
    return row


def write_csv(rows: Iterable[Mapping[str, Any]], path: Path) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open('w', newline='') as handle:
        writer = csv.DictWriter(handle, fieldnames=COLUMNS)
        writer.writeheader()
        for row in rows:
            writer.writerow({k: row.get(k, '') for k in COLUMNS})


def read_csv(path: Path) -> list[dict[str, Any]]:
    """Rows back from :func:`write_csv` (numbers as numbers)."""
    rows = []
    with path.open(newline='') as handle:
        for raw in csv.DictReader(handle):
            row: dict[str, Any] = dict(raw)
            for key in ('placement_rate_per_min', 'duration_s', 'st_per_min', 'sr_pct',
                        'gs_pct', *BOUND_KEYS, 'wall_s', 'real_time_factor'):
                row[key] = float(raw[key]) if raw.get(key) not in ('', None) else math.nan
            for key in ('seed', *COUNT_KEYS, 'picked_twice'):
                row[key] = int(raw[key]) if raw.get(key) not in ('', None) else 0
            rows.append(row)
    return rows


@dataclass(frozen=True)
class Cell:
    """One grid cell (robot, rule, PR) over its seeds: means and sample standard deviations.

    With a single seed, ``*_sd`` is the counting noise of that trial instead: Poisson on the
    placed count for ST, binomial on the detected objects for SR.
    """

    robot: str
    rule: str
    placement_rate_per_min: float
    n: int
    st_mean: float
    st_sd: float
    sr_mean: float
    sr_sd: float
    gs_mean: float
    bound_mean: float = math.nan
    """The clairvoyant bound (/min), mean over the seeds (NaN: no trial has one)."""
    efficiency_mean: float = math.nan
    """ST over the bound, mean over the seeds' trials."""
    efficiency_sd: float = math.nan

    def as_dict(self) -> dict[str, Any]:
        return dict(self.__dict__)


def _mean_sd(values: Sequence[float]) -> tuple[float, float]:
    n = len(values)
    mean = sum(values) / n
    sd = math.sqrt(sum((v - mean) ** 2 for v in values) / (n - 1)) if n > 1 else math.nan
    return mean, sd


def cells(rows: Iterable[Mapping[str, Any]]) -> list[Cell]:
    """Rows without an error, grouped by robot, rule and PR (sorted)."""
    groups: dict[tuple[str, str, float], list[Mapping[str, Any]]] = defaultdict(list)
    for row in rows:
        if not row.get('error'):
            groups[(str(row['robot']), str(row['rule']),
                    float(row['placement_rate_per_min']))].append(row)
    out = []
    for (robot, rule, pr), group in sorted(groups.items()):
        st_mean, st_sd = _mean_sd([float(r['st_per_min']) for r in group])
        sr_mean, sr_sd = _mean_sd([float(r['sr_pct']) for r in group])
        gs_mean, _ = _mean_sd([float(r['gs_pct']) for r in group])
        if len(group) == 1:
            st_sd, sr_sd = _counting_noise(group[0])
        bound = [float(r.get('bound_per_min', math.nan)) for r in group]
        eff = [float(r.get('efficiency', math.nan)) for r in group]
        bound_mean = _mean_sd(bound)[0] if all(map(math.isfinite, bound)) else math.nan
        eff_mean, eff_sd = _mean_sd(eff) if all(map(math.isfinite, eff)) else (math.nan,
                                                                                math.nan)
        out.append(Cell(robot, rule, pr, len(group), st_mean, st_sd, sr_mean, sr_sd, gs_mean,
                        bound_mean, eff_mean, eff_sd))
    return out


def agreement(a_rows: Iterable[Mapping[str, Any]], b_rows: Iterable[Mapping[str, Any]],
              z: float = 2.0) -> list[dict[str, Any]]:
    """Per common cell, the difference of ST and SR between two sets of trials (e.g. headless
    and the full graph on the same seeds), and whether it lies within ``z`` combined standard
    errors (``within_noise``)."""
    b_by_key = {(c.robot, c.rule, c.placement_rate_per_min): c for c in cells(b_rows)}
    out = []
    for a in cells(a_rows):
        b = b_by_key.get((a.robot, a.rule, a.placement_rate_per_min))
        if b is None:
            continue
        row: dict[str, Any] = {'robot': a.robot, 'rule': a.rule,
                               'placement_rate_per_min': a.placement_rate_per_min,
                               'n_a': a.n, 'n_b': b.n}
        ok = True
        for name in ('st', 'sr'):
            ma, sa = getattr(a, f'{name}_mean'), getattr(a, f'{name}_sd')
            mb, sb = getattr(b, f'{name}_mean'), getattr(b, f'{name}_sd')
            se = math.sqrt((sa if math.isfinite(sa) else 0.0) ** 2 / a.n
                           + (sb if math.isfinite(sb) else 0.0) ** 2 / b.n)
            row.update({f'{name}_a': ma, f'{name}_b': mb, f'{name}_diff': ma - mb,
                        f'{name}_se': se})
            ok = ok and abs(ma - mb) <= z * se + 1e-9
        row['within_noise'] = ok
        out.append(row)
    return out


def _counting_noise(row: Mapping[str, Any]) -> tuple[float, float]:
    """One trial's counting noise: Poisson on the placed count (ST, /min), binomial on the
    detected objects (SR, %)."""
    minutes = float(row['duration_s']) / 60.0
    st = math.sqrt(max(int(row['placed_correct']), 1)) / minutes
    detected = max(int(row['detected']), 1)
    p = min(max(float(row['sr_pct']) / 100.0, 0.5 / detected), 1.0 - 0.5 / detected)
    return st, 100.0 * math.sqrt(p * (1.0 - p) / detected)


def paired(a_rows: Iterable[Mapping[str, Any]], b_rows: Iterable[Mapping[str, Any]],
           z: float = 2.0) -> dict[str, list[dict[str, Any]]]:
    """Trial-by-trial differences of two sets of trials on the same seeds (e.g. headless and
    the full graph), and per cell their mean with a noise estimate.

    ``pairs``: one row per (robot, rule, PR, seed) both sets ran: ST, SR and GS of each, their
    differences, and the counting noise of a difference (both trials' counting noise
    combined); ``within_noise`` when ST and SR differ by at most ``z`` of it.

    ``cells``: per cell, the mean differences, the spread across seeds of each set (sample
    standard deviations: the seed-to-seed noise) and of the paired differences, the standard
    error of the mean difference from the spreads across seeds (counting noise when a cell has
    one seed), and ``within_noise`` when both mean differences lie within ``z`` of it.
    """
    def key(r: Mapping[str, Any]) -> tuple[str, str, float, int]:
        return (str(r['robot']), str(r['rule']).lower(), float(r['placement_rate_per_min']),
                int(r['seed']))
    good_a = [r for r in a_rows if not r.get('error')]
    good_b = {key(r): r for r in b_rows if not r.get('error')}
    pairs = []
    for a in sorted(good_a, key=key):
        b = good_b.get(key(a))
        if b is None:
            continue
        (st_na, sr_na), (st_nb, sr_nb) = _counting_noise(a), _counting_noise(b)
        pair: dict[str, Any] = dict(zip(('robot', 'rule', 'placement_rate_per_min', 'seed'),
                                        key(a)))
        for name in ('st_per_min', 'sr_pct', 'gs_pct'):
            pair.update({f'{name}_a': float(a[name]), f'{name}_b': float(b[name]),
                         f'{name}_diff': float(a[name]) - float(b[name])})
        pair['st_noise'] = math.hypot(st_na, st_nb)
        pair['sr_noise'] = math.hypot(sr_na, sr_nb)
        pair['within_noise'] = (abs(pair['st_per_min_diff']) <= z * pair['st_noise'] + 1e-9
                                and abs(pair['sr_pct_diff']) <= z * pair['sr_noise'] + 1e-9)
        pairs.append(pair)
    groups: dict[tuple[str, str, float], list[dict[str, Any]]] = defaultdict(list)
    for pair in pairs:
        groups[(pair['robot'], pair['rule'], pair['placement_rate_per_min'])].append(pair)
    cell_rows = []
    for (robot, rule, pr), group in sorted(groups.items()):
        n = len(group)
        cell: dict[str, Any] = {'robot': robot, 'rule': rule, 'placement_rate_per_min': pr,
                                'n': n}
        ok = True
        for name, noise in (('st_per_min', 'st_noise'), ('sr_pct', 'sr_noise')):
            mean_a, sd_a = _mean_sd([p[f'{name}_a'] for p in group])
            mean_b, sd_b = _mean_sd([p[f'{name}_b'] for p in group])
            mean_d, sd_d = _mean_sd([p[f'{name}_diff'] for p in group])
            se = (math.sqrt((sd_a ** 2 + sd_b ** 2) / n) if n > 1
                  else group[0][noise])
            cell.update({f'{name}_a': mean_a, f'{name}_b': mean_b, f'{name}_diff': mean_d,
                         f'{name}_sd_a': sd_a, f'{name}_sd_b': sd_b, f'{name}_sd_diff': sd_d,
                         f'{name}_se': se})
            ok = ok and abs(mean_d) <= z * se + 1e-9
        cell['within_noise'] = ok
        cell_rows.append(cell)
    return {'pairs': pairs, 'cells': cell_rows}


def table(cell_list: Sequence[Cell]) -> str:
    """The ST/SR/GS table, one line per cell."""
    lines = [f"{'robot':<7}{'rule':<6}{'PR/min':>7}{'n':>3}{'ST/min':>9}{'±':>6}"
             f"{'SR %':>8}{'±':>6}{'GS %':>8}{'bound':>8}{'eff %':>7}"]
    def sd(v: float) -> str:
        return f'{v:6.2f}' if math.isfinite(v) else '     -'

    for c in cell_list:
        lines.append(f'{c.robot:<7}{c.rule:<6}{c.placement_rate_per_min:>7g}{c.n:>3}'
                     f'{c.st_mean:>9.2f}{sd(c.st_sd)}{c.sr_mean:>8.1f}{sd(c.sr_sd)}'
                     f'{c.gs_mean:>8.1f}{c.bound_mean:>8.2f}{100.0 * c.efficiency_mean:>7.1f}')
    return '\n'.join(lines)
