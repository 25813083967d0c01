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
"""The breathing blade crack (paper Eqs. 14-15).

An edge crack of depth ``a = gamma h`` at span ``l_c`` releases the energy (Eq. 14)::

    U_c = (E I)^2 / (2 K_crack) * (V''(l_c)^T q)^2

i.e. it lowers the blade stiffness by the rank-one ``(E I)^2 / K_crack V'' V''^T``.
The open-crack stiffness is ``k_c = E I / (6 pi (1 - nu^2) h Q(gamma))`` with
``Q(gamma) = int_0^gamma x F(x)^2 dx`` and Tada's geometry factor ``F`` for an edge crack in
bending (``K_I = sigma sqrt(pi a) F``); the paper writes ``pi Q`` as its ``Q``.

Breathing (Eq. 15): across the section the normal stress is ``sigma_d - E kappa y`` (``y``
from the neutral axis towards the cracked face, ``kappa`` the curvature ``v''``, ``sigma_d``
the centrifugal stress).  The part of the crack depth in tension is open.  With ``xi`` the
open fraction of the depth, ``K_crack = k_c / xi^3``: infinite (closed) at ``xi = 0``, ``k_c``
fully open, and the cubic law of Eq. 15 in between.  Eq. 15 as printed switches to fully open
at mid-depth and so jumps there; measuring the open fraction over the whole depth keeps the
transition continuous.  The crack is put on the face that the mean aerodynamic load
compresses, so that it breathes under the vane-passing vibration.

``K_crack`` is the incremental stiffness at the present opening, so the crack's force on
``V''`` is ``(E I)^2 / k_c int_0^kappa xi(s)^3 ds`` (:func:`.crack_kernel.crack_force`): its
slope is between 0 and the open crack's, so a cracked blade is never stiffer than a healthy
one (doc/model.md section 5).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

__all__ = ['tada_geometry_factor', 'compliance_integral', 'BreathingCrack']


def tada_geometry_factor(depth_ratio):
    """Return Tada's F(a/h) for a single-edge crack in pure bending (0.5 % for any a/h)."""
    g = np.asarray(depth_ratio, dtype=float)
    x = 0.5 * math.pi * g
    with np.errstate(divide='ignore', invalid='ignore'):
        f = (np.sqrt(np.tan(x) / np.where(x > 0, x, 1.0)) *
             (0.923 + 0.199 * (1.0 - np.sin(x)) ** 4) / np.cos(x))
    return np.where(g > 0, f, 1.122)


def compliance_integral(depth_ratio: float) -> float:
    """Return ``Q(gamma) = int_0^gamma x F(x)^2 dx`` (Gauss-Legendre, 32 points)."""
    if depth_ratio <= 0.0:
        return 0.0
    x, w = np.polynomial.legendre.leggauss(32)
    s = 0.5 * depth_ratio * (x + 1.0)
    return float(0.5 * depth_ratio * np.sum(w * s * tada_geometry_factor(s) ** 2))


@dataclasses.dataclass(frozen=True)
class BreathingCrack:
    """Breathing edge crack on one blade.

    Parameters
    ----------
    blade : int
        Index of the cracked blade.
    depth_ratio : float
        gamma = a / h, 0 <= gamma < 1.
    position : float
        l_c as a fraction of the span.
    """

    blade: int
    depth_ratio: float
    position: float

    def __post_init__(self) -> None:
        if not 0.0 <= self.depth_ratio < 1.0:
            raise ValueError(f'crack_depth_ratio={self.depth_ratio!r} is out of range: '
                             'allowed 0 <= crack_depth_ratio < 1')
        if not 0.0 <= self.position < 1.0:
            raise ValueError(f'crack_position={self.position!r} is out of range: '
                             'allowed 0 <= crack_position < 1')

    def open_stiffness(self, bending_rigidity: float, thickness: float,
                       poisson_ratio: float) -> float:
        """Return k_c (N m/rad) of the fully open crack; ``inf`` for depth 0."""
        q = compliance_integral(self.depth_ratio)
        if q == 0.0:
            return math.inf
        return bending_rigidity / (6.0 * math.pi * (1.0 - poisson_ratio ** 2) * thickness * q)

    def centrifugal_stress(self, omega_rad_s: float, density: float, root_radius: float,
                           length: float) -> float:
        """Return sigma_d (Pa) at the crack: ``rho Omega^2 ((r2+L)^2 - (r2+l_c)^2) / 2``."""
        lc = self.position * length
        return 0.5 * density * omega_rad_s ** 2 * ((root_radius + length) ** 2
                                                   - (root_radius + lc) ** 2)


def open_fraction(curvature, centrifugal_stress: float, youngs_modulus: float,
                  thickness: float, depth_ratio: float):
    """Return the open fraction xi of the crack depth for curvature(s) ``kappa`` (1/m).

    Stress across the section ``sigma(y) = sigma_d - E kappa y``, the crack occupying
    ``y`` in ``[h/2 - a, h/2]``; the fraction of that interval in tension is open (Eq. 15).
    This function mirrors :func:`.crack_kernel.crack_force` and is its reference.
    """
    kappa = np.asarray(curvature, dtype=float)
    a = depth_ratio * thickness
    top, tip = 0.5 * thickness, 0.5 * thickness - a
    ek = youngs_modulus * kappa
    with np.errstate(divide='ignore', invalid='ignore'):
        y0 = centrifugal_stress / ek
    pos = np.clip(y0 - tip, 0.0, a)                    # kappa > 0: open below y0
    neg = np.clip(top - np.maximum(y0, tip), 0.0, a)   # kappa < 0: open above y0
    zero = a if centrifugal_stress > 0 else 0.0
    length = np.where(ek > 0, pos, np.where(ek < 0, neg, zero))
    return length / a if a > 0 else np.zeros_like(kappa)
