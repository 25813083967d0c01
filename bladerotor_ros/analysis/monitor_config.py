# Copyright 2026 The bladerotor_ros authors
# Licensed under the Apache License, Version 2.0 (see package.xml).
"""The monitor's settings: the validated table :class:`MonitorConfig` and :func:`make_tracker`.

Every setting of the monitor (node parameters and the CLI's ``analyze`` options) is one field
of :class:`MonitorConfig` (:func:`~bladerotor_ros.model.parameters.parameter`), validated with
the same messages as the rig's :class:`~bladerotor_ros.model.config.RigConfig` (both are
:class:`~bladerotor_ros.model.parameters.ParameterSet` tables); :data:`MONITOR_PARAMETERS` is
derived from the fields.  :func:`make_tracker` sets up the order tracker from it.
"""

from __future__ import annotations

from typing import Any, get_args, Literal, Mapping

from bladerotor_ros.model.laws import order_law, OrderLaw
from bladerotor_ros.model.parameters import (
    ConfigError,
    parameter,
    parameter_table,
    ParameterSet,
    ParameterSpec,
)

from .spectral import main_lobe_bins, OrderTracker, WINDOW_NAMES

__all__ = [
    'BaselineMode', 'CHANNEL_KINDS', 'CHANNEL_UNITS', 'make_btt_monitor', 'make_tracker',
    'MONITOR_PARAMETERS',
    'MONITOR_PARAMETERS_BY_NAME', 'MonitorConfig',
]

BaselineMode = Literal['amplitude', 'vector']

#: Channels the monitor analyses and the kind of crack orders each one carries.
CHANNEL_KINDS: dict[str, str] = {
    'x': 'lateral', 'y': 'lateral', 'torsion_angle': 'torsion', 'torsion_rate': 'torsion',
}
CHANNEL_UNITS: dict[str, str] = {'x': 'm', 'y': 'm', 'torsion_angle': 'rad',
                                 'torsion_rate': 'rad/s'}


