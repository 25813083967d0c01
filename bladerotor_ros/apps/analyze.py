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
"""Offline crack analysis of a ``bladerotor simulate`` file: ``bladerotor analyze FILE.npz``.

Runs exactly the monitor node's analysis (:mod:`.spectral` order tracking and rolling order
spectra, :mod:`.detector` law-aware crack detector) over the recorded channels, block by
block as a stream would arrive.  Only the measured channels (x, y, torsion, torsion_rate,
shaft_angle) and the sample rate are read from the file, plus the vane and blade counts when
``--vane-count``/``--blade-count`` (short ``--vanes``/``--blades``) are not given; the
stored rig configuration (which holds the true crack depth) is never used by the analysis,
only for one warning (below).

The first ``--baseline-duration`` seconds of the file are the healthy baseline unless
``--baseline`` names another simulate file (learned over all of it) or a baseline JSON.
Without ``--baseline``, a crack present in those first seconds becomes the baseline and is
not detected: when the stored configuration says so (``crack_depth_ratio > 0`` there, or a
scenario that sets it within the learning window), a warning on stderr (and in the JSON's
``warnings``) says to give a healthy reference.

Every input is checked before the work: a file that is not an ``.npz``, truncated or empty,
channels that are complex, not 1-D or of unequal length, a ``sample_rate`` that is not one
number in the table's range, a baseline JSON without phasors (for
``baseline_mode=vector``), and output paths (``--save-baseline``, ``--rrd-path``) that
cannot be written: one line, status 2.  ``--save-baseline`` is written atomically.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
from pathlib import Path
from typing import Any, Iterator, Mapping, Sequence
import zipfile

import numpy as np

from bladerotor_ros.analysis.baseline import Baseline
from bladerotor_ros.analysis.detector import CrackDetector
from bladerotor_ros.analysis.feed import ANALYSIS_CHANNELS
from bladerotor_ros.analysis.indicators import CrackAssessment
from bladerotor_ros.analysis.monitor_config import (
    CHANNEL_UNITS,
    make_tracker,
    MONITOR_PARAMETERS_BY_NAME,
    MonitorConfig,
)
from bladerotor_ros.analysis.spectral import OrderSpectrum, OrderTracker
from bladerotor_ros.common.units import rad_s_to_rpm
from bladerotor_ros.model.config import PARAMETERS_BY_NAME
from bladerotor_ros.model.parameters import ConfigError
from bladerotor_ros.model.scenario import parse_scenario, scenario_values

__all__ = ['AnalysisResult', 'add_subparser', 'analyze_arrays',
           'fault_in_learning_window', 'learn_baseline', 'load_recording']

#: The key each analysed channel (:data:`~bladerotor_ros.analysis.feed.ANALYSIS_CHANNELS`) has
#: in a ``bladerotor simulate`` file.
_NPZ_KEYS = {'x': 'x', 'y': 'y', 'torsion_angle': 'torsion', 'torsion_rate': 'torsion_rate'}
#: Samples fed per call (the result does not depend on it; it bounds the memory).
_BLOCK = 65536


@dataclasses.dataclass
class AnalysisResult:
    """What the detector made of a recording."""

    assessment: CrackAssessment | None       # after the last spectrum
    spectrum: OrderSpectrum | None           # last spectrum
    crack_detected: bool                     # alarm raised at any time after learning
    first_alarm_s: float | None              # sim time of the first alarm (s)
    first_warn_s: float | None
    alarm_spectra: int                       # spectra with the alarm on
    spectra: int
    baseline: Baseline | None
    gaps: int
    channels: tuple[str, ...]

    def to_dict(self, max_order: float) -> dict[str, Any]:
        """Return the ``--json`` object."""
        out: dict[str, Any] = {
            'crack_detected': self.crack_detected,
            'level': self.assessment.level if self.assessment else 'OK',
            'message': self.assessment.message if self.assessment else 'no full window',
            'first_alarm_time_s': self.first_alarm_s,
            'first_warn_time_s': self.first_warn_s,
            'alarm_spectra': self.alarm_spectra,
            'spectra': self.spectra,
            'gaps': self.gaps,
            'indicators': [r.to_dict() for r in (self.assessment.readings
                                                 if self.assessment else ())],
            'one_x': dict(self.assessment.one_x) if self.assessment else {},
            'baseline': self.baseline.to_dict() if self.baseline else None,
            'judgement': _state_dict(self.assessment.state if self.assessment else None),
        }
        if self.spectrum is not None:
            keep = self.spectrum.orders <= max_order
            orders = [round(float(o), 6) for o in self.spectrum.orders[keep]]
            out['spectrum_orders'] = {ch: orders for ch in self.channels}
            out['spectrum_amplitudes'] = {
                ch: [float(a) for a in self.spectrum.amplitudes[i, keep]]
                for i, ch in enumerate(self.channels)}
            out['spectrum_units'] = {ch: CHANNEL_UNITS[ch] for ch in self.channels}
            out['spectrum_time_s'] = [self.spectrum.t_start_s, self.spectrum.t_end_s]
            out['mean_speed_rpm'] = rad_s_to_rpm(self.spectrum.mean_speed_rad_s)
        else:
            out['spectrum_orders'] = {ch: [] for ch in self.channels}
            out['spectrum_amplitudes'] = {ch: [] for ch in self.channels}
        return out


def _state_dict(state: Any) -> dict[str, Any] | None:
    """Return the detector's state (transients.DetectorState) for JSON (NaN as null)."""
    if state is None:
        return None
    rate = state.speed_rate_rpm_s
    return {'mode': state.mode, 'reason': state.reason, 'speed_rpm': state.speed_rpm,
            'speed_rate_rpm_s': rate if math.isfinite(rate) else None,
            'baseline_speed_rpm': state.baseline_speed_rpm, 'bands_rpm': list(state.bands_rpm)}


