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
status 2 and one line that names the parameter, the value and the allowed range.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

from . import analyze, demo
from .config import ConfigError, RigConfig, load_yaml
from .laws import order_law

__all__ = ['main', 'build_parser', 'config_from_args', 'fail']


def fail(message: str) -> None:
    """Print ``message`` as one error line and exit with status 2."""
    print(f'bladerotor: error: {message}', file=sys.stderr)
    raise SystemExit(2)


def add_config_arguments(parser: argparse.ArgumentParser) -> None:
    """Add ``--config`` and the common model overrides to ``parser``."""
    parser.add_argument('--config', metavar='FILE.yaml',
                        help='rig parameters (ROS params-file layout or plain mapping)')
    parser.add_argument('--vanes', type=int, help='stationary vane count N_s')
    parser.add_argument('--blades', type=int, help='moving blade count N_d')
    parser.add_argument('--rpm', type=float, help='shaft speed (rpm)')


def config_from_args(args: argparse.Namespace) -> RigConfig:
    """Return the :class:`RigConfig` of ``--config`` plus the command-line overrides."""
    overrides = {}
    for flag, name in (('vanes', 'vane_count'), ('blades', 'blade_count'),
                       ('rpm', 'speed_rpm'), ('crack_depth', 'crack_depth_ratio'),
                       ('crack_position', 'crack_position'), ('eccentricity', 'eccentricity'),
                       ('mistuning', 'mistuning'), ('noise', 'probe_noise_m'),
                       ('fs', 'sample_rate'), ('seed', 'seed')):
        value = getattr(args, flag, None)
        if value is not None:
            overrides[name] = value
    if getattr(args, 'crack_blade', None) is not None:
        overrides['crack_blades'] = list(args.crack_blade)
    if getattr(args, 'no_aero', False):
        overrides['aero_enabled'] = False
    if args.config:
        return load_yaml(args.config, **overrides)
    return RigConfig(overrides)


def _cmd_simulate(args: argparse.Namespace) -> int:
    from .simulation import SimulationError, simulate, stderr_progress
    cfg = config_from_args(args)
    if not (args.duration > 0 and math.isfinite(args.duration)):
        fail(f'duration={args.duration!r} is out of range: allowed duration > 0 (s)')
    if not (args.settle >= 0 and math.isfinite(args.settle)):
        fail(f'settle={args.settle!r} is out of range: allowed settle >= 0 (s)')
    out = Path(args.out)
    if not out.parent.exists():
        fail(f'out={str(out)!r}: directory {str(out.parent)!r} does not exist')
    long_run = (args.duration + args.settle) * cfg.sample_rate > 2e6
    progress = stderr_progress() if long_run and not args.quiet else None
    try:
        result = simulate(cfg, args.duration, args.settle, progress=progress)
    except SimulationError as exc:
        fail(str(exc))
    try:
        np.savez_compressed(out, **result, rpm=cfg.speed_rpm, vanes=cfg.vane_count,
                            blades=cfg.blade_count, config=cfg.to_json())
    except OSError as exc:
        fail(f'out={str(out)!r} cannot be written: {exc.strerror}')
    if args.rrd:
        demo.log_simulation_file(args.rrd, result, cfg, raw_decimation=args.rrd_decimation)
    if not args.quiet:
        n = len(result['t'])
        print(f'wrote {out}: {n} samples at {cfg.sample_rate:g} Hz '
              f'({args.duration:g} s after {args.settle:g} s settling), '
              f'N_s={cfg.vane_count} N_d={cfg.blade_count} {cfg.speed_rpm:g} rpm, '
              f'crack depth {cfg.crack_depth_ratio:g}')
    return 0


def _cmd_laws(args: argparse.Namespace) -> int:
    try:
        law = order_law(args.vanes, args.blades, args.max_order)
    except ValueError as exc:
        fail(str(exc))
    if args.json:
        print(json.dumps(law.to_dict()))
        return 0
    kind = 'coprime (asynchronous excitation)' if law.coprime else \
        f'not coprime, gcd {law.gcd} (synchronous excitation of {law.gcd} blades)'
    print(f'N_s = {law.vanes} vanes, N_d = {law.blades} blades: {kind}')
    if law.bezout_j is not None:
        print(f'Bezout: N_d*j - N_s*i = 1 with j = {law.bezout_j} (Eqs. 20-25); '
              f'lateral aero carrier N_d*j = {law.blades * law.bezout_j}x')
    rows = [('lateral', 'aero', law.lateral_aero), ('lateral', 'crack adds', law.lateral_crack),
            ('torsion', 'aero', law.torsion_aero), ('torsion', 'crack adds', law.torsion_crack)]
    for channel, what, orders in rows:
        text = ', '.join(f'{m}x' for m in orders) if orders else '(none)'
        print(f'  {channel:8s} {what:11s} {text}')
    print(f'  orders up to {law.max_order}x; lateral k*N_s+1 is forward, k*N_s-1 backward whirl')
    return 0


