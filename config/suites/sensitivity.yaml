# Detection sensitivity: probability of detection by crack depth, blade and noise level.
# A crack appears at 20 s (after the monitor's healthy baseline) and is watched for 40 s.
# Noise: every sensor-noise parameter of the rig at its default (realistic) value, and x3.
suite: sensitivity
description: crack depth 0-0.4 on blade 0 or 2, onset 20 s, default and 3x sensor noise
duration_s: 60.0
seeds: 2
base:
  mistuning: 0.01
  eccentricity: 8e-6     # m, ISO 21940 G2.5 at 2900 rpm
sweep:
  crack_depth_ratio: [0.0, 0.1, 0.2, 0.3, 0.4]
  crack_blades: [[0], [2]]
  crack_onset_s: [20.0]
  noise_scale: [1.0, 3.0]
