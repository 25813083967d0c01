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
"""Labelled datasets of a scenario suite, generated in parallel on Dask.

``bladerotor dataset SUITE.yaml --out DIR`` simulates every scenario of the suite on a
``dask.distributed`` cluster (an embedded ``LocalCluster``, one single-threaded worker
process per core, or an existing cluster with ``--scheduler tcp://host:8786``) and writes::

    DIR/dataset.json                 what the directory is (suite, channels, units, format,
                                     the suite's detector settings, for bladerotor score)
    DIR/suite.yaml                   the suite file, as given
    DIR/scenarios/<id>.zarr          one zarr (v2) store per scenario, readable by xarray
    DIR/scenarios/<id>.done.json     completion marker, written atomically last
    DIR/labels.parquet               one row per finished scenario: id, every parameter,
                                     the crack's ground truth, the seed, the store's path
    DIR/failures.json                scenarios that failed, with the reason (if any)

Each store holds the channels of :data:`bladerotor_ros.model.simulation.CHANNELS` as float64
variables along ``time`` (s), each with ``units`` and ``long_name`` attributes, and the
scenario's parameters and ground truth as store attributes.  The blade tip timing (BTT)
records of the run (:meth:`bladerotor_ros.model.btt.BttBlock.records`, the same arrays as
``bladerotor simulate`` writes) are two sub-groups, plain 1-D arrays in SI units:

* ``btt``: what a BTT system measures, ``arrival_times_s`` (s) and ``arrival_probes``
  (probe index, int64) along ``btt_arrival``, sorted by time, no blade index;
  ``opr_times_s`` (s, the BTT's once-per-revolution pulses) along ``btt_opr``; its
  attributes are the configuration a BTT tool needs (:data:`BTT_CONFIG_KEYS`):
  ``probe_angles_rad`` (nominal, from the OPR in the direction of rotation), ``tip_radius_m``,
  ``blade_count``, ``clock_hz``;
* ``btt_truth``: the ground truth per physical arrival, kept apart from the stream for
  scoring only: ``time_s``, ``probe``, ``blade``, ``deflection_m`` and its parts
  (``bending_m``, ``axial_m``, ``torsion_m``, ``lateral_m``), ``missed`` (bool) along
  ``btt_truth_arrival``, and the exact ``opr_times_s`` along ``btt_truth_opr``.

Readers of the channels (``xarray.open_zarr(store)``, ``zarr.Group.array_keys``) do not see
the sub-groups; ``xarray.open_zarr(store, group='btt')`` reads the stream.

A scenario streams to its store in chunks of ``chunk_s`` (memory per worker is one chunk,
whatever the duration; the BTT arrays are buffered up to 65536 values each), written by
:class:`bladerotor_ros.bench.zarr_store.ZarrV2Writer` (a quarter of zarr-python's CPU cost
per chunk, same files); a scenario whose marker exists is not redone when a run
is restarted.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
from pathlib import Path
import resource
import shutil
import sys
import time
from typing import Any, Callable, Iterable, Sequence

from bladerotor_ros.common.outputs import atomic_path, check_output_path, OutputError
from bladerotor_ros.model.btt import RECORDS as BTT_RECORDS
from bladerotor_ros.model.btt import tip_radius_m
from bladerotor_ros.model.parameters import ConfigError
from bladerotor_ros.model.schedule import SCENARIO_TICK_S
from bladerotor_ros.model.simulation import CHANNEL_UNITS, CHANNELS, RigSimulator

from .suite import load_suite, Scenario, Suite
from .zarr_store import ZarrV2Writer

__all__ = ['BTT_CONFIG_KEYS', 'BTT_GROUP', 'BTT_TRUTH_GROUP', 'DATASET_FORMAT',
           'GenerationReport', 'btt_store_arrays', 'btt_store_config', 'LONG_NAMES',
           'ScenarioResult', 'add_subparser', 'generate', 'main', 'open_client', 'run',
           'write_scenario']

DATASET_FORMAT = 'bladerotor-dataset/1'
LONG_NAMES = {
    'x': 'shaft displacement at the probe, x (fixed frame)',
    'y': 'shaft displacement at the probe, y (fixed frame)',
    'torsion_angle': 'disk torsion angle', 'torsion_rate': 'disk torsion rate',
    'shaft_angle': 'shaft angle (keyphasor), wrapped to [0, 2 pi)', 'speed': 'shaft speed',
}
#: Sub-groups of a store holding the BTT stream and its ground truth.
BTT_GROUP, BTT_TRUTH_GROUP = 'btt', 'btt_truth'
#: Attributes of the ``btt`` group: the BTT configuration (as on ``sensors/btt_config``).
BTT_CONFIG_KEYS = ('probe_angles_rad', 'tip_radius_m', 'blade_count', 'clock_hz')
_BTT_LONG_NAMES = {
    'arrival_times_s': 'blade tip arrival time at a casing probe',
    'arrival_probes': 'probe index of the arrival (no blade index: a BTT system does not '
                      'know which blade arrived)',
    'opr_times_s': 'BTT once-per-revolution reference pulse time',
    'time_s': 'exact arrival time', 'probe': 'probe index', 'blade': 'blade index',
    'deflection_m': 'seen tangential tip deflection (positive in the direction of rotation)',
    'bending_m': 'part of deflection_m: blade bending', 'axial_m': 'part of deflection_m: '
    'axial tip motion through the setting angle', 'torsion_m': 'part of deflection_m: disk '
    'torsion times the tip radius', 'lateral_m': 'part of deflection_m: disk centre motion',
    'missed': 'the sensor did not report this arrival'}
#: Default chunk of the stores and of the streaming (s of signal): ~2.4 MB at 10 kHz.
DEFAULT_CHUNK_S = 5.0
#: Longest chunk (s): a worker holds one chunk, ~290 MB at 10 kHz.
MAX_CHUNK_S = 600.0


@dataclasses.dataclass(frozen=True)
class ScenarioResult:
    """What one worker did for one scenario."""

    scenario_id: str
    samples: int
    simulated_s: float
    wall_s: float
    cpu_s: float
    peak_rss_bytes: int        # of the worker process, over its life so far
    skipped: bool = False      # already finished by an earlier run
    build_cpu_s: float = 0.0     # of cpu_s: building the model (RigSimulator)
    simulate_cpu_s: float = 0.0  # of cpu_s: in the stepper (the rest: writing, set-up)


@dataclasses.dataclass
class GenerationReport:
    """Outcome of :func:`generate`."""

    out_dir: Path
    done: list[ScenarioResult]
    failed: dict[str, str]     # scenario id -> reason
    wall_s: float

    @property
    def ok(self) -> bool:
        """True when every scenario finished."""
        return not self.failed


def _paths(out_dir: Path, scenario_id: str) -> tuple[Path, Path, Path]:
    base = out_dir / 'scenarios'
    return (base / f'{scenario_id}.zarr', base / f'.{scenario_id}.zarr.part',
            base / f'{scenario_id}.done.json')


def is_done(out_dir: str | Path, scenario_id: str) -> bool:
    """Return True when the scenario's completion marker exists."""
    return _paths(Path(out_dir), scenario_id)[2].exists()


