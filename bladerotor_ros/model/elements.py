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
"""Parts of the bladed-disk rotor and their assumed modes (paper Eqs. 1-9).

Each part knows its own geometry and material and turns it into *mass points* (for the
kinetic energy, Eqs. 1, 3, 4) or elastic stiffness integrals (Eqs. 2, 5); :mod:`.rotor`
assembles them.  SI units throughout; angles in rad.
"""

from __future__ import annotations

import dataclasses
import functools
import math

import numpy as np

__all__ = [
    'pinned_modes', 'torsion_modes', 'cantilever_modes', 'CANTILEVER_ROOTS',
    'timoshenko_shape_functions', 'shear_coefficient', 'LateralBasis',
    'ShaftElement', 'DiskElement', 'BladeElement',
]

#: beta_k * L of a clamped-free beam: roots of 1 + cos(x) cosh(x) = 0.
CANTILEVER_ROOTS = (1.8751040687119611, 4.6940911329741746, 7.8547574382376126,
                    10.995540734875467, 14.137168391046471)


def pinned_modes(z: np.ndarray, count: int, length: float):
    """Return the pinned-pinned shaft modes ``sin(n*pi*z/S)`` and derivatives (Eqs. 6-7).

    Returns ``(U, dU, ddU)``, each of shape ``(count, len(z))``.
    """
    k = np.arange(1, count + 1)[:, None] * math.pi / length
    arg = k * np.asarray(z, dtype=float)[None, :]
    return np.sin(arg), k * np.cos(arg), -k * k * np.sin(arg)


def torsion_modes(z: np.ndarray, count: int, length: float, disk_position: float):
    """Return the assumed torsion modes of the shaft and their slopes (Eq. 8).

    The drive end (z = 0) is held at the nominal speed by the motor; the far end is free.
    The first function is the static twist under a torque at the disk,
    ``min(z, z_d) / z_d``, so that the first torsion mode is exact to within the disk's
    rigidity; the others are the fixed-free shaft's own ``sin((2m-1) pi z / (2S))``.
    Returns ``(Phi, dPhi)``, each of shape ``(count, len(z))``.
    """
    z = np.asarray(z, dtype=float)
    phi = np.empty((count, z.size))
    dphi = np.empty((count, z.size))
    phi[0] = np.minimum(z, disk_position) / disk_position
    dphi[0] = np.where(z < disk_position, 1.0 / disk_position, 0.0)
    if count > 1:
        k = (2 * np.arange(1, count)[:, None] - 1) * math.pi / (2.0 * length)
        phi[1:] = np.sin(k * z[None, :])
        dphi[1:] = k * np.cos(k * z[None, :])
    return phi, dphi


def cantilever_modes(x: np.ndarray, count: int, length: float):
    """Return clamped-free beam modes, normalised to ``int phi^2 dx = L`` (Eq. 9).

    Returns ``(V, dV, ddV)``, each of shape ``(count, len(x))``.
    """
    if count > len(CANTILEVER_ROOTS):
        raise ValueError(f'blade_modes={count} must be <= {len(CANTILEVER_ROOTS)}')
    x = np.asarray(x, dtype=float)[None, :]
    beta = np.array(CANTILEVER_ROOTS[:count])[:, None] / length
    bl = beta * length
    sigma = (np.cosh(bl) + np.cos(bl)) / (np.sinh(bl) + np.sin(bl))
    bx = beta * x
    v = np.cosh(bx) - np.cos(bx) - sigma * (np.sinh(bx) - np.sin(bx))
    dv = beta * (np.sinh(bx) + np.sin(bx) - sigma * (np.cosh(bx) - np.cos(bx)))
    ddv = beta ** 2 * (np.cosh(bx) + np.cos(bx) - sigma * (np.sinh(bx) + np.sin(bx)))
    return v, dv, ddv  # this normalisation has int_0^L v^2 dx = L exactly


def shear_coefficient(poisson_ratio: float) -> float:
    """Return the shear coefficient of a solid circular section (Cowper 1966).

    ``kappa = 6 (1 + nu) / (7 + 6 nu)``, 0.886 for steel (ROSS's default, ``'cowper'``).
    """
    nu = poisson_ratio
    return 6.0 * (1.0 + nu) / (7.0 + 6.0 * nu)