#: The sample rate a file may declare (Hz): the rig's own ``sample_rate`` range.
_FS_SPEC = PARAMETERS_BY_NAME['sample_rate']


def load_recording(path: str | Path, what: str = 'file') -> dict[str, Any]:
    """Return the measured channels of a ``bladerotor simulate`` file.

    Parameters
    ----------
    path : str or pathlib.Path
        The ``.npz`` file.
    what : str
        Name of the argument that gave ``path`` (``file``, ``baseline``), used in errors.

    Returns
    -------
    dict
        ``data`` (n, 4) in :data:`ANALYSIS_CHANNELS` order, ``shaft_angle`` (rad), ``fs``
        (Hz), ``start_index`` (running index of the first sample), ``vanes``/``blades``
        (int or None), ``config`` (the stored rig configuration as a dict, or None; only
        used to warn about a fault inside the learning window), ``keyphasor_times_s``
        (the keyphasor pulse times, s, or None if the file has none).

    Raises
    ------
    ConfigError
        If the file cannot be read, is not an ``.npz`` (zip) file, is truncated, lacks a
        channel, or holds channels that are not real 1-D arrays of one length, or an
        ``fs`` that is not one number inside the rig's ``sample_rate`` range.
    """
    path = Path(path)
    name = f'{what}={str(path)!r}'
    try:
        if not zipfile.is_zipfile(path):
            if path.is_dir() or not path.exists():
                open(path, 'rb').close()   # raises the OSError that says why
            raise ConfigError(f'{name} is not an .npz file (not a zip archive)')
        with np.load(path, allow_pickle=False) as f:
            missing = [k for k in (*_NPZ_KEYS.values(), 'shaft_angle', 'sample_rate')
                       if k not in f]
            if missing:
                raise ConfigError(f'{name} is not a bladerotor simulate file: '
                                  f'missing {", ".join(missing)}')
            columns = {key: _real_column(f[key], key, name)
                       for key in (*_NPZ_KEYS.values(), 'shaft_angle')}
            lengths = {len(c) for c in columns.values()}
            if len(lengths) != 1:
                raise ConfigError(f'{name}: channels differ in length '
                                  f'({", ".join(f"{k}: {len(c)}" for k, c in columns.items())})')
            fs = _scalar(f['sample_rate'], 'sample_rate', name, float)
            t = _real_column(f['t'], 't', name) if 't' in f else None
            vanes = (_scalar(f['vane_count'], 'vane_count', name, int)
                     if 'vane_count' in f else None)
            blades = (_scalar(f['blade_count'], 'blade_count', name, int)
                      if 'blade_count' in f else None)
            config = _stored_config(f['config']) if 'config' in f else None
            pulses = (_real_column(f['keyphasor_times_s'], 'keyphasor_times_s', name)
                      if 'keyphasor_times_s' in f else None)
    except OSError as exc:
        raise ConfigError(f'{name} cannot be read: {exc.strerror or exc}') from None
    except ConfigError:
        raise
    except Exception as exc:  # noqa: BLE001 - zlib/zip/npy errors of a damaged file
        raise ConfigError(f'{name} is damaged or truncated ({type(exc).__name__}: '
                          f'{" ".join(str(exc).split())[:120]})') from None
    if not (math.isfinite(fs) and _FS_SPEC.minimum <= fs <= _FS_SPEC.maximum):
        raise ConfigError(f'{name}: sample_rate={fs!r} is out of range: allowed '
                          f'{_FS_SPEC.describe_range()} (Hz)')
    start_index = 0
    if t is not None and t.size:
        if not math.isfinite(t[0]) or abs(t[0] * fs) > 2.0 ** 53:
            raise ConfigError(f'{name}: t[0]={t[0]!r} must be a finite time (s)')
        start_index = int(round(t[0] * fs))
    data = np.stack([columns[_NPZ_KEYS[c]] for c in ANALYSIS_CHANNELS], axis=1)
    return {'data': data, 'shaft_angle': columns['shaft_angle'], 'sample_rate': fs,
            'start_index': start_index, 'vane_count': vanes, 'blade_count': blades,
            'config': config, 'keyphasor_times_s': pulses}


