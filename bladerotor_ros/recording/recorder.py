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
"""The :class:`Recorder` facade: one recording of a session, fed plain arrays and values.

Why the class is longer than ~300 lines, and the module than ~600 (836): it is one concern,
the package's public API; 352 of its lines are the numpydoc of that API (units, defaults,
Raises), and each method checks its arguments and goes one call deep into a single-purpose
part: the sink (``sink.py``), the batching engine (``batching.py``) and the rows it sends
(``sensors.py``), the encoder (``columns.py``), the spectra (``spectra.py``), the 3D rotor's
source, rate and crack (``rotor_log.py``) and scene (``scene.py``), the scalar series,
events and alarm rows (``series.py``, ``pending.py``), the Bode and polar rows
(``views.py``), the blade tip timing views (``btt_log.py``) and the blueprint
(``blueprint.py``).  What stays here is the one job of the facade: the order in which the
parts send (a batch, then the poses and snapshots, then the series due), the split of the
file into parts, and the guard that keeps a sink failure from reaching the caller.
"""

from __future__ import annotations

import math
import os
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from . import batching, views
from .arguments import check_options
from .blueprint import build_blueprint
from .btt_log import BttLog
from .layout import (
    CHANNEL_COLORS,
    ENTITY_PATHS,
    indicator_group,
    LEVELS,
    SPECTRUM_CHANNELS,
    TIMELINE,
)
from .markdown import config_markdown, config_values, crack_state, law_for
from .pending import SeriesBatch
from .rotor_log import RotorLog
from .scene import RotorGeometry
from .sdk import check_version, default_warn, path_part, RecordingError, require_rerun, rr
from .sensors import array_runs, block_runs, check_block_array, send_orbit, send_sensor_rows
from .series import alarm_rows, declare_series, StateLog
from .sink import _OPEN, Sink
from .spectra import SpectrumLog

__all__ = ['Recorder']



