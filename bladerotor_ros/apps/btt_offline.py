# Copyright 2026 The bladerotor_ros authors
# Licensed under the Apache License, Version 2.0 (see package.xml).
"""The blade tip timing part of ``bladerotor analyze FILE.npz --baseline HEALTHY.npz``.

From the file's BTT stream only (``arrival_times_s``, ``arrival_probes``, ``opr_times_s``
and the layout ``btt_probe_angles_rad``, ``btt_tip_radius_m``, ``blade_count``; never the
``btt_truth_*`` records) it runs :mod:`bladerotor_ros.analysis.btt`: per-blade tip
deflections, the static deflection over the longest steady stretch (the baseline's, and in
the file the one nearest the baseline's speed), the resonance crossings of engine orders
:data:`ENGINE_ORDERS` (plus the vane count), and, with a healthy simulate file of the
same rig as ``--baseline``, the blade-by-blade crack decision
(:func:`~bladerotor_ros.analysis.btt.detect_cracks`).

The baseline must be the same machine: each blade is compared with its own healthy state,
so the rig's ``seed`` (which draws the mistuning and the probes' installation errors) must
be the baseline's.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Any
import zipfile

import numpy as np

from bladerotor_ros.analysis import btt
from bladerotor_ros.model.parameters import ConfigError

__all__ = ['BttReport', 'ENGINE_ORDERS', 'analyze_btt', 'btt_text', 'load_btt']

#: The stream and layout keys a simulate file's BTT records consist of (doc/cli.md).
BTT_KEYS = ('arrival_times_s', 'arrival_probes', 'opr_times_s', 'btt_probe_angles_rad',
            'btt_tip_radius_m', 'blade_count')
#: Engine orders searched for resonance crossings: the default probes separate 1-12
#: (doc/btt.md, "probes"); the vane count is added when larger.
ENGINE_ORDERS = tuple(range(1, 13))
#: A steady stretch: revolution speeds within this of its first (rad/s, 0.5 rpm), at least
#: :data:`STEADY_MIN_REVOLUTIONS` long after :data:`STEADY_MARGIN_REVOLUTIONS` are taken off
#: each end (the shaft-angle spline's rounding of a ramp's start or end, doc/btt.md).
STEADY_TOLERANCE_RAD_S = 0.05
STEADY_MIN_REVOLUTIONS = 20
STEADY_MARGIN_REVOLUTIONS = 8
#: Fewest OPR pulses a record needs for a deflection (a cubic spline through them).
MIN_OPR_PULSES = 4


def load_btt(path: str | Path, what: str = 'file') -> dict[str, Any] | None:
    """Return the BTT stream and layout of a simulate file, or None if it has no BTT records.

    Returns
    -------
    dict or None
        ``arrival_times_s``, ``arrival_probes``, ``opr_times_s`` (arrays) and ``config``
        (:class:`~bladerotor_ros.analysis.btt.BttConfig`); the ``btt_truth_*`` records are
        not read.

    Raises
    ------
    ConfigError
        A file with some BTT records but not all, or records of the wrong type, shape or
        order (one line naming the record, its value and what is allowed).
    """
    name = f'{what}={str(path)!r}'
    if not zipfile.is_zipfile(path):
        raise ConfigError(f'{name} is not an .npz file (not a zip archive)')
    with np.load(path, allow_pickle=False) as f:
        if 'arrival_times_s' not in f and 'opr_times_s' not in f:
            return None
        missing = [k for k in BTT_KEYS if k not in f]
        if missing:
            raise ConfigError(f'{name}: incomplete BTT records: missing {", ".join(missing)}')
        raw = {k: f[k] for k in BTT_KEYS}
    times = _column(raw['arrival_times_s'], 'arrival_times_s', name, 'fiu')
    probes = _column(raw['arrival_probes'], 'arrival_probes', name, 'iu')
    opr = _column(raw['opr_times_s'], 'opr_times_s', name, 'fiu')
    if probes.size != times.size:
        raise ConfigError(f'{name}: arrival_probes has {probes.size} values: allowed one per '
                          f'arrival_times_s ({times.size})')
    if not np.all(np.isfinite(times)) or np.any(np.diff(times) < 0):
        raise ConfigError(f'{name}: arrival_times_s: allowed finite times (s) sorted '
                          'increasing')
    if not np.all(np.isfinite(opr)) or np.any(np.diff(opr) <= 0):
        raise ConfigError(f'{name}: opr_times_s: allowed finite times (s) strictly increasing')
    for key in ('btt_tip_radius_m', 'blade_count'):
        if raw[key].size != 1 or raw[key].dtype.kind not in ('iu' if key == 'blade_count'
                                                             else 'fiu'):
            raise ConfigError(f'{name}: {key} holds {raw[key].dtype} of shape '
                              f'{raw[key].shape}: allowed one number')
    angles = raw['btt_probe_angles_rad']
    if angles.dtype.kind not in 'fiu' or angles.ndim != 1:
        raise ConfigError(f'{name}: btt_probe_angles_rad has dtype {angles.dtype} and shape '
                          f'{angles.shape}: allowed one column of angles (rad)')
    try:
        config = btt.BttConfig(probe_angles_rad=tuple(float(a) for a in angles),
                               tip_radius_m=float(raw['btt_tip_radius_m'].reshape(())),
                               blade_count=int(raw['blade_count'].reshape(())))
    except ConfigError as exc:
        raise ConfigError(f'{name}: {exc}') from None
    if probes.size and (probes.min() < 0 or probes.max() >= config.probe_count):
        raise ConfigError(f'{name}: arrival_probes spans {probes.min()}..{probes.max()}: '
                          f'allowed 0 to {config.probe_count - 1}')
    return {'arrival_times_s': times, 'arrival_probes': probes.astype(np.int64),
            'opr_times_s': opr, 'config': config}


def _column(value: np.ndarray, key: str, name: str, kinds: str) -> np.ndarray:
    if value.dtype.kind not in kinds or value.ndim != 1:
        allowed = 'integers' if kinds == 'iu' else 'real numbers'
        raise ConfigError(f'{name}: {key} has dtype {value.dtype} and shape {value.shape}: '
                          f'allowed one column (n,) of {allowed}')
    return np.asarray(value, dtype=float if kinds != 'iu' else np.int64)


def check_same_layout(file_btt: dict[str, Any], base_btt: dict[str, Any], base_name: str
                      ) -> None:
    """Refuse a baseline whose BTT layout (probes, tip radius, blades) is not the file's."""
    a, b = file_btt['config'], base_btt['config']
    if (a.blade_count != b.blade_count or a.probe_count != b.probe_count
            or not np.allclose(a.probe_angles_rad, b.probe_angles_rad, rtol=0, atol=1e-9)
            or not math.isclose(a.tip_radius_m, b.tip_radius_m, rel_tol=1e-9)):
        raise ConfigError(f'baseline={base_name!r}: its BTT layout ({b.blade_count} blades, '
                          f'probes {list(b.probe_angles_rad)} rad, tip radius '
                          f'{b.tip_radius_m:g} m) differs from the file\'s '
                          f'({a.blade_count} blades, probes {list(a.probe_angles_rad)} rad, '
                          f'tip radius {a.tip_radius_m:g} m): allowed the same rig')