def btt_store_arrays() -> list[tuple[str, str, dict[str, Any]]]:
    """Return the BTT arrays of a store: (``GROUP/NAME``, dtype, attributes), see the module.

    The names map to the records of :data:`bladerotor_ros.model.btt.RECORDS`:
    ``btt/<name>`` for the stream's, ``btt_truth/<field>`` for ``btt_truth_<field>``.
    """
    out = []
    for record, dtype in BTT_RECORDS.items():
        truth = record.startswith('btt_truth_')
        name = record[len('btt_truth_'):] if truth else record
        group = BTT_TRUTH_GROUP if truth else BTT_GROUP
        dim = ('btt_opr' if name == 'opr_times_s' else 'btt_arrival')
        dim = f'btt_truth_{dim[4:]}' if truth else dim
        unit = 's' if name.endswith('_s') else 'm' if name.endswith('_m') else '1'
        long_name = ('exact (jitter-free) once-per-revolution time' if truth and
                     name == 'opr_times_s' else _BTT_LONG_NAMES[name])
        out.append((f'{group}/{name}', dtype, {'_ARRAY_DIMENSIONS': [dim], 'units': unit,
                                               'long_name': long_name, 'record': record}))
    return out


def btt_store_config(config: Any) -> dict[str, Any]:
    """Return the ``btt`` group's attributes (:data:`BTT_CONFIG_KEYS`) of a RigConfig."""
    return {'probe_angles_rad': [float(a) for a in config.btt_probe_angles_rad],
            'tip_radius_m': tip_radius_m(config), 'blade_count': int(config.blade_count),
            'clock_hz': float(config.btt_clock_hz),
            'description': 'blade tip timing stream: arrival times (s) and probe indices, '
                           'OPR times (s); probe angles nominal (rad, from the OPR in the '
                           'direction of rotation); ground truth in the btt_truth group'}


