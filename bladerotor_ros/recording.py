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

Sample blocks go out with ``send_columns`` (about 0.1 us a sample, against about 37 us for
a per-sample ``rr.log``); events use ``rr.log``; geometry is logged ``static=True``.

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

import dataclasses
import math
import os
import sys
import time
from typing import Any, Callable, Iterable, Mapping, Sequence

import numpy as np

try:  # rerun is optional: everything else in the package runs without it
    import rerun as rr
    import rerun.blueprint as rrb
except ImportError:  # pragma: no cover - exercised only without rerun installed
    rr = None
    rrb = None

__all__ = [
    'APPLICATION_ID', 'ENTITY_PATHS', 'LATERAL_CHANNELS', 'RAW_CHANNELS', 'RERUN_PIN',
    'Recorder', 'RecordingError', 'RecordingUnavailable', 'SPECTRUM_CHANNELS', 'TIMELINE',
    'build_blueprint', 'rerun_available', 'sink_options_from_args',
]

#: rerun-sdk release series this module is written against (see setup.py ``record``).
RERUN_PIN = '0.41'
#: Application id of every recording of the project (the viewer groups by it).
APPLICATION_ID = 'bladerotor'
#: The one timeline: simulation time, logged as a duration since t = 0.
TIMELINE = 'sim_time'

