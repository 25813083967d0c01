# Copyright 2026 The bladerotor_ros authors
# Licensed under the Apache License, Version 2.0 (see package.xml).
"""The monitor's blade tip timing (BTT) judgement: stream in, per-blade results out.

:class:`BttMonitor` is what the monitor node calls for every BTT block (doc/monitor.md,
"Blade tip timing").  It streams the arrivals and the BTT OPR through
:class:`~.btt.BttStream`, keeps the revolutions of **steady running** (every revolution's mean
speed within ``speed_tolerance_rad_s`` of the first one of the stretch, and
``margin_revolutions`` kept out at each end of a stretch, the shaft-angle spline's rounding of
a speed change, :func:`~.btt.steady_stretches`), and every ``baseline_revolutions`` steady
revolutions takes each blade's static deflection (:func:`~.btt.static_deflection`):

1. the first such window at a speed is the healthy baseline of every blade at that speed
   (:func:`~.btt.blade_state`; one baseline per speed within ``speed_tolerance_rad_s``, as the
   shaft detector learns speed bands: the static deflection follows the speed, so a crack
   that appears after a run-up is judged at the new speed against that speed's baseline,
   and one already present at a speed's first visit is in its baseline); a stretch that
   ends before ``baseline_revolutions``, after at least one window, is its speed's baseline
   from what it has (:meth:`BttMonitor._stretch_ended`);
2. each later window at a speed with a baseline (the nearest within the tolerance) is
   judged against it with :func:`~.btt.detect_cracks`, which names the cracked blades and the
   mechanism in words.

3. **Speed sweeps** (the natural-frequency indicator, issue 20 section 3): every revolution
   from the end of one steady stretch to :data:`SWEEP_SETTLE_REVOLUTIONS` steady ones after
   the next speed change is a sweep (a run-up or a coast-down; a move of less than
   :data:`SWEEP_MIN_SPAN_RAD_S` is no sweep).  Its resonance crossings are fitted
   (:func:`~.btt.find_resonances`, SDOF per blade, engine orders ``engine_orders``); the
   first ``frequency_baseline_sweeps`` sweeps of an engine order, direction and crossing
   (within :data:`SAME_CROSSING_FRACTION` of its speed) are each blade's healthy
   natural-frequency baseline, later ones are judged against it with
   :func:`~.btt.detect_cracks`: ``z_f`` from the fits' clustered standard errors (the stated
   noise model), the part common to the other blades removed, the blade with the most
   negative ``z_f`` named beyond the threshold.  Run-up and coast-down have their own
   baselines: the fitted frequency of a 50 rpm/s sweep depends on its direction (seed 0: 0.2 %).

The frequency indicator is one-sided: a crack only ever softens its blade (doc/model.md
section 5), so the blade whose frequency dropped most beyond the threshold is named.  Through
the disk's coupling the other blades' fitted frequencies move too, either way: on the rig
(3150 <-> 3750 rpm, seed 0) a crack of depth 0.3 on blade 0 gives -2.01 % (z = -40) on
blade 0 and -1.38 to +1.71 % (z -24 to +39) on the others; the eigen-analysis with the crack
fully open gives -3.3 % (a mode localised on the cracked blade).  Healthy sweeps give
|z_f| <= 1.9 (2 seeds x 5 blades).  A steady window's static deflection fits the sweep's
engine orders with the constant across the probes (:func:`~.btt.static_deflection`), so a
crack's change of the neighbours' synchronous vibration does not read as their static
deflection.

The combined verdict (:attr:`BttMonitor.cracked_blades`; the node's status words from it are
in :mod:`.btt_status`) names the blades the latest steady window names; while it names none,
those the latest judged sweep of each kind names (:func:`~.btt.attributed_blades`: the static
deflection is the blade's own, the fitted frequencies are the disk's shared modes).
:attr:`BttMonitor.fault` says when the tip-timing part is not working (no arrivals, no OPR);
the status is then never OK.  Pure numpy: no rclpy (the node is a thin adapter).

One module of ~780 lines for one concern, the monitor's BTT judgement: the state machine
:class:`BttMonitor` (steady windows on two time scales, sweeps, per-speed and per-crossing
baselines, verdict) and its result types; the analysis it calls lives in :mod:`.btt`.
"""

from __future__ import annotations

import concurrent.futures
import dataclasses
import math
from typing import Literal

import numpy as np
from scipy.ndimage import median_filter

from bladerotor_ros.model.parameters import ConfigError

from .btt import (
    attributed_blades,
    blade_state,
    BladeState,
    BttConfig,
    BttCrackDecision,
    BttStream,
    combine_states,
    concatenate,
    detect_cracks,
    engine_orders_arg,
    find_resonances,
    ResonanceFit,
    SHARED_MODES_WORDS,
    static_deflection,
    StaticDeflection,
    TipDeflections,
)

__all__ = ['BttBladeResults', 'BttMonitor', 'BttPhase', 'MARGIN_REVOLUTIONS',
           'SAME_CROSSING_FRACTION', 'SILENT_REVOLUTIONS', 'SWEEP_MAX_REVOLUTIONS',
           'SWEEP_MIN_SPAN_RAD_S', 'SWEEP_SETTLE_REVOLUTIONS', 'SweepFit']

