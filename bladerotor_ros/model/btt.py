# Copyright 2026 The bladerotor_ros authors
# Licensed under the Apache License, Version 2.0 (see package.xml).
"""Blade tip timing (BTT): casing probes that time each blade tip's arrival (doc/sensors.md).

A blade tip arrives at a probe when its angular position in the casing frame,

    phi_b(t) = theta(t) + alpha_b + s_b(t) / R,

passes the probe's angle ``psi_p``.  ``theta`` is the shaft angle, ``alpha_b`` the blade's
nominal angle on the disk, ``R`` the tip radius (``disk_outer_radius + blade_length``) and
``s_b`` the tangential tip displacement that the probe sees, the sum of four parts, each
linear in the model's coordinates ``q`` (:meth:`~.rotor.Rotor.tip_displacement_rows`):

* ``bending_m``: the blade's bending in the disk plane, ``v cos(beta)``;
* ``axial_m``: the tip's axial motion (the bending's ``v sin(beta)`` and the disk's tilt)
  seen through the setting angle: the probe looks at the tip chord where it crosses the
  probe's axial station, and a chord at setting angle ``beta`` that moves axially by ``w``
  crosses that station ``w tan(beta)`` further on.  So bending alone is seen as
  ``v cos(beta) + v sin(beta) tan(beta) = v / cos(beta)``.  Modelled for
  ``cos(beta) >= 0.01``; closer to 90 degrees the chord is tangential, the probe sees the
  blade's edge and the axial term is 0;
* ``torsion_m``: the disk's torsion angle times ``R``;
* ``lateral_m``: the disk centre's motion projected on the tip's tangent.

Each arrival is solved between two samples: ``f(t) = phi_b(t) - psi_p`` is known with its
derivative ``Omega + s_b' / R`` at both samples (the rows are evaluated on the state ``[q,
q']``), and the root of the cubic Hermite interpolant of ``f`` is found by Newton's
iteration.  The shaft angle is quadratic in time within a segment (the stepper's ramps), and
a cubic Hermite interpolant reproduces it exactly, so the only interpolation error is that
of the deflection, ``~ (omega h)^4 / 384`` of a vibration at ``omega`` (5e-6 of the vane-passing
response at the defaults; linear interpolation would be ``(omega h)^2 / 8``, 0.5 %).  The
rows are evaluated only at the samples next to an expected arrival (within
``window`` of the undeflected blade), so the cost follows the number of arrivals; the walk
to the crossing evaluates the seen displacement and its rate only (two rows), the parts one
row each at the root.  Where the crack kernel steps the state, it solves the arrivals as it
goes from a small ring of the last states (:meth:`BttSensor.kernel_args`).

The once-per-revolution reference (OPR) of the BTT system fires when ``theta`` passes 0,
solved the same way (exact).  The sensor model then adds (in this order) arrival-time noise,
missed and spurious pulses, OPR jitter and the counter's quantisation; the probes really sit
at their nominal angle plus an installation error drawn once per probe from the seed.  The
stream never says which blade arrived; the truth does.

One module of ~750 lines for one concern, the BTT sensor: its records (settings, truth,
block) and :class:`BttSensor`, which plans the crossings, hands the compiled loops of
:mod:`.btt_kernel` their arguments and applies the sensor model to the roots; the loops
themselves live in btt_kernel.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, Sequence

import numpy as np

from .btt_kernel import (
    angle_crossings,
    measure_events,
    periodic_arrivals,
    plan_windows,
    rows_of_all,
    solve_arrivals,
    window_scratch,
)

__all__ = ['BTT_PARAMETER_NAMES', 'BttBlock', 'BttSensor', 'BttSettings', 'BttTruth',
           'KERNEL_BATCH', 'MAX_PROBES', 'PARTS', 'RECORDS', 'concatenate', 'record_every_sample',
           'seen_tip_rows', 'tip_radius_m']

TWO_PI = 2.0 * math.pi
#: Most casing probes of the BTT system.
MAX_PROBES = 16
#: RigConfig names that :class:`BttSettings` reads.
BTT_PARAMETER_NAMES = ('btt_probe_angles_rad', 'btt_clock_hz', 'btt_arrival_noise_s',
                       'btt_opr_jitter_s', 'btt_probe_angle_error_rad',
                       'btt_missed_pulse_fraction', 'btt_spurious_pulse_rate_hz')
#: The parts of the seen tangential tip displacement, in the order of the rows.
PARTS = ('bending_m', 'axial_m', 'torsion_m', 'lateral_m')
#: Smallest half-width of the search window around an undeflected blade (m of tip travel);
#: the window is 4x the largest displacement seen so far when that is larger.
MIN_WINDOW_M = 1e-3
#: Largest shaft rotation per sample (rad) at which arrivals are solved; above it a blade
#: passes a probe in fewer than 8 samples per revolution and no arrival is given.
MAX_ANGLE_STEP = math.pi / 4
_NO_Z = np.zeros((1, 2, 1))
_NO_CARRY = np.zeros((1, 1))
_NO_SLOPE = np.zeros((0, 1, 2, 1))   # no slope rows: a constant speed
_ROW0 = np.zeros(1, np.int64)
_NO_WINDOWS = (np.empty(0), np.empty(0, np.int64), np.empty(0, np.int64), np.empty(0, np.int64))
#: Records of the crack kernel's state ring between two calls of its BTT solve
#: (:meth:`BttSensor.kernel_args`).
KERNEL_BATCH = 32
_OPR_ANGLE = np.zeros(1)     # the BTT's once-per-revolution reference: theta passes 0
# sub-streams of SeedSequence([seed, k]); 1-4 are the mistuning and sensors.py
_NOISE_STREAM, _OPR_STREAM, _ANGLE_STREAM, _MISSED_STREAM, _SPURIOUS_STREAM = 5, 6, 7, 8, 9


def _rows_ri(rows: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    """Return complex rows (B * R, K) as the kernels' contiguous ``[re, im]`` (B, R, 2, K)."""
    rows = rows.reshape(shape + (-1,))
    return np.ascontiguousarray(np.stack((rows.real, rows.imag), axis=2))


