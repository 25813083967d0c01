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
"""External loads: the vane-passing aerodynamic pulse (Eq. 13) and the disk unbalance.

Both are written as Fourier series in the rotating frame, where the rotor's equations are
time-invariant, so that :mod:`.simulation` can compute their periodic response exactly.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

__all__ = ['AeroLoad']


@dataclasses.dataclass(frozen=True)
class AeroLoad:
    """Pulse load per unit span that ``N_s`` stationary vanes put on every moving blade.

    Blade ``i`` sits at the absolute angle ``theta + alpha_i``; each time it passes a vane
    wake it gets a Gaussian pulse (standard deviation ``pulse_width`` of the vane pitch)
    whose Fourier series is Eq. 13::

        f_i(t) = p_0 + sum_{k=1}^{K} p_k cos(k N_s (theta(t) + alpha_i))
        p_k = 2 p_0 exp(-(2 pi k w)^2 / 2)

    so that the phase ``phi_i = k N_s alpha_i`` of Eq. 13 comes from the blade's position
    and nothing else.

    Parameters
    ----------
    vane_count : int
        N_s.
    mean_load : float
        p_0 (N/m).
    pulse_width : float
        w, fraction of the vane pitch.
    harmonics : int
        K.
    """

    vane_count: int
    mean_load: float
    pulse_width: float
    harmonics: int

    def coefficients(self) -> np.ndarray:
        """Return ``[p_0, p_1, ..., p_K]`` (N/m), Eq. 13."""
        k = np.arange(self.harmonics + 1)
        p = 2.0 * self.mean_load * np.exp(-0.5 * (2.0 * math.pi * k * self.pulse_width) ** 2)
        p[0] = self.mean_load
        return p

    def value(self, blade_angle: np.ndarray) -> np.ndarray:
        """Return the load (N/m) on a blade at absolute angle(s) ``blade_angle`` (rad)."""
        p = self.coefficients()
        k = np.arange(self.harmonics + 1)
        return np.cos(np.multiply.outer(np.asarray(blade_angle) * self.vane_count, k)) @ p

    def complex_amplitudes(self, blade_angles: np.ndarray, shapes: np.ndarray) -> np.ndarray:
        """Return generalised-force phasors ``F_k``, shape (K+1, n).

        The generalised force is ``Re(sum_k F_k exp(1j k N_s theta))`` with ``theta`` the
        rotor angle; ``shapes[i]`` is blade ``i``'s generalised force per N/m.
        """
        p = self.coefficients()
        k = np.arange(self.harmonics + 1)
        phase = np.exp(1j * np.outer(k, blade_angles) * self.vane_count)   # (K+1, N_d)
        return (p[:, None] * phase) @ shapes