@parameter_table
class MonitorConfig(ParameterSet):
    """A validated, immutable set of monitor settings (one ROS parameter each; CLI options).

    Raises
    ------
    ConfigError
        For an unknown name or a refused value; the message names the parameter, the value
        and the allowed range, e.g. ``hop_revolutions=40 is out of range: allowed
        hop_revolutions <= window_revolutions=32 (rev)``.
    """

    vane_count: int = parameter(
        default=7, minimum=1, maximum=500, structural=True, group='law',
        description='Number of stationary vanes N_s the law is evaluated for (must match the '
                    'machine)')
    blade_count: int = parameter(
        default=5, minimum=2, maximum=64, structural=True, group='law',
        description='Number of moving blades N_d the law is evaluated for')
    crack_harmonics: int = parameter(
        default=2, minimum=1, maximum=20, structural=True, group='law',
        description='Vane-passing harmonics k used as indicators: lateral k*N_s +- 1, torsion '
                    'k*N_s for k = 1..crack_harmonics')
    max_order: int = parameter(
        default=60, minimum=2, maximum=2048, structural=True, group='law',
        description='Largest order used as a crack indicator')
    samples_per_revolution: int = parameter(
        default=256, minimum=16, maximum=4096, structural=True, group='spectrum',
        description='Angle samples per revolution of the order tracking (even; orders up to half '
                    'of it)')
    window_revolutions: int = parameter(
        default=32, minimum=8, maximum=4096, unit='rev', structural=True, group='spectrum',
        description='FFT window length R in revolutions (order resolution 1/R)')
    hop_revolutions: int = parameter(
        default=8, minimum=1, maximum=4096, unit='rev', structural=True, group='spectrum',
        description='Revolutions between two spectra')
    window: str = parameter(
        default='hann', structural=True, group='spectrum',
        description='Window function: ' + ', '.join(WINDOW_NAMES))
    averages: int = parameter(
        default=1, minimum=1, maximum=64, structural=True, group='spectrum',
        description='Number of successive spectra power-averaged')
    min_speed_rad_s: float = parameter(
        default=5.0, minimum=0.1, maximum=1e4, unit='rad/s', structural=True, group='spectrum',
        description='Below this measured shaft speed no spectrum is computed')
    floor_span_orders: float = parameter(
        default=2.0, minimum=0.5, maximum=50.0, group='detection',
        description='Half width of the neighbourhood of an order whose non-integer bins give the '
                    'local noise floor (orders)')
    dynamic_range_db: float = parameter(
        default=100.0, minimum=20.0, maximum=300.0, unit='dB', group='detection',
        description="Usable dynamic range below the channel's largest line: the noise floor is "
                    'never taken lower than that (acquisition and order-tracking resampling '
                    'resolve no more; keeps a noise-free record from alarming on round-off)')
    snr_threshold_db: float = parameter(
        default=12.0, minimum=0.0, maximum=120.0, unit='dB', group='detection',
        description='Indicator amplitude over the local noise floor needed to count')
    baseline_threshold_db: float = parameter(
        default=4.0, minimum=0.0, maximum=120.0, unit='dB', group='detection',
        description='Indicator amplitude over its healthy baseline needed to count')
    hysteresis_db: float = parameter(
        default=3.0, minimum=0.0, maximum=60.0, unit='dB', group='detection',
        description='An active indicator clears only below the thresholds minus this')
    persistence: int = parameter(
        default=2, minimum=1, maximum=1000, group='detection',
        description='Successive spectra a condition must hold to raise or to clear an indicator')
    alarm_min_indicators: int = parameter(
        default=2, minimum=1, maximum=50, group='detection',
        description='Distinct active crack orders needed for the crack alarm (ERROR); fewer give '
                    'WARN')
    baseline_mode: str = parameter(
        default='vector', group='detection',
        description='How an indicator is compared with its baseline: amplitude (rise of |X|) or '
                    'vector (size of the change X - X_baseline of the keyphasor-referred phasor, '
                    'expressed as the in-phase rise it would give)')
    vector_averages: int = parameter(
        default=128, minimum=1, maximum=4096, group='detection',
        description='Vector mode: the change X - X_baseline is taken on the mean of the last '
                    'vector_averages keyphasor-referred phasors (synchronous averaging over '
                    'vector_averages * hop_revolutions revolutions, 21 s at 2900 rpm: non-'
                    'synchronous noise drops, the order lines do not)')
    joint_false_alarms_per_hour: float = parameter(
        default=1e-3, minimum=0.0, maximum=1.0, unit='1/h', group='detection',
        description='False-alarm budget of the joint test: the crack alarm is also raised when '
                    'the vector changes of all crack lines together (chi-square over lines and '
                    "channels, noise from the floor and the baseline's measured scatter) exceed "
                    'the quantile this rate gives per spectrum, with evidence from '
                    'alarm_min_indicators orders; 0: off')
    transient_rate_rpm_s: float = parameter(
        default=10.0, minimum=0.01, maximum=1e5, unit='rpm/s', group='detection',
        description='Judgement and baseline learning pause while the measured speed changes '
                    'faster than this (a window then spans a range of speeds and responses), '
                    'and resume with the first spectrum whose window starts after the change; '
                    'the verdict before the pause is held')
    baseline_band_rpm: float = parameter(
        default=50.0, minimum=1.0, maximum=1e5, unit='rpm', group='detection',
        description='Width of the speed band of a healthy baseline: a baseline learned at speed '
                    's judges spectra within s +- baseline_band_rpm/2; outside every band learned '
                    'so far a new one is learned (baseline_duration of steady running), unless '
                    'the crack alarm is on')
    baseline_duration: float = parameter(
        default=60.0, minimum=0.0, maximum=36000.0, unit='s', structural=True, group='detection',
        description='Sim time of steady running over which the healthy baseline of a speed band '
                    'is learned: the first band from the start of the data, each other one where '
                    'the speed settles outside every band (0 with no baseline_file: noise floor '
                    'only)')
    baseline_file: str = parameter(
        default='', structural=True, group='detection',
        description='JSON baseline to load instead of learning one (written by '
                    'CrackDetector.baseline.save or bladerotor analyze --save-baseline)')
    btt_baseline_revolutions: int = parameter(
        default=3000, minimum=20, maximum=1000000, unit='rev', structural=True, group='btt',
        description='Steady revolutions of the blade tip timing baseline at each speed and of '
                    'the long judged window (3000: 62 s at 2900 rpm, like the shaft\'s 60 s '
                    'baseline; a 0.1 crack needs ~2400-3200 of them, the static mean\'s '
                    'standard error falls as 1/sqrt of it, doc/btt.md)')
    btt_window_revolutions: int = parameter(
        default=500, minimum=20, maximum=1000000, unit='rev', structural=True, group='btt',
        description='Steady revolutions of the short judged BTT window (500: 10 s at 2900 '
                    'rpm; a 0.2 crack or deeper is named within one): every short window and '
                    'the long one ending with it are judged, each at half the false-alarm '
                    'probability (at most btt_baseline_revolutions)')
    btt_speed_tolerance_rpm: float = parameter(
        default=10.0, minimum=0.01, maximum=1e4, unit='rpm', structural=True, group='btt',
        description='BTT steady running: every revolution within this of the stretch\'s first '
                    'one; a window is judged only within this of the baseline\'s speed')
    btt_false_alarm_probability: float = parameter(
        default=1e-6, minimum=1e-15, maximum=0.1, structural=True, group='btt',
        description='False-alarm probability of one BTT decision over all blades and indicators '
                    '(threshold z 5.33 at 1e-6 and 5 blades)')
    diagnostics_period: float = parameter(
        default=1.0, minimum=0.05, maximum=3600.0, unit='s', group='node',
        description='Period of the /diagnostics messages (node clock: sim time with use_sim_time)')
    spectrum_max_order: float = parameter(
        default=60.0, minimum=1.0, maximum=2048.0, group='node',
        description='Largest order published on the spectrum topics')

    def check_relations(self, v: Mapping[str, Any]) -> None:
        """Refuse values that break a rule between settings (raise ConfigError)."""
        if v['samples_per_revolution'] % 2:
            raise ConfigError(
                f"samples_per_revolution={v['samples_per_revolution']!r} must be even")
        if v['hop_revolutions'] > v['window_revolutions']:
            raise ConfigError(
                f"hop_revolutions={v['hop_revolutions']!r} is out of range: allowed "
                f"hop_revolutions <= window_revolutions={v['window_revolutions']} (rev)")
        if v['baseline_mode'] not in get_args(BaselineMode):
            raise ConfigError(f"baseline_mode={v['baseline_mode']!r} not in "
                              f'{get_args(BaselineMode)}')
        if v['window'] not in WINDOW_NAMES:
            raise ConfigError(f"window={v['window']!r} not in {WINDOW_NAMES}")
        guard = _guard_bins(v['window'])
        if v['window_revolutions'] <= 2 * guard + 2:
            raise ConfigError(f"window_revolutions={v['window_revolutions']!r} is out of range: "
                              f"allowed window_revolutions > {2 * guard + 2} for window="
                              f"{v['window']!r} (noise bins between integer orders)")
        if v['window_revolutions'] * v['samples_per_revolution'] > 2 ** 22:
            raise ConfigError(f"window_revolutions={v['window_revolutions']!r} is out of range: "
                              'allowed window_revolutions * samples_per_revolution <= 4194304')
        nyquist = v['samples_per_revolution'] // 2
        if v['max_order'] + v['floor_span_orders'] >= nyquist:
            raise ConfigError(f"max_order={v['max_order']!r} is out of range: allowed max_order + "
                              f"floor_span_orders < samples_per_revolution/2={nyquist}")

    @property
    def law(self) -> OrderLaw:
        """The order law for the configured counts and harmonics."""
        return order_law(self.vane_count, self.blade_count, max_order=self.max_order,
                         harmonics=self.crack_harmonics)


