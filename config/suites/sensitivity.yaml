# Detection sensitivity: probability of detection by crack depth, blade and noise level, at the
# rig's realistic defaults (G2.5 unbalance, 1.5 % mistuning drawn per seed, probe noise,
# runout, ADC, torsion noise, keyphasor jitter) and the monitor's defaults (60 s baseline,
# 128 vector averages): the crack appears at 70 s, after the healthy baseline, and is watched
# for 60 s.  Noise: every sensor-noise parameter of the rig at its default value, and x3.
#   bladerotor dataset config/suites/sensitivity.yaml --out sens_ds
#   bladerotor score sens_ds --detector builtin
suite: sensitivity
description: crack depth 0-0.4 on blade 0 or 2, onset 70 s, default and 3x sensor noise
duration_s: 130.0
seeds: 2
sweep:
  crack_depth_ratio: [0.0, 0.1, 0.2, 0.3, 0.4]
  crack_blades: [[0], [2]]
  crack_onset_s: [70.0]
  noise_scale: [1.0, 3.0]