BttPhase = Literal['waiting', 'learning', 'judging', 'paused']
#: Revolutions kept out at each end of a steady stretch: a step in acceleration (a ramp's
#: start or end) is rounded by the shaft-angle spline by up to 8 um, decaying by ~3.7 per
#: revolution, so below 0.003 um 8 revolutions away (doc/btt.md, "On the rig's own stream").
MARGIN_REVOLUTIONS = 8
#: Revolutions (OPR pulses) collected before one :meth:`.BttStream.push`: each push
#: re-analyses 16 revolutions of history, so pushing every 10 ms block of the rig costs
#: 3.4 ms of CPU per block at 2900 rpm (67 % of a core at a real-time factor of 2), pushing
#: every 8 revolutions about a tenth of that per block.
CHUNK_REVOLUTIONS = 8
#: Up to this many revolutions in a row off the stretch's speed are an outlier, not a speed
#: change: they are left out with the margin around them and the window goes on.  With 5 %
#: of the blocks lost the stream's revolution speed is off by 0.55 % (2884 for 2900 rpm) at
#: single revolutions (measured on the synthesised stream of test/test_btt_monitor.py):
#: without this rule each of them discarded the window collected so far.
OUTLIER_REVOLUTIONS = 2
#: A speed sweep is judged when the speed moved by at least this between two steady
#: stretches (rad/s, 50 rpm): less holds no resolved crossing at the rig's damping (a
#: crossing's half-power band is 2 zeta Omega_r = 140 rpm at zeta 0.02 and 3500 rpm).
SWEEP_MIN_SPAN_RAD_S = 50.0 * math.pi / 30.0
#: A sweep's crossing is compared with a baseline only within this fraction of the
#: baseline's crossing speed: a crack lowers its blade's frequency by a few % (fully open at
#: depth 0.3, -3.3 %), so a crossing further away is another one, with its own baseline (EO 7
#: crosses the rig's 280 Hz modes near 2400 rpm and its 400 Hz ones near 3430 rpm: compared
#: with each other, every blade "dropped" 30 %, which only the common part hid).
SAME_CROSSING_FRACTION = 0.1
#: Revolutions steady (within the tolerance) that end a sweep; as many before its start are
#: kept as its lead-in (the fit's static trend on either side of a crossing).
SWEEP_SETTLE_REVOLUTIONS = 40
#: A sweep longer than this (revolutions; 80 s at 2900 rpm, a 2000 rpm ramp at 25 rpm/s) is
#: judged at this length and a new one starts (memory and the fit's cost are bounded).
SWEEP_MAX_REVOLUTIONS = 4000
#: OPR pulses in a row without a blade arrival, or arrivals (per blade and probe) without an
#: OPR pulse, that mean the tip-timing part is not working (a probe chain or the OPR down):
#: a healthy stream has B P arrivals per OPR pulse.
SILENT_REVOLUTIONS = 3


@dataclasses.dataclass(frozen=True)
class BttBladeResults:
    """One window's per-blade results (arrays of ``B``; NaN where not known).

    Attributes
    ----------
    phase : str
        ``'learning'`` (this window is the baseline at its speed), ``'judging'`` (compared
        with it) or ``'paused'`` (not compared: a sweep without a crossing, or a window at a
        speed without a baseline while blades are named, which is not learned as healthy).
    time_s : float
        Last arrival of the window (s, the stream's clock).
    speed_rad_s : float
        Mean shaft speed of the window (rad/s).
    revolutions : int
        Revolutions with data in the window (revolutions without a single arrival, lost
        messages, are skipped).
    static_deflection_m, static_deflection_se_m : numpy.ndarray
        Each blade's static tip deflection over the window and its standard error (m).
    static_change_m, static_z : numpy.ndarray
        Change from the blade's baseline with the part common to the other blades removed
        (m) and its normalised size (NaN unless judging).
    frequency_change_rel, frequency_z : numpy.ndarray
        Natural-frequency change at a resonance crossing and its z (NaN: no crossing compared).
    cracked : numpy.ndarray
        ``(B,)`` bool, the blades named.
    decision : BttCrackDecision or None
        The full decision when judging.
    message : str
        The result in words (names the cracked blade and the mechanism).
    source : str
        ``'static'`` (a steady window's static deflection) or ``'resonance'`` (a speed
        sweep's resonance crossings: the natural-frequency indicator).
    natural_frequency_hz, natural_frequency_se_hz, resonance_speed_rpm : numpy.ndarray
        ``(B,)`` a sweep's fitted natural frequency at its crossing, its standard error and
        the crossing's speed (NaN: no crossing, and for static windows).
    engine_order : int
        The sweep's crossing (0: none, and for static windows).
    sweep : str
        A sweep's direction and speeds in words (``'run-up 2900 -> 4900 rpm'``).
    """

    phase: str
    time_s: float
    speed_rad_s: float
    revolutions: int
    static_deflection_m: np.ndarray
    static_deflection_se_m: np.ndarray
    static_change_m: np.ndarray
    static_z: np.ndarray
    frequency_change_rel: np.ndarray
    frequency_z: np.ndarray
    cracked: np.ndarray
    decision: BttCrackDecision | None
    message: str
    source: str = 'static'
    natural_frequency_hz: np.ndarray | None = None
    natural_frequency_se_hz: np.ndarray | None = None
    resonance_speed_rpm: np.ndarray | None = None
    engine_order: int = 0
    sweep: str = ''

    def __post_init__(self):
        for name in ('natural_frequency_hz', 'natural_frequency_se_hz', 'resonance_speed_rpm'):
            if getattr(self, name) is None:
                object.__setattr__(self, name, np.full(np.shape(self.cracked), np.nan))

    @property
    def cracked_blades(self) -> tuple[int, ...]:
        """Return the blades named (sorted)."""
        return tuple(int(b) for b in np.flatnonzero(self.cracked))