def _attrs(scenario: Scenario) -> dict[str, Any]:
    labels = scenario.labels()
    return {'format': DATASET_FORMAT, 'scenario_id': scenario.scenario_id,
            'sample_rate': float(scenario.config.sample_rate),
            'duration_s': scenario.duration_s, 'seed': scenario.seed,
            'channels': list(CHANNELS), 'units': list(CHANNEL_UNITS),
            'healthy': scenario.healthy,
            'crack_onset_s': scenario.crack_onset_s,
            'true_crack_depth_ratio': scenario.crack_depth_ratio,
            'true_crack_blades': list(scenario.crack_blades),
            'config': json.loads(scenario.config.to_json()),
            'settings': json.loads(json.dumps(dict(scenario.settings), default=list)),
            'labels': {k: (None if isinstance(v, float) and v != v else v)
                       for k, v in labels.items()}}


def write_scenario(scenario: Scenario, out_dir: str | Path,
                   chunk_s: float = DEFAULT_CHUNK_S) -> ScenarioResult:
    """Simulate one scenario and stream it into its zarr store (runs on a Dask worker).

    The store is written under a temporary name, renamed when complete, and the
    completion marker is written last (atomically), so an interrupted scenario leaves no
    marker and is redone by the next run.

    Parameters
    ----------
    scenario : Scenario
    out_dir : str or path
        The dataset directory (must be reachable from the worker).
    chunk_s : float
        Samples simulated, held and written at a time, and the store's chunk (s).

    Returns
    -------
    ScenarioResult
    """
    out_dir = Path(out_dir)
    store, part, marker = _paths(out_dir, scenario.scenario_id)
    if marker.exists():
        return ScenarioResult(scenario.scenario_id, scenario.samples, scenario.duration_s,
                              0.0, 0.0, _peak_rss(), skipped=True)
    wall0, cpu0 = time.perf_counter(), time.process_time()
    for stale in (store, part):
        shutil.rmtree(stale, ignore_errors=True)
    fs = float(scenario.config.sample_rate)
    n = scenario.samples
    chunk = min(n, chunk_samples(fs, chunk_s))
    arrays = [(name, {'_ARRAY_DIMENSIONS': ['time'], 'units': unit, 'long_name': long_name})
              for name, unit, long_name in [('time', 's', 'simulated time')] + [
                  (ch, u, LONG_NAMES[ch]) for ch, u in zip(CHANNELS, CHANNEL_UNITS)]]
    simulate_s = 0.0
    btt_arrays = btt_store_arrays()
    btt_names = {attrs['record']: name for name, _, attrs in btt_arrays}
    try:
        writer = ZarrV2Writer(part, n, chunk, arrays, _attrs(scenario),
                              groups={BTT_GROUP: btt_store_config(scenario.config),
                                      BTT_TRUTH_GROUP: {'description': 'ground truth of the '
                                                        'btt group, for scoring only'}},
                              appended=btt_arrays)
        c0 = time.process_time()
        sim = RigSimulator(scenario.config)
        build_s = time.process_time() - c0
        while sim.sample_index < n:
            c0 = time.process_time()
            block = sim.step(min(chunk, n - sim.sample_index))
            simulate_s += time.process_time() - c0
            columns = {ch: block.data[:, j] for j, ch in enumerate(CHANNELS)}
            columns['time'] = block.times
            writer.write(block.start_index, columns)
            writer.extend({btt_names[k]: v for k, v in block.btt.records().items()})
        writer.close()
    except BaseException:
        shutil.rmtree(part, ignore_errors=True)  # a failed scenario leaves no partial store
        raise
    os.replace(part, store)
    result = ScenarioResult(scenario.scenario_id, n, n / fs, time.perf_counter() - wall0,
                            time.process_time() - cpu0, _peak_rss(), build_cpu_s=build_s,
                            simulate_cpu_s=simulate_s)
    with atomic_path(marker, 'marker') as tmp:
        tmp.write_text(json.dumps(dataclasses.asdict(result)))
    return result


