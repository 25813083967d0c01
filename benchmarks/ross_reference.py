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
"""Independent reference: lateral modes of the default rotor from ROSS (Timoshenko FE).

Run with ROSS in its own venv (never a dependency of bladerotor_ros)::

    python3 -m venv /work/venvs/ross
    /work/venvs/ross/bin/pip install ross-rotordynamics 'plotly<7' 'pandas<3'
    /work/venvs/ross/bin/python benchmarks/ross_reference.py

The rotor is the default configuration (config.PARAMETERS), typed in here by hand: a solid
steel shaft of 60 Timoshenko elements (shear by Cowper's coefficient, rotary inertia,
gyroscopic terms), pinned at both ends (bearings of 1e11 N/m in x and y, no rotational
stiffness), one rigid disk at 0.3 m carrying the disk and the five blades as rigid mass and
inertia.  The printed fixed-frame whirl frequencies (Hz) below 1 kHz are pasted into
test/test_shaft_fe.py.  This script does not import bladerotor_ros.
"""

import math

import ross as rs

E, RHO, NU = 210e9, 7850.0, 0.3
L, R_SHAFT, Z_DISK = 0.6, 0.01, 0.3
R1, R2, H_DISK = 0.01, 0.1, 0.02
BLADES, L_BLADE, B_BLADE, H_BLADE = 5, 0.08, 0.02, 0.003
ELEMENTS = 60


def disk_properties():
    """Return mass (kg), diametral and polar inertia (kg m^2) of the disk with its blades.

    The blades are lines of mass along their span (as in bladerotor_ros): each has
    ``rho b h int (r2 + l)^2 dl`` of polar inertia; five equally spaced lines have half of
    their summed polar inertia as diametral inertia.
    """
    m_disk = RHO * math.pi * (R2 ** 2 - R1 ** 2) * H_DISK
    ip_disk = 0.5 * m_disk * (R1 ** 2 + R2 ** 2)
    id_disk = m_disk * (3 * (R1 ** 2 + R2 ** 2) + H_DISK ** 2) / 12
    rho_a = RHO * B_BLADE * H_BLADE
    m_blades = BLADES * rho_a * L_BLADE
    ip_blades = BLADES * rho_a * ((R2 + L_BLADE) ** 3 - R2 ** 3) / 3
    return m_disk + m_blades, id_disk + 0.5 * ip_blades, ip_disk + ip_blades


def build():
    steel = rs.Material(name='steel_bladerotor', rho=RHO, E=E, Poisson=NU)
    shaft = [rs.ShaftElement(L=L / ELEMENTS, idl=0.0, odl=2 * R_SHAFT, material=steel,
                             shear_effects=True, rotary_inertia=True, gyroscopic=True,
                             shear_method_calc='cowper')
             for _ in range(ELEMENTS)]
    m, i_d, i_p = disk_properties()
    disk = [rs.DiskElement(n=round(Z_DISK / L * ELEMENTS), m=m, Id=i_d, Ip=i_p)]
    bearings = [rs.BearingElement(n=0, kxx=1e11, cxx=0.0),
                rs.BearingElement(n=ELEMENTS, kxx=1e11, cxx=0.0)]
    return rs.Rotor(shaft, disk, bearings)


def main():
    rotor = build()
    m, i_d, i_p = disk_properties()
    print(f'disk + blades: m = {m:.6f} kg, Id = {i_d:.6e} kg m^2, Ip = {i_p:.6e} kg m^2')
    for rpm in (0.0, 2900.0):
        modal = rotor.run_modal(speed=rpm * math.pi / 30, num_modes=24)
        freqs = modal.wd / (2 * math.pi)
        whirl = modal.whirl_direction()
        rows = [(f, w) for f, w in zip(freqs, whirl) if 1.0 < f < 1000.0]
        print(f'{rpm:.0f} rpm: ' + ', '.join(f'{f:.3f} Hz {w}' for f, w in rows))


if __name__ == '__main__':
    main()