def timoshenko_shape_functions(s: np.ndarray, length: float, shear_parameter: float):
    """Return the interpolation of a two-node Timoshenko beam element (Nelson 1980).

    Degrees of freedom ``(w1, psi1, w2, psi2)``: deflection and section rotation at each
    end; ``psi = dw/dz - gamma`` with the shear strain ``gamma``.  These shapes solve the
    static Timoshenko equations exactly.

    Parameters
    ----------
    s : ndarray
        Positions along the element as a fraction of its length (0 ... 1).
    length : float
        Element length (m).
    shear_parameter : float
        ``Phi = 12 E I / (kappa G A l^2)``.

    Returns
    -------
    tuple of ndarray
        ``(N_w, dN_w, N_psi, dN_psi)``, each of shape ``(4, len(s))``; derivatives per m.
    """
    x = np.asarray(s, dtype=float)
    ph, ln = shear_parameter, length
    c = 1.0 / (1.0 + ph)
    nw = c * np.array([1 - 3 * x**2 + 2 * x**3 + ph * (1 - x),
                       ln * (x - 2 * x**2 + x**3 + 0.5 * ph * (x - x**2)),
                       3 * x**2 - 2 * x**3 + ph * x,
                       ln * (-x**2 + x**3 + 0.5 * ph * (x**2 - x))])
    dnw = c * np.array([(-6 * x + 6 * x**2 - ph) / ln,
                        1 - 4 * x + 3 * x**2 + 0.5 * ph * (1 - 2 * x),
                        (6 * x - 6 * x**2 + ph) / ln,
                        -2 * x + 3 * x**2 + 0.5 * ph * (2 * x - 1)])
    npsi = c * np.array([6 * (x**2 - x) / ln,
                         1 - 4 * x + 3 * x**2 + ph * (1 - x),
                         6 * (x - x**2) / ln,
                         -2 * x + 3 * x**2 + ph * x])
    dnpsi = c * np.array([6 * (2 * x - 1) / ln**2,
                          (-4 + 6 * x - ph) / ln,
                          6 * (1 - 2 * x) / ln**2,
                          (-2 + 6 * x + ph) / ln])
    return nw, dnw, npsi, dnpsi


@dataclasses.dataclass(frozen=True)
class LateralBasis:
    """Reduced basis of the shaft's bending in one plane (the same in x and y).

    ``vectors`` (FE dofs x modes) maps the reduced coordinates to the nodal deflections and
    section rotations of the Timoshenko finite-element shaft; columns 0 and 1 are the static
    shapes under a unit deflection and a unit rotation of the disk section (Craig-Bampton
    constraint modes: the static, residual-flexibility part), the others the lowest modes of
    the shaft with the disk section held (mass-normalised).
    """

    nodes: np.ndarray
    vectors: np.ndarray
    stiffness: np.ndarray
    element_shear: np.ndarray

    def shapes(self, z: np.ndarray):
        """Return deflection ``W`` and section rotation ``Psi`` of every basis vector at ``z``.

        Shapes ``(modes, len(z))``; ``W`` in m per unit coordinate, ``Psi`` in rad.
        """
        z = np.atleast_1d(np.asarray(z, dtype=float))
        nodes = self.nodes
        e = np.clip(np.searchsorted(nodes, z, side='right') - 1, 0, len(nodes) - 2)
        ln = nodes[e + 1] - nodes[e]
        nw, _, npsi, _ = timoshenko_shape_functions((z - nodes[e]) / ln, ln,
                                                    self.element_shear[e])
        dofs = self.vectors[2 * e[:, None] + np.arange(4)[None, :]]      # (len(z), 4, modes)
        w = np.einsum('iz,zim->mz', nw, dofs)
        psi = np.einsum('iz,zim->mz', npsi, dofs)
        return w, psi


@functools.lru_cache(maxsize=16)
def _leggauss(n: int):
    return np.polynomial.legendre.leggauss(n)


def _gauss(a: float, b: float, n: int):
    x, w = _leggauss(n)
    return 0.5 * (b - a) * x + 0.5 * (b + a), 0.5 * (b - a) * w


@functools.lru_cache(maxsize=16)
def _foreshortening(length: float, modes: int, points: int) -> np.ndarray:
    """:meth:`BladeElement.foreshortening` of a blade of that length, modes and quadrature."""
    span, _ = _gauss(0.0, length, points)
    out = np.empty((len(span), modes, modes))
    for i, li in enumerate(span):
        s, ws = _gauss(0.0, li, points)
        _, dv, _ = cantilever_modes(s, modes, length)
        out[i] = (dv * ws) @ dv.T
    out.flags.writeable = False
    return out