def chunk_samples(fs_hz: float, chunk_s: float) -> int:
    """Return the streaming chunk (samples): ``chunk_s`` rounded to whole scheduling ticks.

    The stepper's stream is bit-for-bit the same however it is cut (test_stepper), so the
    rounding is not needed for reproducibility; it keeps the store's chunks on whole
    multiples of the 0.01 s scenario grid and of the second, which readers find natural.
    """
    unit = math.lcm(*(max(1, int(round(t * fs_hz))) for t in (SCENARIO_TICK_S, 1.0)))
    return unit * max(1, int(round(chunk_s * fs_hz / unit)))


def _peak_rss() -> int:
    return int(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss) * 1024


def open_client(scheduler: str | None = None, workers: int | None = None):
    """Return a ``dask.distributed.Client``: on ``scheduler`` or on a new LocalCluster.

    Parameters
    ----------
    scheduler : str, optional
        Address of a running scheduler (``tcp://host:8786``); None starts a LocalCluster.
    workers : int, optional
        Worker processes of the LocalCluster (default: one per core), one thread each.
    """
    from dask.distributed import Client, LocalCluster

    if scheduler:
        return Client(scheduler)
    import dask

    count = workers or len(os.sched_getaffinity(0))
    # The workers' statistical profiler samples every task's stack each 10 ms: measurable CPU
    # beside a compute-bound task (benchmarks/bench_dataset.py), and nobody reads it here.
    # Dask sets MALLOC_TRIM_THRESHOLD_=65536 in its workers: glibc then serves every large
    # array from fresh mmap pages, and the stepper's per-block temporaries ran 1.5x slower in
    # CPU time on a worker than in a plain process (benchmarks/bench_dataset.py); None unsets.
    with dask.config.set({'distributed.worker.profile.enabled': False,
                          'distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_': None}):
        cluster = LocalCluster(n_workers=count, threads_per_worker=1, processes=True,
                               dashboard_address=':0', silence_logs=40)  # any free port
    return Client(cluster)


def _close_client(client) -> None:
    cluster = getattr(client, 'cluster', None)
    client.close()
    if cluster is not None:
        cluster.close()


def _check_out_dir(out_dir: Path, suite: Suite) -> None:
    manifest = out_dir / 'dataset.json'
    if manifest.exists():
        try:
            held = json.loads(manifest.read_text()).get('suite')
        except (OSError, ValueError):
            held = None
        if held != suite.name:
            raise OutputError(f'out={str(out_dir)!r} holds a dataset of suite {held!r}, not '
                              f'{suite.name!r}: give another directory')
    elif out_dir.exists() and any(out_dir.iterdir()):
        raise OutputError(f'out={str(out_dir)!r} is not empty and holds no dataset: give a '
                          'new or empty directory')


def _write_json(path: Path, data: Any) -> None:
    with atomic_path(path, 'out') as tmp:
        tmp.write_text(json.dumps(data, indent=1, default=str))
        tmp.chmod(0o644)


def write_labels(out_dir: Path, scenarios: Iterable[Scenario]) -> Path:
    """Write ``labels.parquet`` for the finished ``scenarios`` (atomically)."""
    import pandas as pd

    rows = []
    for s in scenarios:
        row = s.labels()
        row['store'] = f'scenarios/{s.scenario_id}.zarr'
        rows.append(row)
    frame = pd.DataFrame(rows)
    path = out_dir / 'labels.parquet'
    with atomic_path(path, 'out') as tmp:
        frame.to_parquet(tmp, index=False)
        tmp.chmod(0o644)
    return path