@dataclasses.dataclass(frozen=True)
class SweepFit:
    """A completed speed sweep waiting for its resonance fit (``defer_sweep_fits``).

    :meth:`fit` reads only this object (the sweep's revolutions, which the monitor no longer
    changes), so it may run in another thread while the monitor goes on;
    :meth:`BttMonitor.apply_sweep` then turns what it returns into the sweep's result.  For
    a 2000 rpm sweep (2700 revolutions, 5 blades, 4 probes) joining the revolutions takes
    10-30 CPU ms, the fit 0.1-0.2 CPU s (about 1 s on a loaded machine).

    Attributes
    ----------
    revolutions : tuple of TipDeflections
        Every revolution of the sweep, its lead-in included, one per row, in order.
    speeds_rad_s : numpy.ndarray
        Their speeds, median-filtered over ``2 OUTLIER_REVOLUTIONS + 1`` revolutions (rad/s).
    engine_orders : tuple of int
        The candidate engine orders searched.
    """

    revolutions: tuple[TipDeflections, ...]
    speeds_rad_s: np.ndarray
    engine_orders: tuple[int, ...]

    def fit(self, executor: concurrent.futures.Executor | None = None
            ) -> tuple[TipDeflections, list[ResonanceFit]]:
        """Return the sweep's joined deflections and every blade's fitted crossings.

        :func:`~.btt.concatenate`, then :func:`~.btt.find_resonances` here or, waiting for
        it, on ``executor`` (a process pool: only the joined deflections are pickled, 1.7 MB
        in 2-6 ms, where the 2700 one-revolution parts took 0.44 s).
        """
        defl = concatenate(list(self.revolutions))
        if executor is None:
            return defl, find_resonances(defl, self.engine_orders)
        return defl, executor.submit(find_resonances, defl, self.engine_orders).result()


def _one_row(defl: TipDeflections, row: int) -> TipDeflections:
    """Return row ``row`` of ``defl`` as a one-revolution TipDeflections."""
    part = {name: getattr(defl, name)[row:row + 1]
            for name in ('time_s', 'aoa_rad', 'deflection_m', 'speed_rad_s')}
    return TipDeflections(config=defl.config, revolution=defl.revolution[row:row + 1], **part,
                          arrivals_accepted=int(np.count_nonzero(
                              np.isfinite(part['deflection_m']))),
                          arrivals_rejected=int(defl.rejected_per_revolution[row]),
                          arrivals_outside=0, opr_missed=0, opr_spurious=0,
                          rejected_per_revolution=defl.rejected_per_revolution[row:row + 1])