#: Every setting of the monitor (the fields of :class:`MonitorConfig`, in order).
MONITOR_PARAMETERS: tuple[ParameterSpec, ...] = MonitorConfig.PARAMETERS
#: Name -> spec of :data:`MONITOR_PARAMETERS`.
MONITOR_PARAMETERS_BY_NAME: dict[str, ParameterSpec] = MonitorConfig.PARAMETERS_BY_NAME

def _guard_bins(window: str) -> int:
    return main_lobe_bins(window)


def make_tracker(config: MonitorConfig, n_channels: int, fs_hz: float,
                 chunk_samples: int = 0) -> OrderTracker:
    """Return an :class:`~.spectral.OrderTracker` set up from ``config``."""
    return OrderTracker(n_channels, fs_hz, samples_per_revolution=config.samples_per_revolution,
                        window_revolutions=config.window_revolutions,
                        hop_revolutions=config.hop_revolutions, window=config.window,
                        averages=config.averages, min_speed_rad_s=config.min_speed_rad_s,
                        chunk_samples=chunk_samples)


def make_btt_monitor(config: MonitorConfig, layout: Any, *, defer_sweep_fits: bool = False
                     ) -> Any:
    """Return the :class:`~.btt_monitor.BttMonitor` of ``config`` for a BTT ``layout``.

    What the monitor node judges the rig's BTT stream with, and what ``bladerotor score``
    runs offline on a dataset's stored stream (one place for the settings of both).

    Parameters
    ----------
    config : MonitorConfig
        The ``btt_*`` settings are used.
    layout : BttConfig
        Probe angles, tip radius and blade count (``sensors/btt_config``).
    defer_sweep_fits : bool
        Passed on (the node fits the sweeps in a worker thread).

    The sweeps' resonance crossings are searched at the engine order of the vane count (the
    vanes excite ``k N_s``; the rig's first-bending crossings of 2900-4900 rpm are at EO N_s).
    """
    import math

    from .btt_monitor import BttMonitor

    return BttMonitor(layout, baseline_revolutions=config.btt_baseline_revolutions,
                      window_revolutions=config.btt_window_revolutions,
                      speed_tolerance_rad_s=config.btt_speed_tolerance_rpm * math.pi / 30,
                      false_alarm_probability=config.btt_false_alarm_probability,
                      engine_orders=(config.vane_count,),
                      defer_sweep_fits=defer_sweep_fits)
