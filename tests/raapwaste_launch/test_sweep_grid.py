"""raapwaste sweep: a tiny headless grid writes the CSV (with the clairvoyant bound) and the
plots; options and config."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from raapwaste_launch.sweep import (
    SweepConfig,
    build_parser,
    config_from_args,
    sweep_main,
)
from raapwaste_launch.sweep_stats import COLUMNS, agreement, cells, paired, read_csv

PNG_MAGIC = b'\x89PNG\r\n\x1a\n'


def test_tiny_headless_grid_writes_csv_plots_and_json(tmp_path: Path,
                                                      capsys: pytest.CaptureFixture[str]) -> None:
    code = sweep_main(['--robots', 'delta', '--rules', 'SPT', '--placement-rates', '20',
                       '--seeds', '1', '--duration-s', '40', '--workers', '1',
                       '--planning-time-scale', '0', '--out', str(tmp_path), '--json'])
    captured = capsys.readouterr()
    assert code == 0
    summary = json.loads(captured.out)  # stdout holds exactly one JSON object
    assert summary['mode'] == 'headless (one process, no DDS)'
    assert 'headless (one process, no DDS)' in captured.err
    assert '1/1 trials' in captured.err
    rows = read_csv(tmp_path / 'sweep.csv')
    assert len(rows) == summary['trials'] == 1
    row = rows[0]
    assert (row['robot'], row['rule'], row['placement_rate_per_min'], row['seed']) == (
        'delta', 'spt', 20.0, 1)
    assert row['error'] == ''
    assert row['st_per_min'] > 0.0 and row['placed_correct'] > 0
    assert row['st_per_min'] == pytest.approx(row['placed_correct'] / (40.0 / 60.0))
    assert row['plan_executed'] <= row['detected'] <= row['spawned']
    assert row['st_per_min'] <= row['bound_per_min']
    assert row['efficiency'] == pytest.approx(row['st_per_min'] / row['bound_per_min'])
    assert 'eff %' in captured.err
    for name in ('st_vs_pr.png', 'sr_vs_pr.png', 'efficiency_vs_pr.png'):
        assert (tmp_path / name).read_bytes()[:8] == PNG_MAGIC
    assert json.loads((tmp_path / 'summary.json').read_text())['cells'] == summary['cells']


def test_config_file_then_options(tmp_path: Path) -> None:
    path = tmp_path / 'sweep.yaml'
    path.write_text('raapwaste_sweep:\n  ros__parameters:\n    robots: [ur5e]\n'
                    '    rules: [FIFO]\n    seeds: [4, 5]\n    duration_s: 30.0\n')
    config = config_from_args(build_parser().parse_args(
        ['--config', str(path), '--rules', 'SPT', 'LIFO']))
    assert config.robots == ('ur5e',) and config.rules == ('SPT', 'LIFO')
    assert {t.rule for t in config.trials()} == {'spt', 'lifo'}
    assert config.seeds == (4, 5) and config.duration_s == 30.0
    trials = config.trials()
    assert len(trials) == 1 * 2 * len(SweepConfig().placement_rates_per_min) * 2
    assert all(t.real_time_factor == 0.0 for t in trials)


@pytest.mark.parametrize('argv, message', [
    (['--placement-rates', '0'], 'placement_rates_per_min'),
    (['--duration-s', '-1'], 'duration_s'),
    (['--workers', '-2'], 'workers'),
])
def test_bad_values_exit_2_with_the_name(argv: list[str], message: str,
                                         capsys: pytest.CaptureFixture[str]) -> None:
    assert sweep_main(argv) == 2
    assert message in capsys.readouterr().err


def test_unknown_config_key_is_named(tmp_path: Path) -> None:
    path = tmp_path / 'sweep.yaml'
    path.write_text('raapwaste_sweep:\n  ros__parameters:\n    robot: ur5e\n')
    with pytest.raises(ValueError, match="unknown sweep parameters \\['robot'\\]"):
        config_from_args(build_parser().parse_args(['--config', str(path)]))


def test_the_repositorys_sweep_yaml_is_the_papers_grid() -> None:
    config = config_from_args(build_parser().parse_args([]))
    assert config.robots == ('ur5e', 'delta') and config.rules == ('FIFO', 'SPT')
    assert config.placement_rates_per_min == (5.0, 10.0, 15.0, 20.0, 25.0, 30.0)
    assert config.duration_s == 600.0 and config.mode == 'headless'


def row(st: float, sr: float, seed: int, placed: int = 10,
        detected: int = 20) -> dict[str, object]:
    return {'robot': 'delta', 'rule': 'SPT', 'placement_rate_per_min': 20.0, 'seed': seed,
            'duration_s': 60.0, 'st_per_min': st, 'sr_pct': sr, 'gs_pct': 100.0,
            'placed_correct': placed, 'detected': detected, 'error': ''}


def test_cells_average_seeds_and_agreement_judges_noise() -> None:
    a = [row(10.0, 50.0, 1), row(12.0, 60.0, 2)]
    (cell,) = cells(a)
    assert (cell.n, cell.st_mean, cell.sr_mean) == (2, 11.0, 55.0)
    assert cell.st_sd == pytest.approx(math.sqrt(2.0))
    near = agreement(a, [row(11.5, 56.0, 1), row(10.5, 52.0, 2)])
    assert near[0]['within_noise'] and near[0]['st_diff'] == pytest.approx(0.0)
    far = agreement(a, [row(30.0, 95.0, 1), row(31.0, 96.0, 2)])
    assert not far[0]['within_noise']


def test_single_seed_noise_is_counting_noise() -> None:
    (cell,) = cells([row(10.0, 50.0, 1, placed=10, detected=20)])
    assert cell.st_sd == pytest.approx(math.sqrt(10) / 1.0)
    assert cell.sr_sd == pytest.approx(100.0 * math.sqrt(0.25 / 20))


def test_paired_differences_per_seed_and_per_cell() -> None:
    a = [row(10.0, 50.0, 1), row(12.0, 60.0, 2), row(11.0, 55.0, 3)]
    b = [row(10.5, 52.0, 1), row(11.0, 58.0, 2), row(30.0, 95.0, 4)]  # seed 4: no pair
    result = paired(a, b)
    assert [p['seed'] for p in result['pairs']] == [1, 2]
    first = result['pairs'][0]
    assert first['st_per_min_diff'] == pytest.approx(-0.5)
    assert first['sr_pct_diff'] == pytest.approx(-2.0)
    assert first['st_noise'] == pytest.approx(math.hypot(math.sqrt(10), math.sqrt(10)))
    assert first['within_noise']
    (cell,) = result['cells']
    assert cell['n'] == 2 and cell['st_per_min_diff'] == pytest.approx(0.25)
    assert cell['st_per_min_sd_a'] == pytest.approx(math.sqrt(2.0))
    assert cell['st_per_min_se'] == pytest.approx(math.sqrt((2.0 + 0.125) / 2))
    assert cell['within_noise']
    far = paired(a, [row(30.0, 95.0, 1, placed=30), row(31.0, 96.0, 2, placed=31)])
    assert not far['cells'][0]['within_noise']
    assert not any(p['within_noise'] for p in far['pairs'])


def test_csv_columns_are_stable() -> None:
    assert COLUMNS[:7] == ('robot', 'gripper', 'rule', 'placement_rate_per_min', 'seed',
                           'duration_s', 'mode')