def generate(suite: Suite, out_dir: str | Path, *, client=None, scheduler: str | None = None,
             workers: int | None = None, chunk_s: float = DEFAULT_CHUNK_S,
             suite_text: str | None = None,
             on_result: Callable[[str, str], None] | None = None) -> GenerationReport:
    """Generate the dataset of ``suite`` into ``out_dir`` (resuming a previous run).

    Parameters
    ----------
    suite : Suite
    out_dir : str or path
        New, empty, or holding an interrupted run of the same suite.
    client : dask.distributed.Client, optional
        Use this client; else one is opened with ``scheduler``/``workers``
        (see :func:`open_client`) and closed at the end.
    chunk_s : float
        Streaming chunk and store chunk (s).
    suite_text : str, optional
        The suite file's text, copied to ``DIR/suite.yaml``.
    on_result : callable, optional
        Called with ``(scenario_id, 'done' | 'skipped' | reason)`` as scenarios finish.

    Raises
    ------
    OutputError
        If ``out_dir`` cannot be used.
    """
    from dask.distributed import as_completed

    out_dir = Path(out_dir)
    if not 0 < chunk_s <= MAX_CHUNK_S:
        raise ConfigError(f'chunk_s={chunk_s!r} is out of range: allowed 0 < chunk_s <= '
                          f'{MAX_CHUNK_S:g} (s)')
    _check_out_dir(out_dir, suite)
    if not out_dir.is_dir():
        check_output_path(out_dir)  # its parent exists and is writable
        out_dir.mkdir()
    check_output_path(out_dir / 'dataset.json')
    (out_dir / 'scenarios').mkdir(exist_ok=True)
    _write_json(out_dir / 'dataset.json', {
        'format': DATASET_FORMAT, 'suite': suite.name, 'description': suite.description,
        'channels': list(CHANNELS), 'units': dict(zip(CHANNELS, CHANNEL_UNITS)),
        'stores': 'scenarios/<scenario_id>.zarr (zarr v2, xarray)',
        'labels': 'labels.parquet', 'scenarios': len(suite.scenarios()),
        'btt': {'stream': f'group {BTT_GROUP}: ' + ', '.join(
                    f'{n.split("/")[1]} ({a["units"]})' for n, _, a in btt_store_arrays()
                    if n.startswith(BTT_GROUP + '/')) + '; configuration in its attributes',
                'truth': f'group {BTT_TRUTH_GROUP} (per arrival, incl. the blade index)'},
        'detector': dict(suite.detector)})
    if suite_text is not None:
        with atomic_path(out_dir / 'suite.yaml', 'out') as tmp:
            tmp.write_text(suite_text)
    scenarios = suite.scenarios()
    by_id = {s.scenario_id: s for s in scenarios}
    wall0 = time.perf_counter()
    done: list[ScenarioResult] = []
    failed: dict[str, str] = {}
    todo = []
    for s in scenarios:
        if is_done(out_dir, s.scenario_id):
            done.append(ScenarioResult(s.scenario_id, s.samples, s.duration_s, 0.0, 0.0, 0,
                                       skipped=True))
            if on_result:
                on_result(s.scenario_id, 'skipped')
        else:
            todo.append(s)
    if todo:
        own = client is None
        client = open_client(scheduler, workers) if own else client
        try:
            futures = [client.submit(write_scenario, s, str(out_dir.resolve()), chunk_s,
                                     key=f'dataset-{s.scenario_id}', pure=False)
                       for s in todo]
            ids = {f.key: f.key[len('dataset-'):] for f in futures}
            for future in as_completed(futures):
                sid = ids[future.key]
                if future.status == 'finished':
                    done.append(future.result())
                    if on_result:
                        on_result(sid, 'done')
                else:
                    exc = future.exception()
                    failed[sid] = f'{type(exc).__name__}: {exc}'.splitlines()[0]
                    if on_result:
                        on_result(sid, failed[sid])
        finally:
            if own:
                _close_client(client)
    finished = [by_id[r.scenario_id] for r in done]
    finished.sort(key=lambda s: s.index)
    write_labels(out_dir, finished)
    failures = out_dir / 'failures.json'
    if failed:
        _write_json(failures, failed)
    elif failures.exists():
        failures.unlink()
    return GenerationReport(out_dir, done, failed, time.perf_counter() - wall0)