@functools.lru_cache(maxsize=8)
def _lateral_basis(shaft: 'ShaftElement') -> LateralBasis:
    """:meth:`ShaftElement.lateral_basis`, once per shaft, with read-only arrays."""
    basis = shaft._build_lateral_basis()
    for field in dataclasses.fields(basis):
        value = getattr(basis, field.name)
        if isinstance(value, np.ndarray):
            value.flags.writeable = False
    return basis

@dataclasses.dataclass(frozen=True)
class ShaftElement:
    """Solid circular Timoshenko shaft, pinned at both ends, torsion held at z = 0.

    Bending: Timoshenko finite elements (shear, rotary inertia) with a node at the disk,
    reduced to ``bending_modes`` coordinates per plane (:class:`LateralBasis`).  Torsion:
    the assumed modes of Eq. 8.

    Parameters
    ----------
    length, radius : float
        m.
    youngs_modulus : float
        Pa.
    poisson_ratio : float
    density : float
        kg/m^3.
    bending_modes, torsion_modes : int
        Reduced coordinates per bending plane (>= 2) and torsion assumed modes.
    disk_position : float
        m from the drive end.
    elements : int
        Finite elements along the shaft.
    """

    length: float
    radius: float
    youngs_modulus: float
    poisson_ratio: float
    density: float
    bending_modes: int
    torsion_modes: int
    disk_position: float
    quadrature_points: int = 48
    elements: int = 40

    @property
    def area(self) -> float:
        """Cross-section area A_s (m^2)."""
        return math.pi * self.radius ** 2

    @property
    def area_moment(self) -> float:
        """Area moment I_sx = pi r^4 / 4 (m^4), Eq. 2."""
        return math.pi * self.radius ** 4 / 4.0

    @property
    def polar_moment(self) -> float:
        """Polar moment I_sp = pi r^4 / 2 (m^4), Eq. 1."""
        return math.pi * self.radius ** 4 / 2.0

    @property
    def shear_modulus(self) -> float:
        """G = E / (2 (1 + nu)) (Pa)."""
        return self.youngs_modulus / (2.0 * (1.0 + self.poisson_ratio))

    @property
    def mass(self) -> float:
        """Shaft mass (kg)."""
        return self.density * self.area * self.length

    def quadrature(self):
        """Return Gauss points ``z`` (m) and weights (m) along the shaft.

        The interval is split at the disk, where the torsion slope jumps.
        """
        n = self.quadrature_points // 2
        z1, w1 = _gauss(0.0, self.disk_position, n)
        z2, w2 = _gauss(self.disk_position, self.length, n)
        return np.concatenate([z1, z2]), np.concatenate([w1, w2])

    def mesh(self) -> np.ndarray:
        """Return the FE node positions (m): uniform on each side of the disk node."""
        n1 = min(max(1, round(self.elements * self.disk_position / self.length)),
                 self.elements - 1)
        return np.concatenate([np.linspace(0.0, self.disk_position, n1 + 1),
                               np.linspace(self.disk_position, self.length,
                                           self.elements - n1 + 1)[1:]])

    def element_matrices(self, nodes: np.ndarray):
        """Return the assembled FE stiffness and mass (one bending plane) and each Phi.

        Stiffness ``int E I psi'^2 + kappa G A (w' - psi)^2`` (Eq. 2 with shear) and mass
        ``int rho A w^2 + rho I psi^2`` (rotary inertia), by 4-point Gauss quadrature (exact).
        """
        ei = self.youngs_modulus * self.area_moment
        kga = shear_coefficient(self.poisson_ratio) * self.shear_modulus * self.area
        ndof = 2 * len(nodes)
        k = np.zeros((ndof, ndof))
        m = np.zeros((ndof, ndof))
        gx, gw = np.polynomial.legendre.leggauss(4)
        s, ws = 0.5 * (gx + 1.0), 0.5 * gw
        shear = np.empty(len(nodes) - 1)
        for e in range(len(nodes) - 1):
            ln = nodes[e + 1] - nodes[e]
            shear[e] = 12.0 * ei / (kga * ln * ln)
            nw, dnw, npsi, dnpsi = timoshenko_shape_functions(s, ln, shear[e])
            gam = dnw - npsi
            ke = (ei * (dnpsi * ws) @ dnpsi.T + kga * (gam * ws) @ gam.T) * ln
            me = self.density * (self.area * (nw * ws) @ nw.T
                                 + self.area_moment * (npsi * ws) @ npsi.T) * ln
            k[2 * e:2 * e + 4, 2 * e:2 * e + 4] += ke
            m[2 * e:2 * e + 4, 2 * e:2 * e + 4] += me
        return k, m, shear

    def lateral_basis(self) -> LateralBasis:
        """Return the reduced bending basis (modal truncation + static correction).

        Pinned ends (``w = 0``); the disk section's deflection and rotation are the boundary
        of a Craig-Bampton reduction: two static constraint shapes plus the lowest
        ``bending_modes - 2`` modes of the shaft with the disk section held.  Every external
        load acts through the disk, so the static shapes carry its quasi-static response
        exactly and the truncated modes only lose their dynamic amplification.

        It depends on the shaft alone: computed once per shaft (read-only arrays), it was a
        fifth of the rotor's build time, paid again for every seed of a dataset's mistuning.
        """
        return _lateral_basis(self)

    def _build_lateral_basis(self) -> LateralBasis:
        """:meth:`lateral_basis`, computed."""
        if self.bending_modes < 2:
            raise ValueError(f'shaft_modes={self.bending_modes} must be >= 2')
        nodes = self.mesh()
        k, m, shear = self.element_matrices(nodes)
        ndof = 2 * len(nodes)
        d = int(np.argmin(np.abs(nodes - self.disk_position)))
        fixed = {0, ndof - 2}                           # w = 0 at both supports
        boundary = [2 * d, 2 * d + 1]
        interior = [i for i in range(ndof) if i not in fixed and i not in boundary]
        kii = k[np.ix_(interior, interior)]
        static = -np.linalg.solve(kii, k[np.ix_(interior, boundary)])
        vectors = np.zeros((ndof, self.bending_modes))
        vectors[boundary[0], 0] = vectors[boundary[1], 1] = 1.0
        vectors[interior, :2] = static
        count = self.bending_modes - 2
        if count:
            if count > len(interior):
                raise ValueError(f'shaft_modes={self.bending_modes} needs more than '
                                 f'{self.elements} shaft elements')
            import scipy.linalg  # local: only the FE reduction needs it here
            _, phi = scipy.linalg.eigh(kii, m[np.ix_(interior, interior)],
                                       subset_by_index=[0, count - 1])
            vectors[interior, 2:] = phi
        return LateralBasis(nodes, vectors, vectors.T @ k @ vectors, shear)

    def bending_stiffness(self) -> np.ndarray:
        """Return the reduced Timoshenko bending stiffness (N/m per coordinate), Eq. 2."""
        return self.lateral_basis().stiffness

    def bending_stations(self):
        """Return Gauss stations ``z`` (m) and weights (m) for the shaft's mass points.

        Four per finite element: exact for the consistent mass of the cubic shapes.
        """
        nodes = self.mesh()
        gx, gw = np.polynomial.legendre.leggauss(4)
        a, b = nodes[:-1, None], nodes[1:, None]
        z = 0.5 * (b - a) * gx[None] + 0.5 * (a + b)
        w = 0.5 * (b - a) * gw[None]
        return z.ravel(), w.ravel()

    def torsion_stiffness(self) -> np.ndarray:
        """Return ``G I_p int Phi' Phi'^T dz`` (N m/rad), Eq. 2."""
        z, w = self.quadrature()
        _, dphi = torsion_modes(z, self.torsion_modes, self.length, self.disk_position)
        return self.shear_modulus * self.polar_moment * (dphi * w) @ dphi.T

    def torsion_mass(self) -> np.ndarray:
        """Return ``rho I_p int Phi Phi^T dz`` (kg m^2), the torsion part of Eq. 1."""
        z, w = self.quadrature()
        phi, _ = torsion_modes(z, self.torsion_modes, self.length, self.disk_position)
        return self.density * self.polar_moment * (phi * w) @ phi.T