def record_every_sample(count: int, n_modes: int) -> tuple[np.ndarray, tuple]:
    """Return a record of the modal state at every sample and crack-kernel BTT arguments.

    For a stepper that leaves the arrivals to :meth:`BttSensor.solve_recorded` (in another
    thread, later): the crack kernel fills the record ``(count, 2, n_modes)`` (``[re, im]``)
    and solves nothing (no windows).  The arguments have the types of
    :meth:`BttSensor.kernel_args`' (the same compiled kernel, no new specialisation).
    """
    rows = 2 * len(PARTS) + 2
    states = np.empty((count, 2, n_modes))
    p_rows = np.zeros((1, rows, 2, 1))
    out = (np.empty(0), np.empty(0, np.int64), np.empty(0), np.empty((0, len(PARTS))))
    state = np.array([0, 0, 0, max(count, 1)], np.int64)   # one call of solve_ready at the end
    args = (np.zeros(1), np.zeros(1), 0, np.zeros((1, rows)), *_NO_WINDOWS, np.zeros(1), 1,
            1.0, 1.0, p_rows, _NO_SLOPE, _NO_SLOPE, 0.0, 1.0, np.zeros((1, rows, 2, n_modes)),
            1, _ROW0, out, state, np.zeros(1), window_scratch(p_rows, states), True)
    return states, args


@dataclasses.dataclass(frozen=True)
class BttSettings:
    """The BTT parameters of a :class:`~.config.RigConfig` (SI units)."""

    btt_probe_angles_rad: tuple[float, ...] = (0.0,)
    btt_clock_hz: float = 0.0
    btt_arrival_noise_s: float = 0.0
    btt_opr_jitter_s: float = 0.0
    btt_probe_angle_error_rad: float = 0.0
    btt_missed_pulse_fraction: float = 0.0
    btt_spurious_pulse_rate_hz: float = 0.0

    @classmethod
    def from_config(cls, config: Any) -> 'BttSettings':
        """Return the BTT settings of ``config`` (any object with the attributes)."""
        values = {name: getattr(config, name) for name in BTT_PARAMETER_NAMES}
        values['btt_probe_angles_rad'] = tuple(values['btt_probe_angles_rad'])
        return cls(**values)


@dataclasses.dataclass(frozen=True)
class BttTruth:
    """What really arrived: one entry per physical arrival, sorted by time.

    ``deflection_m`` is the seen tangential tip displacement at the arrival (m, positive in
    the direction of rotation: a positive one arrives early), exactly the one that gives
    ``time_s``; the parts :data:`PARTS` are interpolated between the two samples like it
    (cubic Hermite on their values and rates), so they add up to it.  ``missed`` marks the
    arrivals that the sensor did not report.
    ``opr_times_s`` are the exact once-per-revolution times (no jitter).
    """

    time_s: np.ndarray
    probe: np.ndarray
    blade: np.ndarray
    deflection_m: np.ndarray
    bending_m: np.ndarray
    axial_m: np.ndarray
    torsion_m: np.ndarray
    lateral_m: np.ndarray
    missed: np.ndarray
    opr_times_s: np.ndarray

    def __len__(self) -> int:
        return len(self.time_s)


