# Copyright 2026 The bladerotor_ros authors
# Licensed under the Apache License, Version 2.0 (see package.xml).
"""The transient (Bode, polar) and blade tip timing views: what they send, offline and live.

One code path for both: an offline run (``simulate --rrd``, ``analyze --rrd``) adds the
whole run's rows and sends them at once; the recorder node adds each push's rows as they
come and they go out every ``series_batch_s`` of simulated time, one chunk per entity
(:class:`TimelineRows`, for the same reason as ``pending.SeriesBatch``: every chunk of an
open .rrd costs ~2.5 kB until the file is closed).

* Bode: ``monitor/bode/{amplitude,phase_lag}/<ch>`` (um 0-peak, deg) on ``sim_time`` and on
  the ``speed_rpm`` timeline (whole rpm), so that rerun plots them against speed.
* Polar: ``monitor/polar/<ch>``, line strips (um; lag clockwise from the top): one static
  loop offline; live, one strip per send on ``sim_time``, each starting where the last one
  ended (the blueprint's polar view shows the whole past).
* BTT tip deflection: ``monitor/btt/deflection/blade_<b>`` (um, mean over the probes, per
  revolution) on ``sim_time``, ``speed_rpm`` and ``btt_revolution``.
"""

from __future__ import annotations

from typing import Any, Mapping, Sequence

import numpy as np

from .layout import BTT_TIMELINE, CHANNEL_COLORS, CRACK, ENTITY_PATHS, SPEED_TIMELINE, TIMELINE
from .sdk import rr

__all__ = ['TimelineRows', 'blade_colour', 'declare_btt_blades', 'declare_one_x',
           'polar_points']

#: Colours of the blades' series, cycled (a flagged blade is drawn in CRACK red).
_BLADE_CYCLE = ('x', 'y', 'torsion_angle', 'torsion_rate', 'speed')


def blade_colour(blade: int, flagged: Sequence[int] = ()) -> list:
    """Return the series colour of ``blade`` (red if flagged)."""
    return [CRACK if blade in flagged else CHANNEL_COLORS[_BLADE_CYCLE[blade % 5]]]


def polar_points(amplitude_um: np.ndarray, lag_deg: np.ndarray) -> np.ndarray:
    """Return the polar plot's points (um), shape (n, 2): y down, 0 deg up, lag clockwise."""
    rad = np.radians(np.asarray(lag_deg, float))
    amp = np.asarray(amplitude_um, float)
    return np.column_stack([amp * np.sin(rad), -amp * np.cos(rad)])


def declare_one_x(rec: Any, channel: str) -> None:
    """Log the static names and colours of one channel's Bode series."""
    colour = [CHANNEL_COLORS.get(channel, (120, 120, 120, 255))]
    for what, unit in (('amplitude', 'um, 0-peak'), ('phase_lag', 'deg')):
        rec.log(f"{ENTITY_PATHS['bode']}/{what}/{channel}",
                rr.SeriesLines(names=[f'1x {what} {channel} ({unit})'], colors=colour),
                static=True)


def declare_btt_blades(rec: Any, blades: Sequence[int], flagged: Sequence[int] = ()) -> None:
    """Log the static names and colours of the blades' tip-deflection series."""
    for b in blades:
        mark = ' (flagged)' if b in flagged else ''
        rec.log(f"{ENTITY_PATHS['btt_deflection']}/blade_{b}",
                rr.SeriesLines(names=[f'blade {b}{mark} tip deflection (um)'],
                               colors=blade_colour(b, flagged)), static=True)


