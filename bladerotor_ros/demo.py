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
"""``bladerotor demo`` and the offline ``--rrd`` hooks of ``simulate`` and ``analyze``.

The demo runs the rig, the monitor and the recorder on embedded defaults (N_s = 7 vanes,
N_d = 5 blades, 2900 rpm, sensor noise and disk eccentricity on), lets the monitor learn
its healthy baseline, injects a breathing crack (a/h = 0.3 on blade 0) mid-run and prints
each alarm transition with the monitor's explanation and the detection latency (sim time
from the injection, as the rig's ground truth reports it, to the alarm).  It leaves
``demo.rrd`` behind.

Two ways to run it:

* ``bladerotor demo`` (default ``--mode ros``): the ROS graph, three processes (rig node,
  monitor node, recorder node) on sim time, paced at ``--rtf`` times real time.  Why three
  processes: that is how the nodes run on a real rig, each has its own GIL, and a crash or
  a stuck callback of one does not stop the others; on two cores the Python start-up of
  three processes costs a few seconds, far inside the minute.  The crack is injected with
  ``ros2 param set /rig crack_depth_ratio 0.3`` (through the parameter service) once the
  monitor reports its baseline learned and ``--crack-at`` is reached.
* ``bladerotor demo --mode offline``: the same simulator, order tracking, detector and
  recording in one process without ROS (no DDS, deterministic, a few seconds; the crack is
  a step in the rig's ``scenario`` at ``--crack-at``).  Its recording starts at t = 0.  Both
  hold the blade tip deflections of the 3D view (in ROS mode from the rig's
  ``ground_truth/rotor`` snapshots).

Everything rerun goes through :mod:`.recording`; this module turns simulator blocks,
order spectra and crack assessments into the plain arrays and values it takes.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import os
from pathlib import Path
import sys
import time
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from .config import ConfigError, RigConfig, scenario_values

__all__ = [
    'DEMO_RIG_SETTINGS', 'DemoReport', 'MonitorFeed', 'SessionLog', 'add_subparser',
    'demo_config', 'log_analysis_file', 'log_simulation_file', 'run_offline', 'run_ros_demo',
    'state_of',
]

#: Rig settings of the demo (on top of the RigConfig defaults): noise and eccentricity on.
DEMO_RIG_SETTINGS: dict[str, Any] = {
    'vane_count': 7, 'blade_count': 5, 'speed_rpm': 2900.0, 'sample_rate': 10000.0,
    'probe_noise_m': 1e-6, 'eccentricity': 1e-5, 'crack_blades': [0], 'crack_depth_ratio': 0.0,
    'seed': 1,
}
#: Monitor settings of the demo (MonitorConfig names).
DEMO_MONITOR_SETTINGS: dict[str, Any] = {'baseline_duration': 5.0}
#: Demo timeline (sim time, s): crack injected at CRACK_AT_S, run ends at DURATION_S.
DEMO_DURATION_S = 16.0
DEMO_CRACK_AT_S = 9.0
DEMO_CRACK_DEPTH = 0.3
#: Samples per block: 50 ms at 10 kHz, the rig node's default block rate of 20 Hz.
_BLOCK_S = 0.05

#: Detector level -> state name shown in the recording.
_STATES = {'OK': 'healthy', 'WARN': 'warning', 'ERROR': 'alarm'}
_HEADLINES = {'learning': 'learning the healthy baseline', 'healthy': 'healthy',
              'warning': 'crack indicator active (below the alarm count)',
              'alarm': 'CRACK SUSPECTED'}
_ANALYSIS_CHANNELS = ('x', 'y', 'torsion_angle', 'torsion_rate')
_SIM_COLUMNS = {'x': 0, 'y': 1, 'torsion_angle': 2, 'torsion_rate': 3}


def demo_config(crack_at_s: float = DEMO_CRACK_AT_S,
                crack_depth_ratio: float = DEMO_CRACK_DEPTH, **overrides: Any) -> RigConfig:
    """Return the demo's rig configuration, with the crack as a step in ``scenario``.

    The scenario holds the crack at 0 until ``crack_at_s`` and steps it to
    ``crack_depth_ratio`` 10 ms later (the simulator's scenario tick).
    """
    values = dict(DEMO_RIG_SETTINGS)
    values.update(overrides)
    if crack_depth_ratio > 0:
        values['scenario'] = (f'{crack_at_s:g}: crack_depth_ratio=0; '
                              f'{crack_at_s + 0.01:g}: crack_depth_ratio={crack_depth_ratio:g}')
    return RigConfig(values)


def state_of(level: str, learning: bool) -> str:
    """Return the recording's detector state name for a level (``OK``/``WARN``/``ERROR``)."""
    return 'learning' if learning else _STATES.get(str(level).upper(), str(level).lower())


@dataclasses.dataclass
class Transition:
    """One change of the detector state."""

    time_s: float
    state: str
    explanation: str


@dataclasses.dataclass
class DemoReport:
    """What a demo run did: the alarm transitions, latency and the recording."""

    transitions: list[Transition]
    crack_at_s: float | None
    first_alarm_s: float | None
    duration_s: float
    samples: int
    rrd_path: str | None
    wall_s: float = 0.0
    cpu_s: dict[str, float] = dataclasses.field(default_factory=dict)
    run_wall_s: float = 0.0

    @property
    def latency_s(self) -> float | None:
        """Detection latency: sim time from the crack injection to the first alarm (s)."""
        if self.first_alarm_s is None or self.crack_at_s is None:
            return None
        return self.first_alarm_s - self.crack_at_s


class MonitorFeed:
    """The monitor's analysis in-process: order tracker + law-aware crack detector.

    Parameters
    ----------
    monitor_settings : mapping
        MonitorConfig values (vane/blade counts, thresholds, baseline settings).
    fs_hz : float
        Sample rate (Hz).
    channels : sequence of str
        Analysed channels, in the column order of the data pushed.
    baseline : Baseline, optional
        A healthy baseline instead of learning one.
    """

    def __init__(self, monitor_settings: Mapping[str, Any], fs_hz: float,
                 channels: Sequence[str] = _ANALYSIS_CHANNELS, baseline: Any = None) -> None:
        from .detection import CrackDetector, make_tracker, MonitorConfig
        self.config = MonitorConfig(dict(monitor_settings))
        self.channels = tuple(channels)
        self.tracker = make_tracker(self.config, len(self.channels), fs_hz)
        self.detector = CrackDetector(self.config, self.channels, baseline=baseline)

    def push(self, start_index: int, data: np.ndarray,
             shaft_angle_rad: np.ndarray) -> list[tuple[Any, Any]]:
        """Return ``(spectrum, assessment)`` for each spectrum the block completes."""
        out = []
        for spectrum in self.tracker.push(start_index, data, np.mod(shaft_angle_rad, 2 * math.pi)):
            out.append((spectrum, self.detector.update(spectrum, self.channels)))
        return out


class SessionLog:
    """Turn simulator blocks, spectra and crack assessments into Recorder calls.

    Parameters
    ----------
    recorder : Recorder or None
        Where to log (None: only track the transitions, e.g. without rerun).
    echo : callable or None
        Called with a line for each detector transition (the demo prints them).
    """

    def __init__(self, recorder: Any, echo: Callable[[str], None] | None = None) -> None:
        self.recorder = recorder
        self.echo = echo
        self.state: str | None = None
        self.transitions: list[Transition] = []
        self.first_alarm_s: float | None = None

    def sensor_block(self, start_index: int, fs_hz: float,
                     channels: Mapping[str, np.ndarray] | np.ndarray,
                     snapshot: Mapping[str, Any] | None = None,
                     truth: Mapping[str, Any] | None = None) -> None:
        """Log a block of samples, optionally with the rig's snapshot and ground truth.

        ``channels`` maps channel names to samples, or is a ``SensorBlock.data`` array
        (columns :data:`.simulation.CHANNELS`).  Without a snapshot the rotor pose comes
        from the samples.
        """
        rec = self.recorder
        if rec is None:
            return
        t0 = start_index / fs_hz
        if isinstance(channels, np.ndarray):  # (n, len(CHANNELS)), e.g. SensorBlock.data
            from .simulation import CHANNELS
            rec.log_sensor_array(t0, fs_hz, channels, CHANNELS, start_index=start_index)
            n = channels.shape[0]
        else:
            rec.log_sensor_block(t0, fs_hz, channels, start_index=start_index)
            n = len(next(iter(channels.values())))
        t_end = (start_index + n - 1) / fs_hz
        depth = float(truth.get('crack_depth_ratio', 0.0)) if truth else 0.0
        blades = list(truth.get('crack_blades', [])) if truth else []
        if truth is not None:
            rec.log_truth(t_end, speed_rpm=float(truth.get('speed_rpm', 0.0)),
                          crack_depth_ratio=depth, crack_blades=blades,
                          crack_open_fraction=truth.get('crack_open_fraction'),
                          eccentricity=truth.get('eccentricity'))
        if snapshot is not None:
            rec.log_rotor_snapshot(t_end, snapshot, crack_depth_ratio=depth,
                                   crack_open_fraction=truth.get('crack_open_fraction')
                                   if truth else None)
        else:  # the pose from the buffered shaft angle, torsion and x, y
            rec.rotor_from_samples = True

    def spectrum(self, time_s: float, channels: Sequence[str], orders: np.ndarray,
                 amplitudes: np.ndarray) -> None:
        """Log one spectrum frame per channel (rows of ``amplitudes``)."""
        if self.recorder is None:
            return
        for row, name in enumerate(channels):
            self.recorder.log_spectrum(time_s, name, orders, amplitudes[row])

    def assessment(self, time_s: float, level: str, learning: bool, message: str,
                   indicators: Mapping[str, float] | None = None) -> Transition | None:
        """Log the detector state; return the transition if the state changed."""
        state = state_of(level, learning)
        if self.recorder is not None:
            self.recorder.log_detector(time_s, state, indicators or {})
        if state == self.state:
            return None
        self.state = state
        tr = Transition(time_s, state, message)
        self.transitions.append(tr)
        if state == 'alarm' and self.first_alarm_s is None:
            self.first_alarm_s = time_s
        if self.recorder is not None:
            self.recorder.log_alarm(time_s, state, _HEADLINES.get(state, state), message)
        if self.echo is not None:
            self.echo(f't={time_s:7.2f} s  {state.upper():8s} {message}')
        return tr

    def crack_assessment(self, assessment: Any) -> Transition | None:
        """Log a :class:`.detection.CrackAssessment` (indicators in dB over the baseline)."""
        indicators = {}
        for r in assessment.readings:
            value = r.over_baseline_db if r.over_baseline_db is not None else None
            if value is not None and math.isfinite(value):
                indicators[f'{r.indicator.channel}_{r.indicator.order}x'] = value
        return self.assessment(assessment.time_s, assessment.level, assessment.learning,
                               assessment.message, indicators)


def _open_recorder(rrd_path: str | None, warn: Callable[[str], None] | None = None,
                   **sink: Any) -> Any:
    """Return a Recorder, or None (with a warning) when rerun is missing or the sink fails."""
    if not rrd_path and not any(sink.get(k) for k in ('spawn', 'connect_url', 'serve_web')):
        return None
    warn = warn or (lambda m: print(f'bladerotor: warning: {m}', file=sys.stderr, flush=True))
    try:
        from .recording import Recorder, RecordingError
    except ImportError as exc:  # pragma: no cover
        warn(f'no recording: {exc}')
        return None
    try:
        return Recorder(rrd_path=rrd_path, warn=warn, **sink)
    except RecordingError as exc:
        warn(f'no recording: {exc}')
        return None


def run_offline(config: RigConfig, duration_s: float, *, rrd_path: str | None = 'demo.rrd',
                monitor_settings: Mapping[str, Any] | None = None,
                crack_at_s: float | None = None, echo: Callable[[str], None] | None = print,
                warn: Callable[[str], None] | None = None, block_s: float = _BLOCK_S,
                recorder: Any = None, **sink: Any) -> DemoReport:
    """Run rig + monitor + recording in one process (no ROS) and return what happened.

    Parameters
    ----------
    config : RigConfig
        Rig settings (the crack comes from its ``scenario``, see :func:`demo_config`).
    duration_s : float
        Simulated time (s), > 0.
    rrd_path : str or None
        Recording file; None for none (unless a viewer sink is given in ``sink``).
    monitor_settings : mapping, optional
        MonitorConfig values; default the demo's, with the rig's vane and blade counts.
    crack_at_s : float, optional
        Sim time of the crack injection, for the latency (s).
    echo : callable or None
        Called with each transition line.
    warn : callable or None
        Called with recording warnings.
    block_s : float
        Block length (s), as the rig node publishes them.
    recorder : Recorder, optional
        Log into this recorder instead of opening one (it is not closed).
    **sink
        Further Recorder options (``spawn``, ``connect_url``, ``serve_web``, ...).
    """
    from .simulation import CHANNELS, RigSimulator
    if not (duration_s > 0 and math.isfinite(duration_s)):
        raise ValueError(f'duration_s={duration_s!r} must be > 0 (s)')
    wall0 = time.perf_counter()
    settings = dict(DEMO_MONITOR_SETTINGS)
    settings.update({'vane_count': config.vane_count, 'blade_count': config.blade_count})
    settings.update(monitor_settings or {})
    own = recorder is None
    rec = _open_recorder(rrd_path, warn, **sink) if own else recorder
    log = SessionLog(rec, echo)
    try:
        if rec is not None:
            rec.log_setup(config)
        sim = RigSimulator(config)
        fs = config.sample_rate
        feed = MonitorFeed(settings, fs)
        n_total = int(round(duration_s * fs))
        block = max(1, int(round(block_s * fs)))
        cols = [CHANNELS.index(c) for c in _ANALYSIS_CHANNELS]
        angle_col = CHANNELS.index('shaft_angle')
        while sim.sample_index < n_total:
            b = sim.step(min(block, n_total - sim.sample_index))
            log.sensor_block(b.start_index, fs, b.data, snapshot=sim.snapshot(),
                             truth=sim.truth())
            for spectrum, assessment in feed.push(b.start_index, b.data[:, cols],
                                                  b.data[:, angle_col]):
                log.spectrum(spectrum.t_end_s, _ANALYSIS_CHANNELS[:3], spectrum.orders,
                             spectrum.amplitudes[:3])
                log.crack_assessment(assessment)
    finally:
        if rec is not None and own:
            rec.close()
    return DemoReport(log.transitions, crack_at_s, log.first_alarm_s, duration_s,
                      int(n_total), rrd_path if rec is not None else None,
                      time.perf_counter() - wall0)


# ---------------------------------------------------------------------- offline --rrd hooks
def log_simulation_file(path: str, result: Mapping[str, Any], config: RigConfig, *,
                        spectra: bool = True, warn: Callable[[str], None] | None = None,
                        **sink: Any) -> bool:
    """Write the recording of a finished ``simulate`` run (``bladerotor simulate --rrd``).

    Parameters
    ----------
    path : str
        The .rrd file.
    result : mapping
        What :func:`.simulation.simulate` returned (``t``, ``x``, ``y``, ``torsion``,
        ``torsion_rate``, ``shaft_angle``, ``speed``, ``fs``).
    config : RigConfig
        The configuration simulated (ground truth: speed and crack over time, from its
        scenario).
    spectra : bool
        Also compute and record the rolling order spectra (the monitor's order tracking).
    warn : callable, optional
        Called with a one-line warning if the recording cannot be written.

    Returns
    -------
    bool
        True if the recording was written; False (after a warning) otherwise.  A failure
        never raises: the simulation output is already on disk.
    """
    rec = _open_recorder(path, warn, **sink)
    if rec is None:
        return False
    try:
        fs = float(result['fs'])
        t = np.asarray(result['t'], float)
        start = int(round(t[0] * fs)) if t.size else 0
        channels = {'x': result['x'], 'y': result['y'], 'torsion_angle': result['torsion'],
                    'torsion_rate': result['torsion_rate'], 'speed': result['speed'],
                    'shaft_angle': result['shaft_angle']}
        rec.rotor_from_samples = True  # no snapshots: the pose comes from the samples
        rec.log_setup(config)
        block = max(1, int(round(fs)))  # one second a batch
        frames = config.scenario_keyframes
        blades = list(config.crack_blades)
        # ground truth on the scenario tick (10 ms), as the rig holds it; first, so that the
        # 3D view knows the crack at each time
        tick = np.arange(t[0], t[-1] + 1e-9, 0.01) if t.size else np.empty(0)
        speed = np.full(tick.shape, config.speed_rpm)
        depth = np.full(tick.shape, config.crack_depth_ratio)
        if frames:
            for k, tk in enumerate(tick):
                values = scenario_values(frames, float(tk))
                speed[k] = values.get('speed_rpm', speed[k])
                depth[k] = values.get('crack_depth_ratio', depth[k])
        rec.log_truth_columns(tick, speed_rpm=speed, crack_depth_ratio=depth,
                              crack_blades=blades)
        for i in range(0, len(t), block):
            part = {k: np.asarray(v[i:i + block]) for k, v in channels.items()}
            rec.log_sensor_block(t[i], fs, part, start_index=start + i)
        if spectra and t.size:
            from .spectral import order_spectra
            data = np.column_stack([channels[c] for c in _ANALYSIS_CHANNELS[:3]])
            for s in order_spectra(data, result['shaft_angle'], fs, start_index=start,
                                   block_size=block):
                for row, name in enumerate(_ANALYSIS_CHANNELS[:3]):
                    rec.log_spectrum(s.t_end_s, name, s.orders, s.amplitudes[row])
        return rec.active
    finally:
        rec.close()


def log_analysis_file(path: str, recording: Mapping[str, Any], monitor_config: Any, *,
                      baseline: Any = None, warn: Callable[[str], None] | None = None,
                      **sink: Any) -> bool:
    """Write the recording of an offline analysis (``bladerotor analyze FILE.npz --rrd``).

    Parameters
    ----------
    path : str
        The .rrd file.
    recording : mapping
        What :func:`.analyze.load_recording` returned (``data`` (n, 4) in x, y,
        torsion_angle, torsion_rate order, ``shaft_angle``, ``fs``, ``start_index``).
    monitor_config : MonitorConfig
        The monitor settings of the analysis.
    baseline : Baseline, optional
        The baseline the analysis used (learned from the file when None).

    Returns
    -------
    bool
        True if the recording was written; False (after a warning) otherwise.
    """
    rec = _open_recorder(path, warn, **sink)
    if rec is None:
        return False
    try:
        data = np.asarray(recording['data'], float)
        angle = np.asarray(recording['shaft_angle'], float)
        fs = float(recording['fs'])
        start = int(recording.get('start_index', 0))
        rec.log_setup({'vane_count': monitor_config.vane_count,
                       'blade_count': monitor_config.blade_count},
                      law=monitor_config.law)
        feed = MonitorFeed(monitor_config.to_dict(), fs, baseline=baseline)
        log = SessionLog(rec)
        rec.rotor_from_samples = True  # the pose from the shaft angle, torsion and x, y
        block = max(1, int(round(fs)))
        for i in range(0, data.shape[0], block):
            part = {name: data[i:i + block, j] for j, name in enumerate(_ANALYSIS_CHANNELS)}
            part['shaft_angle'] = angle[i:i + block]
            rec.log_sensor_block((start + i) / fs, fs, part, start_index=start + i)
            ok = np.isfinite(data[i:i + block]).all(axis=1) & np.isfinite(angle[i:i + block])
            if not ok.all():
                continue  # the analysis splits at bad samples; keep the recording simple
            for spectrum, assessment in feed.push(start + i, data[i:i + block],
                                                  angle[i:i + block]):
                log.spectrum(spectrum.t_end_s, _ANALYSIS_CHANNELS[:3], spectrum.orders,
                             spectrum.amplitudes[:3])
                log.crack_assessment(assessment)
        return rec.active
    finally:
        rec.close()


# ---------------------------------------------------------------------- ROS graph
def _yaml_value(value: Any) -> str:
    import json
    return json.dumps(value)


def _params_file(sections: Mapping[str, Mapping[str, Any]], directory: str) -> str:
    """Write a ROS params file with one section per node name; return its path."""
    lines = []
    for node, values in sections.items():
        lines += [f'{node}:', '  ros__parameters:']
        lines += [f'    {k}: {_yaml_value(v)}' for k, v in values.items()]
    path = os.path.join(directory, 'demo_params.yaml')
    Path(path).write_text('\n'.join(lines) + '\n')
    return path


class _CrackInjector:
    """Set ``crack_depth_ratio`` on the rig node through its parameter service."""

    def __init__(self, node: Any, depth: float, earliest_s: float) -> None:
        from rcl_interfaces.srv import SetParameters
        self.client = node.create_client(SetParameters, '/rig/set_parameters')
        self.depth = float(depth)
        self.earliest_s = earliest_s
        self.sent = False
        self.sent_at: float | None = None
        self.error: str | None = None
        self._future = None

    def send(self, now_s: float) -> None:
        from rcl_interfaces.srv import SetParameters
        from rclpy.parameter import Parameter
        if not self.client.service_is_ready():
            return  # try again at the next spin
        request = SetParameters.Request(
            parameters=[Parameter('crack_depth_ratio', value=self.depth).to_parameter_msg()])
        self._future = self.client.call_async(request)
        self._future.add_done_callback(self._done)
        self.sent, self.sent_at = True, now_s

    def _done(self, future: Any) -> None:
        result = future.result()
        if result is None or not result.results or not result.results[0].successful:
            reason = result.results[0].reason if result and result.results else 'no answer'
            self.error = f'the rig refused crack_depth_ratio={self.depth:g}: {reason}'


class _Child:
    """A node in a child process with its output in a file."""

    def __init__(self, module: str, params_file: str, env: Mapping[str, str],
                 directory: str) -> None:
        import subprocess
        self.name = module.rsplit('.', 1)[-1]
        self.log_path = os.path.join(directory, f'{self.name}.log')
        self._log = open(self.log_path, 'wb')
        self.popen = subprocess.Popen(
            [sys.executable, '-m', module, '--ros-args', '--params-file', params_file],
            stdout=self._log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL, env=dict(env))

    def alive(self) -> bool:
        return self.popen.poll() is None

    def stop(self, timeout_s: float = 20.0) -> int:
        import signal
        import subprocess
        self.cpu_s = None
        if self.popen.poll() is None:
            self.popen.send_signal(signal.SIGINT)
            deadline = time.monotonic() + timeout_s
            while time.monotonic() < deadline:
                pid, status, usage = os.wait4(self.popen.pid, os.WNOHANG)
                if pid:
                    self.popen.returncode = os.waitstatus_to_exitcode(status)
                    self.cpu_s = usage.ru_utime + usage.ru_stime
                    break
                time.sleep(0.02)
            else:
                self.popen.kill()
                try:
                    self.popen.wait(5.0)
                except subprocess.TimeoutExpired:
                    pass
        self._log.close()
        return self.popen.returncode

    def log(self) -> str:
        try:
            return Path(self.log_path).read_text(errors='replace')
        except OSError:
            return ''


def run_ros_demo(config: RigConfig, duration_s: float, *, rrd_path: str | None = 'demo.rrd',
                 crack_at_s: float | None = None, crack_depth_ratio: float = DEMO_CRACK_DEPTH,
                 real_time_factor: float = 3.0,
                 domain_id: int | None = None, timeout_s: float = 90.0,
                 sink: Mapping[str, Any] | None = None,
                 monitor_settings: Mapping[str, Any] | None = None,
                 block_rate_hz: float = 20.0,
                 echo: Callable[[str], None] | None = print) -> DemoReport:
    """Run the rig, monitor and recorder nodes as three processes; return what happened.

    The recorder and the monitor start first; the rig starts once both subscribe to its
    sensor topics.  This process watches the monitor's crack status on ``/diagnostics``
    (transitions are echoed), the rig's ground truth and ``/clock``.  Once the monitor has
    learned its baseline and the sim time has reached ``crack_at_s``, it injects the crack
    with a parameter set on the rig (``crack_depth_ratio``); the injection time for the
    latency is the one the rig's ground truth reports.  At ``duration_s`` of sim time (at
    least 4 s after the injection) the three nodes get SIGINT; the recorder flushes and
    closes the .rrd.

    The data a subscriber receives starts when DDS has matched it with the rig, typically
    0.5-1.5 s of wall time after the rig starts (1.5-4.5 s of sim time at RTF 3): the
    recording of a ROS session starts there, the monitor learns from its first data.

    Parameters
    ----------
    config : RigConfig
        Rig settings (the crack from its ``scenario``, see :func:`demo_config`).
    duration_s : float
        Sim time to run (s).
    rrd_path : str or None
        Recording written by the recorder node.
    crack_at_s : float, optional
        Earliest sim time of the crack injection (s); it waits for the learned baseline.
    crack_depth_ratio : float
        Crack depth a/h set on the rig (0: no crack).
    real_time_factor : float
        Pacing of the rig (sim seconds per wall second).
    domain_id : int, optional
        ROS_DOMAIN_ID of the graph (default: the environment's, else 0).
    timeout_s : float
        Wall time after which the run is abandoned (s).
    sink : mapping, optional
        Viewer options of the recorder (``spawn``, ``connect_url``, ``serve_web``,
        ``web_port``, ``grpc_port``).
    monitor_settings : mapping, optional
        MonitorConfig values (default: the demo's).
    block_rate_hz : float
        Sensor blocks per simulated second.
    echo : callable or None
        Called with each transition line.

    Raises
    ------
    RuntimeError
        If ROS 2 (rclpy) cannot be imported, a node exits early or the graph does not come
        up; the message says what to do.
    """
    import tempfile
    try:
        import rclpy
        from rclpy.context import Context
        from rclpy.executors import SingleThreadedExecutor

        from diagnostic_msgs.msg import DiagnosticArray
        from rosgraph_msgs.msg import Clock
    except ImportError as exc:
        raise RuntimeError(
            f'ROS 2 is not available ({exc}): source a ROS 2 install or '
            'pip install -r requirements-ros.txt, or run: bladerotor demo --mode offline') \
            from None
    from .messages import CLOCK_TOPIC, DIAGNOSTICS_TOPIC, LATERAL
    from .nodes.recorder import parse_crack_status

    wall0 = time.perf_counter()
    sink = dict(sink or {})
    domain = int(domain_id if domain_id is not None else os.environ.get('ROS_DOMAIN_ID', 0))
    env = dict(os.environ)
    env.update({'ROS_DOMAIN_ID': str(domain), 'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST',
                'PYTHONUNBUFFERED': '1', 'RCUTILS_COLORIZED_OUTPUT': '0'})
    env.pop('ROS_LOCALHOST_ONLY', None)
    root = str(Path(__file__).resolve().parents[1])
    env['PYTHONPATH'] = os.pathsep.join([root] + [p for p in env.get('PYTHONPATH', '')
                                                  .split(os.pathsep) if p])
    rig_values = {k: v for k, v in config.to_dict().items()}
    rig_values.update({'scenario': '', 'crack_depth_ratio': 0.0})  # the crack comes by param
    rig_values.update({'real_time_factor': float(real_time_factor),
                       'block_rate': float(block_rate_hz), 'use_sim_time': False,
                       # the monitor and the recorder get the blocks from t = 0
                       'wait_for_subscribers': 2})
    mon = dict(DEMO_MONITOR_SETTINGS)
    mon.update({'vane_count': config.vane_count, 'blade_count': config.blade_count,
                'diagnostics_period': 0.5, 'use_sim_time': True})
    mon.update(monitor_settings or {})
    rec_values = {'rrd_path': os.path.abspath(rrd_path) if rrd_path else '',
                  'spawn_viewer': bool(sink.get('spawn', False)),
                  'connect_url': sink.get('connect_url') or '',
                  'serve_web': bool(sink.get('serve_web', False)),
                  'web_port': int(sink.get('web_port', 9090)),
                  'grpc_port': int(sink.get('grpc_port', 9876)),
                  'raw_decimation': int(sink.get('raw_decimation', 1)),
                  'recording_name': 'bladerotor demo', 'use_sim_time': True}
    log = SessionLog(None, echo)
    crack_seen: list[float] = []
    sim_time = [0.0]
    children: list[_Child] = []
    status = {'samples': None}
    with tempfile.TemporaryDirectory(prefix='bladerotor_demo_') as tmp:
        params = _params_file({'rig': rig_values, 'monitor': mon, 'recorder': rec_values}, tmp)
        context = Context()
        rclpy.init(context=context, domain_id=domain)
        node = None
        try:
            node = rclpy.create_node('demo_watch', context=context)
            executor = SingleThreadedExecutor(context=context)
            executor.add_node(node)

            def on_diagnostics(msg: Any) -> None:
                for st in msg.status:
                    if st.name.endswith(': crack'):
                        crack = parse_crack_status(st)
                        if crack is not None:
                            log.assessment(crack['time_s'], crack['level'], crack['learning'],
                                           crack['message'])

            def on_clock(msg: Any) -> None:
                sim_time[0] = msg.clock.sec + 1e-9 * msg.clock.nanosec

            def on_truth(msg: Any) -> None:
                from .messages import msg_to_truth
                try:
                    truth = msg_to_truth(msg)
                except ValueError:
                    return
                if truth.get('crack_depth_ratio', 0) > 0 and not crack_seen:
                    crack_seen.append(float(truth.get('time', math.nan)))

            from .messages import ground_truth_qos, GROUND_TRUTH_TOPIC
            node.create_subscription(DiagnosticArray, DIAGNOSTICS_TOPIC, on_diagnostics, 50)
            node.create_subscription(Clock, CLOCK_TOPIC, on_clock, 10)
            node.create_subscription(DiagnosticArray, GROUND_TRUTH_TOPIC, on_truth,
                                     ground_truth_qos())
            lateral = '/' + LATERAL.topic
            for module in ('bladerotor_ros.nodes.recorder', 'bladerotor_ros.nodes.monitor'):
                children.append(_Child(module, params, env, tmp))

            def wait_for(predicate: Callable[[], bool], what: str, limit_s: float) -> None:
                deadline = time.monotonic() + limit_s
                while not predicate():
                    for child in children:
                        if not child.alive():
                            raise RuntimeError(f'the {child.name} node exited with '
                                               f'{child.popen.returncode} while waiting for '
                                               f'{what}:\n{child.log()[-2000:]}')
                    if time.monotonic() > deadline:
                        raise RuntimeError(f'timed out after {limit_s:g} s waiting for {what}')
                    executor.spin_once(timeout_sec=0.05)

            wait_for(lambda: node.count_subscribers(lateral) >= 2,
                     'the monitor and the recorder to subscribe to ' + lateral, 45.0)
            children.append(_Child('bladerotor_ros.nodes.rig', params, env, tmp))
            remaining = max(1.0, timeout_s - (time.perf_counter() - wall0))
            injector = _CrackInjector(node, crack_depth_ratio, crack_at_s or 0.0)

            def done() -> bool:
                now = sim_time[0]
                if crack_depth_ratio > 0 and not injector.sent and now >= (crack_at_s or 0.0) \
                        and log.state in ('healthy', 'warning'):
                    injector.send(now)  # after the baseline is learned, never before
                    if echo is not None:
                        echo(f't={now:7.2f} s  injecting a crack: ros2 param set /rig '
                             f'crack_depth_ratio {crack_depth_ratio:g}')
                injected = crack_seen[0] if crack_seen else injector.sent_at
                end = duration_s if injected is None else max(duration_s, injected + 4.0)
                return now >= end
            wait_for(done, f'{duration_s:g} s of sim time', remaining)
            if injector.error:
                raise RuntimeError(injector.error)
        finally:
            codes = {}
            run_wall = time.perf_counter() - wall0
            for child in reversed(children):  # rig first, the recorder last
                codes[child.name] = child.stop()
            cpu = {c.name: c.cpu_s for c in children if getattr(c, 'cpu_s', None) is not None}
            for child in children:
                text = child.log()
                if codes[child.name] not in (0, None):
                    print(f'--- {child.name} node exited with {codes[child.name]}:\n'
                          f'{text[-3000:]}', file=sys.stderr)
                if child.name == 'recorder':
                    for line in text.splitlines():
                        if 'recording closed:' in line:
                            status['samples'] = int(line.split('recording closed:')[1].split()[0])
                        elif 'no recording' in line or 'WARN' in line:
                            print(line, file=sys.stderr)
            if node is not None:
                node.destroy_node()
            context.try_shutdown()
    n = status['samples'] if status['samples'] is not None else int(duration_s
                                                                     * config.sample_rate)
    report = DemoReport(log.transitions, crack_seen[0] if crack_seen else None,
                        log.first_alarm_s, duration_s, n, rrd_path,
                        time.perf_counter() - wall0)
    report.cpu_s = cpu
    report.run_wall_s = run_wall
    return report


# ---------------------------------------------------------------------- CLI
def _print_report(report: DemoReport, config: RigConfig) -> None:
    if report.first_alarm_s is None:
        print(f'no crack alarm within {report.duration_s:g} s of sim time')
    else:
        alarm = next(t for t in report.transitions if t.state == 'alarm')
        print(f'ALARM at t={alarm.time_s:.2f} s: {alarm.explanation}')
        if report.latency_s is not None:
            print(f'detection latency: {report.latency_s:.2f} s of sim time after the crack '
                  f'(a/h={_depth(config):g} on blade(s) {list(config.crack_blades)}) was '
                  f'injected at t={report.crack_at_s:.2f} s')
    if report.rrd_path and os.path.exists(report.rrd_path):
        size = os.path.getsize(report.rrd_path) / 1e6
        print(f'wrote {report.rrd_path} ({size:.1f} MB, {report.samples} samples at '
              f'{config.sample_rate:g} Hz); open it with: rerun {report.rrd_path}')
    cpu = ', '.join(f'{name} {sec:.1f} s' for name, sec in sorted(report.cpu_s.items()))
    print(f'wall time {report.wall_s:.1f} s' + (f' (CPU: {cpu})' if cpu else ''))


def _depth(config: RigConfig) -> float:
    frames = config.scenario_keyframes
    return frames[-1][1].get('crack_depth_ratio', config.crack_depth_ratio) if frames \
        else config.crack_depth_ratio


def _cmd_demo(args: argparse.Namespace) -> int:
    for name in ('duration', 'crack_at', 'rtf'):
        value = getattr(args, name)
        if not (math.isfinite(value) and value > 0):
            args._parser.error(f'{name.replace("_", "-")}={value!r} is out of range: allowed '
                               f'{name.replace("_", "-")} > 0')
    if not args.crack_at < args.duration:
        args._parser.error(f'crack-at={args.crack_at!r} is out of range: allowed '
                           f'baseline ({DEMO_MONITOR_SETTINGS["baseline_duration"]:g} s) < '
                           f'crack-at < duration={args.duration:g} (s)')
    if not 0 < args.crack_depth <= 0.9:
        args._parser.error(f'crack-depth={args.crack_depth!r} is out of range: allowed '
                           '0 < crack-depth <= 0.9')
    from .recording import sink_options_from_args
    sink = sink_options_from_args(args)
    rrd = sink.pop('rrd_path')
    config = demo_config(args.crack_at, args.crack_depth)
    print(f'bladerotor demo ({args.mode}): N_s={config.vane_count} vanes, '
          f'N_d={config.blade_count} blades, {config.speed_rpm:g} rpm, fs={config.sample_rate:g}'
          f' Hz, probe noise {config.probe_noise_m:g} m, eccentricity '
          f'{config.eccentricity:g} m; baseline '
          f'{DEMO_MONITOR_SETTINGS["baseline_duration"]:g} s, crack a/h={args.crack_depth:g} '
          f'on blade 0 at t={args.crack_at:g} s, {args.duration:g} s of sim time', flush=True)
    if args.mode == 'offline':
        report = run_offline(config, args.duration, rrd_path=rrd, crack_at_s=args.crack_at,
                             **sink)
    else:
        report = run_ros_demo(config, args.duration, rrd_path=rrd, crack_at_s=args.crack_at,
                              crack_depth_ratio=args.crack_depth, real_time_factor=args.rtf,
                              domain_id=args.domain_id,
                              timeout_s=args.timeout, sink=sink)
    _print_report(report, config)
    return 0 if report.first_alarm_s is not None else 1


def add_subparser(subparsers: Any) -> argparse.ArgumentParser:
    """Register ``demo`` on the ``bladerotor`` subcommand parsers."""
    from .recording import add_sink_arguments
    p = subparsers.add_parser(
        'demo', help='rig + monitor + recorder: learn, inject a crack, raise the alarm',
        description='Run the rig, the crack monitor and the recorder on embedded defaults '
                    '(N_s=7, N_d=5, 2900 rpm, noise and eccentricity on): the monitor learns '
                    'its baseline, a crack is injected mid-run, the alarm is printed with its '
                    'explanation and latency, and a rerun recording is left behind.')
    p.add_argument('--mode', choices=('ros', 'offline'), default='ros',
                   help='ros: three ROS processes on sim time (default); offline: one '
                        'process, no ROS')
    p.add_argument('--duration', type=float, default=DEMO_DURATION_S, metavar='S',
                   help=f'sim time to run (default {DEMO_DURATION_S:g} s)')
    p.add_argument('--crack-at', type=float, default=DEMO_CRACK_AT_S, metavar='S',
                   help=f'sim time of the crack injection (default {DEMO_CRACK_AT_S:g} s)')
    p.add_argument('--crack-depth', type=float, default=DEMO_CRACK_DEPTH, metavar='A_H',
                   help=f'crack depth ratio a/h injected (default {DEMO_CRACK_DEPTH:g})')
    p.add_argument('--rtf', type=float, default=3.0, metavar='X',
                   help='real-time factor of the rig in ros mode (default 3)')
    p.add_argument('--domain-id', type=int, default=None, metavar='N',
                   help='ROS_DOMAIN_ID for the demo graph (default: the environment\'s, or 0)')
    p.add_argument('--timeout', type=float, default=90.0, metavar='S',
                   help='give up after this wall time in ros mode (default 90 s)')
    add_sink_arguments(p, rrd_default='demo.rrd')
    p.set_defaults(func=_cmd_demo, _parser=p)
    return p


def _main(argv: Sequence[str] | None = None) -> int:  # pragma: no cover - python -m
    parser = argparse.ArgumentParser(prog='bladerotor')
    add_subparser(parser.add_subparsers(dest='command', required=True))
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except ConfigError as exc:
        parser.error(str(exc))
    return 2


if __name__ == '__main__':  # pragma: no cover
    sys.exit(_main())