def _real_column(value: np.ndarray, key: str, name: str) -> np.ndarray:
    """Return ``value`` as a float 1-D array, refusing complex, text and n-D arrays."""
    if value.dtype.kind not in 'fiu':
        raise ConfigError(f'{name}: {key} has dtype {value.dtype}: allowed real numbers '
                          '(float or integer)')
    if value.ndim != 1:
        raise ConfigError(f'{name}: {key} has shape {value.shape}: allowed one column (n,)')
    return np.asarray(value, dtype=float)


def _scalar(value: np.ndarray, key: str, name: str, kind: type) -> Any:
    """Return the one number ``value`` holds as ``kind``."""
    allowed = 'fiu' if kind is float else 'iu'
    if value.dtype.kind not in allowed or value.size != 1:
        raise ConfigError(f'{name}: {key} holds {value.dtype} of shape {value.shape}: '
                          f'allowed one {"number" if kind is float else "integer"}')
    return kind(value.reshape(()).item())


def _stored_config(value: np.ndarray) -> dict[str, Any] | None:
    """Return the stored rig configuration (JSON text), or None if it is not readable."""
    try:
        out = json.loads(str(value.reshape(()).item()))
    except (ValueError, TypeError):
        return None
    return out if isinstance(out, dict) else None


def fault_in_learning_window(recording: Mapping[str, Any], config: MonitorConfig
                             ) -> str | None:
    """Return why the learning window of ``recording`` may hold a crack, or None.

    Looks at the rig configuration stored in the file (the analysis itself never does):
    ``crack_depth_ratio`` at the first sample, at every scenario key frame up to the end of
    learning (``baseline_duration`` after the first sample) and at that end.
    """
    stored = recording.get('config')
    if not stored:
        return None
    try:
        frames = parse_scenario(str(stored.get('scenario', '') or ''), PARAMETERS_BY_NAME)
        depth0 = float(stored.get('crack_depth_ratio', 0.0) or 0.0)
    except (ConfigError, TypeError, ValueError):
        return None
    t0 = recording['start_index'] / recording['sample_rate']
    t_end = t0 + config.baseline_duration  # the last learned spectrum ends by then
    times = [t0] + [t for t, _ in frames if t0 < t <= t_end] + [t_end]
    for t in times:
        depth = scenario_values(frames, t).get('crack_depth_ratio', depth0)
        if depth > 0:
            return (f'crack_depth_ratio={depth:g} at t={t:g} s in the file\'s configuration, '
                    f'inside the learning window (t={t0:.4g}-{t_end:.4g} s)')
    return None


