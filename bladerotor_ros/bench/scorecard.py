# Copyright 2026 The bladerotor_ros authors
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.
"""Scorecards: how a crack detector does over a labelled dataset.

``bladerotor score DATASET --detector builtin`` runs a detector over every scenario of a
dataset written by ``bladerotor dataset`` (or any directory holding a ``labels.parquet``
and zarr stores with the same layout), on Dask, and reports what condition-monitoring
users ask: probability of detection (POD) by crack depth (and by noise level), false
alarms per machine-hour on the healthy scenarios, the detection latency distribution and
the confusion counts.

The detector interface (a user's detector plugs in as ``--detector mypkg.mod:MyDetector``)
and the run of one scenario are :mod:`.detectors`'; the table and plots :mod:`.score_report`'s.
Every name is importable from here as well.

Definitions: a scenario with a crack (onset ``t_c``) is *detected* if the alarm is on at
some time ``t >= t_c``; its latency is the first such ``t`` minus ``t_c``; alarms raised
before ``t_c`` count as early alarms.  A healthy scenario's every rising edge of the alarm
is a false alarm; the false-alarm rate is their number over the healthy scenarios' total
duration (machine-hours), with a one-sided 95 % upper bound (Poisson).

The built-in detector runs with the monitor settings the dataset's suite names (its
``detector`` mapping, kept in ``dataset.json``), ``--param`` overriding them.  A scenario
that ends before the detector with those settings can judge it, or whose crack appears
while the detector learns its baseline (:mod:`bladerotor_ros.analysis.judgement`), is
not run: the scorecard lists it under *not judged* with the reason, out of every score; a
dataset of which no scenario can be judged is refused.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
from pathlib import Path
import sys
from typing import Any, Iterable, Mapping, Sequence

import numpy as np

from bladerotor_ros.common.outputs import atomic_path
from bladerotor_ros.model.config import PARAMETERS_BY_NAME
from bladerotor_ros.model.parameters import ConfigError
from bladerotor_ros.model.scenario import parse_scenario

from .detectors import BuiltinDetector, load_detector, run_detector, ScenarioInfo
from .score_report import format_table, write_plots
from .traces import DetectorTrace

__all__ = ['BuiltinDetector', 'DetectorTrace', 'ScenarioInfo', 'Scorecard', 'build_scorecard',
           'add_subparser', 'dataset_detector_settings', 'load_detector', 'main',
           'not_judged', 'parse_params', 'refuse_if_nothing_judged', 'run', 'run_detector',
           'score_dataset', 'warn_not_judged']

_LABEL_COLUMNS = ('scenario_id', 'store', 'healthy', 'crack_onset_s', 'true_crack_depth_ratio',
                  'duration_s')


def _opt_float(value: Any) -> float | None:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return None
    return float(value)


@dataclasses.dataclass(frozen=True)
class Scorecard:
    """Scores of one detector over one dataset (data only; see :func:`build_scorecard`)."""

    detector: str
    scenarios: int
    confusion: Mapping[str, int]                  # tp, fn, fp, tn
    pod_by_depth: list[dict[str, Any]]            # depth, n, detected, pod, ci95
    pod_by_depth_and: Mapping[str, list[dict[str, Any]]]  # column -> rows with 'value'
    false_alarms: int
    healthy_hours: float
    false_alarms_per_hour: float | None
    false_alarms_per_hour_upper95: float | None
    early_alarms: int                             # before the onset, in cracked scenarios
    latencies_s: list[float]
    latency_s: Mapping[str, float | None]         # median, p90, max
    per_scenario: list[dict[str, Any]]
    failed: Mapping[str, str]
    not_judged: Mapping[str, str] = dataclasses.field(default_factory=dict)  # id -> reason
    settings: Mapping[str, Any] = dataclasses.field(default_factory=dict)    # detector's
    # latency in revolutions (median, p90, max; None without revolution times)
    latency_revolutions: Mapping[str, float | None] = dataclasses.field(default_factory=dict)
    # detectors naming blades: cracked scenarios alarmed after the onset, right blade named
    # (first), exactly the cracked blades, and another blade named (before or instead)
    right_blade: Mapping[str, Any] = dataclasses.field(default_factory=dict)
    companions: Mapping[str, 'Scorecard'] = dataclasses.field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """Return the JSON object."""
        return dataclasses.asdict(self)


def _clopper_pearson(k: int, n: int) -> tuple[float, float]:
    from scipy.stats import binomtest
    ci = binomtest(k, n).proportion_ci(0.95, method='exact')
    return float(ci.low), float(ci.high)


def _pod_rows(rows: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    out = []
    for depth in sorted({r['depth'] for r in rows}):
        group = [r for r in rows if r['depth'] == depth]
        k = sum(r['detected'] for r in group)
        out.append({'depth': depth, 'n': len(group), 'detected': k,
                    'pod': k / len(group), 'ci95': _clopper_pearson(k, len(group))})
    return out


def build_scorecard(traces: Iterable[DetectorTrace], labels: Any, detector: str = 'builtin',
                    by: Sequence[str] = (), failed: Mapping[str, str] | None = None,
                    not_judged: Mapping[str, str] | None = None,
                    settings: Mapping[str, Any] | None = None) -> Scorecard:
    """Score detector traces against the labels table (pandas DataFrame).

    Parameters
    ----------
    traces : iterable of DetectorTrace
    labels : pandas.DataFrame
        Columns ``scenario_id``, ``healthy``, ``crack_onset_s`` (s),
        ``true_crack_depth_ratio``, ``duration_s`` (s), and those named in ``by``.
    by : sequence of str
        Label columns to break the POD down by, besides the depth (e.g. ``noise_scale``).
    failed, not_judged : mapping of str to str, optional
        Scenario id -> reason, for the scenarios whose run failed and those the detector
        could not judge (:func:`not_judged`): listed, out of every score.
    settings : mapping, optional
        The detector's settings, recorded in the scorecard.
    """
    lab = {str(r['scenario_id']): r for r in labels.to_dict('records')}
    per, cracked = [], []
    tp = fn = fp = tn = false_alarms = early = 0
    healthy_s = 0.0
    latencies, revolutions = [], []
    naming = {'alarmed': 0, 'right': 0, 'exact': 0, 'wrong': 0}
    names_blades = False
    for trace in sorted(traces, key=lambda t: t.scenario_id):
        row = lab[trace.scenario_id]
        edges = trace.rising_edges()
        entry: dict[str, Any] = {'scenario_id': trace.scenario_id, 'alarms': len(edges),
                                 'first_alarm_s': edges[0] if edges else None}
        if bool(row['healthy']):
            healthy_s += float(row['duration_s'])
            false_alarms += len(edges)
            fp += bool(edges)
            tn += not edges
            entry.update(outcome='false alarm' if edges else 'true negative')
        else:
            onset = float(row['crack_onset_s'])
            blades = _true_blades(row)
            found = trace.first_detection(onset, blades)
            hit = None if found is None else found[0]
            early_here = sum(t < onset for t in edges)
            early += early_here
            revs = None if hit is None else trace.revolutions_between(onset, hit)
            entry.update(outcome='detected' if hit is not None else 'missed',
                         latency_s=None if hit is None else hit - onset,
                         early_alarms=early_here, depth=float(row['true_crack_depth_ratio']))
            if revs is not None:
                entry['latency_revolutions'] = revs
                revolutions.append(revs)
            if trace.named is not None:
                names_blades = True
                wrong = trace.wrong_blade_alarms(
                    onset, trace.duration_s if hit is None else hit, blades)
                named = None if found is None else found[1]
                entry.update(true_blades=list(blades), named_blades=(
                    None if named is None else list(named)),
                    wrong_blades_named=[list(w) for w in wrong])
                if named is not None or wrong:
                    naming['alarmed'] += 1
                    naming['wrong'] += bool(wrong)
                    naming['right'] += named is not None and not wrong
                    naming['exact'] += named is not None and not wrong and \
                        set(named) == set(blades)
            if hit is None:
                fn += 1
            else:
                tp += 1
                latencies.append(hit - onset)
            cracked.append({'depth': float(row['true_crack_depth_ratio']),
                            'detected': hit is not None,
                            **{c: row.get(c) for c in by}})
        per.append(entry)
    per += [{'scenario_id': sid, 'outcome': 'not judged', 'reason': reason}
            for sid, reason in sorted((not_judged or {}).items())]
    hours = healthy_s / 3600.0
    rate = false_alarms / hours if hours > 0 else None
    upper = None
    if hours > 0:
        from scipy.stats import chi2
        upper = float(0.5 * chi2.ppf(0.95, 2 * false_alarms + 2) / hours)
    lat = np.asarray(latencies, dtype=float)
    stats = {'median': float(np.median(lat)) if lat.size else None,
             'p90': float(np.percentile(lat, 90)) if lat.size else None,
             'max': float(lat.max()) if lat.size else None}
    rev = np.asarray(revolutions, dtype=float)
    rev_stats = {} if not rev.size else {'median': float(np.median(rev)),
                                         'p90': float(np.percentile(rev, 90)),
                                         'max': float(rev.max())}
    right = {}
    if names_blades:
        right = {**naming, 'rate': naming['right'] / naming['alarmed'] if naming['alarmed']
                 else None}
    breakdown = {}
    for column in by:
        rows = []
        for value in sorted({r[column] for r in cracked}, key=str):
            for entry in _pod_rows([r for r in cracked if r[column] == value]):
                rows.append({'value': value, **entry})
        breakdown[column] = rows
    return Scorecard(detector, tp + fn + fp + tn, {'tp': tp, 'fn': fn, 'fp': fp, 'tn': tn},
                     _pod_rows(cracked) if cracked else [], breakdown, false_alarms, hours,
                     rate, upper, early, latencies, stats, per, dict(failed or {}),
                     dict(not_judged or {}), dict(settings or {}), rev_stats, right)


def _true_blades(row: Mapping[str, Any]) -> tuple[int, ...]:
    """Return the cracked blades of a labels row (``true_crack_blades``, JSON; () if none)."""
    value = row.get('true_crack_blades')
    if isinstance(value, str):
        try:
            value = json.loads(value)
        except ValueError:
            return ()
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return ()
    return tuple(int(b) for b in value)


def read_labels(dataset: str | Path):
    """Return the labels table of a dataset directory (pandas DataFrame).

    Raises
    ------
    ConfigError
        If the directory holds no readable labels table with the needed columns.
    """
    import pandas as pd
    path = Path(dataset) / 'labels.parquet'
    try:
        labels = pd.read_parquet(path)
    except (OSError, ValueError) as exc:
        raise ConfigError(f'dataset={str(dataset)!r} has no readable labels.parquet: '
                          f'{exc}'.splitlines()[0]) from None
    missing = [c for c in _LABEL_COLUMNS if c not in labels.columns]
    if missing:
        raise ConfigError(f'dataset={str(dataset)!r}: labels.parquet lacks the columns '
                          + ', '.join(missing))
    return labels


def default_breakdown(labels) -> list[str]:
    """Return the noise-related label columns that vary over the cracked scenarios."""
    cracked = labels[~labels['healthy'].astype(bool)]
    return [c for c in labels.columns if ('noise' in c) and c in cracked
            and cracked[c].nunique(dropna=True) > 1]


def dataset_detector_settings(dataset: str | Path) -> dict[str, Any]:
    """Return the monitor settings the dataset's suite names (``dataset.json``; {} if none).

    Raises
    ------
    ConfigError
        If the settings are refused (:func:`~.suite.check_detector_settings`).
    """
    from .suite import check_detector_settings

    path = Path(dataset) / 'dataset.json'
    try:
        manifest = json.loads(path.read_text())
    except (OSError, ValueError):
        return {}
    settings = manifest.get('detector') if isinstance(manifest, dict) else None
    return check_detector_settings(settings, f'{path}: detector')


def not_judged(rows: Iterable[Mapping[str, Any]], settings: Mapping[str, Any]
               ) -> dict[str, str]:
    """Return scenario id -> reason for the rows the monitor with ``settings`` cannot judge.

    ``rows`` are labels rows (``scenario_id``, ``duration_s``, ``healthy``,
    ``crack_onset_s``, and the rig's ``speed_rpm`` and ``scenario`` where present); see
    :mod:`bladerotor_ros.analysis.judgement`.
    """
    from bladerotor_ros.analysis.judgement import judgement
    from bladerotor_ros.analysis.monitor_config import MonitorConfig

    monitor = MonitorConfig(settings)
    out = {}
    for row in rows:
        onset = None if bool(row.get('healthy', False)) else _opt_float(row.get('crack_onset_s'))
        speed = _opt_float(row.get('speed_rpm'))
        scenario = row.get('scenario')
        frames = parse_scenario(scenario, PARAMETERS_BY_NAME) if isinstance(scenario, str) else []
        verdict = judgement(monitor, float(row['duration_s']), onset,
                            PARAMETERS_BY_NAME['speed_rpm'].default if speed is None else speed,
                            frames)
        if verdict.reason:
            out[str(row['scenario_id'])] = verdict.reason
    return out


def refuse_if_nothing_judged(count: int, skipped: Mapping[str, str], what: str) -> None:
    """Raise ConfigError when none of ``count`` scenarios can be judged (``skipped``)."""
    if count and len(skipped) == count:
        reason = next(iter(skipped.values()))
        raise ConfigError(f'{what}: no scenario can be judged with these detector settings '
                          f'(first: {reason}); give the suite a detector: mapping or --param '
                          'NAME=VALUE')


def score_dataset(dataset: str | Path, detector: str = 'builtin',
                  params: Mapping[str, Any] | None = None, *, client=None,
                  scheduler: str | None = None, workers: int | None = None,
                  by: Sequence[str] | None = None) -> Scorecard:
    """Run ``detector`` over every scenario of ``dataset`` on Dask and score it.

    A scenario whose detector run fails is listed in ``Scorecard.failed`` with the reason
    and left out of the scores.  For the built-in detector, ``params`` override the
    dataset suite's ``detector`` settings (:func:`dataset_detector_settings`), and the
    scenarios it cannot judge with them (:func:`not_judged`) are not run: they are listed
    in ``Scorecard.not_judged``.

    Raises
    ------
    ConfigError
        If the dataset, the detector or a setting is refused, or the built-in detector
        can judge no scenario of the dataset.
    """
    from dask.distributed import as_completed

    from .dataset import _close_client, open_client

    dataset = Path(dataset).resolve()
    labels = read_labels(dataset)
    load_detector(detector)  # fail early here, not on every worker
    params = dict(params or {})
    skipped: dict[str, str] = {}
    if detector == 'builtin':
        params = {**dataset_detector_settings(dataset), **params}
        skipped = not_judged(labels.to_dict('records'), params)
        refuse_if_nothing_judged(len(labels), skipped, f'dataset={str(dataset)!r}')
    from .btt_score import has_btt_records, run_btt_detector

    rows = labels.to_dict('records')
    btt = detector == 'builtin' and bool(rows) and has_btt_records(dataset / rows[0]['store'])
    own = client is None
    client = open_client(scheduler, workers) if own else client
    traces, failed = [], {}
    btt_runs, btt_failed = {}, {}
    try:
        futures, ids = [], {}
        for row in rows:
            sid = str(row['scenario_id'])
            label = {k: (v.item() if hasattr(v, 'item') else v) for k, v in row.items()}
            store = str(dataset / row['store'])
            if btt:
                f = client.submit(run_btt_detector, params, store, label,
                                  key=f'score-btt-{sid}', pure=False)
                futures.append(f)
                ids[f.key] = ('btt', sid)
            if sid in skipped:
                continue
            f = client.submit(run_detector, detector, params, store, label,
                              key=f'score-{sid}', pure=False)
            futures.append(f)
            ids[f.key] = ('shaft', sid)
        for future in as_completed(futures):
            which, sid = ids[future.key]
            if future.status == 'finished':
                if which == 'btt':
                    btt_runs[sid] = future.result()
                else:
                    traces.append(future.result())
            else:
                exc = future.exception()
                (btt_failed if which == 'btt' else failed)[sid] = \
                    f'{type(exc).__name__}: {exc}'.splitlines()[0]
    finally:
        if own:
            _close_client(client)
    if by is None:
        by = default_breakdown(labels)
    if not btt:
        return build_scorecard(traces, labels, detector, by, failed, skipped, params)
    return _with_btt(traces, btt_runs, labels, by, failed, btt_failed, skipped, params)


def _with_btt(traces: list[DetectorTrace], runs: Mapping[str, Any], labels: Any,
              by: Sequence[str], failed: Mapping[str, str], btt_failed: Mapping[str, str],
              skipped: Mapping[str, str], params: Mapping[str, Any]) -> Scorecard:
    """Return the shaft detector's scorecard with the BTT one and the combination's."""
    from .btt_score import (
        BTT_DETECTOR,
        btt_not_judged,
        btt_settings,
        combine_traces,
        COMBINED_DETECTOR,
    )

    rows = {str(r['scenario_id']): r for r in labels.to_dict('records')}
    settings = btt_settings(params)
    btt_skipped = btt_not_judged(runs, rows, settings['btt_baseline_revolutions'])
    btt_traces = {sid: run.trace for sid, run in runs.items() if sid not in btt_skipped}
    # the shaft detector's latency in revolutions too: the stream's OPR times
    shaft = [dataclasses.replace(t, revolution_times_s=runs[t.scenario_id].trace.
                                 revolution_times_s)
             if t.scenario_id in runs and runs[t.scenario_id].trace is not None else t
             for t in traces]
    btt_card = build_scorecard(btt_traces.values(), labels, BTT_DETECTOR, by, btt_failed,
                               btt_skipped, settings)
    both = [combine_traces(t, btt_traces[t.scenario_id]) for t in shaft
            if t.scenario_id in btt_traces]
    combined_skipped = {**{k: f'BTT: {v}' for k, v in btt_skipped.items()},
                        **{k: f'shaft: {v}' for k, v in skipped.items()}}
    combined_failed = {**{k: f'BTT: {v}' for k, v in btt_failed.items()},
                       **{k: f'shaft: {v}' for k, v in failed.items()}}
    combined_skipped = {k: v for k, v in combined_skipped.items() if k not in combined_failed}
    combined = build_scorecard(both, labels, COMBINED_DETECTOR, by, combined_failed,
                               combined_skipped, {**params, **settings})
    card = build_scorecard(shaft, labels, 'builtin', by, failed, skipped, params)
    return dataclasses.replace(card, companions={BTT_DETECTOR: btt_card,
                                                 COMBINED_DETECTOR: combined})


def parse_params(texts: Sequence[str]) -> dict[str, Any]:
    """Return the settings of ``--param NAME=VALUE`` options (values parsed as YAML)."""
    return dict(_parse_param(t) for t in texts)


def warn_not_judged(card: Scorecard, program: str) -> None:
    """Print one line on stderr per scenario the detector could not judge."""
    for sid, reason in card.not_judged.items():
        print(f'{program}: scenario {sid} not judged: {reason}; left out of the scores',
              file=sys.stderr, flush=True)


def _parse_param(text: str) -> tuple[str, Any]:
    import yaml
    if '=' not in text:
        raise ConfigError(f'--param {text!r} must be NAME=VALUE')
    name, value = text.split('=', 1)
    return name.strip(), yaml.safe_load(value)


_DESCRIPTION = ('Score a crack detector over a labelled dataset: probability of detection by '
                'depth, false alarms per machine-hour, latency.')
_HELP = 'score a detector over a dataset (detection probability, false alarms, latency)'


def _add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument('dataset', metavar='DATASET', help='directory written by bladerotor dataset')
    p.add_argument('--detector', default='builtin', metavar='SPEC',
                   help="'builtin' (the monitor's detector) or module:Name of a detector "
                        'class/callable (see the scorecard module docstring)')
    p.add_argument('--param', action='append', default=[], metavar='NAME=VALUE',
                   help="detector setting (builtin: a monitor parameter; overrides the "
                        "suite's detector: settings), repeatable")
    p.add_argument('--by', action='append', metavar='COLUMN',
                   help='label column to break the POD down by (default: the noise columns '
                        'that vary)')
    p.add_argument('--json', metavar='FILE.json', help='write the scorecard as JSON')
    p.add_argument('--plots', metavar='PREFIX',
                   help='write PREFIX_pod.png and PREFIX_latency.png')
    p.add_argument('--scheduler', metavar='ADDRESS',
                   help='existing Dask scheduler, e.g. tcp://host:8786 (default: LocalCluster)')
    p.add_argument('--workers', type=int, metavar='N',
                   help='LocalCluster worker processes (default: one per core)')
    p.set_defaults(func=run)


def build_parser() -> argparse.ArgumentParser:
    """Return the parser of ``bladerotor score`` (standalone: ``python -m``)."""
    p = argparse.ArgumentParser(prog='bladerotor score', description=_DESCRIPTION)
    _add_arguments(p)
    return p


def add_subparser(subparsers: Any) -> argparse.ArgumentParser:
    """Register ``score`` on the ``bladerotor`` subcommand parsers."""
    p = subparsers.add_parser('score', help=_HELP, description=_DESCRIPTION)
    _add_arguments(p)
    return p


def emit(card: Scorecard, json_path: str | None, plots: str | None) -> None:
    """Print the table and write the JSON file and the plots asked for."""
    print(format_table(card))
    if json_path:
        with atomic_path(json_path, 'json') as tmp:
            tmp.write_text(json.dumps(card.to_dict(), indent=1))
            tmp.chmod(0o644)
        print(f'wrote {json_path}')
    if plots:
        for path in write_plots(card, Path(plots)):
            print(f'wrote {path}')


def run(args: argparse.Namespace) -> int:
    """Run ``bladerotor score`` on parsed arguments; return the exit status.

    Raises
    ------
    ConfigError, OutputError
        For a refused option, dataset or output path (one line).
    """
    params = parse_params(args.param)
    if args.workers is not None and not 1 <= args.workers <= 1024:
        raise ConfigError(f'workers={args.workers!r} is out of range: allowed '
                          '1 <= workers <= 1024')
    if args.json:
        from bladerotor_ros.common.outputs import check_output_path
        check_output_path(args.json, 'json')
    if args.detector == 'builtin' and params:
        from bladerotor_ros.analysis.monitor_config import MonitorConfig
        MonitorConfig(params)  # refuse a bad monitor setting here, with its range
    card = score_dataset(args.dataset, args.detector, params, scheduler=args.scheduler,
                         workers=args.workers, by=args.by)
    warn_not_judged(card, 'bladerotor score')
    emit(card, args.json, args.plots)
    return 1 if card.failed else 0


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``python -m bladerotor_ros.bench.scorecard``; return the exit status."""
    from bladerotor_ros.apps.options import run_standalone

    return run_standalone(build_parser(), argv)


if __name__ == '__main__':
    sys.exit(main())
