# Copyright 2026 The bladerotor_ros authors
# Licensed under the Apache License, Version 2.0 (see package.xml).
"""The live transient and blade tip timing views of the recorder node, from the published stream.

:class:`LiveViews` takes the decoded blocks of a session as they come and turns them into
:class:`~bladerotor_ros.recording.Recorder` calls with the analysis that the offline
recordings use (never the truth):

* **BTT**: ``sensors/btt_arrivals`` and ``sensors/btt_opr`` joined by ``start_index``,
  placed by the latched ``sensors/btt_config``, analysed by
  :class:`~bladerotor_ros.analysis.btt.BttStream` (every :data:`BTT_CHUNK_REVOLUTIONS` OPR
  pulses) and cut into per-revolution rows by
  :func:`.session.btt_rows` (the rows ``simulate --rrd`` and ``analyze --rrd`` record):
  each blade's tip deflection against time, speed and revolution.  The monitor's
  ``monitor/btt_blades`` results and the flagged blade go to
  :meth:`~bladerotor_ros.recording.Recorder.log_btt_blades`.
* **Bode and polar**: ``sensors/lateral`` (x, y) and ``sensors/keyphasor_pulses`` joined by
  ``start_index``, analysed by :class:`~bladerotor_ros.analysis.transient.OneXStream` (the
  1x vector of every revolution, :func:`~bladerotor_ros.analysis.transient.one_x_vectors`
  on the stream) and logged against the ``speed_rpm`` timeline.

No rclpy, no message types, no rerun import (the adapter layer, like :mod:`.session`).
"""

from __future__ import annotations

from typing import Any, Mapping

import numpy as np

__all__ = ['BTT_CHUNK_REVOLUTIONS', 'JOIN_DEPTH', 'LiveViews', 'MAX_MISSING',
           'ONE_X_CHUNK_REVOLUTIONS']

#: OPR pulses collected before the BTT stream is analysed (the monitor takes 8,
#: ``btt_monitor.CHUNK_REVOLUTIONS``, to judge early; the recording sends its rows every
#: ``series_batch_s`` anyway, and 32 halve the cost: each push re-analyses the 16
#: revolutions of context and 2 of lead with the new ones; benchmarks/bench_recording.py
#: --live).
BTT_CHUNK_REVOLUTIONS = 32
#: Keyphasor pulses collected before the 1x vectors are computed (the same reason).
ONE_X_CHUNK_REVOLUTIONS = 32
#: Blocks of one topic kept waiting for their partner of the same ``start_index``.
JOIN_DEPTH = 64
#: Lost-block ranges :class:`LiveViews` reports.
MAX_MISSING = 100
#: Columns of ``monitor/btt_blades`` logged as per-blade series.
_BLADE_SERIES = ('static_deflection', 'static_change', 'static_z', 'frequency_change',
                 'frequency_z')


class _Join:
    """Blocks of two streams joined by ``start_index`` (in order; a step back restarts)."""

    def __init__(self) -> None:
        self.pending: tuple[dict[int, Any], dict[int, Any]] = ({}, {})
        self.last: int | None = None
        self.unmatched = 0

    def add(self, side: int, index: int, value: Any) -> tuple[bool, Any, Any] | None:
        """Return ``(restarted, first, second)`` when both blocks of ``index`` are there."""
        restarted = False
        if self.last is not None and index < self.last - JOIN_DEPTH:
            for p in self.pending:   # the stream went back (a rig reset)
                p.clear()
            self.last = None
            restarted = True
        mine, other = self.pending[side], self.pending[1 - side]
        mine[index] = value
        while len(mine) > JOIN_DEPTH:
            mine.pop(min(mine))
            self.unmatched += 1
        if index not in other:
            return (True, None, None) if restarted else None
        a, b = (mine.pop(index), other.pop(index))
        if self.last is not None and index <= self.last:
            return None   # out of order: dropped
        self.last = index
        return (restarted,) + ((a, b) if side == 0 else (b, a))


