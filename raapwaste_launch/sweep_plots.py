"""PNG plots of a sweep: ST and SR against PR, per robot and rule (the paper's Figs. 7 and 8).

matplotlib with the Agg backend (no display); one figure per metric, one panel per robot, one
line per rule, the mean over seeds with error bars of one standard deviation.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

from raapwaste_launch.sweep_stats import Cell

PLOTS = {
    'st': ('st_vs_pr.png', 'Sorting throughput ST [objects/min]',
           'ST against placement rate (cf. the paper\'s Fig. 7)'),
    'sr': ('sr_vs_pr.png', 'Sorting ratio SR [%]',
           'SR against placement rate (cf. the paper\'s Fig. 8)'),
    'efficiency': ('efficiency_vs_pr.png', 'Efficiency: ST / clairvoyant bound',
                   'Efficiency against placement rate'),
}


def _bound_line(robot_cells: Sequence[Cell]) -> list[tuple[float, float]]:
    """The bound against PR (one per PR: the rules' trials share their streams)."""
    by_pr: dict[float, float] = {}
    for c in robot_cells:
        if math.isfinite(c.bound_mean):
            by_pr.setdefault(c.placement_rate_per_min, c.bound_mean)
    return sorted(by_pr.items())


def plot_cells(cell_list: Sequence[Cell], out_dir: Path, mode: str) -> list[Path]:
    """Write ``st_vs_pr.png``, ``sr_vs_pr.png`` and ``efficiency_vs_pr.png`` into ``out_dir``
    (ST's panels also draw the clairvoyant bound); their paths."""
    import matplotlib

    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    out_dir.mkdir(parents=True, exist_ok=True)
    robots = sorted({c.robot for c in cell_list}) or ['(none)']
    rules = sorted({c.rule for c in cell_list})
    paths = []
    for metric, (name, ylabel, title) in PLOTS.items():
        fig, axes = plt.subplots(1, len(robots), figsize=(5.0 * len(robots), 4.0),
                                 squeeze=False, sharey=True)
        for ax, robot in zip(axes[0], robots):
            prs_all: list[float] = []
            for rule in rules:
                line = sorted((c for c in cell_list if c.robot == robot and c.rule == rule),
                              key=lambda c: c.placement_rate_per_min)
                if not line:
                    continue
                prs = [c.placement_rate_per_min for c in line]
                prs_all += prs
                means = [getattr(c, f'{metric}_mean') for c in line]
                sds = [getattr(c, f'{metric}_sd') for c in line]
                ax.errorbar(prs, means, yerr=[s if math.isfinite(s) else 0.0 for s in sds],
                            marker='o', capsize=3, label=rule)
            if metric == 'st' and prs_all:  # every object sorted: ST = PR
                top = max(prs_all)
                ax.plot([0.0, top], [0.0, top], color='grey', linestyle=':', label='ST = PR')
                bound = _bound_line([c for c in cell_list if c.robot == robot])
                if bound:
                    ax.plot(*zip(*bound), color='black', linestyle='--', marker='x',
                            label='clairvoyant bound')
            if metric == 'sr':
                ax.set_ylim(0.0, 105.0)
            if metric == 'efficiency':
                ax.set_ylim(0.0, 1.05)
            ax.set_title(robot)
            ax.set_xlabel('placement rate PR [objects/min]')
            ax.grid(True, alpha=0.3)
            ax.legend()
        axes[0][0].set_ylabel(ylabel)
        fig.suptitle(f'{title}; {mode}')
        fig.tight_layout()
        path = out_dir / name
        fig.savefig(path, dpi=100)
        plt.close(fig)
        paths.append(path)
    return paths