def _cmd_modes(args: argparse.Namespace) -> int:
    from .modal import modal_analysis
    from .rotor import Rotor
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
    from .modal import campbell
    from .rotor import Rotor
    cfg = config_from_args(args)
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


def _plot_campbell(result, args, cfg: RigConfig) -> None:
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
        fig.savefig(args.out, dpi=120)
    except OSError as exc:
        fail(f'out={args.out!r} cannot be written: {exc.strerror}')
    print(f'wrote {args.out}')


def build_parser() -> argparse.ArgumentParser:
    """Return the ``bladerotor`` argument parser with all subcommands."""
    from .recording import add_decimation_argument
    parser = argparse.ArgumentParser(
        prog='bladerotor', description='Bladed-disk rotor virtual rig, offline tools.')
    sub = parser.add_subparsers(dest='command', required=True)

    p = sub.add_parser('simulate', help='simulate the rig and write the sensor channels (.npz)',
                       description='Simulate the rig offline and write t, x, y, torsion... to '
                                   'an .npz file.')
    p.add_argument('--out', required=True, metavar='FILE.npz', help='output file')
    add_config_arguments(p)
    p.add_argument('--no-aero', action='store_true', help='switch the aerodynamic load off')
    p.add_argument('--crack-depth', type=float, metavar='RATIO',
                   help='relative crack depth a/h (0 = no crack)')
    p.add_argument('--crack-blade', type=int, action='append', metavar='I',
                   help='index of a cracked blade (repeat for several)')
    p.add_argument('--crack-position', type=float, metavar='FRACTION',
                   help='crack position as a fraction of the span from the root')
    p.add_argument('--eccentricity', type=float, metavar='METRES', help='disk eccentricity')
    p.add_argument('--mistuning', type=float, metavar='FRACTION',
                   help='blade stiffness scatter, standard deviation (0.02 = 2 %%)')
    p.add_argument('--noise', type=float, metavar='M',
                   help='white noise of the x/y probes, m rms (probe_noise_m)')
    p.add_argument('--fs', type=float, metavar='HZ', help='sample rate')
    p.add_argument('--duration', type=float, default=10.0, metavar='S',
                   help='recorded duration (default 10 s)')
    p.add_argument('--settle', type=float, default=2.0, metavar='S',
                   help='simulated and discarded first (default 2 s)')
    p.add_argument('--seed', type=int, metavar='N', help='random seed (mistuning, noise)')
    p.add_argument('--rrd', metavar='FILE.rrd', help='also write a rerun recording')
    add_decimation_argument(p)
    p.add_argument('--quiet', action='store_true', help='print nothing on success')
    p.set_defaults(func=_cmd_simulate)

    p = sub.add_parser('laws', help="the paper's number-theory law of excited orders",
                       description='Orders excited by the aero load and added by a crack.')
    p.add_argument('--vanes', type=int, required=True, help='stationary vane count N_s')
    p.add_argument('--blades', type=int, required=True, help='moving blade count N_d')
    p.add_argument('--max-order', type=int, default=60, metavar='M',
                   help='largest order listed (default 60)')
    p.add_argument('--json', action='store_true', help='print JSON')
    p.set_defaults(func=_cmd_laws)

    p = sub.add_parser('modes', help='natural frequencies with labels at one speed',
                       description='Natural frequencies (Hz) of the model at one speed.')
    add_config_arguments(p)
    p.add_argument('--json', action='store_true', help='print JSON')
    p.set_defaults(func=_cmd_modes)

    p = sub.add_parser('campbell', help='Campbell / interference diagram',
                       description='Mode frequencies vs speed and their crossings with the '
                                   'excitation orders.')
    add_config_arguments(p)
    p.add_argument('--rpm-max', type=float, required=True, metavar='R', help='top speed (rpm)')
    p.add_argument('--points', type=int, default=61, help='speeds in the sweep (default 61)')
    p.add_argument('--max-order', type=int, default=60, metavar='M',
                   help='largest excitation order (default 60)')
    p.add_argument('--out', metavar='FILE.png', help='write the diagram (needs matplotlib)')
    p.set_defaults(func=_cmd_campbell)

    for module in (analyze, demo):   # subcommands that live with their part
        module.add_subparser(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the ``bladerotor`` command line; return the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except ConfigError as exc:
        fail(str(exc))
    except KeyboardInterrupt:
        print('bladerotor: interrupted', file=sys.stderr)
        return 130
    return 0


if __name__ == '__main__':
    sys.exit(main())
