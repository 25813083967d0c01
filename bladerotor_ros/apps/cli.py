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
"""The offline ``bladerotor`` command: simulate, laws, modes, campbell (and analyze, demo).

Runs the same physics API as the ROS nodes, without ROS.  A refused value exits with
status 2 and one line that names the flag (and the parameter behind it), the value and the
allowed range; SIGINT exits with status 130 and SIGTERM with 143, each with one line, and
no file is left half-written at an output path (:mod:`.outputs`).  A flag that sets a model
parameter is the parameter's name (``--sample-rate``, ``--crack-position``); four have a
short alias (``--vanes``, ``--blades``, ``--rpm``, ``--crack-depth``, :data:`MODEL_FLAGS`).

Start-up stays fast: this module imports only the standard library and the light
:mod:`.config`, :mod:`.options` and :mod:`.outputs`; numpy, scipy, rerun and the subcommands
that live with their part (:data:`PART_SUBCOMMANDS`) are imported when a subcommand runs.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
import signal
import sys
from typing import Any, Callable, Sequence

from bladerotor_ros.common.outputs import OutputError
from bladerotor_ros.model.config import PARAMETERS_BY_NAME, RigConfig
from bladerotor_ros.model.parameters import bounded, ConfigError, flag_of

from .options import add_parameter_argument, fail, OneLineParser

__all__ = ['main', 'build_parser', 'config_from_args', 'LIMITS', 'MODEL_FLAGS',
           'PART_SUBCOMMANDS']

#: Subcommands that live with their part: name -> (module, one-line help).  The module is
#: imported, and its ``add_subparser(subparsers)`` called, only when that subcommand runs
#: (or its own ``--help`` is asked for), so ``bladerotor --help`` does not pay for it.
PART_SUBCOMMANDS: dict[str, tuple[str, str]] = {
    'analyze': ('bladerotor_ros.apps.analyze', 'run the crack monitor offline on a simulate file'),
    'demo': ('bladerotor_ros.apps.demo',
             'rig + monitor + recorder: learn, inject a crack, raise the alarm'),
    'replay': ('bladerotor_ros.apps.replay',
               'publish a recorded session (rosbag2 bag) onto the rig topics, with /clock'),
    'dataset': ('bladerotor_ros.bench.dataset',
                'generate a labelled dataset of a scenario suite on Dask'),
    'score': ('bladerotor_ros.bench.scorecard',
              'score a detector over a dataset (detection probability, false alarms, latency)'),
    'bench-node': ('bladerotor_ros.bench.bench_node',
                   'score a ROS diagnosis node over a scenario suite'),
}

#: Size limits of the command line (inclusive): they keep a typo from asking for terabytes
#: or hours of work.  ``simulate`` memory is bounded whatever the duration (the record is
#: streamed to the file; the blade tip timing records are held in memory up to 16 MiB, then
#: spooled to a temporary file beside it: NpzStreamWriter).
LIMITS = {
    'duration': 3600.0,          # s, recorded by simulate
    'settle': 600.0,             # s, simulated and discarded first
    'samples': 100_000_000,      # (duration + settle) * sample_rate
    'max_order': 1000,           # laws, campbell
    'points': 2001,              # campbell speeds
}
#: File types ``campbell --out`` writes (matplotlib's Agg canvas).
PLOT_SUFFIXES = ('.png', '.pdf', '.svg', '.svgz', '.eps', '.ps', '.jpg', '.jpeg', '.tif',
                 '.tiff', '.webp')
#: Model parameters with a flag (:func:`.parameters.flag_of` of the name, ``--sample-rate``),
#: and the documented short aliases of some: parameter -> aliases.
MODEL_FLAGS: dict[str, tuple[str, ...]] = {
    'vane_count': ('--vanes',), 'blade_count': ('--blades',), 'speed_rpm': ('--rpm',),
    'crack_depth_ratio': ('--crack-depth',), 'crack_position': (), 'eccentricity': (),
    'mistuning': (), 'probe_noise_m': (), 'sample_rate': (), 'seed': (), 'crack_blades': (),
    'scenario': (), 'speed_wander_rpm': (), 'speed_wander_bandwidth_hz': (),
}


class Terminated(BaseException):
    """SIGTERM, raised in the main thread so that ``finally`` blocks clean up."""


def _model_argument(parser: argparse.ArgumentParser, name: str, **options: Any) -> None:
    """Add the flag of model parameter ``name`` (and its :data:`MODEL_FLAGS` aliases)."""
    add_parameter_argument(parser, name, PARAMETERS_BY_NAME, *MODEL_FLAGS[name], **options)


def _raw_decimation(text: str) -> int:
    """``--raw-decimation``'s check (the recorder's spec), without importing the recording."""
    from bladerotor_ros.wire.node_parameters import NODE_PARAMETERS_BY_NAME
    return NODE_PARAMETERS_BY_NAME['recorder']['raw_decimation'].parse_argument(text)


def add_config_arguments(parser: argparse.ArgumentParser) -> None:
    """Add ``--config`` and the common model overrides to ``parser``."""
    parser.add_argument('--config', metavar='FILE.yaml',
                        help='rig parameters (ROS params-file layout or plain mapping, '
                             'at most 1 MiB, no YAML aliases)')
    _model_argument(parser, 'vane_count', metavar='N', help='stationary vane count N_s')
    _model_argument(parser, 'blade_count', metavar='N', help='moving blade count N_d')
    _model_argument(parser, 'speed_rpm', metavar='RPM', help='shaft speed (rpm)')


def _with_flag(message: str, args: argparse.Namespace) -> str:
    """Name the flag the user typed in a refusal that names the parameter behind it."""
    for name in MODEL_FLAGS:
        if getattr(args, name, None) is not None and message.startswith(f'{name}='):
            return f'{flag_of(name)} ({name})={message[len(name) + 1:]}'
    return message


def config_from_args(args: argparse.Namespace) -> RigConfig:
    """Return the :class:`RigConfig` of ``--config`` plus the command-line overrides."""
    overrides: dict[str, Any] = {}
    for name in MODEL_FLAGS:
        value = getattr(args, name, None)
        if value is not None:
            overrides[name] = list(value) if name == 'crack_blades' else value
    if getattr(args, 'no_aero', False):
        overrides['aero_enabled'] = False
    try:
        if args.config:  # imported here: the node tables load the analysis (scipy.signal)
            from bladerotor_ros.wire.node_parameters import load_rig_yaml
            return load_rig_yaml(args.config, **overrides)
        return RigConfig(overrides)
    except ConfigError as exc:
        raise ConfigError(_with_flag(str(exc), args)) from None


def _crack_blade(text: str) -> int:
    return bounded('crack_blades', int, 0, PARAMETERS_BY_NAME['crack_blades'].maximum)(text)


def _cmd_simulate(args: argparse.Namespace) -> int:
    from bladerotor_ros.common.outputs import check_output_path
    from bladerotor_ros.model.simulation import SimulationError
    cfg = config_from_args(args)
    samples = (args.duration + args.settle) * cfg.sample_rate
    if samples > LIMITS['samples']:
        fail(f'--duration + --settle = {args.duration + args.settle:g} s at sample_rate='
             f'{cfg.sample_rate:g} Hz is {samples:.3g} samples: allowed at most '
             f'{LIMITS["samples"]:.3g} samples per run')
    out = check_output_path(args.out, 'out')
    if out.suffix != '.npz':
        fail(f'out={args.out!r} must end in .npz')
    if args.rrd_path:
        check_output_path(args.rrd_path, 'rrd_path')
    from bladerotor_ros.model.checks import amplitude_warnings, configuration_warnings
    for line in configuration_warnings(cfg):
        print(f'bladerotor: warning: {line}', file=sys.stderr)
    long_run = samples > 2e6
    progress = None
    if long_run and not args.quiet and sys.stderr.isatty():  # no \r meter in log files
        from bladerotor_ros.model.simulation import stderr_progress
        progress = stderr_progress()
    try:
        n, peak_orbit_m = write_simulation(out, cfg, args.duration, args.settle, progress)
    except SimulationError as exc:
        fail(str(exc))
    except OSError as exc:  # a full disk, an I/O error: the previous file is left intact
        fail(f'out={str(out)!r} cannot be written: {exc.strerror}')
    for line in amplitude_warnings(cfg, peak_orbit_m):
        print(f'bladerotor: warning: {line}', file=sys.stderr)
    if args.rrd_path:
        import numpy as np

        from bladerotor_ros.model.results import SimulationResult
        from bladerotor_ros.recording.session import log_simulation_file
        with np.load(out) as record:  # the record is read back: --rrd-path needs it in memory
            log_simulation_file(args.rrd_path, SimulationResult.from_npz(record), cfg,
                                raw_decimation=args.raw_decimation)
    if not args.quiet:
        print(f'wrote {out}: {n} samples at {cfg.sample_rate:g} Hz '
              f'({args.duration:g} s after {args.settle:g} s settling), '
              f'N_s={cfg.vane_count} N_d={cfg.blade_count} {cfg.speed_rpm:g} rpm, '
              f'crack depth {cfg.crack_depth_ratio:g}')
    return 0


#: Long columns of a simulate file, in file order (then ``fs``, ``rpm``, ``vanes``,
#: ``blades``, ``config``), as :func:`.simulation.simulate` returns them.
SIMULATE_COLUMNS = ('t', 'x', 'y', 'torsion', 'torsion_rate', 'shaft_angle', 'speed')


#: Blocks (1 s each by default) that ``simulate`` steps ahead of the one being written at
#: most: the memory stays flat whatever the duration (each block in flight holds its
#: channels and, while cracked, the modal state of every sample: 5-7 MB).
SIMULATE_PIPELINE_DEPTH = 2


def write_simulation(out: Path, cfg: RigConfig, duration_s: float, settle_s: float,
                     progress: Callable[[float], None] | None = None,
                     block_s: float = 1.0) -> tuple[int, float]:
    """Simulate and stream the record to ``out`` (atomic).

    Returns the number of samples written and the largest orbit radius among them (m).

    The file holds what ``numpy.savez(out, **simulate(cfg, duration_s,
    settle_s).to_npz(), speed_rpm=..., vane_count=..., blade_count=..., config=...,
    btt_probe_angles_rad=..., btt_tip_radius_m=..., btt_clock_hz=...)`` would write (stored
    members, not compressed: doc/benchmarks.md, "simulate"), byte for byte in each member,
    without holding the record in memory: the blade tip timing records (their length is
    known only at the end) are spooled (:class:`~.outputs.NpzStreamWriter`).

    A pipeline over two threads: this one steps the model
    (:func:`~bladerotor_ros.model.simulation.deferred_blocks`; the compiled crack kernel
    releases the interpreter lock), a second one runs each block's sensor chain and blade
    tip timing, its transposes and peak orbit, and writes it, at most
    :data:`SIMULATE_PIPELINE_DEPTH` blocks behind.  An error of the second thread (a full
    disk) is raised here, as it was raised by the serial loop before; the output stays
    atomic (the writer is stopped before the temporary file is removed).  A process allowed
    one core only (``os.sched_getaffinity``) runs the serial loop: the pipeline's deferred
    BTT costs ~13 % more CPU in all (doc/benchmarks.md).  The file is the same either way.
    """
    from collections import deque
    from concurrent.futures import ThreadPoolExecutor
    import os

    import numpy as np

    from bladerotor_ros.common.outputs import atomic_path, NpzStreamWriter
    from bladerotor_ros.model import simulation
    from bladerotor_ros.model.btt import RECORDS
    from bladerotor_ros.model.checks import peak_orbit_m as peak_orbit
    fs = cfg.sample_rate
    peak_orbit_m = 0.0
    pulses = []  # keyphasor pulse times: ~50 per simulated second, kept in memory
    rows = simulation.recorded_length(fs, duration_s)
    with atomic_path(out, 'out') as tmp, \
            NpzStreamWriter(tmp, SIMULATE_COLUMNS, rows, RECORDS) as writer:

        failed = []   # the writer's first error: the blocks queued after it are skipped

        def write(finish: Callable[[], tuple | None]) -> float:
            """Finish one block (sensors, BTT) and write it; return its peak orbit (m)."""
            if failed:
                return 0.0
            try:
                record = finish()
                if record is None:      # within the settling
                    return 0.0
                first, d, times, btt = record
                columns = np.ascontiguousarray(d.T)   # one transposing copy, not one per column
                pulses.append(times)
                t = np.arange(first, first + len(d), dtype=np.float64)
                t /= fs   # (first + k) / fs, as before, without the integer temporary
                writer.append({'t': t, **dict(zip(SIMULATE_COLUMNS[1:], columns))})
                writer.extend(btt.records())
                return peak_orbit(columns[0], columns[1])
            except BaseException:
                failed.append(True)
                raise

        if len(os.sched_getaffinity(0)) < 2:   # one core: the serial loop costs less CPU
            for record in simulation.recorded_blocks(cfg, duration_s, settle_s, progress,
                                                     block_s):
                peak_orbit_m = max(peak_orbit_m, write(lambda record=record: record))
        else:
            # Two threads earn their place only with a second core free.  Measured 25 Dec
            # 07:33-07:40 (doc/benchmarks.md, "simulate end to end"), crack 0.3, 102 s runs
            # against the serial tree before, alternating, idle machine: marginal wall
            # 119-149x -> 156-198x (5 blades), 85-104x -> 127-149x (12); the process's CPU
            # the same within its scatter.  Both cores busy (another session): no gain
            # (64x -> 60x, 44x -> 43x in-process at load 5), the stages' CPU +13-14 %.
            with ThreadPoolExecutor(1, thread_name_prefix='simulate-writer') as pool:
                in_flight: deque = deque()
                try:
                    for finish in simulation.deferred_blocks(cfg, duration_s, settle_s,
                                                             progress, block_s):
                        in_flight.append(pool.submit(write, finish))
                        if len(in_flight) > SIMULATE_PIPELINE_DEPTH:
                            peak_orbit_m = max(peak_orbit_m, in_flight.popleft().result())
                    while in_flight:
                        peak_orbit_m = max(peak_orbit_m, in_flight.popleft().result())
                finally:   # an error, a signal: the queued blocks dropped, the running one ends
                    for future in in_flight:
                        future.cancel()
        writer.finish({'sample_rate': fs, 'keyphasor_times_s': np.concatenate(pulses),
                       'speed_rpm': cfg.speed_rpm, 'vane_count': cfg.vane_count,
                       'blade_count': cfg.blade_count, 'config': cfg.to_json(),
                       **simulation_btt_configuration(cfg)})
    return writer.length, peak_orbit_m


def simulation_btt_configuration(cfg: RigConfig) -> dict[str, Any]:
    """Return the BTT configuration a ``simulate`` file carries beside its records.

    What an outside BTT tool needs with the stream: the nominal probe angles (rad, from the
    OPR in the direction of rotation; the installation error is the sensor's, unknown to
    its user), the tip radius (m) and the counter clock (Hz); the blade count is
    ``blade_count``.
    """
    from bladerotor_ros.model.btt import tip_radius_m
    return {'btt_probe_angles_rad': list(cfg.btt_probe_angles_rad),
            'btt_tip_radius_m': tip_radius_m(cfg), 'btt_clock_hz': cfg.btt_clock_hz}


def _cmd_laws(args: argparse.Namespace) -> int:
    from bladerotor_ros.model.laws import order_law
    try:
        law = order_law(args.vane_count, args.blade_count, args.max_order)
    except ValueError as exc:
        fail(str(exc))
    if args.json:
        print(json.dumps(law.to_dict()))
        return 0
    kind = 'coprime (asynchronous excitation)' if law.coprime else \
        f'not coprime, gcd {law.gcd} (synchronous excitation of {law.gcd} blades)'
    print(f'N_s = {law.vane_count} vanes, N_d = {law.blade_count} blades: {kind}')
    if law.bezout_j is not None:
        print(f'Bezout: N_d*j - N_s*i = 1 with j = {law.bezout_j} (Eqs. 20-25); '
              f'lateral aero carrier N_d*j = {law.blade_count * law.bezout_j}x')
    rows = [('lateral', 'aero', law.lateral_aero), ('lateral', 'crack adds', law.lateral_crack),
            ('torsion', 'aero', law.torsion_aero), ('torsion', 'crack adds', law.torsion_crack)]
    for channel, what, orders in rows:
        text = ', '.join(f'{m}x' for m in orders) if orders else '(none)'
        print(f'  {channel:8s} {what:11s} {text}')
    print(f'  orders up to {law.max_order}x; lateral k*N_s+1 is forward, k*N_s-1 backward whirl')
    return 0


def _cmd_modes(args: argparse.Namespace) -> int:
    from bladerotor_ros.model.modal import modal_analysis
    from bladerotor_ros.model.rotor import Rotor
    cfg = config_from_args(args)
    modes = modal_analysis(Rotor.from_config(cfg), cfg.omega)
    if args.json:
        print(json.dumps({'speed_rpm': cfg.speed_rpm,
                          'modes': [m.to_dict() for m in modes]}))
        return 0
    print(f'natural frequencies at {cfg.speed_rpm:g} rpm (N_d = {cfg.blade_count}); '
          'bending: fixed-frame whirl, blades: rotating frame')
    print(f'  {"mode":34s} {"f (Hz)":>10s} {"f_rot (Hz)":>11s} {"zeta":>7s}')
    for m in modes:
        print(f'  {m.label:34s} {m.frequency_hz:10.2f} {m.rotating_frequency_hz:11.2f} '
              f'{m.damping_ratio:7.4f}')
    return 0


def _cmd_campbell(args: argparse.Namespace) -> int:
    from bladerotor_ros.common.outputs import check_output_path
    from bladerotor_ros.model.modal import campbell
    from bladerotor_ros.model.rotor import Rotor
    cfg = config_from_args(args)
    if args.out:
        check_output_path(args.out, 'out')
        if Path(args.out).suffix.lower() not in PLOT_SUFFIXES:
            fail(f'out={args.out!r}: unsupported file type: allowed ' + ', '.join(PLOT_SUFFIXES))
    try:
        result = campbell(Rotor.from_config(cfg), cfg.vane_count, args.rpm_max, args.points,
                          args.max_order)
    except ValueError as exc:
        fail(str(exc))
    low = args.rpm_max * 0.05
    shown = [c for c in result.crossings if c['rpm'] >= low]
    print(f'Campbell diagram 0-{args.rpm_max:g} rpm, N_s = {cfg.vane_count}, '
          f'N_d = {cfg.blade_count}: {len(shown)} crossings above {low:g} rpm')
    print(f'  {"mode":34s} {"order":>6s} {"rpm":>9s} {"f (Hz)":>9s}')
    for c in shown:
        print(f'  {c["mode"]:34s} {c["order"]:5d}x {c["rpm"]:9.1f} {c["frequency_hz"]:9.2f}')
    if args.out:
        _plot_campbell(result, args, cfg)
    return 0


def _plot_campbell(result: Any, args: argparse.Namespace, cfg: RigConfig) -> None:
    import numpy as np

    from bladerotor_ros.common.outputs import atomic_path
    try:
        import matplotlib
        matplotlib.use('Agg')
        import matplotlib.pyplot as plt
    except ImportError:
        fail('campbell --out needs matplotlib: pip install matplotlib '
             '(or bladerotor_ros[plot])')
    fig, ax = plt.subplots(figsize=(9, 6))
    colours = {'bending': 'tab:blue', 'torsion': 'tab:green', 'blade': 'tab:red'}
    for label, f in result.frequencies_hz.items():
        ax.plot(result.speeds_rpm, f, color=colours[result.kinds[label]], lw=1.2)
    f_top = max(np.nanmax(f) for f in result.frequencies_hz.values())
    orders = sorted(set(result.orders['bending']) | set(result.orders['blade']))
    for order in orders:
        ax.plot(result.speeds_rpm, order * result.speeds_rpm / 60.0, color='0.7', lw=0.6,
                ls='--')
    for c in result.crossings:
        ax.plot(c['rpm'], c['frequency_hz'], 'k.', ms=3)
    ax.set_ylim(0, f_top * 1.05)
    ax.set_xlim(0, args.rpm_max)
    ax.set_xlabel('shaft speed (rpm)')
    ax.set_ylabel('frequency (Hz)')
    ax.set_title(f'Campbell diagram, N_s = {cfg.vane_count}, N_d = {cfg.blade_count} '
                 '(blue bending, green torsion, red blades; dashed: excitation orders)')
    try:
        with atomic_path(args.out, 'out') as tmp:
            fig.savefig(tmp, dpi=120, format=Path(args.out).suffix.lower().lstrip('.'))
    except OSError as exc:
        fail(f'out={args.out!r} cannot be written: {exc.strerror}')
    print(f'wrote {args.out}')


def _add_simulate(sub: Any) -> None:
    p = sub.add_parser('simulate', help='simulate the rig and write the sensor channels (.npz)',
                       description='Simulate the rig offline and write t, x, y, torsion... to '
                                   'an .npz file (streamed: memory does not grow with the '
                                   'duration).')
    p.add_argument('--out', required=True, metavar='FILE.npz', help='output file (.npz)')
    add_config_arguments(p)
    p.add_argument('--no-aero', action='store_true', help='switch the aerodynamic load off')
    _model_argument(p, 'crack_depth_ratio', metavar='RATIO',
                    help='relative crack depth a/h (0 = no crack)')
    _model_argument(p, 'crack_blades', type=_crack_blade, action='append', metavar='I',
                    help='index of a cracked blade (repeat for several)')
    _model_argument(p, 'crack_position', metavar='FRACTION',
                    help='crack position as a fraction of the span from the root')
    _model_argument(p, 'eccentricity', metavar='METRES', help='disk eccentricity')
    _model_argument(p, 'mistuning', metavar='FRACTION',
                    help='blade stiffness scatter, standard deviation (0.02 = 2 %%)')
    _model_argument(p, 'probe_noise_m', metavar='M', help='white noise of the x/y probes, m rms')
    _model_argument(p, 'sample_rate', metavar='HZ', help='sample rate')
    _model_argument(p, 'scenario', metavar='TEXT',
                    help="scheduled changes, e.g. '0: speed_rpm=600; 60: speed_rpm=4900' (a "
                         "run-up; doc/cli.md)")
    _model_argument(p, 'speed_wander_rpm', metavar='RPM',
                    help="the drive's speed fluctuation around its set point, rms")
    _model_argument(p, 'speed_wander_bandwidth_hz', metavar='HZ',
                    help='corner frequency of that fluctuation')
    p.add_argument('--duration', type=bounded('duration', float, 0.0, LIMITS['duration'], 's',
                                              low_open=True),
                   default=10.0, metavar='S',
                   help=f'recorded duration (default 10 s, at most {LIMITS["duration"]:g} s '
                        f'and {LIMITS["samples"]:.0e} samples with --settle)')
    p.add_argument('--settle', type=bounded('settle', float, 0.0, LIMITS['settle'], 's'),
                   default=2.0, metavar='S',
                   help=f'simulated and discarded first (default 2 s, at most '
                        f'{LIMITS["settle"]:g} s)')
    _model_argument(p, 'seed', metavar='N', help='random seed (mistuning, noise)')
    p.add_argument(flag_of('rrd_path'), '--rrd', dest='rrd_path', metavar='FILE.rrd',
                   help='also write a rerun recording (reads the record back into memory)')
    p.add_argument(flag_of('raw_decimation'), dest='raw_decimation', type=_raw_decimation,
                   default=1, metavar='K',
                   help='record the raw channels as a min/max envelope of K samples '
                        '(2 rows per K samples; default 1: every sample)')
    p.add_argument('--quiet', action='store_true', help='print nothing on success')
    p.set_defaults(func=_cmd_simulate)


def _add_laws(sub: Any) -> None:
    p = sub.add_parser('laws', help="the paper's number-theory law of excited orders",
                       description='Orders excited by the aero load and added by a crack.')
    _model_argument(p, 'vane_count', required=True, metavar='N',
                    help='stationary vane count N_s')
    _model_argument(p, 'blade_count', required=True, metavar='N', help='moving blade count N_d')
    p.add_argument('--max-order', type=bounded('max_order', int, 1, LIMITS['max_order']),
                   default=60, metavar='M',
                   help=f'largest order listed (default 60, at most {LIMITS["max_order"]})')
    p.add_argument('--json', action='store_true', help='print JSON')
    p.set_defaults(func=_cmd_laws)


def _add_modes(sub: Any) -> None:
    p = sub.add_parser('modes', help='natural frequencies with labels at one speed',
                       description='Natural frequencies (Hz) of the model at one speed.')
    add_config_arguments(p)
    p.add_argument('--json', action='store_true', help='print JSON')
    p.set_defaults(func=_cmd_modes)


def _add_campbell(sub: Any) -> None:
    p = sub.add_parser('campbell', help='Campbell / interference diagram',
                       description='Mode frequencies vs speed and their crossings with the '
                                   'excitation orders.')
    add_config_arguments(p)
    rpm_top = PARAMETERS_BY_NAME['speed_rpm'].maximum
    p.add_argument('--rpm-max', type=bounded('rpm_max', float, 0.0, rpm_top, 'rpm',
                                             low_open=True),
                   required=True, metavar='R', help=f'top speed (rpm, at most {rpm_top:g})')
    p.add_argument('--points', type=bounded('points', int, 2, LIMITS['points']), default=61,
                   help=f'speeds in the sweep (default 61, at most {LIMITS["points"]})')
    p.add_argument('--max-order', type=bounded('max_order', int, 1, LIMITS['max_order']),
                   default=60, metavar='M',
                   help=f'largest excitation order (default 60, at most {LIMITS["max_order"]})')
    p.add_argument('--out', metavar='FILE.png',
                   help='write the diagram (needs matplotlib; ' + ', '.join(PLOT_SUFFIXES) + ')')
    p.set_defaults(func=_cmd_campbell)


#: Subcommands of this module: name -> function that registers it.
_OWN_SUBCOMMANDS = {'simulate': _add_simulate, 'laws': _add_laws, 'modes': _add_modes,
                    'campbell': _add_campbell}


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """Return the ``bladerotor`` argument parser.

    Parameters
    ----------
    command : str, optional
        Register only this subcommand in full (the others as one-line stubs, so that their
        modules are not imported); ``''`` registers only stubs for them (``bladerotor
        --help``); None registers every subcommand in full.
    """
    parser = OneLineParser(
        prog='bladerotor', description='Bladed-disk rotor virtual rig, offline tools.')
    sub = parser.add_subparsers(dest='command', required=True)
    for name, add in _OWN_SUBCOMMANDS.items():
        add(sub)
    for name, (module, help_text) in PART_SUBCOMMANDS.items():
        if command is None or command == name:
            import importlib
            importlib.import_module(module).add_subparser(sub)
        else:
            sub.add_parser(name, help=help_text)
    return parser


def _command_of(argv: Sequence[str]) -> str | None:
    """Return the subcommand named in ``argv`` (the first word that is not an option)."""
    return next((a for a in argv if not a.startswith('-')), None)


def _terminate(signum: int, frame: object) -> None:
    raise Terminated()


def main(argv: list[str] | None = None) -> int:
    """Run the ``bladerotor`` command line; return the exit status."""
    argv = sys.argv[1:] if argv is None else list(argv)
    previous = None
    try:
        previous = signal.signal(signal.SIGTERM, _terminate)
    except ValueError:  # not the main thread: leave SIGTERM alone
        pass
    try:
        parser = build_parser(_command_of(argv) or '')
        args = parser.parse_args(argv)
        return args.func(args)
    except (ConfigError, OutputError) as exc:
        fail(str(exc))
    except KeyboardInterrupt:
        print('bladerotor: interrupted', file=sys.stderr)
        return 130
    except Terminated:
        print('bladerotor: terminated', file=sys.stderr)
        return 143
    except BrokenPipeError:  # stdout closed early (| head): no traceback at exit either
        import os
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)
    return 0


if __name__ == '__main__':
    sys.exit(main())
