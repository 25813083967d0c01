# Copyright 2026 The bladerotor_ros authors
# Licensed under the Apache License, Version 2.0 (see package.xml).
"""The blade tip timing views of a recording: tip deflections, resonances, per-blade results.

The part behind :meth:`.Recorder.log_btt` (a run's analysis, offline),
:meth:`.Recorder.log_btt_revolutions` (deflections per revolution, live) and
:meth:`.Recorder.log_btt_blades` (the monitor's per-blade results): :class:`BttLog` sends
their rows and keeps what they share, the blades whose deflection series are declared and
the blades flagged (their series recoloured red when the flagged set changes).  The entity
paths are :data:`~.layout.ENTITY_PATHS`' ``btt_*``; the rows on three timelines are
:mod:`.views`'.
"""

from __future__ import annotations

from typing import Any, Mapping, Sequence

import numpy as np

from . import views
from .layout import CRACK, ENTITY_PATHS, SPEED_TIMELINE, TIMELINE
from .sdk import rr
from .series import StateLog

__all__ = ['BttLog']


class BttLog:
    """What the BTT views send, and the blades declared and flagged so far (one recording)."""

    def __init__(self) -> None:
        self.declared: set[int] = set()
        self.flagged: tuple[int, ...] = ()
        self.blade_paths: set[str] = set()

    def analysis(self, rec: Any, states: StateLog, t: np.ndarray, rev: np.ndarray,
                 speed: np.ndarray, defl: np.ndarray, resonances: Sequence[Mapping[str, Any]],
                 static_z: np.ndarray | None, flagged: set[int], explanation: str) -> None:
        """Send a run's analysis (:meth:`.Recorder.log_btt`; the arrays already checked)."""
        end_s = float(t[-1]) if t.size else 0.0
        rows = views.TimelineRows(0.0)   # rerun's own column API, three timelines per row
        blades = views.btt_rows(rows, t, rev, speed, defl)
        views.declare_btt_blades(rec, blades, tuple(flagged))
        rows.send(rec)
        for f in resonances:
            b = int(f['blade'])
            path = f"{ENTITY_PATHS['btt_resonance']}/blade_{b}"
            rec.log(path, rr.SeriesPoints(names=[f'blade {b} resonance (um)'],
                                          colors=views.blade_colour(b, flagged),
                                          marker_sizes=[6.0]), static=True)
            rec.set_time(TIMELINE, duration=float(f['time_s']))
            rec.set_time(SPEED_TIMELINE, sequence=int(round(f['resonance_speed_rpm'])))
            rec.log(path, rr.Scalars(float(f['amplitude_m']) * 1e6))
            rec.reset_time()
            states.text(
                rec, ENTITY_PATHS['btt_events'], float(f['time_s']),
                f"BTT resonance, blade {b}: EO {f['engine_order']} at "
                f"{f['resonance_speed_rpm']:.1f} rpm, fn {f['natural_frequency_hz']:.2f} "
                f"Hz, zeta {f['damping_ratio']:.4f}, {f['amplitude_m'] * 1e6:.1f} um", 'INFO')
        if static_z is not None:
            z = np.nan_to_num(np.abs(np.asarray(static_z, float)), nan=0.0)
            rec.log(ENTITY_PATHS['btt_static_z'],
                    rr.BarChart(z, color=CRACK if flagged else None), static=True)
        if explanation:
            states.text(rec, ENTITY_PATHS['btt_events'], end_s,
                        f'BTT crack decision: {explanation}', 'ERROR' if flagged else 'INFO')

    def revolutions(self, rec: Any, rows: views.TimelineRows, time_s: np.ndarray,
                    revolution: np.ndarray, speed_rpm: np.ndarray,
                    deflection_m: np.ndarray) -> None:
        """Add deflections per revolution to ``rows`` (:meth:`.Recorder.log_btt_revolutions`)."""
        blades = views.btt_rows(rows, time_s, revolution, speed_rpm, deflection_m)
        new = [b for b in blades if b not in self.declared]
        if new:
            self.declared.update(new)
            views.declare_btt_blades(rec, new, self.flagged)
        finite = time_s[np.isfinite(time_s)]
        if finite.size:
            rows.send_if_due(rec, float(finite[-1]))

    def blades(self, rec: Any, states: StateLog, time_s: float, phase: str, speed_rpm: float,
               values: Mapping[str, np.ndarray], flagged: tuple[int, ...],
               message: str) -> None:
        """Send one window's per-blade results (:meth:`.Recorder.log_btt_blades`)."""
        base = ENTITY_PATHS['btt_blades']
        rec.set_time(TIMELINE, duration=time_s)
        for name, column in values.items():
            v = np.asarray(column, float)
            scale = 1e6 if name in ('static_deflection', 'static_change') else 1.0
            unit = ' (um)' if scale != 1.0 else ''
            path = f'{base}/{name}'
            if path not in self.blade_paths:
                self.blade_paths.add(path)
                rec.log(path, rr.SeriesLines(
                    names=[f'blade {b} {name}{unit}' for b in range(v.size)],
                    colors=[views.blade_colour(b)[0] for b in range(v.size)]), static=True)
            rec.log(path, rr.Scalars(v * scale))
        z = np.asarray(values.get('static_z', ()), float)
        if z.size:
            rec.log(ENTITY_PATHS['btt_static_z'], rr.BarChart(
                np.nan_to_num(np.abs(z), nan=0.0), color=CRACK if flagged else None))
        rec.reset_time()
        state = 'none' if not flagged else ', '.join(f'blade {b}' for b in flagged)
        states.change(rec, ENTITY_PATHS['btt_flagged'], state, time_s)
        if flagged != self.flagged:
            self.flagged = flagged
            views.declare_btt_blades(rec, sorted(self.declared), flagged)
            states.text(rec, ENTITY_PATHS['btt_events'], time_s,
                        f'BTT {phase} at {speed_rpm:.1f} rpm: flagged {state}; {message}',
                        'ERROR' if flagged else 'INFO')