def _feed(tracker: OrderTracker, data: np.ndarray, angle: np.ndarray,
          start_index: int) -> Iterator[OrderSpectrum]:
    """Yield the spectra of the finite runs of ``data`` (a bad sample is a gap)."""
    ok = np.isfinite(data).all(axis=1) & np.isfinite(angle)
    for i in range(0, data.shape[0], _BLOCK):
        idx = np.flatnonzero(ok[i:i + _BLOCK])
        if idx.size == 0:
            continue
        breaks = np.flatnonzero(np.diff(idx) != 1) + 1
        for run in np.split(idx, breaks):
            lo, hi = i + run[0], i + run[-1] + 1
            yield from tracker.push(start_index + lo, data[lo:hi], angle[lo:hi])


def analyze_arrays(data: np.ndarray, shaft_angle_rad: np.ndarray, fs_hz: float,
                   config: MonitorConfig, *, baseline: Baseline | None = None,
                   start_index: int = 0,
                   channels: Sequence[str] = ANALYSIS_CHANNELS) -> AnalysisResult:
    """Run the monitor's order tracking and crack detector over whole arrays.

    Parameters
    ----------
    data : numpy.ndarray, shape (n, len(channels))
        Channel samples (m, rad, rad/s).  Non-finite samples are dropped and split the
        record (the window restarts after them, as in the node).
    shaft_angle_rad : numpy.ndarray, shape (n,)
        Measured shaft angle, wrapped or not (rad).
    fs_hz : float
        Sample rate (Hz).
    config : MonitorConfig
    baseline : Baseline, optional
        Use this instead of learning one from the start of the data.
    start_index : int
        Running index of the first sample.
    channels : sequence of str
        Names of the columns of ``data``.

    Returns
    -------
    AnalysisResult
    """
    data = np.asarray(data, dtype=float)
    angle = np.mod(np.asarray(shaft_angle_rad, dtype=float), 2.0 * math.pi)
    channels = tuple(channels)
    detector = CrackDetector(config, channels, baseline=baseline)
    tracker = make_tracker(config, len(channels), fs_hz)
    last_assessment = None
    last_spectrum = None
    first_alarm = first_warn = None
    alarm_spectra = spectra = 0
    for spectrum in _feed(tracker, data, angle, start_index):
        spectra += 1
        last_spectrum = spectrum
        last_assessment = detector.update(spectrum, channels)
        if last_assessment.crack_detected:
            alarm_spectra += 1
            if first_alarm is None:
                first_alarm = last_assessment.time_s
        if last_assessment.level != 'OK' and first_warn is None:
            first_warn = last_assessment.time_s
    detector.finish_learning()  # a record shorter than the learning time: keep what it had
    return AnalysisResult(last_assessment, last_spectrum, first_alarm is not None, first_alarm,
                          first_warn, alarm_spectra, spectra, detector.baseline, tracker.gaps,
                          channels)


def learn_baseline(data: np.ndarray, shaft_angle_rad: np.ndarray, fs_hz: float,
                   config: MonitorConfig, *, start_index: int = 0,
                   channels: Sequence[str] = ANALYSIS_CHANNELS) -> Baseline:
    """Return the healthy baseline learned over all of a (healthy) recording.

    Raises
    ------
    ConfigError
        If the recording is shorter than one analysis window.
    """
    data = np.asarray(data, dtype=float)
    duration = data.shape[0] / fs_hz
    learn_cfg = config.replace(baseline_duration=min(36000.0, duration + 1.0), baseline_file='')
    detector = CrackDetector(learn_cfg, channels)
    tracker = make_tracker(learn_cfg, len(channels), fs_hz)
    angle = np.mod(np.asarray(shaft_angle_rad, dtype=float), 2.0 * math.pi)
    for spectrum in _feed(tracker, data, angle, start_index):
        detector.update(spectrum, channels)
    detector.finish_learning()
    if detector.baseline is None or detector.baseline.spectra == 0:
        raise ConfigError(f'baseline: the recording ({duration:.3g} s) holds no full analysis '
                          f'window ({config.window_revolutions} revolutions)')
    return detector.baseline


