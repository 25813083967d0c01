# Copyright 2026 The bladerotor_ros authors
# Licensed under the Apache License, Version 2.0 (see package.xml).
"""The healthy baseline: its JSON file, and how a detector learns it from the first spectra.

:class:`Baseline` holds the reference amplitude, floor and phasors of each indicator
(``save``/``load`` a JSON file); :class:`BaselineLearner` collects each channel's first
``baseline_duration`` seconds of spectra (at least :data:`MIN_BASELINE_SPECTRA`) and fixes
the baseline from their medians, and the mean phasor and measured scatter for the joint test
(:mod:`.joint_change`); a :class:`SpeedBand` is one baseline and the speed it holds at (the
detector keeps one per speed band, :mod:`.transients`).
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from bladerotor_ros.model.parameters import ConfigError

from .files import read_json_file, write_json_file
from .indicators import Indicator
from .joint_change import MeanVariance, RAYLEIGH_MEDIAN_POWER
from .monitor_config import MonitorConfig

__all__ = ['Baseline', 'BaselineLearner', 'MIN_BASELINE_SPECTRA', 'SpeedBand']

@dataclasses.dataclass
class Baseline:
    """Healthy reference amplitude and noise floor of each indicator.

    ``amplitude[(channel, order)]`` and ``floor[(channel, order)]`` in the channel's unit;
    ``phasor`` the median phasor (real and imaginary parts), ``phasor_mean`` the mean phasor
    and ``noise_ratio`` the measured scatter of the phasors around it over the floor's noise
    model (see :mod:`.joint_change`), both for the joint test.
    """

    vane_count: int
    blade_count: int
    amplitude: dict[tuple[str, int], float]
    floor: dict[tuple[str, int], float]
    spectra: int = 0
    speed_rad_s: float = float('nan')
    phasor: dict[tuple[str, int], complex] = dataclasses.field(default_factory=dict)
    phasor_mean: dict[tuple[str, int], complex] = dataclasses.field(default_factory=dict)
    noise_ratio: dict[tuple[str, int], float] = dataclasses.field(default_factory=dict)

    def reference(self, channel: str, order: int) -> float | None:
        """Return the level an indicator is compared with: max(median amplitude, floor)."""
        key = (channel, order)
        if key not in self.amplitude:
            return None
        return max(self.amplitude[key], self.floor.get(key, 0.0), 1e-300)

    def to_dict(self) -> dict[str, Any]:
        """Return the JSON layout of a baseline file."""
        return {'vane_count': self.vane_count, 'blade_count': self.blade_count,
                'spectra': self.spectra, 'speed_rad_s': self.speed_rad_s,
                'indicators': [{'channel': c, 'order': o, 'amplitude': a,
                                'floor': self.floor.get((c, o), 0.0),
                                'phasor': [self.phasor.get((c, o), 0j).real,
                                           self.phasor.get((c, o), 0j).imag],
                                **({'phasor_mean': [self.phasor_mean[(c, o)].real,
                                                    self.phasor_mean[(c, o)].imag],
                                    'noise_ratio': self.noise_ratio.get((c, o), 1.0)}
                                   if (c, o) in self.phasor_mean else {})}
                               for (c, o), a in sorted(self.amplitude.items())]}

    def save(self, path: str | Path) -> None:
        """Write the baseline as JSON, atomically (OutputError if it cannot be written)."""
        write_json_file(path, self.to_dict(), 'save-baseline')

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], source: str = 'baseline') -> 'Baseline':
        """Return a baseline from :meth:`to_dict` output.

        Raises
        ------
        ConfigError
            If the layout is wrong.
        """
        def refuse(reason: str) -> ConfigError:
            return ConfigError(f'baseline_file={source!r} is not a baseline file: {reason}')

        try:
            amp, floor, phasor, mean, ratio = {}, {}, {}, {}, {}
            for entry in data['indicators']:
                key = (str(entry['channel']), int(entry['order']))
                amp[key] = float(entry['amplitude'])
                floor[key] = float(entry.get('floor', 0.0))
                if not (math.isfinite(amp[key]) and amp[key] >= 0 and math.isfinite(
                        floor[key]) and floor[key] >= 0):
                    raise refuse(f'indicator {key} needs finite amplitude and floor >= 0')
                re_im = entry.get('phasor')
                if re_im is not None:  # absent: refused by a vector-mode detector
                    if len(re_im) != 2:
                        raise refuse(f'indicator {key}: phasor must be [real, imag]')
                    phasor[key] = complex(float(re_im[0]), float(re_im[1]))
                if entry.get('phasor_mean') is not None:  # absent: joint test on the median
                    re_im = entry['phasor_mean']
                    if len(re_im) != 2:
                        raise refuse(f'indicator {key}: phasor_mean must be [real, imag]')
                    mean[key] = complex(float(re_im[0]), float(re_im[1]))
                    ratio[key] = float(entry.get('noise_ratio', 1.0))
                    if not (np.isfinite(mean[key]) and math.isfinite(ratio[key])
                            and ratio[key] > 0):
                        raise refuse(f'indicator {key} needs a finite phasor_mean and '
                                     'noise_ratio > 0')
            return cls(int(data['vane_count']), int(data['blade_count']), amp, floor,
                       int(data.get('spectra', 0)),
                       float(data.get('speed_rad_s', float('nan'))), phasor, mean, ratio)
        except ConfigError:
            raise
        except (KeyError, TypeError, ValueError, OverflowError) as exc:
            raise refuse(f'{type(exc).__name__}: {exc}') from None

    @classmethod
    def load(cls, path: str | Path) -> 'Baseline':
        """Read a baseline written by :meth:`save` (ConfigError if unreadable)."""
        return cls.from_dict(read_json_file(path, 'baseline_file'), str(path))

    def check(self, config: MonitorConfig, indicators: Sequence[Indicator]) -> None:
        """Refuse a baseline that does not fit ``config`` and ``indicators``.

        Raises
        ------
        ConfigError
            For other vane/blade counts, a missing indicator, or (``baseline_mode='vector'``)
            an indicator without a finite phasor.
        """
        baseline = self
        if (baseline.vane_count, baseline.blade_count) != (config.vane_count,
                                                           config.blade_count):
            raise ConfigError(
                f'baseline_file: baseline is for vane_count={baseline.vane_count}, '
                f'blade_count={baseline.blade_count}, the monitor is set to '
                f'vane_count={config.vane_count}, blade_count={config.blade_count}')
        missing = [(i.channel, i.order) for i in indicators
                   if (i.channel, i.order) not in baseline.amplitude]
        if missing:
            raise ConfigError(f'baseline_file: baseline has no entry for indicator(s) '
                              f'{missing[:4]} (channel, order)')
        if config.baseline_mode == 'vector':
            no_phasor = [(i.channel, i.order) for i in indicators
                         if not np.isfinite(baseline.phasor.get((i.channel, i.order), np.nan))]
            if no_phasor:
                raise ConfigError(
                    f'baseline_file: baseline has no finite phasor for indicator(s) '
                    f'{no_phasor[:4]} (channel, order): baseline_mode=vector needs one per '
                    "indicator (learn a new baseline, or set baseline_mode='amplitude')")


#: Fewest spectra a channel's baseline is learned from (learning is extended until then).
MIN_BASELINE_SPECTRA = 3


class BaselineLearner:
    """Learn the baseline of each channel from its own first spectra (medians over them).

    Parameters
    ----------
    config : MonitorConfig
        ``baseline_duration`` (s of sim time) is read from it.
    channels : sequence of str
        Every channel the detector is fed.
    indicators : sequence of Indicator
        The indicators whose baseline is learned.
    baseline : Baseline
        Filled in place as each channel finishes.
    enabled : bool
        False: nothing to learn (a baseline was given, or none is wanted).
    mean_variance : MeanVariance
        The variance of a mean over correlated spectra (for the measured scatter).
    """

    def __init__(self, config: MonitorConfig, channels: Sequence[str],
                 indicators: Sequence[Indicator], baseline: Baseline | None, enabled: bool,
                 mean_variance: MeanVariance) -> None:
        self.config = config
        self.channels = tuple(channels)
        self.indicators = tuple(indicators)
        self.baseline = baseline
        self.enabled = enabled
        self._mean_variance = mean_variance
        self._learned: set[str] = set() if enabled else set(self.channels)
        self._origin: dict[str, float] = {}
        self._count: dict[str, int] = {}
        self._amplitude: dict[tuple[str, int], list[float]] = {}
        self._floor: dict[tuple[str, int], list[float]] = {}
        self._phasor: dict[tuple[str, int], list[complex]] = {}
        self._speed: list[float] = []

    @property
    def learning(self) -> bool:
        """True while the baseline of some channel is still being learned."""
        return self.enabled and len(self._learned) < len(self.channels)

    def channel_learning(self, channel: str) -> bool:
        """Return True while the baseline of ``channel`` is being learned."""
        return self.enabled and channel not in self._learned

    def baseline_end_s(self) -> float | None:
        """Return the sim time at which learning ends (s), once data has been seen."""
        if not self._origin:
            return None
        return min(self._origin.values()) + self.config.baseline_duration

    def learning_progress(self, time_s: float) -> tuple[float, float]:
        """Return (seconds learned, seconds to learn) of the channel that started first."""
        if not self._origin:
            return 0.0, self.config.baseline_duration
        return max(0.0, time_s - min(self._origin.values())), self.config.baseline_duration

    def begin(self, channel: str, t_start_s: float, t_end_s: float) -> bool:
        """Return True if the spectrum ``[t_start_s, t_end_s]`` of ``channel`` is learned from.

        The first spectrum after ``baseline_duration`` (and :data:`MIN_BASELINE_SPECTRA`
        spectra) fixes the channel's baseline and is judged instead.
        """
        origin = self._origin.setdefault(channel, t_start_s)
        if (t_end_s > origin + self.config.baseline_duration
                and self._count.get(channel, 0) >= MIN_BASELINE_SPECTRA):
            self._finish_channel(channel)
            return False
        self._count[channel] = self._count.get(channel, 0) + 1
        return True

    def add(self, key: tuple[str, int], amplitude: float, floor: float,
            phasor: complex | None) -> None:
        """Collect one reading of indicator ``key`` = (channel, order)."""
        self._amplitude.setdefault(key, []).append(amplitude)
        self._floor.setdefault(key, []).append(floor)
        if phasor is not None:
            self._phasor.setdefault(key, []).append(phasor)

    def add_speed(self, speed_rad_s: float) -> None:
        """Collect the mean shaft speed of a learned spectrum (rad/s)."""
        self._speed.append(speed_rad_s)

    def finish(self) -> None:
        """End learning now for every channel that has data (e.g. end of a baseline file)."""
        for channel in self.channels:
            if self.channel_learning(channel) and self._count.get(channel, 0) > 0:
                self._finish_channel(channel)

    def _finish_channel(self, channel: str) -> None:
        """Fix the baseline of ``channel``: medians over the spectra learned."""
        base = self.baseline
        for ind in self.indicators:
            key = (ind.channel, ind.order)
            if ind.channel != channel or key not in self._amplitude:
                continue
            base.amplitude[key] = float(np.median(self._amplitude.pop(key)))
            floors = np.asarray(self._floor.pop(key))
            base.floor[key] = float(np.median(floors))
            phasors = self._phasor.pop(key, None)
            if phasors:
                base.phasor[key] = complex(np.median(np.real(phasors)),
                                           np.median(np.imag(phasors)))
                base.phasor_mean[key], base.noise_ratio[key] = self._scatter(
                    np.asarray(phasors), floors)
        base.spectra = max(base.spectra, self._count.get(channel, 0))
        if self._speed:
            base.speed_rad_s = float(np.median(self._speed))
        self._learned.add(channel)

    def _scatter(self, phasors: np.ndarray, floors: np.ndarray) -> tuple[complex, float]:
        """Return the mean phasor and the measured scatter over the floor's noise model.

        ``sum |X_i - mean|^2 / s_i^2`` over ``n`` correlated spectra has expectation
        ``n * (1 - G(n))`` when the floor's model ``s^2 = floor^2 / ln 2`` is right
        (:mod:`.joint_change`); the ratio is 1 then, larger when the line scatters more.
        """
        mean = complex(np.mean(phasors))
        power = floors * floors / RAYLEIGH_MEDIAN_POWER
        n = phasors.size
        unbiased = 1.0 - self._mean_variance(n)
        if n < 2 or unbiased <= 0 or not np.all(power > 0):
            return mean, 1.0
        ratio = float(np.mean(np.abs(phasors - mean) ** 2 / power)) / unbiased
        return mean, ratio if math.isfinite(ratio) and ratio > 0 else 1.0


@dataclasses.dataclass
class SpeedBand:
    """A speed band's healthy baseline: learned there (``learner``), or given (a file).

    ``speed_rpm`` NaN: a band-less baseline (an older file without its speed) that holds at
    every speed.
    """

    speed_rpm: float
    baseline: Baseline
    learner: BaselineLearner | None = None

    @property
    def learning(self) -> bool:
        """True while the band's baseline is still being learned."""
        return self.learner is not None and self.learner.learning

    def holds(self, speed_rpm: float, band_rpm: float) -> bool:
        """Return True when this band judges (or learns) spectra at ``speed_rpm``."""
        return not math.isfinite(self.speed_rpm) or abs(speed_rpm - self.speed_rpm) <= (
            0.5 * band_rpm)

