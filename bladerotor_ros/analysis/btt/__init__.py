# Copyright 2026 The bladerotor_ros authors
# Licensed under the Apache License, Version 2.0 (see package.xml).
"""Blade tip timing (BTT) analysis: from arrival times and the OPR to per-blade crack evidence.

Input is the BTT stream only (doc/btt.md, "Analysis"), never the truth: the arrival times
``arrival_times_s`` (s, sorted) with their probe ``arrival_probes`` (0 .. P-1), the BTT
once-per-revolution times ``opr_times_s`` (the shaft angle passes 0) and the configuration
(:class:`BttConfig`: probe angles, tip radius, blade count).  No blade index is given.

1. **Shaft angle** (:class:`ShaftAngle`): ``theta(t_k) = 2 pi k`` at the OPR times, with
   missed and spurious OPR pulses repaired, and between them a cubic spline through all OPR
   times (not-a-knot, exact for a shaft angle up to cubic in time: constant speed and constant
   acceleration are reproduced to round-off).  A constant speed per revolution (``'linear'``)
   is wrong by up to ``a T^2 / 8`` of angle at an acceleration ``a`` (47 um of tip at 3000 rpm
   and 50 rpm/s with R = 0.18 m).
2. **Blade identification and deflection** (:func:`tip_deflections`): blade ``b`` at probe
   ``p`` arrives when ``theta + alpha_b + s/R = psi_p + 2 pi n``, ``alpha_b = 2 pi b / B``;
   so ``psi_p - theta(t)`` modulo the blade pitch names the blade (nearest nominal slot) and
   the remainder is ``s/R``.  A slot (revolution, blade, probe) with several pulses keeps the
   one nearest the blade's running median at that probe, and any pulse further from that
   median than a gate (:data:`GATE_FLOOR_M` or 8 robust standard deviations of the local
   scatter) is rejected as spurious.
3. **Per blade** (:func:`static_deflection`, :func:`synchronous_response`,
   :func:`fit_resonance`, :func:`find_resonances`): the static deflection, the synchronous
   response per engine order from a circumferential Fourier fit across the probes, and at a
   resonance crossing the single-degree-of-freedom fit of all the blade's deflections in the
   crossing (natural frequency, damping, amplitude, phase, resonance speed, engine order).
4. **Crack detection** (:func:`detect_cracks`): each blade against its own healthy baseline
   (:class:`BladeState`), after removing the change common to all blades, with thresholds
   from the noise model of each indicator.

The modules, by job: :mod:`.deflections` (1, 2 and the noise model), :mod:`.response`
(static deflection, steady stretches, synchronous response), :mod:`.resonance` (the SDOF
fits) and :mod:`.detection` (3-4: states and the decision).  Every public name is
re-exported here: ``from bladerotor_ros.analysis import btt`` then ``btt.X`` works as before.

Pure numpy/scipy; no rclpy and nothing from the simulator.
"""

from .deflections import (
    BttConfig,
    BttStream,
    concatenate,
    DEFAULT_PROBE_ANGLES_RAD,
    engine_orders_arg,
    GATE_FLOOR_M,
    GATE_SIGMAS,
    MAX_PROBES,
    opr_spline_noise_gain,
    predicted_deflection_noise_m,
    REFERENCE_HALF_WINDOW,
    SCATTER_HALF_WINDOW,
    ShaftAngle,
    STREAM_LEAD_REVOLUTIONS,
    tip_deflections,
    TipDeflections,
    TWO_PI,
)
from .detection import (
    attributed_blades,
    blade_state,
    BladeState,
    BttCrackDecision,
    combine_states,
    COMMON_SCREEN_Z,
    detect_cracks,
    frequency_words,
    LINE_MIN_SPREAD,
    SHARED_MODES_WORDS,
)
from .resonance import (
    CLUSTER_REVOLUTIONS,
    find_resonances,
    fit_resonance,
    MAX_DAMPING_RATIO,
    MIN_BAND_REVOLUTIONS,
    PEAK_FLOOR_SIGMAS,
    RECENTRE_HALF_WIDTHS,
    ResonanceFit,
)
from .response import (
    engine_order_condition,
    MAX_CONDITION,
    static_deflection,
    StaticDeflection,
    steady_stretches,
    synchronous_response,
    SynchronousResponse,
)

__all__ = ['attributed_blades', 'blade_state', 'BladeState', 'BttConfig', 'BttCrackDecision',
           'BttStream',
           'CLUSTER_REVOLUTIONS', 'combine_states', 'COMMON_SCREEN_Z', 'concatenate',
           'DEFAULT_PROBE_ANGLES_RAD', 'detect_cracks', 'engine_order_condition',
           'engine_orders_arg', 'find_resonances', 'fit_resonance', 'frequency_words',
           'GATE_FLOOR_M', 'GATE_SIGMAS',
           'LINE_MIN_SPREAD', 'MAX_CONDITION', 'MAX_DAMPING_RATIO', 'MAX_PROBES',
           'MIN_BAND_REVOLUTIONS', 'opr_spline_noise_gain', 'PEAK_FLOOR_SIGMAS',
           'predicted_deflection_noise_m', 'RECENTRE_HALF_WIDTHS', 'REFERENCE_HALF_WINDOW',
           'ResonanceFit', 'SCATTER_HALF_WINDOW', 'ShaftAngle', 'SHARED_MODES_WORDS',
           'static_deflection',
           'StaticDeflection', 'steady_stretches', 'STREAM_LEAD_REVOLUTIONS',
           'synchronous_response', 'SynchronousResponse', 'tip_deflections', 'TipDeflections',
           'TWO_PI']