def _parse_param(text: str) -> tuple[str, Any]:
    if '=' not in text:
        raise ConfigError(f'--param {text!r} must be NAME=VALUE')
    name, value = (s.strip() for s in text.split('=', 1))
    specs = MONITOR_PARAMETERS_BY_NAME
    if name not in specs:
        raise ConfigError(f'--param {name!r} is not a monitor parameter: allowed '
                          + ', '.join(sorted(specs)))
    kind = specs[name].kind
    try:
        if kind is bool:
            return name, value.lower() in ('1', 'true', 'yes', 'on')
        if kind is int:
            return name, int(value)
        if kind is float:
            return name, float(value)
    except ValueError:
        raise ConfigError(f'{name}={value!r} must be a number') from None
    return name, value


def monitor_config_from_args(args: argparse.Namespace, recording: Mapping[str, Any]
                             ) -> MonitorConfig:
    """Return the MonitorConfig of the command line (counts from the file by default)."""
    values: dict[str, Any] = dict(_parse_param(p) for p in (args.param or ()))
    vanes = args.vane_count if args.vane_count is not None else recording.get('vane_count')
    blades = args.blade_count if args.blade_count is not None else recording.get('blade_count')
    if vanes is None or blades is None:
        raise ConfigError('vane_count/blade_count: the file does not say; give --vanes and '
                          '--blades')
    values['vane_count'], values['blade_count'] = vanes, blades
    if args.baseline_duration is not None:
        values['baseline_duration'] = args.baseline_duration
    return MonitorConfig(values)


