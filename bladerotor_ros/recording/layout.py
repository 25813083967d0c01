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
"""What a recording holds: the timeline, the entity paths, the channels and their colours.

Plain constants (no rerun import): the blueprint, the encoder, the 3D scene, the tests and
the docs all take the names from here.
"""

from __future__ import annotations

from bladerotor_ros.wire.node_parameters import MAX_RAW_DECIMATION as _MAX_RAW_DECIMATION

__all__ = [
    'APPLICATION_ID', 'BUFFER_COLUMNS', 'ENTITY_PATHS', 'LATERAL_CHANNELS',
    'INDICATOR_GROUPS', 'MAX_RAW_DECIMATION', 'RAW_CHANNELS', 'RAW_COLUMNS', 'SHAFT_COLUMN',
    'SPECTRUM_CHANNELS', 'SPEED_TIMELINE', 'BTT_TIMELINE', 'TIMELINE', 'indicator_group',
]

#: Application id of every recording of the project (the viewer groups by it).
APPLICATION_ID = 'bladerotor'
#: The main timeline: simulation time, logged as a duration since t = 0.
TIMELINE = 'sim_time'
#: The speed timeline of the 1x vectors (a sequence in whole rpm, from the keyphasor): with
#: it selected in the time panel the Bode views plot against speed.
SPEED_TIMELINE = 'speed_rpm'
#: The blade tip timing revolution timeline (a sequence: revolutions since the BTT stream's
#: first OPR pulse): the per-blade tip deflections against revolution.
BTT_TIMELINE = 'btt_revolution'
#: Largest ``raw_decimation`` (samples per min/max envelope group of ``rig/sensors``): the
#: recorder node's parameter range, defined with the node tables.
MAX_RAW_DECIMATION = _MAX_RAW_DECIMATION

#: Raw sensor channels recorded at the full sample rate, with their SI units.
RAW_CHANNELS: tuple[tuple[str, str], ...] = (
    ('x', 'm'), ('y', 'm'), ('torsion_angle', 'rad'), ('torsion_rate', 'rad/s'),
    ('speed', 'rad/s'),
)
#: Column of each channel in a row of ``rig/sensors`` (the order of :data:`RAW_CHANNELS`).
RAW_COLUMNS = {name: j for j, (name, _unit) in enumerate(RAW_CHANNELS)}
#: Buffer column of the shaft angle (buffered for the rotor pose, not recorded as a series).
SHAFT_COLUMN = len(RAW_CHANNELS)
#: Buffer column of every channel the sample batches hold.
BUFFER_COLUMNS = dict(RAW_COLUMNS, shaft_angle=SHAFT_COLUMN)
#: Channels whose order spectra are lateral (the others are torsional).
LATERAL_CHANNELS = ('x', 'y')
#: Channels whose rolling order spectra the blueprint shows.
SPECTRUM_CHANNELS = ('torsion_angle', 'x', 'y')

#: Entity paths, one place: tests, docs and the blueprint use these.
ENTITY_PATHS = {
    'sensors': 'rig/sensors',                    # Scalars at fs, one series per channel
    'orbit': 'rig/orbit',                        # LineStrips2D, um, drawn y up
    'truth': 'rig/truth',                        # + /speed_rpm, /crack_depth_ratio, ...
    'truth_crack': 'rig/truth/crack',            # StateChange 'no crack' / 'crack'
    'rig_events': 'rig/events',                  # TextLog: ground-truth changes
    'spectrum': 'monitor/spectrum',              # + /<channel>/{amplitude,aero,crack}
    'waterfall': 'monitor/waterfall',            # + /<channel>: LineStrips3D per frame
    'indicators': 'monitor/indicators',          # + /<group>/<name>: Scalars
    'detector_state': 'monitor/state',           # StateChange: detector state
    'events': 'monitor/events',                  # TextLog: every alarm transition
    'bode': 'monitor/bode',                      # + /{amplitude,phase_lag}/<ch>: Scalars
    'polar': 'monitor/polar',                    # + /<ch>: LineStrips2D, static, um
    'btt_deflection': 'monitor/btt/deflection',  # + /blade_<b>: Scalars, um, per revolution
    'btt_resonance': 'monitor/btt/resonance',    # + /blade_<b>: Scalars at each fitted crossing
    'btt_static_z': 'monitor/btt/static_z',      # BarChart per blade, static (|z_s|)
    'btt_events': 'monitor/btt/events',          # TextLog: resonance fits, crack decision
    'btt_blades': 'monitor/btt/blades',          # + /<quantity>: Scalars, one per blade (live)
    'btt_flagged': 'monitor/btt/flagged',        # StateChange: the blades named (live)
    'rotor': 'rotor',                            # Transform3D: orbit + rotation
    'disk': 'rotor/disk',                        # static geometry (rotor frame)
    'blades': 'rotor/blades',                    # LineStrips3D per snapshot
    'vanes': 'stator/vanes',                     # static, fixed frame
    'config': 'session/config',                  # TextDocument, static
}

#: The crack indicators' groups (``monitor/indicators/<group>/<name>``), one view each, so
#: that a legend lists at most the six lateral indicators (x, y at N_s-1, N_s+1, ...).
INDICATOR_GROUPS = ('torsion', 'lateral')


def indicator_group(name: str) -> str:
    """Return the group of crack indicator ``name`` (``<channel>_<order>x``).

    ``'lateral'`` for an indicator of x or y, else ``'torsion'``.
    """
    channel = str(name).rsplit('_', 1)[0]
    return 'lateral' if channel in LATERAL_CHANNELS else 'torsion'


# colours (RGBA)
GREY = (170, 170, 170, 255)
BLADE = (190, 200, 215, 255)
AERO = (60, 140, 255, 255)
CRACK = (235, 60, 50, 255)
CHANNEL_COLORS = {
    'x': (31, 119, 180, 255), 'y': (255, 127, 14, 255), 'torsion_angle': (44, 160, 44, 255),
    'torsion_rate': (148, 103, 189, 255), 'speed': (120, 120, 120, 255),
}
STATE_COLORS = {
    'learning': (120, 120, 120, 255), 'healthy': (44, 160, 44, 255),
    'ok': (44, 160, 44, 255), 'warning': (255, 165, 0, 255), 'warn': (255, 165, 0, 255),
    'alarm': (220, 40, 40, 255), 'crack': (220, 40, 40, 255), 'no crack': (44, 160, 44, 255),
}
#: TextLog level of each alarm or detector level.
LEVELS = {'ok': 'INFO', 'info': 'INFO', 'learning': 'INFO', 'healthy': 'INFO',
          'warn': 'WARN', 'warning': 'WARN', 'alarm': 'ERROR', 'error': 'ERROR',
          'stale': 'WARN', 'debug': 'DEBUG'}