@dataclasses.dataclass
class _Run:
    """One record's BTT analysis."""

    deflections: btt.TipDeflections | None
    static: btt.StaticDeflection | None
    stretch: slice | None
    resonances: list
    state: btt.BladeState
    note: str


def _analyse(stream: dict[str, Any], engine_orders, speed_wanted: float | None,
             static_orders=()) -> _Run:
    config = stream['config']
    B = config.blade_count
    empty = btt.blade_state(blade_count=B)
    if stream['opr_times_s'].size < MIN_OPR_PULSES:
        return _Run(None, None, None, [], empty,
                    f'{stream["opr_times_s"].size} OPR pulses: too short for BTT '
                    f'(at least {MIN_OPR_PULSES})')
    defl = btt.tip_deflections(stream['arrival_times_s'], stream['arrival_probes'],
                               stream['opr_times_s'], config)
    stretches = btt.steady_stretches(defl, STEADY_TOLERANCE_RAD_S,
                                     min_revolutions=STEADY_MIN_REVOLUTIONS,
                                     margin_revolutions=STEADY_MARGIN_REVOLUTIONS)
    stretch = static = None
    if stretches:
        speed = defl.revolution_speed_rad_s()
        if speed_wanted is None or not math.isfinite(speed_wanted):
            stretch = max(stretches, key=lambda s: s.stop - s.start)
        else:
            stretch = min(stretches, key=lambda s: (abs(np.nanmean(speed[s]) - speed_wanted),
                                                    s.start - s.stop))
        static = btt.static_deflection(defl, stretch, static_orders)
    resonances = btt.find_resonances(defl, engine_orders) if defl.revolution.size >= 20 else []
    note = '' if static is not None else (
        f'no steady stretch of {STEADY_MIN_REVOLUTIONS} revolutions within '
        f'{STEADY_TOLERANCE_RAD_S:g} rad/s: no static deflection')
    return _Run(defl, static, stretch, resonances,
                btt.blade_state(resonances, static, blade_count=B), note)


