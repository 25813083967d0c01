# Copyright 2026 The bladerotor_ros authors
# Licensed under the Apache License, Version 2.0 (see package.xml).
"""Validated configuration of the virtual rig: the table :class:`RigConfig` and its rules.

Every setting of the model is one field of :class:`RigConfig` (name, type, default, allowed
range, unit, description; :func:`~.parameters.parameter`), and :data:`PARAMETERS` is derived
from those fields.  The CLI, the ROS nodes (which declare one ROS parameter per entry, with a
descriptor built from the same entry) and the tests all go through it, so a bad value is
refused with the same message everywhere::

    crack_depth_ratio=1.2 is out of range: allowed 0 <= crack_depth_ratio <= 0.9

YAML files (:mod:`.params_file`) use the ROS 2 params-file layout so that one file serves
``--ros-args --params-file`` and ``bladerotor simulate --config``; scheduled changes are
parsed by :mod:`.scenario`.

:class:`RigConfig` is ~260 lines: the table (~180, one field per setting, with its meaning)
and the cross-parameter rules beside it.
"""

from __future__ import annotations

import functools
import json
import math
from typing import Any, Mapping

from bladerotor_ros.common.units import rpm_to_rad_s

from .parameters import ConfigError, parameter, parameter_table, ParameterSet, ParameterSpec
from .scenario import parse_scenario

__all__ = ['IDEALISED', 'PARAMETERS', 'PARAMETERS_BY_NAME', 'RigConfig']


