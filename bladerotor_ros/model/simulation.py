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
"""Time stepping of the rotor: the stateful stepper behind the rig node and the CLI.

Method (doc/model.md): in the rotating frame Eq. 12 is linear and time-invariant at a given
speed, and the loads (Eq. 13, unbalance) are Fourier series in the rotor angle.  So

* the response of the healthy rotor is computed exactly, harmonic by harmonic
  (``X_k = (i k N_s Omega - A)^-1 B F_k``), for any sample time;
* what deviates from it (start-up and parameter-change transients, the crack) is carried in
  the modal coordinates ``z`` of ``A``, each advanced exactly by ``exp(lambda h)`` per sample;
* the breathing crack enters as the rank-one force ``(E I)^2 xi(kappa)^3 / k_c * kappa V''``
  (Eqs. 14-15) on that linear system, integrated with second-order exponential
  Adams-Bashforth (ETD2) in a compiled loop of ``O(states)`` work per sample
  (:mod:`.crack_kernel`).

Speed, crack, eccentricity, load and sensor changes take effect at the next sample: the
physical state is kept and re-expressed on the new system.  The sensor models (noise,
runout, quantisation, keyphasor jitter) are in :mod:`.sensors`.

The stepper's state (modal coordinates, crack force, sensor chain) is one object,
:class:`RigSimulator`; the segment that prepares the kernel's operands is in :mod:`.segment`,
the scenario's schedule (tick grid, scheduled values, speed ramps) in :mod:`.schedule`.

Why ~700 lines: one concern, the stepper's state and its stepping, serial or deferred
(:class:`PendingBlock`: the same ``_step``, whose sensor and BTT calls ``_later`` either makes
now or queues); the parts with their own concern already live beside it (segment, schedule,
sensors, btt, the kernels).
"""

from __future__ import annotations

import dataclasses
import math
import sys
from typing import Callable, Iterator

import numpy as np

from bladerotor_ros.common.units import rad_s_to_rpm

from .btt import BttBlock, BttSensor, BttSettings, record_every_sample
from .btt import concatenate as btt_concatenate
from .config import RigConfig
from .crack_kernel import crack_kernel as _crack_kernel
from .crack_kernel import modal_rows as _modal_rows
from .results import GroundTruth, RotorSnapshot, SimulationResult
from .rotor import Rotor
from .schedule import ScenarioSchedule
from .segment import CRACK_SUBSTEPS, Segment, split_ri
from .sensors import SensorChain, SensorSettings

__all__ = ['CHANNELS', 'CHANNEL_UNITS', 'PendingBlock', 'SensorBlock', 'RigSimulator',
           'SimulationError', 'deferred_blocks', 'ground_truth', 'recorded_blocks',
           'recorded_length', 'simulate']

CHANNELS = ('x', 'y', 'torsion_angle', 'torsion_rate', 'shaft_angle', 'speed')
CHANNEL_UNITS = ('m', 'm', 'rad', 'rad/s', 'rad', 'rad/s')
TWO_PI = 2.0 * math.pi


class SimulationError(RuntimeError):
    """The state of the model became non-finite (diverging or invalid model)."""


@dataclasses.dataclass(frozen=True)
class SensorBlock:
    """Consecutive sensor samples, one row per sample, columns :data:`CHANNELS`.

    ``keyphasor_times_s`` holds the times (s) of the once-per-revolution keyphasor pulses
    that fell within the block (after the previous block's last sample, up to this block's
    last one), timing jitter included; ``btt`` the blade tip timing stream of the same span
    and its truth (:mod:`.btt`).
    """

    start_index: int
    sample_rate: float
    data: np.ndarray
    keyphasor_times_s: np.ndarray = dataclasses.field(default_factory=lambda: np.empty(0))
    btt: BttBlock = dataclasses.field(default_factory=BttBlock.empty)

    @property
    def t0(self) -> float:
        """Time of the first sample (s)."""
        return self.start_index / self.sample_rate

    @property
    def times(self) -> np.ndarray:
        """Sample times (s)."""
        return (self.start_index + np.arange(len(self.data))) / self.sample_rate

    def __len__(self) -> int:
        return len(self.data)

    x = property(lambda self: self.data[:, 0], doc='Probe displacement x, fixed frame (m).')
    y = property(lambda self: self.data[:, 1], doc='Probe displacement y, fixed frame (m).')
    torsion_angle = property(lambda self: self.data[:, 2], doc='Disk torsion angle (rad).')
    torsion_rate = property(lambda self: self.data[:, 3], doc='Disk torsion rate (rad/s).')
    shaft_angle = property(lambda self: self.data[:, 4], doc='Shaft angle in [0, 2 pi) (rad).')
    speed = property(lambda self: self.data[:, 5], doc='Shaft speed (rad/s).')