@dataclasses.dataclass
class BttReport:
    """What the BTT analysis made of a file (and of its baseline)."""

    config: btt.BttConfig
    run: _Run
    baseline: _Run | None
    decision: btt.BttCrackDecision | None
    note: str

    def to_dict(self) -> dict[str, Any]:
        """Return the ``btt`` object of ``--json`` (units in the key names, NaN as null)."""
        run, defl = self.run, self.run.deflections
        static = run.static
        out: dict[str, Any] = {
            'present': True,
            'blade_count': self.config.blade_count,
            'probe_angles_rad': list(self.config.probe_angles_rad),
            'tip_radius_m': self.config.tip_radius_m,
            'revolutions': int(defl.revolution.size) if defl is not None else 0,
            'arrivals_accepted': defl.arrivals_accepted if defl is not None else 0,
            'arrivals_rejected': defl.arrivals_rejected if defl is not None else 0,
            'static_deflection_m': _plain(static.static_deflection_m) if static else None,
            'static_deflection_se_m': _plain(static.standard_error_m) if static else None,
            'static_revolutions': static.revolutions if static else 0,
            'static_speed_rpm': _rpm(static.speed_rad_s) if static else None,
            'static_time_s': _stretch_times(run),
            'resonances': [_resonance(f) for f in run.resonances],
            'crack_detected': bool(self.decision and self.decision.cracked_blades),
            'cracked_blades': list(self.decision.cracked_blades) if self.decision else [],
            'explanation': self.decision.explanation if self.decision else self.note,
            'decision': None,
            'note': self.note,
        }
        d = self.decision
        if d is not None:
            base = self.baseline.state
            out['decision'] = {
                'threshold_z': d.threshold_z,
                'engine_order': run.state.engine_order,
                'baseline_engine_order': base.engine_order,
                'baseline_static_deflection_m': _plain(base.static_deflection_m),
                'baseline_static_speed_rpm': _rpm(base.static_speed_rad_s),
                'static_change_m': _plain(d.static_change_m),
                'static_z': _plain(d.static_z),
                'frequency_change_rel': _plain(d.frequency_change_rel),
                'frequency_z': _plain(d.frequency_z),
                'damping_change_rel': _plain(d.damping_change_rel),
                'damping_z': _plain(d.damping_z),
            }
        return out


    def recording_data(self) -> dict[str, Any] | None:
        """Return the arguments of ``Recorder.log_btt`` (None without deflections)."""
        defl = self.run.deflections
        if defl is None:
            return None
        from bladerotor_ros.recording.session import btt_rows
        d = self.decision
        return dict(btt_rows(defl, self.run.resonances),
                    static_z=d.static_z if d is not None else None,
                    cracked_blades=d.cracked_blades if d is not None else (),
                    explanation=d.explanation if d is not None else self.note)


def _plain(values) -> list[float | None]:
    return [float(v) if math.isfinite(v) else None for v in np.asarray(values, float).ravel()]


