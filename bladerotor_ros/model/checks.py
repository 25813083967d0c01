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
"""Warnings for configurations that are valid but physically or numerically meaningless.

A configuration can pass every range check and still produce nonsense: a sample rate far
below the lines the model computes (they alias), an undamped rotor run on a resonance (the
response grows without bound), or an orbit larger than the shaft.  These functions return
one-line warnings (empty lists when all is well); the CLI prints them as
``bladerotor: warning: ...`` and the rig node can put them on ``/diagnostics``.  No rclpy.
"""

from __future__ import annotations

import math

import numpy as np

from .config import RigConfig
from .laws import order_law

__all__ = ['configuration_warnings', 'amplitude_warnings', 'peak_orbit_m', 'RESONANCE_BAND',
           'LIGHT_DAMPING']

#: An excitation this close (relative) to a natural frequency counts as on resonance.
RESONANCE_BAND = 0.03
#: Damping ratios below this one count as (nearly) undamped.
LIGHT_DAMPING = 1e-3


def configuration_warnings(config: RigConfig, rotor=None) -> list[str]:
    """Return one-line warnings for ``config`` (aliasing, undamped resonance).

    Parameters
    ----------
    config : RigConfig
    rotor : Rotor, optional
        The rotor of ``config`` if already built (saves building it again); only needed
        when the damping is light.

    Returns
    -------
    list of str
        Empty when nothing is wrong.
    """
    out = _aliasing_warnings(config)
    if config.damping_ratio < LIGHT_DAMPING and config.speed_rpm > 0:
        out += _resonance_warnings(config, rotor)
    return out


def _aliasing_warnings(cfg: RigConfig) -> list[str]:
    f_rev = cfg.speed_rpm / 60.0
    nyquist = 0.5 * cfg.sample_rate
    head = f'sample_rate={cfg.sample_rate:g} Hz at speed_rpm={cfg.speed_rpm:g}'
    if f_rev <= 0:
        return []
    if f_rev > nyquist:
        return [f'{head}: the 1x line ({f_rev:g} Hz) is above the Nyquist frequency '
                f'{nyquist:g} Hz; every line of the rotor aliases']
    out = []
    if cfg.aero_enabled and cfg.aero_harmonics > 0:
        vpf = cfg.vane_count * f_rev
        top = (cfg.aero_harmonics * cfg.vane_count + 1) * f_rev
        if vpf > nyquist:
            out.append(f'{head}: the vane-passing frequency {vpf:g} Hz '
                       f'(N_s={cfg.vane_count} x {f_rev:g} Hz) is above the Nyquist '
                       f'frequency {nyquist:g} Hz; the aerodynamic lines alias')
        elif top > nyquist:
            kept = int((nyquist / f_rev - 1) // cfg.vane_count)
            out.append(f'{head}: the modelled aerodynamic lines reach '
                       f'{cfg.aero_harmonics * cfg.vane_count + 1}x ({top:g} Hz), above '
                       f'the Nyquist frequency {nyquist:g} Hz; harmonics above '
                       f'aero_harmonics={kept} alias')
    return out


def _resonance_warnings(cfg: RigConfig, rotor) -> list[str]:
    from .modal import modal_analysis
    from .rotor import Rotor
    rotor = Rotor.from_config(cfg) if rotor is None else rotor
    f_rev = cfg.speed_rpm / 60.0
    harmonics = cfg.aero_harmonics if cfg.aero_enabled else 0
    top = max(1, harmonics * cfg.vane_count + 1)
    law = order_law(cfg.vane_count, cfg.blade_count, max_order=top,
                    harmonics=harmonics if harmonics else None)
    lateral = {1} | (set(law.lateral_aero) if harmonics else set())
    rotating = set(law.torsion_aero) if harmonics else set()
    backward_1x = harmonics and 1 in law.lateral_aero
    if cfg.crack_depth_ratio > 0:
        lateral |= set(law.lateral_crack)
        rotating |= set(law.torsion_crack)
        backward_1x = backward_1x or 1 in law.lateral_crack
    out = []
    for mode in modal_analysis(rotor, cfg.omega):
        orders = lateral if mode.kind == 'bending' else rotating
        for k in sorted(orders):
            if k == 1 and mode.kind == 'bending' and mode.whirl == 'backward' and \
                    not backward_1x:
                continue          # the unbalance whirls forward only
            f = k * f_rev
            if abs(f - mode.frequency_hz) <= RESONANCE_BAND * mode.frequency_hz:
                out.append(f'damping_ratio={cfg.damping_ratio:g} and the {k}x line '
                           f'({f:.4g} Hz) is within {100 * RESONANCE_BAND:g} % of the mode '
                           f"'{mode.label}' ({mode.frequency_hz:.4g} Hz): the resonant "
                           'response is bounded only by the damping')
    return out


def peak_orbit_m(x_m: np.ndarray, y_m: np.ndarray) -> float:
    """Return the largest probe displacement ``|x + i y|`` of a record (m); 0 if empty.

    The largest ``x**2 + y**2``, then its root: a fifth of ``np.hypot``'s time (no
    overflow guard needed at displacements of metres and below).
    """
    if not len(x_m):
        return 0.0
    x_m, y_m = np.asarray(x_m, dtype=float), np.asarray(y_m, dtype=float)
    return math.sqrt(float(np.max(x_m * x_m + y_m * y_m)))


def amplitude_warnings(config: RigConfig, max_displacement_m: float,
                       max_blade_tip_m: float | None = None) -> list[str]:
    """Return warnings for amplitudes beyond what the linear model's geometry allows.

    Parameters
    ----------
    config : RigConfig
    max_displacement_m : float
        Largest probe displacement ``|x + i y|`` seen (m).
    max_blade_tip_m : float, optional
        Largest blade tip deflection seen (m).

    Returns
    -------
    list of str
        Empty when the amplitudes are plausible.
    """
    out = []
    if not math.isfinite(max_displacement_m):
        return [f'the probe displacement is not finite ({max_displacement_m!r})']
    if max_displacement_m > config.shaft_radius:
        out.append(f'the probe displacement reaches {max_displacement_m:.3g} m, more than '
                   f'shaft_radius={config.shaft_radius:g} m: far outside the small-motion '
                   'model (check eccentricity, damping_ratio, noise and speed_rpm)')
    if max_blade_tip_m is not None and np.isfinite(max_blade_tip_m) and \
            max_blade_tip_m > 0.1 * config.blade_length:
        out.append(f'the blade tip deflection reaches {max_blade_tip_m:.3g} m, more than 10 % '
                   f'of blade_length={config.blade_length:g} m: outside the linear blade model')
    return out