class PendingBlock:
    """A block stepped by :meth:`RigSimulator.step_deferred`, its sensors not applied yet.

    ``data`` holds the true channels (the physics) until :meth:`finish` runs the sensor
    chain and the blade tip timing over them, in the order the stepper met them, and
    returns the :class:`SensorBlock` that :meth:`RigSimulator.step` would have returned,
    bit for bit.  The blocks of one simulator must be finished in the order they were
    stepped, each once; :meth:`finish` may run in another thread than the stepping (it
    touches only the simulator's sensor chain and BTT, which the stepping leaves alone).
    """

    def __init__(self, start_index: int, sample_rate: float, data: np.ndarray,
                 ops: list) -> None:
        self.start_index, self.sample_rate, self.data = start_index, sample_rate, data
        self._ops = ops

    def finish(self) -> SensorBlock:
        """Apply the sensors; return the block (call once, in the order of the steps)."""
        ops, self._ops = self._ops, None
        if ops is None:
            raise RuntimeError('a PendingBlock is finished once')
        pulses, btt = [], BttBlock.empty()
        for kind, call, args in ops:
            result = call(*args)
            if kind == 'pulses':
                pulses.append(result)
            elif kind == 'btt':
                btt = result
        times = np.concatenate(pulses) if pulses else np.empty(0)
        return SensorBlock(self.start_index, self.sample_rate, self.data, times, btt)


def ground_truth(effective: RigConfig, sample_index: int, fs_hz: float,
                 open_fraction: float | None, scenario: str = '') -> GroundTruth:
    """Return the rig's true state at sample ``sample_index`` under ``effective``.

    ``effective`` is the configuration in force (the scenario's values applied),
    ``open_fraction`` the mean breathing opening of the crack over the last block (None:
    not known, e.g. a recorded dataset), taken only while a crack is present (0 otherwise),
    ``scenario`` the schedule string.  :meth:`RigSimulator.truth` and the replay of a
    dataset (``bladerotor replay``) build their ground truth here.
    """
    cfg = effective
    cracked = cfg.crack_depth_ratio > 0
    return GroundTruth(
        time_s=sample_index / fs_hz, sample_index=sample_index, speed_rpm=cfg.speed_rpm,
        crack_present=cracked, crack_depth_ratio=cfg.crack_depth_ratio,
        crack_blades=tuple(cfg.crack_blades) if cracked else (),
        crack_position=cfg.crack_position, eccentricity_m=cfg.eccentricity,
        mistuning=cfg.mistuning, seed=cfg.seed, vane_count=cfg.vane_count,
        blade_count=cfg.blade_count, probe_noise_m=cfg.probe_noise_m,
        probe_runout_m=cfg.probe_runout_m, torsion_noise_rad=cfg.torsion_noise_rad,
        keyphasor_jitter_s=cfg.keyphasor_jitter_s,
        crack_open_fraction=open_fraction if cracked else 0.0, scenario=scenario)


