# Copyright 2026 The bladerotor_ros authors
# Licensed under the Apache License, Version 2.0 (see package.xml).
"""Start-up time of ``bladerotor``, end-to-end speed and peak memory of ``bladerotor simulate``.

Start-up: median CPU (user + system) and wall time of ``bladerotor --help``, ``bladerotor
laws`` and a 0.01 s ``simulate`` over repeated runs.  End to end: ``simulate --duration D``
with the breathing crack (``--crack-depth-ratio 0.3``, everything else at the defaults, 2 s
settling), 5 and 12 blades: the real-time factor is the simulated time (duration + settling)
over the wall time of the whole process (imports, model, stepper, file, fsync), median of
``--repeats`` runs; also on CPU time, and the marginal factor against a 2 s run (the start-up
taken out).  The stepper alone (``recorded_blocks``, in this process) is the reference.
The last end-to-end row is a cracked 50 rpm/s run-up (``--scenario '0: speed_rpm=2900; 40:
speed_rpm=4900'``, 5 blades, issue 22's >= 100x): 25 Dec at load 5-6, marginal 79x CPU (36x
wall), whole process 22x CPU, the stepper alone 67x, against 109x / 123x at a constant speed
in the same run (doc/benchmarks.md).  25 Dec 04:39, after the crack kernel's Newton change
(two rounds alternating with the tree before, load 3.5-4.5): the stepper alone 117-121x ->
144-152x (5 blades), 84-91x -> 100-106x (12); stepper + writing 98-100x -> 121-122x and
78-81x -> 84-90x: the 150x target is not met (the marginals scattered too much to quote).
25 Dec 07:33-07:40, the two-thread pipeline of ``simulate`` (the stepping, the sensors + BTT
+ writing of each block in a second thread) against the serial tree before, 102 s runs
alternating, each pair started on an idle machine: marginal wall 119-149x -> 156-198x
(5 blades), 85-104x -> 127-149x (12), CPU unchanged within its scatter; no gain with both
cores busy.  "pipeline stages alone" prints the two threads' CPU per simulated s (the
model's build included).  The peak RSS column is at least the parent's (a child's
``ru_maxrss`` starts from the RSS of the process that forked it): measure it alone.
Writing (``--sections writing``, also printed with end_to_end): what ``simulate`` spends
outside the stepper, ``write_simulation`` around blocks made beforehand (in this process,
interleaved with the stepper that made them), in CPU ms per simulated s.
Output codecs: one 60 s record written by each candidate (time including fsync, size on
disk, per simulated minute).  Memory: peak RSS of each simulate run (it must not grow with
the duration: the record is streamed to the file).  Children run as separate processes;
figures come from ``os.wait4``'s rusage.

    python benchmarks/bench_cli.py [--repeats 3] [--durations 60 600] [--sections ...]
"""

import argparse
import os
from pathlib import Path
import statistics
import subprocess
import sys
import tempfile
import time

SETTLE_S = 2.0   # simulate's default
CRACK = ['--crack-depth-ratio', '0.3']
RUN_UP = '0: speed_rpm=2900; 40: speed_rpm=4900'   # 50 rpm/s (issue 22)


def measure(argv: list[str]) -> tuple[float, float, float]:
    """Return (wall s, cpu s, peak RSS MB) of one child run.

    The ``--out`` file of an earlier run is removed first, here: replacing it would charge
    the child with freeing the old file (~0.4 ms per simulated s of that file).
    """
    if '--out' in argv:
        Path(argv[argv.index('--out') + 1]).unlink(missing_ok=True)
    start = time.perf_counter()
    proc = subprocess.Popen([sys.executable, '-m', 'bladerotor_ros.apps.cli', *argv],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            cwd=tempfile.gettempdir())  # the package from sys.path, not cwd
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - start
    if os.waitstatus_to_exitcode(status) != 0:
        raise SystemExit(f'{argv} failed: {proc.stderr.read().decode()}')
    return wall, usage.ru_utime + usage.ru_stime, usage.ru_maxrss / 1024.0


