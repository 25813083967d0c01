# Copyright 2026 The bladerotor_ros authors
# Licensed under the Apache License, Version 2.0 (see package.xml).
"""Transient views of a run-up or coast-down: Bode, polar, cascade and measured Campbell.

Input is the published stream only: the probe channels (x, y; m), their sample rate and
the keyphasor pulse times (s).  The shaft angle is rebuilt from the pulses
(:class:`~bladerotor_ros.analysis.btt.ShaftAngle`: ``theta = 2 pi k`` at pulse ``k``, a
cubic spline between), so every phase below is referred to the keyphasor and every speed is
the keyphasor's; neither the rig's ideal encoder channel nor its truth is read.

1. **1x vectors** (:func:`one_x_vectors`; block by block, live, :class:`OneXStream`): the
   channels are resampled onto the angle grid
   (:class:`~bladerotor_ros.analysis.spectral.AngleResampler`, the monitor's computed order
   tracking), cut into blocks of ``revolutions`` whole revolutions that start at a pulse, and
   the 1x component of each block is its DFT at order 1: ``X = (2/M) sum x_m exp(-i
   theta_m)`` over the block's ``M`` angle samples.  For ``x = A cos(theta - phi)`` this
   is ``A exp(-i phi)``: the amplitude ``A`` (0-peak) and the **phase lag** ``phi``, the
   angle from the keyphasor pulse to the next positive peak of the 1x signal, in degrees of
   shaft rotation, positive and growing as the response falls behind its excitation (the
   convention of API 670 and Bently Nevada instruments: 0 deg well below a critical speed,
   90 deg at it, 180 deg above it for an unbalance response).  Against the block's mean
   speed this is the **Bode** plot; the same vectors in polar form are the **polar** plot.
   :func:`slow_roll_compensated` subtracts the mean vector of a slow-roll speed range (the
   probe runout, which a shaft turning too slowly to respond still shows; API 684).
2. **Resonances from the Bode data** (:func:`bode_resonances`): peaks of the 1x amplitude
   (scipy.signal.find_peaks), the speed refined by a parabola through the top of the peak,
   the half-power speeds ``N1, N2`` and the amplification factor ``AF = Nc / (N2 - N1)``
   of API 684 (``1/(2 zeta)`` for a lightly damped mode), and the phase change across the
   half-power band (90 deg for one mode).
3. **Cascade** (:func:`order_cascade`): the monitor's rolling order spectra
   (:func:`~bladerotor_ros.analysis.spectral.order_spectra`, Hann window of
   ``window_revolutions``) of the probe channels, each with its mean speed, optionally
   power-averaged in speed bins (:meth:`OrderCascade.speed_binned`).  Plotted against
   speed, it is the waterfall.
4. **Measured Campbell / interference diagram** (:func:`measured_campbell`): for each
   integer order, the peaks of its amplitude along the run (an order meeting a natural
   frequency), each a point ``(speed, order * speed / 60)``; :func:`compare_campbell` pairs
   them with the model's crossings (``bladerotor campbell``,
   :func:`bladerotor_ros.model.modal.campbell`).

Modules, one view each: :mod:`.inputs` (the checks and :func:`keyphasor_angle`),
:mod:`.one_x` (1x vectors of a record, slow-roll compensation), :mod:`.stream`
(:class:`OneXStream`), :mod:`.bode` (resonances from the Bode data), :mod:`.waterfall`
(the cascade), :mod:`.campbell` (the measured Campbell diagram).  Every public name is
importable from here, as before the split.

Plain numpy/scipy; the plots are drawn by ``bladerotor analyze --plots`` (apps).
"""

from .bode import bode_resonances, BodeResonance
from .bode import HALF_POWER as HALF_POWER
from .campbell import CampbellMatch, compare_campbell, measured_campbell, ResonanceCrossing
from .inputs import keyphasor_angle
from .inputs import TWO_PI as TWO_PI
from .one_x import one_x_vectors, OneXVectors, slow_roll_compensated
from .stream import OneXStream
from .waterfall import order_cascade, OrderCascade

__all__ = ['OneXVectors', 'OneXStream', 'BodeResonance', 'OrderCascade', 'ResonanceCrossing',
           'CampbellMatch', 'keyphasor_angle', 'one_x_vectors', 'slow_roll_compensated',
           'bode_resonances', 'order_cascade', 'measured_campbell', 'compare_campbell']