def _rpm(rad_s: float) -> float | None:
    return rad_s * 60.0 / (2.0 * math.pi) if math.isfinite(rad_s) else None


def _stretch_times(run: _Run) -> list[float] | None:
    if run.stretch is None or run.deflections is None:
        return None
    t = run.deflections.time_s[run.stretch]
    return [float(np.nanmin(t)), float(np.nanmax(t))]


def _resonance(f: btt.ResonanceFit) -> dict[str, Any]:
    return {'blade': f.blade, 'engine_order': f.engine_order,
            'natural_frequency_hz': f.natural_frequency_hz,
            'natural_frequency_se_hz': f.natural_frequency_se_hz,
            'damping_ratio': f.damping_ratio, 'damping_ratio_se': f.damping_ratio_se,
            'resonance_speed_rpm': f.resonance_speed_rpm, 'amplitude_m': f.amplitude_m,
            'static_deflection_m': f.static_deflection_m}


def analyze_btt(file_btt: dict[str, Any], base_btt: dict[str, Any] | None, *,
                vane_count: int | None = None, baseline_note: str = '') -> BttReport:
    """Run the BTT analysis of a file against an optional healthy baseline record.

    Parameters
    ----------
    file_btt, base_btt : dict
        From :func:`load_btt` (the layouts already checked alike, :func:`check_same_layout`).
    vane_count : int, optional
        Added to :data:`ENGINE_ORDERS` when larger; the static deflection fits its engine
        order with the constant across the probes (:func:`~.btt.static_deflection`).
    baseline_note : str
        Why there is no decision when ``base_btt`` is None.
    """
    orders = sorted(set(ENGINE_ORDERS) | ({int(vane_count)} if vane_count else set()))
    forcing = (int(vane_count),) if vane_count else ()
    base = _analyse(base_btt, orders, None, forcing) if base_btt is not None else None
    wanted = base.state.static_speed_rad_s if base is not None else None
    run = _analyse(file_btt, orders, wanted, forcing)
    decision, note = None, run.note
    if base is None:
        note = baseline_note or 'no BTT baseline: give --baseline HEALTHY.npz of the same rig'
    elif run.deflections is None or base.deflections is None:
        note = run.note or f'baseline: {base.note}'
    else:
        decision = btt.detect_cracks(base.state, run.state)
        if base.note:
            note = f'baseline: {base.note}'
    return BttReport(file_btt['config'], run, base, decision, note)


def btt_text(report: BttReport) -> list[str]:
    """Return the printed lines of the BTT part of the report."""
    d = report.to_dict()
    lines = [f'BTT: {d["blade_count"]} blades, {len(d["probe_angles_rad"])} probes, '
             f'{d["revolutions"]} revolutions, {d["arrivals_accepted"]} arrivals '
             f'({d["arrivals_rejected"]} rejected)']
    if d['static_deflection_m'] is not None:
        lines.append(f'  static tip deflection at {d["static_speed_rpm"]:.1f} rpm over '
                     f'{d["static_revolutions"]} revolutions (um, blade 0-'
                     f'{d["blade_count"] - 1}): '
                     + ', '.join(f'{1e6 * v:.2f} +- {1e6 * e:.2f}'
                                 for v, e in zip(d['static_deflection_m'],
                                                 d['static_deflection_se_m'])))
    if d['resonances']:
        for r in d['resonances']:
            lines.append(f'  resonance, blade {r["blade"]}: EO {r["engine_order"]} at '
                         f'{r["resonance_speed_rpm"]:.1f} rpm, fn {r["natural_frequency_hz"]:.2f}'
                         f' Hz, zeta {r["damping_ratio"]:.4f}, {1e6 * r["amplitude_m"]:.1f} um')
    else:
        lines.append('  no resonance crossing found')
    verdict = 'BTT CRACK DETECTED' if d['crack_detected'] else 'BTT: no blade flagged'
    lines.append(f'{verdict}: {d["explanation"]}')
    if d['note'] and d['note'] != d['explanation']:
        lines.append(f'  note: {d["note"]}')
    return lines