def _medians(argv: list[str], repeats: int) -> tuple[float, float, float]:
    runs = [measure(argv) for _ in range(repeats)]
    return tuple(statistics.median(r[i] for r in runs) for i in range(3))


def startup(repeats: int) -> None:
    """Median wall and CPU time of the light subcommands and of a minimal simulate."""
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, 'run.npz')
        for argv in (['--help'], ['laws', '--vanes', '7', '--blades', '5'],
                     ['simulate', '--out', out, '--duration', '0.01', '--settle', '0',
                      '--quiet']):
            wall, cpu, _ = _medians(argv, repeats)
            label = ' '.join(argv).replace(out, 'X.npz')
            print(f'bladerotor {label:58s} median wall {wall:.2f} s, cpu {cpu:.2f} s '
                  f'({repeats} runs)')


def _stepper_rtf(blades: int, repeats: int, duration: float = 60.0,
                 scenario: str = '') -> float:
    """Median simulated s per CPU s of the bare stepper, what ``simulate`` runs inside."""
    from bladerotor_ros.model.config import RigConfig
    from bladerotor_ros.model.simulation import recorded_blocks

    cfg = RigConfig({'crack_depth_ratio': 0.3, 'blade_count': blades, 'scenario': scenario})
    list(recorded_blocks(cfg, 1.0))  # the crack kernel loaded (numba cache) before timing
    cpus = []
    for _ in range(repeats):
        c0 = time.process_time()
        for _block in recorded_blocks(cfg, duration, SETTLE_S):
            pass
        cpus.append(time.process_time() - c0)
    return (duration + SETTLE_S) / statistics.median(cpus)


def _pipeline_stages(blades: int, repeats: int, duration: float = 40.0) -> tuple[float, float]:
    """Return CPU ms per simulated s of ``simulate``'s two stages, each alone in this process.

    The stepping thread (``deferred_blocks``: the kernel recording every sample's state) and
    the sensor chain + BTT of the second thread (the blocks' ``finish``), without the
    writing; medians of ``repeats`` runs.
    """
    from bladerotor_ros.model.config import RigConfig
    from bladerotor_ros.model.simulation import deferred_blocks

    cfg = RigConfig({'crack_depth_ratio': 0.3, 'blade_count': blades})
    for finish in deferred_blocks(cfg, 1.0):   # the kernels loaded (numba cache)
        finish()
    steps, finishes = [], []
    for _ in range(repeats):
        c0 = time.process_time()
        pending = list(deferred_blocks(cfg, duration, SETTLE_S))
        steps.append(time.process_time() - c0)
        c0 = time.process_time()
        for finish in pending:
            finish()
        finishes.append(time.process_time() - c0)
    simulated = duration + SETTLE_S
    return (1e3 * statistics.median(steps) / simulated,
            1e3 * statistics.median(finishes) / simulated)


def _writing_alone(blades: int, repeats: int, duration: float = 40.0) -> tuple[float, float]:
    """Return CPU ms per simulated s of the writer around ready blocks, and of the stepper.

    ``write_simulation`` around blocks made by ``recorded_blocks``, medians of ``repeats``
    interleaved runs.

    What ``simulate`` spends outside the stepper (the file: copies, CRC-32, writes, fsync,
    the BTT records, the peak orbit), measured without the stepper's noise: the blocks are
    made once, then handed to the writer as ``recorded_blocks`` would.
    """
    from bladerotor_ros.apps import cli
    from bladerotor_ros.model import simulation
    from bladerotor_ros.model.config import RigConfig

    cfg = RigConfig({'crack_depth_ratio': 0.3, 'blade_count': blades})
    made, deferred = simulation.recorded_blocks, simulation.deferred_blocks
    list(made(cfg, 1.0))  # the crack kernel loaded (numba cache) before timing
    steps, writes = [], []
    with tempfile.TemporaryDirectory(dir='.') as tmp:  # the repository's disk, as a user's
        for _ in range(repeats):
            c0 = time.process_time()
            blocks = list(made(cfg, duration, SETTLE_S))
            steps.append(time.process_time() - c0)
            simulation.deferred_blocks = lambda *args, **kwargs: iter(
                [lambda block=block: block for block in blocks])
            (Path(tmp) / 'run.npz').unlink(missing_ok=True)  # a new file, as in end_to_end
            try:
                c0 = time.process_time()
                cli.write_simulation(Path(tmp) / 'run.npz', cfg, duration, SETTLE_S)
                writes.append(time.process_time() - c0)
            finally:
                simulation.deferred_blocks = deferred
    simulated = duration + SETTLE_S
    return (1e3 * statistics.median(writes) / simulated,
            1e3 * statistics.median(steps) / simulated)