@dataclasses.dataclass(frozen=True)
class DiskElement:
    """Rigid annular disk at ``position`` on the shaft (Eq. 3).

    Parameters
    ----------
    position : float
        Axial position z_d (m) from the drive end.
    inner_radius, outer_radius, thickness : float
        r_1, r_2, h_d (m).
    density : float
        kg/m^3.
    """

    position: float
    inner_radius: float
    outer_radius: float
    thickness: float
    density: float

    @property
    def mass(self) -> float:
        """Disk mass m_d (kg)."""
        return (self.density * math.pi * (self.outer_radius ** 2 - self.inner_radius ** 2)
                * self.thickness)

    @property
    def polar_inertia(self) -> float:
        """I_p = m (r1^2 + r2^2) / 2 (kg m^2)."""
        return 0.5 * self.mass * (self.inner_radius ** 2 + self.outer_radius ** 2)

    @property
    def diametral_inertia(self) -> float:
        """I_d = m (3 (r1^2 + r2^2) + h^2) / 12 (kg m^2)."""
        return self.mass * (3.0 * (self.inner_radius ** 2 + self.outer_radius ** 2)
                            + self.thickness ** 2) / 12.0

    def mass_points(self, radial: int = 8, angular: int = 32, axial: int = 2):
        """Return points ``(n, 3)`` relative to the disk centre (m) and masses ``(n,)`` (kg).

        Gauss-Legendre in r and z, uniform in angle: exact for the second moments.
        """
        r, wr = _gauss(self.inner_radius, self.outer_radius, radial)
        zz, wz = _gauss(-0.5 * self.thickness, 0.5 * self.thickness, axial)
        th = 2.0 * math.pi * np.arange(angular) / angular
        R, TH, Z = np.meshgrid(r, th, zz, indexing='ij')
        W = (wr * r)[:, None, None] * (2.0 * math.pi / angular) * wz[None, None, :]
        pts = np.stack([R * np.cos(TH), R * np.sin(TH), Z], axis=-1).reshape(-1, 3)
        return pts, (self.density * W * np.ones_like(R)).reshape(-1)


