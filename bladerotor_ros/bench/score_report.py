# Copyright 2026 The bladerotor_ros authors
# Licensed under the Apache License, Version 2.0 (see package.xml).
"""A scorecard's report: the terminal table and the plots (matplotlib, imported only then).

:func:`format_table` and :func:`write_plots` of a :class:`~.scorecard.Scorecard` (taken as
``card``; this module does not import :mod:`.scorecard`, which re-exports both).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from bladerotor_ros.common.outputs import atomic_path

__all__ = ['format_table', 'write_plots']


def format_table(card: Any) -> str:
    """Return the scorecard as a terminal table."""
    c = card.confusion
    settings = ', '.join(f'{k}={v!r}' for k, v in card.settings.items())
    lines = [f'detector {card.detector}: {card.scenarios} scenarios scored'
             + (f', {len(card.failed)} failed' if card.failed else '')
             + (f', {len(card.not_judged)} not judged' if card.not_judged else '')
             + (f' (settings {settings})' if settings else ''),
             f'  confusion: detected {c["tp"]}, missed {c["fn"]}, false alarm {c["fp"]}, '
             f'true negative {c["tn"]}',
             '  probability of detection by crack depth:',
             f'    {"depth":>6s} {"n":>4s} {"hit":>4s} {"POD":>6s}  95 % interval']
    for r in card.pod_by_depth:
        lines.append(f'    {r["depth"]:6.3g} {r["n"]:4d} {r["detected"]:4d} {r["pod"]:6.2f}  '
                     f'{r["ci95"][0]:.2f}-{r["ci95"][1]:.2f}')
    for column, rows in card.pod_by_depth_and.items():
        lines.append(f'  POD by depth and {column}:')
        for r in rows:
            lines.append(f'    {column}={r["value"]!s:8s} depth {r["depth"]:<5.3g} '
                         f'{r["detected"]}/{r["n"]} = {r["pod"]:.2f}')
    rate = card.false_alarms_per_hour
    lines.append(f'  false alarms: {card.false_alarms} in {card.healthy_hours:.3g} healthy '
                 'machine-hours = '
                 + ('n/a' if rate is None else f'{rate:.3g}/h (95 % upper bound '
                    f'{card.false_alarms_per_hour_upper95:.3g}/h)')
                 + f'; early alarms before a crack onset: {card.early_alarms}')
    s = card.latency_s
    r = card.latency_revolutions
    lines.append('  detection latency: ' + ('none detected' if s['median'] is None else
                 f'median {s["median"]:.2f} s, p90 {s["p90"]:.2f} s, max {s["max"]:.2f} s '
                 f'(n = {len(card.latencies_s)})' + (
                     f'; in revolutions median {r["median"]:.0f}, p90 {r["p90"]:.0f}, max '
                     f'{r["max"]:.0f}' if r else '')))
    b = card.right_blade
    if b:
        lines.append(f'  right blade named: {b["right"]} of {b["alarmed"]} cracked scenarios '
                     'alarmed after the onset' + (f' ({b["rate"]:.2f})' if b['rate'] is not None
                                                  else '')
                     + f', exactly the cracked blade(s) {b["exact"]}; another blade named '
                     f'{b["wrong"]} (not a detection)')
    for sid, reason in card.failed.items():
        lines.append(f'  FAILED {sid}: {reason}')
    for sid, reason in card.not_judged.items():
        lines.append(f'  NOT JUDGED {sid}: {reason}')
    for companion in card.companions.values():
        lines.append(format_table(companion))
    return '\n'.join(lines)


def write_plots(card: Any, prefix: Path) -> list[Path]:
    """Write ``<prefix>_pod.png`` (POD vs depth) and ``<prefix>_latency.png``."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    written = []
    fig, ax = plt.subplots(figsize=(6, 4))
    rows = card.pod_by_depth
    if rows:
        d = [r['depth'] for r in rows]
        pod = np.array([r['pod'] for r in rows])
        lo = pod - np.array([r['ci95'][0] for r in rows])
        hi = np.array([r['ci95'][1] for r in rows]) - pod
        ax.errorbar(d, pod, yerr=[lo, hi], marker='o', capsize=3, label='all')
        for column, crow in card.pod_by_depth_and.items():
            for value in sorted({r['value'] for r in crow}, key=str):
                sel = [r for r in crow if r['value'] == value]
                ax.plot([r['depth'] for r in sel], [r['pod'] for r in sel], '--', marker='.',
                        label=f'{column}={value}')
        ax.legend(fontsize=8)
    ax.set_xlabel('crack depth ratio a/h')
    ax.set_ylabel('probability of detection')
    ax.set_ylim(-0.05, 1.05)
    ax.set_title(f'POD vs crack depth ({card.detector}), 95 % intervals')
    written.append(_save(fig, Path(f'{prefix}_pod.png')))
    fig, ax = plt.subplots(figsize=(6, 4))
    if card.latencies_s:
        ax.hist(card.latencies_s, bins=min(20, max(5, len(card.latencies_s))))
    ax.set_xlabel('detection latency after crack onset (s)')
    ax.set_ylabel('scenarios')
    ax.set_title(f'Detection latency ({card.detector})')
    written.append(_save(fig, Path(f'{prefix}_latency.png')))
    return written


def _save(fig, path: Path) -> Path:
    import matplotlib.pyplot as plt
    with atomic_path(path, 'plots') as tmp:
        fig.savefig(tmp, format='png', dpi=110, bbox_inches='tight')
        tmp.chmod(0o644)
    plt.close(fig)
    return path