@dataclasses.dataclass(frozen=True)
class BttBlock:
    """The BTT stream of a block, and its truth.

    ``arrival_times_s`` (s, sorted) and ``arrival_probes`` (probe index) are what the BTT
    system measures: no blade index.  ``opr_times_s`` (s) are its once-per-revolution
    reference pulses.  ``truth`` is for scoring only.
    """

    arrival_times_s: np.ndarray
    arrival_probes: np.ndarray
    opr_times_s: np.ndarray
    truth: BttTruth

    @classmethod
    def empty(cls) -> 'BttBlock':
        """Return a block with no arrival."""
        return concatenate([])

    def __len__(self) -> int:
        return len(self.arrival_times_s)

    def since(self, t0_s: float) -> 'BttBlock':
        """Return the events at or after ``t0_s`` (s).

        The stream's by their measured times, the truth's by the exact ones (an arrival
        within the noise of ``t0_s`` can be kept in one and not the other).
        """
        truth = self.truth
        keep = truth.time_s >= t0_s
        return BttBlock(
            self.arrival_times_s[self.arrival_times_s >= t0_s],
            self.arrival_probes[self.arrival_times_s >= t0_s],
            self.opr_times_s[self.opr_times_s >= t0_s],
            BttTruth(**{f.name: getattr(truth, f.name)[keep] for f in
                        dataclasses.fields(BttTruth) if f.name != 'opr_times_s'},
                     opr_times_s=truth.opr_times_s[truth.opr_times_s >= t0_s]))

    def records(self) -> dict[str, np.ndarray]:
        """Return the block as plain arrays under their record names (:data:`RECORDS`)."""
        truth = self.truth
        out = {'arrival_times_s': self.arrival_times_s, 'arrival_probes': self.arrival_probes,
               'opr_times_s': self.opr_times_s}
        out.update({f'btt_truth_{f.name}': getattr(truth, f.name)
                    for f in dataclasses.fields(BttTruth)})
        return out


#: The BTT records of a block (:meth:`BttBlock.records`), names and dtypes: the stream, then
#: the truth (``btt_truth_`` + the :class:`BttTruth` field).  Plain arrays in SI units.
RECORDS: dict[str, str] = {
    'arrival_times_s': '<f8', 'arrival_probes': '<i8', 'opr_times_s': '<f8',
    'btt_truth_time_s': '<f8', 'btt_truth_probe': '<i8', 'btt_truth_blade': '<i8',
    'btt_truth_deflection_m': '<f8', 'btt_truth_bending_m': '<f8', 'btt_truth_axial_m': '<f8',
    'btt_truth_torsion_m': '<f8', 'btt_truth_lateral_m': '<f8', 'btt_truth_missed': '|b1',
    'btt_truth_opr_times_s': '<f8'}


def concatenate(blocks: Sequence[BttBlock]) -> BttBlock:
    """Return the blocks one after the other as one block."""
    def cat(values, dtype=float):
        values = list(values)
        return np.concatenate(values).astype(dtype) if values else np.empty(0, dtype)
    truth = BttTruth(**{f.name: cat((getattr(b.truth, f.name) for b in blocks),
                                    _TRUTH_DTYPES.get(f.name, float))
                        for f in dataclasses.fields(BttTruth)})
    return BttBlock(cat(b.arrival_times_s for b in blocks),
                    cat((b.arrival_probes for b in blocks), np.intp),
                    cat(b.opr_times_s for b in blocks), truth)


_TRUTH_DTYPES = {'probe': np.intp, 'blade': np.intp, 'missed': bool}


def tip_radius_m(config: Any) -> float:
    """Return the blade tip radius ``R`` (m) of a :class:`~.config.RigConfig`."""
    return float(config.disk_outer_radius + config.blade_length)


def seen_tip_rows(rotor: Any) -> np.ndarray:
    """Return the rows (N_d, 4, n) mapping q to the parts :data:`PARTS` of each blade (m)."""
    full = rotor.tip_displacement_rows()                           # (N_d, 3, n)
    rows = np.zeros((len(rotor.blades), len(PARTS), rotor.n_dof))
    for i, blade in enumerate(rotor.blades):
        e_r, e_t, _ = blade.directions
        beta = blade.setting_angle
        radius = blade.root_radius + blade.length
        stagger = math.tan(beta) if math.cos(beta) >= 0.01 else 0.0
        rows[i, 0] = math.cos(beta) * rotor.tip_rows[i]
        rows[i, 1] = stagger * full[i, 2]
        rows[i, 2] = radius * rotor.torsion_row
        rows[i, 3] = e_t[0] * rotor.disk_rows[0] + e_t[1] * rotor.disk_rows[1]
    return rows


class _Draws:
    """One random stream's numbers, drawn ahead in chunks (the same sequence as one by one).

    ``numpy.random.Generator`` draws a sequence the same whatever the sizes it is asked
    for, so a chunk of :data:`_CHUNK` costs one call instead of one per stretch.
    """

    def __init__(self, rng: np.random.Generator, normal: bool) -> None:
        self._draw = rng.standard_normal if normal else rng.random
        self._buffer = np.empty(0)
        self._next = 0

    def take(self, n: int) -> np.ndarray:
        """Return the next ``n`` numbers of the stream."""
        i = self._next
        if i + n > len(self._buffer):
            self._buffer = np.concatenate((self._buffer[i:], self._draw(max(_CHUNK, n))))
            i = 0
        self._next = i + n
        return self._buffer[i:i + n]


#: Numbers per draw of a :class:`_Draws` stream.
_CHUNK = 4096