_DESCRIPTION = ('Simulate every scenario of a suite on Dask and write a labelled dataset '
                '(zarr stores per scenario + labels.parquet).')
_HELP = 'generate a labelled dataset of a scenario suite on Dask'


def _add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument('suite', metavar='SUITE.yaml', help='scenario suite file')
    p.add_argument('--out', required=True, metavar='DIR',
                   help='dataset directory (new, or an interrupted run to resume)')
    p.add_argument('--scheduler', metavar='ADDRESS',
                   help='existing Dask scheduler, e.g. tcp://host:8786 (default: a '
                        'LocalCluster on this machine); DIR must be reachable by its workers')
    p.add_argument('--workers', type=int, metavar='N',
                   help='LocalCluster worker processes (default: one per core)')
    p.add_argument('--chunk', type=float, default=DEFAULT_CHUNK_S, metavar='S',
                   help=f'streaming and store chunk in seconds (default {DEFAULT_CHUNK_S:g}, '
                        f'at most {MAX_CHUNK_S:g})')
    p.add_argument('--quiet', action='store_true', help='print only errors')
    p.set_defaults(func=run)


def build_parser() -> argparse.ArgumentParser:
    """Return the parser of ``bladerotor dataset`` (standalone: ``python -m``)."""
    p = argparse.ArgumentParser(prog='bladerotor dataset', description=_DESCRIPTION)
    _add_arguments(p)
    return p


def add_subparser(subparsers: Any) -> argparse.ArgumentParser:
    """Register ``dataset`` on the ``bladerotor`` subcommand parsers."""
    p = subparsers.add_parser('dataset', help=_HELP, description=_DESCRIPTION)
    _add_arguments(p)
    return p


class _Progress:
    """tqdm bar on a terminal, nothing otherwise; failures always go to stderr."""

    def __init__(self, total: int, enabled: bool) -> None:
        self._bar = None
        if enabled and sys.stderr.isatty():
            from tqdm import tqdm
            self._bar = tqdm(total=total, unit='scenario', file=sys.stderr)

    def __call__(self, scenario_id: str, outcome: str) -> None:
        if outcome not in ('done', 'skipped'):
            message = f'bladerotor dataset: scenario {scenario_id} failed: {outcome}'
            if self._bar is not None:
                self._bar.write(message, file=sys.stderr)
            else:
                print(message, file=sys.stderr, flush=True)
        if self._bar is not None:
            self._bar.update(1)

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()


def run(args: argparse.Namespace) -> int:
    """Run ``bladerotor dataset`` on parsed arguments; return the exit status.

    Raises
    ------
    ConfigError, OutputError
        For a refused suite, option or output directory (one line).
    """
    if args.workers is not None and not 1 <= args.workers <= 1024:
        raise ConfigError(f'workers={args.workers!r} is out of range: allowed '
                          '1 <= workers <= 1024')
    suite = load_suite(args.suite)
    count = len(suite.scenarios())
    progress = _Progress(count, not args.quiet)
    try:
        report = generate(suite, args.out, scheduler=args.scheduler, workers=args.workers,
                          chunk_s=args.chunk, suite_text=Path(args.suite).read_text(),
                          on_result=progress)
    finally:
        progress.close()
    if not args.quiet:
        new = [r for r in report.done if not r.skipped]
        sim_s = sum(r.simulated_s for r in new)
        print(f'wrote {report.out_dir}: {len(report.done)}/{count} scenarios '
              f'({len(report.done) - len(new)} already done), {sim_s:g} s simulated in '
              f'{report.wall_s:.1f} s ({sim_s / max(report.wall_s, 1e-9):.0f}x real time)'
              + (f', {len(report.failed)} failed (failures.json)' if report.failed else ''))
    return 1 if report.failed else 0


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``python -m bladerotor_ros.bench.dataset``; return the exit status."""
    from bladerotor_ros.apps.options import run_standalone

    return run_standalone(build_parser(), argv)


if __name__ == '__main__':
    sys.exit(main())