class RigSimulator:
    """Stateful stepper: ``step(n)`` returns the next ``n`` sensor samples.

    Starts at ``t = 0`` on the periodic steady state of the healthy rotor.  Deterministic for a
    given config and seed, and the sample stream does not depend on how it is cut into
    blocks.  See CONTRACT in doc/model.md for the channels.

    Parameters
    ----------
    config : RigConfig
    deferred : bool, optional
        Leave the sensor chain and the blade tip timing of each block to
        :meth:`PendingBlock.finish` (:meth:`step_deferred`), which may run in another thread
        while the next block is stepped; the stream is the same.  The BTT then needs the
        modal state of every sample of a cracked stretch (recorded by the kernel) instead
        of solving the arrivals from a small ring as the kernel goes: on one core slower.

    Examples
    --------
    >>> from bladerotor_ros.model.config import RigConfig
    >>> sim = RigSimulator(RigConfig({'vane_count': 7, 'blade_count': 5}))
    >>> block = sim.step(100)
    >>> block.data.shape, block.start_index, sim.sample_index
    ((100, 6), 0, 100)
    """

    def __init__(self, config: RigConfig, deferred: bool = False) -> None:
        self._deferred = bool(deferred)
        self._ops: list = []   # deferred: the sensor and BTT calls of the block being stepped
        self._base = config
        self._schedule = ScenarioSchedule()
        self._build(config)
        self.reset()

    # ------------------------------------------------------------------ public API
    @property
    def config(self) -> RigConfig:
        """The configuration given (without the scenario's scheduled values)."""
        return self._base

    @property
    def effective_config(self) -> RigConfig:
        """The configuration in force now (scenario values applied)."""
        return self._effective

    @property
    def sample_index(self) -> int:
        """Index of the next sample to be produced."""
        return self._index

    @property
    def time(self) -> float:
        """Time of the next sample (s)."""
        return self._index / self._fs

    @property
    def rotor(self) -> Rotor:
        """The assembled rotor model."""
        return self._rotor

    def reset(self) -> None:
        """Go back to ``t = 0`` (same seed, same stream)."""
        self._index = 0
        self._theta0, self._seg_index0 = 0.0, 0
        self._drive = []   # key frames of a runtime speed change (apply): none at the start
        self._schedule.configure(self._base, self._fs, rotor=self._rotor)
        self._effective = self._schedule.scheduled(self._base, 0.0)
        self._ops = []
        # the settings in force, as the stepping sees them (the chain's may lag: deferred)
        self._sensor_settings = SensorSettings.from_config(self._effective)
        self._btt_settings = BttSettings.from_config(self._effective)
        self._sensors = SensorChain(self._sensor_settings, self._base.seed, self._fs)
        self._sensors_seed_fs = (self._base.seed, self._fs)
        self._sensor_settings_due: SensorSettings | None = None
        self._btt = BttSensor(self._rotor, self._btt_settings, self._base.seed, self._fs)
        self._segment = self._new_segment(self._effective, 0)
        self._z = np.zeros(len(self._segment.e), dtype=complex)
        self._reset_crack_state()

    def apply(self, config: RigConfig) -> None:
        """Take a new configuration into use at the next sample.

        Non-structural changes keep the physical state; a structural change rebuilds the
        model and restarts it on its periodic steady state (time goes on).
        """
        structural = config.structural_change(self._base)
        if config.speed_rpm != self._base.speed_rpm and config.speed_ramp_rate > 0:
            # the drive reaches the new set point at its rate limit, from the speed now
            now_rpm = rad_s_to_rpm(float(self._speed_at(self._index)))
            span_s = abs(config.speed_rpm - now_rpm) / config.speed_ramp_rate
            self._drive = [(self.time, {'speed_rpm': now_rpm}),
                           (self.time + span_s, {'speed_rpm': config.speed_rpm})]
        elif config.speed_rpm != self._base.speed_rpm:
            self._drive = []
        self._base = config
        if structural:
            self._build(config)
        # a new scenario is not structural; the drive's ramp goes with a structural change too
        self._schedule.configure(config, self._fs, self._drive, self._rotor)
        effective = self._schedule.scheduled(config, self.time)
        if structural:
            self._effective = effective
            settings = SensorSettings.from_config(effective)
            btt = BttSettings.from_config(effective)
            if (config.seed, self._fs) != self._sensors_seed_fs:
                # a new seed or sample rate restarts the sensor streams
                self._sensors = SensorChain(settings, config.seed, self._fs)
                self._btt = BttSensor(self._rotor, btt, config.seed, self._fs)
                self._sensors_seed_fs = (config.seed, self._fs)
            self._sensor_settings, self._btt_settings = settings, btt
            self._later(None, self._sensors.update, settings)
            self._later(None, self._btt.update, btt)
            self._later(None, self._btt.rebuild, self._rotor)   # the state restarts
            self._start_segment_at(self._index, self._theta_at(self._index))
            self._segment = self._new_segment(effective, self._index)
            self._z = np.zeros(len(self._segment.e), dtype=complex)
            self._reset_crack_state()
        else:
            self._switch(effective)
            self._take_sensor_settings()

    def step(self, n: int) -> SensorBlock:
        """Return the next ``n`` samples as a :class:`SensorBlock`.

        Raises
        ------
        SimulationError
            If the state becomes non-finite.
        """
        if self._deferred:
            return self.step_deferred(n).finish()
        return self._step(n)

    def step_deferred(self, n: int) -> PendingBlock:
        """Step the next ``n`` samples; their sensors run in :meth:`PendingBlock.finish`.

        Only for a simulator made with ``deferred=True``.  :meth:`PendingBlock.finish`,
        called in order (in any thread), returns what :meth:`step` would have; the next
        blocks may be stepped before.

        Raises
        ------
        SimulationError
            If the state becomes non-finite.
        """
        if not self._deferred:
            raise RuntimeError('step_deferred needs RigSimulator(config, deferred=True)')
        return self._step(n)

    def _later(self, kind: str | None, call: Callable, *args):
        """Call ``call(*args)`` now (serial), or queue it for :meth:`PendingBlock.finish`.

        ``kind`` says what finish does with the result: ``'pulses'`` (keyphasor times),
        ``'btt'`` (the block's BTT), None (nothing).  Returns the result, None if queued.
        """
        if not self._deferred:
            return call(*args)
        self._ops.append((kind, call, args))
        return None

    def _step(self, n: int):
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 0:
            raise ValueError(f'n={n!r} must be an integer >= 0')
        n = int(n)
        start = self._index
        out = np.empty((n, len(CHANNELS)))
        pulses = []
        done = measured = 0   # out[:measured] has been through the sensor chain
        open_sum = np.zeros(len(self._segment.cracks))
        while done < n:
            next_tick = self._schedule.next_tick(self._index)
            count = min(n - done, next_tick - self._index)
            open_sum = self._run(out[done:done + count], open_sum)
            done += count
            self._index += count
            if self._index == next_tick:
                self._on_tick()
                if self._sensor_settings_due is not None:
                    # the samples so far through the old sensor settings, then the new ones
                    pulses.append(self._later('pulses', self._sensors.measure,
                                              out[measured:done], start + measured))
                    measured = done
                    self._take_sensor_settings()
        # the sensor chain runs once over the samples since the last change of its settings:
        # per segment it cost 0.2 ms, 10 times a second in a ramp (the same values bit for bit)
        pulses.append(self._later('pulses', self._sensors.measure, out[measured:],
                                  start + measured))
        if n and len(open_sum) == len(self._segment.cracks) and len(open_sum):
            self._open_fraction = open_sum / n
        # deferred: the true channels (the sensors keep them finite, or non-finite, alike)
        if not (np.all(np.isfinite(out)) and np.all(np.isfinite(self._z))):
            raise SimulationError(
                f'the model state became non-finite between t={start / self._fs:.6f} s and '
                f't={self._index / self._fs:.6f} s; check the parameters '
                f'(speed_rpm={self._effective.speed_rpm!r}, '
                f'crack_depth_ratio={self._effective.crack_depth_ratio!r})')
        if self._deferred:
            self._later('btt', self._btt.take)
            ops, self._ops = self._ops, []
            return PendingBlock(start, self._fs, out, ops)
        times = np.concatenate(pulses) if pulses else np.empty(0)
        return SensorBlock(start, self._fs, out, times, self._btt.take())

    def truth(self) -> GroundTruth:
        """Return the rig's true state now (for scoring diagnosis software)."""
        cracked = self._effective.crack_depth_ratio > 0
        return ground_truth(self._effective, self.sample_index, self._fs,
                            float(np.mean(self._open_fraction)) if cracked else 0.0,
                            self.config.scenario)

    def snapshot(self) -> RotorSnapshot:
        """Return the current physical state for a 3D view (fixed frame, SI)."""
        theta = self._theta_at(self._index)
        q = self._physical_state()[:self._rotor.n_dof]
        cx, cy = self._rotor.disk_rows @ q
        c, s = math.cos(theta), math.sin(theta)
        return RotorSnapshot(
            blade_tip_deflection_m=self._rotor.tip_rows @ q,
            disk_center_m=np.array([c * cx - s * cy, s * cx + c * cy]),
            shaft_angle_rad=theta % TWO_PI,
            torsion_angle_rad=float(self._rotor.torsion_row @ q),
            cracked_blades=tuple(self._effective.crack_blades)
            if self._effective.crack_depth_ratio > 0 else (),
            blade_angles_rad=(theta + np.array([b.angle for b in self._rotor.blades])) % TWO_PI)

    # ------------------------------------------------------------------ internals
    def _build(self, config: RigConfig) -> None:
        """Assemble the rotor model of ``config`` (the schedule is configured by the caller)."""
        self._rotor = Rotor.from_config(config)
        self._fs = config.sample_rate

    def _theta_at(self, index):
        """Return the shaft angle (rad) at sample ``index`` (may be fractional or an array).

        Within a segment the speed is linear in time (smooth ramps), the angle quadratic.
        """
        seg = self._segment
        tau = (index - self._seg_index0) / self._fs
        return self._theta0 + (seg.omega0 + 0.5 * seg.alpha * tau) * tau

    def _from_mid(self, index):
        """Return the time (s) of sample ``index`` from the current segment's middle."""
        return (index - self._seg_index0) / self._fs - self._segment.t_mid

    def _speed_at(self, index):
        """Return the shaft speed (rad/s) at sample ``index`` (scalar or array)."""
        seg = self._segment
        return seg.omega0 + seg.alpha * (index - self._seg_index0) / self._fs

    def _new_segment(self, effective: RigConfig, index: int) -> Segment:
        nxt = self._schedule.next_tick(index)
        ramp = self._schedule.ramp_rate(effective, index, self._base.speed_rpm)
        return Segment(self._rotor, effective, 1.0 / self._fs, ramp, (nxt - index) / self._fs)

    def _start_segment_at(self, index: int, theta: float) -> None:
        self._z = self._modal_state()
        self._theta0, self._seg_index0 = theta % TWO_PI, index

    @property
    def _stepped(self) -> bool:
        """Whether the segment advances ``_z`` sample by sample (cracked, or a ramp's)."""
        return bool(self._segment.cracks) or self._segment.alpha != 0.0

    def _modal_state(self) -> np.ndarray:
        """Return the modal deviation from the periodic solution at the current sample.

        A cracked segment or a ramp's advances ``_z`` sample by sample (the same products
        whatever the block cuts); a healthy one at a constant speed keeps ``_z`` at its
        start and evaluates ``e**k`` from there (its ``_z`` may decay for minutes, into
        subnormal numbers that a product per sample would crawl through), so that its
        samples do not depend on how the segment is cut into blocks either.
        """
        if self._stepped:
            return self._z
        z = self._z * np.exp(self._segment.lam_h * (self._index - self._seg_index0))
        z[np.abs(z) < 1e-300] = 0.0
        return z

    def _physical_state(self) -> np.ndarray:
        theta = self._theta_at(self._index)
        seg = self._segment
        return seg.particular_state(theta, self._from_mid(self._index)) + np.real(
            np.einsum('mn,n->m', seg.vec, self._modal_state()))

    def _switch(self, effective: RigConfig) -> None:
        """Re-express the current physical state on the system of ``effective``."""
        old = self._segment
        theta = self._theta_at(self._index)
        seg = self._new_segment(effective, self._index)   # depends on the index alone
        band = old.band
        if (old.alpha and seg.alpha and band is not None and seg.band is band
                and band.partner is not None
                and np.array_equal(seg.kept_modes, old.kept_modes)):
            # two segments of a ramp's band share its modes V, W = V^-1: the state x =
            # Re(V (p_old + z^)) (p the periodic part, z^ the kept coordinates weighted, 2
            # per pair) is W x = (a + conj(a[partner])) / 2 on them, so the new deviation is
            # z + (d + conj(d[partner])) / 2 on the kept modes, d = p_old - p_new, without
            # forming x (five products of the 2n states fewer per update)
            d = (old.periodic_modal(theta, self._from_mid(self._index))
                 - seg.periodic_modal(theta, -seg.t_mid))
            kept = seg.kept_modes
            pair = band.partner[kept]
            z = self._z + 0.5 * (d[kept] + np.conj(d[pair]))
            real = pair == kept
            if np.any(real):
                z[real] = z[real].real
            self._start_segment_at(self._index, theta)
            self._z = z
        else:
            x = self._physical_state()
            self._start_segment_at(self._index, theta)
            self._z = np.einsum('mn,n->m', seg.vec_inv,
                                x - seg.particular_state(theta, -seg.t_mid))
        self._segment, self._effective = seg, effective
        settings = SensorSettings.from_config(effective)
        if settings != self._sensor_settings:
            self._sensor_settings_due = settings  # taken into use by step or apply
        btt = BttSettings.from_config(effective)
        if btt != self._btt_settings:
            self._btt_settings = btt
            self._later(None, self._btt.update, btt)
        self._reset_crack_state()

    def _take_sensor_settings(self) -> None:
        """Take the sensor settings of the last switch into use (if they changed)."""
        if self._sensor_settings_due is not None:
            self._sensor_settings = self._sensor_settings_due
            self._later(None, self._sensors.update, self._sensor_settings_due)
            self._sensor_settings_due = None

    def _on_tick(self) -> None:
        """Scenario grid point: apply scheduled values, else re-wrap the angle origin.

        Both happen at fixed sample indices, so the stream stays independent of block cuts.
        """
        effective = self._schedule.scheduled(self._base, self.time)
        if effective != self._effective or self._segment.alpha or \
                self._schedule.ramp_rate(effective, self._index, self._base.speed_rpm):
            self._switch(effective)
        else:
            self._start_segment_at(self._index, self._theta_at(self._index))

    def _reset_crack_state(self) -> None:
        """Forget the crack state: the crack force is recomputed at the next sample."""
        nc = len(self._segment.cracks)
        self._u = np.zeros(nc)
        self._u_valid = False
        self._open_fraction = np.full(nc, np.nan)  # unknown until a cracked step

    def _run(self, out: np.ndarray, open_sum: np.ndarray) -> np.ndarray:
        """Fill ``out`` (count, 6) from the current segment, advancing the state."""
        seg = self._segment
        count = len(out)
        theta = self._theta_at(np.arange(self._index, self._index + count))
        speed = self._speed_at(self._index + np.arange(count))
        # the samples whose state the BTT needs (none in the periodic state); deferred: the
        # BTT plans and solves in PendingBlock.finish, from every sample's state (solve_recorded)
        periodic = not self._stepped and not np.any(self._z)
        btt_at = None if self._deferred else self._btt.plan(theta, speed, periodic)
        states = None
        if self._stepped:
            # the crack's sub-steps; a healthy ramp's segment steps its free response once
            # per sample in the same loop (5x cheaper than the vectorised path below, whose
            # per-sample harmonic sums and exponentials made a healthy run-up 6x slower than
            # steady running: benchmarks/bench_physics.py)
            sub = CRACK_SUBSTEPS if seg.cracks else 1
            if len(open_sum) != len(seg.cracks):
                open_sum = np.zeros(len(seg.cracks))
            z = split_ri(self._z)
            angle = np.array([self._theta0, seg.omega0, seg.alpha, 1.0 / (self._fs * sub),
                              seg.t_mid])
            if self._deferred:
                btt_at = np.arange(count, dtype=np.int64)
                z_btt, btt_args = record_every_sample(count, len(self._z))
                states = z_btt
            else:
                # the BTT's states (a ring) and arguments: its arrivals are solved in the loop
                z_btt, btt_args = self._btt.kernel_args(seg, len(self._z),
                                                        self._from_mid(self._index))
            _crack_kernel(z, self._u, self._u_valid,
                          seg.e_sub_ri if seg.cracks else seg.e_ri, seg.w_a_ri, seg.w_b_ri,
                          seg.gamma, seg.beta, seg.c_kappa_ri, seg.c_kappa_e_ri, seg.c_out_ri,
                          seg.p_kappa_ri, seg.p_out_ri, seg.p_kappa_slope_ri,
                          seg.p_out_slope_ri, seg.p_kappa_curv_ri, seg.p_out_curv_ri, angle,
                          (self._index - self._seg_index0) * sub, seg.vane_count, seg.kc_inv,
                          seg.sigma_d, seg.e_mod, seg.top, seg.tip, sub, out, open_sum,
                          btt_at, z_btt, btt_args)
            self._z = z[0] + 1j * z[1]
            self._u_valid = True
        else:
            y_p = seg.particular_rows(theta)[:4]   # a constant speed: no ramp terms
            if np.any(self._z):  # the state at the segment's start (_modal_state)
                k0 = self._index - self._seg_index0
                rows = np.empty((len(seg.c_out_modal), count))
                _modal_rows(self._z, seg.lam_h, seg.c_out_modal, k0, rows)
                rot = (y_p + rows).T
                # the modal state at the samples the BTT needs (exact powers: a function of
                # the sample index alone, whatever the block cuts)
                if self._deferred:
                    states = (self._z.copy(), k0)
                else:
                    z_btt = seg.modal_states(self._z, k0 + btt_at)
            else:
                rot = y_p.T
                z_btt = None   # the periodic state: no modal part
            # rotating frame (xi, eta) -> fixed frame (x, y)
            c, s = np.cos(theta), np.sin(theta)
            out[:, 0] = c * rot[:, 0] - s * rot[:, 1]
            out[:, 1] = s * rot[:, 0] + c * rot[:, 1]
            out[:, 2:4] = rot[:, 2:4]
        if self._deferred:
            self._later(None, self._btt.solve_recorded, self._index, theta, speed, periodic,
                        seg, states, self._from_mid(self._index))
        else:
            self._btt.solve(self._index, seg, z_btt, self._from_mid(self._index))
        out[:, 4] = np.mod(theta, TWO_PI)
        out[:, 5] = speed
        return open_sum