class Recorder:
    """One rerun recording of a session: file, viewer or web viewer, or several at once.

    A facade longer than ~300 lines for a reason: 2/5 of it is the documentation of the
    public API, and each method is one call deep into a part (see the module docstring).

    Parameters
    ----------
    rrd_path : str or None
        Write the recording to this .rrd file.
    spawn : bool
        Start a native viewer (the ``rerun`` executable) and stream to it.
    connect_url : str or None
        Stream to a running viewer, e.g. ``rerun+http://127.0.0.1:9876/proxy``.
    serve_web : bool
        Serve the data over gRPC on localhost and host the web viewer on ``web_port``.
    web_port, grpc_port : int
        Ports of the web viewer and of the gRPC server (spawned or served viewer).
    server_memory_limit : str
        With ``serve_web``: how much of the session the gRPC server keeps in memory for
        viewers that connect late, e.g. ``'256MiB'`` (rerun's default ``'1GiB'``); the
        oldest data goes first.
    recording_id : str or None
        Recording id (one per session); random when None.
    recording_name : str or None
        Name shown in the viewer.
    spectrum_channels : sequence of str
        Channels whose spectra get a tab in the blueprint.
    warn : callable or None
        Called with a one-line message when something goes wrong (default: stderr).
    flush_interval_s : float
        Wall time between health-check flushes of the sink (s); a full disk is noticed then.
    rotor_rate_hz : float
        Largest rate of 3D rotor snapshots in simulation time (Hz); more are dropped.
    orbit_points : int
        Largest number of points of one orbit strip (a block is decimated to it).
    spectrum_rate_hz : float
        Largest rate of spectrum frames per channel in simulation time (Hz); frames closer
        together are dropped (the monitor may compute more).
    max_order : float
        Spectra are recorded up to this order (bins above it are dropped).
    batch_s : float
        Simulated time per batch of the high-rate data (s): samples, orbit strips, rotor
        poses and snapshots, ground truth are buffered and sent together, on the absolute
        sample grid (batch k holds samples ``k * round(batch_s * f_s)`` and on).  A live
        viewer sees the data up to one batch late; :meth:`flush` and :meth:`close` send what
        is buffered.
    series_batch_s : float
        Simulated time per batch of the low-rate series (s): spectrum frames (bars and
        waterfall lines), ground truth and indicators go out as one chunk per entity this
        often, so a live viewer sees them up to that late (states, events and alarms go
        out at once).  Fewer chunks keep the memory of an open .rrd flat
        (doc/recording.md, "Memory over a long session"); 0 sends each frame at once.
    orbit_period_s : float
        Simulated time covered by one orbit strip (s); the batch is a whole number of them.
    split_s : float
        0 (default): one file.  > 0: after this much simulated time recorded into the
        file, close it and go on in the next part, ``session.rrd``, ``session.001.rrd``,
        ``session.002.rrd``, ... (after a full sample batch, so parts cover whole
        batches; rows of the low-rate series near a split may be in either part; a
        batch cut by :meth:`flush` does not count).  :meth:`close` never starts a part.  Each
        part is a complete .rrd of the same recording (``rerun session*.rrd`` opens them
        as one); an open .rrd keeps ~2.5 kB of index per chunk in memory until it is
        closed, so parts keep a long session's memory bounded (doc/recording.md).  Parts
        an earlier session left at ``rrd_path`` are deleted at the start.  Only when the
        file is the only sink (rerun cannot keep a viewer connection across parts).
    raw_decimation : int
        1 (default): every sample is a row of ``rig/sensors``.  K > 1: each group of K
        samples (on the absolute sample grid) becomes two rows, the group's minimum of each
        channel at its first sample and the maximum at its middle sample (doc/recording.md).
    rotor_from_samples : bool
        Derive the 3D rotor pose (rotation shaft_angle + torsion_angle, disk centre from the
        probe's x, y) from the buffered samples, at ``rotor_rate_hz``, for sessions without
        rotor snapshots.  The first :meth:`log_rotor_snapshot` turns it off.

    Raises
    ------
    RecordingUnavailable
        If rerun-sdk is not installed.
    RecordingError
        If no sink is given, or a sink cannot be opened (unwritable path, disk full, no
        viewer executable); the message names the option and the cause.
    """

    def __init__(self, *, rrd_path: str | os.PathLike | None = None, spawn: bool = False,
                 connect_url: str | None = None, serve_web: bool = False,
                 web_port: int = 9090, grpc_port: int = 9876,
                 server_memory_limit: str = '1GiB', recording_id: str | None = None,
                 recording_name: str | None = None,
                 spectrum_channels: Sequence[str] = SPECTRUM_CHANNELS,
                 warn: Callable[[str], None] | None = None,
                 flush_interval_s: float = 2.0, rotor_rate_hz: float = 30.0,
                 orbit_points: int = 400, spectrum_rate_hz: float = 2.0,
                 max_order: float = 40.0, batch_s: float = 0.5, series_batch_s: float = 5.0,
                 orbit_period_s: float = 0.05, raw_decimation: int = 1,
                 rotor_from_samples: bool = False, split_s: float = 0.0) -> None:
        require_rerun()
        warn = warn or default_warn
        check_version(warn)
        if not (rrd_path or spawn or connect_url or serve_web):
            raise RecordingError('no recording sink: give rrd_path, spawn, connect_url or '
                                 'serve_web')
        check_options(rotor_rate_hz, spectrum_rate_hz, max_order, orbit_points,
                       orbit_period_s, raw_decimation, batch_s, split_s)
        self.spectrum_channels = tuple(spectrum_channels)
        self.max_order = float(max_order)
        self.raw_decimation = int(raw_decimation)
        self.samples_logged = 0  # samples covered by the rows of rig/sensors sent
        self.sensor_rows_logged = 0  # rows of rig/sensors sent (= samples when not decimated)
        self.first_alarm_s: float | None = None  # sim time of the first alarm (s)
        self._orbit_points = int(orbit_points)
        self._rotor = RotorLog(rotor_rate_hz, rotor_from_samples)
        self._samples = batching.SampleBuffer(batch_s, orbit_period_s, self.raw_decimation)
        self._spectra = SpectrumLog(spectrum_rate_hz, max_order)
        self._states = StateLog()
        self._series = SeriesBatch(series_batch_s)
        self._views = views.TimelineRows(series_batch_s)  # Bode, polar, BTT rows
        self._one_x_declared: set[str] = set()
        self._polar_last: dict[str, np.ndarray] = {}
        self._btt = BttLog()
        self.rrd_path = None if rrd_path is None else os.fspath(rrd_path)
        self._sink = Sink(rrd_path=self.rrd_path, spawn=spawn, connect_url=connect_url,
                          serve_web=serve_web, web_port=web_port, grpc_port=grpc_port,
                          recording_id=recording_id, recording_name=recording_name,
                          blueprint=build_blueprint(self.spectrum_channels), warn=warn,
                          flush_interval_s=flush_interval_s,
                          server_memory_limit=server_memory_limit)
        self.web_url = self._sink.web_url
        #: simulated time per part of the file (s); 0: one file (also with a viewer sink)
        self.split_s = float(split_s) if self._sink.splittable else 0.0
        if split_s and not self._sink.splittable and self.rrd_path:
            warn(f'split_s={split_s:g} ignored: the file is not split while a viewer sink is '
                 'open; its index memory grows with the session (~2.5 kB per chunk)')
        self._part_sim_s = 0.0  # simulated time sent into the current part (s)
        _OPEN.add(self)  # closed at interpreter exit if the caller does not

    # ------------------------------------------------------------------ life cycle
    @property
    def rotor_from_samples(self) -> bool:
        """Derive the 3D rotor pose from the samples (see the parameter of that name)."""
        return self._rotor.from_samples

    @rotor_from_samples.setter
    def rotor_from_samples(self, value: bool) -> None:
        self._rotor.from_samples = bool(value)

    @property
    def rec(self) -> Any:
        """The ``rerun.RecordingStream`` (None after :meth:`close`)."""
        return self._sink.stream

    @property
    def rrd_part_path(self) -> str | None:
        """The part of the file being written (``rrd_path`` until the first split)."""
        return self._sink.rrd_path

    @property
    def active(self) -> bool:
        """True while the recording accepts data (False after close or a sink failure)."""
        return self._sink.active

    def flush(self, timeout_s: float = 3.0) -> bool:
        """Send every buffered batch (also an incomplete one) and push it to the sinks.

        Returns False (and warns once) if a sink failed.  Not needed in normal use: full
        batches go out by themselves and :meth:`close` sends the rest.  A batch cut by a
        flush goes out in two parts; a channel that had not yet delivered the first part
        (another ROS topic) is NaN in those rows and its samples become extra rows.
        """
        self._sink.guard('flushing', self._send_buffered, check=False)
        return self._sink.check(timeout_s)

    def close(self) -> None:
        """Flush and close the sinks; the .rrd then has its footer (safe to call twice)."""
        if self._sink.stream is not None and self._sink.active:
            self._sink.guard('closing', self._send_buffered, check=False)
        self._sink.close()
        _OPEN.discard(self)

    def __enter__(self) -> 'Recorder':
        return self

    def __exit__(self, *exc_info: Any) -> None:
        self.close()

    # ------------------------------------------------------------------ static setup
    def log_setup(self, config: Any = None, *, law: Any = None,
                  config_text: str | None = None) -> None:
        """Log the static part: configuration text, law order markers, rotor geometry.

        Parameters
        ----------
        config : RigConfig, mapping or None
            Rig settings; their names are those of ``bladerotor_ros.model.config.PARAMETERS``.
        law : OrderLaw or None
            Orders to mark (``lateral_aero``, ``lateral_crack``, ``torsion_aero``,
            ``torsion_crack``); from ``laws.order_law`` of the config when None.
        config_text : str or None
            Markdown shown as the session's configuration (default: a table of ``config``).
        """
        values = config_values(config)
        if law is None and values:
            law = law_for(values)
        if law is not None:
            self.set_law(law)
        if values:
            self.set_geometry(RotorGeometry.from_config(values))
        text = config_text if config_text is not None else config_markdown(values, law)
        self._sink.guard('logging the configuration', lambda: self.rec.log(
            ENTITY_PATHS['config'], rr.TextDocument(text, media_type='text/markdown'),
            static=True))
        self._sink.guard('declaring the series',
                         lambda: declare_series(self.rec, self.raw_decimation))

    def set_law(self, law: Any) -> None:
        """Set the aero and crack orders marked on the spectra (an ``OrderLaw`` or mapping)."""
        self._spectra.set_law(law)

    def set_geometry(self, geometry: RotorGeometry) -> None:
        """Log the static rotor geometry (disk, hub, shaft, vanes) of the 3D view."""
        scene = self._rotor.set_geometry(geometry)
        self._sink.guard('logging the rotor geometry', lambda: scene.log_static(self.rec))

    # ------------------------------------------------------------------ sample blocks
    def log_sensor_block(self, t0_s: float, sample_rate_hz: float,
                         channels: Mapping[str, np.ndarray], *,
                         start_index: int | None = None) -> None:
        """Buffer one block of sensor samples; full batches go out by themselves.

        Every sample becomes one row of ``rig/sensors`` (the channels of ``RAW_CHANNELS``
        as its series, NaN for a channel that no block delivered); ``x`` and ``y`` also make
        the orbit strips, ``shaft_angle`` (with ``torsion_angle``, ``x``, ``y``) the rotor
        pose when ``rotor_from_samples`` is set.  Channels may come in separate calls for
        the same samples (one per ROS topic): see ``batching.py`` for when a batch goes out.

        Parameters
        ----------
        t0_s : float
            Simulation time of the first sample (s); used when ``start_index`` is None.
        sample_rate_hz : float
            Sample rate f_s (Hz).
        channels : mapping of str to ndarray
            Channel name to samples (n,), SI units; names other than those of
            ``RAW_CHANNELS`` and ``shaft_angle`` are ignored.
        start_index : int, optional
            Running index of the first sample (default ``round(t0_s * f_s)``); sample k is
            at ``(start_index + k) / f_s``, computed in integer nanoseconds.
        """
        if not self.active:
            return
        batching.check_rate(sample_rate_hz)
        n, runs = block_runs(channels)
        if n and runs:
            first = batching.first_index(t0_s, sample_rate_hz, start_index)
            self._sink.guard('logging sensor samples',
                             lambda: self._buffer_samples(first, float(sample_rate_hz), n, runs))

    def log_sensor_array(self, t0_s: float, sample_rate_hz: float, data: np.ndarray,
                         channel_names: Sequence[str], *,
                         start_index: int | None = None) -> None:
        """Buffer a (n, len(channel_names)) block, e.g. ``SensorBlock.data`` with ``CHANNELS``.

        The same as :meth:`log_sensor_block`, without a mapping: columns whose channels are
        neighbours in the row of ``rig/sensors`` are copied as one slice.
        """
        data = check_block_array(data, channel_names)
        if not self.active:
            return
        batching.check_rate(sample_rate_hz)
        n, runs = array_runs(data, channel_names)
        if n and runs:
            first = batching.first_index(t0_s, sample_rate_hz, start_index)
            self._sink.guard('logging sensor samples',
                             lambda: self._buffer_samples(first, float(sample_rate_hz), n, runs))

    def _buffer_samples(self, first: int, fs_hz: float, n: int,
                        runs: list[tuple[int, int, np.ndarray]]) -> None:
        buf = self._samples
        if buf.needs_restart(first, fs_hz):  # a new rate, or the rig was reset
            self._send_buffered()
            buf.restart(fs_hz, first)
        for window in buf.add(first, n, runs):  # full batches (a flush sends the others)
            self._send_window(window)
            if self.split_s:
                self._part_sim_s += buf.length / buf.fs_hz
                if self._part_sim_s >= self.split_s:
                    self._next_part()

    def _send_buffered(self) -> None:
        """Send every buffered batch, complete or not, the rotor snapshots and the truth."""
        for window in self._samples.drain():
            self._send_window(window)
        self._send_pending()

    def _send_pending(self, time_s: float | None = None) -> None:
        """Send the rotor snapshots, and the series when due at ``time_s`` (None: all)."""
        self._rotor.send_snapshots(self.rec)
        if time_s is None:
            self._series.send(self.rec)
            self._views.send(self.rec)
        else:
            self._series.send_if_due(self.rec, time_s)
            self._views.send_if_due(self.rec, time_s)

    def _send_window(self, window: batching.SampleWindow) -> None:
        buf = self._samples
        samples, rows = send_sensor_rows(self.rec, buf, window, self.raw_decimation)
        self.samples_logged += samples
        self.sensor_rows_logged += rows
        send_orbit(self.rec, buf, window, self._orbit_points)
        if self._rotor.poses_from_samples:
            self._rotor.send_sample_poses(self.rec, buf, window)
        self._send_pending((window.index + 1) * buf.length / buf.fs_hz)

    def _next_part(self) -> None:
        """Close this part of the file and go on in the next (``split_s``)."""
        self._send_pending()  # what is buffered belongs to the part it was logged in
        if self._sink.split() is None:
            return
        self._part_sim_s = 0.0
        # what later rows join latest-at is logged again, so that the new part stands alone
        self._spectra.restart()
        self._states.last.clear()
        self._rotor.restart()

    # ------------------------------------------------------------------ ground truth
    def log_truth(self, time_s: float, *, speed_rpm: float, crack_depth_ratio: float,
                  crack_blades: Sequence[int] = (), crack_open_fraction: float | None = None,
                  eccentricity: float | None = None) -> None:
        """Log the rig's ground truth at ``time_s`` (s); crack changes become events.

        The values go out with the series (see ``series_batch_s``); a crack change is logged
        at once, as a state change and a text event.  The crack also colours the blades of
        the 3D view.

        Parameters
        ----------
        time_s : float
            Simulation time (s).
        speed_rpm : float
            Shaft speed (rpm).
        crack_depth_ratio : float
            Relative crack depth a/h (0 = no crack).
        crack_blades : sequence of int
            Indices of the cracked blades.
        crack_open_fraction : float or None
            Fraction of the crack that is open now (breathing), 0..1.
        eccentricity : float or None
            Disk mass eccentricity (m).
        """
        base = ENTITY_PATHS['truth']
        values = {f'{base}/{name}': float(v) for name, v in (
            ('speed_rpm', speed_rpm), ('crack_depth_ratio', crack_depth_ratio),
            ('crack_open_fraction', crack_open_fraction), ('eccentricity', eccentricity))
            if v is not None and math.isfinite(float(v))}

        def go() -> None:
            self._series.truth.add(time_s, values)
            self._series.mark(time_s)
            self._states.change(self.rec, ENTITY_PATHS['truth_crack'],
                                'crack' if crack_depth_ratio > 0 else 'no crack', time_s,
                                event_path=ENTITY_PATHS['rig_events'],
                                event_text=f'rig truth: '
                                f'{crack_state(crack_depth_ratio, crack_blades)} at '
                                f'{speed_rpm:.0f} rpm')
            self._rotor.set_crack(self.rec, time_s, crack_depth_ratio, crack_blades)
            self._series.send_if_due(self.rec, time_s)
        self._sink.guard('logging ground truth', go)

    def log_truth_columns(self, times_s: np.ndarray, *, speed_rpm: np.ndarray,
                          crack_depth_ratio: np.ndarray,
                          crack_blades: Sequence[int] = ()) -> None:
        """Log ground truth for many times at once (offline runs); state changes as events."""
        times_s = np.asarray(times_s, float)
        speed_rpm = np.broadcast_to(np.asarray(speed_rpm, float), times_s.shape)
        depth = np.broadcast_to(np.asarray(crack_depth_ratio, float), times_s.shape)
        if times_s.size == 0:
            return

        def go() -> None:  # once per session: rerun's own column API
            index = [rr.TimeColumn(TIMELINE, duration=times_s)]
            base = ENTITY_PATHS['truth']
            self.rec.send_columns(f'{base}/speed_rpm', indexes=index,
                                  columns=rr.Scalars.columns(scalars=speed_rpm))
            self.rec.send_columns(f'{base}/crack_depth_ratio', indexes=index,
                                  columns=rr.Scalars.columns(scalars=depth))
            for t, rpm, d in zip(times_s, speed_rpm, depth):
                self._states.change(self.rec, ENTITY_PATHS['truth_crack'],
                                    'crack' if d > 0 else 'no crack', t,
                                    event_path=ENTITY_PATHS['rig_events'],
                                    event_text=f'rig truth: {crack_state(d, crack_blades)}'
                                    f' at {rpm:.0f} rpm')
                self._rotor.set_crack(self.rec, t, d, crack_blades)
        self._sink.guard('logging ground truth', go)

    # ------------------------------------------------------------------ monitor output
    def log_spectrum(self, time_s: float, channel: str, orders: np.ndarray,
                     amplitude: np.ndarray, *, force: bool = False) -> bool:
        """Log one rolling order spectrum of ``channel`` at ``time_s`` (s).

        Bins below order 0.5 (DC) and above ``max_order`` are dropped.  Besides the full
        spectrum (grey bars) the frame holds two marker series, the amplitude at the law's
        aero orders (blue) and at its crack-indicator orders (red), and one waterfall line
        (order, time, level in dB above the first frame's median).

        Parameters
        ----------
        time_s : float
            Simulation time of the frame (end of its window, s).
        channel : str
            Channel name (``x``, ``y``, ``torsion_angle``, ...).
        orders : ndarray (m,)
            Order of each bin (multiples of the rotation frequency), increasing.
        amplitude : ndarray (m,)
            Amplitude of each bin in the channel's SI unit; shown in um (lateral),
            urad (torsion angle) or mrad/s (torsion rate).
        force : bool
            Log even if the ``spectrum_rate_hz`` limit would drop this frame.

        Returns
        -------
        bool
            True if the frame was logged.
        """
        orders = np.asarray(orders, float)
        amplitude = np.asarray(amplitude, float)
        if orders.shape != amplitude.shape or orders.ndim != 1:
            raise ValueError(f'orders.shape={orders.shape} and amplitude.shape='
                             f'{amplitude.shape} must be the same 1-D shape')
        if not self.active or not self._spectra.accept(time_s, channel, force):
            return False
        keep = self._spectra.keep(orders)
        def go() -> None:
            self._spectra.log(self.rec, self._series, time_s, channel, orders[keep],
                              amplitude[keep])
            self._series.send_if_due(self.rec, time_s)
        self._sink.guard('logging a spectrum', go)
        return True

    def log_spectra(self, times_s: Sequence[float], channel: str, orders: np.ndarray,
                    amplitudes: np.ndarray) -> int:
        """Log a sequence of spectrum frames, ``amplitudes`` (frames, bins); return how many."""
        amplitudes = np.asarray(amplitudes, float)
        return sum(self.log_spectrum(float(t), channel, orders, amp)
                   for t, amp in zip(times_s, amplitudes))

    def log_detector(self, time_s: float, state: str,
                     indicators: Mapping[str, float] | None = None) -> None:
        """Log the detector state (a state change only when it changes) and its indicators.

        ``indicators`` (name -> value) become time series
        ``monitor/indicators/<group>/<name>`` (``layout.indicator_group``),
        sent with the series (see ``series_batch_s``).
        """
        base = ENTITY_PATHS['indicators']
        values = {f'{base}/{indicator_group(name)}/{path_part(name)}': value
                  for name, value in (indicators or {}).items()}

        def go() -> None:
            if values:
                self._series.indicators.add(time_s, values)
                self._series.mark(time_s)
            self._states.change(self.rec, ENTITY_PATHS['detector_state'], str(state), time_s)
            self._series.send_if_due(self.rec, time_s)
        self._sink.guard('logging the detector state', go)

    def log_indicator_columns(self, times_s: np.ndarray,
                              indicators: Mapping[str, np.ndarray]) -> None:
        """Log indicator time series for many times at once (offline runs)."""
        times_s = np.asarray(times_s, float)
        if times_s.size == 0:
            return

        def go() -> None:  # once per session: rerun's own column API
            index = [rr.TimeColumn(TIMELINE, duration=times_s)]
            for name, values in indicators.items():
                self.rec.send_columns(
                    f"{ENTITY_PATHS['indicators']}/{indicator_group(name)}/{path_part(name)}",
                    indexes=index,
                    columns=rr.Scalars.columns(scalars=np.asarray(values, float)))
        self._sink.guard('logging indicators', go)

    def log_one_x(self, times_s: np.ndarray, speed_rpm: np.ndarray,
                  amplitude_m: Mapping[str, np.ndarray],
                  phase_lag_deg: Mapping[str, np.ndarray]) -> None:
        """Log the 1x vectors of a run (Bode and polar data, offline runs), once per session.

        ``monitor/bode/amplitude/<ch>`` (um, 0-peak) and ``monitor/bode/phase_lag/<ch>``
        (deg, unwrapped) are indexed by ``sim_time`` and by the ``speed_rpm`` timeline (whole
        rpm): with ``speed_rpm`` selected in the time panel the Bode views plot against
        speed.  ``monitor/polar/<ch>`` is the polar loop (um; lag clockwise from the top),
        static.

        Parameters
        ----------
        times_s, speed_rpm : numpy.ndarray, shape (n,)
            Time (s) and speed (rpm) of each vector.
        amplitude_m, phase_lag_deg : mapping of channel -> numpy.ndarray (n,)
            1x amplitude, 0-peak (m), and phase lag (deg, logged as given: unwrapped by
            the session) per channel.
        """
        times_s = np.asarray(times_s, float)
        if times_s.size == 0 or not self.active:
            return

        def go() -> None:  # rerun's own column API, two timelines per row (views.py)
            rows = views.TimelineRows(0.0)
            views.one_x_rows(rows, times_s, speed_rpm, amplitude_m, phase_lag_deg)
            for ch, amp in amplitude_m.items():
                views.declare_one_x(self.rec, ch)
                points = views.polar_points(np.asarray(amp, float) * 1e6, phase_lag_deg[ch])
                self.rec.log(f"{ENTITY_PATHS['polar']}/{ch}", rr.LineStrips2D(
                    [points], colors=[CHANNEL_COLORS.get(ch, (120, 120, 120, 255))],
                    labels=[f'1x {ch}']), static=True)
            rows.send(self.rec)
        self._sink.guard('logging the 1x vectors', go)

    def log_one_x_live(self, times_s: np.ndarray, speed_rpm: np.ndarray,
                       amplitude_m: Mapping[str, np.ndarray],
                       phase_lag_deg: Mapping[str, np.ndarray]) -> None:
        """Append 1x vectors during a session (the recorder node: Bode and polar, live).

        The entities of :meth:`log_one_x`; the rows go out with the series (every
        ``series_batch_s`` of simulated time, one chunk per entity).  The polar loop is a
        strip per send on ``sim_time``, each joined to the last (the polar view shows the
        whole past).  Parameters as :meth:`log_one_x` (the phase lag unwrapped along the
        session by the caller).
        """
        times_s = np.asarray(times_s, float)
        if times_s.size == 0 or not self.active:
            return

        def go() -> None:
            views.one_x_rows(self._views, times_s, speed_rpm, amplitude_m, phase_lag_deg)
            for ch, amp in amplitude_m.items():
                if ch not in self._one_x_declared:
                    self._one_x_declared.add(ch)
                    views.declare_one_x(self.rec, ch)
                    self.rec.log(f"{ENTITY_PATHS['polar']}/{ch}", rr.LineStrips2D.from_fields(
                        colors=[CHANNEL_COLORS.get(ch, (120, 120, 120, 255))],
                        labels=[f'1x {ch}']), static=True)
                points = views.polar_points(np.asarray(amp, float) * 1e6, phase_lag_deg[ch])
                points = points[np.isfinite(points).all(axis=1)]
                if not points.size:
                    continue
                last = self._polar_last.get(ch)
                self._polar_last[ch] = points[-1]
                if last is not None:
                    points = np.vstack([last, points])
                if points.shape[0] >= 2:
                    self._views.add(f"{ENTITY_PATHS['polar']}/{ch}", times_s[-1:], points,
                                    strip=True)
            self._views.send_if_due(self.rec, float(times_s[-1]))
        self._sink.guard('logging the 1x vectors', go)

    def log_btt(self, time_s: np.ndarray, revolution: np.ndarray, speed_rpm: np.ndarray,
                deflection_m: np.ndarray, resonances: Sequence[Mapping[str, Any]] = (),
                static_z: np.ndarray | None = None, cracked_blades: Sequence[int] = (),
                explanation: str = '') -> None:
        """Log a run's blade tip timing analysis (offline runs), once per session.

        ``monitor/btt/deflection/blade_<b>`` (um, the tip deflection of blade ``b`` per
        revolution, mean over the probes) on ``sim_time``, on the ``speed_rpm`` timeline
        (whole rpm) and on the ``btt_revolution`` timeline; ``monitor/btt/resonance/
        blade_<b>`` a point (um) at each fitted crossing; ``monitor/btt/static_z`` a static
        bar chart of each blade's static-deflection change in standard deviations;
        ``monitor/btt/events`` one text line per fit and the crack decision (flagged blades
        in red, level ERROR).

        Parameters
        ----------
        time_s, revolution, speed_rpm : numpy.ndarray, shape (n,)
            Time (s), revolution number and shaft speed (rpm) of each revolution.
        deflection_m : numpy.ndarray, shape (n, B)
            Tip deflection per revolution and blade (m, NaN: none).
        resonances : sequence of mapping
            ``blade``, ``engine_order``, ``natural_frequency_hz``, ``damping_ratio``,
            ``resonance_speed_rpm``, ``amplitude_m``, ``time_s`` of each fitted crossing.
        static_z : numpy.ndarray, shape (B,), optional
            The crack decision's static ``z`` per blade (NaN: unknown).
        cracked_blades : sequence of int
            The blades the decision flagged.
        explanation : str
            The decision in words.
        """
        time_s = np.asarray(time_s, float)
        if not self.active:
            return
        ok = np.isfinite(time_s) & np.isfinite(np.asarray(speed_rpm, float))
        t, rev = time_s[ok], np.asarray(revolution, np.int64)[ok]
        speed = np.rint(np.asarray(speed_rpm, float)[ok]).astype(np.int64)
        defl = np.asarray(deflection_m, float)[ok]
        flagged = {int(b) for b in cracked_blades}
        self._sink.guard('logging the BTT analysis', lambda: self._btt.analysis(
            self.rec, self._states, t, rev, speed, defl, resonances, static_z, flagged,
            explanation))

    def log_btt_revolutions(self, time_s: np.ndarray, revolution: np.ndarray,
                            speed_rpm: np.ndarray, deflection_m: np.ndarray) -> None:
        """Append tip deflections per revolution during a session (the recorder node).

        The entities ``monitor/btt/deflection/blade_<b>`` of :meth:`log_btt`, on the same
        three timelines; the rows go out with the series (every ``series_batch_s``).

        Parameters
        ----------
        time_s, revolution, speed_rpm : numpy.ndarray, shape (n,)
            Time (s), revolution number and shaft speed (rpm) of each revolution.
        deflection_m : numpy.ndarray, shape (n, B)
            Tip deflection per revolution and blade (m, NaN: none).
        """
        time_s = np.asarray(time_s, float)
        if time_s.size == 0 or not self.active:
            return

        self._sink.guard('logging the BTT tip deflections', lambda: self._btt.revolutions(
            self.rec, self._views, time_s, revolution, speed_rpm, deflection_m))

    def log_btt_blades(self, time_s: float, phase: str, speed_rpm: float,
                       values: Mapping[str, np.ndarray], cracked: np.ndarray,
                       message: str = '') -> None:
        """Log the monitor's per-blade BTT results of one window (``monitor/btt_blades``).

        ``monitor/btt/blades/<quantity>`` one series per blade (``static_deflection`` and
        ``static_change`` in um, ``static_z``, ``frequency_change`` (relative),
        ``frequency_z``), ``monitor/btt/static_z`` the bar chart of ``|static_z|`` at the
        window's time, ``monitor/btt/flagged`` the flagged blades as a state (``none`` or
        ``blade 0``, ...), and on each change of the flagged blades a text event (ERROR
        while one is named) and the blades' deflection series recoloured (flagged red).

        Parameters
        ----------
        time_s : float
            Last arrival of the window (s).
        phase : str
            ``learning``, ``judging`` or ``paused``.
        speed_rpm : float
            Mean speed of the window (rpm).
        values : mapping of str -> numpy.ndarray (B,)
            The columns of ``monitor/btt_blades`` (``static_deflection``,
            ``static_change``, ``static_z``, ``frequency_change``, ``frequency_z``; SI).
        cracked : numpy.ndarray of bool, shape (B,)
            The blades named.
        message : str
            The result in words (the event's text).
        """
        if not self.active or not math.isfinite(float(time_s)):
            return
        flagged = tuple(int(b) for b in np.flatnonzero(np.asarray(cracked, bool)))
        self._sink.guard('logging the BTT blade results', lambda: self._btt.blades(
            self.rec, self._states, float(time_s), phase, speed_rpm, values, flagged,
            message))

    def log_alarm(self, time_s: float, level: str, message: str,
                  explanation: str = '') -> None:
        """Log an alarm transition as a text event (with its explanation) and a state change.

        The first ``alarm`` also makes the recording open there (:meth:`open_at`).

        Parameters
        ----------
        time_s : float
            Simulation time of the transition (s).
        level : str
            New alarm level: ``ok``, ``warning``, ``alarm`` (or ``stale``, ``learning``).
        message : str
            One-line summary, e.g. ``crack suspected on lateral 6x, 8x``.
        explanation : str
            Why: which orders rose above the baseline, by how much, what the law says.
        """
        lower = level.lower()
        rows = alarm_rows(level, message, explanation)

        def go() -> None:
            for row in rows:
                self._states.text(self.rec, ENTITY_PATHS['events'], time_s, row,
                                  LEVELS.get(lower, 'INFO'))
            self._states.forget(ENTITY_PATHS['detector_state'])
            self._states.change(self.rec, ENTITY_PATHS['detector_state'], lower, time_s)
        self._sink.guard('logging an alarm', go)
        if lower == 'alarm' and self.first_alarm_s is None:
            self.open_at(time_s)

    def open_at(self, time_s: float) -> None:
        """Make the recording open at ``time_s`` (s).

        The default blueprint is sent again with the time panel paused and a time selection
        around it (see ``blueprint.py``).
        """
        self.first_alarm_s = float(time_s)
        self._sink.guard('sending the blueprint', lambda: self.rec.send_blueprint(
            build_blueprint(self.spectrum_channels, alarm_s=float(time_s)),
            make_active=True, make_default=True), check=False)

    def log_event(self, time_s: float, text: str, level: str = 'INFO',
                  path: str | None = None) -> None:
        """Log a free text event (default ``monitor/events``) at ``time_s`` (s)."""
        self._sink.guard('logging an event', lambda: self._states.text(
            self.rec, path or ENTITY_PATHS['events'], time_s, text,
            LEVELS.get(level.lower(), level)))

    # ------------------------------------------------------------------ 3D rotor
    def log_rotor(self, time_s: float, *, shaft_angle: float, torsion_angle: float = 0.0,
                  disk_center: Sequence[float] = (0.0, 0.0),
                  blade_tip_deflection: np.ndarray | None = None,
                  cracked_blades: Sequence[int] | None = None,
                  crack_depth_ratio: float | None = None,
                  crack_open_fraction: float | None = None, force: bool = False) -> bool:
        """Log one 3D rotor snapshot (at most ``rotor_rate_hz`` per simulated second).

        Snapshots go out with the next batch (see ``batch_s``), as columns: the rotor pose
        on ``rotor`` and the deflected blades on ``rotor/blades``.  The first snapshot turns
        ``rotor_from_samples`` off.

        Parameters
        ----------
        time_s : float
            Simulation time (s).
        shaft_angle, torsion_angle : float
            Nominal rotation angle and torsional vibration angle (rad).
        disk_center : (2,) float
            Disk centre in the fixed frame (m); exaggerated in the view.
        blade_tip_deflection : ndarray (blade_count,) or None
            Blade tip deflections (m); exaggerated in the view, zero when None.
        cracked_blades : sequence of int or None
            Blades drawn red (when the crack depth is > 0); None: those of the last
            :meth:`log_truth`.
        crack_depth_ratio : float or None
            Crack depth a/h, labels the cracked blade; None: that of the last
            :meth:`log_truth`.
        crack_open_fraction : float or None
            0..1, brightens the cracked blade while its crack is open.
        force : bool
            Log even if the rate limit would drop this snapshot.

        Returns
        -------
        bool
            True if the snapshot was taken.
        """
        if not self.active or not self._rotor.accept(time_s, force):
            return False
        crack = self._rotor.snapshot_crack(crack_depth_ratio, cracked_blades)
        center = np.zeros(2)
        given = np.asarray(disk_center, float).reshape(-1)[:2]
        center[:len(given)] = given
        deflection = (None if blade_tip_deflection is None
                      else np.asarray(blade_tip_deflection, float).reshape(-1))

        def go() -> None:
            self._rotor.snapshot(self.rec, float(time_s),
                                 float(shaft_angle) + float(torsion_angle), center, deflection,
                                 crack, None if crack_open_fraction is None
                                 else float(crack_open_fraction))
        self._sink.guard('logging the rotor', go)
        return True

    def log_rotor_snapshot(self, time_s: float, snapshot: Mapping[str, Any],
                           crack_depth_ratio: float | None = None,
                           crack_open_fraction: float | None = None,
                           force: bool = False) -> bool:
        """Log ``RigSimulator.snapshot()`` or ``ground_truth.msg_to_snapshot()``.

        ``cracked_blades`` and the crack depth come from the snapshot and the arguments
        when given, else from the last :meth:`log_truth`.
        """
        return self.log_rotor(
            time_s, shaft_angle=float(snapshot.get('shaft_angle', 0.0)),
            torsion_angle=float(snapshot.get('torsion_angle', 0.0)),
            disk_center=snapshot.get('disk_center', (0.0, 0.0)),
            blade_tip_deflection=snapshot.get('blade_tip_deflection'),
            cracked_blades=snapshot.get('cracked_blades'),
            crack_depth_ratio=crack_depth_ratio, crack_open_fraction=crack_open_fraction,
            force=force)