class BttSensor:
    """The BTT system of the rig: arrivals and OPR pulses, stretch of samples by stretch.

    The stepper calls :meth:`plan` with the shaft angle and speed of a stretch of samples
    (one segment), evaluates the model's state at the offsets it returns, hands those to
    :meth:`solve`, and at the end of a block takes the block's stream with :meth:`take`.
    Deterministic for a seed and independent of how the stream is cut into blocks: every
    random number is drawn per arrival (or pulse) in time order from its own stream.

    Parameters
    ----------
    rotor : Rotor
    settings : BttSettings
    seed : int
    fs_hz : float
        Sample rate (Hz).
    """

    def __init__(self, rotor: Any, settings: BttSettings, seed: int, fs_hz: float) -> None:
        self._seed, self._fs = seed, fs_hz
        self._unit_angle_errors = np.random.default_rng(
            np.random.SeedSequence([seed, _ANGLE_STREAM])).standard_normal(MAX_PROBES)
        self._settings = settings
        self._spurious_next: np.ndarray | None = None
        self._segment_rows: tuple | None = None
        self._rows_on_modes: tuple | None = None    # modes, the rows on them, on the kept ones
        self.rebuild(rotor)
        self.reset()

    @property
    def settings(self) -> BttSettings:
        """The settings in force."""
        return self._settings

    @property
    def tip_radius_m(self) -> float:
        """Tip radius ``R`` (m)."""
        return self._radius

    @property
    def probe_angles_rad(self) -> np.ndarray:
        """Where the probes really are (rad): nominal angle + installation error."""
        return self._psi.copy()

    def rebuild(self, rotor: Any) -> None:
        """Take a new rotor (a structural change): its rows; the state restarts."""
        self._rows_q = seen_tip_rows(rotor)                          # (B, 4, n)
        self._n = rotor.n_dof
        self._alpha = np.array([b.angle for b in rotor.blades])
        self._radius = rotor.blades[0].root_radius + rotor.blades[0].length
        self._segment_rows = None
        self._rows_on_modes = None
        self._periodic_cache = None
        self._carry = None
        self.update(self._settings)

    def update(self, settings: BttSettings) -> None:
        """Take ``settings`` into use at the next sample."""
        self._settings = settings
        nominal = np.asarray(settings.btt_probe_angles_rad, dtype=float)
        self._psi = nominal + settings.btt_probe_angle_error_rad * \
            self._unit_angle_errors[:len(nominal)]
        self._targets = np.mod(self._psi[None, :] - self._alpha[:, None], TWO_PI)  # (B, P)
        self._predicted = np.zeros(self._targets.size)   # last displacement per pair (m)
        if self._spurious_next is not None and len(self._spurious_next) != len(nominal):
            self._spurious_next = None

    def reset(self) -> None:
        """Restart the state and every random stream (same seed, same stream)."""
        def rng(k):
            return np.random.default_rng(np.random.SeedSequence([self._seed, k]))
        self._noise = _Draws(rng(_NOISE_STREAM), normal=True)
        self._opr = _Draws(rng(_OPR_STREAM), normal=True)
        self._missed = _Draws(rng(_MISSED_STREAM), normal=False)
        self._spurious_rngs = [np.random.default_rng(np.random.SeedSequence(
            [self._seed, _SPURIOUS_STREAM, p])) for p in range(MAX_PROBES)]
        self._carry = None
        self._max_seen_m = 0.0
        self._predicted[:] = 0.0
        self._spurious_next = None
        self._periodic_cache = None
        self._pending: list[tuple] = []
        self._plan: tuple | None = None
        self._span = 2
        self._streamed: tuple | None = None
        self._kernel_buffers: tuple | None = None

    # ------------------------------------------------------------------ stepping
    def plan(self, theta: np.ndarray, speed: np.ndarray, periodic: bool = False) -> np.ndarray:
        """Return the sample offsets (sorted) of a stretch whose state :meth:`solve` needs.

        ``theta`` (rad, continuous over the stretch) and ``speed`` (rad/s) of its samples;
        ``periodic`` if the state is the segment's periodic solution all along (a healthy
        segment with no free vibration): then each blade's displacement is a function of
        the shaft angle alone and the arrivals need no state (:meth:`solve`).
        """
        count = len(theta)
        carry = self._carry
        has = 1 if carry is not None else 0
        if has:
            prev = theta[0] - np.mod(theta[0] - carry[0], TWO_PI)
            theta_e = np.concatenate(([prev], theta))
            speed_e = np.concatenate(([carry[1]], speed))
        else:
            theta_e, speed_e = np.asarray(theta, float), np.asarray(speed, float)
        # the speed is linear within a stretch: its largest value is at one end
        slow = len(theta_e) >= 2 and max(abs(speed_e[0]), abs(speed_e[-1])) / self._fs < \
            MAX_ANGLE_STEP
        if periodic or not slow:
            row_of = np.full(count, -1, np.int64)
            row_of[-1] = 0
            self._plan = (has, theta_e, speed_e, 'periodic' if slow else None, row_of)
            return np.array([count - 1], dtype=np.int64)
        window = max(MIN_WINDOW_M, 4.0 * self._max_seen_m) / self._radius
        *windows, offsets, row_of, span = plan_windows(theta_e, self._targets.ravel(), window,
                                                      has, count)
        self._plan = (has, theta_e, speed_e, windows, row_of)
        self._span = span
        return offsets

    def kernel_args(self, segment: Any, n_modes: int, s0: float = 0.0
                    ) -> tuple[np.ndarray, tuple]:
        """Return the crack kernel's state ring and BTT arguments for the stretch planned last.

        The crack kernel (:func:`.crack_kernel.crack_kernel`) records the states at the
        offsets :meth:`plan` returned into the ring (``(rows, 2, n_modes)``) and solves the
        arrivals from it as it goes (:func:`.btt_kernel.solve_ready`); :meth:`solve` with the
        ring as ``z_at`` then takes them.  The ring holds the states of the last
        :data:`KERNEL_BATCH` records and of the widest window, so the states stay in the
        cache (for 12 blades x 8 probes nearly every sample is needed: a whole stretch's
        states are 6 MB).  ``segment`` and ``s0`` as for :meth:`solve`.
        """
        has, theta_e, speed_e, windows, row_of = self._plan
        p_rows, s_rows, c_rows, m_rows = self._rows_of(segment)
        carry = self._carry_rows() if has else np.zeros((len(self._alpha), 2 * len(PARTS) + 2))
        span = 2
        if windows is None or isinstance(windows, str):
            windows = _NO_WINDOWS
        else:
            span = self._span
        records = int(row_of[-1]) + 1                  # the last sample is always recorded
        ring = min(records, KERNEL_BATCH + span + 8)
        nw = len(windows[0])
        out = (np.empty(nw), np.empty(nw, np.int64), np.empty(nw), np.empty((nw, len(PARTS))))
        state, biggest = np.array([0, 0, 0, KERNEL_BATCH], np.int64), np.zeros(1)
        # the ring and the scratch are reused (the kernels index the ring modulo its length)
        cached = self._kernel_buffers
        if cached is None or cached[0] is not p_rows or cached[1].shape[2] != n_modes or \
                len(cached[1]) < ring:
            big_ring = np.empty((max(ring, KERNEL_BATCH + 16), 2, n_modes))
            cached = (p_rows, big_ring, window_scratch(p_rows, big_ring))
            self._kernel_buffers = cached
        z_ring = cached[1][:ring]
        h = 1.0 / self._fs
        args = (theta_e, speed_e, has, carry, *windows, self._predicted,
                self._targets.shape[1], self._radius, h, p_rows, s_rows, c_rows, float(s0), h,
                m_rows, int(segment.vane_count), row_of, out, state, biggest, cached[2], True)
        self._streamed = (carry, z_ring, out + (state, biggest))
        return z_ring, args

    def solve_recorded(self, index: int, theta: np.ndarray, speed: np.ndarray,
                       periodic: bool, segment: Any, states: Any, s0: float = 0.0) -> None:
        """Plan and solve a stretch whose states were recorded at every sample.

        :meth:`plan` then :meth:`solve`, for a stepper that did not plan (it steps the next
        stretches while this runs in another thread: ``bladerotor simulate``): ``states`` is
        the modal state at every sample of the stretch (``(count, 2, modes)``, ``[re, im]``:
        :func:`record_every_sample`), or ``(z0, k0)`` on a healthy segment at a constant
        speed (the state ``segment.modal_states(z0, k0 + offset)``), or None in the periodic
        state; the other arguments as for :meth:`plan` and :meth:`solve`.  The same arrivals,
        bit for bit, as planned and solved inline; a plan depends on the stretches solved
        before it (the carried sample, the largest displacement seen): call in their order.
        """
        offsets = self.plan(theta, speed, periodic)
        if states is None:
            z_at = None
        elif isinstance(states, np.ndarray):
            # every sample's row is its own offset (no gathering copy: 1.7 ms per simulated
            # s at 12 blades); the kernels read the rows of the offsets only
            row_of = self._plan[4]
            self._plan = self._plan[:4] + (np.where(row_of >= 0, np.arange(len(row_of)), -1),)
            z_at = states
        else:
            z0, k0 = states
            z_at = segment.modal_states(z0, k0 + offsets)
        self.solve(index, segment, z_at, s0)

    def solve(self, index: int, segment: Any, z_at: np.ndarray | None,
              s0: float = 0.0) -> None:
        """Solve the arrivals of the stretch planned last, from the state at its offsets.

        ``index`` is the sample index of the stretch's first sample, ``segment`` the
        stepper's :class:`~.segment.Segment`, ``z_at`` (offsets, modes) its modal
        coordinates at the offsets :meth:`plan` returned (complex, or real ``(offsets, 2,
        modes)`` as ``[re, im]``), or None where they are 0 (the
        periodic state); ``s0`` the time (s) of the stretch's first sample from the
        segment's middle (the periodic part's slope during a ramp, ``segment.modal_slope``).
        """
        has, theta_e, speed_e, windows, row_of = self._plan
        streamed, self._plan, self._streamed = self._streamed, None, None
        p_rows, s_rows, c_rows, m_rows = self._rows_of(segment)
        first = index - has                                        # sample of ext index 0
        h = 1.0 / self._fs
        if streamed is not None:
            self._take_streamed(streamed, z_at, p_rows, s_rows, c_rows, m_rows, s0, h, first,
                                has, theta_e, speed_e, row_of, segment.vane_count)
            return
        if windows == 'periodic' and z_at is None and not len(s_rows):
            self._solve_periodic(segment, p_rows, theta_e, speed_e, first, has, h)
            return
        use_z = z_at is not None
        if not use_z:
            z = _NO_Z
        elif z_at.ndim == 3:                  # already [re, im] rows (the crack kernel's)
            z = z_at
        else:
            z = np.empty((len(z_at), 2, z_at.shape[1]))
            z[:, 0], z[:, 1] = z_at.real, z_at.imag
        carry = self._carry_rows() if has else np.zeros((len(self._alpha), 2 * len(PARTS) + 2))
        last = rows_of_all(len(theta_e) - 1, theta_e, has, carry, p_rows, s_rows, c_rows, s0, h,
                           m_rows, segment.vane_count, z, row_of, use_z)
        found = None
        if windows is not None and windows != 'periodic':
            found = self._found(first, *solve_arrivals(
                theta_e, speed_e, has, carry, *windows, self._predicted,
                self._targets.shape[1], self._radius, h, p_rows, s_rows, c_rows, s0, h, m_rows,
                segment.vane_count, z, row_of, use_z))
        self._finish(found, first, has, theta_e, speed_e, last, h)

    def _take_streamed(self, streamed: tuple, z_ring: np.ndarray, p_rows: np.ndarray,
                       s_rows: np.ndarray, c_rows: np.ndarray, m_rows: np.ndarray, s0: float,
                       h: float, first: int, has: int, theta_e: np.ndarray,
                       speed_e: np.ndarray, row_of: np.ndarray, vane_count: int) -> None:
        """Finish a stretch whose arrivals the crack kernel solved (:meth:`kernel_args`).

        ``row_of`` are the ranks of the records; the kernels take them modulo the ring.
        """
        carry, ring, (position, pair, total, parts, state, biggest) = streamed
        if z_ring is not ring:
            raise ValueError('solve needs the ring of kernel_args as z_at')
        last = rows_of_all(len(theta_e) - 1, theta_e, has, carry, p_rows, s_rows, c_rows, s0, h,
                           m_rows, vane_count, z_ring, row_of, True)
        n = int(state[1])
        found = self._found(first, position[:n], pair[:n], total[:n], parts[:n],
                            float(biggest[0])) if len(position) else None
        self._finish(found, first, has, theta_e, speed_e, last, h)

    def _found(self, first: int, position: np.ndarray, pair: np.ndarray, total: np.ndarray,
               parts: np.ndarray, biggest: float) -> tuple:
        """Return a stretch's arrivals by time from the windows' roots; note what they saw."""
        self._max_seen_m = max(self._max_seen_m, biggest)
        self._predicted[pair] = total
        order = np.argsort(position, kind='stable')
        p_count = self._targets.shape[1]
        return ((first + position[order]) / self._fs, pair[order] % p_count,
                pair[order] // p_count, total[order], parts[order])

    def _finish(self, found: tuple | None, first: int, has: int, theta_e: np.ndarray,
                speed_e: np.ndarray, last: np.ndarray, h: float) -> None:
        """Carry the stretch's last sample, add its OPR pulses and measure its arrivals."""
        opr_at, _ = angle_crossings(theta_e, speed_e, h, _OPR_ANGLE)
        self._carry = (float(theta_e[-1]) % TWO_PI, float(speed_e[-1]), last, None)
        self._max_seen_m = max(self._max_seen_m, float(np.max(np.abs(last[:, :len(PARTS)]))))
        self._pending.append(self._measure(found, (first + opr_at) / self._fs,
                                           (first + has) / self._fs,
                                           (first + len(theta_e) - 1) / self._fs))

    def _solve_periodic(self, segment: Any, p_rows: np.ndarray, theta_e: np.ndarray,
                        speed_e: np.ndarray, first: int, has: int, h: float) -> None:
        """Solve a stretch in the periodic state: every arrival at its pair's fixed angle.

        Blade b's displacement is ``s_b(theta)``, periodic in ``2 pi / N_s``, so the
        crossing ``theta + s_b(theta) / R = target + 2 pi m`` is at the same ``theta_b,p``
        every revolution: solved once per segment on the exact ``s_b`` (Newton), then the
        arrivals are where the (quadratic) shaft angle passes those angles, exactly.
        """
        angles, total, parts = self._periodic_roots(segment, p_rows)
        *found, opr = periodic_arrivals(theta_e, speed_e, h, angles, len(total),
                                        self._targets.shape[1], total, parts, first, self._fs)
        self._carry = (float(theta_e[-1]) % TWO_PI, float(speed_e[-1]), None,
                       (p_rows, segment.vane_count, float(theta_e[-1])))
        self._pending.append(self._measure(found, opr, (first + has) / self._fs,
                                           (first + len(theta_e) - 1) / self._fs))

    def _periodic_roots(self, segment: Any, p_rows: np.ndarray
                        ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Return per pair the crossing angle (then 0 for the OPR), displacement and parts."""
        cached = self._periodic_cache
        if cached is not None and cached[0] is segment and cached[1] is self._targets:
            return cached[2]
        p_count = self._targets.shape[1]
        n_parts = len(PARTS)
        blade = np.arange(self._targets.size) // p_count
        target = self._targets.ravel()
        phasor = p_rows[:, :, 0] + 1j * p_rows[:, :, 1]                 # (B, R, K)
        parts_k = phasor[blade, :n_parts]                                # (pairs, P, K)
        total_k = parts_k.sum(axis=1)                                    # (pairs, K)
        order = segment.vane_count * np.arange(phasor.shape[2])
        angle = target.copy()
        for _ in range(50):
            e = np.exp(1j * np.outer(angle, order))
            s = np.einsum('pk,pk->p', total_k, e).real
            ds = np.einsum('pk,pk->p', total_k, 1j * order * e).real
            g = angle + s / self._radius - target
            angle = angle - g / (1.0 + ds / self._radius)
            if np.max(np.abs(g)) < 1e-15:
                break
        e = np.exp(1j * np.outer(angle, order))
        parts = np.einsum('pqk,pk->pq', parts_k, e).real
        total = self._radius * (target - angle)   # the displacement that gives the angle
        self._predicted[:] = total
        if len(parts):
            self._max_seen_m = max(self._max_seen_m, float(np.max(np.abs(parts))))
        result = (np.concatenate((angle, _OPR_ANGLE)), total, parts)
        self._periodic_cache = (segment, self._targets, result)
        return result

    def _carry_rows(self) -> np.ndarray:
        """Return every blade's rows at the carried sample (late after a periodic stretch)."""
        rows = self._carry[2]
        if rows is None:
            p_rows, vane_count, theta = self._carry[3]
            rows = rows_of_all(0, np.array([theta]), 0, _NO_CARRY, p_rows, _NO_SLOPE,
                               _NO_SLOPE, 0.0, 0.0,
                               p_rows, vane_count, _NO_Z, _ROW0, False)
        return rows

    def take(self) -> BttBlock:
        """Return the stream (and truth) of the stretches solved since the last call."""
        pending, self._pending = self._pending, []
        if not pending:
            return BttBlock.empty()
        if len(pending) == 1:
            times, probes, opr, truth = pending[0]
        else:
            times, probes, opr = (np.concatenate([p[i] for p in pending]) for i in range(3))
            truth = tuple(np.concatenate([p[3][i] for p in pending]) for i in range(7))
        time_s, probe, blade, total, parts, missed, opr_true = truth
        return BttBlock(times, probes, opr, BttTruth(
            time_s=time_s, probe=probe, blade=blade, deflection_m=total,
            bending_m=parts[:, 0], axial_m=parts[:, 1], torsion_m=parts[:, 2],
            lateral_m=parts[:, 3], missed=missed, opr_times_s=opr_true))

    # ------------------------------------------------------------------ internals
    def _rows_of(self, segment: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Return the parts' harmonic phasors, slopes, curvatures and modal rows as [re, im].

        The slopes and curvatures (per second and second squared from the segment's middle)
        are those of a ramp's periodic part, ``segment.modal_slope`` and
        ``segment.modal_curvature``; empty arrays at a constant speed (see btt_kernel).
        """
        cached = self._segment_rows
        if cached is not None and cached[0] is segment:
            return cached[1:]
        if not np.array_equal(segment.orders, segment.vane_count * np.arange(
                len(segment.orders))):
            raise ValueError('the BTT rows need the harmonics k * vane_count, k = 0, 1, ...')
        b_count, p_count = self._rows_q.shape[:2]
        shape = (b_count, 2 * p_count + 2)
        # the rows on all modes: the same for every segment of a ramp's speed band (its
        # modes), so made once per band (the two products were ~1.8 ms of a ramp's segment),
        # and on its kept modes
        on_modes = self._rows_on_modes
        if on_modes is None or on_modes[0] is not segment._vec_full:
            n = self._n
            rows = np.zeros(shape + (2 * n,))
            rows[:, :p_count, :n] = self._rows_q                         # each part on q
            rows[:, p_count, n:] = self._rows_q.sum(axis=1)              # their sum's rate
            rows[:, p_count + 1:2 * p_count + 1, n:] = self._rows_q      # each part's rate
            rows[:, -1, :n] = self._rows_q.sum(axis=1)                   # their sum, on q
            flat = rows.reshape(-1, 2 * n)
            # einsum, not BLAS (segment.py: threaded BLAS is slow on a loaded machine)
            on_modes = (segment._vec_full, np.einsum('rm,mn->rn', flat, segment._vec_full),
                        None)
        full, kept = on_modes[1], on_modes[2]                        # (R, 2n), all modes
        if kept is None or not (np.array_equal(kept[0], segment.kept_modes)
                                and np.array_equal(kept[1], segment.kept_weights)):
            kept = (segment.kept_modes, segment.kept_weights,
                    _rows_ri(full[:, segment.kept_modes] * segment.kept_weights, shape))
            on_modes = on_modes[:2] + (kept,)
        self._rows_on_modes = on_modes
        m_ri = kept[2]
        # once per segment: BLAS (single-threaded, bladerotor_ros/__init__.py) is 7x faster
        # than einsum for these small complex products (62 -> 8 us each, measured)
        terms = getattr(segment, 'modal_terms', None)
        if terms is None:
            p_ri = _rows_ri(full @ segment.modal_particular.T, shape)
            s_ri = c_ri = _NO_SLOPE
            if getattr(segment, 'modal_slope', None) is not None:
                s_ri = _rows_ri(full @ segment.modal_slope.T, shape)
                c_ri = _rows_ri(full @ segment.modal_curvature.T, shape)
        else:   # a ramp's P0, P1, P2: one product, one split
            k_count = terms.shape[1]
            prod = (full @ terms.reshape(-1, terms.shape[2]).T).reshape(shape + (3, k_count))
            p_ri, s_ri, c_ri = np.ascontiguousarray(
                np.stack((prod.real, prod.imag), axis=-2).transpose(2, 0, 1, 3, 4))
        self._segment_rows = (segment, p_ri, s_ri, c_ri, m_ri)
        return p_ri, s_ri, c_ri, m_ri

    def _measure(self, found, opr_true: np.ndarray, start_s: float, horizon_s: float
                 ) -> tuple:
        """Apply the sensor model to the true arrivals and OPR pulses of a stretch.

        Returns the stream ``(times, probes, opr)`` and the truth's arrays (see :meth:`take`).
        """
        s = self._settings
        if found is None:
            time_s, probe, blade = np.empty(0), np.empty(0, np.intp), np.empty(0, np.intp)
            total, parts = np.empty(0), np.empty((0, len(PARTS)))
        else:
            time_s, probe, blade, total, parts = found
        n = len(time_s)
        if s.btt_spurious_pulse_rate_hz <= 0 and self._spurious_next is None:
            # one compiled call (the same arithmetic as below, without spurious pulses)
            times, probes, opr, missed = measure_events(
                time_s, probe, self._missed.take(n), self._noise.take(n),
                s.btt_missed_pulse_fraction, s.btt_arrival_noise_s, opr_true,
                self._opr.take(len(opr_true)), s.btt_opr_jitter_s, s.btt_clock_hz)
            return times, probes, opr, (time_s, probe, blade, total, parts, missed, opr_true)
        missed = self._missed.take(n) < s.btt_missed_pulse_fraction
        times = time_s + s.btt_arrival_noise_s * self._noise.take(n)
        probes = probe
        if s.btt_missed_pulse_fraction > 0:
            times, probes = times[~missed], probes[~missed]
        if s.btt_spurious_pulse_rate_hz > 0 or self._spurious_next is not None:
            spurious_t, spurious_p = self._spurious(start_s, horizon_s)
            if len(spurious_t):
                times = np.concatenate((times, spurious_t))
                probes = np.concatenate((probes, spurious_p))
        opr = opr_true + s.btt_opr_jitter_s * self._opr.take(len(opr_true))
        if s.btt_clock_hz > 0:
            times = np.floor(times * s.btt_clock_hz) / s.btt_clock_hz
            opr = np.floor(opr * s.btt_clock_hz) / s.btt_clock_hz
        if len(times) > 1 and not np.all(times[1:] >= times[:-1]):
            order = np.argsort(times, kind='stable')
            times, probes = times[order], probes[order]
        return times, probes, opr, (time_s, probe, blade, total, parts, missed, opr_true)

    def _spurious(self, start_s: float, horizon_s: float) -> tuple[np.ndarray, np.ndarray]:
        """Return the spurious pulses (times, probes) up to ``horizon_s``: Poisson, per probe.

        Each probe draws its gaps from its own stream, so the pulses do not depend on how
        the stream is cut.
        """
        rate = self._settings.btt_spurious_pulse_rate_hz
        if rate <= 0:
            self._spurious_next = None
            return np.empty(0), np.empty(0, np.intp)
        rngs = self._spurious_rngs
        if self._spurious_next is None:
            self._spurious_next = np.array([
                start_s + rngs[p].standard_exponential() / rate for p in range(len(self._psi))])
        times, which = [], []
        nxt = self._spurious_next
        for p in range(len(nxt)):
            while nxt[p] <= horizon_s:
                times.append(nxt[p])
                which.append(p)
                nxt[p] += rngs[p].standard_exponential() / rate
        return np.array(times), np.array(which, dtype=np.intp)