def simulate(config: RigConfig, duration_s: float, settle_s: float = 0.0,
             progress: Callable[[float], None] | None = None,
             block_s: float = 1.0) -> SimulationResult:
    """Run the rig offline and return its channels as arrays.

    Parameters
    ----------
    config : RigConfig
    duration_s : float
        Length of the returned record (s), > 0.
    settle_s : float, optional
        Simulated first and discarded (s), >= 0, so that transients have decayed.
    progress : callable, optional
        Called with the fraction done after each block.
    block_s : float, optional
        Internal block length (s); the result does not depend on it.

    Returns
    -------
    SimulationResult
        ``time_s`` (from ``settle_s``), ``x_m``, ``y_m``, ``torsion_angle_rad``,
        ``torsion_rate_rad_s``, ``shaft_angle_rad``, ``speed_rad_s``, ``sample_rate_hz``,
        ``keyphasor_times_s`` (s, the jittered pulses after the last discarded sample);
        as a mapping, the .npz names (``t``, ``x``, ``y``, ``torsion``, ..., ``fs``).
    """
    chunks, pulses, btt = [], [], []
    for _, data, times, events in recorded_blocks(config, duration_s, settle_s, progress,
                                                  block_s):
        chunks.append(data)
        pulses.append(times)
        btt.append(events)
    data = np.concatenate(chunks)
    fs = config.sample_rate
    t = (int(round(settle_s * fs)) + np.arange(len(data))) / fs
    return SimulationResult(time_s=t, x_m=data[:, 0], y_m=data[:, 1],
                            torsion_angle_rad=data[:, 2], torsion_rate_rad_s=data[:, 3],
                            shaft_angle_rad=data[:, 4], speed_rad_s=data[:, 5],
                            sample_rate_hz=fs, keyphasor_times_s=np.concatenate(pulses),
                            **btt_concatenate(btt).records())


