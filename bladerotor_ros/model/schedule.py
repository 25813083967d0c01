# Copyright 2026 The bladerotor_ros authors
# Licensed under the Apache License, Version 2.0 (see package.xml).
"""The scenario schedule of the stepper: scheduled values, tick grid and speed ramps.

A scenario (``RigConfig.scenario``, parsed by :mod:`.scenario`) sets values at key frames,
stepped or ramped.  :class:`ScenarioSchedule` evaluates it on the grid of
:data:`SCENARIO_TICK_S`, only where its values can change, and gives the stepper
(:mod:`.simulation`) the configuration in force, the sample index of its next tick and the
angular acceleration of a speed ramp up to it, with the drive's speed wander
(:class:`SpeedWander`) on top.  Every answer is a function of the sample index, the scenario
and the seed only, so the sample stream does not depend on how it is cut into blocks.
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from bladerotor_ros.common.units import rpm_to_rad_s

from .config import RigConfig
from .ramp_interval import ramp_update_rpm
from .rotor import Rotor
from .scenario import scenario_values

__all__ = ['RAMP_UPDATE_RPM', 'SCENARIO_TICK_S', 'ScenarioSchedule', 'SpeedWander']

#: Scheduled settings (``scenario``) are evaluated on this grid.
SCENARIO_TICK_S = 0.01
#: Speed change (rpm) of one model update during a ramp of the speed alone, if fixed: None (the
#: default) takes it from :func:`.ramp_interval.ramp_update_rpm`, a bound of the periodic
#: response's error at the segment's ends (short near a resonance, up to ``RAMP_UPDATE_MAX_RPM`` =
#: 60 rpm far from them; 11.5-14 rpm at the default rotor's first critical, 16-17 rpm at the
#: blades' EO 7 crossing: 22 updates in the 15 s of bench_physics's run-up instead of 50); a number
#: fixes it (a reference, an A/B).  The tick then falls every ``update / rate`` s (whole grid
#: intervals, at least one).  A segment's periodic response is expanded to second order in the time
#: from its middle (doc/model.md section 6), its free vibration is held at the mid speed's modes:
#: the first critical's error is second order in the update (0.33 % at 10 rpm, 0.71 % at 15, 1.2 %
#: at 20 of the 1x peak at 50 rpm/s), the blade crossing's nearly third (0.07 %, 0.20 %, 0.60 % of
#: the 7x peak at 10, 20, 30 rpm); with the bound 0.39 % and 0.12 % (test/test_speed_model.py).
RAMP_UPDATE_RPM: float | None = None
#: The update (rpm) of a schedule configured without a rotor (no bound to evaluate).
RAMP_UPDATE_FALLBACK_RPM = 15.0


#: Sub-stream of ``SeedSequence([seed, k])`` of the speed wander (1-9: mistuning, sensors).
_WANDER_STREAM = 10
#: Knots of the speed wander per correlation time ``1 / (2 pi f_c)`` (at least, within
#: :data:`WANDER_KNOT_S`).
WANDER_KNOTS_PER_TAU = 3.0
#: Shortest and longest knot spacing of the speed wander (s).
WANDER_KNOT_S = (0.1, 1.0)


class SpeedWander:
    """The drive's speed fluctuation around its set point: a Gauss-Markov process (rpm).

    A first-order low-pass of white noise (Ornstein-Uhlenbeck) with rms ``rms_rpm`` and
    corner frequency ``bandwidth_hz`` (correlation time ``tau = 1 / (2 pi f_c)``), drawn
    exactly at knots every ``spacing`` samples (``w_k+1 = a w_k + rms sqrt(1 - a^2) xi_k``,
    ``a = exp(-spacing / tau)``, stationary from the first knot) and linear between them, so
    that the speed is piecewise linear and each knot interval is one ramp segment of the
    stepper.  The knots are drawn in order from their own stream of the seed: the same at
    any query order.

    Parameters
    ----------
    rms_rpm : float
        Standard deviation of the fluctuation (rpm), > 0.
    bandwidth_hz : float
        Corner frequency (Hz), > 0.
    seed : int
    fs_hz : float
        Sample rate (Hz).
    grid : int
        Samples of the scenario grid: the knots fall on it.
    """

    def __init__(self, rms_rpm: float, bandwidth_hz: float, seed: int, fs_hz: float,
                 grid: int) -> None:
        tau = 1.0 / (2.0 * math.pi * bandwidth_hz)
        low, high = WANDER_KNOT_S
        spacing_s = min(max(tau / WANDER_KNOTS_PER_TAU, low), high)
        self.spacing = max(1, int(round(spacing_s * fs_hz / grid))) * grid   # samples
        self.key = (rms_rpm, bandwidth_hz, seed, fs_hz, grid)
        a = math.exp(-self.spacing / fs_hz / tau)
        # linear interpolation between knots lowers the variance by 2/3 + a/3 on average
        # over the interval: the knots are drawn that much larger, so that the speed's rms
        # over time is rms_rpm
        knot_rms = rms_rpm / math.sqrt(2.0 / 3.0 + a / 3.0)
        self._a, self._b = a, knot_rms * math.sqrt(1.0 - a * a)
        self._rng = np.random.default_rng(np.random.SeedSequence([seed, _WANDER_STREAM]))
        self._knots = [knot_rms * float(self._rng.standard_normal())]

    def _knot(self, k: int) -> float:
        while len(self._knots) <= k:
            draws = self._rng.standard_normal(1024)
            w = self._knots[-1]
            for xi in draws:        # sequential by nature; 1024 knots at a time
                w = self._a * w + self._b * float(xi)
                self._knots.append(w)
        return self._knots[k]

    def offset_rpm(self, index: float) -> float:
        """Return the fluctuation (rpm) at sample ``index`` (may be fractional)."""
        k = int(index // self.spacing)
        frac = (index - k * self.spacing) / self.spacing
        w0 = self._knot(k)
        return w0 + frac * (self._knot(k + 1) - w0)

    def next_knot(self, index: int) -> int:
        """Return the sample index of the first knot after ``index``."""
        return (index // self.spacing + 1) * self.spacing


class ScenarioSchedule:
    """The scenario of a configuration on the sample grid (see the module docstring).

    :meth:`configure` it before use; the last scheduled configuration is cached across
    calls while its values do not change.
    """

    def __init__(self) -> None:
        self._cache: tuple = (None, None, None)  # config, values, result
        self._fs = 1.0
        self._frames: list = []
        self._grid = self._wrap = 1
        self._breakpoints: list[float] = []
        self._tick_cache = (-1, -1)
        self._wander: SpeedWander | None = None
        self._config: RigConfig | None = None
        self._rotor: Rotor | None = None

    def configure(self, config: RigConfig, fs_hz: float,
                  drive: Sequence[tuple[float, dict[str, float]]] = (),
                  rotor: Rotor | None = None) -> None:
        """Take the scenario of ``config`` at sample rate ``fs_hz`` (Hz) into use.

        ``drive`` are the key frames of a runtime speed change at the drive's rate limit
        (:meth:`~.simulation.RigSimulator.apply`); a scenario that schedules the speed
        itself overrides them.  ``rotor`` (with ``config``'s loads) sets the update interval
        of a speed ramp (:data:`RAMP_UPDATE_RPM`); without it the interval is
        :data:`RAMP_UPDATE_FALLBACK_RPM`.
        """
        self._fs = fs_hz
        self._config, self._rotor = config, rotor
        self._frames = config.scenario_keyframes
        if drive and not any('speed_rpm' in values for _, values in self._frames):
            self._frames = sorted([*self._frames, *drive], key=lambda frame: frame[0])
        # the scenario is evaluated on a grid of SCENARIO_TICK_S, but only where its values
        # can change (next_tick); the angle origin is re-wrapped at least once a second
        self._grid = max(1, int(round(SCENARIO_TICK_S * self._fs)))
        self._wrap = max(1, int(round(self._fs)))
        self._breakpoints = sorted({t for t, _ in self._frames})
        self._tick_cache = (-1, -1)
        key = (config.speed_wander_rpm, config.speed_wander_bandwidth_hz, config.seed,
               self._fs, self._grid)
        if config.speed_wander_rpm <= 0:
            self._wander = None
        elif self._wander is None or self._wander.key != key:  # kept across other changes
            self._wander = SpeedWander(*key)

    def scheduled(self, config: RigConfig, time_s: float) -> RigConfig:
        """Return ``config`` with the scenario's values at ``time_s`` applied.

        The last result is reused while the values do not change (between key frames of a
        step, after the last one): validating a config costs more than a tick of samples.
        """
        if not self._frames and self._wander is None:
            return config
        values = scenario_values(self._frames, time_s)
        if self._wander is not None:
            values['speed_rpm'] = self._speed_rpm_at(time_s, config.speed_rpm)
        base, last, scheduled = self._cache
        if base is not config or last != values:
            scheduled = config.replace(**values)
            self._cache = (config, values, scheduled)
        return scheduled

    def next_tick(self, index: int) -> int:
        """Return the next sample index after ``index`` where the stepper's tick runs.

        Ticks fall on the once-a-second grid and, with a scenario, on its SCENARIO_TICK_S
        grid wherever its values change: every grid point during a ramp (every
        update of :data:`RAMP_UPDATE_RPM` of speed, in whole grid intervals, during a ramp of
        the speed alone, up to the grid point before the ramp's end; then not on the once-a-second
        grid), and the grid point before and
        the one at (or after) a step, so that the speed's look-ahead sees a scheduled speed
        change one grid point ahead.  A function of the index and the scenario only, so the
        stream does not depend on how it is cut into blocks; between ticks nothing is
        evaluated (a step schedule costs what a constant one does).
        """
        start, nxt = self._tick_cache
        if start <= index < nxt:
            return nxt
        fs, grid = self._fs, self._grid
        nxt = (index // self._wrap + 1) * self._wrap
        if self._frames:
            t = index / fs
            later = [b for b in self._breakpoints if b > t]
            now = scenario_values(self._frames, t)
            if later:
                # the first grid point at or after the next key frame
                k = math.ceil(later[0] * fs / grid)
                while k > 0 and (k - 1) * grid / fs >= later[0]:
                    k -= 1
                while k * grid / fs < later[0]:
                    k += 1
            if later and scenario_values(self._frames, 0.5 * (t + later[0])) == now:
                # constant until the next key frame
                nxt = min(nxt, max((index // grid + 1) * grid, (k - 1) * grid))
            elif later:
                steps = self._speed_ramp_steps(now, later[0] - t,
                                               scenario_values(self._frames, later[0]), t)
                ramp_tick = max((index // grid + 1) * grid,
                                min((index // grid + steps) * grid, (k - 1) * grid))
                # during a ramp of the speed alone the ticks are its model updates: the
                # once-a-second one (it re-wraps the angle origin, as every update does)
                # would add an update (2 a second instead of 0.8 at 60 rpm updates, 50 rpm/s)
                nxt = ramp_tick if steps > 1 else min(nxt, ramp_tick)
        if self._wander is not None:
            nxt = min(nxt, self._wander.next_knot(index))
        self._tick_cache = (index, nxt)
        return nxt

    def _speed_ramp_steps(self, now: dict, span_s: float, then: dict, time_s: float) -> int:
        """Return the grid intervals per tick of a ramp from ``now`` to ``then`` (values).

        One while anything but the speed ramps; for the speed alone, the whole intervals
        over which it changes by at most the update of :data:`RAMP_UPDATE_RPM` from the speed
        now (at least one).
        """
        if set(now) != set(then) or 'speed_rpm' not in now or any(
                now[name] != then[name] for name in now if name != 'speed_rpm'):
            return 1
        change = then['speed_rpm'] - now['speed_rpm']
        rate = abs(change) / span_s                                      # rpm/s
        if rate == 0.0:
            return 1
        update = RAMP_UPDATE_RPM
        if update is None:
            update = RAMP_UPDATE_FALLBACK_RPM if self._rotor is None else ramp_update_rpm(
                self._rotor, self.scheduled(self._config, time_s), now['speed_rpm'], change)
        return max(1, int(update / (rate * self._grid / self._fs) + 1e-9))

    def ramp_rate(self, effective: RigConfig, index: int, base_speed_rpm: float) -> float:
        """Return the scheduled angular acceleration (rad/s^2) from ``index`` to the next tick.

        The scenario's speed at the next grid point is looked ahead, so that the speed is
        continuous and piecewise linear (no staircase) and the Omega' loads are known;
        ``base_speed_rpm`` (rpm), the speed of the configuration without the scenario, is
        used where the scenario sets none.
        """
        if not self._frames and self._wander is None:
            return 0.0
        nxt = self.next_tick(index)
        rpm = self._speed_rpm_at(nxt / self._fs, base_speed_rpm)
        return rpm_to_rad_s(rpm - effective.speed_rpm) / ((nxt - index) / self._fs)

    def _speed_rpm_at(self, time_s: float, base_speed_rpm: float) -> float:
        """Return the speed (rpm) at ``time_s``: scenario (or base), plus the wander."""
        rpm = scenario_values(self._frames, time_s).get('speed_rpm', base_speed_rpm)
        if self._wander is not None and rpm > 0:
            # a stopped shaft does not wander; nor does the speed go below 0
            rpm = max(0.0, rpm + self._wander.offset_rpm(time_s * self._fs))
        return rpm