class LiveViews:
    """Feed the recorder's transient and BTT views from decoded blocks (see the module).

    Parameters
    ----------
    recorder : Recorder
        Where to log.
    one_x_channels : tuple of str
        The lateral channels of the Bode and polar views.
    """

    def __init__(self, recorder: Any, one_x_channels: tuple[str, ...] = ('x', 'y')) -> None:
        from bladerotor_ros.analysis.transient import OneXStream

        self.recorder = recorder
        self.channels = tuple(one_x_channels)
        self._one_x = OneXStream(self.channels, chunk_revolutions=ONE_X_CHUNK_REVOLUTIONS)
        self._one_x_join = _Join()
        self._btt_join = _Join()
        self._btt_config: Any = None
        self._btt_stream: Any = None
        self._btt_chunk: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []
        self._btt_chunk_oprs = 0
        #: BTT blocks joined and analysed, revolutions logged, 1x vectors logged
        self.btt_blocks = 0
        self.btt_first_index: int | None = None
        #: ``[from, to)`` start-index ranges of the BTT blocks not analysed (lost), at most
        #: :data:`MAX_MISSING`
        self.btt_missing: list[list[int]] = []
        self._btt_step: int | None = None
        self.btt_last_index: int | None = None
        self.btt_revolutions = 0
        self.one_x_vectors = 0
        self.btt_results = 0

    # ------------------------------------------------------------------ BTT
    def btt_config(self, values: Mapping[str, Any]) -> bool:
        """Set up (or, for a new layout, restart) the BTT analysis; True if it (re)started.

        ``values`` are those of ``wire.btt.msg_to_config`` (probe angles, tip radius, blade
        count).

        Raises
        ------
        ConfigError
            If the layout is refused by :class:`~bladerotor_ros.analysis.btt.BttConfig`.
        """
        from bladerotor_ros.analysis.btt import BttConfig

        config = BttConfig(probe_angles_rad=tuple(float(a) for a in values['probe_angles_rad']),
                           tip_radius_m=float(values['tip_radius_m']),
                           blade_count=int(values['blade_count']))
        if config == self._btt_config:
            return False
        self._btt_config = config
        self._restart_btt()
        return True

    def _restart_btt(self) -> None:
        from bladerotor_ros.analysis.btt import BttStream

        self._btt_stream = None if self._btt_config is None else BttStream(self._btt_config)
        self._btt_chunk, self._btt_chunk_oprs = [], 0

    def btt_arrivals(self, index: int, times_s: np.ndarray, probes: np.ndarray) -> None:
        """Take the arrivals of the sensor block at ``index`` (``wire.btt.msg_to_arrivals``)."""
        self._btt_block(0, index, (np.asarray(times_s, float), np.asarray(probes)))

    def btt_opr(self, index: int, times_s: np.ndarray) -> None:
        """Take the BTT OPR times of the sensor block at ``index``."""
        self._btt_block(1, index, np.asarray(times_s, float))

    def _btt_block(self, side: int, index: int, value: Any) -> None:
        joined = self._btt_join.add(side, int(index), value)
        if joined is None:
            return
        restarted, arrivals, opr = joined
        if restarted:   # a new stream: its blocks are counted from its first one
            self._restart_btt()
            self.btt_first_index = self.btt_last_index = self._btt_step = None
            self.btt_missing.clear()
        if arrivals is None or self._btt_stream is None:
            return   # no configuration yet: nothing to place the arrivals with
        self.btt_blocks += 1
        if self.btt_first_index is None:
            self.btt_first_index = int(index)
        else:
            step = int(index) - self.btt_last_index
            if self._btt_step is None or step < self._btt_step:
                self._btt_step = step
            if step > self._btt_step and len(self.btt_missing) < MAX_MISSING:
                self.btt_missing.append([self.btt_last_index + self._btt_step, int(index)])
        self.btt_last_index = int(index)
        self._btt_chunk.append((arrivals[0], arrivals[1], opr))
        self._btt_chunk_oprs += opr.size
        if self._btt_chunk_oprs >= BTT_CHUNK_REVOLUTIONS:
            self._push_btt()

    def _push_btt(self) -> None:
        from .session import btt_rows

        t, p, o = (np.concatenate(parts) for parts in zip(*self._btt_chunk))
        self._btt_chunk, self._btt_chunk_oprs = [], 0
        try:
            defl = self._btt_stream.push(t, p, o)
        except ValueError:   # ConfigError: a block out of time order; start again
            self._restart_btt()
            raise
        if defl is None or not defl.revolution.size:
            return
        rows = btt_rows(defl)
        self.btt_revolutions += int(rows['revolution'].size)
        self.recorder.log_btt_revolutions(rows['time_s'], rows['revolution'],
                                          rows['speed_rpm'], rows['deflection_m'])

    def btt_blades(self, result: Mapping[str, Any]) -> None:
        """Log one ``monitor/btt_blades`` message (``wire.monitor_outputs.msg_to_btt_blades``)."""
        self.btt_results += 1
        self.recorder.log_btt_blades(
            float(result['time_s']), str(result['phase']),
            float(result['speed_rad_s']) * 30.0 / np.pi,
            {name: np.asarray(result[name], float) for name in _BLADE_SERIES},
            np.asarray(result['cracked'], bool))

    # ------------------------------------------------------------------ 1x vectors
    def lateral(self, index: int, fs_hz: float, xy: np.ndarray) -> None:
        """Take the lateral block (x, y columns, m) at ``index``."""
        self._one_x_block(0, index, (float(fs_hz), np.asarray(xy, float)))

    def pulses(self, index: int, times_s: np.ndarray) -> None:
        """Take the keyphasor pulses of the sensor block at ``index`` (s)."""
        self._one_x_block(1, index, np.asarray(times_s, float))

    def _one_x_block(self, side: int, index: int, value: Any) -> None:
        joined = self._one_x_join.add(side, int(index), value)
        if joined is None:
            return
        restarted, block, pulses = joined
        if restarted:
            self._one_x.reset()
        if block is None:
            return
        fs, xy = block
        v, lag = self._one_x.push(int(index), xy, fs, pulses)
        if not v.time_s.size:
            return
        self.one_x_vectors += int(v.time_s.size)
        self.recorder.log_one_x_live(
            v.time_s, v.speed_rpm, {ch: v.amplitude_m[i] for i, ch in enumerate(v.channels)},
            {ch: lag[i] for i, ch in enumerate(v.channels)})

    @property
    def btt_lost_blocks(self) -> int:
        """Return the BTT blocks lost within the stream (from :attr:`btt_missing`)."""
        step = self._btt_step or 1
        return sum((hi - lo) // step for lo, hi in self.btt_missing)

    def counts(self) -> dict[str, Any]:
        """Return the counters (for the recorder's status)."""
        return {'btt_blocks': self.btt_blocks, 'btt_first_index': self.btt_first_index,
                'btt_last_index': self.btt_last_index,
                'btt_missing': [list(r) for r in self.btt_missing],
                'btt_revolutions': self.btt_revolutions,
                'btt_results': self.btt_results, 'one_x_vectors': self.one_x_vectors,
                'btt_unmatched': self._btt_join.unmatched,
                'one_x_unmatched': self._one_x_join.unmatched}