class TimelineRows:
    """Rows of scalar and strip entities on several timelines, one chunk per entity a send.

    Parameters
    ----------
    period_s : float
        Simulated time between two sends (s); 0 sends at every :meth:`send_if_due`.
    """

    def __init__(self, period_s: float) -> None:
        self.period_s = float(period_s)
        self._rows: dict[str, dict[str, list]] = {}
        self._oldest_s: float | None = None
        self.chunks_sent = 0

    def add(self, path: str, time_s: np.ndarray, values: np.ndarray, *,
            speed_rpm: np.ndarray | None = None, revolution: np.ndarray | None = None,
            strip: bool = False) -> None:
        """Buffer rows of ``path``: a scalar per time, or (``strip``) one strip ``values``.

        Rows with a non-finite time, speed or scalar are left out.  Every call for one
        entity must give the same timelines.
        """
        t = np.atleast_1d(np.asarray(time_s, float))
        if strip:
            keep = np.isfinite(t)
            if not keep.all() or t.size != 1:
                return
            payload: list = [np.asarray(values, float)]
        else:
            v = np.atleast_1d(np.asarray(values, float))
            keep = np.isfinite(t) & np.isfinite(v)
            if speed_rpm is not None:
                keep &= np.isfinite(np.asarray(speed_rpm, float))
            if not keep.any():
                return
            payload = [v[keep]]
        entry = self._rows.setdefault(path, {'t': [], 'speed': [], 'rev': [], 'v': [],
                                             'strip': strip})
        entry['t'].append(t[keep])
        entry['v'] += payload
        if speed_rpm is not None:
            entry['speed'].append(np.rint(np.asarray(speed_rpm, float)[keep]).astype(np.int64))
        if revolution is not None:
            entry['rev'].append(np.asarray(revolution, np.int64)[keep])
        if self._oldest_s is None:
            self._oldest_s = float(t[keep][0])

    def send_if_due(self, rec: Any, time_s: float) -> None:
        """Send the rows if sim time ``time_s`` (s) ends the period (or went back)."""
        oldest = self._oldest_s
        if oldest is not None and (time_s - oldest >= self.period_s
                                   or time_s < oldest - self.period_s):
            self.send(rec)

    def send(self, rec: Any) -> None:
        """Send every buffered row: one ``send_columns`` per entity; the buffers empty."""
        rows, self._rows, self._oldest_s = self._rows, {}, None
        for path, entry in rows.items():
            index = [rr.TimeColumn(TIMELINE, duration=np.concatenate(entry['t']))]
            if entry['speed']:
                index.append(rr.TimeColumn(SPEED_TIMELINE,
                                           sequence=np.concatenate(entry['speed'])))
            if entry['rev']:
                index.append(rr.TimeColumn(BTT_TIMELINE, sequence=np.concatenate(entry['rev'])))
            if entry['strip']:
                columns = rr.LineStrips2D.columns(strips=entry['v'])
            else:
                columns = rr.Scalars.columns(scalars=np.concatenate(entry['v']))
            rec.send_columns(path, indexes=index, columns=columns)
            self.chunks_sent += 1


def one_x_rows(rows: TimelineRows, times_s: np.ndarray, speed_rpm: np.ndarray,
               amplitude_m: Mapping[str, np.ndarray],
               phase_lag_deg: Mapping[str, np.ndarray]) -> None:
    """Buffer the Bode rows of every channel (amplitude in um, lag in deg)."""
    base = ENTITY_PATHS['bode']
    for ch, amp in amplitude_m.items():
        rows.add(f'{base}/amplitude/{ch}', times_s, np.asarray(amp, float) * 1e6,
                 speed_rpm=speed_rpm)
        rows.add(f'{base}/phase_lag/{ch}', times_s, phase_lag_deg[ch], speed_rpm=speed_rpm)


def btt_rows(rows: TimelineRows, time_s: np.ndarray, revolution: np.ndarray,
             speed_rpm: np.ndarray, deflection_m: np.ndarray) -> list[int]:
    """Buffer every blade's tip deflection per revolution (um); return the blades seen."""
    defl = np.asarray(deflection_m, float)
    blades = []
    for b in range(defl.shape[1] if defl.ndim == 2 else 0):
        rows.add(f"{ENTITY_PATHS['btt_deflection']}/blade_{b}", time_s, defl[:, b] * 1e6,
                 speed_rpm=speed_rpm, revolution=revolution)
        blades.append(b)
    return blades