def end_to_end(durations: list[float], repeats: int) -> None:
    """Real-time factor of whole ``simulate`` processes, crack at the defaults."""
    print(f'\nsimulate end to end, crack 0.3, settle {SETTLE_S:g} s; medians of {repeats} runs;'
          ' RTF = (duration + settle) / wall of the whole process; marginal: against a 2 s run'
          ' (start-up out), runs interleaved')
    print(f'{"blades":>6} {"duration s":>10} {"wall s":>7} {"cpu s":>7} {"RTF wall":>8} '
          f'{"RTF cpu":>8} {"marginal":>8} {"marg. cpu":>9} {"peak RSS MB":>11} {"file MB":>8}')
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, 'run.npz')
        for blades in (5, 12):
            common = ['simulate', '--out', out, *CRACK, '--blade-count', str(blades),
                      '--quiet']
            print(f'{blades:6d} stepper alone (recorded_blocks in this process, 60 s): '
                  f'{_stepper_rtf(blades, repeats):.0f}x on CPU')
            writing, stepping = _writing_alone(blades, repeats)
            print(f'{blades:6d} writing alone (write_simulation around ready blocks, this '
                  f'process, 42 s): {writing:.2f} CPU ms per simulated s, '
                  f'{100 * writing / stepping:.0f} % of the stepper ({stepping:.2f} ms/s); '
                  f'stepper + writing {1e3 / (writing + stepping):.0f}x')
            step, finish = _pipeline_stages(blades, repeats)
            print(f'{blades:6d} pipeline stages alone (this process, 42 s, CPU ms per simulated '
                  f's): stepping thread {step:.2f} ({1e3 / step:.0f}x), sensors + BTT '
                  f'{finish:.2f}, with the writing {finish + writing:.2f} '
                  f'({1e3 / (finish + writing):.0f}x)')
            for duration in durations:
                runs = [(measure([*common, '--duration', '2']),
                         measure([*common, '--duration', f'{duration:g}']))
                        for _ in range(repeats)]
                short_wall, short_cpu = (statistics.median(r[0][i] for r in runs)
                                         for i in range(2))
                wall, cpu, rss = (statistics.median(r[1][i] for r in runs) for i in range(3))
                simulated = duration + SETTLE_S
                marginal = (duration - 2.0) / (wall - short_wall)
                marginal_cpu = (duration - 2.0) / (cpu - short_cpu)
                print(f'{blades:6d} {duration:10g} {wall:7.2f} {cpu:7.2f} '
                      f'{simulated / wall:7.0f}x {simulated / cpu:7.0f}x {marginal:7.0f}x '
                      f'{marginal_cpu:8.0f}x '
                      f'{rss:11.1f} {os.path.getsize(out) / 1e6:8.1f}')
        # issue 22: a cracked 50 rpm/s run-up 2900 -> 4900 rpm (the ramp from t = 0, its
        # first 2 s the settling), 5 blades; the 2 s run it is measured against ramps too
        common = ['simulate', '--out', out, *CRACK, '--scenario', RUN_UP, '--quiet']
        duration = min(max(durations), 38.0)        # within the ramp (40 s with the settle)
        print(f'     5 run-up stepper alone (recorded_blocks in this process, {duration:g} s): '
              f'{_stepper_rtf(5, repeats, duration, RUN_UP):.0f}x on CPU')
        runs = [(measure([*common, '--duration', '2']),
                 measure([*common, '--duration', f'{duration:g}'])) for _ in range(repeats)]
        short_wall, short_cpu = (statistics.median(r[0][i] for r in runs) for i in range(2))
        wall, cpu, rss = (statistics.median(r[1][i] for r in runs) for i in range(3))
        print(f'{"5 run-up":>6} {duration:10g} {wall:7.2f} {cpu:7.2f} '
              f'{(duration + SETTLE_S) / wall:7.0f}x {(duration + SETTLE_S) / cpu:7.0f}x '
              f'{(duration - 2.0) / (wall - short_wall):7.0f}x '
              f'{(duration - 2.0) / (cpu - short_cpu):8.0f}x {rss:11.1f} '
              f'{os.path.getsize(out) / 1e6:8.1f}')