def _cmd_analyze(args: argparse.Namespace) -> int:
    import sys

    from bladerotor_ros.common.outputs import check_output_path
    for flag, value in (('save-baseline', args.save_baseline), ('rrd_path', args.rrd_path)):
        if value:
            check_output_path(value, flag)   # before the work, not after it
    views = None
    if args.slow_roll_rpm is not None and not args.plots:
        raise ConfigError(f'slow-roll-rpm={args.slow_roll_rpm[0]:g}:{args.slow_roll_rpm[1]:g} '
                          'applies to the transient views: allowed only with --plots DIR')
    if args.plots:
        from .transient_plots import check_plots_dir, require_matplotlib
        check_plots_dir(args.plots)
        require_matplotlib()
    recording = load_recording(args.file)
    config = monitor_config_from_args(args, recording)
    from .btt_offline import analyze_btt, btt_text, check_same_layout, load_btt
    file_btt = load_btt(args.file)      # never the btt_truth_* records
    base_btt, btt_note = None, ''
    if args.plots:
        from .transient_plots import check_pulses
        check_pulses(recording, f'file={str(args.file)!r}')
    baseline = None
    if args.baseline:
        if str(args.baseline).endswith('.json'):
            baseline = Baseline.load(args.baseline)
        else:
            base_rec = load_recording(args.baseline, 'baseline')
            if file_btt is not None:
                base_btt = load_btt(args.baseline, 'baseline')
                if base_btt is None:
                    btt_note = (f'baseline {args.baseline} has no BTT records: no BTT crack '
                                'decision')
                else:
                    check_same_layout(file_btt, base_btt, str(args.baseline))
            baseline = learn_baseline(base_rec['data'], base_rec['shaft_angle'],
                                      base_rec['sample_rate'], config,
                                      start_index=base_rec['start_index'])
        CrackDetector(config, ANALYSIS_CHANNELS, baseline=baseline)  # refuse it before work
    warnings = []
    if baseline is None:
        fault = fault_in_learning_window(recording, config)
        if fault:
            warnings.append(f'no healthy baseline given and the learning window may hold the '
                            f'fault: {fault}; a crack learned as baseline is not detected: '
                            f'give a healthy reference with --baseline HEALTHY.npz or '
                            f'BASELINE.json')
    for warning in warnings:
        print(f'bladerotor analyze: warning: {warning}', file=sys.stderr)
    result = analyze_arrays(recording['data'], recording['shaft_angle'], recording['sample_rate'],
                            config, baseline=baseline, start_index=recording['start_index'])
    if file_btt is not None and baseline is not None and base_btt is None and not btt_note:
        btt_note = (f'baseline {args.baseline} is a shaft baseline (JSON): no BTT crack '
                    'decision; give --baseline HEALTHY.npz of the same rig')
    btt_report = (analyze_btt(file_btt, base_btt, vane_count=config.vane_count,
                              baseline_note=btt_note) if file_btt is not None else None)
    no_btt = f'no BTT records in {args.file}: shaft analysis only'
    if args.rrd_path:
        from bladerotor_ros.recording.session import log_analysis_file
        log_analysis_file(args.rrd_path, recording, config, baseline=baseline,
                          btt=btt_report.recording_data() if btt_report is not None else None,
                          raw_decimation=args.raw_decimation)
    plot_paths = []
    if args.plots:
        from .transient_plots import transient_views, write_plots
        views = transient_views(recording, name=f'file={str(args.file)!r}',
                                max_order=config.spectrum_max_order,
                                slow_roll_rpm=args.slow_roll_rpm)
        plot_paths = write_plots(views, args.plots, title=Path(args.file).name)
    if args.save_baseline:
        if result.baseline is None or not result.baseline.amplitude:
            raise ConfigError('save-baseline: no baseline was learned (file too short?)')
        result.baseline.save(args.save_baseline)
    if args.json:
        out = result.to_dict(config.spectrum_max_order)
        out['warnings'] = warnings
        out['btt'] = (btt_report.to_dict() if btt_report is not None
                      else {'present': False, 'note': no_btt})
        if views is not None:
            out['transient'] = views.to_dict()
            out['plots'] = [str(p) for p in plot_paths]
        print(json.dumps(out))
        return 0
    a = result.assessment
    source = (f'from {args.baseline}' if args.baseline
              else f'first {config.baseline_duration:g} s')
    print(f'{args.file}: N_s={config.vane_count} N_d={config.blade_count}, '
          f'{result.spectra} spectra of {config.window_revolutions} rev, baseline {source}')
    if views is not None:
        _print_views(views, plot_paths)
    for line in (btt_text(btt_report) if btt_report is not None else [no_btt]):
        print(line)
    if a is None:
        print('no full analysis window in the file')
        return 0
    verdict = 'CRACK DETECTED' if result.crack_detected else 'no crack alarm'
    when = f' (first alarm at {result.first_alarm_s:.2f} s)' if result.first_alarm_s else ''
    print(f'{verdict}{when}; final status {a.level}: {a.message}')
    print(f'  {"channel":14s} {"order":>5s} {"label":>7s} {"amplitude":>11s} {"floor dB":>9s} '
          f'{"change dB":>9s} {"base dB":>8s} active')
    for r in a.readings:
        d = r.to_dict()
        over = '' if d['over_baseline_db'] is None else f'{d["over_baseline_db"]:.1f}'
        change = '' if d['change_snr_db'] is None else f'{d["change_snr_db"]:.1f}'
        print(f'  {d["channel"]:14s} {d["order"]:5d} {d["label"]:>7s} {d["amplitude"]:11.3e} '
              f'{d["snr_db"]:9.1f} {change:>9s} {over:>8s} {"yes" if d["active"] else ""}')
    return 0