@parameter_table
class RigConfig(ParameterSet):
    """A validated, immutable set of rig settings, in SI units (rpm only for ``speed_rpm``).

    Build with ``RigConfig()`` for the defaults, ``RigConfig(mapping)``,
    :func:`~.params_file.load_yaml`, or ``cfg.replace(name=value)``.  Every construction
    validates each value against its range and the cross-parameter rules
    (:meth:`check_relations`); a refused value raises :class:`~.parameters.ConfigError`
    naming the parameter, the value and the allowed range.
    """

    # --- shaft (Eqs. 1, 2, 6-8) ---
    shaft_length: float = parameter(
        default=0.6, minimum=0.05, maximum=10.0, unit='m', structural=True, group='geometry',
        description='Shaft length between the pinned supports')
    shaft_radius: float = parameter(
        default=0.01, minimum=1e-3, maximum=0.5, unit='m', structural=True, group='geometry',
        description='Shaft radius (solid circular section)')
    disk_position: float = parameter(
        default=0.3, minimum=0.0, maximum=10.0, unit='m', structural=True, group='geometry',
        description='Axial position of the disk, measured from the drive end')
    probe_position: float = parameter(
        default=0.2, minimum=0.0, maximum=10.0, unit='m', structural=True, group='geometry',
        description='Axial position of the x/y displacement probes, measured from the drive end')
    # --- disk (Eq. 3) ---
    disk_inner_radius: float = parameter(
        default=0.01, minimum=0.0, maximum=5.0, unit='m', structural=True, group='geometry',
        description='Disk inner radius')
    disk_outer_radius: float = parameter(
        default=0.1, minimum=1e-3, maximum=5.0, unit='m', structural=True, group='geometry',
        description='Disk outer radius (blade root radius)')
    disk_thickness: float = parameter(
        default=0.02, minimum=1e-4, maximum=1.0, unit='m', structural=True, group='geometry',
        description='Disk axial thickness')
    # --- blades (Eqs. 4, 5, 9) ---
    blade_count: int = parameter(
        default=5, minimum=2, maximum=64, structural=True, group='geometry',
        description='Number of moving blades N_d')
    blade_length: float = parameter(
        default=0.08, minimum=1e-3, maximum=5.0, unit='m', structural=True, group='geometry',
        description='Blade length (span) L')
    blade_width: float = parameter(
        default=0.02, minimum=1e-4, maximum=1.0, unit='m', structural=True, group='geometry',
        description='Blade chord width b')
    blade_thickness: float = parameter(
        default=0.003, minimum=1e-5, maximum=0.5, unit='m', structural=True, group='geometry',
        description='Blade thickness h (bending direction)')
    blade_setting_angle: float = parameter(
        default=math.radians(30.0), minimum=0.0, maximum=math.pi / 2, unit='rad', structural=True,
        group='geometry',
        description='Blade setting angle beta: v*cos(beta) is in the disk plane, v*sin(beta) '
                    'axial')
    # --- material ---
    youngs_modulus: float = parameter(
        default=210e9, minimum=1e6, maximum=1e13, unit='Pa', structural=True, group='material',
        description="Young's modulus E (shaft, disk, blades)")
    density: float = parameter(
        default=7850.0, minimum=1.0, maximum=1e5, unit='kg/m^3', structural=True, group='material',
        description='Mass density rho')
    poisson_ratio: float = parameter(
        default=0.3, minimum=0.0, maximum=0.49, structural=True, group='material',
        description="Poisson's ratio nu")
    damping_ratio: float = parameter(
        default=0.02, minimum=0.0, maximum=0.5, structural=True, group='material',
        description='Modal damping ratio zeta of every mode')
    # --- discretisation ---
    shaft_modes: int = parameter(
        default=10, minimum=2, maximum=24, structural=True, group='discretisation',
        description='Reduced bending coordinates per plane of the Timoshenko FE shaft: 2 static '
                    'shapes at the disk + (shaft_modes - 2) modes with the disk held (replaces '
                    'Eqs. 6, 7)')
    shaft_elements: int = parameter(
        default=40, minimum=4, maximum=400, structural=True, group='discretisation',
        description='Timoshenko finite elements along the shaft (bending)')
    torsion_modes: int = parameter(
        default=2, minimum=1, maximum=8, structural=True, group='discretisation',
        description='Assumed torsion modes of the shaft (Eq. 8)')
    blade_modes: int = parameter(
        default=2, minimum=2, maximum=5, structural=True, group='discretisation',
        description='Cantilever assumed modes per blade (Eq. 9)')
    sample_rate: float = parameter(
        default=10000.0, minimum=100.0, maximum=1e6, unit='Hz', structural=True,
        group='discretisation',
        description='Sensor sample rate f_s')
    # --- operation ---
    speed_rpm: float = parameter(
        default=2900.0, minimum=0.0, maximum=30000.0, unit='rpm', group='operation',
        description='Shaft speed')
    speed_ramp_rate: float = parameter(
        default=50.0, minimum=0.01, maximum=1e5, unit='rpm/s', group='operation',
        zero_means='a step',
        description='Rate limit of the drive: a speed_rpm set at run time is reached at this '
                    'rate (a scenario sets its own ramps)')
    speed_wander_rpm: float = parameter(
        default=0.0, minimum=0.0, maximum=500.0, unit='rpm', group='operation',
        description='Speed fluctuation of the drive around its set point, rms (Gauss-Markov; '
                    '0 = none, a grid-fed machine has ~1.5, doc/sensors.md)')
    speed_wander_bandwidth_hz: float = parameter(
        default=0.05, minimum=0.001, maximum=10.0, unit='Hz', group='operation',
        description='Corner frequency of the speed fluctuation (its correlation time is '
                    '1 / (2 pi f))')
    # --- aerodynamic load (Eq. 13) ---
    aero_enabled: bool = parameter(
        default=True, group='aero',
        description='Aerodynamic vane-passing load on/off')
    vane_count: int = parameter(
        default=7, minimum=1, maximum=500, structural=True, group='aero',
        description='Number of stationary vanes N_s')
    aero_mean_load: float = parameter(
        default=100.0, minimum=0.0, maximum=1e6, unit='N/m', group='aero',
        description='Steady aerodynamic load per unit span on each blade, p_0 of Eq. 13 (100 N/m:'
                    ' a 4.9 N m, 1.5 kW stage at 2900 rpm); replaced by stage_torque, stage_power'
                    ' or blade_pressure when one of them is > 0')
    stage_torque: float = parameter(
        default=0.0, minimum=0.0, maximum=1e7, unit='N m', group='aero',
        description='Steady aerodynamic torque of the blade row; > 0 sets p_0 = T / (N_d L r_m '
                    'cos(beta)), r_m = disk_outer_radius + blade_length / 2 (0 = use '
                    'aero_mean_load)')
    stage_power: float = parameter(
        default=0.0, minimum=0.0, maximum=1e9, unit='W', group='aero',
        description='Steady power of the blade row at speed_rpm; > 0 sets the torque P / Omega '
                    'and so p_0 (0 = use aero_mean_load)')
    blade_pressure: float = parameter(
        default=0.0, minimum=0.0, maximum=1e8, unit='Pa', group='aero',
        description='Steady pressure difference across each blade; > 0 sets p_0 = pressure * '
                    'blade_width (0 = use aero_mean_load)')
    aero_wake_depth: float = parameter(
        default=0.1, minimum=0.0, maximum=1.0, group='aero',
        description='Vane-wake modulation depth: peak unsteady / steady load (0.1: real stages '
                    'have unsteady blade forces of 5-20 % of the steady one)')
    aero_paper_pulse: bool = parameter(
        default=False, group='aero',
        description="The paper's fully modulated pulse train p_k = 2 p_0 exp(-(2 pi k w)^2 / 2) "
                    'of Eq. 13 (aero_wake_depth ignored)')
    aero_pulse_width: float = parameter(
        default=0.05, minimum=0.005, maximum=0.5, group='aero',
        description='Standard deviation of the Gaussian vane-wake pulse, as a fraction of the '
                    'vane pitch')
    aero_harmonics: int = parameter(
        default=8, minimum=0, maximum=64, group='aero',
        description='Number of Fourier harmonics K of the pulse kept in Eq. 13')
    # --- faults ---
    crack_depth_ratio: float = parameter(
        default=0.0, minimum=0.0, maximum=0.9, group='crack',
        description='Relative crack depth a/h of the breathing blade crack (0 = no crack), Eqs. '
                    '14-15')
    crack_blades: list[int] = parameter(
        default=[0], minimum=0, maximum=63, group='crack',
        description='Indices of the cracked blades')
    crack_position: float = parameter(
        default=0.1, minimum=0.0, maximum=0.95, group='crack',
        description='Radial position of the crack as a fraction of the blade span from the root')
    eccentricity: float = parameter(
        default=8.2e-6, minimum=0.0, maximum=1e-2, unit='m', group='faults',
        description='Disk mass eccentricity (unbalance); 8.2e-6 = balance grade ISO 21940 G2.5 at'
                    ' 2900 rpm (e = 2.5 mm/s / Omega)')
    mistuning: float = parameter(
        default=0.015, minimum=0.0, maximum=0.3, structural=True, group='faults',
        description='Standard deviation of the blade stiffness scatter, as a fraction (0.015 = '
                    '1.5 %)')
    # --- sensors (doc/sensors.md) ---
    probe_noise_m: float = parameter(
        default=5e-7, minimum=0.0, maximum=1e-3, unit='m', group='sensors',
        description='White noise of each proximity probe (x, y), rms')
    probe_runout_m: float = parameter(
        default=1.5e-6, minimum=0.0, maximum=1e-3, unit='m', group='sensors',
        description='Mechanical + electrical runout of each probe track at 1x (zero-peak); order '
                    'k has probe_runout_m / k, phases per probe from the seed')
    probe_runout_orders: int = parameter(
        default=4, minimum=1, maximum=20, group='sensors',
        description='Highest shaft order of the probe runout pattern')
    probe_sensitivity_error: float = parameter(
        default=0.0, minimum=-0.5, maximum=0.5, group='sensors',
        description="Relative error of the probes' scale factor (0.05: the probes read 5 % high)")
    probe_lowpass_hz: float = parameter(
        default=0.0, minimum=0.0, maximum=5e5, unit='Hz', group='sensors',
        description='Corner of the 4th-order Butterworth anti-alias low-pass of the probes (0 = '
                    'none); below sample_rate / 2')
    probe_adc_bits: int = parameter(
        default=16, minimum=0, maximum=32, group='sensors',
        description="Resolution of the probes' ADC over probe_range_m (0 = no quantisation)")
    probe_range_m: float = parameter(
        default=2e-3, minimum=1e-6, maximum=1.0, unit='m', group='sensors',
        description="Full-scale span of the probes' ADC, centred on the mean gap")
    torsion_noise_rad: float = parameter(
        default=1e-5, minimum=0.0, maximum=1.0, unit='rad', group='sensors',
        description='White noise of the torsion angle measurement, rms; the rate channel is its '
                    'derivative (noise sqrt(2) * sample_rate times larger)')
    keyphasor_jitter_s: float = parameter(
        default=2e-6, minimum=0.0, maximum=1e-2, unit='s', group='sensors',
        description='Timing jitter of the once-per-revolution keyphasor pulse, rms')
    # --- blade tip timing (doc/sensors.md, model/btt.py) ---
    btt_probe_angles_rad: list[float] = parameter(
        default=[0.3491, 0.6458, 1.4137, 2.3213], minimum=0.0, maximum=2 * math.pi,
        unit='rad', group='sensors',
        description='Angles of the blade tip timing probes in the casing, 1 to 16, measured '
                    'like the shaft angle from the OPR (20, 37, 81, 133 deg: unequal spacings, '
                    'so that no two engine orders up to 40 look alike on all probes)')
    btt_clock_hz: float = parameter(
        default=5e7, minimum=1e3, maximum=1e11, unit='Hz', group='sensors',
        zero_means='no quantisation',
        description='Counter clock of the BTT system: arrival and OPR times are quantised '
                    'down to its period (0 = no quantisation)')
    btt_arrival_noise_s: float = parameter(
        default=2e-8, minimum=0.0, maximum=1e-3, unit='s', group='sensors',
        description='White noise of each BTT arrival time (probe and trigger), rms')
    btt_opr_jitter_s: float = parameter(
        default=3e-8, minimum=0.0, maximum=1e-2, unit='s', group='sensors',
        description='Timing jitter of the BTT once-per-revolution reference, rms')
    btt_probe_angle_error_rad: float = parameter(
        default=5e-4, minimum=0.0, maximum=0.1, unit='rad', group='sensors',
        description='Installation error of each BTT probe angle, rms (one fixed draw per '
                    'probe from the seed)')
    btt_missed_pulse_fraction: float = parameter(
        default=0.0, minimum=0.0, maximum=1.0, group='sensors',
        description='Probability that a BTT probe misses a blade arrival')
    btt_spurious_pulse_rate_hz: float = parameter(
        default=0.0, minimum=0.0, maximum=1e5, unit='Hz', group='sensors',
        description='Rate of spurious pulses of each BTT probe (Poisson)')
    seed: int = parameter(
        default=0, minimum=0, maximum=2**31 - 1, structural=True, group='sensors',
        description='Random seed of the mistuning and of the sensor noise')
    scenario: str = parameter(
        default='', group='operation',
        description='Scheduled changes as "TIME: name=value, ...; TIME: ..." with linear '
                    'interpolation between key times (s), e.g. "10: crack_depth_ratio=0; 60: '
                    'crack_depth_ratio=0.4"')

    def check_relations(self, v: Mapping[str, Any]) -> None:
        """Refuse values that break a rule between settings (raise ConfigError)."""
        length = v['shaft_length']
        for name in ('disk_position', 'probe_position'):
            if not 0.0 < v[name] < length:
                raise ConfigError(f'{name}={v[name]!r} is out of range: allowed 0 < {name} < '
                                  f'shaft_length={length:g} (m)')
        if not v['disk_thickness'] < length:
            raise ConfigError(f"disk_thickness={v['disk_thickness']!r} is out of range: allowed "
                              f'disk_thickness < shaft_length={length:g} (m)')
        margin = max(0.01 * length, 0.5 * v['disk_thickness'])
        if not margin <= v['disk_position'] <= length - margin:
            raise ConfigError(
                f"disk_position={v['disk_position']!r} is out of range: the disk must sit on the "
                f"shaft, at least {margin:g} m (half of disk_thickness={v['disk_thickness']:g}, "
                f'and 1 % of the shaft) from either support: allowed {margin:g} <= '
                f'disk_position <= {length - margin:g} (m)')
        if not v['disk_inner_radius'] < v['disk_outer_radius']:
            raise ConfigError(
                f"disk_inner_radius={v['disk_inner_radius']!r} is out of range: allowed "
                f"disk_inner_radius < disk_outer_radius={v['disk_outer_radius']:g} (m)")
        for blade in v['crack_blades']:
            if blade >= v['blade_count']:
                raise ConfigError(
                    f"crack_blades={v['crack_blades']!r} is out of range: allowed "
                    f"0 <= index < blade_count={v['blade_count']}")
        if len(set(v['crack_blades'])) != len(v['crack_blades']):
            raise ConfigError(f"crack_blades={v['crack_blades']!r} must not repeat a blade")
        if not v['probe_lowpass_hz'] < 0.5 * v['sample_rate']:
            raise ConfigError(
                f"probe_lowpass_hz={v['probe_lowpass_hz']!r} is out of range: allowed "
                f"probe_lowpass_hz < sample_rate/2={0.5 * v['sample_rate']:g} (Hz)")
        given = [n for n in ('stage_torque', 'stage_power', 'blade_pressure') if v[n] > 0]
        if len(given) > 1:
            raise ConfigError(f'{given[1]}={v[given[1]]!r} conflicts with {given[0]}='
                              f'{v[given[0]]!r}: give the steady aerodynamic load one way only')
        if given and given[0] in ('stage_torque', 'stage_power') and \
                math.cos(v['blade_setting_angle']) < 0.01:
            raise ConfigError(
                f"{given[0]}={v[given[0]]!r} needs a blade that turns the flow: "
                f"blade_setting_angle={v['blade_setting_angle']!r} must be < 89.4 deg "
                '(1.5603 rad)')
        if 'stage_power' in given and v['speed_rpm'] <= 0:
            raise ConfigError(f"stage_power={v['stage_power']!r} needs speed_rpm > 0 "
                              f"(speed_rpm={v['speed_rpm']!r}); give stage_torque instead")
        angles = v['btt_probe_angles_rad']
        if not 1 <= len(angles) <= 16:
            raise ConfigError(f'btt_probe_angles_rad={angles!r} is out of range: allowed 1 to '
                              '16 probe angles (rad)')
        if any(not a < 2 * math.pi for a in angles) or len(set(angles)) != len(angles):
            raise ConfigError(f'btt_probe_angles_rad={angles!r} is out of range: allowed '
                              'distinct angles 0 <= angle < 2 pi (rad)')
        _check_scenario(v['scenario'])

    def to_json(self) -> str:
        """Return the values as a JSON string."""
        return json.dumps(self.to_dict(), sort_keys=True)

    @property
    def omega(self) -> float:
        """Shaft speed in rad/s."""
        return rpm_to_rad_s(self.speed_rpm)

    @property
    def steady_aero_load(self) -> float:
        """Steady aerodynamic load per unit span p_0 (N/m) from whichever input is given."""
        from .excitation import (
            steady_load_from_power,
            steady_load_from_pressure,
            steady_load_from_torque,
        )
        geometry = (self.blade_count, self.disk_outer_radius, self.blade_length,
                    self.blade_setting_angle)
        if self.stage_torque > 0:
            return steady_load_from_torque(self.stage_torque, *geometry)
        if self.stage_power > 0:
            return steady_load_from_power(self.stage_power, self.omega, *geometry)
        if self.blade_pressure > 0:
            return steady_load_from_pressure(self.blade_pressure, self.blade_width)
        return self.aero_mean_load

    @property
    def scenario_keyframes(self) -> list[tuple[float, dict[str, float]]]:
        """Parsed :attr:`scenario` (see :func:`~.scenario.parse_scenario`)."""
        return parse_scenario(self.scenario, self.PARAMETERS_BY_NAME)