@dataclasses.dataclass(frozen=True)
class BladeElement:
    """Flexible blade ``n`` clamped to the disk rim at angle ``angle`` (Eqs. 4, 5, 9).

    The blade bends in its weak direction ``d = cos(beta) e_t + sin(beta) e_z``: the
    in-plane part ``v cos(beta)`` couples to torsion and lateral translation, the axial part
    ``v sin(beta)`` to the disk swing.

    Parameters
    ----------
    n : int
        Blade index (0-based).
    angle : float
        Angular position on the disk (rad), ``2 pi n / N_d``.
    root_radius, length, width, thickness : float
        r_2, L, b, h (m).
    setting_angle : float
        beta (rad).
    youngs_modulus, density : float
        Pa, kg/m^3.
    modes : int
        Cantilever assumed modes.
    stiffness_factor : float
        Mistuning: the blade's E I is ``stiffness_factor * E I``.
    """

    n: int
    angle: float
    root_radius: float
    length: float
    width: float
    thickness: float
    setting_angle: float
    youngs_modulus: float
    density: float
    modes: int
    stiffness_factor: float = 1.0
    quadrature_points: int = 24

    @property
    def area(self) -> float:
        """A_b = b h (m^2)."""
        return self.width * self.thickness

    @property
    def area_moment(self) -> float:
        """I = b h^3 / 12 (m^4), weak-axis bending."""
        return self.width * self.thickness ** 3 / 12.0

    @property
    def bending_rigidity(self) -> float:
        """E I of this blade including mistuning (N m^2)."""
        return self.stiffness_factor * self.youngs_modulus * self.area_moment

    @property
    def mass(self) -> float:
        """Blade mass (kg)."""
        return self.density * self.area * self.length

    @property
    def directions(self):
        """Return unit vectors ``(e_r, e_t, d)`` in the rotating frame."""
        c, s = math.cos(self.angle), math.sin(self.angle)
        e_r = np.array([c, s, 0.0])
        e_t = np.array([-s, c, 0.0])
        beta = self.setting_angle
        return e_r, e_t, math.cos(beta) * e_t + math.sin(beta) * np.array([0.0, 0.0, 1.0])

    def quadrature(self):
        """Return span positions ``l`` (m) and weights (m)."""
        return _gauss(0.0, self.length, self.quadrature_points)

    def elastic_stiffness(self) -> np.ndarray:
        """Return ``E I int V'' V''^T dl`` (Eq. 5, first term)."""
        span, w = self.quadrature()
        _, _, ddv = cantilever_modes(span, self.modes, self.length)
        return self.bending_rigidity * (ddv * w) @ ddv.T

    def foreshortening(self) -> np.ndarray:
        """Return ``S(l) = int_0^l V' V'^T ds`` at each quadrature point, shape (m, k, k).

        The radial shortening of the bent blade is ``-v^T S(l) v / 2``; in the centrifugal
        field it yields the stiffening of Eq. 5.  It depends on the length, the modes and the
        quadrature only, the same for every blade of a disk: computed once (read-only), it
        was a sixth of the rotor's build time with 5 blades.
        """
        return _foreshortening(self.length, self.modes, self.quadrature_points)
