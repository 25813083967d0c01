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
"""Rerun recordings of a rig session: the one module of the project that calls rerun.

A :class:`Recorder` owns one ``rerun.RecordingStream`` and writes everything a reviewer
needs on one timeline, ``sim_time`` (simulation time, s): the raw sensor channels, the
shaft orbit, the rolling order spectra with the law's aero and crack-indicator orders
marked, a waterfall of those spectra over time, the detector state and every alarm
transition as a text event with its explanation, the rig's ground truth (speed, crack
on/off and depth) and a 3D view of the rotor (disk, blades with exaggerated deflection,
cracked blade highlighted).  A blueprint (:func:`build_blueprint`) is sent with the
recording, so that it opens in a sensible layout.

The module takes numpy arrays and plain values, never ROS messages.  It imports without
rerun installed (``Recorder`` then raises :class:`RecordingUnavailable` with the install
command), so callers need only guard the construction of a ``Recorder``.

High-rate data is buffered and goes out in batches with ``send_columns``, as ready-made
Arrow columns (no per-sample Python work, no conversion by rerun's Python layer): the raw
channels are one entity, ``rig/sensors``, with one row per sample holding the five channels
as five series (one time column and one row id per sample instead of five), cut into batches
of ``batch_s`` of simulated time (0.5 s) on the absolute sample grid, so a batch does not
depend on how the caller cut its blocks.  The orbit strips, the rotor poses and snapshots and
the ground truth go out with the same batches.  Events and state changes use ``rr.log`` at
once; geometry is logged ``static=True``.  See doc/recording.md (Cost) for the figures.

The API calls are those of rerun-sdk 0.41 (``rr.Scalars``, ``rr.set_time(timeline,
duration=...)``, ``rr.StateChange``, ``rrb.StateTimelineView``); other versions are refused
with a warning naming the pin, because the rerun API changes from release to release.

Failures of the sink (unwritable path, full disk) never raise out of the logging calls:
the recorder reports them once through ``warn`` and becomes a no-op, so the rig and the
monitor keep running.  :meth:`Recorder.close` flushes and writes the .rrd footer; call it
on shutdown (SIGINT, SIGTERM) so that ``rerun.chunk.RrdReader(path).store()`` reads the
file.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import os
import sys
import time
from typing import Any, Callable, Iterable, Mapping, Sequence

import numpy as np

try:  # rerun is optional: everything else in the package runs without it
    import pyarrow as pa  # a dependency of rerun-sdk
    import rerun as rr
    import rerun.blueprint as rrb
except ImportError:  # pragma: no cover - exercised only without rerun installed
    pa = None
    rr = None
    rrb = None

__all__ = [
    'APPLICATION_ID', 'ENTITY_PATHS', 'LATERAL_CHANNELS', 'MAX_RAW_DECIMATION', 'RAW_CHANNELS',
    'RAW_COLUMNS',
    'RERUN_PIN',
    'Recorder', 'RecordingError', 'RecordingUnavailable', 'SPECTRUM_CHANNELS', 'TIMELINE',
    'build_blueprint', 'rerun_available', 'sink_options_from_args',
]

#: rerun-sdk release series this module is written against (see setup.py ``record``).
RERUN_PIN = '0.41'
#: Application id of every recording of the project (the viewer groups by it).
APPLICATION_ID = 'bladerotor'
#: The one timeline: simulation time, logged as a duration since t = 0.
TIMELINE = 'sim_time'
#: Largest ``raw_decimation`` (samples per min/max envelope group of ``rig/sensors``).
MAX_RAW_DECIMATION = 1000

#: Raw sensor channels recorded at the full sample rate, with their SI units.
RAW_CHANNELS: tuple[tuple[str, str], ...] = (
    ('x', 'm'), ('y', 'm'), ('torsion_angle', 'rad'), ('torsion_rate', 'rad/s'),
    ('speed', 'rad/s'),
)
#: Column of each channel in a row of ``rig/sensors`` (the order of :data:`RAW_CHANNELS`).
RAW_COLUMNS = {name: j for j, (name, _unit) in enumerate(RAW_CHANNELS)}
#: Buffer column of the shaft angle (buffered for the rotor pose, not recorded as a series).
_SHAFT_COLUMN = len(RAW_CHANNELS)
_BUFFER_COLUMNS = dict(RAW_COLUMNS, shaft_angle=_SHAFT_COLUMN)
#: Channels whose order spectra are lateral (the others are torsional).
LATERAL_CHANNELS = ('x', 'y')
#: Channels whose rolling order spectra the blueprint shows.
SPECTRUM_CHANNELS = ('torsion_angle', 'x', 'y')

#: Spectra are recorded from this order up (the DC bin, e.g. the mean torsion, would dwarf
#: every line).
_MIN_ORDER = 0.5
#: Largest number of points of one waterfall line (bins are max-pooled down to it).
_WATERFALL_POINTS = 320
#: Display scale of spectrum amplitudes: SI value times factor, with the display unit.
_SPECTRUM_DISPLAY = {
    'x': (1e6, 'um'), 'y': (1e6, 'um'), 'torsion_angle': (1e6, 'urad'),
    'torsion_rate': (1e3, 'mrad/s'), 'speed': (1.0, 'rad/s'),
}

#: Entity paths, one place: tests, docs and the blueprint use these.
ENTITY_PATHS = {
    'sensors': 'rig/sensors',                    # Scalars at fs, one series per channel
    'orbit': 'rig/orbit',                        # LineStrips2D, um, drawn y up
    'truth': 'rig/truth',                        # + /speed_rpm, /crack_depth_ratio, ...
    'truth_crack': 'rig/truth/crack',            # StateChange 'no crack' / 'crack'
    'rig_events': 'rig/events',                  # TextLog: ground-truth changes
    'spectrum': 'monitor/spectrum',              # + /<channel>/{amplitude,aero,crack}
    'waterfall': 'monitor/waterfall',            # + /<channel>: LineStrips3D per frame
    'indicators': 'monitor/indicators',          # + /<name>: Scalars
    'detector_state': 'monitor/state',           # StateChange: detector state
    'events': 'monitor/events',                  # TextLog: every alarm transition
    'rotor': 'rotor',                            # Transform3D: orbit + rotation
    'disk': 'rotor/disk',                        # static geometry (rotor frame)
    'blades': 'rotor/blades',                    # LineStrips3D per snapshot
    'vanes': 'stator/vanes',                     # static, fixed frame
    'config': 'session/config',                  # TextDocument, static
}

# colours (RGBA)
_GREY = (170, 170, 170, 255)
_BLADE = (190, 200, 215, 255)
_AERO = (60, 140, 255, 255)
_CRACK = (235, 60, 50, 255)
_CHANNEL_COLORS = {
    'x': (31, 119, 180, 255), 'y': (255, 127, 14, 255), 'torsion_angle': (44, 160, 44, 255),
    'torsion_rate': (148, 103, 189, 255), 'speed': (120, 120, 120, 255),
}
_STATE_COLORS = {
    'learning': (120, 120, 120, 255), 'healthy': (44, 160, 44, 255),
    'ok': (44, 160, 44, 255), 'warning': (255, 165, 0, 255), 'warn': (255, 165, 0, 255),
    'alarm': (220, 40, 40, 255), 'crack': (220, 40, 40, 255), 'no crack': (44, 160, 44, 255),
}
_LEVELS = {'ok': 'INFO', 'info': 'INFO', 'learning': 'INFO', 'healthy': 'INFO',
           'warn': 'WARN', 'warning': 'WARN', 'alarm': 'ERROR', 'error': 'ERROR',
           'stale': 'WARN', 'debug': 'DEBUG'}


#: Streams whose sink failed; never released (see :meth:`Recorder.close`).
_ABANDONED_STREAMS: list[Any] = []


def _abandoned_stream_class() -> type:
    """Return a RecordingStream subclass whose ``__del__`` does nothing (see close())."""
    class AbandonedRecordingStream(rr.RecordingStream):
        def __del__(self) -> None:
            pass
    return AbandonedRecordingStream


class RecordingError(RuntimeError):
    """The recording could not be opened (the message names the option and the cause)."""


class RecordingUnavailable(RecordingError):
    """rerun-sdk is not installed (the message gives the install command)."""


def rerun_available() -> bool:
    """Return True when rerun-sdk can be imported."""
    return rr is not None


def _check_version(warn: Callable[[str], None]) -> None:
    version = getattr(rr, '__version__', '?')
    if not version.startswith(RERUN_PIN + '.'):
        warn(f'rerun-sdk {version} is installed, the recordings are written for '
             f'rerun-sdk=={RERUN_PIN}.*; install it with: pip install "rerun-sdk=={RERUN_PIN}.*"')


def _default_warn(message: str) -> None:
    print(f'[bladerotor recording] WARNING: {message}', file=sys.stderr, flush=True)


@dataclasses.dataclass(frozen=True)
class RotorGeometry:
    """Geometry of the 3D rotor view (m, rad); from a RigConfig or plain values."""

    blade_count: int = 5
    vane_count: int = 7
    disk_inner_radius: float = 0.01
    disk_outer_radius: float = 0.1
    disk_thickness: float = 0.02
    blade_length: float = 0.08
    blade_setting_angle: float = math.radians(30.0)

    @classmethod
    def from_config(cls, config: Any) -> 'RotorGeometry':
        """Return the geometry of a RigConfig (or of any object/mapping with those names)."""
        get = (config.get if isinstance(config, Mapping)
               else lambda name, default: getattr(config, name, default))
        return cls(**{f.name: type(f.default)(get(f.name, f.default))
                      for f in dataclasses.fields(cls)})


def build_blueprint(spectrum_channels: Sequence[str] = SPECTRUM_CHANNELS,
                    indicator_names: Sequence[str] = (),
                    orbit_window_s: float = 0.25) -> 'rrb.Blueprint':
    """Return the layout the recording opens with.

    Left column: time series (lateral x and y, torsion, speed, ground truth and crack
    indicators) and a state timeline (rig truth against detector state).  Middle: the
    rolling order spectra (one tab per channel, aero orders blue, crack orders red) and the
    waterfall.  Right: the 3D rotor, the shaft orbit and the event log.

    Parameters
    ----------
    spectrum_channels : sequence of str
        Channels with an order-spectrum tab.
    indicator_names : sequence of str
        Not needed for the layout (the indicator view shows ``monitor/indicators/**``);
        accepted so that callers may pass what they log.
    orbit_window_s : float
        Time window of the orbit view before the time cursor (s).

    Returns
    -------
    rerun.blueprint.Blueprint
    """
    _require_rerun()
    past = rrb.VisibleTimeRange(TIMELINE, start=rrb.TimeRangeBoundary.infinite(),
                                end=rrb.TimeRangeBoundary.cursor_relative())
    recent = rrb.VisibleTimeRange(
        TIMELINE, start=rrb.TimeRangeBoundary.cursor_relative(seconds=-float(orbit_window_s)),
        end=rrb.TimeRangeBoundary.cursor_relative())
    series = rrb.Vertical(
        _sensor_view('Lateral x, y (m)', ('x', 'y')),
        rrb.Tabs(
            _sensor_view('Torsion angle (rad)', ('torsion_angle',)),
            _sensor_view('Torsion rate (rad/s)', ('torsion_rate',)),
            _sensor_view('Speed (rad/s)', ('speed',)),
        ),
        rrb.Tabs(
            rrb.TimeSeriesView(name='Crack indicators (dB over baseline)',
                               origin=ENTITY_PATHS['indicators']),
            rrb.TimeSeriesView(name='Ground truth: crack depth a/h', origin='/',
                               contents=[f"{ENTITY_PATHS['truth']}/crack_depth_ratio"]),
            rrb.TimeSeriesView(name='Ground truth: speed (rpm)', origin='/',
                               contents=[f"{ENTITY_PATHS['truth']}/speed_rpm"]),
        ),
        rrb.StateTimelineView(name='Crack (truth) vs detector', origin='/',
                              contents=[ENTITY_PATHS['truth_crack'],
                                        ENTITY_PATHS['detector_state']]),
        row_shares=[3, 2, 3, 1.5],
    )
    spectrum_tabs = [
        rrb.BarChartView(name=f'Order spectrum {ch}', origin=f"{ENTITY_PATHS['spectrum']}/{ch}")
        for ch in spectrum_channels]
    waterfall_tabs = [
        rrb.Spatial3DView(
            name=f'Waterfall {ch} (order, time, dB)',
            origin=f"{ENTITY_PATHS['waterfall']}/{ch}", time_ranges=past,
            eye_controls=rrb.EyeControls3D(position=(20.0, -22.0, 18.0),
                                           look_target=(20.0, 4.0, 2.0),
                                           eye_up=(0.0, 0.0, 1.0)))
        for ch in spectrum_channels]
    spectra = rrb.Vertical(rrb.Tabs(*spectrum_tabs), rrb.Tabs(*waterfall_tabs))
    rotor = rrb.Vertical(
        rrb.Spatial3DView(name='Rotor (deflection exaggerated)', origin='/',
                          contents=['rotor/**', 'stator/**'],
                          eye_controls=rrb.EyeControls3D(position=(0.0, -0.45, 0.35),
                                                         look_target=(0.0, 0.0, 0.0),
                                                         eye_up=(0.0, 0.0, 1.0))),
        rrb.Spatial2DView(name='Shaft orbit (um, y up)', origin=ENTITY_PATHS['orbit'],
                          time_ranges=recent),
        rrb.TextLogView(name='Events', origin='/',
                        contents=[ENTITY_PATHS['events'], ENTITY_PATHS['rig_events']]),
        row_shares=[3, 2, 2],
    )
    return rrb.Blueprint(
        rrb.Horizontal(series, spectra, rotor, column_shares=[4, 3, 3]),
        rrb.TimePanel(timeline=TIMELINE),
        rrb.SelectionPanel(state='collapsed'),
        rrb.BlueprintPanel(state='collapsed'),
        auto_views=False,
    )


def _sensor_view(name: str, channels: Sequence[str]) -> 'rrb.TimeSeriesView':
    """Return a time series view of ``rig/sensors`` that draws only ``channels``.

    The five channels are five series of one entity; the view hides the others with a
    ``SeriesLines:visible_series`` override (they stay in its legend, greyed out, and a click
    there shows them).
    """
    sensors = ENTITY_PATHS['sensors']
    visible = [ch in channels for ch, _unit in RAW_CHANNELS]
    return rrb.TimeSeriesView(
        name=name, origin=sensors, contents=['$origin'],
        overrides={f'/{sensors}': rr.SeriesLines.from_fields(visible_series=visible)})


def _require_rerun() -> None:
    if rr is None:
        raise RecordingUnavailable(
            f'recording needs rerun-sdk {RERUN_PIN}: pip install "rerun-sdk=={RERUN_PIN}.*"')


def sink_options_from_args(args: Any) -> dict[str, Any]:
    """Return Recorder keyword arguments from argparse options added by ``add_sink_arguments``."""
    return {
        'rrd_path': getattr(args, 'rrd', None),
        'spawn': bool(getattr(args, 'spawn_viewer', False)),
        'connect_url': getattr(args, 'connect', None),
        'serve_web': bool(getattr(args, 'serve_web', False)),
        'web_port': int(getattr(args, 'web_port', 9090)),
        'grpc_port': int(getattr(args, 'grpc_port', 9876)),
        'raw_decimation': int(getattr(args, 'rrd_decimation', 1) or 1),
    }


def add_decimation_argument(parser: Any) -> None:
    """Add ``--rrd-decimation K`` (see ``Recorder(raw_decimation=...)``) to a parser."""
    def decimation(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            value = 0
        if not 1 <= value <= MAX_RAW_DECIMATION:
            raise argparse.ArgumentTypeError(
                f'{text!r} is out of range: allowed integers 1 to {MAX_RAW_DECIMATION}')
        return value

    parser.add_argument('--rrd-decimation', type=decimation, default=1, metavar='K',
                        help='record the raw channels as a min/max envelope of K samples '
                        '(2 rows per K samples; default 1: every sample)')


def add_sink_arguments(parser: Any, rrd_default: str | None = None) -> None:
    """Add the recording options (--rrd, --spawn-viewer, --connect, --serve-web) to a parser."""
    group = parser.add_argument_group('recording (rerun)')
    group.add_argument('--rrd', metavar='FILE.rrd', default=rrd_default,
                       help='write a rerun recording to this file'
                       + (f' (default {rrd_default})' if rrd_default else ''))
    group.add_argument('--spawn-viewer', action='store_true',
                       help='start a native rerun viewer and stream to it')
    group.add_argument('--connect', metavar='URL', default=None,
                       help='stream to a running viewer, e.g. rerun+http://127.0.0.1:9876/proxy')
    group.add_argument('--serve-web', action='store_true',
                       help='serve the web viewer on localhost (see --web-port)')
    group.add_argument('--web-port', type=int, default=9090, help='web viewer port (9090)')
    group.add_argument('--grpc-port', type=int, default=9876,
                       help='gRPC port of the spawned or served viewer (9876)')
    add_decimation_argument(group)


class Recorder:
    """One rerun recording of a session: file, viewer or web viewer, or several at once.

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
    orbit_period_s : float
        Simulated time covered by one orbit strip (s); the batch is a whole number of them.
    raw_decimation : int
        1 (default): every sample is a row of ``rig/sensors``.  K > 1: each group of K
        samples (on the absolute sample grid) becomes two rows, the group's minimum of each
        channel at its first sample and the maximum at its middle sample, so the time series
        draw the signal's envelope at 2/K of the rows.  The cost of a recording is mostly
        per row (doc/recording.md, Cost); the spectra, orbit and rotor pose still come from
        every sample.
    rotor_from_samples : bool
        Derive the 3D rotor pose (rotation shaft_angle + torsion_angle, disk centre from the
        probe's x, y) from the buffered samples, at ``rotor_rate_hz``, for sessions without
        rotor snapshots.  The first :meth:`log_rotor_snapshot` turns it off: the snapshots
        (true disk centre, blade deflections) are the better source.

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
                 recording_id: str | None = None, recording_name: str | None = None,
                 spectrum_channels: Sequence[str] = SPECTRUM_CHANNELS,
                 warn: Callable[[str], None] | None = None,
                 flush_interval_s: float = 2.0, rotor_rate_hz: float = 30.0,
                 orbit_points: int = 400, spectrum_rate_hz: float = 2.0,
                 max_order: float = 40.0, batch_s: float = 0.5,
                 orbit_period_s: float = 0.05, raw_decimation: int = 1,
                 rotor_from_samples: bool = False) -> None:
        _require_rerun()
        self._warn = warn or _default_warn
        _check_version(self._warn)
        if not (rrd_path or spawn or connect_url or serve_web):
            raise RecordingError('no recording sink: give rrd_path, spawn, connect_url or '
                                 'serve_web')
        if rotor_rate_hz <= 0:
            raise ValueError(f'rotor_rate_hz={rotor_rate_hz!r} must be > 0 (Hz)')
        if spectrum_rate_hz <= 0:
            raise ValueError(f'spectrum_rate_hz={spectrum_rate_hz!r} must be > 0 (Hz)')
        if max_order <= 0:
            raise ValueError(f'max_order={max_order!r} must be > 0')
        if orbit_points < 2:
            raise ValueError(f'orbit_points={orbit_points!r} must be an integer >= 2')
        if not (math.isfinite(orbit_period_s) and orbit_period_s > 0):
            raise ValueError(f'orbit_period_s={orbit_period_s!r} must be > 0 (s)')
        if isinstance(raw_decimation, bool) or int(raw_decimation) != raw_decimation \
                or not 1 <= raw_decimation <= MAX_RAW_DECIMATION:
            raise ValueError(f'raw_decimation={raw_decimation!r} must be an integer in '
                             f'[1, {MAX_RAW_DECIMATION}] (samples per envelope group)')
        if not (math.isfinite(batch_s) and batch_s >= orbit_period_s):
            raise ValueError(f'batch_s={batch_s!r} must be >= orbit_period_s='
                             f'{orbit_period_s!r} (s)')
        self.rrd_path = None if rrd_path is None else os.fspath(rrd_path)
        self.web_url: str | None = None
        self.spectrum_channels = tuple(spectrum_channels)
        self._flush_interval_s = float(flush_interval_s)
        self._rotor_period_s = 1.0 / float(rotor_rate_hz)
        self._orbit_points = int(orbit_points)
        self._active = False
        self._failed = False
        self._last_flush = time.monotonic()
        self._last_rotor_time = -math.inf
        self._last_states: dict[str, str] = {}
        self._markers: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        self._waterfall_ref: dict[str, float] = {}
        self._geometry: RotorGeometry | None = None
        self._deflection_gain: float | None = None
        self._orbit_gain: float | None = None
        self._blades_signature: tuple | None = None
        self._spectrum_period_s = 1.0 / float(spectrum_rate_hz)
        self._last_spectrum_time: dict[str, float] = {}
        self._abscissa: dict[str, tuple[int, float, float]] = {}
        self.max_order = float(max_order)
        self.samples_logged = 0  # samples covered by the rows of rig/sensors sent
        self.sensor_rows_logged = 0  # rows of rig/sensors sent (= samples when not decimated)
        self.raw_decimation = int(raw_decimation)
        self.rotor_from_samples = bool(rotor_from_samples)
        self._batch_s = float(batch_s)
        self._orbit_period_s = float(orbit_period_s)
        self._samples = _SampleBuffer()
        self._snapshots: list[tuple] = []
        self._truth_rows: list[tuple] = []
        self._indicator_rows: dict[str, list[tuple[float, float]]] = {}
        self._pending_indicators = 0
        self._snapshot_mode = False
        self._crack: tuple[float, tuple[int, ...]] = (0.0, ())
        self.rec = rr.RecordingStream(APPLICATION_ID, recording_id=recording_id,
                                      send_properties=True)
        self._blueprint = build_blueprint(self.spectrum_channels)
        sinks = []
        try:
            if self.rrd_path:
                self._check_writable(self.rrd_path)
                sinks.append(rr.FileSink(self.rrd_path))
            if spawn:
                rr.spawn(port=grpc_port, connect=False, recording=self.rec)
                sinks.append(rr.GrpcSink(f'rerun+http://127.0.0.1:{grpc_port}/proxy'))
            if connect_url:
                sinks.append(rr.GrpcSink(connect_url))
            if serve_web:
                sinks.append(rr.GrpcServerSink(bind_ip='127.0.0.1', port=grpc_port))
            self.rec.set_sinks(*sinks, default_blueprint=self._blueprint)
            if serve_web:
                grpc_url = f'rerun+http://127.0.0.1:{grpc_port}/proxy'
                rr.serve_web_viewer(web_port=web_port, open_browser=False, connect_to=grpc_url)
                self.web_url = f'http://127.0.0.1:{web_port}/?url={grpc_url}'
        except (RuntimeError, OSError, ValueError) as exc:
            what = f'rrd={self.rrd_path!r}' if self.rrd_path else 'viewer'
            raise RecordingError(f'cannot open the recording ({what}): {exc}') from None
        if recording_name:
            self.rec.send_recording_name(recording_name)
        self._active = True

    # ------------------------------------------------------------------ life cycle
    @staticmethod
    def _check_writable(path: str) -> None:
        directory = os.path.dirname(os.path.abspath(path))
        if not os.path.isdir(directory):
            raise RecordingError(f'rrd={path!r} cannot be written: directory {directory!r} '
                                 'does not exist')
        try:
            with open(path, 'ab'):
                pass
        except OSError as exc:
            raise RecordingError(f'rrd={path!r} cannot be written: {exc.strerror}') from None

    @property
    def active(self) -> bool:
        """True while the recording accepts data (False after close or a sink failure)."""
        return self._active

    def _fail(self, exc: BaseException, where: str) -> None:
        if self._active:
            self._active = False
            self._failed = True
            target = f'rrd={self.rrd_path!r}' if self.rrd_path else 'viewer'
            self._warn(f'recording stopped ({target}) while {where}: {exc}; the session goes '
                       'on without a recording')

    def _guard(self, where: str, fn: Callable[[], None], check: bool = True) -> None:
        if not self._active:
            return
        try:
            fn()
        except Exception as exc:  # noqa: BLE001 - a sink failure must not stop the rig
            self._fail(exc, where)
            return
        now = time.monotonic()
        if check and now - self._last_flush > self._flush_interval_s:
            self._last_flush = now
            self._check_sink()

    def flush(self, timeout_s: float = 3.0) -> bool:
        """Send every buffered batch (also an incomplete one) and push it to the sinks.

        Returns False (and warns once) if a sink failed.  Not needed in normal use: full
        batches go out by themselves and :meth:`close` sends the rest.  A batch cut by a
        flush goes out in two parts; a channel that had not yet delivered the first part
        (another ROS topic) is NaN in those rows and its samples become extra rows.
        """
        self._guard('flushing', self._send_buffered, check=False)
        return self._check_sink(timeout_s)

    def _check_sink(self, timeout_s: float = 3.0) -> bool:
        """Health check: flush rerun's queues and look at the disk (warns once on failure)."""
        if not self._active:
            return False
        try:
            self.rec.flush(timeout_sec=timeout_s)
        except Exception as exc:  # noqa: BLE001
            self._fail(exc, 'flushing')
            return False
        if self.rrd_path and not self._disk_ok():
            return False
        return True

    def _disk_ok(self) -> bool:
        try:
            free = os.statvfs(os.path.dirname(os.path.abspath(self.rrd_path))).f_bavail
        except OSError:
            return True
        if free > 0:
            return True
        self._fail(OSError(28, 'No space left on device'), 'writing')
        return False

    def close(self) -> None:
        """Flush and close the sinks; the .rrd then has its footer (safe to call twice)."""
        if self.rec is None:
            return
        if self._active:
            self._guard('closing', self._send_buffered, check=False)
        if self._active:
            try:
                self.rec.flush(timeout_sec=30.0)
            except Exception as exc:  # noqa: BLE001
                self._fail(exc, 'closing')
        self._active = False
        if self._failed:
            # after a sink failure rerun-sdk 0.41 blocks in disconnect() and in the stream's
            # __del__ (which disconnects orphans): keep the broken stream referenced
            _ABANDONED_STREAMS.append(self.rec)
            try:
                self.rec.__class__ = _abandoned_stream_class()
            except TypeError:  # pragma: no cover - a future RecordingStream layout
                pass
            # and its at-exit flush would wait for the dead writer forever: our recorders
            # are closed explicitly, so the hook is not needed
            rr.unregister_shutdown()
        else:
            try:
                self.rec.disconnect()
            except Exception as exc:  # noqa: BLE001
                self._warn(f'closing the recording: {exc}')
        self.rec = None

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
            Rig settings; their names are those of ``bladerotor_ros.config.PARAMETERS``.
        law : OrderLaw or None
            Orders to mark (``lateral_aero``, ``lateral_crack``, ``torsion_aero``,
            ``torsion_crack``); from ``laws.order_law`` of the config when None.
        config_text : str or None
            Markdown shown as the session's configuration (default: a table of ``config``).
        """
        values = _config_values(config)
        if law is None and values:
            law = _law_for(values)
        if law is not None:
            self.set_law(law)
        if values:
            self.set_geometry(RotorGeometry.from_config(values))
        text = config_text if config_text is not None else _config_markdown(values, law)
        self._guard('logging the configuration', lambda: self.rec.log(
            ENTITY_PATHS['config'], rr.TextDocument(text, media_type='text/markdown'),
            static=True))
        self._declare_series()

    def set_law(self, law: Any) -> None:
        """Set the aero and crack orders marked on the spectra (an ``OrderLaw`` or mapping)."""
        get = law.get if isinstance(law, Mapping) else lambda k: getattr(law, k)
        lateral = (np.asarray(get('lateral_aero'), float), np.asarray(get('lateral_crack'), float))
        torsion = (np.asarray(get('torsion_aero'), float), np.asarray(get('torsion_crack'), float))
        for channel, _unit in RAW_CHANNELS:
            self._markers[channel] = lateral if channel in LATERAL_CHANNELS else torsion

    def set_geometry(self, geometry: RotorGeometry) -> None:
        """Log the static rotor geometry (disk, hub, shaft, vanes) of the 3D view."""
        self._geometry = geometry
        self._guard('logging the rotor geometry', lambda: self._log_geometry(geometry))

    def _log_geometry(self, g: RotorGeometry) -> None:
        rec = self.rec
        ring = np.linspace(0.0, 2 * math.pi, 73)
        half = g.disk_thickness / 2
        rim = [np.column_stack([g.disk_outer_radius * np.cos(ring),
                                g.disk_outer_radius * np.sin(ring), np.full_like(ring, z)])
               for z in (-half, half)]
        hub = [np.column_stack([g.disk_inner_radius * np.cos(ring),
                                g.disk_inner_radius * np.sin(ring), np.full_like(ring, z)])
               for z in (-half, half)]
        mark = [np.array([[g.disk_inner_radius, 0, half], [g.disk_outer_radius, 0, half]])]
        rec.log(ENTITY_PATHS['disk'], rr.Cylinders3D(
            lengths=[g.disk_thickness], radii=[g.disk_outer_radius], centers=[[0, 0, 0]],
            colors=[(110, 120, 140, 255)], fill_mode='solid'), static=True)
        rec.log(f"{ENTITY_PATHS['disk']}/edges", rr.LineStrips3D(
            rim + hub + mark, colors=[_GREY] * 4 + [(255, 220, 0, 255)],
            radii=[0.0008] * 4 + [0.002]), static=True)
        shaft_z = 3 * g.disk_outer_radius
        rec.log('rotor/shaft', rr.LineStrips3D(
            [[[0, 0, -shaft_z], [0, 0, shaft_z]]], radii=[g.disk_inner_radius * 0.6],
            colors=[(90, 90, 90, 255)]), static=True)
        vane_r0 = g.disk_outer_radius + g.blade_length * 1.15
        vane_r1 = vane_r0 + 0.3 * g.blade_length
        ang = 2 * math.pi * np.arange(g.vane_count) / g.vane_count
        vanes = [[[vane_r0 * math.cos(a), vane_r0 * math.sin(a), 0.0],
                  [vane_r1 * math.cos(a), vane_r1 * math.sin(a), 0.0]] for a in ang]
        rec.log(ENTITY_PATHS['vanes'], rr.LineStrips3D(
            vanes, radii=0.003, colors=[_AERO],
            labels=[f'vane {i}' for i in range(g.vane_count)], show_labels=False), static=True)

    def _declare_series(self) -> None:
        def go() -> None:
            k = self.raw_decimation
            envelope = f', min/max of {k} samples' if k > 1 else ''
            self.rec.log(ENTITY_PATHS['sensors'], rr.SeriesLines(
                names=[f'{channel} ({unit}{envelope})' for channel, unit in RAW_CHANNELS],
                colors=[_CHANNEL_COLORS[channel] for channel, _unit in RAW_CHANNELS],
                widths=[1.0] * len(RAW_CHANNELS)), static=True)
            # the orbit strips go out as columns of points only; their look is static
            self.rec.log(ENTITY_PATHS['orbit'], rr.LineStrips2D.from_fields(
                colors=[_CHANNEL_COLORS['x']], radii=[-1.0]), static=True)
            self.rec.log(f"{ENTITY_PATHS['truth']}/crack_depth_ratio", rr.SeriesLines(
                names=['crack depth a/h (truth)'], colors=[_CRACK], widths=[2.5]),
                static=True)
            self.rec.log(ENTITY_PATHS['truth_crack'], rr.StateConfiguration(
                values=['no crack', 'crack'], labels=['no crack (truth)', 'crack (truth)'],
                colors=[_STATE_COLORS['no crack'], _STATE_COLORS['crack']]), static=True)
            states = ('learning', 'healthy', 'warning', 'alarm')
            self.rec.log(ENTITY_PATHS['detector_state'], rr.StateConfiguration(
                values=list(states), labels=[f'detector: {v}' for v in states],
                colors=[_STATE_COLORS[v] for v in states]), static=True)
        self._guard('declaring the series', go)

    # ------------------------------------------------------------------ sample blocks
    def log_sensor_block(self, t0_s: float, sample_rate_hz: float,
                         channels: Mapping[str, np.ndarray], *,
                         start_index: int | None = None) -> None:
        """Buffer one block of sensor samples; full batches go out by themselves.

        Every sample becomes one row of ``rig/sensors`` (the channels of
        :data:`RAW_CHANNELS` as its series, NaN for a channel that no block delivered);
        ``x`` and ``y`` also make the orbit strips, ``shaft_angle`` (with ``torsion_angle``,
        ``x``, ``y``) the rotor pose when ``rotor_from_samples`` is set.  Channels may come in
        separate calls for the same samples (one per ROS topic): a batch goes out when every
        channel seen so far has filled it and samples of the next batch have arrived, or
        once samples two batches later arrive (a channel whose block was lost is then NaN in
        those rows).  Samples more than a batch older than the newest ones (the rig was
        reset) start a new sample grid.

        Parameters
        ----------
        t0_s : float
            Simulation time of the first sample (s); used when ``start_index`` is None.
        sample_rate_hz : float
            Sample rate f_s (Hz).
        channels : mapping of str to ndarray
            Channel name to samples (n,), SI units; names other than those of
            :data:`RAW_CHANNELS` and ``shaft_angle`` are ignored.
        start_index : int, optional
            Running index of the first sample (default ``round(t0_s * f_s)``); sample k is
            at ``(start_index + k) / f_s``, computed in integer nanoseconds.
        """
        if not self._active:
            return
        _check_rate(sample_rate_hz)
        names = [name for name in channels if name in _BUFFER_COLUMNS]
        if not names:
            return
        n = len(channels[names[0]])
        runs = []
        for name in names:
            values = np.asarray(channels[name], dtype=np.float64)
            if values.shape != (n,):
                raise ValueError(f'channel {name!r} has shape {values.shape}, expected ({n},)')
            runs.append((_BUFFER_COLUMNS[name], 1, values[:, None]))
        if n:
            first = _first_index(t0_s, sample_rate_hz, start_index)
            self._guard('logging sensor samples',
                        lambda: self._buffer_samples(first, float(sample_rate_hz), n, runs))

    def log_sensor_array(self, t0_s: float, sample_rate_hz: float, data: np.ndarray,
                         channel_names: Sequence[str], *,
                         start_index: int | None = None) -> None:
        """Buffer a (n, len(channel_names)) block, e.g. ``SensorBlock.data`` with ``CHANNELS``.

        The same as :meth:`log_sensor_block`, without a mapping: columns whose channels are
        neighbours in the row of ``rig/sensors`` are copied as one slice.
        """
        data = np.asarray(data, dtype=np.float64)
        if data.ndim != 2 or data.shape[1] != len(channel_names):
            raise ValueError(f'data.shape={data.shape} must be (n, {len(channel_names)}) for '
                             f'channel_names={tuple(channel_names)}')
        if not self._active:
            return
        _check_rate(sample_rate_hz)
        n = data.shape[0]
        runs = [(column, width, data[:, a:a + width])
                for a, width, column in _column_runs(tuple(channel_names))]
        if n and runs:
            first = _first_index(t0_s, sample_rate_hz, start_index)
            self._guard('logging sensor samples',
                        lambda: self._buffer_samples(first, float(sample_rate_hz), n, runs))

    def _buffer_samples(self, first: int, fs_hz: float, n: int,
                        runs: list[tuple[int, int, np.ndarray]]) -> None:
        buf = self._samples
        if buf.fs_hz != fs_hz:  # new rate: a new sample grid
            self._send_buffered()
            buf.restart(fs_hz, self._batch_s, self._orbit_period_s, first,
                        self.raw_decimation)
        elif buf.newest is not None and first < (buf.newest - 1) * buf.length:
            # back in time by more than a batch (the rig was reset): start a new grid
            self._send_buffered()
            buf.restart(fs_hz, self._batch_s, self._orbit_period_s, first,
                        self.raw_decimation)
        length = buf.length
        k = 0
        while k < n:
            window_index, row = divmod(first + k, length)
            m = min(n - k, length - row)
            window = buf.windows.get(window_index)
            if window is None:
                window = buf.windows[window_index] = _SampleWindow(window_index, length)
            for column, width, source in runs:
                if column == _SHAFT_COLUMN:
                    window.shaft[row:row + m] = source[k:k + m, 0]
                else:
                    window.values[row:row + m, column:column + width] = source[k:k + m]
                for c in range(column, column + width):
                    window.cover[c].append((row, row + m))
                    window.counts[c] += m
            k += m
        for column, width, _source in runs:
            buf.seen.update(range(column, column + width))
        buf.newest = window_index if buf.newest is None else max(buf.newest, window_index)
        for index in sorted(buf.windows):
            # complete and a later batch begun (a channel not seen yet may still come for
            # this one, e.g. another topic matched a moment later), or two batches behind
            if index <= buf.newest - 2 or (index < buf.newest
                                           and buf.complete(buf.windows[index])):
                self._send_window(buf.windows.pop(index))

    def _send_buffered(self) -> None:
        """Send every buffered batch, complete or not, the rotor snapshots and the truth."""
        buf = self._samples
        for index in sorted(buf.windows):
            self._send_window(buf.windows.pop(index))
        self._send_snapshots()
        self._send_truth()
        self._send_indicators()

    def _send_window(self, window: '_SampleWindow') -> None:
        buf = self._samples
        length = buf.length
        base = window.index * length
        values = window.values
        full = all(window.full(c) for c in range(_SHAFT_COLUMN))
        samples = length
        if not full:
            raw_mask = np.column_stack([window.mask(c) for c in range(_SHAFT_COLUMN)])
            values[~raw_mask] = np.nan
            samples = int(raw_mask.any(axis=1).sum())
        k = self.raw_decimation
        if k > 1:
            values, rows = _envelope(values, k)
        else:
            rows = np.arange(length, dtype=np.int64)
        if not full:
            present = ~np.isnan(values).all(axis=1)
            values, rows = values[present], rows[present]
        if len(rows):
            self.rec.send_columns(ENTITY_PATHS['sensors'],
                                  indexes=[_TimeNs(buf.ns(base + rows))],
                                  columns=[_Column(rr.Scalars.descriptor_scalars(),
                                                   _f64_lists(values))])
            self.samples_logged += samples
            self.sensor_rows_logged += len(rows)
        self._send_orbit(window)
        if self.rotor_from_samples and not self._snapshot_mode:
            self._send_sample_poses(window)
        self._send_snapshots()
        self._send_truth()
        self._send_indicators()

    def _send_orbit(self, window: '_SampleWindow') -> None:
        buf = self._samples
        length, segment = buf.length, buf.segment
        base = window.index * length
        step = max(1, int(math.ceil(segment / self._orbit_points)))
        if window.full(0) and window.full(1):  # one strip per orbit period, all as long
            xy = window.values[:, :2].reshape(length // segment, segment, 2)[:, ::step]
            points = xy.reshape(-1, 2)
            lengths = xy.shape[1]
            ends = base + np.arange(segment - 1, length, segment, dtype=np.int64)
        else:
            both = window.mask(0) & window.mask(1)
            pieces, lengths, ends = [], [], []
            for start in range(0, length, segment):
                rows = start + np.flatnonzero(both[start:start + segment])
                if len(rows) < 2:
                    continue
                pieces.append(window.values[rows[::step], :2])
                lengths.append(len(pieces[-1]))
                ends.append(base + int(rows[-1]))
            if not pieces:
                return
            points = np.concatenate(pieces)
            lengths, ends = np.asarray(lengths), np.asarray(ends, dtype=np.int64)
        # micrometres; y negated because 2D views draw +y downward: the orbit keeps its
        # handedness (forward whirl turns counter-clockwise on screen)
        shown = np.empty(points.shape, dtype=np.float32)
        shown[:, 0] = points[:, 0] * 1e6
        shown[:, 1] = points[:, 1] * -1e6
        self.rec.send_columns(
            ENTITY_PATHS['orbit'], indexes=[_TimeNs(buf.ns(ends))],
            columns=[_Column(rr.LineStrips2D.descriptor_strips(),
                             _strip_lists(shown, lengths, 1, rows=len(ends)))])

    def _send_sample_poses(self, window: '_SampleWindow') -> None:
        """Rotor poses at rotor_rate_hz on the absolute sample grid, from the samples."""
        if self._geometry is None:
            return
        buf = self._samples
        base = window.index * buf.length
        step = max(1, int(round(buf.fs_hz * self._rotor_period_s)))
        rows = np.arange(-(-base // step) * step, base + buf.length, step, dtype=np.int64) - base
        if not window.full(_SHAFT_COLUMN):
            rows = rows[window.mask(_SHAFT_COLUMN)[rows]]
        if not len(rows):
            return
        values = np.nan_to_num(window.values[rows])  # a channel not received: 0
        index = base + rows
        ns = buf.ns(index)
        if self._blades_signature is None:
            self._send_blades(ns[:1], np.zeros((1, self._geometry.blade_count)),
                              [self._crack], [None])
        self._send_poses(ns, window.shaft[rows] + values[:, RAW_COLUMNS['torsion_angle']],
                         values[:, :2])

    # ------------------------------------------------------------------ ground truth
    def log_truth(self, time_s: float, *, speed_rpm: float, crack_depth_ratio: float,
                  crack_blades: Sequence[int] = (), crack_open_fraction: float | None = None,
                  eccentricity: float | None = None) -> None:
        """Log the rig's ground truth at ``time_s`` (s); crack changes become events.

        The values go out with the next batch (see ``batch_s``); a crack change is logged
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
        state = 'crack' if crack_depth_ratio > 0 else 'no crack'
        detail = _crack_state(crack_depth_ratio, crack_blades)

        def go() -> None:
            self._truth_rows.append((float(time_s), float(speed_rpm), float(crack_depth_ratio),
                                     None if crack_open_fraction is None
                                     else float(crack_open_fraction),
                                     None if eccentricity is None else float(eccentricity)))
            self._log_state_change(ENTITY_PATHS['truth_crack'], state, time_s,
                                   event_path=ENTITY_PATHS['rig_events'],
                                   event_text=f'rig truth: {detail} at {speed_rpm:.0f} rpm')
            self._set_crack(time_s, crack_depth_ratio, crack_blades)
            if len(self._truth_rows) >= _MAX_PENDING_ROWS:
                self._send_truth()
        self._guard('logging ground truth', go)

    def _send_truth(self) -> None:
        rows, self._truth_rows = self._truth_rows, []
        if not rows:
            return
        table = np.array([[math.nan if v is None else v for v in row] for row in rows])
        ns = np.rint(table[:, 0] * 1e9).astype(np.int64)
        base = ENTITY_PATHS['truth']
        for column, name in enumerate(('speed_rpm', 'crack_depth_ratio', 'crack_open_fraction',
                                       'eccentricity'), start=1):
            have = np.isfinite(table[:, column])
            if not have.any():
                continue
            self.rec.send_columns(
                f'{base}/{name}', indexes=[_TimeNs(ns[have])],
                columns=[_Column(rr.Scalars.descriptor_scalars(),
                                 _f64_lists(np.ascontiguousarray(table[have, column, None])))])

    def log_truth_columns(self, times_s: np.ndarray, *, speed_rpm: np.ndarray,
                          crack_depth_ratio: np.ndarray,
                          crack_blades: Sequence[int] = ()) -> None:
        """Log ground truth for many times at once (offline runs); state changes as events."""
        times_s = np.asarray(times_s, float)
        speed_rpm = np.broadcast_to(np.asarray(speed_rpm, float), times_s.shape)
        depth = np.broadcast_to(np.asarray(crack_depth_ratio, float), times_s.shape)
        if times_s.size == 0:
            return

        def go() -> None:
            index = [_TimeNs(np.rint(times_s * 1e9).astype(np.int64))]
            base = ENTITY_PATHS['truth']
            descriptor = rr.Scalars.descriptor_scalars()
            self.rec.send_columns(f'{base}/speed_rpm', indexes=index, columns=[
                _Column(descriptor, _f64_lists(np.ascontiguousarray(speed_rpm[:, None])))])
            self.rec.send_columns(f'{base}/crack_depth_ratio', indexes=index, columns=[
                _Column(descriptor, _f64_lists(np.ascontiguousarray(depth[:, None])))])
            for t, rpm, d in zip(times_s, speed_rpm, depth):
                self._log_state_change(ENTITY_PATHS['truth_crack'],
                                       'crack' if d > 0 else 'no crack', t,
                                       event_path=ENTITY_PATHS['rig_events'],
                                       event_text=f'rig truth: {_crack_state(d, crack_blades)}'
                                       f' at {rpm:.0f} rpm')
                self._set_crack(t, d, crack_blades)
        self._guard('logging ground truth', go)

    def _set_crack(self, time_s: float, depth: float, blades: Iterable[int]) -> None:
        """Track the crack for the 3D view; redraw undeflected blades when it changes."""
        crack = (round(float(depth), 4), tuple(sorted(int(b) for b in blades)) if depth > 0
                 else ())
        changed, self._crack = crack != self._crack, crack
        if (self.rotor_from_samples and not self._snapshot_mode and self._geometry is not None
                and (changed or self._blades_signature is None)):
            self._send_blades(np.array([round(float(time_s) * 1e9)], dtype=np.int64),
                              np.zeros((1, self._geometry.blade_count)), [crack], [None])

    def _log_state_change(self, path: str, state: str, time_s: float, *,
                          event_path: str | None = None, event_text: str | None = None,
                          level: str = 'INFO') -> bool:
        if self._last_states.get(path) == state:
            return False
        self._last_states[path] = state
        self.rec.set_time(TIMELINE, duration=float(time_s))
        self.rec.log(path, rr.StateChange(state=state))
        if event_path and event_text:
            self.rec.log(event_path, rr.TextLog(f't={time_s:.3f} s  {event_text}', level=level))
        return True

    # ------------------------------------------------------------------ monitor output
    def log_spectrum(self, time_s: float, channel: str, orders: np.ndarray,
                     amplitude: np.ndarray, *, force: bool = False) -> bool:
        """Log one rolling order spectrum of ``channel`` at ``time_s`` (s).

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

        Notes
        -----
        Bins below order 0.5 (DC) and above ``max_order`` are dropped.  Besides the full
        spectrum (grey bars) the frame holds two marker series, the amplitude at the law's
        aero orders (blue) and at its crack-indicator orders (red), and one waterfall line
        (order, time, level in dB above the first frame's median).
        """
        orders = np.asarray(orders, float)
        amplitude = np.asarray(amplitude, float)
        if orders.shape != amplitude.shape or orders.ndim != 1:
            raise ValueError(f'orders.shape={orders.shape} and amplitude.shape='
                             f'{amplitude.shape} must be the same 1-D shape')
        if not self._active:
            return False
        since = time_s - self._last_spectrum_time.get(channel, -math.inf)
        if (not force and 0 <= since + self._spectrum_period_s
                and since < self._spectrum_period_s * 0.999):
            return False  # (back in time by more than a period: the rig was reset)
        self._last_spectrum_time[channel] = time_s
        keep = (orders >= _MIN_ORDER) & (orders <= self.max_order)  # no DC bin
        self._guard('logging a spectrum',
                    lambda: self._log_spectrum(time_s, channel, orders[keep], amplitude[keep]))
        return True

    def log_spectra(self, times_s: Sequence[float], channel: str, orders: np.ndarray,
                    amplitudes: np.ndarray) -> int:
        """Log a sequence of spectrum frames, ``amplitudes`` (frames, bins); return how many."""
        amplitudes = np.asarray(amplitudes, float)
        return sum(self.log_spectrum(float(t), channel, orders, amp)
                   for t, amp in zip(times_s, amplitudes))

    def _log_spectrum(self, time_s: float, channel: str, orders: np.ndarray,
                      amplitude: np.ndarray) -> None:
        if len(orders) == 0:
            return
        rec = self.rec
        scale, _unit = _SPECTRUM_DISPLAY.get(channel, (1.0, ''))
        shown = amplitude * scale
        width = float(np.median(np.diff(orders))) if len(orders) > 1 else 0.1
        base = f"{ENTITY_PATHS['spectrum']}/{channel}"
        aero, crack = self._markers.get(channel, (np.empty(0), np.empty(0)))
        aero = aero[(aero >= orders[0]) & (aero <= orders[-1])]
        crack = crack[(crack >= orders[0]) & (crack <= orders[-1])]
        signature = (len(orders), float(orders[0]), float(orders[-1]))
        first = self._abscissa.get(channel) != signature
        rec.set_time(TIMELINE, duration=float(time_s))
        if first:
            # the order axis, widths and colour go with the first frame only; later frames
            # carry the values and the viewer joins the rest latest-at
            self._abscissa[channel] = signature
            rec.log(f'{base}/amplitude', rr.BarChart(
                shown.astype(np.float32), abscissa=orders.astype(np.float32), color=_GREY,
                widths=np.full(len(orders), width, dtype=np.float32)))
        else:  # values only, as a ready column (rr.BarChart converts at ~0.2 ms a call)
            self._send_bars(f'{base}/amplitude', time_s, shown)
        for name, marks, color in (('aero_orders', aero, _AERO), ('crack_orders', crack, _CRACK)):
            if not len(marks):
                continue
            peaks = _peak_near(orders, shown, marks, width).astype(np.float32)
            if first:
                rec.log(f'{base}/{name}', rr.BarChart(
                    peaks, abscissa=marks.astype(np.float32), color=color,
                    widths=np.full(len(marks), max(3 * width, 0.2), dtype=np.float32)))
            else:
                self._send_bars(f'{base}/{name}', time_s, peaks)
        if first:
            self._log_waterfall_axes(channel, aero, crack)
        self._log_waterfall(time_s, channel, orders, amplitude, first)

    def _send_bars(self, path: str, time_s: float, values: np.ndarray) -> None:
        self.rec.send_columns(path, indexes=[_TimeNs(np.array([round(time_s * 1e9)]))],
                              columns=[_Column(rr.BarChart.descriptor_values(),
                                               _tensor_f32_lists(values))])

    def _log_waterfall(self, time_s: float, channel: str, orders: np.ndarray,
                       amplitude: np.ndarray, first: bool = True) -> None:
        # waterfall: order on x, time on y (0.5 unit a second), level on z (1 unit / 10 dB)
        pool = max(1, int(math.ceil(len(orders) / _WATERFALL_POINTS)))
        m = (len(orders) // pool) * pool
        if m == 0:
            return
        o = orders[:m].reshape(-1, pool).mean(axis=1)
        a = amplitude[:m].reshape(-1, pool).max(axis=1)
        positive = a[a > 0]
        if channel not in self._waterfall_ref:
            self._waterfall_ref[channel] = float(np.median(positive)) if positive.size else 1.0
        ref = self._waterfall_ref[channel] or 1.0
        level_db = 20.0 * np.log10(np.maximum(a, ref * 1e-3) / ref)
        strip = np.column_stack([o, np.full_like(o, 0.5 * time_s),
                                 np.clip(level_db, 0.0, None) / 10.0]).astype(np.float32)
        path = f"{ENTITY_PATHS['waterfall']}/{channel}"
        if first:  # colour and width with the first line, later lines are points only
            self.rec.log(path, rr.LineStrips3D(
                [strip], colors=[_CHANNEL_COLORS.get(channel, _GREY)], radii=[-1.0]))
        else:
            self.rec.send_columns(path, indexes=[_TimeNs(np.array([round(time_s * 1e9)]))],
                                  columns=[_Column(rr.LineStrips3D.descriptor_strips(),
                                                   _strip_lists(strip, len(strip), 1, rows=1))])

    def _log_waterfall_axes(self, channel: str, aero: np.ndarray, crack: np.ndarray) -> None:
        labels, points, colors = [], [], []
        for marks, color, kind in ((aero, _AERO, 'aero'), (crack, _CRACK, 'crack')):
            for m in marks:
                points.append([m, 0.0, 0.0])
                colors.append(color)
                labels.append(f'{m:g}x {kind}')
        if points:
            self.rec.log(f"{ENTITY_PATHS['waterfall']}/{channel}/orders", rr.Points3D(
                points, colors=colors, labels=labels, radii=[0.3]), static=True)

    def log_detector(self, time_s: float, state: str,
                     indicators: Mapping[str, float] | None = None) -> None:
        """Log the detector state (a state change only when it changes) and its indicators.

        Parameters
        ----------
        time_s : float
            Simulation time (s).
        state : str
            Detector state, e.g. ``learning``, ``healthy``, ``warning``, ``alarm``.
        indicators : mapping of str to float, optional
            Crack indicators (name to value), each a time series under
            ``monitor/indicators/<name>``; sent with the next batch (see ``batch_s``).
        """
        def go() -> None:
            for name, value in (indicators or {}).items():  # sent with the next batch
                self._indicator_rows.setdefault(name, []).append((float(time_s), float(value)))
                self._pending_indicators += 1
            self._log_state_change(ENTITY_PATHS['detector_state'], str(state), time_s)
            if self._pending_indicators >= _MAX_PENDING_ROWS:
                self._send_indicators()
        self._guard('logging the detector state', go)

    def _send_indicators(self) -> None:
        rows, self._indicator_rows, self._pending_indicators = self._indicator_rows, {}, 0
        for name, values in rows.items():
            table = np.array(values)
            self.rec.send_columns(
                f"{ENTITY_PATHS['indicators']}/{_path_part(name)}",
                indexes=[_TimeNs(np.rint(table[:, 0] * 1e9).astype(np.int64))],
                columns=[_Column(rr.Scalars.descriptor_scalars(),
                                 _f64_lists(np.ascontiguousarray(table[:, 1:2])))])

    def log_indicator_columns(self, times_s: np.ndarray,
                              indicators: Mapping[str, np.ndarray]) -> None:
        """Log indicator time series for many times at once (offline runs)."""
        times_s = np.asarray(times_s, float)
        if times_s.size == 0:
            return

        def go() -> None:
            index = [rr.TimeColumn(TIMELINE, duration=times_s)]
            for name, values in indicators.items():
                self.rec.send_columns(
                    f"{ENTITY_PATHS['indicators']}/{_path_part(name)}", indexes=index,
                    columns=rr.Scalars.columns(scalars=np.asarray(values, float)))
        self._guard('logging indicators', go)

    def log_alarm(self, time_s: float, level: str, message: str,
                  explanation: str = '') -> None:
        """Log an alarm transition as a text event (with its explanation) and a state change.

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
        text = message if not explanation else f'{message}\n{explanation}'

        def go() -> None:
            self.rec.set_time(TIMELINE, duration=float(time_s))
            self.rec.log(ENTITY_PATHS['events'], rr.TextLog(
                f't={time_s:.3f} s  [{level.upper()}] {text}',
                level=_LEVELS.get(level.lower(), 'INFO')))
            self._last_states.pop(ENTITY_PATHS['detector_state'], None)
            self._log_state_change(ENTITY_PATHS['detector_state'], level.lower(), time_s)
        self._guard('logging an alarm', go)

    def log_event(self, time_s: float, text: str, level: str = 'INFO',
                  path: str | None = None) -> None:
        """Log a free text event (default ``monitor/events``) at ``time_s`` (s)."""
        def go() -> None:
            self.rec.set_time(TIMELINE, duration=float(time_s))
            self.rec.log(path or ENTITY_PATHS['events'],
                         rr.TextLog(f't={time_s:.3f} s  {text}',
                                    level=_LEVELS.get(level.lower(), level)))
        self._guard('logging an event', go)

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
        if not self._active or self._geometry is None:
            return False
        since = time_s - self._last_rotor_time
        if (not force and 0 <= since + self._rotor_period_s
                and since < self._rotor_period_s * 0.999):
            return False  # (back in time by more than a period: the rig was reset)
        self._last_rotor_time = time_s
        depth = self._crack[0] if crack_depth_ratio is None else float(crack_depth_ratio)
        blades = self._crack[1] if cracked_blades is None else cracked_blades
        crack = (round(depth, 4), tuple(sorted(int(b) for b in blades)) if depth > 0 else ())
        center = np.zeros(2)
        given = np.asarray(disk_center, float).reshape(-1)[:2]
        center[:len(given)] = given
        deflection = (None if blade_tip_deflection is None
                      else np.asarray(blade_tip_deflection, float).reshape(-1))

        def go() -> None:
            self._snapshot_mode = True
            self._snapshots.append((float(time_s), float(shaft_angle) + float(torsion_angle),
                                    center, deflection, crack,
                                    None if crack_open_fraction is None
                                    else float(crack_open_fraction)))
            if len(self._snapshots) >= _MAX_PENDING_ROWS:
                self._send_snapshots()
        self._guard('logging the rotor', go)
        return True

    def log_rotor_snapshot(self, time_s: float, snapshot: Mapping[str, Any],
                           crack_depth_ratio: float | None = None,
                           crack_open_fraction: float | None = None,
                           force: bool = False) -> bool:
        """Log ``RigSimulator.snapshot()`` or ``messages.msg_to_snapshot()`` (a dict).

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

    def _send_snapshots(self) -> None:
        rows, self._snapshots = self._snapshots, []
        if not rows or self._geometry is None:
            return
        blade_count = self._geometry.blade_count
        ns = np.rint(np.array([r[0] for r in rows]) * 1e9).astype(np.int64)
        deflection = np.zeros((len(rows), blade_count))
        for i, row in enumerate(rows):
            if row[3] is not None:
                part = row[3][:blade_count]
                deflection[i, :len(part)] = part
        self._send_poses(ns, np.array([r[1] for r in rows]), np.array([r[2] for r in rows]))
        self._send_blades(ns, deflection, [r[4] for r in rows], [r[5] for r in rows])

    def _send_poses(self, ns: np.ndarray, angle_rad: np.ndarray, center_m: np.ndarray) -> None:
        """Send rotor poses: rotation ``angle_rad`` about z, disk centre (exaggerated)."""
        g = self._geometry
        if self._orbit_gain is None and np.any(center_m):
            # the orbit is a few um: show it as ~4 % of the disk radius
            self._orbit_gain = min(1e4, 0.04 * g.disk_outer_radius
                                   / float(np.max(np.abs(center_m))))
        gain = self._orbit_gain or 0.0
        n = len(ns)
        translation = np.zeros((n, 3), dtype=np.float32)
        translation[:, :2] = center_m * gain
        quaternion = np.zeros((n, 4), dtype=np.float32)  # x, y, z, w: about z
        quaternion[:, 2] = np.sin(0.5 * angle_rad)
        quaternion[:, 3] = np.cos(0.5 * angle_rad)
        self.rec.send_columns(ENTITY_PATHS['rotor'], indexes=[_TimeNs(ns)], columns=[
            _Column(rr.Transform3D.descriptor_translation(), _vector_lists(translation)),
            _Column(rr.Transform3D.descriptor_quaternion(), _vector_lists(quaternion))])

    def _send_blades(self, ns: np.ndarray, deflection: np.ndarray,
                     cracks: Sequence[tuple[float, tuple[int, ...]]],
                     open_fractions: Sequence[float | None]) -> None:
        """Send the blades (rotor frame) for each row: cantilever shape, crack colours."""
        g = self._geometry
        n, blade_count = deflection.shape
        if self._deflection_gain is None and np.any(deflection):
            # show the first nonzero deflection as ~8 % of the blade length, then keep the gain
            self._deflection_gain = min(1e5, 0.08 * g.blade_length
                                        / float(np.max(np.abs(deflection))))
        gain = self._deflection_gain or 0.0
        xi = np.linspace(0.0, 1.0, _BLADE_POINTS)
        shape = 0.5 * xi ** 2 * (3.0 - xi)  # static cantilever deflection shape, tip = 1
        phi = 2 * math.pi * np.arange(blade_count) / blade_count
        radial = np.column_stack([np.cos(phi), np.sin(phi)])
        tangential = np.column_stack([-np.sin(phi), np.cos(phi)])
        radius = g.disk_outer_radius + g.blade_length * xi
        w = gain * deflection[:, :, None] * shape  # (n, blades, points) m
        points = np.empty((n, blade_count, _BLADE_POINTS, 3), dtype=np.float32)
        points[..., :2] = (radius[None, None, :, None] * radial[None, :, None, :]
                           + (w * math.cos(g.blade_setting_angle))[..., None]
                           * tangential[None, :, None, :])
        points[..., 2] = w * math.sin(g.blade_setting_angle)
        colors = np.full((n, blade_count), _rgba_u32(_BLADE), dtype=np.uint32)
        radii = np.full((n, blade_count), 0.004, dtype=np.float32)
        labels = [f'blade {i}' for i in range(blade_count)] * n
        show = np.zeros(n, dtype=bool)
        for row, ((depth, cracked), open_fraction) in enumerate(zip(cracks, open_fractions)):
            shade = 0.55 + 0.45 * (1.0 if open_fraction is None else float(open_fraction))
            for i in cracked:
                if 0 <= i < blade_count:
                    colors[row, i] = _rgba_u32((int(235 * shade), int(60 * shade),
                                                int(50 * shade), 255))
                    radii[row, i] = 0.006
                    labels[row * blade_count + i] = f'blade {i}: crack a/h={depth:.2f}'
                    show[row] = True
        self._blades_signature = cracks[-1]
        strips = _strip_lists(points.reshape(-1, 3), _BLADE_POINTS, blade_count, rows=n)
        self.rec.send_columns(ENTITY_PATHS['blades'], indexes=[_TimeNs(ns)], columns=[
            _Column(rr.LineStrips3D.descriptor_strips(), strips),
            _Column(rr.LineStrips3D.descriptor_colors(),
                    _lists(pa.array(colors.reshape(-1), pa.uint32()), n, blade_count)),
            _Column(rr.LineStrips3D.descriptor_radii(),
                    _lists(pa.array(radii.reshape(-1), pa.float32()), n, blade_count)),
            _Column(rr.LineStrips3D.descriptor_labels(),
                    _lists(pa.array(labels, pa.string()), n, blade_count)),
            _Column(rr.LineStrips3D.descriptor_show_labels(),
                    _lists(pa.array(show, pa.bool_()), n, 1))])


# ---------------------------------------------------------------------- helpers
#: Largest number of buffered truth rows or rotor snapshots before they go out by themselves.
_MAX_PENDING_ROWS = 64
#: Points along a blade of the 3D view.
_BLADE_POINTS = 7


def _envelope(values: np.ndarray, group: int) -> tuple[np.ndarray, np.ndarray]:
    """Return the min/max envelope of ``values`` (n, c), n a multiple of ``group``.

    Two rows per group of ``group`` rows: the minimum of each column (NaN ignored) at the
    group's first row, the maximum at its middle row.  Returns the rows (2 n / group, c)
    and their row numbers in ``values``.
    """
    groups = values.reshape(-1, group, values.shape[1])
    out = np.empty((len(groups), 2, values.shape[1]))
    low, high = out[:, 0], out[:, 1]
    if group <= 32:  # a ufunc call per member: 1.5x faster than a reduce over the short axis
        low[...] = high[...] = groups[:, 0]
        for j in range(1, group):
            np.fmin(low, groups[:, j], out=low)
            np.fmax(high, groups[:, j], out=high)
    else:
        np.fmin.reduce(groups, axis=1, out=low)
        np.fmax.reduce(groups, axis=1, out=high)
    rows = np.arange(0, len(values), group, dtype=np.int64)[:, None] + [0, group // 2]
    return out.reshape(-1, values.shape[1]), rows.reshape(-1)


def _check_rate(sample_rate_hz: float) -> None:
    if not (math.isfinite(sample_rate_hz) and sample_rate_hz > 0):
        raise ValueError(f'sample_rate_hz={sample_rate_hz!r} must be > 0 (Hz)')


def _first_index(t0_s: float, sample_rate_hz: float, start_index: int | None) -> int:
    if start_index is not None:
        return int(start_index)
    return int(round(float(t0_s) * float(sample_rate_hz)))


def _column_runs(names: tuple[str, ...]) -> list[tuple[int, int, int]]:
    """Return (first source column, width, first buffer column) of neighbouring channels."""
    cached = _RUNS_CACHE.get(names)
    if cached is None:
        cached = []
        for position, name in enumerate(names):
            column = _BUFFER_COLUMNS.get(name)
            if column is None:
                continue
            if cached:
                a, width, first = cached[-1]
                if (a + width == position and first + width == column
                        and column != _SHAFT_COLUMN and first != _SHAFT_COLUMN):
                    cached[-1] = (a, width + 1, first)
                    continue
            cached.append((position, 1, column))
        _RUNS_CACHE[names] = cached
    return cached


_RUNS_CACHE: dict[tuple[str, ...], list[tuple[int, int, int]]] = {}


class _SampleWindow:
    """One batch of samples: rows ``index * length`` to ``(index + 1) * length - 1``.

    Arrays are new for every batch: rerun keeps a reference to the memory it was given
    (no copy) until it has written it out.  What was written is kept as row intervals per
    buffer column (cheaper than a mask per block); :meth:`mask` builds the mask when a
    batch is not full.
    """

    __slots__ = ('index', 'length', 'values', 'shaft', 'cover', 'counts')

    def __init__(self, index: int, length: int) -> None:
        self.index = index
        self.length = length
        self.values = np.empty((length, len(RAW_CHANNELS)))
        self.shaft = np.empty(length)
        self.cover: list[list[tuple[int, int]]] = [[] for _ in _BUFFER_COLUMNS]
        self.counts = [0] * len(_BUFFER_COLUMNS)

    def full(self, column: int) -> bool:
        """True when every row of ``column`` was written."""
        if self.counts[column] < self.length:
            return False
        end = 0
        for a, b in sorted(self.cover[column]):
            if a > end:
                return False
            end = max(end, b)
        return end >= self.length

    def mask(self, column: int) -> np.ndarray:
        """Return the rows of ``column`` that were written (bool, (length,))."""
        written = np.zeros(self.length, dtype=bool)
        for a, b in self.cover[column]:
            written[a:b] = True
        return written


class _SampleBuffer:
    """Open batches of the sample grid of one sample rate (see ``Recorder(batch_s=...)``)."""

    def __init__(self) -> None:
        self.fs_hz: float | None = None
        self.length = 0    # samples per batch
        self.segment = 0   # samples per orbit strip
        self.origin = 0    # first sample index since the grid started
        self.newest: int | None = None
        self.windows: dict[int, _SampleWindow] = {}
        self.seen: set[int] = set()  # buffer columns written since the start

    def restart(self, fs_hz: float, batch_s: float, orbit_period_s: float, first: int,
                group: int = 1) -> None:
        self.fs_hz = fs_hz
        # a strip, hence a batch, is a whole number of envelope groups
        self.segment = group * max(1, int(round(orbit_period_s * fs_hz / group)))
        self.length = self.segment * max(1, int(round(batch_s / orbit_period_s)))
        self.origin = first
        self.newest = None
        self.windows = {}
        self._period_ns = 1e9 / fs_hz
        self._fs_int = int(fs_hz) if float(fs_hz).is_integer() else 0
        # an integer period in ns (10 kHz: 100000): times are exact products
        self._period_int = (1_000_000_000 // self._fs_int
                            if self._fs_int and 1_000_000_000 % self._fs_int == 0 else 0)

    def complete(self, window: _SampleWindow) -> bool:
        """True when every channel seen so far has filled the batch (from the origin on)."""
        needed = self.length - max(0, self.origin - window.index * self.length)
        counts = window.counts
        return all(counts[column] >= needed for column in self.seen)

    def ns(self, index: np.ndarray) -> np.ndarray:
        """Return the time of sample ``index`` in integer ns, ``index / f_s`` rounded."""
        if self._period_int:
            return index * self._period_int
        if self._fs_int:
            return (index * 1_000_000_000 + self._fs_int // 2) // self._fs_int
        return np.rint(index * self._period_ns).astype(np.int64)


class _TimeNs:
    """``sim_time`` index column from integer nanoseconds (the ``TimeColumnLike`` protocol)."""

    __slots__ = ('_array',)

    def __init__(self, ns: np.ndarray) -> None:
        ns = np.ascontiguousarray(ns, dtype=np.int64)
        self._array = pa.Array.from_buffers(pa.duration('ns'), len(ns), [None, pa.py_buffer(ns)])

    def timeline_name(self) -> str:
        return TIMELINE

    def as_arrow_array(self) -> Any:
        return self._array


class _Column:
    """A ready Arrow component column (the ``ComponentColumn`` protocol of ``send_columns``).

    ``rr.Scalars.columns(scalars=v)`` and the like give the same columns; building them
    here from the numpy buffers skips rerun's per-call conversions, which cost more than
    the rest of the caller's side at 10 kHz (benchmarks/bench_recording.py).  The types
    are those of rerun-sdk 0.41; test_recording.py checks them against rerun's builders.
    """

    __slots__ = ('_descriptor', '_array')

    def __init__(self, descriptor: Any, array: Any) -> None:
        self._descriptor = descriptor
        self._array = array

    def component_descriptor(self) -> Any:
        return self._descriptor

    def as_arrow_array(self) -> Any:
        return self._array


_OFFSETS_CACHE: dict[tuple[int, int], Any] = {}


def _offsets(rows: int, width: int) -> Any:
    """Return list offsets 0, width, 2 * width, ... (int32, ``rows + 1`` of them)."""
    key = (rows, width)
    cached = _OFFSETS_CACHE.get(key)
    if cached is None:
        if len(_OFFSETS_CACHE) > 64:
            _OFFSETS_CACHE.clear()
        cached = _OFFSETS_CACHE[key] = pa.array(
            np.arange(0, rows * width + 1, width, dtype=np.int32))
    return cached


def _lists(flat: Any, rows: int, width: int, item_nullable: bool = True) -> Any:
    """Return a list array of ``rows`` lists of ``width`` items of ``flat``."""
    return pa.ListArray.from_arrays(_offsets(rows, width), flat, type=pa.list_(
        pa.field('item', flat.type, nullable=item_nullable)))


def _f64_lists(values: np.ndarray) -> Any:
    """``list<double>``, one list per row of a C-contiguous float64 (n, k) array, no copy."""
    rows, width = values.shape
    flat = pa.Array.from_buffers(pa.float64(), rows * width, [None, pa.py_buffer(values)])
    return _lists(flat, rows, width)


def _fixed_f32(points: np.ndarray) -> Any:
    """``fixed_size_list<float not null>[k]`` of a float32 (m, k) array."""
    points = np.ascontiguousarray(points, dtype=np.float32)
    m, k = points.shape
    flat = pa.Array.from_buffers(pa.float32(), m * k, [None, pa.py_buffer(points)])
    return pa.FixedSizeListArray.from_arrays(
        flat, type=pa.list_(pa.field('item', pa.float32(), nullable=False), k))


def _vector_lists(vectors: np.ndarray) -> Any:
    """One vector per row (Transform3D translation, quaternion)."""
    return _lists(_fixed_f32(vectors), len(vectors), 1)


def _strip_lists(points: np.ndarray, strip_length: int | np.ndarray,
                 strips_per_row: int | np.ndarray, rows: int | None = None) -> Any:
    """LineStrips ``strips``: per row a list of strips, a strip a list of points.

    ``strip_length`` and ``strips_per_row`` are ints (all alike, ``rows`` rows) or arrays.
    """
    vectors = _fixed_f32(points)
    if isinstance(strip_length, (int, np.integer)):
        count = len(vectors) // int(strip_length)
        inner = _offsets(count, int(strip_length))
    else:
        count = len(strip_length)
        inner = np.zeros(count + 1, dtype=np.int32)
        np.cumsum(strip_length, out=inner[1:])
        inner = pa.array(inner)
    if isinstance(strips_per_row, (int, np.integer)):
        outer = _offsets(int(rows), int(strips_per_row))
    else:
        outer = np.zeros(len(strips_per_row) + 1, dtype=np.int32)
        np.cumsum(strips_per_row, out=outer[1:])
        outer = pa.array(outer)
    strips = pa.ListArray.from_arrays(inner, vectors, type=pa.list_(
        pa.field('item', vectors.type, nullable=False)))
    return pa.ListArray.from_arrays(outer, strips, type=pa.list_(
        pa.field('item', strips.type)))


_TENSOR_TYPE: list[Any] = []


def _tensor_f32_lists(values: np.ndarray) -> Any:
    """``BarChart:values`` of one row: a 1-D float32 TensorData, built without rerun's
    conversions (its type is taken from rerun's own builder once)."""
    if not _TENSOR_TYPE:
        batch = next(b for b in rr.BarChart.from_fields(values=np.zeros(1, np.float32))
                     .as_component_batches()
                     if str(b.component_descriptor()) == 'BarChart:values')
        tensor = batch.as_arrow_array().type
        union = tensor.field('buffer').type
        slot = [f.name for f in union].index('F32')
        empty = [pa.array([], type=f.type) for f in union]  # immutable: shared by all rows
        _TENSOR_TYPE.extend([tensor, union, slot, empty, pa.nulls(1, tensor.field('names').type),
                             pa.py_buffer(np.array([union.type_codes[slot]], np.int8)),
                             pa.py_buffer(np.zeros(1, np.int32))])
    tensor, union, slot, empty, names, type_id, offset = _TENSOR_TYPE
    values = np.ascontiguousarray(values, dtype=np.float32).reshape(-1)
    n = len(values)
    flat = pa.Array.from_buffers(pa.float32(), n, [None, pa.py_buffer(values)])
    children = list(empty)
    children[slot] = pa.ListArray.from_arrays(_offsets(1, n), flat, type=union[slot].type)
    buffer = pa.Array.from_buffers(union, 1, [None, type_id, offset], children=children)
    shape = pa.ListArray.from_arrays(_offsets(1, 1), pa.array([n], pa.uint64()),
                                     type=tensor.field('shape').type)
    return _lists(pa.StructArray.from_arrays([shape, names, buffer], fields=list(tensor)), 1, 1)


def _rgba_u32(color: Sequence[int]) -> int:
    r, g, b, a = (int(c) & 0xFF for c in color)
    return (r << 24) | (g << 16) | (b << 8) | a


def _peak_near(orders: np.ndarray, values: np.ndarray, marks: np.ndarray,
               width: float) -> np.ndarray:
    """Return, for each marked order, the largest value within half a bin of it."""
    if not len(marks):
        return np.zeros(0)
    half = max(0.5 * width, 0.05)
    lo = np.searchsorted(orders, marks - half)
    hi = np.searchsorted(orders, marks + half + 1e-12)
    # no bin within half a bin: the nearest one
    nearest = np.abs(orders[None, :] - marks[:, None]).argmin(axis=1)
    lo = np.where(hi > lo, lo, nearest)
    hi = np.where(hi > lo, hi, nearest + 1)
    edges = np.column_stack([lo, hi]).reshape(-1)
    padded = np.append(values, 0.0)  # reduceat needs the end index inside the array
    return np.maximum.reduceat(padded, edges)[::2].astype(float)


def _crack_state(depth: float, blades: Iterable[int]) -> str:
    if depth <= 0:
        return 'no crack'
    blades = list(blades)
    where = f" on blade{'s' if len(blades) > 1 else ''} {', '.join(map(str, blades))}" \
        if blades else ''
    return f'crack a/h={float(depth):.2f}{where}'


def _path_part(name: str) -> str:
    return rr.escape_entity_path_part(str(name)) if rr is not None else str(name)


def _config_values(config: Any) -> dict[str, Any]:
    if config is None:
        return {}
    if isinstance(config, Mapping):
        return dict(config)
    to_dict = getattr(config, 'to_dict', None)
    if callable(to_dict):
        return dict(to_dict())
    return dict(getattr(config, 'values', {}))


def _law_for(values: Mapping[str, Any]) -> Any:
    try:
        from bladerotor_ros.laws import order_law
    except ImportError:  # pragma: no cover
        return None
    try:
        return order_law(int(values.get('vane_count', 7)), int(values.get('blade_count', 5)),
                         max_order=60)
    except ValueError:
        return None


def _config_markdown(values: Mapping[str, Any], law: Any) -> str:
    lines = ['# bladerotor session', '']
    if law is not None:
        get = law.get if isinstance(law, Mapping) else lambda k: getattr(law, k)
        lines += [
            f"Law for N_s={get('vanes')} vanes, N_d={get('blades')} blades "
            f"(gcd {get('gcd')}):", '',
            f"- lateral aero orders: {list(get('lateral_aero'))}",
            f"- lateral crack orders: {list(get('lateral_crack'))[:12]}",
            f"- torsion aero orders: {list(get('torsion_aero'))}",
            f"- torsion crack orders: {list(get('torsion_crack'))[:12]}", '']
    if values:
        lines += ['| parameter | value |', '| --- | --- |']
        lines += [f'| {k} | {v} |' for k, v in sorted(values.items())]
    return '\n'.join(lines)