def recorded_length(sample_rate: float, duration_s: float) -> int:
    """Return the number of samples :func:`recorded_blocks` yields for ``duration_s``."""
    return int(round(duration_s * sample_rate))


def recorded_blocks(config: RigConfig, duration_s: float, settle_s: float = 0.0,
                    progress: Callable[[float], None] | None = None, block_s: float = 1.0
                    ) -> Iterator[tuple[int, np.ndarray, np.ndarray, BttBlock]]:
    """Yield the record of an offline run block by block (what :func:`simulate` returns).

    Parameters are those of :func:`simulate`.  Yields ``(first_index, data, pulse_times_s,
    btt)``: the index of the block's first recorded sample, its rows after the ``settle_s``
    discarded samples (columns :data:`CHANNELS`), its keyphasor pulse times (s) at or
    after the last discarded sample and its blade tip timing block (:mod:`.btt`) from the
    same time on.  Memory does not grow with ``duration_s``.

    Raises
    ------
    ValueError
        If ``duration_s`` is not > 0 or ``settle_s`` not >= 0 (both finite).
    """
    sim, n_settle, n_total, block = _offline_run(config, duration_s, settle_s, block_s)
    while sim.sample_index < n_total:
        record = _recorded(sim.step(min(block, n_total - sim.sample_index)), n_settle)
        if record is not None:
            yield record
        if progress is not None:
            progress(sim.sample_index / n_total)