#: Raw sensor channels recorded at the full sample rate, with their SI units.
RAW_CHANNELS: tuple[tuple[str, str], ...] = (
    ('x', 'm'), ('y', 'm'), ('torsion_angle', 'rad'), ('torsion_rate', 'rad/s'),
    ('speed', 'rad/s'),
)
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
    'sensors': 'rig/sensors',                    # + /<channel>: Scalars at fs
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
    sensors = ENTITY_PATHS['sensors']
    past = rrb.VisibleTimeRange(TIMELINE, start=rrb.TimeRangeBoundary.infinite(),
                                end=rrb.TimeRangeBoundary.cursor_relative())
    recent = rrb.VisibleTimeRange(
        TIMELINE, start=rrb.TimeRangeBoundary.cursor_relative(seconds=-float(orbit_window_s)),
        end=rrb.TimeRangeBoundary.cursor_relative())
    series = rrb.Vertical(
        rrb.TimeSeriesView(name='Lateral x, y (m)', origin=sensors,
                           contents=[f'{sensors}/x', f'{sensors}/y']),
        rrb.Tabs(
            rrb.TimeSeriesView(name='Torsion angle (rad)', origin=sensors,
                               contents=[f'{sensors}/torsion_angle']),
            rrb.TimeSeriesView(name='Torsion rate (rad/s)', origin=sensors,
                               contents=[f'{sensors}/torsion_rate']),
            rrb.TimeSeriesView(name='Speed (rad/s)', origin=sensors,
                               contents=[f'{sensors}/speed']),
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
    }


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
                 max_order: float = 40.0) -> None:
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
        self._declared_series: set[str] = set()
        self._offsets_cache: dict[int, Any] = {}
        self._spectrum_period_s = 1.0 / float(spectrum_rate_hz)
        self._last_spectrum_time: dict[str, float] = {}
        self._abscissa: dict[str, tuple[int, float, float]] = {}
        self.max_order = float(max_order)
        self.samples_logged = 0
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

    def _guard(self, where: str, fn: Callable[[], None]) -> None:
        if not self._active:
            return
        try:
            fn()
        except Exception as exc:  # noqa: BLE001 - a sink failure must not stop the rig
            self._fail(exc, where)
            return
        now = time.monotonic()
        if now - self._last_flush > self._flush_interval_s:
            self._last_flush = now
            self.flush()

    def flush(self, timeout_s: float = 3.0) -> bool:
        """Push buffered data to the sinks; return False (and warn once) if a sink failed."""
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
            for channel, unit in RAW_CHANNELS:
                path = f"{ENTITY_PATHS['sensors']}/{channel}"
                self.rec.log(path, rr.SeriesLines(names=[f'{channel} ({unit})'],
                                                  colors=[_CHANNEL_COLORS[channel]],
                                                  widths=[1.0]), static=True)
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
        """Log one block of sensor samples at the full rate (one column batch per channel).

        Parameters
        ----------
        t0_s : float
            Simulation time of the first sample (s).
        sample_rate_hz : float
            Sample rate f_s (Hz); sample k is at ``t0_s + k / f_s``.
        channels : mapping of str to ndarray
            Channel name to samples (n,), SI units; names from :data:`RAW_CHANNELS` are
            recorded, ``x`` and ``y`` also feed the orbit.
        start_index : int, optional
            Running index of the first sample; when given the sample times are
            ``(start_index + k) / f_s`` computed in integer nanoseconds (exact at 10 kHz).
        """
        if not self._active:
            return
        if not sample_rate_hz > 0:
            raise ValueError(f'sample_rate_hz={sample_rate_hz!r} must be > 0 (Hz)')
        names = [name for name, _unit in RAW_CHANNELS if name in channels]
        if not names:
            return
        n = len(channels[names[0]])
        if n == 0:
            return
        period_ns = 1e9 / sample_rate_hz
        if start_index is not None:
            first = np.int64(start_index)
            ns = np.rint((first + np.arange(n, dtype=np.int64)) * period_ns).astype(np.int64)
        else:
            ns = np.rint(t0_s * 1e9 + np.arange(n) * period_ns).astype(np.int64)

        def go() -> None:
            index = [_TimeNs(ns)]
            offsets = self._unit_offsets(n)
            for name in names:
                values = np.ascontiguousarray(channels[name], dtype=np.float64)
                if values.shape != (n,):
                    raise ValueError(f'channel {name!r} has shape {values.shape}, '
                                     f'expected ({n},)')
                self.rec.send_columns(f"{ENTITY_PATHS['sensors']}/{name}", indexes=index,
                                      columns=[_ScalarColumn(values, offsets)])
            if 'x' in channels and 'y' in channels:
                self._log_orbit(ns[-1] * 1e-9, channels['x'], channels['y'])
        self._guard('logging sensor samples', go)
        self.samples_logged += n

    def _unit_offsets(self, n: int) -> 'Any':
        cached = self._offsets_cache.get(n)
        if cached is None:
            import pyarrow as pa
            cached = pa.array(np.arange(n + 1, dtype=np.int32))
            self._offsets_cache = {n: cached}
        return cached

    def log_sensor_array(self, t0_s: float, sample_rate_hz: float, data: np.ndarray,
                         channel_names: Sequence[str]) -> None:
        """Log a (n, len(channel_names)) block, e.g. ``SensorBlock.data`` with ``CHANNELS``."""
        data = np.asarray(data)
        if data.ndim != 2 or data.shape[1] != len(channel_names):
            raise ValueError(f'data.shape={data.shape} must be (n, {len(channel_names)}) for '
                             f'channel_names={tuple(channel_names)}')
        self.log_sensor_block(t0_s, sample_rate_hz,
                              {name: data[:, j] for j, name in enumerate(channel_names)})

    def _log_orbit(self, time_s: float, x: np.ndarray, y: np.ndarray) -> None:
        step = max(1, int(math.ceil(len(x) / self._orbit_points)))
        # micrometres; y negated because 2D views draw +y downward: the orbit keeps its
        # handedness (forward whirl turns counter-clockwise on screen)
        pts = np.column_stack([np.asarray(x[::step]) * 1e6, -np.asarray(y[::step]) * 1e6])
        self.rec.set_time(TIMELINE, duration=float(time_s))
        self.rec.log(ENTITY_PATHS['orbit'], rr.LineStrips2D(
            [pts], colors=[_CHANNEL_COLORS['x']], radii=[-1.0]))

    # ------------------------------------------------------------------ ground truth
    def log_truth(self, time_s: float, *, speed_rpm: float, crack_depth_ratio: float,
                  crack_blades: Sequence[int] = (), crack_open_fraction: float | None = None,
                  eccentricity: float | None = None) -> None:
        """Log the rig's ground truth at ``time_s`` (s); crack changes become events.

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
            rec = self.rec
            rec.set_time(TIMELINE, duration=float(time_s))
            base = ENTITY_PATHS['truth']
            rec.log(f'{base}/speed_rpm', rr.Scalars(float(speed_rpm)))
            rec.log(f'{base}/crack_depth_ratio', rr.Scalars(float(crack_depth_ratio)))
            if crack_open_fraction is not None:
                rec.log(f'{base}/crack_open_fraction', rr.Scalars(float(crack_open_fraction)))
            if eccentricity is not None:
                rec.log(f'{base}/eccentricity', rr.Scalars(float(eccentricity)))
            self._log_state_change(ENTITY_PATHS['truth_crack'], state, time_s,
                                   event_path=ENTITY_PATHS['rig_events'],
                                   event_text=f'rig truth: {detail} at {speed_rpm:.0f} rpm')
        self._guard('logging ground truth', go)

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
            index = [rr.TimeColumn(TIMELINE, duration=times_s)]
            base = ENTITY_PATHS['truth']
            self.rec.send_columns(f'{base}/speed_rpm', indexes=index,
                                  columns=rr.Scalars.columns(scalars=speed_rpm))
            self.rec.send_columns(f'{base}/crack_depth_ratio', indexes=index,
                                  columns=rr.Scalars.columns(scalars=depth))
            for t, rpm, d in zip(times_s, speed_rpm, depth):
                self._log_state_change(ENTITY_PATHS['truth_crack'],
                                       'crack' if d > 0 else 'no crack', t,
                                       event_path=ENTITY_PATHS['rig_events'],
                                       event_text=f'rig truth: {_crack_state(d, crack_blades)}'
                                       f' at {rpm:.0f} rpm')
        self._guard('logging ground truth', go)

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
        last = self._last_spectrum_time.get(channel, -math.inf)
        if not force and time_s - last < self._spectrum_period_s * 0.999:
            return False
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
        else:
            rec.log(f'{base}/amplitude', rr.BarChart.from_fields(values=shown.astype(np.float32)))
        for name, marks, color in (('aero_orders', aero, _AERO), ('crack_orders', crack, _CRACK)):
            if not len(marks):
                continue
            peaks = _peak_near(orders, shown, marks, width).astype(np.float32)
            if first:
                rec.log(f'{base}/{name}', rr.BarChart(
                    peaks, abscissa=marks.astype(np.float32), color=color,
                    widths=np.full(len(marks), max(3 * width, 0.2), dtype=np.float32)))
            else:
                rec.log(f'{base}/{name}', rr.BarChart.from_fields(values=peaks))
        if first:
            self._log_waterfall_axes(channel, aero, crack)
        self._log_waterfall(time_s, channel, orders, amplitude)

    def _log_waterfall(self, time_s: float, channel: str, orders: np.ndarray,
                       amplitude: np.ndarray) -> None:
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
        self.rec.log(f"{ENTITY_PATHS['waterfall']}/{channel}", rr.LineStrips3D(
            [strip], colors=[_CHANNEL_COLORS.get(channel, _GREY)], radii=[-1.0]))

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
            ``monitor/indicators/<name>``.
        """
        def go() -> None:
            self.rec.set_time(TIMELINE, duration=float(time_s))
            for name, value in (indicators or {}).items():
                self.rec.log(f"{ENTITY_PATHS['indicators']}/{_path_part(name)}",
                             rr.Scalars(float(value)))
            self._log_state_change(ENTITY_PATHS['detector_state'], str(state), time_s)
        self._guard('logging the detector state', go)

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
                  cracked_blades: Sequence[int] = (), crack_depth_ratio: float = 0.0,
                  crack_open_fraction: float | None = None, force: bool = False) -> bool:
        """Log one 3D rotor snapshot (at most ``rotor_rate_hz`` per simulated second).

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
        cracked_blades : sequence of int
            Blades drawn red (when ``crack_depth_ratio`` > 0).
        crack_depth_ratio : float
            Crack depth a/h; labels the cracked blade.
        crack_open_fraction : float or None
            0..1, brightens the cracked blade while its crack is open.
        force : bool
            Log even if the rate limit would drop this snapshot.

        Returns
        -------
        bool
            True if the snapshot was logged.
        """
        if not self._active or self._geometry is None:
            return False
        if not force and time_s - self._last_rotor_time < self._rotor_period_s * 0.999:
            return False
        self._last_rotor_time = time_s
        self._guard('logging the rotor', lambda: self._log_rotor(
            time_s, shaft_angle, torsion_angle, disk_center, blade_tip_deflection,
            cracked_blades, crack_depth_ratio, crack_open_fraction))
        return True

    def log_rotor_snapshot(self, time_s: float, snapshot: Mapping[str, Any],
                           crack_depth_ratio: float = 0.0,
                           crack_open_fraction: float | None = None,
                           force: bool = False) -> bool:
        """Log ``RigSimulator.snapshot()`` (a dict of plain values and arrays)."""
        return self.log_rotor(
            time_s, shaft_angle=float(snapshot.get('shaft_angle', 0.0)),
            torsion_angle=float(snapshot.get('torsion_angle', 0.0)),
            disk_center=snapshot.get('disk_center', (0.0, 0.0)),
            blade_tip_deflection=snapshot.get('blade_tip_deflection'),
            cracked_blades=snapshot.get('cracked_blades', ()),
            crack_depth_ratio=crack_depth_ratio, crack_open_fraction=crack_open_fraction,
            force=force)

    def _log_rotor(self, time_s: float, shaft_angle: float, torsion_angle: float,
                   disk_center: Sequence[float], deflection: np.ndarray | None,
                   cracked: Sequence[int], depth: float, open_fraction: float | None) -> None:
        g = self._geometry
        rec = self.rec
        center = np.asarray(disk_center, float)[:2]
        if self._orbit_gain is None and np.any(center):
            # the orbit is a few um: show it as ~4 % of the disk radius
            self._orbit_gain = min(1e4, 0.04 * g.disk_outer_radius / float(np.max(np.abs(center))))
        gain_c = self._orbit_gain or 0.0
        defl = (np.zeros(g.blade_count) if deflection is None
                else np.asarray(deflection, float).reshape(-1)[:g.blade_count])
        if self._deflection_gain is None and np.any(defl):
            # show the first nonzero deflection as ~8 % of the blade length, then keep the gain
            self._deflection_gain = min(1e5, 0.08 * g.blade_length / float(np.max(np.abs(defl))))
        gain_d = self._deflection_gain or 0.0
        angle = float(shaft_angle) + float(torsion_angle)
        rec.set_time(TIMELINE, duration=float(time_s))
        rec.log(ENTITY_PATHS['rotor'], rr.Transform3D(
            translation=[center[0] * gain_c, center[1] * gain_c, 0.0],
            rotation_axis_angle=rr.RotationAxisAngle(axis=[0, 0, 1], radians=angle)))
        cracked_set = {int(b) for b in cracked} if depth > 0 else set()
        signature = (tuple(sorted(cracked_set)), round(float(depth), 4),
                     None if open_fraction is None else round(float(open_fraction), 2))
        if not np.any(defl) and signature == self._blades_signature:
            return  # undeflected blades in the rotor frame: the last strips still hold
        self._blades_signature = signature if not np.any(defl) else None
        xi = np.linspace(0.0, 1.0, 7)
        shape = 0.5 * xi ** 2 * (3.0 - xi)  # static cantilever deflection shape, tip = 1
        cos_b, sin_b = math.cos(g.blade_setting_angle), math.sin(g.blade_setting_angle)
        strips, colors, radii, labels = [], [], [], []
        for i in range(g.blade_count):
            phi = 2 * math.pi * i / g.blade_count
            r = g.disk_outer_radius + g.blade_length * xi
            w = gain_d * defl[i] * shape
            radial = np.array([math.cos(phi), math.sin(phi)])
            tangential = np.array([-math.sin(phi), math.cos(phi)])
            xy = np.outer(r, radial) + np.outer(w * cos_b, tangential)
            strips.append(np.column_stack([xy, w * sin_b]))
            if i in cracked_set:
                shade = 0.55 + 0.45 * (1.0 if open_fraction is None else float(open_fraction))
                colors.append((int(235 * shade), int(60 * shade), int(50 * shade), 255))
                radii.append(0.006)
                labels.append(f'blade {i}: crack a/h={depth:.2f}')
            else:
                colors.append(_BLADE)
                radii.append(0.004)
                labels.append(f'blade {i}')
        rec.log(ENTITY_PATHS['blades'], rr.LineStrips3D(
            strips, colors=colors, radii=radii, labels=labels,
            show_labels=bool(cracked_set)))

    def log_rotor_from_samples(self, t0_s: float, sample_rate_hz: float,
                               channels: Mapping[str, np.ndarray],
                               cracked_blades: Sequence[int] = (),
                               crack_depth_ratio: float = 0.0) -> int:
        """Log rotor poses from a sensor block (rotation and orbit; no blade deflection).

        For sessions that do not publish ``RigSimulator.snapshot()``: the pose comes from
        ``shaft_angle`` + ``torsion_angle`` and the disk centre from the probe's ``x``, ``y``.
        Returns the number of snapshots logged.
        """
        if 'shaft_angle' not in channels or not self._active or self._geometry is None:
            return 0
        n = len(channels['shaft_angle'])
        logged = 0
        next_t = self._last_rotor_time + self._rotor_period_s
        k0 = 0 if not math.isfinite(next_t) else max(
            0, int(math.ceil((next_t - t0_s) * sample_rate_hz - 1e-9)))
        step = max(1, int(round(self._rotor_period_s * sample_rate_hz)))
        zero = np.zeros(n)
        for k in range(k0, n, step):
            logged += self.log_rotor(
                t0_s + k / sample_rate_hz,
                shaft_angle=float(channels['shaft_angle'][k]),
                torsion_angle=float(channels.get('torsion_angle', zero)[k]),
                disk_center=(float(channels.get('x', zero)[k]), float(channels.get('y', zero)[k])),
                cracked_blades=cracked_blades, crack_depth_ratio=crack_depth_ratio)
        return logged