def _print_views(views: Any, paths: Sequence[Path]) -> None:
    """Print the resonances of the Bode plot and the measured crossings."""
    v = views.vectors
    if v.speed_rpm.size:
        print(f'transient views: {v.speed_rpm.size} revolutions, '
              f'{v.speed_rpm.min():.0f}-{v.speed_rpm.max():.0f} rpm')
    for r in views.resonances:
        print(f'  1x resonance, probe {r.channel}: {r.speed_rpm:.1f} rpm ({r.frequency_hz:.2f} '
              f'Hz), {r.amplitude_m * 1e6:.1f} um 0-peak, lag {r.phase_lag_deg:.0f} deg, '
              f'AF {r.amplification_factor:.1f}')
    for c in views.crossings:
        print(f'  crossing, probe {c.channel}: {c.order}x at {c.speed_rpm:.1f} rpm '
              f'({c.frequency_hz:.2f} Hz, {c.snr_db:.0f} dB over the floor)')
    for p in paths:
        print(f'wrote {p}')


def add_subparser(subparsers: Any) -> argparse.ArgumentParser:
    """Register ``analyze`` on the ``bladerotor`` subcommand parsers."""
    from bladerotor_ros.model.parameters import flag_of
    from bladerotor_ros.recording import add_decimation_argument

    from .options import add_parameter_argument
    specs = MONITOR_PARAMETERS_BY_NAME
    p = subparsers.add_parser(
        'analyze', help='run the crack monitor offline on a simulate file',
        description='Order-track a bladerotor simulate file and run the law-aware crack '
                    'detector of the monitor node on it. The first baseline seconds of the '
                    'file are the healthy baseline unless --baseline is given.')
    p.add_argument('file', metavar='FILE.npz', help='file written by bladerotor simulate')
    add_parameter_argument(p, 'vane_count', specs, '--vanes', metavar='N',
                           help='stationary vane count N_s (default: from file)')
    add_parameter_argument(p, 'blade_count', specs, '--blades', metavar='N',
                           help='moving blade count N_d (default: from file)')
    p.add_argument('--baseline', metavar='FILE',
                   help='healthy reference: a simulate .npz (learned over all of it) or a '
                        'baseline .json')
    add_parameter_argument(p, 'baseline_duration', specs, metavar='S',
                           help='seconds at the start of FILE learned as baseline (default '
                                f'{specs["baseline_duration"].default:g}, the monitor\'s)')
    p.add_argument('--save-baseline', metavar='FILE.json', help='write the baseline used')
    p.add_argument('--param', action='append', metavar='NAME=VALUE',
                   help='any monitor parameter (repeatable), e.g. snr_threshold_db=15')
    p.add_argument('--json', action='store_true', help='print one JSON object')
    p.add_argument(flag_of('rrd_path'), '--rrd', dest='rrd_path', metavar='FILE.rrd',
                   help='also write a rerun recording (spectra, detector state, alarm events)')
    add_decimation_argument(p)
    p.add_argument('--plots', metavar='DIR',
                   help='also write the transient views as PNG into DIR (created if missing; '
                        'needs matplotlib): bode.png, polar.png, waterfall.png, campbell.png '
                        '(from x, y and the keyphasor pulses)')
    p.add_argument('--slow-roll-rpm', type=_slow_roll, metavar='LOW:HIGH',
                   help='with --plots: subtract the mean 1x vector over these speeds (rpm; '
                        'the probe runout at slow roll, API 684), e.g. 300:500')
    p.set_defaults(func=_cmd_analyze)
    return p


def _slow_roll(text: str) -> tuple[float, float]:
    """``--slow-roll-rpm LOW:HIGH``: two speeds (rpm), ``0 <= LOW < HIGH <= speed_rpm max``."""
    top = PARAMETERS_BY_NAME['speed_rpm'].maximum
    allowed = f'allowed LOW:HIGH in rpm with 0 <= LOW < HIGH <= {top:g}'
    try:
        low, high = (float(part) for part in str(text).split(':'))
    except ValueError:
        raise argparse.ArgumentTypeError(f'slow-roll-rpm={text!r}: {allowed}') from None
    if not (math.isfinite(low) and math.isfinite(high) and 0.0 <= low < high <= top):
        raise argparse.ArgumentTypeError(f'slow-roll-rpm={text!r}: {allowed}')
    return low, high