#: Every setting of the virtual rig (the fields of :class:`RigConfig`, in order).
PARAMETERS: tuple[ParameterSpec, ...] = RigConfig.PARAMETERS
#: Name -> spec of :data:`PARAMETERS`: the one lookup of a model setting by its name.
PARAMETERS_BY_NAME: dict[str, ParameterSpec] = RigConfig.PARAMETERS_BY_NAME
#: The paper's idealised machine and sensors: no unbalance, a tuned disk, perfect sensors.
#: The defaults are a plausible real machine (doc/sensors.md); ``RigConfig(IDEALISED)`` and
#: ``config/paper_*.yaml`` give the paper's cases.
IDEALISED: dict[str, Any] = {
    'eccentricity': 0.0, 'mistuning': 0.0, 'probe_noise_m': 0.0, 'probe_runout_m': 0.0,
    'probe_sensitivity_error': 0.0, 'probe_lowpass_hz': 0.0, 'probe_adc_bits': 0,
    'torsion_noise_rad': 0.0, 'keyphasor_jitter_s': 0.0, 'btt_clock_hz': 0.0,
    'btt_arrival_noise_s': 0.0, 'btt_opr_jitter_s': 0.0, 'btt_probe_angle_error_rad': 0.0,
    'btt_missed_pulse_fraction': 0.0, 'btt_spurious_pulse_rate_hz': 0.0,
}


@functools.lru_cache(maxsize=16)
def _check_scenario(text: str) -> None:
    """Refuse a bad ``scenario`` (ConfigError); each text is parsed once.

    A ramp replaces the speed at every update (:meth:`RigConfig.replace` checks the
    relations again): re-parsing the same scenario each time cost 0.1 ms of the update.
    An exception is not cached, so a bad text is refused every time.
    """
    parse_scenario(text, RigConfig.PARAMETERS_BY_NAME)