# ---------------------------------------------------------------------- helpers
class _TimeNs:
    """``sim_time`` index column from integer nanoseconds (the ``TimeColumnLike`` protocol)."""

    __slots__ = ('_array',)

    def __init__(self, ns: np.ndarray) -> None:
        import pyarrow as pa
        ns = np.ascontiguousarray(ns, dtype=np.int64)
        self._array = pa.Array.from_buffers(pa.duration('ns'), len(ns), [None, pa.py_buffer(ns)])

    def timeline_name(self) -> str:
        return TIMELINE

    def as_arrow_array(self) -> Any:
        return self._array


class _ScalarColumn:
    """One ``Scalars:scalars`` value per row, built without copies (``ComponentColumn`` protocol).

    ``rr.Scalars.columns(scalars=v)`` gives the same column; this form skips its per-call
    conversions (about half of the caller-side cost at 10 kHz, benchmarks/bench_recording.py).
    """

    __slots__ = ('_array',)

    def __init__(self, values: np.ndarray, offsets: Any) -> None:
        import pyarrow as pa
        flat = pa.Array.from_buffers(pa.float64(), len(values), [None, pa.py_buffer(values)])
        self._array = pa.ListArray.from_arrays(offsets, flat)

    def component_descriptor(self) -> Any:
        return rr.Scalars.descriptor_scalars()

    def as_arrow_array(self) -> Any:
        return self._array


def _peak_near(orders: np.ndarray, values: np.ndarray, marks: np.ndarray,
               width: float) -> np.ndarray:
    """Return, for each marked order, the largest value within half a bin of it."""
    half = max(0.5 * width, 0.05)
    out = np.zeros(len(marks))
    for j, m in enumerate(marks):
        lo, hi = np.searchsorted(orders, [m - half, m + half + 1e-12])
        if hi > lo:
            out[j] = float(np.max(values[lo:hi]))
        else:
            out[j] = float(values[int(np.argmin(np.abs(orders - m)))])
    return out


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