def deferred_blocks(config: RigConfig, duration_s: float, settle_s: float = 0.0,
                    progress: Callable[[float], None] | None = None, block_s: float = 1.0
                    ) -> Iterator[Callable[[], tuple | None]]:
    """Step an offline run block by block; yield for each block a ``finish`` callable.

    :func:`recorded_blocks` in two parts: the stepping here (:meth:`RigSimulator.step_deferred`)
    and each block's sensor chain and blade tip timing in its ``finish()``, which returns
    what :func:`recorded_blocks` yields for the block (the same values, bit for bit), None
    for a block within the settling.  Call the ``finish`` callables in their order, each
    once, in one thread (any), while the next blocks are stepped if wished: what a pipeline
    over two cores needs (``bladerotor simulate``).  Parameters and errors are those of
    :func:`recorded_blocks` (a :class:`SimulationError` raised here, by the stepping).
    """
    sim, n_settle, n_total, block = _offline_run(config, duration_s, settle_s, block_s,
                                                 deferred=True)
    while sim.sample_index < n_total:
        pending = sim.step_deferred(min(block, n_total - sim.sample_index))
        yield lambda pending=pending: _recorded(pending.finish(), n_settle)
        if progress is not None:
            progress(sim.sample_index / n_total)


def _offline_run(config: RigConfig, duration_s: float, settle_s: float, block_s: float,
                 deferred: bool = False) -> tuple[RigSimulator, int, int, int]:
    """Return the simulator, settling and total sample counts and block length of a run."""
    if not (duration_s > 0 and math.isfinite(duration_s)):
        raise ValueError(f'duration_s={duration_s!r} must be > 0 (s)')
    if not (settle_s >= 0 and math.isfinite(settle_s)):
        raise ValueError(f'settle_s={settle_s!r} must be >= 0 (s)')
    fs = config.sample_rate
    n_settle = int(round(settle_s * fs))
    return (RigSimulator(config, deferred), n_settle,
            n_settle + recorded_length(fs, duration_s), max(1, int(round(block_s * fs))))


def _recorded(b: SensorBlock, n_settle: int) -> tuple | None:
    """Return a block's record after the ``n_settle`` discarded samples (None: all of it)."""
    keep = max(0, n_settle - b.start_index)
    if keep >= len(b):
        return None
    times = b.keyphasor_times_s
    t0 = (n_settle - 1) / b.sample_rate
    btt = b.btt.since(t0) if b.start_index < n_settle else b.btt
    return b.start_index + keep, b.data[keep:], times[times >= t0], btt


def stderr_progress(label: str = 'simulate') -> Callable[[float], None]:
    """Return a progress callback that prints a percentage line on stderr."""
    def report(fraction: float) -> None:
        print(f'\r{label}: {100.0 * fraction:5.1f} %', end='' if fraction < 1 else '\n',
              file=sys.stderr, flush=True)
    return report