class BttMonitor:
    """Per-blade BTT baseline and judgement from a stream in blocks (see the module).

    Parameters
    ----------
    config : BttConfig
        Probes, tip radius and blade count (the rig's ``sensors/btt_config``).
    baseline_revolutions : int
        Steady revolutions of the baseline and of every judged window (>= 20).
    speed_tolerance_rad_s : float
        A steady stretch's revolutions stay within this of its first one's mean speed, and a
        window is judged only within this of the baseline's speed (rad/s, > 0).
    false_alarm_probability : float
        Per decision, passed to :func:`~.btt.detect_cracks` (0 to 0.5).
    margin_revolutions : int
        Revolutions kept out at each end of a steady stretch (>= 0).
    engine_orders : iterable of int
        Candidate engine orders of the resonance crossings a sweep is searched for
        (:func:`~.btt.find_resonances`; the node passes the vane count: the vanes excite
        ``k N_s``, and the rig's first-bending crossings in 2900-4900 rpm are at EO N_s).
        A steady window's static deflection fits them with the constant across the probes
        when the probes can resolve them (``1 + 2 E`` probes or more;
        :func:`~.btt.static_deflection`), else takes the mean over the probes.
    frequency_baseline_sweeps : int
        Sweeps of one engine order and direction (run-up, coast-down) averaged into each
        blade's natural-frequency baseline (:func:`~.btt.combine_states`; >= 1).
    defer_sweep_fits : bool
        Return a completed sweep from :meth:`push` as a :class:`SweepFit` instead of fitting
        it there (the monitor node fits it off its callbacks and stays responsive: one
        sweep's fit takes 0.1-0.2 CPU s, about 1 s on a loaded machine); the results are the
        same.

    Raises
    ------
    ConfigError
        A one-line error naming the parameter, its value and the allowed range.
    """

    def __init__(self, config: BttConfig, *, baseline_revolutions: int = 500,
                 speed_tolerance_rad_s: float = 1.0, false_alarm_probability: float = 1e-6,
                 margin_revolutions: int = MARGIN_REVOLUTIONS,
                 engine_orders=tuple(range(1, 13)), frequency_baseline_sweeps: int = 1,
                 defer_sweep_fits: bool = False, window_revolutions: int | None = None) -> None:
        if int(baseline_revolutions) != baseline_revolutions or baseline_revolutions < 20:
            raise ConfigError(f'btt_baseline_revolutions={baseline_revolutions!r} is out of '
                              'range: allowed an integer >= 20 (rev)')
        if window_revolutions is not None and (
                int(window_revolutions) != window_revolutions or window_revolutions < 20):
            raise ConfigError(f'btt_window_revolutions={window_revolutions!r} is out of '
                              'range: allowed an integer >= 20 (rev)')
        if not (math.isfinite(speed_tolerance_rad_s) and speed_tolerance_rad_s > 0):
            raise ConfigError(f'speed_tolerance_rad_s={speed_tolerance_rad_s!r} is out of '
                              'range: allowed > 0 rad/s')
        if not 0 < false_alarm_probability < 0.5:
            raise ConfigError(f'btt_false_alarm_probability={false_alarm_probability!r} is '
                              'out of range: allowed 0 to 0.5')
        if int(margin_revolutions) != margin_revolutions or margin_revolutions < 0:
            raise ConfigError(f'margin_revolutions={margin_revolutions!r} is out of range: '
                              'allowed an integer >= 0')
        orders = engine_orders_arg(engine_orders)
        if int(frequency_baseline_sweeps) != frequency_baseline_sweeps \
                or frequency_baseline_sweeps < 1:
            raise ConfigError(f'frequency_baseline_sweeps={frequency_baseline_sweeps!r} is out '
                              'of range: allowed an integer >= 1')
        self.engine_orders = orders
        self.defer_sweep_fits = bool(defer_sweep_fits)
        self.frequency_baseline_sweeps = int(frequency_baseline_sweeps)
        self.config = config
        self.baseline_revolutions = int(baseline_revolutions)
        self.window_revolutions = min(int(window_revolutions or baseline_revolutions),
                                      self.baseline_revolutions)
        # this stretch's windows and their revolutions with data, newest last: the long
        # window, or the baseline being learned
        self._recent: list[tuple[TipDeflections, int]] = []
        self._carried: list[tuple[TipDeflections, int]] = []   # into the next stretch
        self.tolerance = float(speed_tolerance_rad_s)
        self.false_alarm_probability = float(false_alarm_probability)
        self.margin = int(margin_revolutions)
        self._stream = BttStream(config)
        self._chunk: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []
        self._chunk_oprs = 0
        self._stretch_speed: float | None = None   # first revolution's speed of the stretch
        self._stretch_seen = 0                     # revolutions of the stretch so far
        self._off_speed = 0                        # revolutions in a row off its speed
        self._pending: list[TipDeflections] = []   # steady, waiting for margin more
        self._window: list[TipDeflections] = []    # committed steady revolutions
        #: the first static baseline, and one per speed (within the tolerance) seen steady
        self.baseline: BladeState | None = None
        self.static_baselines: list[BladeState] = []
        #: the baseline the latest steady window was judged against (or learned as)
        self.current_baseline: BladeState | None = None
        self.latest: BttBladeResults | None = None
        self.revolutions = 0
        self.windows = 0
        # speed sweeps: every revolution since the last steady stretch (and its lead-in)
        self._anchor: float | None = None          # speed the current steady run started at
        self._steady_run = 0                       # revolutions within the tolerance of it
        self._sweeping = False
        self._sweep: list[tuple[TipDeflections, float]] = []
        #: (engine order, direction) -> the healthy states learned, then their baseline
        #: (engine order, direction, crossing) -> the healthy states learned, then their
        #: baseline; the crossing's speed (its first sweep's, rad/s)
        self.frequency_learning: dict[tuple[int, str, int], list[BladeState]] = {}
        self.frequency_baselines: dict[tuple[int, str, int], BladeState] = {}
        self._crossing_speeds: dict[tuple[int, str, int], float] = {}
        #: (engine order, direction, crossing) -> the latest judged sweep of that kind
        self.sweep_results: dict[tuple[int, str, int], BttBladeResults] = {}
        self.latest_sweep: BttBladeResults | None = None
        self.sweeps = 0
        # the stream's health: evidence that the tip-timing part works
        self.blocks = 0
        self.arrivals_seen = 0
        self.oprs_seen = 0
        self._oprs_since_arrival = 0
        self._arrivals_since_opr = 0

    # ------------------------------------------------------------------ state
    @property
    def phase(self) -> BttPhase:
        """Return ``'waiting'`` (no window yet), ``'learning'``, ``'judging'`` or ``'paused'``."""
        if self.baseline is None:
            return 'learning' if self.revolutions else 'waiting'
        return 'paused' if self.latest is not None and self.latest.phase == 'paused' \
            else 'judging'

    def progress(self) -> str:
        """Return where the learning or the current window stands, in words."""
        speed = self._stretch_speed
        steady = len(self._window)
        if speed is None or self._baseline_at(speed) is None:
            steady += sum(n for _, n in self._recent)
            what, of = 'baseline' + ('' if self.baseline is None else ' at this speed'), \
                self.baseline_revolutions
        else:
            what, of = 'window', self.window_revolutions
        return f'{steady} of {of} steady revolutions of the {what} ({self.revolutions} ' \
            'revolutions seen)'

    # ------------------------------------------------------------------ input
    def push(self, arrival_times_s, arrival_probes, opr_times_s
             ) -> list[BttBladeResults | SweepFit]:
        """Take one block; return the windows it completes (usually none or one).

        Blocks are collected until they hold :data:`CHUNK_REVOLUTIONS` OPR pulses, then
        analysed together (the same revolutions as block by block, at a fraction of the cost).
        With ``defer_sweep_fits`` a completed speed sweep is returned as a :class:`SweepFit`
        in its place in the list, to be fitted (:meth:`SweepFit.fit`, anywhere) and applied
        here (:meth:`apply_sweep`) in the order returned.
        """
        opr = np.asarray(opr_times_s, dtype=float).ravel()
        arrivals = np.asarray(arrival_times_s, dtype=float).ravel()
        self._health(arrivals.size, opr.size)
        self._chunk.append((arrivals, np.asarray(arrival_probes).ravel(), opr))
        self._chunk_oprs += opr.size
        if self._chunk_oprs < CHUNK_REVOLUTIONS:
            return []
        t, p, o = (np.concatenate(parts) for parts in zip(*self._chunk))
        self._chunk, self._chunk_oprs = [], 0
        defl = self._stream.push(t, p, o)
        if defl is None or not defl.revolution.size:
            return []
        out = []
        speeds = defl.revolution_speed_rad_s()
        for row, speed in enumerate(speeds):
            self.revolutions += 1
            one = _one_row(defl, row)
            for result in (self._stretch_ended(float(speed)),
                           self._revolution(one, float(speed)),
                           self._sweep_revolution(one, float(speed))):
                if result is not None:
                    out.append(result)
        return out

    # ------------------------------------------------------------------ health
    def _health(self, arrivals: int, oprs: int) -> None:
        self.blocks += 1
        self.arrivals_seen += arrivals
        self.oprs_seen += oprs
        self._oprs_since_arrival = 0 if arrivals else self._oprs_since_arrival + oprs
        self._arrivals_since_opr = 0 if oprs else self._arrivals_since_opr + arrivals

    @property
    def fault(self) -> str | None:
        """Return why the tip-timing part is not working (in words), or None.

        Evidence from the blocks pushed: :data:`SILENT_REVOLUTIONS` OPR pulses in a row
        without a blade arrival (the probes silent), or ``SILENT_REVOLUTIONS B P`` arrivals
        without an OPR pulse (the OPR silent).
        """
        cfg = self.config
        if self._oprs_since_arrival >= SILENT_REVOLUTIONS:
            return (f'no blade arrival in the last {self._oprs_since_arrival} revolutions '
                    '(OPR pulses without arrivals: the tip-timing probes are silent)')
        if self._arrivals_since_opr >= SILENT_REVOLUTIONS * cfg.blade_count * cfg.probe_count:
            return (f'no OPR pulse for the last {self._arrivals_since_opr} arrivals (the BTT '
                    'once-per-revolution sensor is silent)')
        return None

    # ------------------------------------------------------------------ sweeps
    def _sweep_revolution(self, rev: TipDeflections, speed: float
                          ) -> BttBladeResults | SweepFit | None:
        """Collect a speed sweep; judge its resonance crossings once the speed is steady."""
        if not math.isfinite(speed):
            return None
        moved = self._anchor is not None and abs(speed - self._anchor) > self.tolerance
        if self._anchor is None or moved:
            self._anchor, self._steady_run = speed, 0
            self._sweeping = self._sweeping or moved
        else:
            self._steady_run += 1
        self._sweep.append((rev, speed))
        if not self._sweeping:
            del self._sweep[:-SWEEP_SETTLE_REVOLUTIONS]     # the lead-in of the next one
            return None
        if self._steady_run < SWEEP_SETTLE_REVOLUTIONS \
                and len(self._sweep) < SWEEP_MAX_REVOLUTIONS:
            return None
        sweep = self._sweep
        self._sweep = sweep[-SWEEP_SETTLE_REVOLUTIONS:]
        self._sweeping = self._steady_run < SWEEP_SETTLE_REVOLUTIONS   # cut: goes on
        # outliers (a lost OPR: 0.55 % off, more after a stall) are no sweep: the span of
        # the running median over 2 OUTLIER_REVOLUTIONS + 1 revolutions
        speeds = median_filter(np.array([s for _, s in sweep]),
                               size=2 * OUTLIER_REVOLUTIONS + 1, mode='nearest')
        if np.ptp(speeds) < SWEEP_MIN_SPAN_RAD_S or \
                abs(speeds[-1] - speeds[0]) < SWEEP_MIN_SPAN_RAD_S / 2:
            return None     # an outlier, or there and back within the tolerance
        job = SweepFit(tuple(r for r, _ in sweep), speeds, self.engine_orders)
        return job if self.defer_sweep_fits else self.apply_sweep(job, job.fit())

    def apply_sweep(self, job: SweepFit, fitted: tuple[TipDeflections, list[ResonanceFit]]
                    ) -> BttBladeResults:
        """Learn or judge each blade's natural frequency from a sweep's fitted crossings.

        ``fitted`` is ``job.fit()``; sweeps must be applied in the order :meth:`push`
        returned them (the first sweeps of a kind are its baseline).
        """
        self.sweeps += 1
        B = self.config.blade_count
        nan = np.full(B, np.nan)
        (defl, fits), speeds = fitted, job.speeds_rad_s
        lo, hi = speeds[0] * 30 / math.pi, speeds[-1] * 30 / math.pi
        direction = 'run-up' if hi > lo else 'coast-down'
        sweep = f'{direction} {lo:.0f} -> {hi:.0f} rpm'
        common = dict(time_s=float(np.nanmax(defl.time_s)), revolutions=int(speeds.size),
                      static_deflection_m=nan, static_deflection_se_m=nan,
                      static_change_m=nan, static_z=nan, source='resonance', sweep=sweep)
        if not fits:
            result = BttBladeResults(
                phase='paused', speed_rad_s=float(np.mean(speeds)), frequency_change_rel=nan,
                frequency_z=nan, cracked=np.zeros(B, dtype=bool), decision=None,
                message=f'{sweep}: no resonance crossing of EO '
                        f'{",".join(map(str, self.engine_orders))} found', **common)
            self.latest_sweep = result
            return result
        state = blade_state(fits, blade_count=B)
        eo = state.engine_order
        speed = float(np.nanmean(state.resonance_speed_rpm)) * math.pi / 30
        key = self._crossing_key(eo, direction, speed)
        found = dict(natural_frequency_hz=state.natural_frequency_hz,
                     natural_frequency_se_hz=state.natural_frequency_se_hz,
                     resonance_speed_rpm=state.resonance_speed_rpm, engine_order=eo)
        baseline = self.frequency_baselines.get(key)
        if baseline is None:
            learned = self.frequency_learning.setdefault(key, [])
            learned.append(state)
            if len(learned) >= self.frequency_baseline_sweeps:
                self.frequency_baselines[key] = combine_states(learned)
            fn = ', '.join(f'blade {b} {f:.2f} +- {s:.2f} Hz' for b, (f, s) in enumerate(
                zip(state.natural_frequency_hz, state.natural_frequency_se_hz)))
            result = BttBladeResults(
                phase='learning', speed_rad_s=speed, frequency_change_rel=nan,
                frequency_z=nan, cracked=np.zeros(B, dtype=bool), decision=None,
                message=f'{sweep}: healthy natural frequencies at the EO {eo} crossing near '
                        f'{speed * 30 / math.pi:.0f} rpm learned ({len(learned)} of '
                        f'{self.frequency_baseline_sweeps} sweeps): {fn}', **common, **found)
        else:
            decision = detect_cracks(baseline, state,
                                     false_alarm_probability=self.false_alarm_probability)
            cracked = np.zeros(B, dtype=bool)
            cracked[list(decision.cracked_blades)] = True
            result = BttBladeResults(
                phase='judging', speed_rad_s=speed,
                frequency_change_rel=decision.frequency_change_rel,
                frequency_z=decision.frequency_z, cracked=cracked, decision=decision,
                message=f'{sweep}: {decision.explanation}', **common, **found)
            self.sweep_results[key] = result
        self.latest_sweep = result
        return result

    def _crossing_key(self, eo: int, direction: str, speed_rad_s: float
                      ) -> tuple[int, str, int]:
        """Return the key of a sweep's crossing: engine order, direction and which crossing.

        The crossing is the one within :data:`SAME_CROSSING_FRACTION` of its first sweep's
        speed, else a new one (an engine order crosses the blades' modes at several speeds).
        """
        same = [k for k in self._crossing_speeds if k[:2] == (eo, direction)]
        for k in same:
            ref = self._crossing_speeds[k]
            if abs(speed_rad_s - ref) <= SAME_CROSSING_FRACTION * ref:
                return k
        key = (eo, direction, len(same))
        self._crossing_speeds[key] = speed_rad_s
        return key

    # ------------------------------------------------------------------ combined
    def judged(self) -> list[BttBladeResults]:
        """Return the latest judged results: the static window and each kind of sweep."""
        out = [self.latest] if self.latest is not None and self.latest.phase == 'judging' \
            else []
        return out + list(self.sweep_results.values())

    def _named(self) -> tuple[tuple[int, ...], tuple[int, ...]]:
        """Return the blades the latest static window and the judged sweeps name."""
        static = self.latest.cracked_blades \
            if self.latest is not None and self.latest.phase == 'judging' else ()
        return static, tuple(b for r in self.sweep_results.values() for b in r.cracked_blades)

    @property
    def cracked_blades(self) -> tuple[int, ...]:
        """Return the blades named: the static deflection's, else the natural frequency's.

        :func:`~.btt.attributed_blades`: a sweep's fitted frequencies move on the cracked
        blade's neighbours too, its static deflection is the blade's own.
        """
        return attributed_blades(*self._named())

    def crack_words(self) -> str:
        """Return what names the cracked blades, in words ('' when none is named)."""
        static, _ = self._named()
        named = set(self.cracked_blades)
        words = []
        for r in self.judged():
            if not r.cracked_blades:
                continue
            other = sorted(set(r.cracked_blades) - named)
            words.append(r.message if not other else (
                f'{r.message} (blade {",".join(map(str, other))} not named: the static '
                f'deflection names blade {",".join(map(str, static))}; {SHARED_MODES_WORDS})'))
        return '; '.join(words)

    def _stretch_ended(self, speed: float) -> BttBladeResults | None:
        """Learn a short steady stretch as its speed's baseline when the speed leaves it.

        A stretch that ends (a speed change) after at least one window but before
        ``baseline_revolutions``, at a speed without a baseline, is learned as that speed's
        baseline from the revolutions it has: a drive held at set points for less than a
        minute each (the transient suite's steps of 20-100 rpm every 48-78 s) would else never
        have one, and a crack appearing there would be learned as healthy.  Its standard
        errors are those of its length, so a shorter baseline loses sensitivity, not
        false-alarm rate (``detect_cracks`` adds the baseline's variance).  Not while blades
        are named (a cracked machine is not learned as healthy).  A speed that left the
        stretch's first revolution but is within the tolerance of the stretch's mean (the
        tail of a ramp, the wander) carries the windows into the next stretch instead (on
        the transient suite's coast-downs a 500-revolution baseline was learned so, 10 s
        after reaching 2900 rpm, where the 3000 revolutions that followed name a 0.1 crack).
        """
        if not (self._recent and math.isfinite(speed) and self._off_stretch(speed)
                and self._off_speed >= OUTLIER_REVOLUTIONS):
            return None     # the stretch goes on (or an outlier revolution)
        recent, self._recent = self._recent, []
        if self.cracked_blades:
            return None
        window = concatenate([w for w, _ in recent])
        static, state = self._static(window)
        if self._baseline_at(static.speed_rad_s) is not None:
            return None
        if abs(speed - static.speed_rad_s) <= self.tolerance:
            # the speed drifted off the stretch's first revolution, not off its mean (the
            # tail of a ramp and the wander): the next stretch goes on learning from these
            self._carried = recent
            return None
        steady = sum(n for _, n in recent)
        return self._learned(static, state, window, steady,
                             f' (the stretch ended before {self.baseline_revolutions})')

    def _learned(self, static: StaticDeflection, state: BladeState, window: TipDeflections,
                 revolutions: int, note: str = '') -> BttBladeResults:
        """Keep ``state`` as the baseline at its speed; return the learning result."""
        first = self.baseline is None
        self.static_baselines.append(state)
        self.baseline = self.baseline or state
        self.current_baseline = state
        nan = np.full(self.config.blade_count, np.nan)
        rpm = static.speed_rad_s * 30.0 / math.pi
        result = BttBladeResults(
            phase='learning', static_change_m=nan, static_z=nan, frequency_change_rel=nan,
            frequency_z=nan, cracked=np.zeros(self.config.blade_count, dtype=bool),
            decision=None,
            message=f'healthy baseline learned from {revolutions} steady revolutions at '
                    f'{rpm:.1f} rpm{note}' + (
                        '' if first else f' (speed {len(self.static_baselines)}: no '
                        f'baseline within {self.tolerance * 30.0 / math.pi:g} rpm yet)'),
            **self._columns(static, window, revolutions))
        self.latest = result
        return result

    def _off_stretch(self, speed: float) -> bool:
        """Return True if ``speed`` is off the stretch's first revolution (by > tolerance).

        The ``OUTLIER_REVOLUTIONS + 1``-th such revolution in a row starts a new stretch
        (:meth:`_revolution`), and ends the old one (:meth:`_stretch_ended`, called first).
        """
        return (self._stretch_speed is not None
                and abs(speed - self._stretch_speed) > self.tolerance)

    def _revolution(self, rev: TipDeflections, speed: float) -> BttBladeResults | None:
        if not math.isfinite(speed):
            return None   # no arrival in this revolution (lost messages): skipped
        if self._off_stretch(speed):
            self._off_speed += 1
            # the margin before and after it is kept out; the window so far is kept
            self._pending.clear()
            self._stretch_seen = 0
            if self._off_speed <= OUTLIER_REVOLUTIONS:
                return None
        if self._stretch_speed is None or self._off_speed:
            if self._off_speed > OUTLIER_REVOLUTIONS or self._stretch_speed is None:
                # a new stretch: the window belonged to the old speed
                self._window.clear()
                self._recent, self._carried = self._carried, []
                self._stretch_speed = speed
            self._off_speed = 0
        self._stretch_seen += 1
        if self._stretch_seen <= self.margin:
            return None
        self._pending.append(rev)
        if len(self._pending) <= self.margin:
            return None
        self._window.append(self._pending.pop(0))
        if len(self._window) < self.window_revolutions:
            return None
        window = (concatenate(self._window), len(self._window))
        self._window = []
        self._recent.append(window)
        # the last windows of this stretch that make up baseline_revolutions (the long one)
        total = 0
        for k in range(len(self._recent) - 1, -1, -1):
            total += self._recent[k][1]
            if total >= self.baseline_revolutions:
                del self._recent[:k]
                break
        return self._finish(*window)

    def _static(self, defl: TipDeflections) -> tuple[StaticDeflection, BladeState]:
        static = static_deflection(defl, engine_orders=self.engine_orders)
        return static, blade_state(static=static, blade_count=self.config.blade_count)

    def _finish(self, window: TipDeflections, count: int) -> BttBladeResults | None:
        """Learn or judge the static deflection at the end of a short window.

        ``self._recent`` holds this stretch's windows up to ``baseline_revolutions`` (the
        window just ended last).  Without a baseline at this speed they are learned as one
        once they are that long (None until then); with one, the short window and (once it
        is that long) the long one are each judged at half the false-alarm probability.
        """
        self.windows += 1
        B = self.config.blade_count
        nan = np.full(B, np.nan)
        static, state = self._static(window)
        rpm = static.speed_rad_s * 30.0 / math.pi
        steady = sum(n for _, n in self._recent)
        long_window = concatenate([w for w, _ in self._recent]) \
            if steady >= self.baseline_revolutions and len(self._recent) > 1 else None
        base = self._baseline_at(static.speed_rad_s)
        shown, shown_state, revolutions = static, state, count
        if base is None and self.cracked_blades:
            # as the shaft detector: a cracked machine is not learned as healthy; the verdict
            # (self.latest) is held
            self._recent.clear()
            return BttBladeResults(
                phase='paused', static_change_m=nan, static_z=nan,
                frequency_change_rel=nan, frequency_z=nan,
                cracked=np.zeros(B, dtype=bool), decision=None,
                message=f'no healthy baseline at {rpm:.1f} rpm, and blades '
                        f'{",".join(map(str, self.cracked_blades))} are named: a cracked '
                        'machine is not learned as healthy (verdict held)',
                **self._columns(static, window, count))
        if base is None and steady >= self.baseline_revolutions:
            # the first baseline_revolutions steady at this speed: its baseline (the static
            # deflection follows the speed); a crack already present here is in it, as in
            # the shaft detector's speed bands
            if long_window is not None:
                shown, shown_state = self._static(long_window)
                revolutions = steady
            self._recent.clear()    # a judged window never overlaps its baseline
            return self._learned(shown, shown_state, window, revolutions)
        elif base is None:
            return None     # learning this speed's baseline: progress() says how far
        else:
            self.current_baseline = base
            p = self.false_alarm_probability / (2 if long_window is not None else 1)
            decisions = [detect_cracks(base, state, false_alarm_probability=p)]
            if long_window is not None:
                shown, shown_state = self._static(long_window)
                revolutions = steady
                decisions.append(detect_cracks(base, shown_state, false_alarm_probability=p))
            named = sorted({b for d in decisions for b in d.cracked_blades})
            cracked = np.zeros(B, dtype=bool)
            cracked[named] = True
            decision = decisions[-1]
            if len(decisions) > 1 and decisions[0].cracked_blades and \
                    not decisions[1].cracked_blades:
                decision = decisions[0]     # the short window names a blade, the long not
                shown, revolutions = static, count
            words = decision.explanation + (
                f' (the last {revolutions} steady revolutions; the last '
                f'{count} and {steady} are each judged at p = {p:.2g})'
                if long_window is not None else '')
            result = BttBladeResults(
                phase='judging', static_change_m=decision.static_change_m,
                static_z=decision.static_z, frequency_change_rel=decision.frequency_change_rel,
                frequency_z=decision.frequency_z, cracked=cracked, decision=decision,
                message=words, **self._columns(shown, window, revolutions))
        self.latest = result
        return result

    @staticmethod
    def _columns(static: StaticDeflection, window: TipDeflections, revolutions: int) -> dict:
        return dict(time_s=float(np.nanmax(window.time_s)), speed_rad_s=static.speed_rad_s,
                    revolutions=revolutions, static_deflection_m=static.static_deflection_m,
                    static_deflection_se_m=static.standard_error_m)

    def _baseline_at(self, speed_rad_s: float) -> BladeState | None:
        """Return the static baseline nearest ``speed_rad_s`` within the tolerance, or None."""
        near = [b for b in self.static_baselines
                if abs(speed_rad_s - b.static_speed_rad_s) <= self.tolerance]
        return min(near, key=lambda b: abs(speed_rad_s - b.static_speed_rad_s), default=None)
