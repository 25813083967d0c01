# Smoke suite: four short scenarios (two healthy, two with a crack appearing at 5 s), small
# enough for CI.  bladerotor dataset config/suites/smoke.yaml --out smoke_ds
suite: smoke
description: CI smoke test, 2 healthy + 2 cracked (0.4 at 5 s), 8 s each
duration_s: 8.0
seeds: 2
# The paper's fully modulated vane pulse: its crack lines show within the 8 s; score with a
# short baseline (--param baseline_duration=4 --param vector_averages=4, as the tests do).
base:
  aero_paper_pulse: true
  mistuning: 0.01        # 1 % blade stiffness scatter (drawn from the seed)
  eccentricity: 5.0e-6   # m
sweep:
  crack_depth_ratio: [0.0, 0.4]
  crack_onset_s: [5.0]