def _fsync_tree(path: Path) -> None:
    for p in [path] if path.is_file() else [p for p in path.rglob('*') if p.is_file()]:
        with open(p, 'rb+') as f:
            os.fsync(f.fileno())


def _disk_mb(path: Path) -> float:
    files = [path] if path.is_file() else [p for p in path.rglob('*') if p.is_file()]
    return sum(p.stat().st_blocks * 512 for p in files) / 1e6


def codecs(repeats: int) -> None:
    """Write one 60 s record (crack 0.3, 5 blades) with each candidate output codec."""
    import zipfile

    import numpy as np

    from bladerotor_ros.apps.cli import SIMULATE_COLUMNS
    from bladerotor_ros.common.outputs import NpzStreamWriter
    from bladerotor_ros.model.config import RigConfig
    from bladerotor_ros.model.simulation import recorded_blocks

    duration = 60.0
    cfg = RigConfig({'crack_depth_ratio': 0.3})
    fs = cfg.sample_rate
    list(recorded_blocks(cfg, 1.0))  # the crack kernel loaded (numba cache) before timing
    steps, blocks = [], []
    for _ in range(repeats):
        blocks.clear()
        c0 = time.process_time()
        for first, d, _times, _btt in recorded_blocks(cfg, duration, 0.0):
            blocks.append({'t': (first + np.arange(len(d))) / fs, 'x': d[:, 0],
                           'y': d[:, 1], 'torsion': d[:, 2], 'torsion_rate': d[:, 3],
                           'shaft_angle': d[:, 4], 'speed': d[:, 5]})
        steps.append(time.process_time() - c0)
    step = statistics.median(steps)
    record = {k: np.concatenate([b[k] for b in blocks]) for k in SIMULATE_COLUMNS}

    def savez_level(path: Path, level: int) -> None:
        with zipfile.ZipFile(path, 'w', zipfile.ZIP_DEFLATED, compresslevel=level,
                             allowZip64=True) as zf:
            for name, value in record.items():
                with zf.open(f'{name}.npy', 'w', force_zip64=True) as member:
                    np.lib.format.write_array(member, value)

    def stored_stream(path: Path) -> None:
        with NpzStreamWriter(path, SIMULATE_COLUMNS, len(record['t'])) as writer:
            for block in blocks:
                writer.append(block)
            writer.finish({})

    def spooled_zipfile(path: Path, compression: int) -> None:
        # the writer before: raw spool files while blocks arrive, then copied into zipfile
        spools = [path.with_name(f'{path.name}.{i}.raw') for i in range(len(record))]
        files = [open(spool, 'wb') for spool in spools]
        for block in blocks:
            for f, name in zip(files, SIMULATE_COLUMNS):
                block[name].astype('<f8').tofile(f)
        for f in files:
            f.close()
        header = {'descr': '<f8', 'fortran_order': False, 'shape': (len(record['t']),)}
        with zipfile.ZipFile(path, 'w', compression, allowZip64=True) as zf:
            for name, spool in zip(SIMULATE_COLUMNS, spools):
                with zf.open(f'{name}.npy', 'w', force_zip64=True) as member, \
                        open(spool, 'rb') as f:
                    np.lib.format.write_array_header_1_0(member, header)
                    while chunk := f.read(1 << 20):
                        member.write(chunk)
                spool.unlink()

    def zarr_v2(cname: str, clevel: int, shuffle: int):
        def write(path: Path) -> None:
            from bladerotor_ros.bench.zarr_store import ZarrV2Writer
            n, chunk = len(record['t']), int(fs)
            writer = ZarrV2Writer(path, n, chunk, [(k, {}) for k in SIMULATE_COLUMNS], {},
                                  cname=cname, clevel=clevel, shuffle=shuffle)
            for start in range(0, n, chunk):
                writer.write(start, {k: v[start:start + chunk] for k, v in record.items()})
            writer.close()
        return write

    candidates = [('npz deflate 6, spooled (the writer before)', 'npz',
                   lambda p: spooled_zipfile(p, zipfile.ZIP_DEFLATED)),
                  ('npz deflate 1', 'npz', lambda p: savez_level(p, 1)),
                  ('npz stored, spooled into zipfile', 'npz',
                   lambda p: spooled_zipfile(p, zipfile.ZIP_STORED)),
                  ('npz stored, NpzStreamWriter (the choice)', 'npz', stored_stream)]
    try:
        import numcodecs  # noqa: F401  (the bench extra)
        candidates += [('zarr v2 Blosc lz4 5 byte-shuffle (datasets)', 'zarr',
                        zarr_v2('lz4', 5, 1)),
                       ('zarr v2 Blosc zstd 1 bit-shuffle', 'zarr', zarr_v2('zstd', 1, 2))]
    except ImportError:
        print('(numcodecs not installed: the zarr candidates are left out)')
    minutes = duration / 60.0
    print(f'\noutput codecs, one {duration:g} s record (crack 0.3, 5 blades, 7 float64 '
          f'columns at {fs:g} Hz); stepper {step / minutes:.2f} CPU s per simulated minute '
          f'({duration / step:.0f}x); medians of {repeats} writes (wall incl. fsync); RTF on CPU')
    print(f'{"candidate":44s} {"cpu s/min":>9} {"wall s/min":>10} {"% of stepper":>12} '
          f'{"MB/min":>7} {"RTF stepper+write":>17}')
    with tempfile.TemporaryDirectory(dir='.') as tmp:  # the repository's disk, as a user's
        for k, (label, ext, write) in enumerate(candidates):
            cpus, walls, size = [], [], 0.0
            for i in range(repeats):
                path = Path(tmp) / f'{k}-{i}.{ext}'
                w0, c0 = time.perf_counter(), time.process_time()
                write(path)
                cpus.append(time.process_time() - c0)
                _fsync_tree(path)
                walls.append(time.perf_counter() - w0)
                size = _disk_mb(path)
            cpu, wall = statistics.median(cpus), statistics.median(walls)
            print(f'{label:44s} {cpu / minutes:9.3f} {wall / minutes:10.3f} '
                  f'{100 * cpu / step:11.0f}% {size / minutes:7.1f} '
                  f'{duration / (step + cpu):16.0f}x')


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--repeats', type=int, default=3)
    parser.add_argument('--durations', type=float, nargs='*', default=[60.0, 600.0])
    parser.add_argument('--sections', default='startup,writing,end_to_end,codecs',
                        help='comma-separated: startup, writing, end_to_end, codecs')
    args = parser.parse_args()
    sections = args.sections.split(',')
    if 'startup' in sections:
        startup(max(args.repeats, 5))
    if 'writing' in sections:
        print('\nsimulate outside the stepper: write_simulation around ready blocks, crack 0.3,'
              f' 40 s + {SETTLE_S:g} s; medians of {max(args.repeats, 5)} interleaved runs')
        for blades in (5, 12):
            writing, stepping = _writing_alone(blades, max(args.repeats, 5))
            print(f'{blades:6d} blades: writing {writing:.2f} CPU ms per simulated s, '
                  f'{100 * writing / stepping:.0f} % of the stepper ({stepping:.2f} ms/s, '
                  f'{1e3 / stepping:.0f}x); stepper + writing {1e3 / (writing + stepping):.0f}x')
    if 'end_to_end' in sections:
        end_to_end(args.durations, args.repeats)
    if 'codecs' in sections:
        codecs(args.repeats)


if __name__ == '__main__':
    main()
